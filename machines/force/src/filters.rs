//! Discrete filters for the 1 kHz loop: biquads, first-order sections, and the
//! Butterworth band-stop ("notch") of the force-reflection path.
//!
//! Every filter is designed in the analog domain and mapped by the bilinear
//! (Tustin) transform `s = K (1 - z^-1) / (1 + z^-1)`, `K = 2 fs`, with the
//! design frequencies prewarped (`w_a = K tan(pi f / fs)`) so the digital
//! filter's edges fall exactly where they were asked for.
//!
//! # Band-stop design
//!
//! An order-`n` Butterworth low-pass prototype (-3 dB at 1 rad/s) is mapped by
//! `s -> B s / (s^2 + w0^2)`, `w0^2 = w_lo w_hi`. The bandwidth `B` is chosen so
//! that the band edges `w_lo`, `w_hi` map to the prototype frequency at which it
//! attenuates `edge_attenuation_db`: `B = Ws (w_hi - w_lo)` with
//! `Ws = (10^(A/10) - 1)^(1/2n)`. So the whole band `[f_lo, f_hi]` is
//! attenuated by at least `A`. Each prototype pole `p` gives a section with
//! zeros `+/- j w0` and poles the roots of `s^2 - (B/p) s + w0^2`; conjugate
//! roots are paired into biquads.
//!
//! The default prototype is the inverse Chebyshev (Chebyshev type II)
//! low-pass instead: equiripple in its stop band, at least `A` down from the
//! stop-band edge `Omega = 1` on, monotonic in its pass band, with zeros on
//! the imaginary axis at `j / cos(theta_k)`. Its poles are the reciprocals
//! of the Chebyshev type I poles for ripple `eps = (10^(A/10) - 1)^(-1/2)`.
//! Mapped by the same transform with `B = w_hi - w_lo`, the band's edges fall
//! at `Omega = 1`, so the whole band `[f_lo, f_hi]` is at least `A` down, and
//! the transition outside it is much sharper than the Butterworth's: with the
//! defaults (5-25 Hz, `n = 6`, `A = 22 dB`) the gain is within 0.35 dB of
//! unity from 30 Hz up and within 0.001 dB below 0.5 Hz, where the
//! Butterworth of the same order is still 9 dB down at 30 Hz. Each prototype
//! pole and zero maps to two band-stop roots; the `n - m` prototype zeros at
//! infinity (one for odd `n`) map to `+/- j w0`.

use std::f64::consts::PI;

use nalgebra::Complex;

/// What every filter here offers.
pub trait Filter {
    /// Advance one sample.
    fn step(&mut self, x: f64) -> f64;
    /// The exact frequency response at `f_hz` (from the coefficients).
    fn frequency_response(&self, f_hz: f64) -> Complex<f64>;
    /// Set the state to the steady state for a constant input `x`.
    fn reset(&mut self, x: f64);
}

/// Why a filter could not be designed.
#[derive(Debug, Clone, PartialEq)]
pub enum DesignError {
    /// A frequency is not in (0, fs/2), or the band edges are not ordered.
    BadFrequency { what: &'static str, hz: f64 },
    /// Order or attenuation out of range.
    BadParameter { what: &'static str, value: f64 },
}

impl std::fmt::Display for DesignError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::BadFrequency { what, hz } => write!(f, "bad frequency for {what}: {hz} Hz"),
            Self::BadParameter { what, value } => write!(f, "bad {what}: {value}"),
        }
    }
}

impl std::error::Error for DesignError {}

fn check_frequency(what: &'static str, hz: f64, fs: f64) -> Result<(), DesignError> {
    if !(hz.is_finite() && hz > 0.0 && hz < fs / 2.0) {
        return Err(DesignError::BadFrequency { what, hz });
    }
    Ok(())
}

fn prewarp(f_hz: f64, fs: f64) -> f64 {
    2.0 * fs * (PI * f_hz / fs).tan()
}

/// A second-order section `(b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)`,
/// transposed direct form II.
#[derive(Debug, Clone, PartialEq)]
pub struct Biquad {
    pub b: [f64; 3],
    pub a: [f64; 2],
    pub sample_rate_hz: f64,
    z: [f64; 2],
}

