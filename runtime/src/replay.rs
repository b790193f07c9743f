//! Replay: feed a recorded trace back into a fresh machine and check that it
//! does the same thing again.
//!
//! The inputs of a run are the records with `chain == 0`: the start, each
//! event taken from the mailbox, each timer tick and miss event. Replay
//! dispatches them in order (through the same supervised `deliver` as a
//! live process, so a panicking action panics again and the exception event
//! follows as it did), re-records every step and compares the two traces
//! record by record, ignoring only `latency`. The log must be complete from
//! the start (a JSON-lines file, or a ring that has not wrapped) and hold one
//! process (see [`crate::Tracer::records_of`]).
//!
//! Payloads are not traced (they are the machine's own type), so the caller
//! supplies them per input record.

use std::time::Duration;

use crate::clock::VirtualClock;
use crate::machine::StateMachine;
use crate::supervise::deliver;
use crate::trace::{RecordContext, TraceRecord};

/// The first place two traces differ.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Mismatch {
    /// Index into the recorded trace.
    pub index: usize,
    /// The recorded record (`None`: the replay produced more records).
    pub expected: Option<TraceRecord>,
    /// The replayed record (`None`: the replay produced fewer records).
    pub actual: Option<TraceRecord>,
}

/// The result of a replay.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ReplayReport {
    /// Inputs fed to the machine.
    pub inputs: usize,
    /// Records compared.
    pub compared: usize,
    /// The trace the replay produced.
    pub replayed: Vec<TraceRecord>,
    /// `None` when the traces match.
    pub mismatch: Option<Mismatch>,
}

impl ReplayReport {
    pub fn matches(&self) -> bool {
        self.mismatch.is_none()
    }
}

/// Why a log could not be replayed.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ReplayError {
    #[error("record {index}: machine `{machine}` has no event `{name}`")]
    UnknownEvent {
        index: usize,
        name: String,
        machine: &'static str,
    },
    #[error(
        "record {index}: the log holds process `{found}` after `{first}`; replay one process at a time"
    )]
    MixedProcesses {
        index: usize,
        first: String,
        found: String,
    },
}

/// Replay `log` into `machine` (fresh, not started), with `payload` giving
/// the payload of each input record.
pub fn replay<M: StateMachine>(
    machine: &mut M,
    log: &[TraceRecord],
    mut payload: impl FnMut(&TraceRecord) -> M::Payload,
) -> Result<ReplayReport, ReplayError> {
    if let Some(first) = log.first()
        && let Some((index, other)) = log
            .iter()
            .enumerate()
            .find(|(_, r)| r.process != first.process)
    {
        return Err(ReplayError::MixedProcesses {
            index,
            first: first.process.to_string(),
            found: other.process.to_string(),
        });
    }
    let clock = VirtualClock::new();
    let mut replayed = Vec::with_capacity(log.len());
    let mut inputs = 0;
    for (index, record) in log.iter().enumerate().filter(|(_, r)| r.chain == 0) {
        let event = match &record.event {
            None => None,
            Some(name) => {
                Some(
                    M::event_by_name(name).ok_or_else(|| ReplayError::UnknownEvent {
                        index,
                        name: name.to_string(),
                        machine: M::NAME,
                    })?,
                )
            }
        };
        clock.set(Duration::from_nanos(record.t));
        let ctx = RecordContext {
            process: &record.process,
            t: Duration::from_nanos(record.t),
            seq: record.seq,
            source: record.source,
        };
        let p = payload(record);
        inputs += 1;
        let delivery = deliver(machine, event, &p, &clock, true, &ctx, &mut replayed);
        if delivery.fault.is_some() {
            break;
        }
    }
    let n = log.len().max(replayed.len());
    let mismatch = (0..n).find_map(|index| {
        let expected = log.get(index);
        let actual = replayed.get(index);
        let same = match (expected, actual) {
            (Some(e), Some(a)) => e.behaviour() == a.behaviour() && e.t == a.t,
            _ => false,
        };
        (!same).then(|| Mismatch {
            index,
            expected: expected.cloned(),
            actual: actual.cloned(),
        })
    });
    Ok(ReplayReport {
        inputs,
        compared: n,
        replayed,
        mismatch,
    })
}
