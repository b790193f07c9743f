//! The whole-rig run on the runtime's deterministic scheduler.
//!
//! Three supervisors are processes of one [`Sim`] on a virtual clock:
//!
//! - `teleop` (`fsm/teleop.fsm`), ticked at 1 kHz, driving the simulated rig
//!   over its virtual CAN bus ([`WorkcellIo`]);
//! - `tracker` (`fsm/tracker.fsm`), sent a `Frame` per synchronised set of
//!   three rendered camera images, publishing the peg's and the hole's poses;
//! - `view` (`fsm/view.fsm`), sent a `Pose-Update` for every published set
//!   of poses, filtering them for display and publishing the [`ViewFrame`].
//!
//! Outside the supervisors, as devices and people are: the frame grabber
//! (renders the workcell from the simulation's truth at the camera rate) and
//! the model operator (reads the displayed poses at its sample rate and moves
//! its hand, which holds the master). Boards carry the latest values
//! between them. The run returns data ([`Outcome`]); nothing here prints.

use super::io::{HandInput, Truth, WorkcellIo};
use super::layout::{Workcell, WorkcellSpec};
use super::operator::{HandMapping, operator_config};
use super::supervisors::{SharedLink, SharedTimes, TeleopHandback, TimedTeleop, TimedTracker};
use super::watch::Watched;
use crate::rig::io::SimCanRig;
use crate::rig::teleop::{
    Event as TeleopEvent, Machine as TeleopMachine, TeleopActions, TeleopConfig,
};
use crate::tracker::supervisor::{
    Event as TrackerEvent, LockPolicy, Machine as TrackerMachine, TrackedPoses, TrackerActions,
    TrackerInput,
};
use crate::view::{
    Event as ViewEvent, Machine as ViewMachine, ObjectPose, ViewActions, ViewConfig, ViewFrame,
    ViewInput,
};
use drivers::can::{Layout, LinkCounters};
use drivers::sim::RigConfig;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use runtime::{Process, Reply, Sim, StopMode, Timer, TraceRecord, Tracer, board};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tracking::tracker::{Tracker, TrackerConfig};
use view::model_operator::{ModelOperator, OperatorConfig, Phase};
use view::viewpoint::{ViewPair, Viewpoint};
use vision::render::{RenderConfig, Renderer, SceneObject};
use vision::source::FrameSet;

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
    #[serde(skip)]
    pub trace: Vec<TraceRecord>,
}

