//! Generated machines against the reference interpreter: for every corpus
//! dialog (when `../shared` is present) and every nested fixture, random event
//! sequences with random `--raise` / `--next` behaviours give the same
//! `fsm sim --json` lines from `fsm_lang::interp` and from the machine
//! `fsm_lang::codegen` generated (through `build.rs`, as `machine!` does).

use fsm_lang::interp::{Behaviour, simulate};
use fsm_lang::model::{ActionId, EventId, Machine};
use integration_tests::{Entry, Scripted, run};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};

#[allow(clippy::all, dead_code)]
mod generated {
    // The generated impls name `crate::Scripted`, `crate::Entry` and `crate::run`.
    include!(concat!(env!("OUT_DIR"), "/machines.rs"));
}

/// One case: external events and behaviours, as indices.
#[derive(Clone, Debug)]
struct Case {
    events: Vec<usize>,
    raise: Vec<(usize, usize)>,
    next: Vec<(usize, usize)>,
}

fn case(user_actions: Vec<usize>, events: usize) -> impl Strategy<Value = Case> {
    let pair = (proptest::sample::select(user_actions), 0..events);
    (
        proptest::collection::vec(0..events, 0..40),
        proptest::collection::vec(pair.clone(), 0..4),
        proptest::collection::vec(pair, 0..4),
    )
        .prop_map(|(events, raise, next)| Case {
            events,
            raise,
            next,
        })
}

fn check(entry: &Entry, machine: &Machine, c: &Case) -> Result<(), TestCaseError> {
    let behaviour = Behaviour {
        raise: c
            .raise
            .iter()
            .map(|&(a, e)| (ActionId(a as u32), EventId(e as u32)))
            .collect(),
        next: c
            .next
            .iter()
            .map(|&(a, e)| (ActionId(a as u32), EventId(e as u32)))
            .collect(),
    };
    let events: Vec<EventId> = c.events.iter().map(|&e| EventId(e as u32)).collect();
    let expected: Vec<String> = simulate(machine, &behaviour, &events)
        .iter()
        .map(|r| r.to_json_line())
        .collect();
    let got = (entry.run)(
        Scripted::new(machine.actions.len(), &c.raise, &c.next),
        &c.events,
    );
    prop_assert_eq!(got, expected, "{}", entry.path);
    Ok(())
}

fn cases() -> u32 {
    std::env::var("FSM_EQUIV_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(24)
}

#[test]
fn generated_machines_trace_like_the_interpreter() {
    assert!(
        !generated::MACHINES.is_empty(),
        "build.rs generated no machine"
    );
    let mut checked = 0;
    for entry in generated::MACHINES {
        let source = std::fs::read(entry.path).expect("the dialog is readable");
        let machine = fsm_lang::compile(entry.path, &source)
            .machine
            .expect("build.rs compiled it");
        let user: Vec<usize> = machine
            .actions
            .iter()
            .enumerate()
            .filter(|(_, a)| a.builtin.is_none())
            .map(|(i, _)| i)
            .collect();
        if machine.events.is_empty() || user.is_empty() {
            // Still compare the start and a plain run.
            let c = Case {
                events: Vec::new(),
                raise: Vec::new(),
                next: Vec::new(),
            };
            check(entry, &machine, &c)
                .map_err(|e| format!("{e}"))
                .unwrap();
            continue;
        }
        let mut runner = TestRunner::new(Config {
            cases: cases(),
            failure_persistence: None,
            ..Config::default()
        });
        runner
            .run(&case(user, machine.events.len()), |c| {
                check(entry, &machine, &c)
            })
            .unwrap_or_else(|e| panic!("{}: {e}", entry.path));
        checked += 1;
    }
    println!(
        "{checked} machines checked ({} generated, {} skipped)",
        generated::MACHINES.len(),
        generated::SKIPPED
    );
}

#[test]
fn the_fixture_scenarios_match_too() {
    // Long chains: a next event that loops runs into the runaway bound in
    // both implementations.
    for entry in generated::MACHINES
        .iter()
        .filter(|e| e.path.contains("fixtures"))
    {
        let source = std::fs::read(entry.path).unwrap();
        let machine = fsm_lang::compile(entry.path, &source).machine.unwrap();
        let Some(a) = machine.actions.iter().position(|a| a.builtin.is_none()) else {
            continue;
        };
        for e in 0..machine.events.len() {
            let c = Case {
                events: (0..machine.events.len())
                    .chain(0..machine.events.len())
                    .collect(),
                raise: Vec::new(),
                next: vec![(a, e)],
            };
            check(entry, &machine, &c).unwrap();
        }
    }
}
