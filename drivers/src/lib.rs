//! Rig drivers: the device traits the supervisors use, the simulated rig behind
//! them, and the CAN transport ([`can`], owned by the CAN work) that carries the
//! real rig's frames and, in simulation, the simulated devices' frames.

pub mod can;
