//! The device traits the teleop supervisor talks to.
//!
//! Three devices, each read once per cycle and (for the arms) commanded once:
//! the master ([`MasterDevice`]: leg readings, buttons, actuator efforts), the
//! slave ([`SlaveDevice`]: joint commands and joint feedback) and the wrist
//! force/torque sensor ([`ForceTorqueSensor`]). The simulated rig implements
//! them now; a CAN backend implements the same traits over frames later.
//!
//! Every reading carries a [`Stamp`]: a sequence number the device advances
//! with each new sample and the device's time. A transport that has nothing
//! new returns the last reading again (same sequence number) or
//! [`DeviceError::NoData`]; [`SilenceMonitor`] turns either into a count of
//! silent cycles so the supervisor can enter its safe hold.

use nalgebra::{Vector3, Vector6};

/// When a sample was taken.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Stamp {
    /// Advances by one for each new sample from the device.
    pub seq: u64,
    /// Device time (s).
    pub time_s: f64,
}

/// The master's hand buttons.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub struct Buttons {
    /// Held while the operator is in control; released, the slave holds.
    pub deadman: bool,
    /// The trigger (camera-move mode, tool actions).
    pub trigger: bool,
    /// Held to move the master without moving the slave (re-indexing).
    pub reindex: bool,
}

/// One master sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MasterReading {
    pub stamp: Stamp,
    /// Leg lengths (m) from the leg encoders.
    pub legs: Vector6<f64>,
    pub buttons: Buttons,
}

/// One slave sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlaveFeedback {
    pub stamp: Stamp,
    /// Joint angles (rad).
    pub joints: Vector6<f64>,
    /// Joint rates (rad/s).
    pub rates: Vector6<f64>,
}

/// One force/torque sample, in the sensor's axes, torque about its origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WrenchReading {
    pub stamp: Stamp,
    pub force: Vector3<f64>,
    pub torque: Vector3<f64>,
}

impl WrenchReading {
    /// `(force, torque)` as one vector.
    pub fn wrench(&self) -> Vector6<f64> {
        Vector6::new(
            self.force.x,
            self.force.y,
            self.force.z,
            self.torque.x,
            self.torque.y,
            self.torque.z,
        )
    }
}

/// Which device an error concerns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum DeviceKind {
    Master,
    Slave,
    ForceSensor,
}

/// What went wrong talking to a device.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DeviceError {
    #[error("{device:?}: no new data this cycle")]
    NoData { device: DeviceKind },
    #[error("{device:?}: {what} out of range ({value})")]
    OutOfRange {
        device: DeviceKind,
        what: &'static str,
        value: f64,
    },
    #[error("{device:?}: transport error: {message}")]
    Transport { device: DeviceKind, message: String },
    #[error("{device:?}: device reports a fault: {message}")]
    Fault { device: DeviceKind, message: String },
}

/// The master arm.
pub trait MasterDevice {
    /// The latest sample.
    fn read(&mut self) -> Result<MasterReading, DeviceError>;
    /// Actuator efforts for the coming cycle (N along each leg).
    fn command_efforts(&mut self, efforts: &Vector6<f64>) -> Result<(), DeviceError>;
}

/// The slave arm.
pub trait SlaveDevice {
    /// The latest joint feedback.
    fn read(&mut self) -> Result<SlaveFeedback, DeviceError>;
    /// Joint targets for the servos (rad).
    fn command_joints(&mut self, joints: &Vector6<f64>) -> Result<(), DeviceError>;
}

/// The wrist force/torque sensor.
pub trait ForceTorqueSensor {
    /// The latest sample.
    fn read(&mut self) -> Result<WrenchReading, DeviceError>;
}

/// Counts consecutive cycles without a new sample from one device.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SilenceMonitor {
    last_seq: Option<u64>,
    /// Consecutive cycles with nothing new.
    pub silent_cycles: u32,
}

impl SilenceMonitor {
    /// Record this cycle's outcome; returns the silent-cycle count.
    pub fn observe(&mut self, seq: Option<u64>) -> u32 {
        match (seq, self.last_seq) {
            (Some(s), Some(last)) if s == last => self.silent_cycles += 1,
            (Some(s), _) => {
                self.last_seq = Some(s);
                self.silent_cycles = 0;
            }
            (None, _) => self.silent_cycles += 1,
        }
        self.silent_cycles
    }
}

/// Counts consecutive new samples of the wrist sensor that repeat the
/// previous one exactly. A live sensor's noise (several counts of the
/// map's quantum) makes even one exact repeat of all six axes rare; a run
/// of them is a stuck sensor, whose sequence counter still advances.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StuckMonitor {
    last: Option<(u64, Vector6<f64>)>,
    /// Consecutive new samples equal to the one before.
    pub repeats: u32,
}

/// New samples repeating the last before the sensor counts as stuck.
pub const STUCK_REPEATS: u32 = 10;

impl StuckMonitor {
    /// Record this cycle's sample; returns the repeat count. A sample with
    /// the last one's sequence number is silence, not a repeat.
    pub fn observe(&mut self, reading: Option<&WrenchReading>) -> u32 {
        let Some(r) = reading else {
            return self.repeats;
        };
        let now = (r.stamp.seq, r.wrench());
        match self.last {
            Some((seq, _)) if seq == now.0 => {}
            Some((_, w)) if w == now.1 => self.repeats += 1,
            _ => self.repeats = 0,
        }
        self.last = Some(now);
        self.repeats
    }

    /// Whether the sensor is stuck.
    pub fn stuck(&self) -> bool {
        self.repeats >= STUCK_REPEATS
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sensor_repeating_itself_with_a_running_counter_is_stuck() {
        let reading = |seq, f| WrenchReading {
            stamp: Stamp {
                seq,
                time_s: seq as f64 * 1e-3,
            },
            force: Vector3::new(f, 0.0, 0.0),
            torque: Vector3::zeros(),
        };
        let mut m = StuckMonitor::default();
        assert_eq!(m.observe(Some(&reading(1, 0.5))), 0);
        // Silence (same sequence number) is not a repeat.
        assert_eq!(m.observe(Some(&reading(1, 0.5))), 0);
        for k in 2..(2 + STUCK_REPEATS as u64) {
            m.observe(Some(&reading(k, 0.5)));
        }
        assert!(m.stuck());
        assert_eq!(m.observe(Some(&reading(99, 0.6))), 0);
        assert!(!m.stuck());
    }

    #[test]
    fn silence_is_counted_from_repeats_and_errors() {
        let mut m = SilenceMonitor::default();
        assert_eq!(m.observe(Some(1)), 0);
        assert_eq!(m.observe(Some(1)), 1);
        assert_eq!(m.observe(None), 2);
        assert_eq!(m.observe(Some(1)), 3);
        assert_eq!(m.observe(Some(2)), 0);
    }
}
