//! The event runtime the supervisors run on.
//!
//! The thesis ran each supervisor as a QNX process: receive-blocked until an
//! event arrived, talking by Send/Receive/Reply, timer and device events as
//! proxies, bulk data in shared memory. This crate is the modern equivalent,
//! small and measured:
//!
//! | QNX (thesis)                      | here                                             |
//! |-----------------------------------|--------------------------------------------------|
//! | process + channel                 | [`Process`]: machine + actions + bounded mailbox |
//! | `MsgSend` / `MsgReceive` / `MsgReply` | [`Address::send`] / mailbox / `Reply-Ok`, `Reply-Error` |
//! | pulse, proxy                      | [`Address::post`], [`Timer`] ticks               |
//! | shared memory                     | [`board()`]: one writer, many readers              |
//! | one process per supervisor        | [`Threads`]: one OS thread per process           |
//! | (none)                            | [`Sim`]: deterministic scheduler, virtual clock  |
//!
//! # Design
//!
//! - [`machine`] is the contract generated machines implement ([`StateMachine`]);
//!   it needs no `std`. Everything else is behind the `std` feature (default).
//! - A [`Process`] is a machine (which owns its actions), a bounded mailbox,
//!   its timers and optionally a tracer. An executor runs it: [`Threads`]
//!   gives each process an OS thread that sleeps until mail or its next timer
//!   (the rig); [`Sim`] steps all processes on one thread on a
//!   [`VirtualClock`] (tests, simulation). Both run the same loop body, so a
//!   process sees the same events in the same order under either.
//! - Mailboxes are crossbeam-channel bounded channels ([`mailbox`] says why):
//!   [`Address::post`] is fire and forget, [`Address::send`] is request/reply
//!   with a timeout, [`Address::request`] gives a [`Pending`] reply handle. The
//!   machine's `Reply-Ok` / `Reply-Error` answer; everything else is a
//!   [`SendError`] value: a full mailbox, a stopped or faulted process, a
//!   timeout, an unhandled event, a missing reply. Nothing hangs or panics.
//! - [`Timer`]s (periodic, drift-free; one-shot; also armed at run time with
//!   [`Address::arm`]) are delivered as events; late ticks are counted as
//!   deadline misses and can raise a miss event ([`timer`]).
//! - Panicking actions are caught ([`supervise`]): the machine's `Exception`
//!   event takes them, or the process faults and its supervisor is told
//!   ([`Notice`]); other processes carry on. Shutdown ([`StopMode`]) drains
//!   or refuses, and reports, every queued event.
//! - [`board()`]s share latest values (poses, forces, images) between
//!   processes: one writer, lock-free readers, never a torn value (arc-swap).
//! - Every dispatched step can be traced ([`Tracer`], [`TraceRecord`]: the
//!   `fsm sim --json` record plus time, process and latency) to a ring and a
//!   JSON-lines file, and a trace replayed into a fresh machine ([`replay()`]).
//! - Metrics per process ([`ProcessMetrics`], HdrHistogram): queue depth,
//!   post-to-dispatch and dispatch latency, timer lateness, misses.
//! - [`Executor`] holds either executor, picked at run time
//!   ([`ExecutorKind`]), so wiring code is written once for both.
//! - [`realtime`]: SCHED_FIFO and `mlockall` when permitted, a warning and
//!   normal scheduling otherwise.
//! - Across hosts, processes are meant to talk over existing middleware
//!   (zenoh, BRIEF section 6); this crate has no wire protocol of its own.
//!
//! # Example: the deterministic scheduler
//!
//! ```
//! # #[cfg(feature = "std")] {
//! use std::time::Duration;
//! use runtime::testing::{Demo, DemoEvent, Probe};
//! use runtime::{Process, Reply, SendError, Sim, StopMode, Timer};
//!
//! // `Demo` is a hand-written `StateMachine`; `machine!("x.fsm")` generates them.
//! let probe = Probe::default();
//! let mut sim = Sim::new();
//! let demo = sim.add(
//!     Process::<Demo>::new("demo", Demo::new(probe.clone()), 0)
//!         .timer(Timer::every(Duration::from_millis(1), DemoEvent::Tick, 0)),
//! );
//! sim.run_for(Duration::from_secs(1));
//! assert_eq!(probe.ticks(), 1000);
//!
//! // Request/reply: `Reply-Ok` / `Reply-Error` answer; an unhandled event is an error.
//! let timeout = Duration::from_millis(5);
//! assert_eq!(sim.send(&demo, DemoEvent::Check, 2, timeout), Ok(Reply::Ok));
//! assert_eq!(sim.send(&demo, DemoEvent::Check, 3, timeout), Ok(Reply::Error));
//! assert!(matches!(
//!     sim.send(&demo, DemoEvent::Bogus, 0, timeout),
//!     Err(SendError::Unhandled { .. })
//! ));
//!
//! demo.post(DemoEvent::Toggle, 0).unwrap();
//! let reports = sim.shutdown(StopMode::Drain);
//! assert_eq!(reports[0].drained, 1);
//! # }
//! ```
//!
//! # Example: threads and a board
//!
//! ```
//! # #[cfg(feature = "std")] {
//! use std::time::Duration;
//! use runtime::testing::{Demo, DemoEvent};
//! use runtime::{board, Process, Reply, StopMode, Threads};
//!
//! let mut rig = Threads::new();
//! let supervisor = rig.notices();
//! let arm = rig.spawn(Process::<Demo>::new("arm", Demo::default(), 0)).unwrap();
//! assert_eq!(arm.send(DemoEvent::Get, 0, Duration::from_secs(1)), Ok(Reply::Ok));
//!
//! let (mut pose_out, pose_in) = board([0.0f64; 6]);
//! pose_out.publish([0.1, 0.2, 0.3, 0.0, 0.0, 0.0]);
//! assert_eq!(pose_in.get()[2], 0.3);
//!
//! for report in rig.shutdown(StopMode::Drain) {
//!     assert!(report.refused.is_empty());
//! }
//! assert!(supervisor.try_recv().is_err(), "no faults");
//! # }
//! ```
#![cfg_attr(not(feature = "std"), no_std)]

