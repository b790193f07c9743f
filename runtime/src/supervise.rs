//! Supervision: what happens when an action fails or panics.
//!
//! Libero dialogs name an `Exception` event for failed actions; the generated
//! machine already raises it when an action returns an error. The runtime adds
//! the other half: every dispatch runs inside `catch_unwind`, and
//!
//! - a panic in an action is turned into the machine's exception event
//!   ([`StateMachine::exception_event`]) when it has one, dispatched with the
//!   same payload (the supervisor is told with [`Notice::Recovered`]);
//! - a panic with no exception event (or a second failure while handling it),
//!   and a dispatch that ends in an error the machine could not take
//!   ([`Dispatched::error`]), move the process to its fault state: its queued
//!   events are refused, its senders answered [`SendError::Faulted`], and its
//!   supervisor gets [`Notice::Faulted`]. Other processes never notice: each
//!   runs on its own thread or is skipped by the scheduler.
//!
//! `deliver` is shared by the processes and by replay, so a replay meets a
//! panic exactly as the original run did.

use std::any::Any;
use std::borrow::Cow;
use std::panic::{self, AssertUnwindSafe};
use std::sync::Arc;
use std::time::Duration;

use crate::clock::{Clock, to_nanos};
use crate::error::SendError;
use crate::machine::{Dispatched, Outcome, Reply, StateMachine};
use crate::mailbox::{Answer, Source};
use crate::trace::{Collector, RecordContext, TraceRecord, to_records};

/// Why a process faulted.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum FaultReason {
    /// An action panicked and the machine has no exception event (or its
    /// handling failed too).
    Panic(String),
    /// The dispatch ended in an error the machine could not take (a failed
    /// action with no `Exception` event, a runaway event loop, ...).
    Failed(&'static str),
}

impl std::fmt::Display for FaultReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FaultReason::Panic(m) => write!(f, "action panicked: {m}"),
            FaultReason::Failed(m) => write!(f, "dispatch failed: {m}"),
        }
    }
}

/// A process moved to its fault state.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Fault {
    pub process: Arc<str>,
    /// The event being dispatched (`None`: the start).
    pub event: Option<String>,
    /// The machine's state after the failure.
    pub state: String,
    pub reason: FaultReason,
}

/// What a supervisor is told.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Notice {
    /// The process faulted and dispatches nothing more.
    Faulted(Fault),
    /// An action panicked and the machine's exception event took it.
    Recovered {
        process: Arc<str>,
        event: Option<String>,
        panic: String,
    },
    /// The machine ran `Terminate-The-Program`; the process has stopped.
    Terminated { process: Arc<str> },
}

/// Run `f`, turning a panic into its message.
pub(crate) fn guarded<R>(f: impl FnOnce() -> R) -> Result<R, String> {
    panic::catch_unwind(AssertUnwindSafe(f)).map_err(|p| panic_message(&*p))
}

fn panic_message(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&'static str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic with a non-string payload".to_string()
    }
}

/// The outcome of delivering one event (or the start) to a machine.
pub(crate) struct Delivery {
    /// The answer for a sender.
    pub answer: Answer,
    /// Set when the process must fault.
    pub fault: Option<Fault>,
    /// Set when a panic was taken by the exception event.
    pub recovered: Option<String>,
    /// How long the machine took, on the clock.
    pub latency: Duration,
}

