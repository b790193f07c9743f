//! Mailboxes and addresses: how events reach a process.
//!
//! QNX gave each supervisor a channel with `MsgSend` / `MsgReceive` /
//! `MsgReply`: the sender blocks until the receiver replies. Here a process
//! owns a bounded crossbeam channel (its mailbox); an [`Address`] is a cheap,
//! cloneable handle onto it:
//!
//! - [`Address::post`] queues an event and returns at once (QNX pulses and
//!   proxies, Libero's "send event");
//! - [`Address::request`] queues an event with a one-slot reply channel and
//!   returns a [`Pending`] handle; [`Address::send`] is `request` + wait with
//!   a timeout, the QNX `MsgSend`. The machine answers with `Reply-Ok` /
//!   `Reply-Error`.
//!
//! crossbeam-channel is used because its bounded channels are lock-free on
//! the fast path, `try_send` reports a full mailbox instead of blocking, and
//! `recv_deadline` lets a process wait for mail and its next timer at once.
//!
//! Stopping is race-free without a lock: a poster counts itself in
//! `inflight` before reading the status and out after queueing, and a process
//! that stops or faults first flips the status, then waits for `inflight` to
//! reach zero, then drains. Every queued event is therefore either dispatched
//! or refused (a send answered with an error), never silently dropped.

use std::sync::Arc;
use std::sync::atomic::{AtomicU8, AtomicU64, AtomicUsize, Ordering};
use std::time::Duration;

use crossbeam_channel::{Receiver, Sender, TryRecvError, TrySendError};
use serde::{Deserialize, Serialize};

use crate::clock::Clock;
use crate::error::SendError;
use crate::machine::Reply;
use crate::metrics::{MetricsCell, ProcessMetrics};
use crate::timer::{Timer, TimerId};

/// The answer carried back to a sender.
pub(crate) type Answer = Result<Reply, SendError>;

/// Where an event dispatched by a process came from (recorded in the trace).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Source {
    /// The machine's start (initial entry).
    Start,
    /// [`Address::post`].
    Post,
    /// [`Address::send`] / [`Address::request`].
    Send,
    /// A timer tick.
    Timer,
    /// A timer's deadline-miss event.
    Miss,
    /// The exception event the runtime raised after an action panicked.
    Exception,
    /// A chained (next or exception) event inside one dispatch.
    Chain,
}

/// A queued event.
pub(crate) struct Envelope<E, P> {
    pub event: E,
    pub payload: P,
    pub reply: Option<Sender<Answer>>,
    /// When it was queued, on the process's clock.
    pub queued_at: Duration,
}

pub(crate) enum Msg<E, P> {
    Event(Envelope<E, P>),
    /// Arm a timer at run time, counted from when it was asked for.
    Arm(TimerId, Timer<E, P>, Duration),
    Cancel(TimerId),
    /// Wakes a process blocked on an empty mailbox (shutdown).
    Wake,
}

/// The life of a process as its addresses see it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Status {
    /// Accepting and dispatching events.
    Running,
    /// Shutting down: new events are refused, queued ones drained or refused.
    Stopping,
    /// Stopped (shutdown or terminated machine).
    Stopped,
    /// An action failed or panicked with no exception event to take it.
    Faulted,
}

impl Status {
    fn from_u8(v: u8) -> Status {
        match v {
            0 => Status::Running,
            1 => Status::Stopping,
            2 => Status::Stopped,
            _ => Status::Faulted,
        }
    }
    fn as_u8(self) -> u8 {
        match self {
            Status::Running => 0,
            Status::Stopping => 1,
            Status::Stopped => 2,
            Status::Faulted => 3,
        }
    }
}

/// What a stopping process does with the events still queued.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum StopMode {
    /// Dispatch every queued event (senders get their replies), then stop.
    Drain = 0,
    /// Dispatch none: senders get `SendError::Stopped`, the refused events are
    /// listed in the shutdown report.
    Refuse = 1,
}

/// Event counts of one process; once it has stopped,
/// `accepted == dispatched + refused`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    /// Events queued into the mailbox.
    pub accepted: u64,
    /// Queued events taken and dispatched to the machine.
    pub dispatched: u64,
    /// Queued events not dispatched because the process stopped or faulted
    /// (a send among them was answered with the error).
    pub refused: u64,
    /// Posts and sends turned away at the door (full, stopped, faulted).
    pub rejected: u64,
}

/// State shared between a process and its addresses.
pub(crate) struct Shared<E, P> {
    pub name: Arc<str>,
    pub tx: Sender<Msg<E, P>>,
    pub rx: Receiver<Msg<E, P>>,
    status: AtomicU8,
    inflight: AtomicUsize,
    accepted: AtomicU64,
    pub dispatched: AtomicU64,
    pub refused: AtomicU64,
    rejected: AtomicU64,
    next_timer: AtomicU64,
    pub clock: Arc<dyn Clock>,
    pub metrics: MetricsCell,
    /// How to end when asked to stop (a `StopMode` as u8).
    stop_mode: AtomicU8,
    /// Driven by the deterministic scheduler: blocking sends are refused.
    pub simulated: bool,
}