pub mod machine;

#[cfg(feature = "std")]
pub mod board;
#[cfg(feature = "std")]
pub mod clock;
#[cfg(feature = "std")]
pub mod error;
#[cfg(feature = "std")]
pub mod executor;
#[cfg(feature = "std")]
pub mod mailbox;
#[cfg(feature = "std")]
pub mod metrics;
#[cfg(feature = "std")]
pub mod process;
#[cfg(feature = "std")]
pub mod realtime;
#[cfg(feature = "std")]
pub mod replay;
#[cfg(feature = "std")]
pub mod sim;
#[cfg(feature = "std")]
pub mod supervise;
#[cfg(feature = "std")]
pub mod testing;
#[cfg(feature = "std")]
pub mod threads;
#[cfg(feature = "std")]
pub mod timer;
#[cfg(feature = "std")]
pub mod trace;

pub use machine::{
    ActionError, ActionResult, Ctx, Dispatched, Outcome, Reply, StateMachine, Step, Trace,
};

#[cfg(feature = "std")]
pub use {
    board::{BoardReader, BoardWriter, Mirror, Stamped, board},
    clock::{Clock, SystemClock, VirtualClock},
    error::SendError,
    executor::{Executor, ExecutorKind},
    mailbox::{Address, Counters, Pending, Source, Status, StopMode},
    metrics::ProcessMetrics,
    process::{Process, ShutdownReport},
    realtime::{RealTime, RealTimeReport},
    replay::{Mismatch, ReplayError, ReplayReport, replay},
    sim::Sim,
    supervise::{Fault, FaultReason, Notice},
    threads::Threads,
    timer::{Repeat, Timer, TimerId, TimerStats},
    trace::{TraceReadError, TraceRecord, Tracer, read_jsonl},
};
