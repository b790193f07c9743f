//! The two analytic operator models of thesis section 6.2.
//!
//! **Channel capacity** (hypothesis 1, Figure 6.4(b)). The operator is an
//! optimal estimator; the time to complete a task goes as the inverse of the
//! Shannon capacity `K = B log2(1 + S/N)` of the pose channel filtered to
//! bandwidth `B`. The signal occupies `f_S` = 2.5 Hz, the noise `f_N` (half
//! the pose sampling rate), so
//!
//! ```text
//! S/N = a/b               for B <= f_S
//!       a f_S / (b B)     for f_S < B <= f_N
//!       a f_S / (b f_N)   for B > f_N
//! ```
//!
//! **Minimum variance** (hypothesis 2, Figure 6.5(b)). The operator is a gain
//! `k` on the displayed error, driving the critically damped 2.5 Hz plant
//! `D(s) = w0^2 / (s + w0)^2` with motor noise added to its input; the pose is
//! measured with sensor noise and displayed through `F(s) = 1 / (1 + tau s)`.
//! With `Q(s) = (tau s + 1)(s + w0)^2 + k w0^2`, the output is
//!
//! ```text
//! P = H_m m - H_p n,   H_m = w0^2 (tau s + 1) / Q,   H_p = k w0^2 / Q,
//! ```
//!
//! and its variance for white noises is the sum of the residues of
//! `H(s) H(-s)` at the (stable) poles, weighted by the noise spectral levels.
//! The operator picks the `k` that minimises it, searched between zero and
//! marginal stability (Routh-Hurwitz on the cubic `Q`).

use nalgebra::{Complex, Matrix3};
use std::f64::consts::PI;

/// Parameters of the channel-capacity model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Channel {
    /// Signal bandwidth `f_S`, Hz.
    pub signal_hz: f64,
    /// Noise bandwidth `f_N`, Hz (half the sampling rate).
    pub noise_hz: f64,
    /// Signal-to-noise ratio below `f_S`, `a / b`.
    pub snr: f64,
}

impl Channel {
    /// The thesis's set-up: 2.5 Hz manipulation, poses sampled at 25 Hz.
    pub fn thesis(snr: f64) -> Self {
        Channel {
            signal_hz: 2.5,
            noise_hz: 12.5,
            snr,
        }
    }

    /// `S/N` after filtering to brick-wall bandwidth `b`.
    pub fn snr_at(&self, b: f64) -> f64 {
        if b <= self.signal_hz {
            self.snr
        } else if b <= self.noise_hz {
            self.snr * self.signal_hz / b
        } else {
            self.snr * self.signal_hz / self.noise_hz
        }
    }

    /// Capacity `K` in bit/s at bandwidth `b`.
    pub fn capacity(&self, b: f64) -> f64 {
        b * (1.0 + self.snr_at(b)).log2()
    }

    /// The model's proxy for task time: `1 / K`, seconds per bit.
    pub fn inverse_capacity(&self, b: f64) -> f64 {
        1.0 / self.capacity(b)
    }
}

/// Parameters of the minimum-variance model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Loop {
    /// Plant natural frequency `f_0`, Hz (critically damped).
    pub plant_hz: f64,
    /// Display filter time constant, s (0 for none).
    pub tau: f64,
    /// Two-sided spectral level of the motor noise (units^2 per Hz).
    pub motor_psd: f64,
    /// Two-sided spectral level of the sensor noise (units^2 per Hz).
    pub sensor_psd: f64,
}

/// The sensor noise level of poses with standard deviation `sigma` sampled at
/// `rate_hz`: white up to the Nyquist rate, `sigma^2 / rate`.
pub fn sampled_noise_psd(sigma: f64, rate_hz: f64) -> f64 {
    sigma * sigma / rate_hz
}

/// Real polynomial coefficients, highest power first.
type Poly = Vec<f64>;