impl Biquad {
    /// A section from its digital coefficients.
    pub fn new(b: [f64; 3], a: [f64; 2], sample_rate_hz: f64) -> Self {
        Self {
            b,
            a,
            sample_rate_hz,
            z: [0.0; 2],
        }
    }

    /// Bilinear transform of `(n2 s^2 + n1 s + n0) / (d2 s^2 + d1 s + d0)`.
    pub fn from_analog(num: [f64; 3], den: [f64; 3], sample_rate_hz: f64) -> Self {
        let k = 2.0 * sample_rate_hz;
        let k2 = k * k;
        let [n2, n1, n0] = num;
        let [d2, d1, d0] = den;
        let a0 = d2 * k2 + d1 * k + d0;
        let b = [
            (n2 * k2 + n1 * k + n0) / a0,
            2.0 * (n0 - n2 * k2) / a0,
            (n2 * k2 - n1 * k + n0) / a0,
        ];
        let a = [2.0 * (d0 - d2 * k2) / a0, (d2 * k2 - d1 * k + d0) / a0];
        Self::new(b, a, sample_rate_hz)
    }

    /// Gain at DC.
    pub fn dc_gain(&self) -> f64 {
        (self.b[0] + self.b[1] + self.b[2]) / (1.0 + self.a[0] + self.a[1])
    }
}

impl Filter for Biquad {
    fn step(&mut self, x: f64) -> f64 {
        let y = self.b[0] * x + self.z[0];
        self.z[0] = self.b[1] * x - self.a[0] * y + self.z[1];
        self.z[1] = self.b[2] * x - self.a[1] * y;
        y
    }

    fn frequency_response(&self, f_hz: f64) -> Complex<f64> {
        let w = 2.0 * PI * f_hz / self.sample_rate_hz;
        let z1 = Complex::from_polar(1.0, -w);
        let z2 = z1 * z1;
        (self.b[0] + z1 * self.b[1] + z2 * self.b[2]) / (1.0 + z1 * self.a[0] + z2 * self.a[1])
    }

    fn reset(&mut self, x: f64) {
        let y = self.dc_gain() * x;
        self.z[1] = self.b[2] * x - self.a[1] * y;
        self.z[0] = self.b[1] * x - self.a[0] * y + self.z[1];
    }
}

/// First-order low-pass `1 / (s/wc + 1)` with its -3 dB point at `bandwidth_hz`
/// (thesis section 5.5.1: `F(s) = 1 / (T_p s + 1)`).
pub fn first_order_low_pass(bandwidth_hz: f64, sample_rate_hz: f64) -> Result<Biquad, DesignError> {
    check_frequency("low-pass bandwidth", bandwidth_hz, sample_rate_hz)?;
    let wc = prewarp(bandwidth_hz, sample_rate_hz);
    Ok(Biquad::from_analog(
        [0.0, 0.0, wc],
        [0.0, 1.0, wc],
        sample_rate_hz,
    ))
}

/// First-order high-pass `s / (s + wc)`, the exact complement of the low-pass.
pub fn first_order_high_pass(corner_hz: f64, sample_rate_hz: f64) -> Result<Biquad, DesignError> {
    check_frequency("high-pass corner", corner_hz, sample_rate_hz)?;
    let wc = prewarp(corner_hz, sample_rate_hz);
    Ok(Biquad::from_analog(
        [0.0, 1.0, 0.0],
        [0.0, 1.0, wc],
        sample_rate_hz,
    ))
}

/// Sections applied in series.
#[derive(Debug, Clone, PartialEq)]
pub struct Cascade {
    pub sections: Vec<Biquad>,
}

impl Filter for Cascade {
    fn step(&mut self, x: f64) -> f64 {
        self.sections.iter_mut().fold(x, |acc, s| s.step(acc))
    }

    fn frequency_response(&self, f_hz: f64) -> Complex<f64> {
        self.sections
            .iter()
            .map(|s| s.frequency_response(f_hz))
            .product()
    }

    fn reset(&mut self, x: f64) {
        let mut v = x;
        for s in &mut self.sections {
            s.reset(v);
            v *= s.dc_gain();
        }
    }
}

