//! CAN transport for the master, the slave and the force/torque sensor.
//!
//! - [`frame`]: the frame type every backend converts to and from;
//! - [`map`]: the rig's frame map (identifiers, packing, scaling, range checks),
//!   documented for people in `docs/CAN.md`;
//! - [`load`]: worst-case bus load of the map and the fastest loop it allows.

pub mod bits;
pub mod frame;
pub mod load;
pub mod map;

pub use frame::{CanFrame, FrameError};
pub use map::{Decoded, Layout, Message};
