//! The rig's supervisors: the `.fsm` machines under `fsm/`, their actions (thin
//! glue into the numerical crates and the drivers), and the runner the `rig`
//! binary drives.
//!
//! - [`teleop`], [`tracker`], [`view`], [`calibrate`]: the supervisors;
//! - [`wiring`]: the rig's processes and links; [`dialogs`]: their `.fsm`
//!   files as compiled in;
//! - [`world`]: the simulated side (workcell layout, operator, devices, truth);
//! - [`run`]: the one runner, its outcome, summary, report and `rig.toml`;
//! - [`faults`]: faults injected into the simulated drivers and cameras, and
//!   the table of the supervisors' reactions; [`soak`]: hours of the whole rig;
//! - [`figures`]: every figure the docs quote, and the command that makes it;
//! - [`experiments`]: the thesis's teleoperation experiments (tapping, MEC,
//!   impact, Bode) as pure functions and their plots.

pub mod calibrate;
pub mod dialogs;
pub mod experiments;
pub mod faults;
pub mod figures;
pub mod run;
pub mod soak;
pub mod teleop;
pub mod tracker;
pub mod view;
pub mod wiring;
pub mod world;
