//! A set of fault specs turned into what the drivers and the camera source
//! apply: a timeline of device, node and bus states for the simulated rig's
//! CAN devices ([`FaultPlan::injections`]), and the camera faults active at a
//! time ([`FaultPlan::cameras_at`]).
//!
//! Overlapping faults combine: at every start and end of a fault the
//! timeline holds the state of all the faults active then.

use super::spec::{Device, FaultKind, FaultSpec};
use crate::world::devices::Injection;
use drivers::can::Faults;
use drivers::faults::NodeFaults;
use drivers::sim::SimFaults;

/// The faults of one run.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct FaultPlan {
    pub specs: Vec<FaultSpec>,
    /// The control period the rig runs at (s), to turn cycles into time.
    pub period_s: f64,
}

/// What the camera source does wrong at one time.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CameraFaults {
    /// Fraction of frames each camera drops (repeating its last image).
    pub drop: [f64; super::spec::CAMERAS],
    pub black: [bool; super::spec::CAMERAS],
    /// How far the cameras see the peg off its true place (m).
    pub planted_m: f64,
}

impl FaultPlan {
    /// The plan for `specs` on a rig cycling every `period_s`.
    pub fn new(specs: Vec<FaultSpec>, period_s: f64) -> Self {
        FaultPlan { specs, period_s }
    }

    pub fn is_empty(&self) -> bool {
        self.specs.is_empty()
    }

    /// When `spec` ends (s; infinite when it lasts to the end).
    fn end_of(&self, spec: &FaultSpec) -> f64 {
        match (spec.kind, spec.duration_s) {
            // N cycles of silence: the N frames not sent, then back.
            (FaultKind::Silent { cycles, .. }, None) => {
                spec.start_s + f64::from(cycles) * self.period_s
            }
            (_, Some(d)) => spec.start_s + d,
            (_, None) => f64::INFINITY,
        }
    }

    fn active(&self, t: f64) -> impl Iterator<Item = &FaultSpec> {
        self.specs
            .iter()
            .filter(move |s| s.start_s <= t && t < self.end_of(s))
    }

    /// The device, node and bus state at every change, for
    /// [`crate::world::devices::FaultSchedule`], and the driver panics
    /// (once each, at their start).
    pub fn injections(&self) -> Vec<(f64, Injection)> {
        let mut times: Vec<f64> = self
            .specs
            .iter()
            .flat_map(|s| [s.start_s, self.end_of(s)])
            .filter(|t| t.is_finite())
            .collect();
        times.sort_by(f64::total_cmp);
        times.dedup();
        let mut out = Vec::new();
        for t in times {
            let (mut devices, mut node, mut bus) = (
                SimFaults::default(),
                NodeFaults::default(),
                Faults::default(),
            );
            for s in self.active(t) {
                match s.kind {
                    FaultKind::CanLoss { rate } => bus.loss = bus.loss.max(rate),
                    FaultKind::CanCorrupt { how, rate } => {
                        bus.corrupt = bus.corrupt.max(rate);
                        bus.corruption = how;
                    }
                    FaultKind::Silent { device, .. } => match device {
                        Device::Master => devices.master_silent = true,
                        Device::Slave => devices.slave_silent = true,
                        Device::Sensor => devices.sensor_silent = true,
                    },
                    FaultKind::SensorStuck => node.sensor_stuck = true,
                    FaultKind::SensorSpike { newtons } => node.sensor_spike_n += newtons,
                    FaultKind::JointLimit { joint } => node.joint_past_limit = Some(joint),
                    FaultKind::DeadmanRelease => node.deadman_released = true,
                    FaultKind::DriverPanic => {}
                    FaultKind::CameraDrop { .. }
                    | FaultKind::CameraBlack { .. }
                    | FaultKind::PegPlanted { .. }
                    | FaultKind::MailboxFlood { .. } => {}
                }
            }
            out.push((t, Injection::Devices(devices)));
            out.push((t, Injection::Node(node)));
            out.push((t, Injection::Bus(bus)));
        }
        // A driver panic happens once, at its start.
        for s in &self.specs {
            if s.kind == FaultKind::DriverPanic {
                out.push((s.start_s, Injection::DriverPanic));
            }
        }
        out.sort_by(|a, b| a.0.total_cmp(&b.0));
        out
    }

    /// The camera faults at simulated time `t` (s).
    pub fn cameras_at(&self, t: f64) -> CameraFaults {
        let mut c = CameraFaults::default();
        for s in self.active(t) {
            match s.kind {
                FaultKind::CameraDrop { camera, rate } => c.drop[camera] = c.drop[camera].max(rate),
                FaultKind::CameraBlack { camera } => c.black[camera] = true,
                FaultKind::PegPlanted { mm } => c.planted_m = c.planted_m.max(mm * 1e-3),
                _ => {}
            }
        }
        c
    }

