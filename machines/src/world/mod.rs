//! The simulated world of the whole rig: what the cameras see and the arms
//! touch, and the person at the master.
//!
//! - [`layout`]: the workcell's geometry (peg, block and hole, cameras, contact);
//! - [`devices`]: the simulated devices, directly or on a virtual CAN bus;
//! - [`io`]: the whole rig's devices with the hand and truth boards;
//! - [`operator`]: the model operator's settings and the hand-to-master mapping;
//! - [`display`]: what the web viewer is given.

pub mod devices;
pub mod display;
pub mod io;
pub mod layout;
pub mod operator;
