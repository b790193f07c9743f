//! Check: the whole-machine rules of BRIEF §3.3 that need the resolved model
//! (reachability, unused superstates, events never handled, `Dialog-Return`
//! without a `Return` event, unused options).
//!
//! A state is *live* when it can be active (reachable from the initial state)
//! or when a live state inherits from it. Every state that is not live gets one
//! warning: `unused-superstate` if some state names it in `<...>`,
//! `unreachable-state` otherwise.

use crate::diag::{Code, Diagnostic, Label};
use crate::model::{Builtin, Machine, StateId, Target, fold};
use std::collections::VecDeque;

/// Option names the tool acts on; every other option is recorded only.
pub const USED_OPTIONS: &[&str] = &["defaults"];

pub fn check(m: &Machine, diags: &mut Vec<Diagnostic>) {
    dialog_return(m, diags);
    let reachable = reachable(m);
    let live = live(m, &reachable);
    dead_states(m, &live, diags);
    unhandled_events(m, &reachable, diags);
    unused_options(m, diags);
}

fn dialog_return(m: &Machine, diags: &mut Vec<Diagnostic>) {
    let Some(ret) = m
        .actions
        .iter()
        .find(|a| a.builtin == Some(Builtin::DialogReturn))
    else {
        return;
    };
    if m.find_event("return").is_none() {
        diags.push(
            Diagnostic::new(
                Code::DialogReturnWithoutReturn,
                format!("`{}` is used but no state handles a `Return` event", ret.name.text),
                Label::new(ret.span, "raises `Return` after popping the state"),
            )
            .with_help("add a row `(--) Return -> ...` to the states `Dialog-Return` returns to, or to `Defaults`"),
        );
    }
}

/// States that can be active, starting from the initial state: a state is
/// active with all its ancestors, and entering a composite enters its
/// initial child.
pub fn reachable(m: &Machine) -> Vec<bool> {
    let n = m.states.len();
    let mut seen = vec![false; n];
    let mut queue = VecDeque::new();
    let enter = |s: StateId, seen: &mut Vec<bool>, queue: &mut VecDeque<StateId>| {
        // The initial leaf's ancestors include `s` and all of its own.
        let leaf = m.initial_leaf(s);
        for a in m.ancestors_inclusive(leaf) {
            if !seen[a.index()] {
                seen[a.index()] = true;
                queue.push_back(a);
            }
        }
    };
    if n == 0 {
        return seen;
    }
    enter(m.initial, &mut seen, &mut queue);
    let targets = |s: StateId| {
        let st = m.state(s);
        st.rows
            .iter()
            .chain(st.other.iter())
            .filter_map(|r| match r.target {
                Target::State(t) => Some(t),
                Target::Stay => None,
            })
    };
    // Defaults rows apply from every state.
    if let Some(d) = m.defaults {
        for t in targets(d) {
            enter(t, &mut seen, &mut queue);
        }
    }
    while let Some(s) = queue.pop_front() {
        for t in targets(s) {
            enter(t, &mut seen, &mut queue);
        }
    }
    seen
}

fn live(m: &Machine, reachable: &[bool]) -> Vec<bool> {
    let mut live: Vec<bool> = reachable.to_vec();
    if let Some(d) = m.defaults {
        live[d.index()] = true;
    }
    let mut stack: Vec<StateId> = m.state_ids().filter(|s| live[s.index()]).collect();
    while let Some(s) = stack.pop() {
        for &p in &m.state(s).superstates {
            if !live[p.index()] {
                live[p.index()] = true;
                stack.push(p);
            }
        }
    }
    live
}

fn dead_states(m: &Machine, live: &[bool], diags: &mut Vec<Diagnostic>) {
    let mut used_as_super = vec![false; m.states.len()];
    for s in &m.states {
        for p in &s.superstates {
            used_as_super[p.index()] = true;
        }
    }
    let initial = &m.state(m.initial).name.text;
    for id in m.state_ids() {
        if live[id.index()] {
            continue;
        }
        let s = m.state(id);
        let label = Label::new(s.span, "never active");
        diags.push(if used_as_super[id.index()] {
            Diagnostic::new(
                Code::UnusedSuperstate,
                format!("superstate `{}` is never used", s.name.text),
                label,
            )
            .with_note("every state that inherits from it is itself unreachable")
        } else {
            Diagnostic::new(
                Code::UnreachableState,
                format!("state `{}` is unreachable", s.name.text),
                label,
            )
            .with_note(format!(
                "no transition from the initial state `{initial}` leads here, and no state uses it as a superstate"
            ))
        });
    }
}

fn unhandled_events(m: &Machine, reachable: &[bool], diags: &mut Vec<Diagnostic>) {
    let mut handled = vec![false; m.events.len()];
    let active = m
        .state_ids()
        .filter(|s| reachable[s.index()] || Some(*s) == m.defaults);
    for s in active {
        for r in &m.state(s).rows {
            handled[r.event.index()] = true;
        }
    }
    for e in m.event_ids() {
        if !handled[e.index()] {
            let ev = m.event(e);
            diags.push(
                Diagnostic::new(
                    Code::UnhandledEvent,
                    format!("event `{}` is never handled", ev.name.text),
                    Label::new(
                        ev.span,
                        "only states that are never active have a row for it",
                    ),
                )
                .with_help("add a row for it to a reachable state, or remove it"),
            );
        }
    }
}

fn unused_options(m: &Machine, diags: &mut Vec<Diagnostic>) {
    for o in &m.options {
        let name = o.text.split(['=', ':', ' ']).next().unwrap_or("");
        if USED_OPTIONS.contains(&fold(name).as_str()) {
            continue;
        }
        diags.push(
            Diagnostic::new(
                Code::UnusedOption,
                format!("option `{}` is not used by this tool", o.text),
                Label::new(o.span, "recorded, but changes nothing"),
            )
            .with_note("Libero's code-generation options (schema, idle, ...) are kept in the model; only `-defaults=` has an effect here"),
        );
    }
}
