//! The whole-rig run: the processes and links of [`crate::wiring`] on one
//! executor, and the results collected from their boards.
//!
//! The run only advances time and reads: the truth (the world's), the
//! tracker's poses, the display and the operator's status, once per
//! operator sample, into an [`Outcome`]. Every message between processes
//! travels through their mailboxes. On `Sim` (the default) the run is
//! deterministic; on `Threads` the processes run on the wall clock and the
//! run reads the boards as it goes. Nothing here prints.

use super::config::RigScenario;
use super::outcome::{self, Outcome, PhaseChange, Sample, Task, TrackingSample};
use super::scenario::Progress;
use crate::tracker::supervisor::TrackedPoses;
use crate::wiring::operator::Glance;
use crate::wiring::{self, TRACKER, build::look_time};
use crate::world::layout::{Workcell, WorkcellSpec};
use drivers::can::Layout;
use drivers::sim::RigConfig;
use nalgebra::Isometry3;
use runtime::{ExecutorKind, StopMode};
use std::time::Instant;
use view::model_operator::{OperatorConfig, Phase};

/// What to run.
#[derive(Debug, Clone)]
pub struct WholeRig {
    /// Seed of the simulated rig, the cameras' noise and the operator.
    pub seed: u64,
    /// Give up after this much simulated time (s).
    pub limit_s: f64,
    /// Keep running this long after the operator is done (s).
    pub linger_s: f64,
    /// Frame rate of the three cameras (Hz).
    pub camera_hz: f64,
    pub spec: WorkcellSpec,
    /// The model operator (its depth is set from the hole by [`operator_config`]).
    pub operator: OperatorConfig,
    /// CAN frame layout on the virtual bus.
    pub layout: Layout,
    /// Error of the tracker's initial poses (m along a fixed direction, rad
    /// about a fixed axis), as from picked points.
    pub init_error: (f64, f64),
    /// How deep the peg's end must be below the mouth to count as inserted (m).
    pub inserted_depth: f64,
    /// Force reflection ratio of the teleop controller.
    pub force_ratio: f64,
    /// Slave displacement per master displacement: the task's travel must
    /// fit the master's workspace (a cylinder 50 mm in radius, 120 mm long).
    pub motion_scale: f64,
    /// The operator's look around before the task (switch and move the camera).
    pub glance: Glance,
    /// The tracker's position accuracy the impact control allows for (m).
    pub tracker_sigma: f64,
    /// Which executor runs the processes.
    pub executor: ExecutorKind,
    /// Log every CAN frame (candump format) into the outcome.
    pub record_can: bool,
    /// Faults injected into the drivers and the camera source.
    pub faults: crate::faults::FaultPlan,
    /// Records the trace ring keeps (a soak streams it out as it runs).
    pub trace_capacity: usize,
    /// Where the grabber's images come from (rendered by default).
    pub cameras: crate::wiring::grabber::CameraSlot,
}

impl Default for WholeRig {
    fn default() -> Self {
        let spec = WorkcellSpec::default();
        WholeRig {
            seed: 1,
            limit_s: 30.0,
            linger_s: 0.5,
            camera_hz: 25.0,
            spec,
            operator: OperatorConfig::default(),
            layout: Layout::Fd,
            init_error: (0.002, 0.01),
            inserted_depth: 0.02,
            force_ratio: 0.5,
            motion_scale: 2.0,
            glance: Glance::default(),
            tracker_sigma: 0.001,
            executor: ExecutorKind::Sim,
            record_can: false,
            faults: crate::faults::FaultPlan::default(),
            trace_capacity: 1 << 20,
            cameras: Default::default(),
        }
    }
}

impl WholeRig {
    /// The workcell this run lays out (the same for every seed).
    pub fn workcell(&self) -> Workcell {
        Workcell::new(self.spec, &RigConfig::default())
    }
}