fn eval(p: &[f64], s: Complex<f64>) -> Complex<f64> {
    p.iter().fold(Complex::new(0.0, 0.0), |acc, &c| acc * s + c)
}

fn derivative(p: &[f64]) -> Poly {
    let n = p.len() - 1;
    p[..n]
        .iter()
        .enumerate()
        .map(|(i, &c)| c * (n - i) as f64)
        .collect()
}

/// Roots of a cubic `a s^3 + b s^2 + c s + d` (a != 0), by the companion matrix.
fn cubic_roots(p: &[f64]) -> [Complex<f64>; 3] {
    let (b, c, d) = (p[1] / p[0], p[2] / p[0], p[3] / p[0]);
    let companion = Matrix3::new(-b, -c, -d, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0);
    let ev = companion.complex_eigenvalues();
    [ev[0], ev[1], ev[2]]
}

/// `(1/2 pi) * integral |N(jw)/Q(jw)|^2 dw` for a stable `Q` with simple roots,
/// as the sum of residues of `N(s)N(-s) / (Q(s)Q(-s))` at the roots of `Q`.
pub fn white_noise_gain(num: &[f64], den: &[f64]) -> f64 {
    let roots = if den.len() == 4 {
        cubic_roots(den).to_vec()
    } else {
        // Quadratic (no display filter): a s^2 + b s + c.
        let (a, b, c) = (den[0], den[1], den[2]);
        let disc = Complex::new(b * b - 4.0 * a * c, 0.0).sqrt();
        vec![(-b + disc) / (2.0 * a), (-b - disc) / (2.0 * a)]
    };
    let dq = derivative(den);
    roots
        .iter()
        .map(|&p| eval(num, p) * eval(num, -p) / (eval(&dq, p) * eval(den, -p)))
        .sum::<Complex<f64>>()
        .re
}

impl Loop {
    fn w0(&self) -> f64 {
        2.0 * PI * self.plant_hz
    }

    /// `Q(s)` for gain `k`, highest power first (a quadratic when `tau` = 0).
    pub fn characteristic(&self, k: f64) -> Poly {
        let w0 = self.w0();
        let (t, w2) = (self.tau, w0 * w0);
        if t == 0.0 {
            vec![1.0, 2.0 * w0, w2 * (1.0 + k)]
        } else {
            vec![t, 2.0 * w0 * t + 1.0, w2 * t + 2.0 * w0, w2 * (1.0 + k)]
        }
    }

    /// The largest stable gain (Routh-Hurwitz on the cubic); unbounded without
    /// a display filter.
    pub fn marginal_gain(&self) -> f64 {
        if self.tau == 0.0 {
            return f64::INFINITY;
        }
        let q = self.characteristic(0.0);
        q[1] * q[2] / (q[0] * q[3]) - 1.0
    }

    /// Output variance `E[p^2]` at gain `k` (must be stable).
    pub fn variance(&self, k: f64) -> f64 {
        let w2 = self.w0() * self.w0();
        let q = self.characteristic(k);
        let motor_num: Poly = if self.tau == 0.0 {
            vec![w2]
        } else {
            vec![w2 * self.tau, w2]
        };
        let sensor_num = vec![k * w2];
        self.motor_psd * white_noise_gain(&motor_num, &q)
            + self.sensor_psd * white_noise_gain(&sensor_num, &q)
    }

    /// The gain minimising the variance and that variance, by golden-section
    /// search on `log k` between a tiny gain and (just below) marginal stability.
    pub fn minimum_variance(&self) -> (f64, f64) {
        self.minimum_variance_above(1e-4)
    }

