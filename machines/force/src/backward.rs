//! The backward (force) path: slave wrist force/torque -> band-stop -> split
//! into a low band scaled by the force reflection ratio and a high band passed
//! unattenuated -> master axes -> master actuator efforts (thesis section 3.2.1).
//!
//! Per axis, with `N` the band-stop and `H` a first-order high-pass at the
//! crossover `fc` (between the notch edges, `sqrt(5 * 25)` Hz by default):
//! `y = N x`, `out = r y + (1 - r) H y`, so the gain is `r` well below `fc`
//! and 1 well above it (within 0.5 dB above 30 Hz for `r >= 0.3`), and exactly
//! `N` when `r = 1`. Without the notch (`notch: None`) the same split acts on
//! the raw signal, which is the "notch removed" condition of the tapping trial.

use nalgebra::{Complex, Isometry3, Vector3, Vector6};

use kinematics::{KinematicsError, StewartPlatform};

use crate::alignment::Alignment;
use crate::filters::{BandStopDesign, Biquad, Cascade, DesignError, Filter, first_order_high_pass};

/// Settings of the backward path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BackwardConfig {
    pub sample_rate_hz: f64,
    /// The band-stop, or `None` to reflect without it.
    pub notch: Option<BandStopDesign>,
    /// Low-band gain for forces (the force reflection ratio).
    pub force_ratio: f64,
    /// Low-band gain for torques.
    pub torque_ratio: f64,
    /// Crossover between the low and the high band (Hz).
    pub crossover_hz: f64,
    /// Largest force magnitude sent to the master (N).
    pub max_force: f64,
    /// Largest torque magnitude sent to the master (N m).
    pub max_torque: f64,
    pub alignment: Alignment,
}

impl Default for BackwardConfig {
    fn default() -> Self {
        Self {
            sample_rate_hz: 1000.0,
            notch: Some(BandStopDesign::default()),
            force_ratio: 0.5,
            torque_ratio: 0.5,
            crossover_hz: (5.0f64 * 25.0).sqrt(),
            max_force: 20.0,
            max_torque: 2.0,
            alignment: Alignment::default(),
        }
    }
}

/// One axis of the backward path.
#[derive(Debug, Clone, PartialEq)]
pub struct ReflectionChannel {
    pub notch: Option<Cascade>,
    pub high: Biquad,
    pub ratio: f64,
}

impl ReflectionChannel {
    /// A channel for low-band gain `ratio`.
    pub fn new(config: &BackwardConfig, ratio: f64) -> Result<Self, DesignError> {
        if !(ratio.is_finite() && (0.0..=1.0).contains(&ratio)) {
            return Err(DesignError::BadParameter {
                what: "force reflection ratio (0..=1)",
                value: ratio,
            });
        }
        let notch = config
            .notch
            .map(|d| d.design(config.sample_rate_hz))
            .transpose()?;
        let high = first_order_high_pass(config.crossover_hz, config.sample_rate_hz)?;
        Ok(Self { notch, high, ratio })
    }
}

impl Filter for ReflectionChannel {
    fn step(&mut self, x: f64) -> f64 {
        let y = match &mut self.notch {
            Some(n) => n.step(x),
            None => x,
        };
        let h = self.high.step(y);
        self.ratio * y + (1.0 - self.ratio) * h
    }

    fn frequency_response(&self, f_hz: f64) -> Complex<f64> {
        let n = self
            .notch
            .as_ref()
            .map_or(Complex::new(1.0, 0.0), |n| n.frequency_response(f_hz));
        n * (self.ratio + (1.0 - self.ratio) * self.high.frequency_response(f_hz))
    }

    fn reset(&mut self, x: f64) {
        if let Some(n) = &mut self.notch {
            n.reset(x);
        }
        self.high.reset(x);
    }
}

/// The six channels and the mapping into master axes.
#[derive(Debug, Clone, PartialEq)]
pub struct BackwardPath {
    pub channels: [ReflectionChannel; 6],
    pub config: BackwardConfig,
}

impl BackwardPath {
    pub fn new(config: BackwardConfig) -> Result<Self, DesignError> {
        let f = ReflectionChannel::new(&config, config.force_ratio)?;
        let t = ReflectionChannel::new(&config, config.torque_ratio)?;
        let channels = [f.clone(), f.clone(), f, t.clone(), t.clone(), t];
        Ok(Self { channels, config })
    }

    /// Clear the filters' state (e.g. on engaging).
    pub fn reset(&mut self) {
        for c in &mut self.channels {
            c.reset(0.0);
        }
    }

    /// One cycle: the wrench to display at the master (master axes), from the
    /// slave wrist wrench `(force, torque)` in slave axes. Non-finite input
    /// gives zero so a bad reading never reaches the operator's hand.
    pub fn step(&mut self, slave_wrench: &Vector6<f64>) -> Vector6<f64> {
        let x = if slave_wrench.iter().all(|v| v.is_finite()) {
            *slave_wrench
        } else {
            Vector6::zeros()
        };
        let y: [f64; 6] = std::array::from_fn(|i| self.channels[i].step(x[i]));
        let a = &self.config.alignment;
        let f = clamp_norm(
            a.to_master(&Vector3::new(y[0], y[1], y[2])),
            self.config.max_force,
        );
        let t = clamp_norm(
            a.to_master(&Vector3::new(y[3], y[4], y[5])),
            self.config.max_torque,
        );
        Vector6::new(f.x, f.y, f.z, t.x, t.y, t.z)
    }
}

fn clamp_norm(v: Vector3<f64>, max: f64) -> Vector3<f64> {
    let n = v.norm();
    if n > max { v * (max / n) } else { v }
}

/// Master actuator efforts that display `wrench` (master axes, about the
/// handle centre) at master pose `pose`: the transpose of the master's
/// forward Jacobian applied to the wrench, i.e. `J_inv^-T w`.
pub fn master_efforts(
    master: &StewartPlatform,
    pose: &Isometry3<f64>,
    wrench: &Vector6<f64>,
) -> Result<Vector6<f64>, KinematicsError> {
    master.actuator_forces(pose, wrench)
}
