//! The runner: what `rig` runs, and what a run gives back.
//!
//! - [`config`]: `rig.toml`, which scenario, devices and limits;
//! - [`scenario`]: what a run looks like while it goes ([`scenario::Progress`]);
//! - [`whole_rig`]: the whole rig's processes on one executor;
//! - [`teleop_only`]: the teleop controller alone (tapping, SocketCAN, replay);
//! - `hosted` (feature `zenoh`): one host's share of several (`rig --role`);
//! - [`summary`]: a run's figures and its text summary;
//! - [`report`]: the report directory (JSON, trace, PNG plots);
//! - [`outcome`]: what every run gives back ([`outcome::Outcome`]);
//! - [`terminal`]: progress on stderr (a bar on a terminal, lines in logs);
//! - [`hooks`]: timing and hand-back hooks around the supervisors' actions;
//! - [`watch`]: a supervisor's current state on a board.

pub mod config;
pub mod hooks;
#[cfg(feature = "zenoh")]
pub mod hosted;
pub mod outcome;
pub mod report;
pub mod scenario;
pub mod summary;
pub mod teleop_only;
pub mod terminal;
pub mod watch;
pub mod whole_rig;
