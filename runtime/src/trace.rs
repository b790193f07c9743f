//! Tracing: one record per dispatched step, to a ring buffer and optionally a
//! JSON-lines file.
//!
//! A record is the `fsm sim --json` record (`event`, `from`, `to`, `actions`,
//! `outcome`, `raised`, `message`) plus where and when: `t` (nanoseconds on
//! the process's clock when the dispatch began), `process`, `seq` (the
//! process's dispatch count), `chain` (0 for the event taken from the mailbox
//! or a timer, 1.. for the next and exception events it caused), `source`,
//! `reply`, and `latency` (nanoseconds the step took; 0 on a virtual clock).
//! The records come from the machine's own [`Trace`] hook, so the runtime adds
//! no bookkeeping to generated code.

use std::borrow::Cow;
use std::collections::VecDeque;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use serde::{Deserialize, Serialize};

use crate::clock::{Clock, to_nanos};
use crate::machine::{Outcome, Reply, Step, Trace};
use crate::mailbox::Source;

/// A name in a record: borrowed from the machine when recorded, owned when read back.
pub type Name = Cow<'static, str>;

/// One dispatched step.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct TraceRecord {
    /// Nanoseconds on the process's clock when the dispatch began.
    pub t: u64,
    pub process: Arc<str>,
    /// The process's dispatch number (the start is 0).
    pub seq: u64,
    /// 0 for the dispatched event's own step, 1.. for chained events.
    pub chain: u32,
    pub source: Source,
    /// `None` for the init step.
    pub event: Option<Name>,
    /// `None` for the init step.
    pub from: Option<Name>,
    pub to: Name,
    pub actions: Vec<Name>,
    /// `fsm sim` outcome, or `panic` when an action panicked mid-step.
    pub outcome: Name,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub raised: Option<Name>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub message: Option<Name>,
    /// `ok` / `error` when this step ran `Reply-Ok` / `Reply-Error`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reply: Option<Name>,
    /// Nanoseconds the step took.
    pub latency: u64,
}

impl TraceRecord {
    /// The record without `t` and `latency`: what must match between two runs
    /// of the same inputs on different executors or clocks.
    pub fn behaviour(&self) -> TraceRecord {
        TraceRecord {
            t: 0,
            latency: 0,
            ..self.clone()
        }
    }

    /// The record as one JSON line (no newline).
    pub fn to_json(&self) -> String {
        // Serialising plain strings and integers cannot fail.
        serde_json::to_string(self).unwrap_or_default()
    }
}

/// Read a JSON-lines trace (as written by [`Tracer::with_jsonl`]).
pub fn read_jsonl(text: &str) -> Result<Vec<TraceRecord>, TraceReadError> {
    text.lines()
        .enumerate()
        .filter(|(_, line)| !line.trim().is_empty())
        .map(|(i, line)| {
            serde_json::from_str(line).map_err(|e| TraceReadError {
                line: i + 1,
                message: e.to_string(),
            })
        })
        .collect()
}

/// A line of a JSON-lines trace that is not a record.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("trace line {line}: {message}")]
pub struct TraceReadError {
    pub line: usize,
    pub message: String,
}

struct Inner {
    ring: VecDeque<TraceRecord>,
    capacity: usize,
    total: u64,
    file: Option<BufWriter<File>>,
    io_error: Option<String>,
}

/// A shared trace sink: a ring buffer of the latest records, and optionally a
/// JSON-lines file of all of them. Clones share the sink; give the same
/// tracer to several processes for one interleaved trace.
#[derive(Clone)]
pub struct Tracer {
    inner: Arc<Mutex<Inner>>,
}

impl std::fmt::Debug for Tracer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let inner = self.lock();
        f.debug_struct("Tracer")
            .field("capacity", &inner.capacity)
            .field("total", &inner.total)
            .finish()
    }
}