/// The low-pass prototype a band-stop is built from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum BandStopResponse {
    /// Maximally flat: `A` down at the band's edges, more inside, gentle
    /// transitions.
    Butterworth,
    /// Chebyshev type II: at least `A` down across the band, equiripple,
    /// sharp transitions, flat pass bands.
    InverseChebyshev,
}

/// Specification of the band-stop of the force path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BandStopDesign {
    /// Lower edge of the removed band (Hz).
    pub low_hz: f64,
    /// Upper edge of the removed band (Hz).
    pub high_hz: f64,
    /// Prototype order; the band-stop has twice this many poles.
    pub order: usize,
    /// Attenuation at both edges and at least as much inside, dB.
    pub edge_attenuation_db: f64,
    pub response: BandStopResponse,
}

impl Default for BandStopDesign {
    /// The 5-25 Hz band of Daniel and McAree (thesis section 3.2.1).
    fn default() -> Self {
        Self {
            low_hz: 5.0,
            high_hz: 25.0,
            order: 6,
            edge_attenuation_db: 22.0,
            response: BandStopResponse::InverseChebyshev,
        }
    }
}

impl BandStopDesign {
    /// The digital band-stop for sample rate `fs`.
    pub fn design(&self, sample_rate_hz: f64) -> Result<Cascade, DesignError> {
        check_frequency("band-stop lower edge", self.low_hz, sample_rate_hz)?;
        check_frequency("band-stop upper edge", self.high_hz, sample_rate_hz)?;
        if self.high_hz <= self.low_hz {
            return Err(DesignError::BadFrequency {
                what: "band-stop upper edge (must exceed the lower)",
                hz: self.high_hz,
            });
        }
        if self.order == 0 || self.order > 12 {
            return Err(DesignError::BadParameter {
                what: "band-stop order (1..=12)",
                value: self.order as f64,
            });
        }
        if !(self.edge_attenuation_db.is_finite() && self.edge_attenuation_db > 3.0) {
            return Err(DesignError::BadParameter {
                what: "edge attenuation (dB, above 3)",
                value: self.edge_attenuation_db,
            });
        }
        let w_lo = prewarp(self.low_hz, sample_rate_hz);
        let w_hi = prewarp(self.high_hz, sample_rate_hz);
        match self.response {
            BandStopResponse::Butterworth => Ok(self.butterworth(w_lo, w_hi, sample_rate_hz)),
            BandStopResponse::InverseChebyshev => {
                Ok(self.inverse_chebyshev(w_lo, w_hi, sample_rate_hz))
            }
        }
    }

    fn inverse_chebyshev(&self, w_lo: f64, w_hi: f64, sample_rate_hz: f64) -> Cascade {
        let n = self.order;
        let w0sq = w_lo * w_hi;
        let bw = w_hi - w_lo;
        let eps = 1.0 / (10f64.powf(self.edge_attenuation_db / 10.0) - 1.0).sqrt();
        let mu = (1.0 / eps).asinh() / n as f64;
        // The band-stop roots of one prototype root r: s^2 - (B/r) s + w0^2.
        let map = |r: Complex<f64>| {
            let c = Complex::new(bw, 0.0) / r;
            let disc = (c * c - 4.0 * w0sq).sqrt();
            [(c + disc) / 2.0, (c - disc) / 2.0]
        };
        let mut poles = Vec::with_capacity(2 * n);
        let mut zeros = Vec::with_capacity(2 * n);
        for k in 1..=n {
            let theta = PI * (2 * k - 1) as f64 / (2 * n) as f64;
            let p1 = Complex::new(-mu.sinh() * theta.sin(), mu.cosh() * theta.cos());
            poles.extend(map(Complex::new(1.0, 0.0) / p1));
            if theta.cos().abs() > 1e-9 {
                zeros.extend(map(Complex::new(0.0, 1.0 / theta.cos())));
            } else {
                // A prototype zero at infinity: the band's centre.
                let w0 = w0sq.sqrt();
                zeros.extend([Complex::new(0.0, w0), Complex::new(0.0, -w0)]);
            }
        }
        let zq = quadratics(&zeros);
        let mut pq = quadratics(&poles);
        // Each zero pair with the pole pair nearest in frequency (the
        // sections' gains stay moderate).
        let mut sections = Vec::with_capacity(n);
        for z in zq {
            let i = (0..pq.len())
                .min_by(|&a, &b| (pq[a][2] - z[2]).abs().total_cmp(&(pq[b][2] - z[2]).abs()))
                .unwrap_or(0);
            let p = pq.swap_remove(i);
            // Unit DC gain per section.
            let g = p[2] / z[2];
            sections.push(Biquad::from_analog(
                [g * z[0], g * z[1], g * z[2]],
                p,
                sample_rate_hz,
            ));
        }
        Cascade { sections }
    }

