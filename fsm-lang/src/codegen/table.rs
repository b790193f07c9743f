//! The effective table as `fsm table --json` prints it (BRIEF §4), embedded in
//! the generated module as `TABLE`.

use crate::model::{Machine, Target};
use serde::Serialize;
use serde::ser::{SerializeMap, Serializer};

#[derive(Serialize)]
struct Table<'a> {
    initial: &'a str,
    states: Vec<&'a str>,
    parents: Parents<'a>,
    events: Vec<&'a str>,
    actions: Vec<&'a str>,
    transitions: Vec<Row<'a>>,
}

/// `{child: parent}` in state order (a map, but not a sorted one).
struct Parents<'a>(Vec<(&'a str, &'a str)>);

impl Serialize for Parents<'_> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(self.0.len()))?;
        for (child, parent) in &self.0 {
            map.serialize_entry(child, parent)?;
        }
        map.end()
    }
}

#[derive(Serialize)]
struct Row<'a> {
    state: &'a str,
    event: &'a str,
    next: &'a str,
    actions: Vec<&'a str>,
}

/// The table as pretty-printed JSON.
pub fn table_json(m: &Machine) -> String {
    let state = |s: crate::model::StateId| m.state(s).name.text.as_str();
    let table = Table {
        initial: state(m.initial),
        states: m.states.iter().map(|s| s.name.text.as_str()).collect(),
        parents: Parents(
            m.state_ids()
                .filter_map(|s| m.state(s).parent.map(|p| (state(s), state(p))))
                .collect(),
        ),
        events: m.events.iter().map(|e| e.name.text.as_str()).collect(),
        actions: m.actions.iter().map(|a| a.name.text.as_str()).collect(),
        transitions: m
            .state_ids()
            .flat_map(|s| {
                m.effective_rows(s).into_iter().map(move |(e, row)| Row {
                    state: state(s),
                    event: m.event(e).name.text.as_str(),
                    next: match row.target {
                        Target::Stay => state(s),
                        Target::State(t) => state(t),
                    },
                    actions: row
                        .actions
                        .iter()
                        .map(|&a| m.action(a).name.text.as_str())
                        .collect(),
                })
            })
            .collect(),
    };
    serde_json::to_string_pretty(&table).unwrap_or_default()
}
