//! The whole-rig run: the processes and links of [`crate::wiring`] on one
//! executor, and the results collected from their boards.
//!
//! The run only advances time and reads: the truth (the world's), the
//! tracker's poses, the display and the operator's status, once per
//! operator sample, into an [`Outcome`]. Every message between processes
//! travels through their mailboxes. On `Sim` (the default) the run is
//! deterministic; on `Threads` the processes run on the wall clock and the
//! run reads the boards as it goes. Nothing here prints.

use super::io::Truth;
use super::layout::{Workcell, WorkcellSpec};
use crate::tracker::supervisor::TrackedPoses;
use crate::view::ViewFrame;
use crate::wiring::operator::Glance;
use crate::wiring::{self, build::look_time};
use drivers::can::{Layout, LinkCounters};
use drivers::sim::RigConfig;
use nalgebra::Isometry3;
use runtime::{ExecutorKind, ProcessMetrics, StopMode, TraceRecord};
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
        }
    }
}

impl WholeRig {
    /// The workcell this run lays out (the same for every seed).
    pub fn workcell(&self) -> Workcell {
        Workcell::new(self.spec, &RigConfig::default())
    }
}

/// What the run looks like now (given to the caller's observer every
/// operator sample).
#[derive(Debug, Clone, Copy)]
pub struct Progress<'a> {
    /// Simulated time (s).
    pub t: f64,
    pub limit_s: f64,
    pub phase: Phase,
    /// Each supervisor's state, in the order teleop, tracker, view.
    pub states: &'a [(&'static str, String); 3],
    /// What the view controller shows.
    pub view: &'a ViewFrame,
    /// The view frame's version: changes when the view controller publishes.
    pub view_version: u64,
    /// Latest tracking error of the peg (mm), once tracked.
    pub peg_error_mm: Option<f64>,
    /// The simulation's truth (drawn as the arm, the ghost and the force).
    pub truth: &'a Truth,
    /// What the web viewer reads from the rig's processes.
    pub taps: &'a super::display::Taps,
}

/// A change of a supervisor's state.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StateChange {
    pub t: f64,
    pub process: String,
    pub event: String,
    pub from: String,
    pub to: String,
}

/// The operator entering a phase.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PhaseChange {
    pub t: f64,
    pub phase: Phase,
}

/// One operator sample of the run.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Sample {
    pub t: f64,
    /// The peg's true position and the view controller's displayed one (m).
    pub peg: [f64; 3],
    pub peg_shown: Option<[f64; 3]>,
    /// The peg end's depth below the mouth (m, positive inside) and its
    /// distance from the hole's axis (m), true.
    pub depth: f64,
    pub off_axis: f64,
    /// Contact force on the peg (N), true.
    pub contact: f64,
    pub phase: Phase,
}

/// The tracking error of one frame set.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TrackingSample {
    pub t: f64,
    /// Translation (mm) and rotation (deg) error of the peg and of the hole.
    pub peg_mm: f64,
    pub peg_deg: f64,
    pub hole_mm: f64,
    pub hole_deg: f64,
    /// Whether the tracker measured each (else its prediction stands).
    pub peg_tracked: bool,
    pub hole_tracked: bool,
}

/// Everything a run produced.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Outcome {
    pub seed: u64,
    /// Simulated time run (s).
    pub seconds: f64,
    /// The peg ended in the hole at least `inserted_depth` deep (truth).
    pub inserted: bool,
    /// When the peg first got that deep (s).
    pub task_time_s: Option<f64>,
    /// When the operator judged the task done (s).
    pub operator_done_s: Option<f64>,
    /// The operator's adapted gain and the display noise it estimated (m).
    pub operator_gain: Option<f64>,
    pub operator_noise_m: Option<f64>,
    pub phases: Vec<PhaseChange>,
    /// Peak contact force (truth), wrist force (sensor) and force reflected
    /// to the master (N).
    pub peak_contact_n: f64,
    pub peak_wrist_n: f64,
    pub peak_reflected_n: f64,
    /// Wall-clock cost of each cycle (microseconds).
    pub teleop_cycle_us: Vec<f64>,
    pub tracker_cycle_us: Vec<f64>,
    pub render_us: Vec<f64>,
    /// Wall-clock time of the whole run (s).
    pub wall_s: f64,
    pub state_changes: Vec<StateChange>,
    /// Every fault: the runtime's notices, the teleop log's faults, tracker
    /// failures, and trace records that ended in an exception or error.
    pub faults: Vec<String>,
    /// Each supervisor's final state.
    pub final_states: Vec<(String, String)>,
    pub link: LinkCounters,
    pub dispatches: u64,
    pub samples: Vec<Sample>,
    pub tracking: Vec<TrackingSample>,
    /// Messages the view controller sent the teleop controller.
    pub view_messages: usize,
    /// The executor the processes ran on.
    pub executor: &'static str,
    /// On `Threads`: what real-time scheduling the teleop thread got.
    pub realtime: Option<String>,
    /// Each process's runtime metrics (wall clock on `Threads`, virtual on `Sim`).
    #[serde(skip)]
    pub metrics: Vec<(String, ProcessMetrics)>,
    #[serde(skip)]
    pub trace: Vec<TraceRecord>,
}

