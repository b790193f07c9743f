//! A process: a machine, its actions (owned by the machine), a bounded
//! mailbox and its timers, and the loop body both executors share.
//!
//! [`Process`] describes one; an executor ([`crate::Threads`] or
//! [`crate::Sim`]) takes it and gives back its [`Address`]. The executor only
//! decides *when* the process runs; *what* a run does (take a tick or a
//! message, dispatch it under supervision, trace, measure, answer) is
//! `Core`, identical for both, so both give the same results for the same
//! inputs.

use std::sync::Arc;
use std::time::Duration;

use crossbeam_channel::Sender;

use crate::clock::Clock;
use crate::error::SendError;
use crate::machine::StateMachine;
use crate::mailbox::{Address, Answer, Counters, Envelope, Msg, Shared, Source, Status, StopMode};
use crate::metrics::{MetricsCell, ProcessMetrics, record};
use crate::realtime::RealTime;
use crate::supervise::{FaultReason, Notice, deliver};
use crate::timer::{Timer, TimerStats, Timers};
use crate::trace::{RecordContext, Tracer};

/// The default mailbox capacity.
pub const DEFAULT_CAPACITY: usize = 1024;

/// A process to be run by an executor.
pub struct Process<M: StateMachine> {
    pub(crate) name: Arc<str>,
    pub(crate) machine: M,
    pub(crate) start_payload: M::Payload,
    pub(crate) capacity: usize,
    pub(crate) timers: Vec<Timer<M::Event, M::Payload>>,
    pub(crate) tracer: Option<Tracer>,
    pub(crate) realtime: Option<RealTime>,
}

impl<M: StateMachine> Process<M> {
    /// A process named `name` running `machine`, started with `start_payload`.
    pub fn new(name: impl Into<Arc<str>>, machine: M, start_payload: M::Payload) -> Self {
        Process {
            name: name.into(),
            machine,
            start_payload,
            capacity: DEFAULT_CAPACITY,
            timers: Vec::new(),
            tracer: None,
            realtime: None,
        }
    }

    /// The mailbox's capacity (at least 1).
    pub fn capacity(mut self, capacity: usize) -> Self {
        self.capacity = capacity.max(1);
        self
    }

    /// Arm `timer` when the process starts.
    pub fn timer(mut self, timer: Timer<M::Event, M::Payload>) -> Self {
        self.timers.push(timer);
        self
    }

    /// Record every dispatch into `tracer`.
    pub fn tracer(mut self, tracer: &Tracer) -> Self {
        self.tracer = Some(tracer.clone());
        self
    }

    /// Ask for real-time scheduling of the process's thread (threads executor
    /// only; the deterministic scheduler ignores it).
    pub fn realtime(mut self, realtime: RealTime) -> Self {
        self.realtime = Some(realtime);
        self
    }
}

/// How a process ended, from [`crate::Threads::shutdown`] or [`crate::Sim::shutdown`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ShutdownReport {
    pub process: Arc<str>,
    /// `Stopped` or `Faulted`.
    pub status: Status,
    /// Queued events dispatched while stopping (`StopMode::Drain`).
    pub drained: u64,
    /// Queued events not dispatched (refused while stopping, or after a
    /// fault or termination), by name, in queue order.
    pub refused: Vec<String>,
    /// Final counts: `accepted == dispatched + refused`.
    pub counters: Counters,
}

/// The loop body of one process, shared by both executors.
pub(crate) struct Core<M: StateMachine> {
    machine: M,
    start_payload: Option<M::Payload>,
    timers: Timers<M::Event, M::Payload>,
    pub(crate) shared: Arc<Shared<M::Event, M::Payload>>,
    tracer: Option<Tracer>,
    supervisor: Sender<Notice>,
    seq: u64,
    drained: u64,
    refused: Vec<String>,
    pub(crate) realtime: Option<RealTime>,
}