    /// As [`Loop::minimum_variance`], with the gain at least `k_min` (an
    /// operator who must make progress on the task cannot choose to do nothing).
    pub fn minimum_variance_above(&self, k_min: f64) -> (f64, f64) {
        let hi = self.marginal_gain().min(1e6) * (1.0 - 1e-6);
        if hi <= k_min {
            return (hi, self.variance(hi));
        }
        let (mut a, mut b) = (k_min.ln(), hi.ln());
        let g = (5.0_f64.sqrt() - 1.0) / 2.0;
        let f = |x: f64| self.variance(x.exp());
        let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
        let (mut fc, mut fd) = (f(c), f(d));
        for _ in 0..200 {
            if fc < fd {
                b = d;
                d = c;
                fd = fc;
                c = b - g * (b - a);
                fc = f(c);
            } else {
                a = c;
                c = d;
                fc = fd;
                d = a + g * (b - a);
                fd = f(d);
            }
        }
        let k = (0.5 * (a + b)).exp();
        (k, self.variance(k))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::{DMatrix, DVector};

    /// Reference: the variance of a strictly proper `N/Q` driven by unit white
    /// noise from the Lyapunov equation `A P + P A^T + B B^T = 0` of its
    /// controllable canonical realisation, `C P C^T`.
    fn lyapunov_gain(num: &[f64], den: &[f64]) -> f64 {
        let n = den.len() - 1;
        let a0 = den[0];
        let mut a = DMatrix::zeros(n, n);
        for j in 0..n {
            a[(n - 1, j)] = -den[n - j] / a0;
        }
        for i in 0..n - 1 {
            a[(i, i + 1)] = 1.0;
        }
        let mut b = DVector::zeros(n);
        b[n - 1] = 1.0;
        // C holds the numerator coefficients, lowest power first.
        let mut c = DVector::zeros(n);
        for (i, &coef) in num.iter().rev().enumerate() {
            c[i] = coef / a0;
        }
        let eye = DMatrix::<f64>::identity(n, n);
        let lhs = a.kronecker(&eye) + eye.kronecker(&a);
        let rhs = -(&b * b.transpose());
        let p = lhs
            .lu()
            .solve(&DVector::from_column_slice(rhs.as_slice()))
            .unwrap();
        let p = DMatrix::from_column_slice(n, n, p.as_slice());
        (c.transpose() * p * c)[(0, 0)]
    }

    #[test]
    fn residues_agree_with_the_lyapunov_reference() {
        let lp = Loop {
            plant_hz: 2.5,
            tau: 0.06,
            motor_psd: 1.0,
            sensor_psd: 1.0,
        };
        for &k in &[0.1, 1.0, 3.0, 0.9 * lp.marginal_gain()] {
            let q = lp.characteristic(k);
            let w2 = (2.0 * PI * 2.5_f64).powi(2);
            let m = [w2 * 0.06, w2];
            assert_relative_eq!(
                white_noise_gain(&m, &q),
                lyapunov_gain(&m, &q),
                max_relative = 1e-8
            );
            let s = [k * w2];
            assert_relative_eq!(
                white_noise_gain(&s, &q),
                lyapunov_gain(&s, &q),
                max_relative = 1e-8
            );
        }
        // The quadratic (unfiltered) case: 1/(s^2 + 2s + 5) has gain 1/20.
        assert_relative_eq!(
            white_noise_gain(&[1.0], &[1.0, 2.0, 5.0]),
            0.05,
            max_relative = 1e-12
        );
        assert_relative_eq!(
            lyapunov_gain(&[1.0], &[1.0, 2.0, 5.0]),
            0.05,
            max_relative = 1e-12
        );
    }

    #[test]
    fn the_marginal_gain_is_where_a_root_crosses_the_axis() {
        let lp = Loop {
            plant_hz: 2.5,
            tau: 0.1,
            motor_psd: 1.0,
            sensor_psd: 1.0,
        };
        let k = lp.marginal_gain();
        let max_re = |k: f64| {
            cubic_roots(&lp.characteristic(k))
                .iter()
                .map(|r| r.re)
                .fold(f64::MIN, f64::max)
        };
        assert!(max_re(0.99 * k) < 0.0);
        assert!(max_re(1.01 * k) > 0.0);
    }

    #[test]
    fn minimum_variance_is_a_minimum() {
        let lp = Loop {
            plant_hz: 2.5,
            tau: 0.05,
            motor_psd: 1e-4,
            sensor_psd: 1e-6,
        };
        let (k, v) = lp.minimum_variance();
        assert!(k > 0.0 && k < lp.marginal_gain());
        assert!(lp.variance(k * 0.9) >= v && lp.variance(k * 1.1) >= v);
    }

    #[test]
    fn inverse_capacity_falls_with_bandwidth() {
        for snr in [1.0, 10.0, 100.0] {
            let ch = Channel::thesis(snr);
            let mut last = f64::INFINITY;
            for i in 1..100 {
                let b = i as f64 * 0.25;
                let t = ch.inverse_capacity(b);
                assert!(t < last, "1/K decreases with B (snr {snr}, B {b})");
                last = t;
            }
        }
    }
}

/// One curve of a figure: the parameter it is drawn for and its `(B, value)` points.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

/// Logarithmically spaced bandwidths from `lo` to `hi` Hz.
pub fn bandwidths(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| lo * (hi / lo).powf(i as f64 / (n - 1).max(1) as f64))
        .collect()
}