/// Run `rig`, calling `observe` after every operator sample.
pub fn run(rig: &WholeRig, mut observe: impl FnMut(&Progress<'_>)) -> Result<Outcome, String> {
    check(rig)?;
    let started = Instant::now();
    let mut w = wiring::build(rig, rig.executor)?;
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

    // Ask each process to end through its own mailbox, then stop.
    let _ = w.operator.post(wiring::operator::Event::Shutdown, ());
    let _ = w.grabber.post(wiring::grabber::Event::Shutdown, ());
    let _ = w.teleop.post(crate::rig::teleop::Event::Shutdown, ());
    let _ = w.tracker.post(
        crate::tracker::supervisor::Event::Shutdown,
        crate::tracker::supervisor::TrackerInput::None,
    );
    let _ = w.view.post(
        crate::view::Event::Shutdown,
        crate::view::ViewInput::Nothing,
    );
    let final_states: Vec<(String, String)> = w
        .states
        .now()
        .into_iter()
        .map(|(p, s)| (p.to_string(), s))
        .collect();
    w.executor.settle();
    let seconds = w.executor.now().as_secs_f64();
    let executor = w.executor.kind().name();
    let _ = w.executor.shutdown(StopMode::Drain);
    let metrics = vec![
        (wiring::TELEOP.to_string(), w.teleop.metrics()),
        (wiring::TRACKER.to_string(), w.tracker.metrics()),
        (wiring::VIEW.to_string(), w.view.metrics()),
        (wiring::GRABBER.to_string(), w.grabber.metrics()),
        (wiring::OPERATOR.to_string(), w.operator.metrics()),
    ];
    let wall_s = started.elapsed().as_secs_f64();

    let trace = w.tracer.records();
    let handback = w
        .handback
        .lock()
        .map_err(|_| "the teleop log was poisoned".to_string())?
        .take()
        .ok_or("the teleop machine did not hand back its log")?;
    let times = w
        .times
        .lock()
        .map_err(|_| "the cycle times were poisoned".to_string())?
        .clone();
    // Terminations are the Shutdown asked for; faults and recovered panics count.
    let mut faults: Vec<String> = w
        .notices
        .try_iter()
        .filter(|n| !matches!(n, runtime::Notice::Terminated { .. }))
        .map(|n| format!("{n:?}"))
        .collect();
    faults.extend(handback.log.faults.iter().map(|f| format!("teleop: {f}")));
    faults.extend(
        times
            .tracker_failures
            .iter()
            .map(|f| format!("tracker: {f}")),
    );
    faults.extend(
        trace
            .iter()
            // The dialogs raise ordinary events too (Devices-Ready, Locked-On):
            // only their Exception event, errors and panics are faults.
            .filter(|r| {
                matches!(&*r.outcome, "error" | "panic") || r.raised.as_deref() == Some("Exception")
            })
            .map(|r| {
                format!(
                    "{}: {} at {:.3} s ({})",
                    r.process,
                    r.event.as_deref().unwrap_or("start"),
                    r.t as f64 * 1e-9,
                    r.outcome
                )
            }),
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
        seed: rig.seed,
        seconds,
        inserted,
        task_time_s: task_time,
        operator_done_s: status.done_at,
        operator_gain: status.gain,
        operator_noise_m: status.noise_m,
        phases,
        peak_contact_n: truth.peak_contact,
        peak_wrist_n: handback.log.peak_force,
        peak_reflected_n: handback.log.peak_reflected,
        teleop_cycle_us: times.teleop_us,
        tracker_cycle_us: times.tracker_us,
        render_us: times.render_us,
        wall_s,
        state_changes: state_changes(&trace),
        faults,
        final_states,
        link: handback.link,
        dispatches: trace.len() as u64,
        samples,
        tracking,
        view_messages,
        executor,
        realtime: w.realtime.clone(),
        metrics,
        trace,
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

/// The dispatches that moved a supervisor to another state.
pub fn state_changes(trace: &[TraceRecord]) -> Vec<StateChange> {
    trace
        .iter()
        .filter(|r| r.from.as_deref().is_some_and(|from| from != &*r.to))
        .map(|r| StateChange {
            t: r.t as f64 * 1e-9,
            process: r.process.to_string(),
            event: r.event.as_deref().unwrap_or("").to_string(),
            from: r.from.as_deref().unwrap_or("").to_string(),
            to: r.to.to_string(),
        })
        .collect()
}
