//! Rig drivers: the device traits the supervisors use ([`devices`]), the
//! simulated rig behind them ([`sim`]), the faults injected into both
//! ([`faults`]), and the CAN transport ([`can`], owned
//! by the CAN work) that carries the real rig's frames and, in simulation, the
//! simulated devices' frames.

pub mod can;
pub mod devices;
pub mod faults;
pub mod sim;

pub use devices::{
    Buttons, DeviceError, DeviceKind, ForceTorqueSensor, MasterDevice, MasterReading,
    SilenceMonitor, SlaveDevice, SlaveFeedback, Stamp, StuckMonitor, WrenchReading,
};
