//! The teleop controller: its supervisor (`fsm/teleop.fsm` and its actions,
//! [`supervisor`]) and what those actions talk to ([`io::RigIo`]: the
//! devices, the frame exchange and the time), and the [`recorder`] on
//! the real rig's CAN link.

pub mod io;
pub mod recorder;
pub mod supervisor;
