//! The deterministic executor: every process stepped by one thread on a
//! virtual clock.
//!
//! One step does exactly one thing, chosen by fixed rules so the same inputs
//! always give the same run:
//!
//! 1. a timer tick due now, processes in the order they were added;
//! 2. else one message, processes taken round-robin in that order;
//! 3. else the clock jumps to the earliest due tick.
//!
//! Within a process this is the order the threads executor uses (due ticks
//! before mail, mail in queue order), so a machine sees the same events either
//! way; only the interleaving *between* processes, which no process can
//! observe but through its mail, is fixed here and free there.
//!
//! A blocking `send` would never return on a single thread, so
//! [`Address::send`] answers `WouldBlock` here; [`Sim::send`] queues the
//! request and runs the scheduler until it is answered or its timeout passes
//! in virtual time, and [`Address::request`] gives a [`crate::Pending`]
//! handle an action can poll.

use std::sync::Arc;
use std::time::Duration;

use crossbeam_channel::{Receiver, Sender};

use crate::clock::{Clock, VirtualClock};
use crate::error::SendError;
use crate::machine::{Reply, StateMachine};
use crate::mailbox::{Address, StopMode};
use crate::process::{Core, Process, ShutdownReport};
use crate::supervise::Notice;

/// A process as the scheduler sees it, type-erased.
trait Driven {
    fn next_due(&self) -> Option<Duration>;
    fn fire_due(&mut self, now: Duration) -> bool;
    fn take_one(&mut self) -> bool;
    fn stop(&mut self, mode: StopMode) -> ShutdownReport;
}

impl<M> Driven for Core<M>
where
    M: StateMachine,
    M::Payload: Clone,
{
    fn next_due(&self) -> Option<Duration> {
        Core::next_due(self)
    }
    fn fire_due(&mut self, now: Duration) -> bool {
        Core::fire_due(self, now)
    }
    fn take_one(&mut self) -> bool {
        self.is_running() && Core::take_one(self)
    }
    fn stop(&mut self, mode: StopMode) -> ShutdownReport {
        self.shared.request_stop(mode);
        self.finish()
    }
}

/// A deterministic scheduler on a virtual clock.
pub struct Sim {
    clock: VirtualClock,
    notices: (Sender<Notice>, Receiver<Notice>),
    processes: Vec<Box<dyn Driven>>,
    next_mail: usize,
    steps: u64,
}

impl Default for Sim {
    fn default() -> Self {
        Self::new()
    }
}

impl Sim {
    /// A scheduler at virtual time zero with no processes.
    pub fn new() -> Self {
        Sim {
            clock: VirtualClock::new(),
            notices: crossbeam_channel::unbounded(),
            processes: Vec::new(),
            next_mail: 0,
            steps: 0,
        }
    }

    /// The virtual clock (clones share it).
    pub fn clock(&self) -> VirtualClock {
        self.clock.clone()
    }

    /// Virtual time now.
    pub fn now(&self) -> Duration {
        self.clock.now()
    }

    /// Steps taken so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The supervisor's channel: faults, recovered panics, terminations.
    pub fn notices(&self) -> Receiver<Notice> {
        self.notices.1.clone()
    }

    /// Add `process` and start its machine now (at the current virtual time).
    pub fn add<M>(&mut self, process: Process<M>) -> Address<M::Event, M::Payload>
    where
        M: StateMachine + 'static,
        M::Payload: Clone + 'static,
    {
        let (mut core, address) = Core::new(
            process,
            Arc::new(self.clock.clone()),
            true,
            self.notices.0.clone(),
        );
        core.start();
        self.processes.push(Box::new(core));
        address
    }

    /// Take one step, never moving the clock past `limit`. False when there
    /// is nothing to do up to `limit`.
    pub fn step_until(&mut self, limit: Duration) -> bool {
        let now = self.clock.now();
        if now <= limit {
            for p in &mut self.processes {
                if p.fire_due(now) {
                    self.steps += 1;
                    return true;
                }
            }
        }
        let n = self.processes.len();
        for i in 0..n {
            let k = (self.next_mail + i) % n;
            if self.processes[k].take_one() {
                self.next_mail = (k + 1) % n;
                self.steps += 1;
                return true;
            }
        }
        match self.processes.iter().filter_map(|p| p.next_due()).min() {
            Some(due) if due <= limit && due > now => {
                self.clock.set(due);
                true
            }
            _ => false,
        }
    }

    /// Run until nothing is left to do at or before `t`, then set the clock to `t`.
    pub fn run_until(&mut self, t: Duration) {
        while self.step_until(t) {}
        self.clock.set(t);
    }

    /// Run for `d` of virtual time.
    pub fn run_for(&mut self, d: Duration) {
        let t = self.now() + d;
        self.run_until(t);
    }

    /// Dispatch every queued message and due tick without moving the clock.
    pub fn settle(&mut self) {
        let now = self.now();
        while self.step_until(now) {}
    }

    /// Request/reply on the virtual clock: queue the request, then run the
    /// scheduler until the machine answers or `timeout` of virtual time passes.
    pub fn send<E, P>(
        &mut self,
        to: &Address<E, P>,
        event: E,
        payload: P,
        timeout: Duration,
    ) -> Result<Reply, SendError> {
        let mut pending = to.request(event, payload)?;
        let limit = self.now() + timeout;
        loop {
            if let Some(answer) = pending.try_answer() {
                return answer;
            }
            if !self.step_until(limit) {
                break;
            }
        }
        if let Some(answer) = pending.try_answer() {
            return answer;
        }
        self.clock.set(limit);
        Err(SendError::Timeout {
            process: to.shared.name.clone(),
            after: timeout,
        })
    }

    /// Stop every process (`mode` says what happens to queued events) and
    /// report each in the order they were added.
    pub fn shutdown(mut self, mode: StopMode) -> Vec<ShutdownReport> {
        self.processes.iter_mut().map(|p| p.stop(mode)).collect()
    }
}
