//! The whole simulated rig on both executors: on `Threads` (one OS thread
//! per process, wall clock) it inserts the peg with the same sequence of
//! supervisor states as on `Sim` (virtual clock) for the same seed.
//!
//! Only the order of states is compared: on the wall clock the times move
//! by the machine's load, the states the supervisors go through do not. The
//! one exception is the tracker's lock quality: a brief Locked -> Degraded ->
//! Locked excursion during fast motion depends on which camera frames the
//! tracker gets to (on Threads it may skip one while busy), so such
//! excursions are left out of the comparison; Lost, and every other state,
//! must match.

use machines::run::outcome::Outcome;
use machines::run::whole_rig::{self as scenario, WholeRig};
use runtime::ExecutorKind;

fn run(executor: ExecutorKind) -> Outcome {
    let rig = WholeRig {
        seed: 7,
        limit_s: 15.0,
        executor,
        ..WholeRig::default()
    };
    scenario::run(&rig, |_| {}).expect("the whole rig runs")
}

/// (process, event, from, to) of every state change, in order per process.
fn sequence(o: &Outcome, process: &str) -> Vec<String> {
    o.state_changes
        .iter()
        .filter(|c| c.process == process)
        .map(|c| format!("{} {} -> {}", c.event, c.from, c.to))
        .collect()
}

/// `sequence` without the tracker's Locked -> Degraded -> Locked excursions.
fn settled(changes: Vec<String>) -> Vec<String> {
    const DEGRADE: &str = "Track-Degraded Locked -> Degraded";
    const RELOCK: &str = "Locked-On Degraded -> Locked";
    let mut out: Vec<String> = Vec::new();
    for c in changes {
        if c == RELOCK && out.last().is_some_and(|l| l == DEGRADE) {
            out.pop();
        } else {
            out.push(c);
        }
    }
    out
}

#[test]
fn a_degraded_excursion_is_settled_but_a_loss_is_not() {
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    let flicker = s(&[
        "Locked-On Acquiring -> Locked",
        "Track-Degraded Locked -> Degraded",
        "Locked-On Degraded -> Locked",
    ]);
    assert_eq!(settled(flicker), s(&["Locked-On Acquiring -> Locked"]));
    let lost = s(&[
        "Track-Degraded Locked -> Degraded",
        "Track-Lost Degraded -> Lost",
    ]);
    assert_eq!(settled(lost.clone()), lost);
}

#[test]
fn on_threads_the_rig_inserts_the_peg_through_the_same_states_as_on_sim() {
    let sim = run(ExecutorKind::Sim);
    let threads = run(ExecutorKind::Threads);
    assert!(sim.inserted(), "sim: the peg was not inserted");
    assert!(
        threads.inserted(),
        "threads: the peg was not inserted; faults {:?}, state changes:\n{}",
        threads.faults,
        machines::run::summary::state_change_lines(&threads.state_changes).join("\n")
    );
    assert_eq!(threads.executor, "threads");
    assert!(
        threads.realtime.is_some(),
        "threads say what real time they got"
    );
    for process in ["teleop", "tracker", "view"] {
        assert_eq!(
            settled(sequence(&threads, process)),
            settled(sequence(&sim, process)),
            "{process}"
        );
    }
    // The wall-clock metrics are measured on Threads: the 1 kHz timer fired.
    let teleop = &threads
        .metrics
        .iter()
        .find(|(p, _)| p == "teleop")
        .expect("teleop metrics")
        .1;
    assert!(teleop.timers[0].fired > 1000, "{:?}", teleop.timers);
    assert!(!teleop.timer_lateness.is_empty());
}