/// Figure 6.4(b): `1/K` against bandwidth for several signal-to-noise ratios.
pub fn figure_6_4b(snrs: &[f64], bandwidths: &[f64]) -> Vec<Curve> {
    snrs.iter()
        .map(|&snr| {
            let ch = Channel::thesis(snr);
            Curve {
                label: format!("S/N = {snr}"),
                points: bandwidths
                    .iter()
                    .map(|&b| (b, ch.inverse_capacity(b)))
                    .collect(),
            }
        })
        .collect()
}

/// The motor noise level used for Figure 6.5(b): chosen so that the plant's
/// open-loop output wanders by about 2 mm rms, the middle noise level.
pub const MOTOR_PSD: f64 = 2.0e-7;

/// The smallest loop gain the operator uses in Figure 6.5(b): a unit loop
/// gain, below which the peg would barely move towards the hole.
pub const K_MIN: f64 = 1.0;

/// Figure 6.5(b): minimum output variance (mm^2) against display bandwidth
/// for pose noise of standard deviation `sigmas` (m) sampled at 25 Hz.
pub fn figure_6_5b(sigmas: &[f64], bandwidths: &[f64], motor_psd: f64) -> Vec<Curve> {
    const RATE: f64 = 25.0;
    sigmas
        .iter()
        .map(|&sigma| Curve {
            label: format!("sigma = {} mm", sigma * 1e3),
            points: bandwidths
                .iter()
                .filter_map(|&b| {
                    let tau = crate::display_filter::tau_for_bandwidth(b, RATE / 2.0).ok()?;
                    let lp = Loop {
                        plant_hz: 2.5,
                        tau,
                        motor_psd,
                        sensor_psd: sampled_noise_psd(sigma, RATE),
                    };
                    Some((b, lp.minimum_variance_above(K_MIN).1 * 1e6))
                })
                .collect(),
        })
        .collect()
}

#[cfg(test)]
mod figure_tests {
    use super::*;

    #[test]
    fn figure_6_5b_has_the_shape_the_thesis_predicts() {
        let bs = bandwidths(0.1, 25.0, 40);
        let curves = figure_6_5b(&[0.5e-3, 2e-3, 5e-3], &bs, MOTOR_PSD);
        let first = |c: &Curve| c.points.first().unwrap().1;
        let last = |c: &Curve| c.points.last().unwrap().1;
        // Low noise: widening the display bandwidth helps.
        assert!(last(&curves[0]) < 0.5 * first(&curves[0]));
        // High noise: it hurts (the operator does better with filtered poses).
        assert!(last(&curves[2]) > 2.0 * first(&curves[2]));
        // At the narrowest bandwidth the noise level hardly matters.
        assert!((first(&curves[2]) - first(&curves[0])).abs() < 0.15 * first(&curves[0]));
    }
}