impl Tracer {
    /// A ring buffer keeping the latest `capacity` records.
    pub fn ring(capacity: usize) -> Self {
        Tracer {
            inner: Arc::new(Mutex::new(Inner {
                ring: VecDeque::with_capacity(capacity.min(1 << 16)),
                capacity,
                total: 0,
                file: None,
                io_error: None,
            })),
        }
    }

    /// A ring buffer plus every record appended to `path` as JSON lines.
    pub fn with_jsonl(capacity: usize, path: impl AsRef<Path>) -> io::Result<Self> {
        let file = File::create(path)?;
        let tracer = Tracer::ring(capacity);
        tracer.lock().file = Some(BufWriter::new(file));
        Ok(tracer)
    }

    fn lock(&self) -> MutexGuard<'_, Inner> {
        // A panic while holding the lock cannot leave the ring inconsistent.
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    pub(crate) fn push_all(&self, records: impl IntoIterator<Item = TraceRecord>) {
        let mut inner = self.lock();
        for record in records {
            inner.total += 1;
            if let Some(file) = inner.file.as_mut() {
                let line = record.to_json();
                if let Err(e) = writeln!(file, "{line}") {
                    inner.io_error.get_or_insert(e.to_string());
                }
            }
            if inner.capacity == 0 {
                continue;
            }
            if inner.ring.len() == inner.capacity {
                inner.ring.pop_front();
            }
            inner.ring.push_back(record);
        }
    }

    /// The records in the ring, oldest first.
    pub fn records(&self) -> Vec<TraceRecord> {
        self.lock().ring.iter().cloned().collect()
    }

    /// The records in the ring of one process, oldest first.
    pub fn records_of(&self, process: &str) -> Vec<TraceRecord> {
        self.lock()
            .ring
            .iter()
            .filter(|r| &*r.process == process)
            .cloned()
            .collect()
    }

    /// The records after the first `seen` ever recorded that the ring still
    /// holds, oldest first, and the total so far: pass that total back next
    /// time to read only what is new (a live display polling the trace).
    pub fn records_after(&self, seen: u64) -> (Vec<TraceRecord>, u64) {
        let inner = self.lock();
        let first = inner.total - inner.ring.len() as u64;
        let skip = usize::try_from(seen.saturating_sub(first)).unwrap_or(usize::MAX);
        let skip = skip.min(inner.ring.len());
        (inner.ring.range(skip..).cloned().collect(), inner.total)
    }

    /// Records seen in total (the ring keeps the latest `capacity`).
    pub fn total(&self) -> u64 {
        self.lock().total
    }

    /// Flush the JSON-lines file; reports the first write error seen so far.
    pub fn flush(&self) -> io::Result<()> {
        let mut inner = self.lock();
        if let Some(e) = inner.io_error.clone() {
            return Err(io::Error::other(e));
        }
        match inner.file.as_mut() {
            Some(file) => file.flush(),
            None => Ok(()),
        }
    }
}

/// What the machine's [`Trace`] hook collected for one dispatch.
pub(crate) struct Collector<'c> {
    clock: &'c dyn Clock,
    keep: bool,
    actions: Vec<&'static str>,
    pub steps: Vec<CollectedStep>,
    /// The first step's event name (kept even when not tracing, for errors).
    pub first_event: Option<&'static str>,
    last_mark: Duration,
}

pub(crate) struct CollectedStep {
    pub step: Step,
    pub actions: Vec<&'static str>,
    pub latency: Duration,
}

impl<'c> Collector<'c> {
    pub fn new(clock: &'c dyn Clock, keep: bool, started: Duration) -> Self {
        Collector {
            clock,
            keep,
            actions: Vec::new(),
            steps: Vec::new(),
            first_event: None,
            last_mark: started,
        }
    }

    /// The actions reported since the last step (a step cut short by a panic).
    pub fn take_pending_actions(&mut self) -> Vec<&'static str> {
        std::mem::take(&mut self.actions)
    }

    pub fn since_mark(&mut self) -> Duration {
        let now = self.clock.now();
        let d = now.saturating_sub(self.last_mark);
        self.last_mark = now;
        d
    }
}