impl<E, P> Shared<E, P> {
    pub fn new(
        name: Arc<str>,
        capacity: usize,
        clock: Arc<dyn Clock>,
        metrics: MetricsCell,
        simulated: bool,
    ) -> Self {
        let (tx, rx) = crossbeam_channel::bounded(capacity.max(1));
        Shared {
            name,
            tx,
            rx,
            status: AtomicU8::new(Status::Running.as_u8()),
            inflight: AtomicUsize::new(0),
            accepted: AtomicU64::new(0),
            dispatched: AtomicU64::new(0),
            refused: AtomicU64::new(0),
            rejected: AtomicU64::new(0),
            next_timer: AtomicU64::new(0),
            clock,
            metrics,
            stop_mode: AtomicU8::new(0),
            simulated,
        }
    }

    pub fn status(&self) -> Status {
        Status::from_u8(self.status.load(Ordering::SeqCst))
    }

    pub fn set_status(&self, status: Status) {
        self.status.store(status.as_u8(), Ordering::SeqCst);
    }

    /// Wait until no poster is between its status check and its enqueue;
    /// after this (with the status no longer `Running`) the mailbox only shrinks.
    pub fn quiesce(&self) {
        while self.inflight.load(Ordering::SeqCst) != 0 {
            std::thread::yield_now();
        }
    }

    /// Ask the process to stop: refuse new events, then drain or refuse the
    /// queued ones as `mode` says. No effect once it is no longer running.
    pub fn request_stop(&self, mode: StopMode) {
        self.stop_mode.store(mode as u8, Ordering::SeqCst);
        let _ = self.status.compare_exchange(
            Status::Running.as_u8(),
            Status::Stopping.as_u8(),
            Ordering::SeqCst,
            Ordering::SeqCst,
        );
        self.wake();
    }

    pub fn stop_mode(&self) -> StopMode {
        if self.stop_mode.load(Ordering::SeqCst) == StopMode::Drain as u8 {
            StopMode::Drain
        } else {
            StopMode::Refuse
        }
    }

    pub fn wake(&self) {
        let _ = self.tx.try_send(Msg::Wake);
    }

    pub fn counters(&self) -> Counters {
        Counters {
            accepted: self.accepted.load(Ordering::SeqCst),
            dispatched: self.dispatched.load(Ordering::SeqCst),
            refused: self.refused.load(Ordering::SeqCst),
            rejected: self.rejected.load(Ordering::SeqCst),
        }
    }

    fn error_for(&self, status: Status) -> SendError {
        let process = self.name.clone();
        match status {
            Status::Faulted => SendError::Faulted { process },
            _ => SendError::Stopped { process },
        }
    }

    /// Timer ids from `first` on are free (the process's own timers take `0..first`).
    pub fn reserve_timer_ids(&self, first: u64) {
        self.next_timer.store(first, Ordering::SeqCst);
    }

    fn enqueue(&self, envelope: Envelope<E, P>) -> Result<(), SendError> {
        self.enqueue_msg(Msg::Event(envelope))
    }

    fn enqueue_msg(&self, msg: Msg<E, P>) -> Result<(), SendError> {
        let is_event = matches!(msg, Msg::Event(_));
        self.inflight.fetch_add(1, Ordering::SeqCst);
        let result = match self.status() {
            Status::Running => match self.tx.try_send(msg) {
                Ok(()) => {
                    if is_event {
                        self.accepted.fetch_add(1, Ordering::SeqCst);
                    }
                    Ok(())
                }
                Err(TrySendError::Full(_)) => Err(SendError::Full {
                    process: self.name.clone(),
                }),
                Err(TrySendError::Disconnected(_)) => Err(SendError::Stopped {
                    process: self.name.clone(),
                }),
            },
            status => Err(self.error_for(status)),
        };
        self.inflight.fetch_sub(1, Ordering::SeqCst);
        if result.is_err() && is_event {
            self.rejected.fetch_add(1, Ordering::SeqCst);
        }
        result
    }

    /// Refuse a queued event: answer a sender with `error`.
    pub fn refuse(&self, envelope: Envelope<E, P>, error: SendError) {
        self.refused.fetch_add(1, Ordering::SeqCst);
        if let Some(reply) = envelope.reply {
            let _ = reply.try_send(Err(error));
        }
    }

    /// Refuse everything left in the mailbox (after `quiesce`), returning the
    /// refused envelopes' events for the shutdown report.
    pub fn refuse_all(&self) -> Vec<E> {
        let error = self.error_for(self.status());
        let mut events = Vec::new();
        while let Ok(msg) = self.rx.try_recv() {
            if let Msg::Event(Envelope { event, reply, .. }) = msg {
                events.push(event);
                self.refused.fetch_add(1, Ordering::SeqCst);
                if let Some(reply) = reply {
                    let _ = reply.try_send(Err(error.clone()));
                }
            }
        }
        events
    }
}

