//! The effective table of a machine: what `fsm table --json` prints
//! (BRIEF §4).
//!
//! States in source order (depth-first), events and actions in order of first
//! appearance, and for every state the rows it handles itself after
//! superstate inheritance and `$other` expansion, in event order. `$entry` and
//! `$exit` rows are left out; a blank next state is written as the state
//! itself. Names are as first spelled in the file.

use crate::model::{Machine, Target};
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
    let name = |s: crate::model::StateId| m.state(s).name.text.clone();
    let mut transitions = Vec::new();
    for s in m.state_ids() {
        for (e, row) in m.effective_rows(s) {
            transitions.push(Transition {
                state: name(s),
                event: m.event(e).name.text.clone(),
                next: match row.target {
                    Target::Stay => name(s),
                    Target::State(t) => name(t),
                },
                actions: row
                    .actions
                    .iter()
                    .map(|&a| m.action(a).name.text.clone())
                    .collect(),
            });
        }
    }
    Table {
        initial: name(m.initial),
        states: m.states.iter().map(|s| s.name.text.clone()).collect(),
        parents: Parents(
            m.states
                .iter()
                .filter_map(|s| s.parent.map(|p| (s.name.text.clone(), name(p))))
                .collect(),
        ),
        events: m.events.iter().map(|e| e.name.text.clone()).collect(),
        actions: m.actions.iter().map(|a| a.name.text.clone()).collect(),
        transitions,
    }
}

/// The table as pretty-printed JSON (what `fsm table --json` prints).
pub fn to_json(m: &Machine) -> String {
    serde_json::to_string_pretty(&table(m)).unwrap_or_default()
}