    /// The first planted peg: from, until (s), how far off (m).
    pub fn planted(&self) -> Option<(f64, f64, f64)> {
        self.specs.iter().find_map(|s| match s.kind {
            FaultKind::PegPlanted { mm } => Some((s.start_s, self.end_of(s), mm * 1e-3)),
            _ => None,
        })
    }

    /// Mailbox floods: (time, events), in time order.
    pub fn floods(&self) -> Vec<(f64, u32)> {
        let mut f: Vec<(f64, u32)> = self
            .specs
            .iter()
            .filter_map(|s| match s.kind {
                FaultKind::MailboxFlood { events } => Some((s.start_s, events)),
                _ => None,
            })
            .collect();
        f.sort_by(|a, b| a.0.total_cmp(&b.0));
        f
    }

    /// Whether any fault needs the camera source wrapped.
    pub fn touches_cameras(&self) -> bool {
        self.specs.iter().any(|s| {
            matches!(
                s.kind,
                FaultKind::CameraDrop { .. }
                    | FaultKind::CameraBlack { .. }
                    | FaultKind::PegPlanted { .. }
                    | FaultKind::MailboxFlood { .. }
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::spec::parse;
    use super::*;

    fn plan(specs: &[&str]) -> FaultPlan {
        FaultPlan::new(specs.iter().map(|s| parse(s).unwrap()).collect(), 1e-3)
    }

    #[test]
    fn silence_for_n_cycles_ends_after_n_periods() {
        let inj = plan(&["silent:slave:5@2s"]).injections();
        let at: Vec<(f64, bool)> = inj
            .iter()
            .filter_map(|(t, i)| match i {
                Injection::Devices(d) => Some((*t, d.slave_silent)),
                _ => None,
            })
            .collect();
        assert_eq!(at.len(), 2);
        assert_eq!(at[0], (2.0, true));
        assert!((at[1].0 - 2.005).abs() < 1e-12 && !at[1].1, "{at:?}");
    }

    #[test]
    fn overlapping_faults_combine_and_end_separately() {
        let p = plan(&[
            "sensor-stuck@1s+2s",
            "can-loss:0.2@2s",
            "deadman-release@2.5s+0.1s",
        ]);
        let node_at = |t: f64| {
            p.injections()
                .into_iter()
                .filter(|(at, _)| *at <= t)
                .filter_map(|(_, i)| match i {
                    Injection::Node(n) => Some(n),
                    _ => None,
                })
                .next_back()
                .unwrap_or_default()
        };
        assert!(node_at(2.55).sensor_stuck && node_at(2.55).deadman_released);
        assert!(node_at(2.7).sensor_stuck && !node_at(2.7).deadman_released);
        assert!(!node_at(3.1).sensor_stuck);
        let bus_at_end = p
            .injections()
            .into_iter()
            .filter_map(|(_, i)| match i {
                Injection::Bus(b) => Some(b),
                _ => None,
            })
            .next_back()
            .unwrap();
        assert_eq!(bus_at_end.loss, 0.2);
    }

    #[test]
    fn a_driver_panic_is_armed_once_and_leaves_the_devices_alone() {
        let injections = plan(&["driver-panic@1s", "sensor-stuck@1.5s"]).injections();
        let panics: Vec<f64> = injections
            .iter()
            .filter(|(_, i)| *i == Injection::DriverPanic)
            .map(|(t, _)| *t)
            .collect();
        assert_eq!(panics, vec![1.0]);
        let mut schedule = crate::world::devices::FaultSchedule::new(injections);
        let mut taken = schedule.take_driver_panics();
        taken.check(0.5);
        let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| taken.check(1.0)));
        assert!(caught.is_err(), "due at 1 s");
        taken.check(2.0);
    }

    #[test]
    fn camera_faults_are_active_in_their_window() {
        let p = plan(&[
            "camera-black:2@1s+1s",
            "camera-drop:3:0.5@0.5s",
            "peg-planted:40@3s",
        ]);
        assert_eq!(p.cameras_at(0.2), CameraFaults::default());
        let c = p.cameras_at(1.5);
        assert_eq!(c.black, [false, true, false]);
        assert_eq!(c.drop, [0.0, 0.0, 0.5]);
        assert!(!p.cameras_at(2.0).black[1]);
        assert!((p.cameras_at(3.0).planted_m - 0.04).abs() < 1e-12);
        assert!(p.touches_cameras());
        assert!(!plan(&["can-loss:0.1"]).touches_cameras());
    }
}