/// Dispatch `event` (`None`: start the machine) with supervision, appending
/// the trace records to `records` when `keep`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn deliver<M: StateMachine>(
    machine: &mut M,
    event: Option<M::Event>,
    payload: &M::Payload,
    clock: &dyn Clock,
    keep: bool,
    ctx: &RecordContext<'_>,
    records: &mut Vec<TraceRecord>,
) -> Delivery {
    let started = clock.now();
    let mut collector = Collector::new(clock, keep, started);
    let run = guarded(|| match event {
        Some(e) => machine.dispatch(e, payload, &mut collector),
        None => machine.start(payload, &mut collector),
    });
    let event_name = || {
        collector
            .first_event
            .map(str::to_string)
            .or_else(|| event.map(|e| e.to_string()))
    };
    let process = ctx.process;
    let fault = |machine: &M, event: Option<String>, reason| Fault {
        process: process.clone(),
        event,
        state: machine.state().to_string(),
        reason,
    };
    let faulted = || {
        Err(SendError::Faulted {
            process: process.clone(),
        })
    };

    let (answer, fault_value, recovered) = match run {
        Ok(dispatched) => {
            let name = event_name();
            let steps = std::mem::take(&mut collector.steps);
            records.extend(to_records(ctx, 0, steps, dispatched.reply));
            match dispatched.error {
                Some(message) => (
                    faulted(),
                    Some(fault(machine, name, FaultReason::Failed(message))),
                    None,
                ),
                None => (answer_of(machine, process, &dispatched, name), None, None),
            }
        }
        Err(panic) => {
            let name = event_name();
            let steps = std::mem::take(&mut collector.steps);
            let done = u32::try_from(steps.len()).unwrap_or(u32::MAX);
            records.extend(to_records(ctx, 0, steps, None));
            if keep {
                let state: Cow<'static, str> = Cow::Owned(machine.state().to_string());
                records.push(TraceRecord {
                    t: to_nanos(ctx.t),
                    process: process.clone(),
                    seq: ctx.seq,
                    chain: done,
                    source: if done == 0 { ctx.source } else { Source::Chain },
                    event: name.clone().map(Cow::Owned),
                    from: Some(state.clone()),
                    to: state,
                    actions: collector
                        .take_pending_actions()
                        .into_iter()
                        .map(Cow::Borrowed)
                        .collect(),
                    outcome: Cow::Borrowed("panic"),
                    raised: None,
                    message: Some(Cow::Owned(panic.clone())),
                    reply: None,
                    latency: to_nanos(collector.since_mark()),
                });
            }
            match M::exception_event() {
                Some(exception) => {
                    let mut second = Collector::new(clock, keep, clock.now());
                    let handled = guarded(|| machine.dispatch(exception, payload, &mut second));
                    let ctx2 = RecordContext {
                        source: Source::Exception,
                        ..*ctx
                    };
                    match handled {
                        Ok(d) if d.error.is_none() => {
                            let steps = std::mem::take(&mut second.steps);
                            records.extend(to_records(&ctx2, done + 1, steps, d.reply));
                            (answer_of(machine, process, &d, name), None, Some(panic))
                        }
                        Ok(d) => {
                            let steps = std::mem::take(&mut second.steps);
                            records.extend(to_records(&ctx2, done + 1, steps, d.reply));
                            (
                                faulted(),
                                Some(fault(machine, name, FaultReason::Panic(panic))),
                                None,
                            )
                        }
                        Err(second_panic) => (
                            faulted(),
                            Some(fault(
                                machine,
                                name,
                                FaultReason::Panic(format!(
                                    "{panic}; then the exception event panicked: {second_panic}"
                                )),
                            )),
                            None,
                        ),
                    }
                }
                None => (
                    faulted(),
                    Some(fault(machine, name, FaultReason::Panic(panic))),
                    None,
                ),
            }
        }
    };
    Delivery {
        answer,
        fault: fault_value,
        recovered,
        latency: clock.now().saturating_sub(started),
    }
}

/// The answer to a sender after a dispatch that did not fail.
fn answer_of<M: StateMachine>(
    machine: &M,
    process: &Arc<str>,
    dispatched: &Dispatched,
    event: Option<String>,
) -> Answer {
    let event = event.unwrap_or_default();
    match (dispatched.reply, dispatched.outcome) {
        (Some(reply @ (Reply::Ok | Reply::Error)), _) => Ok(reply),
        (None, Outcome::Unhandled) => Err(SendError::Unhandled {
            process: process.clone(),
            event,
            state: machine.state().to_string(),
        }),
        (None, _) => Err(SendError::NoReply {
            process: process.clone(),
            event,
        }),
    }
}
