//! The rig's executor: one OS thread per process.
//!
//! Each thread is receive-blocked, as a QNX supervisor was in `MsgReceive`:
//! it sleeps in `recv_deadline` on its mailbox until mail arrives or its next
//! timer is due, dispatches, and sleeps again. Due ticks go before mail, one
//! at a time. A panic is caught inside the thread (see
//! [`crate::supervise`]), so no process can take another down.

use std::sync::Arc;
use std::thread::JoinHandle;

use crossbeam_channel::{Receiver, RecvTimeoutError, Sender};

use crate::clock::{Clock, SystemClock};
use crate::machine::StateMachine;
use crate::mailbox::{Address, Shared, Status, StopMode};
use crate::process::{Core, Process, ShutdownReport};
use crate::realtime;
use crate::supervise::Notice;

/// A set of processes, each on its own thread, on the system clock.
pub struct Threads {
    clock: SystemClock,
    notices: (Sender<Notice>, Receiver<Notice>),
    running: Vec<Box<dyn Running>>,
}

/// A spawned process, type-erased so one executor holds many machines.
trait Running: Send {
    fn request_stop(&self, mode: StopMode);
    fn join(self: Box<Self>) -> ShutdownReport;
}

struct Spawned<E, P> {
    shared: Arc<Shared<E, P>>,
    handle: JoinHandle<ShutdownReport>,
}

impl<E: std::fmt::Display + Send + 'static, P: Send + 'static> Running for Spawned<E, P> {
    fn request_stop(&self, mode: StopMode) {
        self.shared.request_stop(mode);
    }

    fn join(self: Box<Self>) -> ShutdownReport {
        let shared = self.shared;
        self.handle.join().unwrap_or_else(|_| {
            // Only a bug in the runtime itself (not in an action) gets here.
            shared.set_status(Status::Faulted);
            shared.quiesce();
            let refused = shared.refuse_all().iter().map(|e| e.to_string()).collect();
            ShutdownReport {
                process: shared.name.clone(),
                status: Status::Faulted,
                drained: 0,
                refused,
                counters: shared.counters(),
            }
        })
    }
}

impl Default for Threads {
    fn default() -> Self {
        Self::new()
    }
}

impl Threads {
    /// An executor with no processes yet.
    pub fn new() -> Self {
        Threads {
            clock: SystemClock::new(),
            notices: crossbeam_channel::unbounded(),
            running: Vec::new(),
        }
    }

    /// The clock every process of this executor reads.
    pub fn clock(&self) -> SystemClock {
        self.clock
    }

    /// The supervisor's channel: faults, recovered panics, terminations.
    pub fn notices(&self) -> Receiver<Notice> {
        self.notices.1.clone()
    }

    /// Start `process` on a new thread named after it.
    pub fn spawn<M>(
        &mut self,
        process: Process<M>,
    ) -> std::io::Result<Address<M::Event, M::Payload>>
    where
        M: StateMachine + Send + 'static,
        M::Event: Send,
        M::Payload: Clone + Send + 'static,
    {
        let clock = self.clock;
        let name = process.name.to_string();
        let (core, address) = Core::new(process, Arc::new(clock), false, self.notices.0.clone());
        let shared = address.shared.clone();
        let handle = std::thread::Builder::new()
            .name(name)
            .spawn(move || run(core, clock))?;
        self.running.push(Box::new(Spawned { shared, handle }));
        Ok(address)
    }

    /// Stop every process (`mode` says what happens to queued events), wait
    /// for the threads, and report each process in spawn order.
    pub fn shutdown(mut self, mode: StopMode) -> Vec<ShutdownReport> {
        self.stop_all(mode)
    }

    fn stop_all(&mut self, mode: StopMode) -> Vec<ShutdownReport> {
        for p in &self.running {
            p.request_stop(mode);
        }
        self.running.drain(..).map(|p| p.join()).collect()
    }
}

impl Drop for Threads {
    fn drop(&mut self) {
        self.stop_all(StopMode::Refuse);
    }
}

/// The thread body of one process.
fn run<M>(mut core: Core<M>, clock: SystemClock) -> ShutdownReport
where
    M: StateMachine,
    M::Payload: Clone,
{
    if let Some(rt) = core.realtime {
        realtime::apply_and_warn(&rt, &core.shared.name);
    }
    core.start();
    while core.is_running() {
        if core.fire_due(clock.now()) {
            continue;
        }
        let msg = match core.next_due() {
            Some(due) => core.shared.rx.recv_deadline(clock.instant_at(due)),
            None => core
                .shared
                .rx
                .recv()
                .map_err(|_| RecvTimeoutError::Disconnected),
        };
        if let Ok(msg) = msg {
            core.handle(msg);
        }
    }
    core.finish()
}
