//! CAN transport for the master, the slave and the force/torque sensor.
//!
//! - [`frame`]: the frame type every backend converts to and from;
//! - [`map`]: the rig's frame map (identifiers, packing, scaling, range checks),
//!   documented for people in `docs/CAN.md`;
//! - [`load`]: worst-case bus load of the map and the fastest loop it allows;
//! - [`bus`]: the [`CanBus`] trait and the in-process [`VirtualBus`] (broadcast,
//!   loss, delay and error injection);
//! - [`candump`]: candump `-l` logs of a run and their replay;
//! - [`link`]: frames to messages per cycle, with every fault counted;
//! - [`devices`]: the device traits over CAN ([`CanLink`], the controller's end);
//! - [`sim_nodes`]: the simulated rig's devices as bus nodes;
//! - `socket` (feature `socketcan`): the real rig's SocketCAN interfaces.

pub mod bits;
pub mod bus;
pub mod candump;
pub mod devices;
pub mod frame;
pub mod link;
pub mod load;
pub mod map;
pub mod sim_nodes;
#[cfg(feature = "socketcan")]
pub mod socket;

pub use bus::{BusError, CanBus, Faults, NodeCounts, Received, VirtualBus, VirtualNode};
pub use devices::CanLink;
pub use frame::{CanFrame, FrameError};
pub use link::{LinkCounters, LinkEvent, LinkMonitor};
pub use map::{Decoded, Kind, Layout, Message};
pub use sim_nodes::SimCanDevices;