/// Run `rig`, calling `observe` after every operator sample.
pub fn run(rig: &WholeRig, mut observe: impl FnMut(&Progress<'_>)) -> Result<Outcome, String> {
    check(rig)?;
    let started = Instant::now();
    let mut rig_config = RigConfig {
        seed: rig.seed,
        ..RigConfig::default()
    };
    let cell = Workcell::new(rig.spec, &rig_config);
    rig_config.environment = cell.environment();
    rig_config.slave_start = cell.slave_start;
    let mut teleop_config = TeleopConfig {
        puma: rig_config.puma.clone(),
        master: rig_config.master.clone(),
        ..TeleopConfig::default()
    };
    teleop_config.backward.force_ratio = rig.force_ratio;
    teleop_config.forward.scale = rig.motion_scale;
    let mapping = HandMapping {
        start_hand: cell.peg_start,
        home: rig_config.master.home(),
        alignment: teleop_config.forward.alignment,
        scale: teleop_config.forward.scale,
    };
    let camera_period = 1.0 / rig.camera_hz;

    let tracer = Tracer::ring(1 << 20);
    let mut sim = Sim::new();
    let notices = sim.notices();
    let times = SharedTimes::default();

    // The teleop controller on the simulated rig.
    let (mut hand_out, hand_in) = board(HandInput::default());
    let (truth_out, truth_in) = board(Truth {
        t: 0.0,
        peg: cell.peg_start,
        contact: Vector3::zeros(),
        peak_contact: 0.0,
    });
    let io = WorkcellIo::new(
        SimCanRig::new(rig_config.clone(), rig.layout),
        hand_in,
        truth_out,
        cell.tool_to_peg(),
    );
    let handback = Arc::new(Mutex::new(None::<TeleopHandback>));
    let (teleop_machine, teleop_state) = Watched::new(TeleopMachine::new(TimedTeleop::new(
        TeleopActions::new(io, teleop_config),
        times.clone(),
        handback.clone(),
    )));
    let teleop = sim.add(
        Process::new("teleop", teleop_machine, ())
            .timer(Timer::every(
                Duration::from_millis(1),
                TeleopEvent::Tick,
                (),
            ))
            .tracer(&tracer),
    );

    // The tracker over the three cameras.
    let (poses_out, poses_in) = board(TrackedPoses::default());
    let mut tracker = Tracker::new(
        cell.cameras.iter().map(|v| v.camera).collect(),
        TrackerConfig {
            frame_interval: camera_period,
            // The operator's ballistic reach accelerates the peg at several
            // m/s^2: the filter must allow for it or the gate loses the peg.
            process_noise: tracking::kalman::ProcessNoise {
                translation: 3.0,
                ..tracking::kalman::ProcessNoise::default()
            },
            seed: rig.seed,
            ..TrackerConfig::default()
        },
    );
    let hole_index = tracker.add_object("hole", cell.block_model(), cell.hole);
    let peg_index = tracker.add_object("peg", cell.peg_model(), cell.peg_start);
    let (tracker_machine, tracker_state) = Watched::new(TrackerMachine::new(TimedTracker::new(
        TrackerActions::new(tracker, LockPolicy::default(), poses_out),
        times.clone(),
    )));
    let tracker =
        sim.add(Process::new("tracker", tracker_machine, TrackerInput::None).tracer(&tracer));

    // The view controller: two viewpoints on the task.
    let target =
        Point3::from((cell.hole.translation.vector + cell.peg_start.translation.vector) * 0.5);
    let views = ViewPair::new(
        Viewpoint::new(target, 0.0, 0.6),
        Viewpoint::new(target, std::f64::consts::FRAC_PI_2, 0.8),
    );
    let (frame_out, frame_in) = board(ViewFrame::default());
    let link = SharedLink::default();
    let view_actions = ViewActions::new(
        link.clone(),
        views,
        ViewConfig {
            tracker_period: camera_period,
            ..ViewConfig::default()
        },
    )
    .map_err(|e| format!("view controller: {e}"))?
    .with_board(frame_out);
    let (view_machine, view_state) = Watched::new(ViewMachine::new(view_actions));
    let view = sim.add(Process::new("view", view_machine, ViewInput::Nothing).tracer(&tracer));

    // The tracker is told its cameras are there, given its first poses
    // (off by `init_error`, as picked by hand) and turned on.
    let timeout = Duration::from_millis(100);
    let post = |e: runtime::SendError| format!("tracker: {e}");
    tracker
        .post(TrackerEvent::CameraFound, TrackerInput::None)
        .map_err(post)?;
    let init = vec![
        perturbed(&cell.hole, rig.init_error),
        perturbed(&cell.peg_start, rig.init_error),
    ];
    for (event, input) in [
        (TrackerEvent::InitPose, TrackerInput::Poses(init)),
        (TrackerEvent::TurnTrackerOn, TrackerInput::None),
    ] {
        match sim.send(&tracker, event, input, timeout) {
            Ok(Reply::Ok) => {}
            Ok(Reply::Error) => return Err(format!("tracker refused {event}")),
            Err(e) => return Err(format!("tracker: {e}")),
        }
    }

    let mut operator = ModelOperator::new(
        operator_config(&rig.operator, &cell),
        rig.seed,
        cell.peg_start,
    );
    let sample_hz = rig.operator.sample_hz;
    let step = Duration::from_nanos((1e9 / sample_hz).round() as u64);
    let camera_every = ((sample_hz / rig.camera_hz).round() as u64).max(1);
    let mut renderer = Renderer::new(RenderConfig {
        seed: rig.seed,
        ..RenderConfig::default()
    });
    let (block_mesh, peg_mesh) = (cell.block_mesh(), cell.peg_mesh());

    let mut samples = Vec::new();
    let mut tracking = Vec::new();
    let mut render_us = Vec::new();
    let mut phases = vec![PhaseChange {
        t: 0.0,
        phase: operator.phase(),
    }];
    let mut task_time = None;
    let mut done_at = None;
    let mut poses_version = 0;
    let mut peg_error_mm = None;
    let mut frame_seq = 0u64;
    let mut k = 0u64;
    loop {
        let now = step * k as u32;
        sim.run_until(now);
        let t = now.as_secs_f64();
        let truth = truth_in.get();

        // The frame grabber: three images of the workcell as it is now.
        if k.is_multiple_of(camera_every) {
            let scene = [
                SceneObject::new(block_mesh.clone(), cell.hole),
                SceneObject::new(peg_mesh.clone(), truth.peg),
            ];
            let drawn = Instant::now();
            let images = renderer.render_all(&cell.cameras, &scene, frame_seq);
            render_us.push(drawn.elapsed().as_secs_f64() * 1e6);
            let set = FrameSet {
                seq: frame_seq,
                timestamp: t,
                images,
            };
            frame_seq += 1;
            tracker
                .post(TrackerEvent::Frame, TrackerInput::Frame(Arc::new(set)))
                .map_err(post)?;
            sim.settle();
            if let Some(poses) = poses_in.newer_than(poses_version) {
                poses_version = poses.version;
                if let Some(s) = tracking_sample(
                    t,
                    &poses.value,
                    [hole_index, peg_index],
                    [&cell.hole, &truth.peg],
                ) {
                    peg_error_mm = Some(s.peg_mm);
                    tracking.push(s);
                }
                let objects = poses
                    .value
                    .objects
                    .iter()
                    .map(|o| ObjectPose {
                        name: o.name.clone(),
                        pose: o.pose,
                    })
                    .collect();
                view.post(ViewEvent::PoseUpdate, ViewInput::Objects(objects))
                    .map_err(|e| format!("view: {e}"))?;
                sim.settle();
            }
        }

        // The operator looks at the display and moves its hand.
        let shown = frame_in.latest();
        let seen = |name: &str| {
            shown
                .value
                .objects
                .iter()
                .find(|o| o.name == name)
                .map(|o| o.pose)
        };
        let (seen_peg, seen_hole) = (seen("peg"), seen("hole"));
        if let (Some(peg), Some(hole)) = (seen_peg, seen_hole) {
            let command = operator.step(&peg, &hole);
            hand_out.publish(HandInput {
                offset: mapping.offset_from_home(&command.hand),
                deadman: command.deadman,
            });
        }
        let phase = operator.phase();
        if phases.last().map(|p| p.phase) != Some(phase) {
            phases.push(PhaseChange { t, phase });
            if phase == Phase::Done {
                done_at.get_or_insert(t);
            }
        }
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
        let states = [
            ("teleop", teleop_state.get().to_string()),
            ("tracker", tracker_state.get().to_string()),
            ("view", view_state.get().to_string()),
        ];
        observe(&Progress {
            t,
            limit_s: rig.limit_s,
            phase,
            states: &states,
            view: &shown.value,
            view_version: shown.version,
            peg_error_mm,
        });
        let finished = done_at.is_some_and(|d| t >= d + rig.linger_s);
        if finished || t >= rig.limit_s {
            break;
        }
        k += 1;
    }

    // Ask each supervisor to end through its own mailbox, then stop.
    let _ = teleop.post(TeleopEvent::Shutdown, ());
    let _ = tracker.post(TrackerEvent::Shutdown, TrackerInput::None);
    let _ = view.post(ViewEvent::Shutdown, ViewInput::Nothing);
    let final_states = vec![
        ("teleop".to_string(), teleop_state.get().to_string()),
        ("tracker".to_string(), tracker_state.get().to_string()),
        ("view".to_string(), view_state.get().to_string()),
    ];
    sim.settle();
    let seconds = sim.now().as_secs_f64();
    let _ = sim.shutdown(StopMode::Drain);
    let wall_s = started.elapsed().as_secs_f64();

    let trace = tracer.records();
    let handback = handback
        .lock()
        .map_err(|_| "the teleop log was poisoned".to_string())?
        .take()
        .ok_or("the teleop machine did not hand back its log")?;
    let times = times
        .lock()
        .map_err(|_| "the cycle times were poisoned".to_string())?
        .clone();
    // Terminations are the Shutdown asked for; faults and recovered panics count.
    let mut faults: Vec<String> = notices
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
    let view_messages = link.sent.lock().map(|s| s.len()).unwrap_or(0);
    let last_depth = samples.last().map(|s: &Sample| s.depth);
    let inserted = task_time.is_some()
        && last_depth.is_some_and(|d| d >= rig.inserted_depth)
        && cell.inserted(&truth_in.get().peg, rig.inserted_depth);
    Ok(Outcome {
        seed: rig.seed,
        seconds,
        inserted,
        task_time_s: task_time,
        operator_done_s: done_at,
        operator_gain: operator.gain(),
        operator_noise_m: operator.noise_estimate(),
        phases,
        peak_contact_n: truth_in.get().peak_contact,
        peak_wrist_n: handback.log.peak_force,
        peak_reflected_n: handback.log.peak_reflected,
        teleop_cycle_us: times.teleop_us,
        tracker_cycle_us: times.tracker_us,
        render_us,
        wall_s,
        state_changes: state_changes(&trace),
        faults,
        final_states,
        link: handback.link,
        dispatches: trace.len() as u64,
        samples,
        tracking,
        view_messages,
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

/// `pose` off by `error.0` m along (1, -1, 1)/sqrt 3 and `error.1` rad about (1, 1, 0)/sqrt 2.
fn perturbed(pose: &Isometry3<f64>, error: (f64, f64)) -> Isometry3<f64> {
    let dt = Vector3::new(1.0, -1.0, 1.0).normalize() * error.0;
    let dr = UnitQuaternion::from_scaled_axis(Vector3::new(1.0, 1.0, 0.0).normalize() * error.1);
    Isometry3::from_parts(
        Translation3::from(pose.translation.vector + dt),
        dr * pose.rotation,
    )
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