    fn butterworth(&self, w_lo: f64, w_hi: f64, sample_rate_hz: f64) -> Cascade {
        let n = self.order;
        let w0sq = w_lo * w_hi;
        let ws = (10f64.powf(self.edge_attenuation_db / 10.0) - 1.0).powf(1.0 / (2.0 * n as f64));
        let bw = ws * (w_hi - w_lo);

        let mut sections = Vec::with_capacity(n);
        let mut push = |den: [f64; 3]| {
            // Unit DC gain per section: zeros at +/- j w0, DC gain w0^2 / d0.
            let g = den[2] / w0sq;
            sections.push(Biquad::from_analog([g, 0.0, g * w0sq], den, sample_rate_hz));
        };
        for k in 0..n {
            let angle = PI * (2 * k + n + 1) as f64 / (2 * n) as f64;
            let p = Complex::from_polar(1.0, angle);
            if p.im.abs() < 1e-12 {
                // Real prototype pole p = -1: s^2 + B s + w0^2.
                push([1.0, -bw / p.re, w0sq]);
            } else if p.im > 0.0 {
                // Roots of s^2 - (B/p) s + w0^2, each paired with its conjugate
                // (which comes from the conjugate prototype pole).
                let c = Complex::new(bw, 0.0) / p;
                let disc = (c * c - 4.0 * w0sq).sqrt();
                for r in [(c + disc) / 2.0, (c - disc) / 2.0] {
                    push([1.0, -2.0 * r.re, r.norm_sqr()]);
                }
            }
        }
        Cascade { sections }
    }
}

/// Real quadratics `[1, -(r1 + r2), r1 r2]` from roots that come in
/// conjugate pairs (real roots are paired with each other, in order).
fn quadratics(roots: &[Complex<f64>]) -> Vec<[f64; 3]> {
    let mut out = Vec::with_capacity(roots.len() / 2);
    let mut real = Vec::new();
    for r in roots {
        if r.im > 1e-9 * r.norm().max(1.0) {
            out.push([1.0, -2.0 * r.re, r.norm_sqr()]);
        } else if r.im.abs() <= 1e-9 * r.norm().max(1.0) {
            real.push(r.re);
        }
    }
    for pair in real.chunks(2) {
        match *pair {
            [a, b] => out.push([1.0, -(a + b), a * b]),
            // An odd real root cannot come from a real filter; keep it first-order.
            [a] => out.push([0.0, 1.0, -a]),
            _ => {}
        }
    }
    out
}

/// Magnitude in dB.
pub fn db(h: Complex<f64>) -> f64 {
    20.0 * h.norm().log10()
}

/// Steady-state gain of `filter` for a sinusoid at `f_hz`, measured by running
/// it: the amplitude of the output over the last `periods` whole periods after
/// `settle_s` seconds, by correlation with sine and cosine.
pub fn simulated_gain<F: Filter>(
    filter: &mut F,
    f_hz: f64,
    sample_rate_hz: f64,
    settle_s: f64,
    periods: usize,
) -> f64 {
    filter.reset(0.0);
    let dt = 1.0 / sample_rate_hz;
    let settle = (settle_s * sample_rate_hz).round() as usize;
    let n = ((periods as f64 / f_hz) * sample_rate_hz).round() as usize;
    let (mut s, mut c) = (0.0, 0.0);
    for k in 0..settle + n {
        let t = k as f64 * dt;
        let y = filter.step((2.0 * PI * f_hz * t).sin());
        if k >= settle {
            s += y * (2.0 * PI * f_hz * t).sin();
            c += y * (2.0 * PI * f_hz * t).cos();
        }
    }
    2.0 * s.hypot(c) / n as f64
}