/// A handle to a process's mailbox. Cheap to clone, `Send` and `Sync` when
/// the event and payload are `Send`.
pub struct Address<E, P> {
    pub(crate) shared: Arc<Shared<E, P>>,
}

impl<E, P> Clone for Address<E, P> {
    fn clone(&self) -> Self {
        Address {
            shared: self.shared.clone(),
        }
    }
}

impl<E, P> std::fmt::Debug for Address<E, P> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Address")
            .field("process", &self.shared.name)
            .field("status", &self.status())
            .finish()
    }
}

impl<E, P> Address<E, P> {
    /// The process's name.
    pub fn name(&self) -> &str {
        &self.shared.name
    }

    /// Queue `event` and return at once (fire and forget).
    pub fn post(&self, event: E, payload: P) -> Result<(), SendError> {
        let queued_at = self.shared.clock.now();
        self.shared.enqueue(Envelope {
            event,
            payload,
            reply: None,
            queued_at,
        })
    }

    /// Queue `event` with a reply channel; the [`Pending`] handle gets the answer.
    pub fn request(&self, event: E, payload: P) -> Result<Pending, SendError> {
        let (tx, rx) = crossbeam_channel::bounded(1);
        let queued_at = self.shared.clock.now();
        self.shared.enqueue(Envelope {
            event,
            payload,
            reply: Some(tx),
            queued_at,
        })?;
        Ok(Pending {
            rx,
            process: self.shared.name.clone(),
            answer: None,
        })
    }

    /// Request/reply: queue `event` and block until the machine answers or
    /// `timeout` passes. On a process of the deterministic scheduler this
    /// returns [`SendError::WouldBlock`]; use `Sim::send` there.
    pub fn send(&self, event: E, payload: P, timeout: Duration) -> Result<Reply, SendError> {
        if self.shared.simulated {
            return Err(SendError::WouldBlock {
                process: self.shared.name.clone(),
            });
        }
        self.request(event, payload)?.wait(timeout)
    }

    /// Arm `timer` on the running process, its first tick counted from now
    /// (a watchdog, a timeout). Goes through the mailbox, so a full mailbox
    /// refuses it like an event.
    pub fn arm(&self, timer: Timer<E, P>) -> Result<TimerId, SendError> {
        let id = TimerId(self.shared.next_timer.fetch_add(1, Ordering::SeqCst));
        let at = self.shared.clock.now();
        self.shared.enqueue_msg(Msg::Arm(id, timer, at))?;
        Ok(id)
    }

    /// Disarm a timer armed with [`Address::arm`] (no effect once it has fired).
    pub fn cancel(&self, id: TimerId) -> Result<(), SendError> {
        self.shared.enqueue_msg(Msg::Cancel(id))
    }

    /// Where the process is in its life.
    pub fn status(&self) -> Status {
        self.shared.status()
    }

    /// Events waiting in the mailbox now.
    pub fn queue_len(&self) -> usize {
        self.shared.rx.len()
    }

    /// The mailbox's capacity.
    pub fn capacity(&self) -> usize {
        self.shared.rx.capacity().unwrap_or(usize::MAX)
    }

    /// Event counts so far.
    pub fn counters(&self) -> Counters {
        self.shared.counters()
    }

    /// A snapshot of the process's metrics.
    pub fn metrics(&self) -> ProcessMetrics {
        self.shared.metrics.snapshot()
    }
}

/// The reply to a request, still to come or come.
#[derive(Debug)]
pub struct Pending {
    rx: Receiver<Answer>,
    process: Arc<str>,
    answer: Option<Answer>,
}

impl Pending {
    /// The answer if it has come, without blocking.
    pub fn try_answer(&mut self) -> Option<Answer> {
        if self.answer.is_none() {
            self.answer = match self.rx.try_recv() {
                Ok(answer) => Some(answer),
                Err(TryRecvError::Empty) => None,
                // The process dropped the request without answering.
                Err(TryRecvError::Disconnected) => Some(Err(SendError::Stopped {
                    process: self.process.clone(),
                })),
            };
        }
        self.answer.clone()
    }

    /// True once the answer has come.
    pub fn is_answered(&mut self) -> bool {
        self.try_answer().is_some()
    }

    /// Block until the answer comes or `timeout` passes (wall time).
    pub fn wait(mut self, timeout: Duration) -> Answer {
        if let Some(answer) = self.answer.take() {
            return answer;
        }
        match self.rx.recv_timeout(timeout) {
            Ok(answer) => answer,
            Err(crossbeam_channel::RecvTimeoutError::Timeout) => Err(SendError::Timeout {
                process: self.process,
                after: timeout,
            }),
            Err(crossbeam_channel::RecvTimeoutError::Disconnected) => Err(SendError::Stopped {
                process: self.process,
            }),
        }
    }

    /// The process the request went to.
    pub fn process(&self) -> &str {
        &self.process
    }
}
