//! The reference interpreter of BRIEF §3.1-3.2: what `fsm sim` runs and what
//! generated machines are tested against.
//!
//! (Stub: the API below is the contract the CLI and the tests use; the
//! implementation is being written.)

use crate::model::{ActionId, EventId, Machine};
use serde::Serialize;

/// What the simulated actions do: `--raise A=E` and `--next A=E`.
#[derive(Clone, Debug, Default)]
pub struct Behaviour {
    /// Action `A` raises exception event `E` whenever it runs.
    pub raise: Vec<(ActionId, EventId)>,
    /// Action `A` sets the next event `E` whenever it runs.
    pub next: Vec<(ActionId, EventId)>,
}

/// One line of `fsm sim --json`, fields in the order BRIEF §4 gives.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct TraceRecord {
    pub event: Option<String>,
    pub from: Option<String>,
    pub to: String,
    pub actions: Vec<String>,
    pub outcome: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub raised: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
}

/// Start `machine`, feed it `events`, and return every record: the `init`
/// record first, then one per dispatched event (external, next or exception).
pub fn simulate(machine: &Machine, behaviour: &Behaviour, events: &[EventId]) -> Vec<TraceRecord> {
    let _ = (machine, behaviour, events);
    Vec::new()
}
