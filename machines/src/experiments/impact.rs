//! Figure 5.13: driving the slave's block down onto another at 20 mm/s and
//! stopping when the wrist force reaches 50 N, with and without the tracker's
//! proximity information.
//!
//! - No proximity information: the arm arrives at full speed; the stop
//!   (decelerating at the software limit) comes too late and the force
//!   overshoots the target.
//! - Braking 2 s before predicted contact: the [`ApproachBrake`] profile
//!   needs less deceleration than the software limit allows, the arm creeps
//!   into contact and the force plateaus at the target.
//! - Braking 1 s before: the profile asks for more than the limit, so the
//!   arm lags it; when the tracker's estimate errs long the arm is still fast
//!   when the force reaches 50 N, and it sometimes exceeds the target.
//!
//! The tracker is modelled at 25 Hz: the true gap plus a per-run bias
//! (calibration error, sigma 1.5 mm, our assumption) and white noise of
//! sigma 0.5 mm (the thesis's Figure 5.12).
//!
//! The controller reaches the slave and the wrist sensor directly or through
//! the virtual CAN bus ([`ImpactConfig::transport`]). It does not run inside
//! the teleop supervisor: this is the thesis's automatic approach (a
//! constant-speed descent stopped by a force threshold, with a no-proximity
//! baseline), which `teleop.fsm` has no state for. Its Impact-Approach state
//! instead limits the operator's own descent by the same [`ApproachBrake`]
//! and hands back to position-force control at predicted contact.

use crate::teleop::io::RigIo;
use crate::world::devices::{SimIo, Transport};
use drivers::sim::{Environment, RigConfig, SimProximity};
use force_reflection::ApproachBrake;

/// How the approach is controlled.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum ImpactMode {
    NoProximity,
    /// Braking starts this many seconds before predicted contact.
    Brake {
        lead_s: f64,
    },
}

/// Settings of the experiment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpactConfig {
    pub approach_speed: f64,
    pub target_force: f64,
    /// Software deceleration limit of the approach (m/s^2).
    pub approach_decel: f64,
    /// Deceleration of the stop on reaching the target force (m/s^2).
    pub stop_decel: f64,
    pub creep_speed: f64,
    pub start_gap: f64,
    pub stiffness: f64,
    pub tracker_sigma: f64,
    pub tracker_bias_sigma: f64,
    pub duration_s: f64,
    /// How the controller reaches the devices.
    pub transport: Transport,
}

impl Default for ImpactConfig {
    fn default() -> Self {
        Self {
            approach_speed: 0.02,
            target_force: 50.0,
            approach_decel: 0.008,
            stop_decel: 0.03,
            creep_speed: 0.002,
            start_gap: 0.06,
            stiffness: 5e4,
            tracker_sigma: 0.0005,
            tracker_bias_sigma: 0.0015,
            duration_s: 8.0,
            transport: Transport::Direct,
        }
    }
}

/// One run.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ImpactRun {
    pub seed: u64,
    pub mode: ImpactMode,
    /// Contact force magnitude every 10 ms (s, N).
    pub force: Vec<(f64, f64)>,
    pub peak_force: f64,
    /// Mean force over the last second.
    pub final_force: f64,
    pub tracker_bias: f64,
}

/// Run one impact.
pub fn impact_run(cfg: &ImpactConfig, mode: ImpactMode, seed: u64) -> Result<ImpactRun, String> {
    let mut rig_cfg = RigConfig {
        seed,
        ..RigConfig::default()
    };
    let puma = rig_cfg.puma.clone();
    let start = puma.forward(&rig_cfg.slave_start);
    let tip_radius = 0.005;
    let surface = start.translation.z - tip_radius - cfg.start_gap;
    rig_cfg.environment = Environment::table(surface, cfg.stiffness, 50.0);
    let mut io = SimIo::new(rig_cfg, cfg.transport);

    let mut tracker = SimProximity::new(
        seed.wrapping_mul(7919).wrapping_add(17),
        cfg.tracker_sigma,
        cfg.tracker_bias_sigma,
        40,
    );

    let dt = 1e-3;
    let steps = (cfg.duration_s / dt) as usize;
    let mut command = start;
    let mut v = cfg.approach_speed;
    let mut stopped = false;
    let mut force = Vec::new();
    let mut peak: f64 = 0.0;
    let mut tail = Vec::new();
    for k in 0..steps {
        io.exchange();
        let s = io.slave().read().map_err(|e| e.to_string())?;
        let w = io.sensor().read().map_err(|e| e.to_string())?;
        let measured = w.force.norm();
        if measured >= cfg.target_force {
            stopped = true;
        }
        // The tracker's estimate of the gap, at frame rate.
        let (tip, _) = io.rig().slave.arm.tip();
        let estimate = tracker.measure(tip.z - tip_radius - surface);
        let (wanted, decel) = if stopped {
            (0.0, cfg.stop_decel)
        } else {
            match mode {
                ImpactMode::NoProximity => (cfg.approach_speed, cfg.approach_decel),
                ImpactMode::Brake { lead_s } => {
                    let brake = ApproachBrake {
                        lead_time_s: lead_s,
                        creep_speed: cfg.creep_speed,
                        margin_sigmas: 3.0,
                    };
                    (
                        brake.speed_limit(cfg.approach_speed, estimate, cfg.tracker_sigma),
                        cfg.approach_decel,
                    )
                }
            }
        };
        // Software acceleration limit on the commanded speed.
        v = if wanted < v {
            (v - decel * dt).max(wanted)
        } else {
            (v + decel * dt).min(wanted)
        };
        command.translation.z -= v * dt;
        let q = puma
            .inverse_nearest(&command, &s.joints)
            .map_err(|e| e.to_string())?;
        io.slave().command_joints(&q).map_err(|e| e.to_string())?;

        let f = io.rig().contact_force.norm();
        peak = peak.max(f);
        if k % 10 == 0 {
            force.push((k as f64 * dt, f));
        }
        if k as f64 * dt >= cfg.duration_s - 1.0 {
            tail.push(f);
        }
    }
    let final_force = tail.iter().sum::<f64>() / tail.len().max(1) as f64;
    Ok(ImpactRun {
        seed,
        mode,
        force,
        peak_force: peak,
        final_force,
        tracker_bias: tracker.bias,
    })
}