/// Run `rig`, calling `observe` after every operator sample.
pub fn run(rig: &WholeRig, mut observe: impl FnMut(&Progress<'_>)) -> Result<Outcome, String> {
    check(rig)?;
    let started = Instant::now();
    let mut w = wiring::build(rig, rig.executor)?;
    // The recorder is the virtual bus's own log, taken after the run.
    if rig.record_can {
        w.bus.start_log("vcan0");
    }
    let cell = w.cell.clone();

    let mut samples = Vec::new();
    let mut tracking = Vec::new();
    let mut phases: Vec<PhaseChange> = Vec::new();
    let mut task_time = None;
    let mut poses_version = 0;
    let mut peg_error_mm = None;
    let mut k = 0u64;
    loop {
        // Just after the operator's k-th look: everything it caused is done.
        let at = look_time(rig, k);
        w.executor
            .run_until(at + std::time::Duration::from_micros(1));
        let t = (at - look_time(rig, 0)).as_secs_f64();
        let truth = w.truth.get();
        if let Some(poses) = w.poses.newer_than(poses_version) {
            poses_version = poses.version;
            if let Some(s) = tracking_sample(
                t,
                &poses.value,
                [w.hole_index, w.peg_index],
                [&cell.hole, &truth.peg],
            ) {
                peg_error_mm = Some(s.peg_mm);
                tracking.push(s);
            }
        }
        let status = w.status.get();
        let phase = status.phase.unwrap_or(Phase::Ballistic);
        if phases.last().map(|p| p.phase) != Some(phase) {
            phases.push(PhaseChange { t, phase });
        }
        let shown = w.display.latest();
        let seen_peg = shown
            .value
            .objects
            .iter()
            .find(|o| o.name == "peg")
            .map(|o| o.pose);
        let (depth, off_axis) = cell.insertion(&truth.peg);
        if task_time.is_none() && cell.inserted(&truth.peg, rig.inserted_depth) {
            task_time = Some(t);
        }
        let p = truth.peg.translation.vector;
        samples.push(Sample {
            t,
            peg: [p.x, p.y, p.z],
            peg_shown: seen_peg.map(|s| {
                let v = s.translation.vector;
                [v.x, v.y, v.z]
            }),
            depth,
            off_axis,
            contact: truth.contact.norm(),
            phase,
        });
        let states = w.states.now();
        observe(&Progress {
            t,
            limit_s: rig.limit_s,
            phase,
            states: &states,
            view: &shown.value,
            view_version: shown.version,
            peg_error_mm,
            truth: &truth,
            taps: &w.taps,
        });
        let finished = status.done_at.is_some_and(|d| t >= d + rig.linger_s);
        if finished || t >= rig.limit_s {
            break;
        }
        k += 1;
    }

    let final_states = w.end();
    let seconds = w.executor.now().as_secs_f64();
    let executor = w.executor.kind().name();
    let _ = w.executor.shutdown(StopMode::Drain);
    let metrics = vec![
        (wiring::TELEOP.to_string(), w.teleop.metrics()),
        (wiring::TRACKER.to_string(), w.tracker.metrics()),
        (wiring::VIEW.to_string(), w.view.metrics()),
        (wiring::GRABBER.to_string(), w.grabber.metrics()),
        (wiring::WORLD.to_string(), w.world.metrics()),
        (wiring::OPERATOR.to_string(), w.operator.metrics()),
    ];
    let wall_s = started.elapsed().as_secs_f64();

    let trace = w.tracer.records();
    let handback = crate::run::hooks::TeleopHandback::take(&w.handback)?;
    let times = w
        .times
        .lock()
        .map_err(|_| "the cycle times were poisoned".to_string())?
        .clone();
    let faults = outcome::faults(
        w.notices.try_iter(),
        &handback.log,
        times
            .tracker_failures
            .iter()
            .map(|f| format!("{TRACKER}: {f}")),
        &trace,
    );
    let view_messages = trace
        .iter()
        .filter(|r| {
            &*r.process == wiring::TELEOP
                && matches!(
                    r.event.as_deref(),
                    Some("Camera-Move-Requested" | "Camera-Move-Released")
                )
        })
        .count();
    let last_depth = samples.last().map(|s: &Sample| s.depth);
    let truth = w.truth.get();
    let inserted = task_time.is_some()
        && last_depth.is_some_and(|d| d >= rig.inserted_depth)
        && cell.inserted(&truth.peg, rig.inserted_depth);
    let status = w.status.get();
    Ok(Outcome {
        scenario: RigScenario::WholeRig,
        seed: Some(rig.seed),
        seconds,
        wall_s,
        executor,
        realtime: w.realtime.clone(),
        accounting: crate::faults::account::of(&w.probes, &trace, &handback.link),
        teleop: handback.log,
        teleop_cycle_us: times.teleop_us,
        link: handback.link,
        dispatches: trace.len() as u64,
        state_changes: outcome::state_changes(&trace),
        final_states,
        faults,
        task: Some(Task {
            inserted,
            task_time_s: task_time,
            operator_done_s: status.done_at,
            operator_gain: status.gain,
            operator_noise_m: status.noise_m,
            phases,
            peak_contact_n: truth.peak_contact,
            camera_hz: rig.camera_hz,
            tracker_cycle_us: times.tracker_us,
            render_us: times.render_us,
            samples,
            tracking,
            view_messages,
        }),
        metrics,
        trace,
        can_log: if rig.record_can {
            w.bus.take_log()
        } else {
            Vec::new()
        },
    })
}
fn check(rig: &WholeRig) -> Result<(), String> {
    let positive = |what: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(format!("whole rig: {what} must be positive, not {v}"))
        }
    };
    positive("the time limit", rig.limit_s)?;
    positive("the camera rate", rig.camera_hz)?;
    positive("the operator's sample rate", rig.operator.sample_hz)?;
    if rig.camera_hz > rig.operator.sample_hz {
        return Err(format!(
            "whole rig: the camera rate ({} Hz) cannot exceed the operator's sample rate ({} Hz)",
            rig.camera_hz, rig.operator.sample_hz
        ));
    }
    Ok(())
}

/// The tracking errors of one published set of poses against the truth
/// (`indices` and `truth` in the order hole, peg).
fn tracking_sample(
    t: f64,
    poses: &TrackedPoses,
    indices: [usize; 2],
    truth: [&Isometry3<f64>; 2],
) -> Option<TrackingSample> {
    let hole = poses.objects.get(indices[0])?;
    let peg = poses.objects.get(indices[1])?;
    let (hole_mm, hole_deg) = tracking::experiments::pose_error(&hole.pose, truth[0]);
    let (peg_mm, peg_deg) = tracking::experiments::pose_error(&peg.pose, truth[1]);
    Some(TrackingSample {
        t,
        peg_mm,
        peg_deg,
        hole_mm,
        hole_deg,
        peg_tracked: peg.tracked,
        hole_tracked: hole.tracked,
    })
}
