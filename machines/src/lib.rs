//! The rig's supervisors: the `.fsm` machines under `fsm/`, their actions (thin
//! glue into the numerical crates and the drivers), and the scenarios the `rig`
//! binary runs.

pub mod calibrate;
pub mod figures;
pub mod rig;
pub mod teleop;
pub mod tracker;
pub mod view;
pub mod wiring;
pub mod workcell;
