//! The tapping trial (thesis section 3.2.1): the operator taps the slave on a
//! hard surface through the master. With the 5-25 Hz notch in the force path
//! the coupled master-slave-environment system settles after each tap; with
//! the notch removed, at the same force reflection ratio, it oscillates.
//!
//! The controller reaches the simulated devices directly or through the
//! virtual CAN bus ([`Transport`]), and runs either as the bare numerical
//! cycle ([`TeleopCycle`]) or inside the teleop supervisor (`teleop.fsm`,
//! [`TappingConfig::supervised`]), whose Position-Force tick runs the same
//! cycle after its exchange, safety and button checks.

use crate::teleop::io::RigIo;
use crate::teleop::supervisor::{Event, Machine, TeleopActions, TeleopConfig};
use crate::world::devices::{SimIo, Transport};
use drivers::sim::{Environment, OperatorScript, RigConfig, SimRig};
use force_reflection::{BackwardConfig, BandStopDesign, CycleInput, ForwardConfig, TeleopCycle};
use runtime::machine::StateMachine;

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
    /// How the controller reaches the devices.
    pub transport: Transport,
    /// Run the controller inside the teleop supervisor.
    pub supervised: bool,
    /// The band-stop used when `notch` is set.
    pub design: BandStopDesign,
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
            transport: Transport::Direct,
            supervised: false,
            design: BandStopDesign::default(),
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
    /// The supervisor's state at the end, for a supervised trial.
    pub supervisor_state: Option<&'static str>,
}

/// The trial's data.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TappingResult {
    pub summary: TappingSummary,
    pub trace: TappingTrace,
}

/// Samples the ground truth of the simulated rig each cycle.
struct Recorder {
    surface: f64,
    home_z: f64,
    in_contact: bool,
    contacts: usize,
    trace: TappingTrace,
}

impl Recorder {
    fn record(&mut self, k: usize, rig: &SimRig, reflected_z: f64) {
        let f = rig.contact_force.z;
        let touching = f > 1.0;
        if touching && !self.in_contact {
            self.contacts += 1;
        }
        self.in_contact = touching;
        let (tip, _) = rig.slave.arm.tip();
        let t = &mut self.trace;
        t.t.push(k as f64 * 1e-3);
        t.contact_force.push(f);
        t.master_z
            .push(rig.master.arm.pose.translation.z - self.home_z);
        t.slave_gap.push(tip.z - 0.005 - self.surface);
        t.reflected_z.push(reflected_z);
    }

    fn finish(self, cfg: &TappingConfig, supervisor_state: Option<&'static str>) -> TappingResult {
        let trace = self.trace;
        let half = trace.t.len() / 2;
        let n = trace.t.len() - half;
        let late_rms = (trace.master_z[half..]
            .windows(2)
            .map(|w| ((w[1] - w[0]) / 1e-3).powi(2))
            .sum::<f64>()
            / n.max(1) as f64)
            .sqrt();
        let peak_force = trace.contact_force.iter().copied().fold(0.0, f64::max);
        let per_tap = self.contacts as f64 / cfg.taps.max(1) as f64;
        let summary = TappingSummary {
            notch: cfg.notch,
            force_ratio: cfg.force_ratio,
            peak_force,
            contacts: self.contacts,
            contacts_per_tap: per_tap,
            late_master_speed_rms: late_rms,
            stable: per_tap <= 1.5 && peak_force.is_finite(),
            supervisor_state,
        };
        TappingResult { summary, trace }
    }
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
    let backward = BackwardConfig {
        force_ratio: cfg.force_ratio,
        torque_ratio: cfg.force_ratio,
        notch: cfg.notch.then_some(cfg.design),
        max_force: 40.0,
        ..BackwardConfig::default()
    };
    let steps = ((cfg.taps as f64 + 1.5) * cfg.period_s * 1000.0) as usize;
    let mut recorder = Recorder {
        surface,
        home_z: rig_cfg.master.home().translation.z,
        in_contact: false,
        contacts: 0,
        trace: TappingTrace::default(),
    };
    let mut io = SimIo::new(rig_cfg.clone(), cfg.transport);
    if cfg.supervised {
        let teleop = TeleopConfig {
            forward: ForwardConfig::default(),
            backward,
            puma: rig_cfg.puma.clone(),
            master: rig_cfg.master.clone(),
            // The trial measures the coupled loop's stability: the force
            // limit would end an oscillating trial in the safe hold.
            force_limit: f64::INFINITY,
            ..TeleopConfig::default()
        };
        let contact = io.stand_in_for_the_tracker(crate::run::teleop_only::TRACKER_SIGMA);
        let mut machine = Machine::new(TeleopActions::new(io, teleop).with_contact(contact));
        machine.actions_mut().log.sample_every = 0;
        machine.start(&(), &mut ());
        for k in 0..steps {
            let d = machine.dispatch(Event::Tick, &(), &mut ());
            if let Some(e) = d.error {
                return Err(format!("supervisor: {e}"));
            }
            let a = machine.actions();
            let reflected = a.last_reflected.map_or(0.0, |r| r[2]);
            recorder.record(k, a.io.rig(), reflected);
        }
        return Ok(recorder.finish(cfg, Some(machine.state().name())));
    }

