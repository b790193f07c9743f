//! Display filtering of tracked poses (thesis section 6.3.2).
//!
//! Poses reach the display at the tracker's frame rate (25 Hz), corrupted by
//! measurement noise that is white up to `f_c` = 12.5 Hz. Before display each
//! object's pose passes a single-pole low-pass filter `1 / (1 + tau s)`,
//! separate from the tracker's own Kalman filter. The filter is specified by
//! the brick-wall bandwidth `B` of the filtered noise,
//!
//! ```text
//! B = atan(2 pi f_c tau) / (2 pi tau),
//! ```
//!
//! which [`tau_for_bandwidth`] inverts. The Tustin (bilinear) transform with
//! `alpha = T / (2 tau)` gives the update
//!
//! ```text
//! v_t = (1 - alpha)/(1 + alpha) v_{t-1} + alpha/(1 + alpha) (p_t + p_{t-1}).
//! ```
//!
//! The update is a weighted mean of `v_{t-1}`, `p_t` and `p_{t-1}` with
//! weights summing to one, so rotations are filtered on SO(3) as geodesic
//! means (two slerps), never component-wise: the output is always a rotation.

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use std::f64::consts::PI;

/// The default display bandwidth, Hz (the operator's interaction frequency).
pub const DEFAULT_BANDWIDTH_HZ: f64 = 2.5;

/// Why a filter could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FilterError {
    #[error("bandwidth {0} Hz must be positive and finite")]
    BadBandwidth(f64),
    #[error("noise cut-off {0} Hz must be positive and finite")]
    BadCutoff(f64),
    #[error("sample period {0} s must be positive and finite")]
    BadPeriod(f64),
}

/// The equivalent brick-wall noise bandwidth (Hz) of the filter with time
/// constant `tau` (s) on white noise band-limited at `fc` (Hz).
pub fn bandwidth_for_tau(tau: f64, fc: f64) -> f64 {
    if tau <= 0.0 {
        return fc;
    }
    (2.0 * PI * fc * tau).atan() / (2.0 * PI * tau)
}

