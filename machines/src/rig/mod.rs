//! The rig: the supervisors wired to the devices, the default scenario the
//! `rig` binary runs, and its report.
//!
//! - [`config`]: `rig.toml`, which devices to drive and the limits;
//! - [`io`]: what the actions talk to ([`io::RigIo`]), and the simulated rig
//!   on a virtual CAN bus;
//! - [`teleop`]: `fsm/teleop.fsm` and its actions;
//! - [`scenario`]: the default run on the runtime's deterministic scheduler;
//! - [`report`]: the summary, JSON figures, trace and PNG plots of a run.

pub mod config;
pub mod io;
pub mod report;
pub mod scenario;
pub mod teleop;
