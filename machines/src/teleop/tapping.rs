//! The tapping trial (thesis section 3.2.1): the operator taps the slave on a
//! hard surface through the master. With the 5-25 Hz notch in the force path
//! the coupled master-slave-environment system settles after each tap; with
//! the notch removed, at the same force reflection ratio, it oscillates.

use drivers::sim::{Environment, OperatorScript, RigConfig, SimRig};
use drivers::{ForceTorqueSensor, MasterDevice, SlaveDevice};
use force_reflection::{BackwardConfig, BandStopDesign, CycleInput, ForwardConfig, TeleopCycle};

/// One trial's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TappingConfig {
    pub seed: u64,
    pub force_ratio: f64,
    pub notch: bool,
    pub taps: usize,
    pub period_s: f64,
    /// Gap between the tool and the surface at the start (m).
    pub gap: f64,
    /// How far past the surface the hand aims at the bottom of a tap (m).
    pub push: f64,
    /// Contact stiffness (N/m).
    pub stiffness: f64,
}

impl Default for TappingConfig {
    fn default() -> Self {
        Self {
            seed: 1,
            force_ratio: 0.3,
            notch: true,
            taps: 3,
            period_s: 1.0,
            gap: 0.01,
            push: 0.01,
            stiffness: 2e4,
        }
    }
}

/// Sampled signals (every millisecond).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct TappingTrace {
    pub t: Vec<f64>,
    /// Vertical contact force on the tool (N).
    pub contact_force: Vec<f64>,
    /// Handle height above home (m).
    pub master_z: Vec<f64>,
    /// Tool height above the surface (m).
    pub slave_gap: Vec<f64>,
    /// Vertical force displayed at the master (N).
    pub reflected_z: Vec<f64>,
}

/// What the trial showed.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TappingSummary {
    pub notch: bool,
    pub force_ratio: f64,
    pub peak_force: f64,
    /// Number of separate contacts made (a clean tap makes one).
    pub contacts: usize,
    /// Contacts per tap.
    pub contacts_per_tap: f64,
    /// RMS of the master's vertical velocity over the last half of the run (m/s).
    pub late_master_speed_rms: f64,
    /// Each tap makes one contact (at most 1.5 on average) and nothing diverges.
    pub stable: bool,
}

/// The trial's data.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TappingResult {
    pub summary: TappingSummary,
    pub trace: TappingTrace,
}

/// Run one trial.
pub fn tapping_trial(cfg: &TappingConfig) -> Result<TappingResult, String> {
    let mut rig_cfg = RigConfig {
        seed: cfg.seed,
        ..RigConfig::default()
    };
    let tip_z = rig_cfg.puma.forward(&rig_cfg.slave_start).translation.z;
    let surface = tip_z - cfg.gap - 0.005;
    rig_cfg.environment = Environment::table(surface, cfg.stiffness, 20.0);
    rig_cfg.operator = OperatorScript::Tapping {
        height: 0.0,
        depth: cfg.gap + cfg.push,
        period_s: cfg.period_s,
        dip_s: 0.5 * cfg.period_s,
        taps: cfg.taps,
    };
    let mut rig = SimRig::new(rig_cfg.clone());
    let backward = BackwardConfig {
        force_ratio: cfg.force_ratio,
        torque_ratio: cfg.force_ratio,
        notch: cfg.notch.then(BandStopDesign::default),
        max_force: 40.0,
        ..BackwardConfig::default()
    };
    let m0 = rig.master.read().map_err(|e| e.to_string())?;
    let s0 = rig.slave.read().map_err(|e| e.to_string())?;
    let mut cycle = TeleopCycle::new(
        ForwardConfig::default(),
        backward,
        rig_cfg.master.clone(),
        rig_cfg.puma.clone(),
        &m0.legs,
        &s0.joints,
    )
    .map_err(|e| e.to_string())?;
    let home_z = rig_cfg.master.home().translation.z;
    let steps = ((cfg.taps as f64 + 1.5) * cfg.period_s * 1000.0) as usize;
    let mut trace = TappingTrace::default();
    let mut in_contact = false;
    let mut contacts = 0;
    for k in 0..steps {
        rig.step();
        let m = rig.master.read().map_err(|e| e.to_string())?;
        let s = rig.slave.read().map_err(|e| e.to_string())?;
        let w = rig.sensor.read().map_err(|e| e.to_string())?;
        let out = cycle
            .step(&CycleInput {
                legs: m.legs,
                joints: s.joints,
                wrench: w.wrench(),
            })
            .map_err(|e| e.to_string())?;
        rig.slave
            .command_joints(&out.joint_command)
            .map_err(|e| e.to_string())?;
        rig.master
            .command_efforts(&out.efforts)
            .map_err(|e| e.to_string())?;

        let f = rig.contact_force.z;
        let touching = f > 1.0;
        if touching && !in_contact {
            contacts += 1;
        }
        in_contact = touching;
        let (tip, _) = rig.slave.arm.tip();
        trace.t.push(k as f64 * 1e-3);
        trace.contact_force.push(f);
        trace
            .master_z
            .push(rig.master.arm.pose.translation.z - home_z);
        trace.slave_gap.push(tip.z - 0.005 - surface);
        trace.reflected_z.push(out.reflected[2]);
    }
    let half = trace.t.len() / 2;
    let n = trace.t.len() - half;
    let late_rms = (trace.master_z[half..]
        .windows(2)
        .map(|w| ((w[1] - w[0]) / 1e-3).powi(2))
        .sum::<f64>()
        / n as f64)
        .sqrt();
    let peak_force = trace.contact_force.iter().copied().fold(0.0, f64::max);
    let per_tap = contacts as f64 / cfg.taps as f64;
    let summary = TappingSummary {
        notch: cfg.notch,
        force_ratio: cfg.force_ratio,
        peak_force,
        contacts,
        contacts_per_tap: per_tap,
        late_master_speed_rms: late_rms,
        stable: per_tap <= 1.5 && peak_force.is_finite(),
    };
    Ok(TappingResult { summary, trace })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn notch_keeps_tapping_stable_where_its_removal_makes_it_chatter() {
        let with = tapping_trial(&TappingConfig {
            notch: true,
            ..TappingConfig::default()
        })
        .unwrap()
        .summary;
        let without = tapping_trial(&TappingConfig {
            notch: false,
            ..TappingConfig::default()
        })
        .unwrap()
        .summary;
        assert!(with.stable, "{with:?}");
        assert_eq!(with.contacts, 3, "{with:?}");
        assert!(!without.stable, "{without:?}");
        assert!(without.contacts_per_tap >= 2.5, "{without:?}");
        assert!(without.late_master_speed_rms > 2.0 * with.late_master_speed_rms);
    }

    #[test]
    fn trace_is_deterministic_for_a_seed() {
        let cfg = TappingConfig {
            taps: 1,
            ..TappingConfig::default()
        };
        assert_eq!(tapping_trial(&cfg).unwrap(), tapping_trial(&cfg).unwrap());
    }
}
