//! Impact control (thesis section 5.5.2).
//!
//! # Minimum-expected-cost (MEC) trajectory
//!
//! McAree and Daniel's cost (eq. 5.6) trades the free-space deviation
//! `x_e - x_n` from the nominal path against the impact speed; with the
//! contact position `x_i` known only as a Gaussian (the tracker's estimate and
//! its variance `sigma^2`), minimising the expected cost gives
//!
//! `x_e'(t) = cbrt( ([x_e - x_n]^2 - c) / (2 lambda f_e[x_e]) )`, `x_e(t0) = x_n(t0)`,
//! `c = -2 lambda f_e[x_e(t0)] x_e'(t0)^3`,
//!
//! with the proximity likelihood (the truncated, re-scaled Gaussian: the
//! hazard of contact given none yet) `f_e(z) = sqrt(2/pi) exp(-z^2/2) / (1 - erf(z/sqrt 2))`,
//! `z = (x_e - x_i) / sigma`, as the thesis writes it (dimensionless).
//!
//! The law is stiff far from contact (`f_e` is astronomically small), so each
//! step solves the backward-Euler equation
//! `(x_{k+1} - x_k)/dt = u(x_{k+1})` for `x_{k+1}` in `[x_k, x_n(t_{k+1})]`,
//! where a root always exists and is unique (`u` falls as `x` rises there);
//! this keeps the solution on the branch that lags the nominal path.
//! `f_e` is evaluated in logarithms so neither tail underflows.
//!
//! # Approach braking
//!
//! [`ApproachBrake`] is the braking used in the Figure 5.13 experiment: from
//! the tracker's distance to contact `d` and its sigma, the safe distance
//! `d - k sigma` sets a speed limit that falls at constant deceleration from
//! the approach speed `v0` (reached a lead time `T` before predicted contact,
//! at `d_safe = v0 T`) to a creep speed at `d_safe = 0`.

/// Why an impact computation was refused.
#[derive(Debug, Clone, PartialEq)]
pub enum ImpactError {
    BadParameter { what: &'static str, value: f64 },
}

impl std::fmt::Display for ImpactError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::BadParameter { what, value } => write!(f, "bad {what}: {value}"),
        }
    }
}

impl std::error::Error for ImpactError {}

fn positive(what: &'static str, v: f64) -> Result<f64, ImpactError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(ImpactError::BadParameter { what, value: v })
    }
}

/// `ln f_e(z)`, accurate in both tails.
pub fn ln_proximity_likelihood(z: f64) -> f64 {
    if z > 30.0 {
        // Mills ratio Q/phi = 1/z - 1/z^3 + 3/z^5 - ...
        let mills = 1.0 / z - 1.0 / z.powi(3) + 3.0 / z.powi(5);
        return -mills.ln();
    }
    0.5 * (2.0 / std::f64::consts::PI).ln()
        - 0.5 * z * z
        - libm::erfc(z / std::f64::consts::SQRT_2).ln()
}

/// `f_e(z)`, the proximity likelihood.
pub fn proximity_likelihood(z: f64) -> f64 {
    ln_proximity_likelihood(z).exp()
}

/// The MEC velocity law, started at one point of the approach.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MecController {
    pub lambda: f64,
    pub sigma: f64,
    /// `ln(v0^3 f_e(z0))`: the constant `-c / (2 lambda)` in logarithms.
    ln_c_term: f64,
}

impl MecController {
    /// Start at speed `v0` with the contact estimated at `distance` ahead.
    pub fn start(lambda: f64, sigma: f64, v0: f64, distance: f64) -> Result<Self, ImpactError> {
        positive("mec weighting lambda", lambda)?;
        positive("contact sigma", sigma)?;
        positive("approach speed", v0)?;
        if !distance.is_finite() {
            return Err(ImpactError::BadParameter {
                what: "distance to contact",
                value: distance,
            });
        }
        Ok(Self {
            lambda,
            sigma,
            ln_c_term: 3.0 * v0.ln() + ln_proximity_likelihood(-distance / sigma),
        })
    }

    /// The law's speed at position `x` with nominal `xn` and contact estimate `xi`.
    pub fn speed(&self, x: f64, xn: f64, xi: f64) -> f64 {
        let lnf = ln_proximity_likelihood((x - xi) / self.sigma);
        let dev = x - xn;
        let t1 = if dev == 0.0 {
            0.0
        } else {
            (2.0 * dev.abs().ln() - (2.0 * self.lambda).ln() - lnf).exp()
        };
        let t2 = (self.ln_c_term - lnf).exp();
        (t1 + t2).cbrt()
    }

    /// One backward-Euler step: the position after `dt` from `x`, given the
    /// nominal position at the end of the step and the contact estimate.
    pub fn next_position(&self, x: f64, xn_next: f64, xi: f64, dt: f64) -> f64 {
        if xn_next <= x {
            return x;
        }
        let g = |y: f64| (y - x) / dt - self.speed(y, xn_next, xi);
        let (mut lo, mut hi) = (x, xn_next);
        if g(hi) <= 0.0 {
            return hi;
        }
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            if g(mid) < 0.0 {
                lo = mid
            } else {
                hi = mid
            }
            if hi - lo < 1e-13 {
                break;
            }
        }
        0.5 * (lo + hi)
    }
}

/// A simulated MEC approach (Figure 5.11).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MecProblem {
    /// Weighting; 0 gives the unimpeded path.
    pub lambda: f64,
    /// Contact estimate sigma (m).
    pub sigma: f64,
    /// Contact position (m from the start).
    pub contact: f64,
    /// Commanded speed (m/s).
    pub speed: f64,
}