    let m0 = io.master().read().map_err(|e| e.to_string())?;
    let s0 = io.slave().read().map_err(|e| e.to_string())?;
    let mut cycle = TeleopCycle::new(
        ForwardConfig::default(),
        backward,
        rig_cfg.master.clone(),
        rig_cfg.puma.clone(),
        &m0.legs,
        &s0.joints,
    )
    .map_err(|e| e.to_string())?;
    for k in 0..steps {
        io.exchange();
        let m = io.master().read().map_err(|e| e.to_string())?;
        let s = io.slave().read().map_err(|e| e.to_string())?;
        let w = io.sensor().read().map_err(|e| e.to_string())?;
        let out = cycle
            .step(&CycleInput {
                legs: m.legs,
                joints: s.joints,
                wrench: w.wrench(),
            })
            .map_err(|e| e.to_string())?;
        io.slave()
            .command_joints(&out.joint_command)
            .map_err(|e| e.to_string())?;
        io.master()
            .command_efforts(&out.efforts)
            .map_err(|e| e.to_string())?;
        recorder.record(k, io.rig(), out.reflected[2]);
    }
    Ok(recorder.finish(cfg, None))
}

#[cfg(test)]
mod tests {
    use super::*;
    use drivers::can::Layout;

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

    /// Largest difference between two traces' samples.
    fn max_diff(a: &[f64], b: &[f64]) -> f64 {
        assert_eq!(a.len(), b.len());
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    }

    /// The CAN frames quantise every value (docs/CAN.md: FD 0.1 um legs,
    /// 0.1 urad joints, 0.1 mN forces; classic 1 um, 5 urad, 0.01 N), so the
    /// run over the bus is not bit-identical to the direct one. Measured
    /// (seed 1, one tap): FD within 3e-4 N and 4e-8 m of the direct run,
    /// classic within 0.033 N and 8 um; the bounds leave a few times that.
    #[test]
    fn over_the_can_bus_the_trial_gives_the_direct_result() {
        let base = TappingConfig {
            taps: 1,
            ..TappingConfig::default()
        };
        let direct = tapping_trial(&base).unwrap();
        for (layout, force_tol, pos_tol) in
            [(Layout::Fd, 0.005, 5e-7), (Layout::Classic, 0.1, 2e-5)]
        {
            let can = tapping_trial(&TappingConfig {
                transport: Transport::Can(layout),
                ..base
            })
            .unwrap();
            let (d, c) = (&direct.trace, &can.trace);
            let df = max_diff(&d.contact_force, &c.contact_force);
            let dm = max_diff(&d.master_z, &c.master_z);
            let ds = max_diff(&d.slave_gap, &c.slave_gap);
            let dr = max_diff(&d.reflected_z, &c.reflected_z);
            println!(
                "{layout:?}: force {df:.2e} N, master z {dm:.2e} m, slave gap {ds:.2e} m, reflected {dr:.2e} N"
            );
            assert_eq!(direct.summary.contacts, can.summary.contacts, "{layout:?}");
            assert_eq!(direct.summary.stable, can.summary.stable, "{layout:?}");
            assert!(
                df < force_tol,
                "{layout:?}: contact force differs by {df} N"
            );
            assert!(
                dr < force_tol,
                "{layout:?}: reflected force differs by {dr} N"
            );
            assert!(dm < pos_tol && ds < pos_tol, "{layout:?}: {dm} m, {ds} m");
        }
    }

    /// The thesis's result through the whole path: the teleop supervisor's
    /// Position-Force ticks over CAN FD frames.
    #[test]
    fn through_the_supervisor_over_can_the_notch_still_decides_stability() {
        let cfg = |notch| TappingConfig {
            notch,
            transport: Transport::Can(Layout::Fd),
            supervised: true,
            ..TappingConfig::default()
        };
        let with = tapping_trial(&cfg(true)).unwrap().summary;
        let without = tapping_trial(&cfg(false)).unwrap().summary;
        assert_eq!(with.supervisor_state, Some("Position-Force"), "{with:?}");
        assert_eq!(
            without.supervisor_state,
            Some("Position-Force"),
            "{without:?}"
        );
        assert!(with.stable && with.contacts == 3, "{with:?}");
        assert!(
            !without.stable && without.contacts_per_tap >= 2.5,
            "{without:?}"
        );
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
