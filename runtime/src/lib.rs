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
//! | shared memory                     | [`board`]: one writer, many readers              |
//! | one process per supervisor        | [`Threads`]: one OS thread per process           |
//! | (none)                            | [`Sim`]: deterministic scheduler, virtual clock  |
//!
//! - [`machine`] is the contract generated machines implement ([`StateMachine`]);
//!   it needs no `std`. Everything else is behind the `std` feature (default).
//! - A [`Process`] is run by an executor: [`Threads`] (the rig) or [`Sim`]
//!   (tests and simulation). Both share the same loop body, so the same
//!   inputs give the same dispatches, in the same order, per process.
//! - Failures are values ([`SendError`]): a full mailbox, a stopped or faulted
//!   process, a timeout, an unhandled event, a missing reply.
//! - Panicking actions are caught ([`supervise`]): the machine's `Exception`
//!   event takes them, or the process faults and the supervisor is told
//!   ([`Notice`]); other processes carry on.
//! - Every dispatched step can be traced ([`Tracer`], [`TraceRecord`]) and the
//!   trace replayed ([`replay()`]); metrics are HdrHistograms ([`ProcessMetrics`]).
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
#![cfg_attr(not(feature = "std"), no_std)]

pub mod machine;

#[cfg(feature = "std")]
pub mod board;
#[cfg(feature = "std")]
pub mod clock;
#[cfg(feature = "std")]
pub mod error;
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
    board::{BoardReader, BoardWriter, Stamped, board},
    clock::{Clock, SystemClock, VirtualClock},
    error::SendError,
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