impl Trace for Collector<'_> {
    fn action(&mut self, name: &'static str) {
        if self.keep {
            self.actions.push(name);
        }
    }

    fn step(&mut self, step: &Step) {
        if self.first_event.is_none() {
            self.first_event = step.event;
        }
        if self.keep {
            let latency = self.since_mark();
            self.steps.push(CollectedStep {
                step: *step,
                actions: std::mem::take(&mut self.actions),
                latency,
            });
        }
    }
}

/// Where a batch of collected steps is recorded.
#[derive(Clone, Copy)]
pub(crate) struct RecordContext<'a> {
    pub process: &'a Arc<str>,
    pub t: Duration,
    pub seq: u64,
    pub source: Source,
}

pub(crate) fn reply_name(reply: Reply) -> &'static str {
    match reply {
        Reply::Ok => "ok",
        Reply::Error => "error",
    }
}

/// Turn collected steps into records. The dispatch's reply is put on the
/// step that ran a `Reply-*` action, else on the last step.
pub(crate) fn to_records(
    ctx: &RecordContext<'_>,
    first_chain: u32,
    steps: Vec<CollectedStep>,
    reply: Option<Reply>,
) -> Vec<TraceRecord> {
    let replied_at = reply.map(|_| {
        steps
            .iter()
            .rposition(|s| {
                s.actions.iter().any(|a| {
                    a.eq_ignore_ascii_case("reply-ok") || a.eq_ignore_ascii_case("reply-error")
                })
            })
            .unwrap_or(steps.len().saturating_sub(1))
    });
    steps
        .into_iter()
        .enumerate()
        .map(|(i, s)| {
            let (raised, message) = match s.step.outcome {
                Outcome::Exception { raised } => (Some(Cow::Borrowed(raised)), None),
                Outcome::Error { message } => (None, Some(Cow::Borrowed(message))),
                _ => (None, None),
            };
            TraceRecord {
                t: to_nanos(ctx.t),
                process: ctx.process.clone(),
                seq: ctx.seq,
                chain: first_chain.saturating_add(u32::try_from(i).unwrap_or(u32::MAX)),
                source: if i == 0 { ctx.source } else { Source::Chain },
                event: s.step.event.map(Cow::Borrowed),
                from: s.step.from.map(Cow::Borrowed),
                to: Cow::Borrowed(s.step.to),
                actions: s.actions.into_iter().map(Cow::Borrowed).collect(),
                outcome: Cow::Borrowed(s.step.outcome.as_str()),
                raised,
                message,
                reply: match (replied_at, reply) {
                    (Some(at), Some(r)) if at == i => Some(Cow::Borrowed(reply_name(r))),
                    _ => None,
                },
                latency: to_nanos(s.latency),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(seq: u64) -> TraceRecord {
        TraceRecord {
            t: seq,
            process: Arc::from("p"),
            seq,
            chain: 0,
            source: Source::Post,
            event: Some(Cow::Borrowed("E")),
            from: Some(Cow::Borrowed("A")),
            to: Cow::Borrowed("B"),
            actions: Vec::new(),
            outcome: Cow::Borrowed("transition"),
            raised: None,
            message: None,
            reply: None,
            latency: 0,
        }
    }

    #[test]
    fn records_after_reads_only_what_is_new_and_what_the_ring_kept() {
        let tracer = Tracer::ring(4);
        tracer.push_all((0..3).map(record));
        let (first, seen) = tracer.records_after(0);
        assert_eq!((first.len(), seen), (3, 3));
        tracer.push_all((3..5).map(record));
        let (next, seen) = tracer.records_after(seen);
        assert_eq!(next.iter().map(|r| r.seq).collect::<Vec<_>>(), [3, 4]);
        assert_eq!(seen, 5);
        assert!(tracer.records_after(seen).0.is_empty());
        // Fallen out of the ring: only what it still holds (1..5).
        let (all, _) = tracer.records_after(0);
        assert_eq!(all.first().map(|r| r.seq), Some(1));
    }
}