impl MecProblem {
    /// The thesis's setting: 0.2 m/s towards a surface at 0.15 m.
    pub fn figure_5_11(lambda: f64, sigma: f64) -> Self {
        Self {
            lambda,
            sigma,
            contact: 0.15,
            speed: 0.2,
        }
    }
}

/// One sample of a trajectory.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MecSample {
    pub t: f64,
    pub position: f64,
    pub velocity: f64,
    pub nominal: f64,
}

/// A trajectory up to contact.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MecTrajectory {
    pub samples: Vec<MecSample>,
    /// Time of reaching the contact position, if reached.
    pub impact_time: Option<f64>,
    /// Speed on reaching it.
    pub impact_speed: Option<f64>,
}

/// Simulate the MEC law from rest at the nominal path's start until contact
/// or `duration`, at step `dt`.
pub fn mec_trajectory(
    p: &MecProblem,
    dt: f64,
    duration: f64,
) -> Result<MecTrajectory, ImpactError> {
    positive("time step", dt)?;
    positive("duration", duration)?;
    positive("speed", p.speed)?;
    positive("contact distance", p.contact)?;
    if !(p.lambda.is_finite() && p.lambda >= 0.0) {
        return Err(ImpactError::BadParameter {
            what: "mec weighting lambda",
            value: p.lambda,
        });
    }
    let ctl = if p.lambda > 0.0 {
        Some(MecController::start(p.lambda, p.sigma, p.speed, p.contact)?)
    } else {
        None
    };
    let steps = (duration / dt).ceil() as usize;
    let mut samples = vec![MecSample {
        t: 0.0,
        position: 0.0,
        velocity: p.speed,
        nominal: 0.0,
    }];
    let mut x = 0.0;
    let (mut impact_time, mut impact_speed) = (None, None);
    for k in 1..=steps {
        let t = k as f64 * dt;
        let xn = p.speed * t;
        let next = match &ctl {
            Some(c) => c.next_position(x, xn, p.contact, dt),
            None => xn,
        };
        let v = (next - x) / dt;
        if next >= p.contact {
            let frac = if next > x {
                (p.contact - x) / (next - x)
            } else {
                1.0
            };
            let ti = t - dt + frac * dt;
            samples.push(MecSample {
                t: ti,
                position: p.contact,
                velocity: v,
                nominal: p.speed * ti,
            });
            impact_time = Some(ti);
            impact_speed = Some(v);
            break;
        }
        x = next;
        samples.push(MecSample {
            t,
            position: x,
            velocity: v,
            nominal: xn,
        });
    }
    Ok(MecTrajectory {
        samples,
        impact_time,
        impact_speed,
    })
}

/// Speed limit for approaching a contact the tracker sees (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApproachBrake {
    /// Braking starts this long before predicted contact (s).
    pub lead_time_s: f64,
    /// Speed at the safe distance's end (m/s).
    pub creep_speed: f64,
    /// Safety margin in tracker sigmas.
    pub margin_sigmas: f64,
}

impl ApproachBrake {
    /// The speed limit at estimated distance `distance` (sigma `sigma`) for an
    /// approach at `v0`.
    pub fn speed_limit(&self, v0: f64, distance: f64, sigma: f64) -> f64 {
        if !(distance.is_finite() && sigma.is_finite()) {
            return self.creep_speed.min(v0);
        }
        let vc = self.creep_speed.min(v0);
        let safe = distance - self.margin_sigmas * sigma;
        if safe <= 0.0 {
            return vc;
        }
        let decel = (v0 * v0 - vc * vc) / (2.0 * v0 * self.lead_time_s.max(1e-6));
        (vc * vc + 2.0 * decel * safe).sqrt().min(v0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn likelihood_matches_its_definition_and_tails() {
        for z in [-3.0, -1.0, 0.0, 0.5, 2.0, 5.0] {
            let direct = (2.0 / std::f64::consts::PI).sqrt() * (-z * z / 2.0f64).exp()
                / (1.0 - libm::erf(z / std::f64::consts::SQRT_2));
            assert_relative_eq!(proximity_likelihood(z), direct, max_relative = 1e-9);
        }
        // Continuous across the asymptotic switch, and finite far out.
        assert_relative_eq!(
            ln_proximity_likelihood(30.0 - 1e-9),
            ln_proximity_likelihood(30.0 + 1e-9),
            max_relative = 1e-6
        );
        assert!(ln_proximity_likelihood(-200.0).is_finite());
        assert!(ln_proximity_likelihood(1e6).is_finite());
    }

    #[test]
    fn brake_limit_shape() {
        let b = ApproachBrake {
            lead_time_s: 2.0,
            creep_speed: 0.001,
            margin_sigmas: 3.0,
        };
        let v0 = 0.02;
        assert_relative_eq!(b.speed_limit(v0, 0.1, 0.0005), v0);
        assert_relative_eq!(
            b.speed_limit(v0, v0 * 2.0 + 0.0015, 0.0005),
            v0,
            epsilon = 1e-12
        );
        assert_relative_eq!(b.speed_limit(v0, 0.001, 0.0005), 0.001);
        assert!(b.speed_limit(v0, 0.02, 0.0005) < v0);
        assert_eq!(b.speed_limit(v0, f64::NAN, 0.0005), 0.001);
    }
}