/// The three conditions, `runs` seeded runs each (seeds 1..=runs).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ImpactExperiment {
    pub no_proximity: Vec<ImpactRun>,
    pub brake_2s: Vec<ImpactRun>,
    pub brake_1s: Vec<ImpactRun>,
}

/// Figure 5.13 (b, c, d).
pub fn impact_experiment(cfg: &ImpactConfig, runs: u64) -> Result<ImpactExperiment, String> {
    let set = |mode| {
        (1..=runs)
            .map(|s| impact_run(cfg, mode, s))
            .collect::<Result<Vec<_>, _>>()
    };
    Ok(ImpactExperiment {
        no_proximity: set(ImpactMode::NoProximity)?,
        brake_2s: set(ImpactMode::Brake { lead_s: 2.0 })?,
        brake_1s: set(ImpactMode::Brake { lead_s: 1.0 })?,
    })
}

/// A run "exceeds" the target when its final force is more than 20% above it.
pub fn exceeds(run: &ImpactRun, target: f64) -> bool {
    run.final_force > 1.2 * target
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Over the CAN bus the readings and commands are quantised (FD: 0.1 urad
    /// joints, 0.1 mN forces), so the runs are not bit-identical; measured
    /// (seed 3), every force sample agrees within 0.001 N.
    #[test]
    fn over_the_can_bus_the_impacts_give_the_direct_results() {
        let direct = ImpactConfig::default();
        let can = ImpactConfig {
            transport: Transport::Can(drivers::can::Layout::Fd),
            ..direct
        };
        for mode in [
            ImpactMode::NoProximity,
            ImpactMode::Brake { lead_s: 2.0 },
            ImpactMode::Brake { lead_s: 1.0 },
        ] {
            let d = impact_run(&direct, mode, 3).unwrap();
            let c = impact_run(&can, mode, 3).unwrap();
            let worst = d
                .force
                .iter()
                .zip(&c.force)
                .map(|(a, b)| (a.1 - b.1).abs())
                .fold(0.0, f64::max);
            println!(
                "{mode:?}: peak {:.3} / {:.3} N, final {:.3} / {:.3} N, worst sample {worst:.3} N",
                d.peak_force, c.peak_force, d.final_force, c.final_force
            );
            assert_eq!(d.tracker_bias, c.tracker_bias);
            assert!(worst < 0.05, "{mode:?}: {worst} N");
            assert!((d.peak_force - c.peak_force).abs() < 0.05, "{mode:?}");
            assert!((d.final_force - c.final_force).abs() < 0.05, "{mode:?}");
            assert_eq!(exceeds(&d, 50.0), exceeds(&c, 50.0), "{mode:?}");
        }
    }

    #[test]
    fn figure_5_13_qualitative_results() {
        let cfg = ImpactConfig::default();
        let e = impact_experiment(&cfg, 10).unwrap();
        // No proximity information: every run overshoots the 50 N target.
        for r in &e.no_proximity {
            assert!(
                r.peak_force > 2.0 * cfg.target_force,
                "seed {}: {}",
                r.seed,
                r.peak_force
            );
        }
        // Braking 2 s ahead: every run plateaus at the target.
        for r in &e.brake_2s {
            assert!(
                (r.final_force - cfg.target_force).abs() < 0.1 * cfg.target_force,
                "seed {}: {}",
                r.seed,
                r.final_force
            );
            assert!(
                r.peak_force < 1.1 * cfg.target_force,
                "seed {}: {}",
                r.seed,
                r.peak_force
            );
        }
        // Braking 1 s ahead: sometimes, not always, too much.
        let over = e
            .brake_1s
            .iter()
            .filter(|r| exceeds(r, cfg.target_force))
            .count();
        assert!((1..=6).contains(&over), "{over} of 10 exceeded");
        for r in &e.brake_1s {
            assert!(r.final_force >= 0.95 * cfg.target_force);
        }
    }
}