impl<M> Core<M>
where
    M: StateMachine,
    M::Payload: Clone,
{
    pub fn new(
        process: Process<M>,
        clock: Arc<dyn Clock>,
        simulated: bool,
        supervisor: Sender<Notice>,
    ) -> (Self, Address<M::Event, M::Payload>) {
        let stats = process
            .timers
            .iter()
            .map(|t| TimerStats {
                event: t.event.to_string(),
                ..TimerStats::default()
            })
            .collect();
        let metrics = MetricsCell::new(ProcessMetrics::new(stats));
        let shared = Arc::new(Shared::new(
            process.name,
            process.capacity,
            clock,
            metrics,
            simulated,
        ));
        shared.reserve_timer_ids(process.timers.len() as u64);
        let core = Core {
            machine: process.machine,
            start_payload: Some(process.start_payload),
            timers: Timers::new(process.timers),
            shared: shared.clone(),
            tracer: process.tracer,
            supervisor,
            seq: 0,
            drained: 0,
            refused: Vec::new(),
            realtime: process.realtime,
        };
        (core, Address { shared })
    }

    pub fn status(&self) -> Status {
        self.shared.status()
    }

    pub fn is_running(&self) -> bool {
        self.status() == Status::Running
    }

    pub fn next_due(&self) -> Option<Duration> {
        if self.is_running() {
            self.timers.next_due()
        } else {
            None
        }
    }

    /// Start the machine and arm the timers.
    pub fn start(&mut self) {
        let Some(payload) = self.start_payload.take() else {
            return;
        };
        let now = self.shared.clock.now();
        self.timers.arm(now);
        self.run(None, &payload, Source::Start, None, now);
    }

    /// Dispatch one due timer tick (and its miss event); false when none is due.
    pub fn fire_due(&mut self, now: Duration) -> bool {
        if !self.is_running() {
            return false;
        }
        let Some(fire) = self.timers.take_due(now) else {
            return false;
        };
        {
            let mut metrics = self.shared.metrics.lock();
            record(&mut metrics.timer_lateness, fire.lateness);
            let stats = match fire.stats {
                Some(i) => metrics.timers.get_mut(i),
                None => Some(&mut metrics.armed_timers),
            };
            if let Some(stats) = stats {
                stats.fired += 1;
                stats.misses += u64::from(fire.missed);
                stats.skipped += fire.skipped;
            }
        }
        self.run(Some(fire.event), &fire.payload, Source::Timer, None, now);
        if let Some(miss) = fire.miss_event
            && self.is_running()
        {
            let now = self.shared.clock.now();
            self.run(Some(miss), &fire.payload, Source::Miss, None, now);
        }
        true
    }

    /// Dispatch one event from the mailbox without blocking; false when empty.
    pub fn take_one(&mut self) -> bool {
        match self.shared.rx.try_recv() {
            Ok(msg) => {
                self.handle(msg);
                true
            }
            Err(_) => false,
        }
    }

    /// Dispatch a message taken from the mailbox.
    pub fn handle(&mut self, msg: Msg<M::Event, M::Payload>) {
        let envelope = match msg {
            Msg::Event(envelope) => envelope,
            Msg::Arm(id, timer, at) => {
                if self.is_running() {
                    self.timers.add(id, timer, at);
                }
                return;
            }
            Msg::Cancel(id) => {
                self.timers.cancel(id);
                return;
            }
            Msg::Wake => return,
        };
        if self.status() == Status::Faulted {
            let error = SendError::Faulted {
                process: self.shared.name.clone(),
            };
            self.refused.push(envelope.event.to_string());
            self.shared.refuse(envelope, error);
            return;
        }
        let Envelope {
            event,
            payload,
            reply,
            queued_at,
        } = envelope;
        let now = self.shared.clock.now();
        {
            let mut metrics = self.shared.metrics.lock();
            record(&mut metrics.queue_latency, now.saturating_sub(queued_at));
            metrics
                .queue_depth
                .saturating_record(u64::try_from(self.shared.rx.len()).unwrap_or(u64::MAX));
        }
        let source = if reply.is_some() {
            Source::Send
        } else {
            Source::Post
        };
        self.shared
            .dispatched
            .fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        if self.status() == Status::Stopping {
            self.drained += 1;
        }
        self.run(Some(event), &payload, source, reply, now);
    }

    /// Deliver one event with supervision, then trace, measure, answer, and
    /// move to the fault or stopped state when the dispatch says so.
    fn run(
        &mut self,
        event: Option<M::Event>,
        payload: &M::Payload,
        source: Source,
        reply: Option<Sender<Answer>>,
        now: Duration,
    ) {
        let keep = self.tracer.is_some();
        let mut records = Vec::new();
        let ctx = RecordContext {
            process: &self.shared.name,
            t: now,
            seq: self.seq,
            source,
        };
        self.seq += 1;
        let delivery = deliver(
            &mut self.machine,
            event,
            payload,
            &*self.shared.clock,
            keep,
            &ctx,
            &mut records,
        );
        if let Some(tracer) = &self.tracer {
            tracer.push_all(records);
        }
        {
            let mut metrics = self.shared.metrics.lock();
            record(&mut metrics.dispatch_latency, delivery.latency);
            let panicked = matches!(
                delivery.fault.as_ref().map(|f| &f.reason),
                Some(FaultReason::Panic(_))
            );
            metrics.panics += u64::from(delivery.recovered.is_some() || panicked);
        }
        if let Some(reply) = reply {
            // The sender may have timed out and gone: nothing to do then.
            let _ = reply.try_send(delivery.answer);
        }
        if let Some(panic) = delivery.recovered {
            let _ = self.supervisor.send(Notice::Recovered {
                process: self.shared.name.clone(),
                event: event.map(|e| e.to_string()),
                panic,
            });
        }
        if let Some(fault) = delivery.fault {
            self.shared.set_status(Status::Faulted);
            let _ = self.supervisor.send(Notice::Faulted(fault));
            self.refuse_rest();
        } else if self.machine.is_terminated() && self.status() != Status::Stopped {
            self.shared.set_status(Status::Stopped);
            let _ = self.supervisor.send(Notice::Terminated {
                process: self.shared.name.clone(),
            });
            self.refuse_rest();
        }
    }

    fn refuse_rest(&mut self) {
        self.shared.quiesce();
        let refused = self.shared.refuse_all();
        self.refused.extend(refused.iter().map(|e| e.to_string()));
    }

    /// End the process: after a stop request drain or refuse what is queued
    /// (as the request's mode says), and report.
    pub fn finish(&mut self) -> ShutdownReport {
        if self.status() == Status::Stopping {
            self.shared.quiesce();
            match self.shared.stop_mode() {
                StopMode::Drain => while self.take_one() {},
                StopMode::Refuse => {}
            }
            self.refuse_rest();
            if self.status() == Status::Stopping {
                self.shared.set_status(Status::Stopped);
            }
        } else {
            self.refuse_rest();
        }
        if let Some(tracer) = &self.tracer {
            let _ = tracer.flush();
        }
        ShutdownReport {
            process: self.shared.name.clone(),
            status: self.status(),
            drained: self.drained,
            refused: std::mem::take(&mut self.refused),
            counters: self.shared.counters(),
        }
    }
}
