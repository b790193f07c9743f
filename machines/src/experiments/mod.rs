//! The simulated teleoperation experiments that reproduce the thesis's
//! results (tapping, Figure 5.11's MEC trajectories, Figure 5.13's impacts,
//! the notch's Bode plot), each a pure function that returns data, plus
//! [`plots`] that writes them as PNG and JSON (`rig --experiments`).

pub mod bode;
pub mod impact;
pub mod mec;
pub mod plots;
pub mod tapping;
