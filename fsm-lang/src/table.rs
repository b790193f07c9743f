//! The effective table of a machine: what `fsm table --json` prints
//! (BRIEF §4).
//!
//! States in source order (depth-first), events and actions in order of first
//! appearance, and for every state the rows it handles itself after
//! superstate inheritance and `$other` expansion, in event order. `$entry` and
//! `$exit` rows are left out; a blank next state is written as the state
//! itself. Names are as first spelled in the file.

use crate::model::{EventId, Machine, Row, Target};
use serde::ser::{Serialize, SerializeMap, Serializer};

/// The table, fields in the order of BRIEF §4.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Table {
    pub initial: String,
    pub states: Vec<String>,
    pub parents: Parents,
    pub events: Vec<String>,
    pub actions: Vec<String>,
    pub transitions: Vec<Transition>,
}

/// `{child: parent}` for every nested state, in state order.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Parents(pub Vec<(String, String)>);

impl Serialize for Parents {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut map = s.serialize_map(Some(self.0.len()))?;
        for (child, parent) in &self.0 {
            map.serialize_entry(child, parent)?;
        }
        map.end()
    }
}

/// One cell of the table.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Transition {
    pub state: String,
    pub event: String,
    pub next: String,
    pub actions: Vec<String>,
}

/// The effective table of `m`.
pub fn table(m: &Machine) -> Table {
    let name = |s: crate::model::StateId| m.state(s).name.text.to_string();
    let mut transitions = Vec::new();
    for s in m.state_ids() {
        // The same rows as `Machine::effective_rows`, without its scan of
        // every row for every event (large dialogs stay linear).
        let st = m.state(s);
        let mut own: Vec<(EventId, &Row)> = st.rows.iter().map(|r| (r.event, r)).collect();
        own.sort_by_key(|(e, _)| *e);
        let rows: Vec<(EventId, &Row)> = match &st.other {
            None => own,
            Some(other) => {
                let mut own = own.into_iter().peekable();
                m.event_ids()
                    .map(|e| match own.next_if(|(oe, _)| *oe == e) {
                        Some(pair) => pair,
                        None => (e, other),
                    })
                    .collect()
            }
        };
        for (e, row) in rows {
            transitions.push(Transition {
                state: name(s),
                event: m.event(e).name.text.to_string(),
                next: match row.target {
                    Target::Stay => name(s),
                    Target::State(t) => name(t),
                },
                actions: row
                    .actions
                    .iter()
                    .map(|&a| m.action(a).name.text.to_string())
                    .collect(),
            });
        }
    }
    Table {
        initial: name(m.initial),
        states: m.states.iter().map(|s| s.name.text.to_string()).collect(),
        parents: Parents(
            m.states
                .iter()
                .filter_map(|s| s.parent.map(|p| (s.name.text.to_string(), name(p))))
                .collect(),
        ),
        events: m.events.iter().map(|e| e.name.text.to_string()).collect(),
        actions: m.actions.iter().map(|a| a.name.text.to_string()).collect(),
        transitions,
    }
}

/// The table as pretty-printed JSON (what `fsm table --json` prints).
pub fn to_json(m: &Machine) -> String {
    serde_json::to_string_pretty(&table(m)).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_match_the_models_effective_rows() {
        let src = b"A: <C>\n (--) Z -> B\n (--) X ->\nB:\n (--) $other -> A\n (--) Y -> B\nC:\n (--) W -> C\n (--) Y -> A\n";
        let m = crate::compile("t.fsm", src).machine.unwrap();
        let t = table(&m);
        let mut expected = Vec::new();
        for s in m.state_ids() {
            for (e, r) in m.effective_rows(s) {
                let next = match r.target {
                    Target::Stay => s,
                    Target::State(t) => t,
                };
                expected.push((s, e, next));
            }
        }
        let got: Vec<_> = t
            .transitions
            .iter()
            .map(|tr| {
                (
                    m.find_state(&tr.state).unwrap(),
                    m.find_event(&tr.event).unwrap(),
                    m.find_state(&tr.next).unwrap(),
                )
            })
            .collect();
        assert_eq!(got, expected);
        // A's own Z and X, C's W inherited (redirected to A), Y from C.
        assert_eq!(t.transitions[0].event, "Z");
        assert!(
            t.transitions
                .iter()
                .any(|tr| tr.state == "A" && tr.event == "W" && tr.next == "A")
        );
    }
}
