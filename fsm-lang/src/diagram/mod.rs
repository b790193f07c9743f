//! Graphviz DOT and Mermaid export of a machine: composite states as clusters /
//! nested states; `Defaults` and superstates drawn so a reader sees them.
//!
//! Both exporters draw the same picture from the [model](crate::model):
//!
//! - a state's **own** rows only (those written in its text): a row a state
//!   inherits through `<Super>` is drawn once, on the superstate, and the
//!   inheriting state points at its superstate with a dashed `inherits` edge
//!   (DOT) or a note (Mermaid);
//! - rows with a next state are edges labelled `Event / Action, Action`
//!   (`$other` for the `$other` row); rows with a blank next state (internal
//!   transitions) and the `$entry`/`$exit` lists are written inside the state,
//!   as UML does (`Event / actions`, `entry / actions`, `exit / actions`);
//! - initial markers: a point (`[*]`) at the top level and inside every
//!   composite state, pointing at its first state;
//! - the `Defaults` state apart (a dashed cluster in DOT, a dashed state with a
//!   note in Mermaid), since it is searched from every state.
//!
//! Output is deterministic: everything is emitted in model order.

mod dot;
mod mermaid;

#[cfg(test)]
mod tests;

pub use dot::dot;
pub use mermaid::mermaid;

use crate::model::{Machine, Row, StateId, Target};

/// A row as drawn: its label and where it goes.
struct DrawnRow {
    label: String,
    target: Target,
}

/// The rows written in `state`'s own text (not inherited), `$other` last.
fn own_rows(machine: &Machine, state: StateId) -> Vec<DrawnRow> {
    let s = machine.state(state);
    let event_name = |row: &Row| {
        machine
            .events
            .get(row.event.index())
            .map_or("?", |e| e.name.text.as_str())
            .to_string()
    };
    let rows = s
        .rows
        .iter()
        .filter(|r| r.defined_in == state)
        .map(|r| (event_name(r), r));
    let other = s
        .other
        .iter()
        .filter(|r| r.defined_in == state)
        .map(|r| ("$other".to_string(), r));
    rows.chain(other)
        .map(|(event, row)| DrawnRow {
            label: with_actions(machine, &event, &row.actions),
            target: row.target,
        })
        .collect()
}

/// `head / a, b`, or just `head` without actions.
fn with_actions(machine: &Machine, head: &str, actions: &[crate::model::ActionId]) -> String {
    if actions.is_empty() {
        return head.to_string();
    }
    let names: Vec<&str> = actions
        .iter()
        .map(|&a| machine.action(a).name.text.as_str())
        .collect();
    format!("{head} / {}", names.join(", "))
}

/// What is written inside a state: `entry / ...`, `exit / ...`, then its own
/// internal transitions.
fn inside_lines(machine: &Machine, state: StateId) -> Vec<String> {
    let s = machine.state(state);
    let mut lines = Vec::new();
    if !s.entry.is_empty() {
        lines.push(with_actions(machine, "entry", &s.entry));
    }
    if !s.exit.is_empty() {
        lines.push(with_actions(machine, "exit", &s.exit));
    }
    lines.extend(
        own_rows(machine, state)
            .into_iter()
            .filter(|r| r.target == Target::Stay)
            .map(|r| r.label),
    );
    lines
}

/// The own rows of `state` that go somewhere: (target, label).
fn own_edges(machine: &Machine, state: StateId) -> Vec<(StateId, String)> {
    own_rows(machine, state)
        .into_iter()
        .filter_map(|r| match r.target {
            Target::State(t) => Some((t, r.label)),
            Target::Stay => None,
        })
        .collect()
}

/// The top-level states, in source order.
fn top_level(machine: &Machine) -> impl Iterator<Item = StateId> + '_ {
    machine
        .state_ids()
        .filter(|&s| machine.state(s).parent.is_none())
}
