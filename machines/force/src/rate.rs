//! Rate-force mode: the master's displacement from its index pose commands a
//! slave velocity, for coarse motions (thesis section 3.2).
//!
//! Per channel (translation and rotation), with `r = |d|`:
//! `v = 0` for `r <= dead_band`, else `v = d/r * min(gain (r - dead_band), max)`.
//! Directions go through the same [`Alignment`] as position mode.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::alignment::Alignment;

/// Dead band, gain and saturation of one channel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateShape {
    pub dead_band: f64,
    pub gain: f64,
    pub max: f64,
}

impl RateShape {
    /// The velocity for displacement `d`.
    pub fn apply(&self, d: &Vector3<f64>) -> Vector3<f64> {
        let r = d.norm();
        if !r.is_finite() || r <= self.dead_band {
            return Vector3::zeros();
        }
        d / r * (self.gain * (r - self.dead_band)).min(self.max)
    }
}

/// The rate-mode mapping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateMode {
    /// Metres: dead band 5 mm, 5 (m/s)/m, at most 0.25 m/s by default.
    pub linear: RateShape,
    /// Radians: dead band 3 degrees, 2 (rad/s)/rad, at most 0.5 rad/s by default.
    pub angular: RateShape,
    pub alignment: Alignment,
}

impl Default for RateMode {
    fn default() -> Self {
        Self {
            linear: RateShape {
                dead_band: 0.005,
                gain: 5.0,
                max: 0.25,
            },
            angular: RateShape {
                dead_band: 3f64.to_radians(),
                gain: 2.0,
                max: 0.5,
            },
            alignment: Alignment::default(),
        }
    }
}

impl RateMode {
    /// Slave (linear, angular) velocity in slave axes for the master pose
    /// `master` relative to the index pose `origin`.
    pub fn velocity(
        &self,
        master: &Isometry3<f64>,
        origin: &Isometry3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let d = master.translation.vector - origin.translation.vector;
        let w = (master.rotation * origin.rotation.inverse()).scaled_axis();
        (
            self.alignment.to_slave(&self.linear.apply(&d)),
            self.alignment.to_slave(&self.angular.apply(&w)),
        )
    }

    /// The slave pose after moving at `(v, w)` for `dt` seconds.
    pub fn integrate(
        pose: &Isometry3<f64>,
        v: &Vector3<f64>,
        w: &Vector3<f64>,
        dt: f64,
    ) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::from(pose.translation.vector + v * dt),
            UnitQuaternion::from_scaled_axis(w * dt) * pose.rotation,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn dead_band_gain_and_saturation() {
        let m = RateMode::default();
        let origin = Isometry3::identity();
        let at = |x: f64| {
            m.velocity(&Isometry3::translation(x, 0.0, 0.0), &origin)
                .0
                .x
        };
        assert_eq!(at(0.004), 0.0);
        assert_eq!(at(-0.005), 0.0);
        assert_relative_eq!(at(0.015), 5.0 * 0.010, epsilon = 1e-12);
        assert_relative_eq!(at(-0.015), -0.05, epsilon = 1e-12);
        assert_relative_eq!(at(0.2), 0.25, epsilon = 1e-12);
        assert_relative_eq!(at(-0.2), -0.25, epsilon = 1e-12);
        // Monotone between dead band and saturation.
        let mut last = 0.0;
        for k in 0..100 {
            let v = at(0.001 * f64::from(k));
            assert!(v >= last);
            last = v;
        }
    }

    #[test]
    fn rotation_channel_and_alignment() {
        let m = RateMode {
            alignment: Alignment::direct(std::f64::consts::FRAC_PI_2),
            ..RateMode::default()
        };
        let origin = Isometry3::identity();
        let (v, _) = m.velocity(&Isometry3::translation(0.1, 0.0, 0.0), &origin);
        // Rightwards on the master is +y at a slave turned by 90 degrees.
        assert_relative_eq!(v, Vector3::new(0.0, 0.25, 0.0), epsilon = 1e-12);
        let tilt = Isometry3::rotation(Vector3::new(0.0, 0.0, 0.01));
        assert_eq!(m.velocity(&tilt, &origin).1, Vector3::zeros());
        let nan = Isometry3::translation(f64::NAN, 0.0, 0.0);
        assert_eq!(m.velocity(&nan, &origin).0, Vector3::zeros());
    }
}
