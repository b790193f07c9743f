//! The operator-master-slave chain as a plant (thesis section 6.2.2):
//! critically damped, second order, unity d.c. gain,
//!
//! ```text
//! D(s) = w0^2 / (s + w0)^2,   w0 = 2 pi f0,
//! ```
//!
//! one independent copy per pose coordinate. The input is held over each
//! sample period (zero-order hold) and the state advanced by the exact
//! discretisation, so the response does not depend on the step size. With
//! state `(p, v)` and `a = w0 T`,
//!
//! ```text
//! Ad = exp(-a) [[1 + a, T], [-w0^2 T, 1 - a]],   x' = Ad x + (I - Ad) (u, 0),
//! ```
//!
//! the second term holding because `(u, 0)` is the equilibrium for input `u`.

use nalgebra::SVector;
use std::f64::consts::PI;

/// A critically damped second-order plant on `N` coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct CriticallyDamped<const N: usize> {
    /// `Ad` as `[[a11, a12], [a21, a22]]`.
    ad: [[f64; 2]; 2],
    position: SVector<f64, N>,
    velocity: SVector<f64, N>,
}

impl<const N: usize> CriticallyDamped<N> {
    /// A plant of natural frequency `f0_hz` stepped every `period` seconds,
    /// at rest at `start`. Non-positive or non-finite parameters give a plant
    /// that follows its input at once (it never produces NaN).
    pub fn new(f0_hz: f64, period: f64, start: SVector<f64, N>) -> Self {
        let w0 = 2.0 * PI * f0_hz;
        let ad = if w0.is_finite() && w0 > 0.0 && period.is_finite() && period > 0.0 {
            let a = w0 * period;
            let e = (-a).exp();
            [
                [e * (1.0 + a), e * period],
                [-e * w0 * w0 * period, e * (1.0 - a)],
            ]
        } else {
            [[0.0, 0.0], [0.0, 0.0]]
        };
        CriticallyDamped {
            ad,
            position: start,
            velocity: SVector::zeros(),
        }
    }

    /// Hold `input` for one period; returns the new output.
    pub fn step(&mut self, input: &SVector<f64, N>) -> SVector<f64, N> {
        let [[a11, a12], [a21, a22]] = self.ad;
        let dp = self.position - input;
        let p = input + dp * a11 + self.velocity * a12;
        let v = dp * a21 + self.velocity * a22;
        self.position = p;
        self.velocity = v;
        p
    }

    /// The current output.
    pub fn position(&self) -> &SVector<f64, N> {
        &self.position
    }

    /// The current rate of change of the output.
    pub fn velocity(&self) -> &SVector<f64, N> {
        &self.velocity
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Vector1;

    #[test]
    fn step_response_is_the_critically_damped_one_at_2_5_hz() {
        let (f0, dt) = (2.5, 0.01);
        let w0 = 2.0 * PI * f0;
        let mut plant = CriticallyDamped::<1>::new(f0, dt, Vector1::zeros());
        let mut peak: f64 = 0.0;
        for k in 1..=300 {
            let y = plant.step(&Vector1::new(1.0))[0];
            let t = k as f64 * dt;
            // The analytic unit-step response of w0^2 / (s + w0)^2.
            let exact = 1.0 - (1.0 + w0 * t) * (-w0 * t).exp();
            assert_relative_eq!(y, exact, epsilon = 1e-12);
            peak = peak.max(y);
        }
        // Critically damped: no overshoot, settles at the unity d.c. gain.
        assert!(peak <= 1.0 + 1e-12);
        assert_relative_eq!(plant.position()[0], 1.0, epsilon = 1e-9);
    }

    #[test]
    fn the_response_does_not_depend_on_the_step_size() {
        let mut fine = CriticallyDamped::<1>::new(2.5, 0.001, Vector1::zeros());
        let mut coarse = CriticallyDamped::<1>::new(2.5, 0.01, Vector1::zeros());
        for _ in 0..20 {
            let c = coarse.step(&Vector1::new(0.3));
            let mut f = Vector1::zeros();
            for _ in 0..10 {
                f = fine.step(&Vector1::new(0.3));
            }
            assert_relative_eq!(c[0], f[0], epsilon = 1e-12);
        }
    }

    #[test]
    fn bad_parameters_follow_the_input_without_nan() {
        let mut p = CriticallyDamped::<1>::new(f64::NAN, 0.01, Vector1::zeros());
        assert_eq!(p.step(&Vector1::new(2.0))[0], 2.0);
        let mut p = CriticallyDamped::<1>::new(2.5, 0.0, Vector1::zeros());
        assert_eq!(p.step(&Vector1::new(-1.0))[0], -1.0);
    }
}
