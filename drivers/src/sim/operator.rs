//! Scripted operator motions: where the operator's hand means the master
//! handle to be (relative to the master's home) and which buttons it holds.

use std::f64::consts::PI;

use nalgebra::{Isometry3, Vector3};

use crate::devices::Buttons;

/// A scripted motion.
#[derive(Debug, Clone, PartialEq)]
pub enum OperatorScript {
    /// Hold the handle at home with the deadman pressed.
    Hold,
    /// Tap: from `height` above home, dip `depth` below home, `taps` times,
    /// one every `period_s`, each dip a raised cosine lasting `dip_s`.
    Tapping {
        height: f64,
        depth: f64,
        period_s: f64,
        dip_s: f64,
        taps: usize,
    },
    /// Reach from home to `to` along a minimum-jerk path in `duration_s`,
    /// starting at `start_s`, then stop and hold.
    ReachAndStop {
        to: Vector3<f64>,
        start_s: f64,
        duration_s: f64,
    },
    /// Hold the handle at `pose` (relative to home): position and
    /// orientation, as a model operator's hand commands it.
    HoldAt { pose: Isometry3<f64> },
}

/// What the operator does at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OperatorIntent {
    /// Intended handle pose relative to home.
    pub pose: Isometry3<f64>,
    pub buttons: Buttons,
}

impl OperatorScript {
    /// The intent at time `t` (s); the deadman is pressed from 20 ms on.
    pub fn intent(&self, t: f64) -> OperatorIntent {
        let buttons = Buttons {
            deadman: t >= 0.02,
            trigger: false,
            reindex: false,
        };
        let offset = match self {
            OperatorScript::HoldAt { pose } => {
                return OperatorIntent {
                    pose: *pose,
                    buttons,
                };
            }
            OperatorScript::Hold => Vector3::zeros(),
            OperatorScript::Tapping {
                height,
                depth,
                period_s,
                dip_s,
                taps,
            } => {
                let k = (t / period_s).floor();
                let phase = t - k * period_s;
                let dipping = k >= 0.0 && (k as usize) < *taps && phase < *dip_s;
                let s = if dipping {
                    0.5 * (1.0 - (2.0 * PI * phase / dip_s).cos())
                } else {
                    0.0
                };
                Vector3::new(0.0, 0.0, height - s * (height + depth))
            }
            OperatorScript::ReachAndStop {
                to,
                start_s,
                duration_s,
            } => {
                let u = ((t - start_s) / duration_s).clamp(0.0, 1.0);
                let s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
                to * s
            }
        };
        OperatorIntent {
            pose: Isometry3::translation(offset.x, offset.y, offset.z),
            buttons,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reach_and_stop_ends_at_its_target() {
        let s = OperatorScript::ReachAndStop {
            to: Vector3::new(0.03, 0.0, -0.02),
            start_s: 0.5,
            duration_s: 1.0,
        };
        assert_eq!(s.intent(0.0).pose.translation.vector, Vector3::zeros());
        assert!(
            (s.intent(2.0).pose.translation.vector - Vector3::new(0.03, 0.0, -0.02)).norm() < 1e-12
        );
        assert!(!s.intent(0.0).buttons.deadman && s.intent(0.1).buttons.deadman);
    }

    #[test]
    fn tapping_dips_below_home_then_returns() {
        let s = OperatorScript::Tapping {
            height: 0.01,
            depth: 0.005,
            period_s: 1.0,
            dip_s: 0.4,
            taps: 2,
        };
        assert!((s.intent(0.2).pose.translation.z + 0.005).abs() < 1e-12);
        assert!((s.intent(0.6).pose.translation.z - 0.01).abs() < 1e-12);
        assert!((s.intent(2.2).pose.translation.z - 0.01).abs() < 1e-12);
    }
}
