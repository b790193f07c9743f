//! The checks that send the teleop supervisor to its safe hold, as a pure
//! function of one cycle's readings: a device silent for 3 cycles, a wrist
//! force above its limit, a joint command outside the joint limits, or a
//! non-finite value anywhere. The supervisor turns a [`Fault`] into its
//! fault event; the hold itself is "command the joints where they are".

use drivers::SilenceMonitor;
use kinematics::{JointLimits, Joints};
use nalgebra::Vector6;

/// Why the controller must hold.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Fault {
    MasterSilent { cycles: u32 },
    SlaveSilent { cycles: u32 },
    SensorSilent { cycles: u32 },
    ForceLimit { force: f64, limit: f64 },
    JointLimit { joint: usize, value: f64 },
    NotFinite { what: &'static str },
}

/// Limits and the silence counters carried between cycles.
#[derive(Debug, Clone, PartialEq)]
pub struct SafetyMonitor {
    pub silent_limit: u32,
    pub force_limit: f64,
    pub limits: JointLimits,
    master: SilenceMonitor,
    slave: SilenceMonitor,
    sensor: SilenceMonitor,
}

/// The sequence numbers seen this cycle (`None`: the read failed).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sequences {
    pub master: Option<u64>,
    pub slave: Option<u64>,
    pub sensor: Option<u64>,
}

impl SafetyMonitor {
    /// Hold after 3 silent cycles or 150 N at the wrist, within the Puma's limits.
    pub fn new(limits: JointLimits) -> Self {
        Self {
            silent_limit: 3,
            force_limit: 150.0,
            limits,
            master: SilenceMonitor::default(),
            slave: SilenceMonitor::default(),
            sensor: SilenceMonitor::default(),
        }
    }

    /// Check one cycle; the first fault found, if any.
    pub fn check(
        &mut self,
        seq: Sequences,
        wrench: &Vector6<f64>,
        joint_command: &Joints,
    ) -> Option<Fault> {
        let m = self.master.observe(seq.master);
        let s = self.slave.observe(seq.slave);
        let f = self.sensor.observe(seq.sensor);
        if m >= self.silent_limit {
            return Some(Fault::MasterSilent { cycles: m });
        }
        if s >= self.silent_limit {
            return Some(Fault::SlaveSilent { cycles: s });
        }
        if f >= self.silent_limit {
            return Some(Fault::SensorSilent { cycles: f });
        }
        if wrench.iter().any(|v| !v.is_finite()) {
            return Some(Fault::NotFinite {
                what: "wrist wrench",
            });
        }
        let force = wrench.fixed_rows::<3>(0).norm();
        if force > self.force_limit {
            return Some(Fault::ForceLimit {
                force,
                limit: self.force_limit,
            });
        }
        if joint_command.iter().any(|v| !v.is_finite()) {
            return Some(Fault::NotFinite {
                what: "joint command",
            });
        }
        match self.limits.check(joint_command) {
            Err(kinematics::KinematicsError::JointLimit { joint, value, .. }) => {
                Some(Fault::JointLimit { joint, value })
            }
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seqs(k: u64) -> Sequences {
        Sequences {
            master: Some(k),
            slave: Some(k),
            sensor: Some(k),
        }
    }

    #[test]
    fn three_silent_cycles_force_and_joint_limits_fault() {
        let mut s = SafetyMonitor::new(JointLimits::puma560());
        let q = Joints::zeros();
        let w = Vector6::zeros();
        assert_eq!(s.check(seqs(1), &w, &q), None);
        // The master repeats its sequence number: faults on the third repeat.
        assert_eq!(
            s.check(
                Sequences {
                    master: Some(1),
                    ..seqs(2)
                },
                &w,
                &q
            ),
            None
        );
        assert_eq!(
            s.check(
                Sequences {
                    master: None,
                    ..seqs(3)
                },
                &w,
                &q
            ),
            None
        );
        assert_eq!(
            s.check(
                Sequences {
                    master: Some(1),
                    ..seqs(4)
                },
                &w,
                &q
            ),
            Some(Fault::MasterSilent { cycles: 3 })
        );

        let mut s = SafetyMonitor::new(JointLimits::puma560());
        let big = Vector6::new(0.0, 0.0, 200.0, 0.0, 0.0, 0.0);
        assert!(matches!(
            s.check(seqs(1), &big, &q),
            Some(Fault::ForceLimit { .. })
        ));
        let mut out = q;
        out[4] = 2.5;
        assert_eq!(
            s.check(seqs(2), &w, &out),
            Some(Fault::JointLimit {
                joint: 4,
                value: 2.5
            })
        );
        let nan = Vector6::repeat(f64::NAN);
        assert_eq!(
            s.check(seqs(3), &nan, &q),
            Some(Fault::NotFinite {
                what: "wrist wrench"
            })
        );
    }
}