/// The time constant giving brick-wall bandwidth `b` on noise band-limited at
/// `fc`. `B(tau)` falls monotonically from `fc` (no filter) towards zero, so a
/// bandwidth at or above `fc` means no filtering: `tau = 0`.
pub fn tau_for_bandwidth(b: f64, fc: f64) -> Result<f64, FilterError> {
    if !(b.is_finite() && b > 0.0) {
        return Err(FilterError::BadBandwidth(b));
    }
    if !(fc.is_finite() && fc > 0.0) {
        return Err(FilterError::BadCutoff(fc));
    }
    if b >= fc {
        return Ok(0.0);
    }
    // B(tau) < 1 / (4 tau) for every tau > 0, so tau < 1 / (4 b) brackets it.
    let (mut lo, mut hi) = (0.0_f64, 1.0 / (4.0 * b));
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if bandwidth_for_tau(mid, fc) > b {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// Tustin coefficients `(c_prev_out, c_in)` of the single-pole filter:
/// `v_t = c_prev_out v_{t-1} + c_in (p_t + p_{t-1})`.
fn coefficients(tau: f64, period: f64) -> (f64, f64) {
    if tau <= 0.0 {
        return (0.0, 0.5);
    }
    let alpha = period / (2.0 * tau);
    ((1.0 - alpha) / (1.0 + alpha), alpha / (1.0 + alpha))
}

/// The single-pole Tustin low-pass filter for one scalar.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tustin {
    c_out: f64,
    c_in: f64,
    prev_in: Option<f64>,
    prev_out: f64,
}

impl Tustin {
    /// Time constant `tau` (s, 0 for none) at sample period `period` (s).
    pub fn new(tau: f64, period: f64) -> Result<Self, FilterError> {
        if !(period.is_finite() && period > 0.0) {
            return Err(FilterError::BadPeriod(period));
        }
        let (c_out, c_in) = coefficients(tau.max(0.0), period);
        Ok(Tustin {
            c_out,
            c_in,
            prev_in: None,
            prev_out: 0.0,
        })
    }

    /// One sample in, one out. The first sample initialises the filter at rest
    /// on it (no start-up transient from zero).
    pub fn step(&mut self, x: f64) -> f64 {
        let prev_in = *self.prev_in.get_or_insert_with(|| {
            self.prev_out = x;
            x
        });
        let y = self.c_out * self.prev_out + self.c_in * (x + prev_in);
        self.prev_in = Some(x);
        self.prev_out = y;
        y
    }
}

/// The display filter for one object's pose: positions by [`Tustin`],
/// orientations by the same weights as geodesic means on SO(3).
#[derive(Clone, Debug, PartialEq)]
pub struct PoseFilter {
    c_out: f64,
    c_in: f64,
    prev_in: Option<Isometry3<f64>>,
    prev_out: Isometry3<f64>,
}

/// `a` moved a fraction `t` of the way to `b` along the shortest geodesic.
/// A half-turn apart is still defined: its axis is the quaternion's vector part.
fn geodesic(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>, t: f64) -> UnitQuaternion<f64> {
    match (a.inverse() * b).axis_angle() {
        Some((axis, angle)) => a * UnitQuaternion::from_axis_angle(&axis, angle * t),
        // No axis: `a` and `b` are the same rotation.
        None => *a,
    }
}

impl PoseFilter {
    /// A filter of display bandwidth `bandwidth` (Hz) for poses sampled every
    /// `period` seconds, with noise band-limited at the Nyquist rate.
    pub fn from_bandwidth(bandwidth: f64, period: f64) -> Result<Self, FilterError> {
        if !(period.is_finite() && period > 0.0) {
            return Err(FilterError::BadPeriod(period));
        }
        let tau = tau_for_bandwidth(bandwidth, 0.5 / period)?;
        Ok(Self::from_tau(tau, period))
    }

    /// A filter of time constant `tau` (s, 0 for none).
    pub fn from_tau(tau: f64, period: f64) -> Self {
        let (c_out, c_in) = coefficients(tau.max(0.0), period);
        PoseFilter {
            c_out,
            c_in,
            prev_in: None,
            prev_out: Isometry3::identity(),
        }
    }

    /// One measured pose in, the pose to display out.
    pub fn step(&mut self, pose: &Isometry3<f64>) -> Isometry3<f64> {
        let prev_in = *self.prev_in.get_or_insert_with(|| {
            self.prev_out = *pose;
            *pose
        });
        let t = self.c_out * self.prev_out.translation.vector
            + self.c_in * (pose.translation.vector + prev_in.translation.vector);
        // Weighted mean of (v_prev, p, p_prev) with weights (c_out, c_in, c_in):
        // the mean of p and p_prev, then a step from v_prev towards it.
        let mid = geodesic(&prev_in.rotation, &pose.rotation, 0.5);
        let r = geodesic(&self.prev_out.rotation, &mid, 2.0 * self.c_in);
        let out = Isometry3::from_parts(Translation3::from(t), r);
        self.prev_in = Some(*pose);
        self.prev_out = out;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Vector3;

    #[test]
    fn bandwidth_inversion_round_trips() {
        for &b in &[0.05, 0.25, 1.0, 2.5, 6.0, 12.0] {
            let tau = tau_for_bandwidth(b, 12.5).unwrap();
            assert_relative_eq!(bandwidth_for_tau(tau, 12.5), b, max_relative = 1e-9);
        }
        // At and above the noise cut-off there is nothing to filter.
        assert_eq!(tau_for_bandwidth(25.0, 12.5), Ok(0.0));
        assert!(tau_for_bandwidth(0.0, 12.5).is_err());
        assert!(tau_for_bandwidth(f64::NAN, 12.5).is_err());
        // Narrow bandwidth: B ~ 1/(4 tau).
        let tau = tau_for_bandwidth(0.25, 12.5).unwrap();
        assert_relative_eq!(tau, 1.0 / (4.0 * 0.25), max_relative = 0.03);
    }

    #[test]
    fn step_response_matches_the_analytic_first_order_response() {
        let (tau, period) = (0.2, 0.04);
        let mut f = Tustin::new(tau, period).unwrap();
        f.step(0.0);
        // The Tustin filter sees the step as the mean of the two samples at
        // the step instant: its response follows 1 - exp(-t/tau) to within the
        // bilinear transform's error, small for T << tau.
        let mut worst: f64 = 0.0;
        for k in 1..100 {
            let y = f.step(1.0);
            let t = k as f64 * period - period / 2.0;
            worst = worst.max((y - (1.0 - (-t / tau).exp())).abs());
        }
        assert!(worst < 0.01, "worst deviation {worst}");
    }

    #[test]
    fn no_filter_passes_the_mean_of_the_last_two_samples() {
        let mut f = Tustin::new(0.0, 0.04).unwrap();
        f.step(1.0);
        assert_relative_eq!(f.step(3.0), 2.0);
        assert!(Tustin::new(0.1, 0.0).is_err());
    }

    #[test]
    fn rotations_are_filtered_on_so3_through_a_half_turn() {
        let mut f = PoseFilter::from_bandwidth(2.5, 0.04).unwrap();
        let start = Isometry3::identity();
        f.step(&start);
        let axis = Vector3::z_axis();
        let mut last_angle = 0.0;
        // Step the input to 180 degrees about z and hold it.
        let target = Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&axis, PI),
        );
        for _ in 0..200 {
            let out = f.step(&target);
            let q = out.rotation.quaternion();
            assert_relative_eq!(q.norm(), 1.0, epsilon = 1e-12);
            let m = out.rotation.to_rotation_matrix();
            assert_relative_eq!(m.matrix().determinant(), 1.0, epsilon = 1e-12);
            let angle = out.rotation.angle();
            assert!(angle + 1e-9 >= last_angle, "monotone approach");
            last_angle = angle;
        }
        assert_relative_eq!(last_angle, PI, epsilon = 1e-6);
    }

    #[test]
    fn positions_follow_the_scalar_filter() {
        let mut f = PoseFilter::from_tau(0.3, 0.04);
        let mut s = Tustin::new(0.3, 0.04).unwrap();
        for k in 0..50 {
            let x = (k as f64 * 0.3).sin();
            let out = f.step(&Isometry3::translation(x, 2.0 * x, 0.0));
            let y = s.step(x);
            assert_relative_eq!(out.translation.vector.x, y, epsilon = 1e-12);
            assert_relative_eq!(out.translation.vector.y, 2.0 * y, epsilon = 1e-12);
        }
    }
}
