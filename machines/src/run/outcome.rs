//! What a run gives back, whatever ran: one [`Outcome`] for the whole rig
//! and for the teleop controller alone (the tapping scenario, the real arms
//! on SocketCAN, a replayed candump log).
//!
//! Everything every run has (the teleop controller's log and cycle times,
//! the CAN link's counts, the supervisors' state changes, faults, runtime
//! metrics and trace) is a field of [`Outcome`]; what only the whole rig
//! has (the peg-in-hole task, the tracker and the cameras, measured against
//! the simulation's truth) is its [`Task`].

use super::config::RigScenario;
use crate::teleop::supervisor::TeleopLog;
use drivers::can::LinkCounters;
use drivers::can::candump::LogEntry;
use runtime::{Notice, ProcessMetrics, TraceRecord};
use view::model_operator::Phase;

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

/// One operator sample of the whole-rig run.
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

/// The whole rig's task: the peg into the hole, seen by the tracker.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Task {
    /// The peg ended in the hole at least the run's inserted depth deep (truth).
    pub inserted: bool,
    /// When the peg first got that deep (s).
    pub task_time_s: Option<f64>,
    /// When the operator judged the task done (s).
    pub operator_done_s: Option<f64>,
    /// The operator's adapted gain and the display noise it estimated (m).
    pub operator_gain: Option<f64>,
    pub operator_noise_m: Option<f64>,
    pub phases: Vec<PhaseChange>,
    /// Peak contact force on the peg (N, truth).
    pub peak_contact_n: f64,
    /// Frame rate of the cameras (Hz): the tracker's and the renderer's budget.
    pub camera_hz: f64,
    /// Wall-clock cost of each tracking cycle and each rendered frame set (us).
    pub tracker_cycle_us: Vec<f64>,
    pub render_us: Vec<f64>,
    pub samples: Vec<Sample>,
    pub tracking: Vec<TrackingSample>,
    /// Messages the view controller sent the teleop controller.
    pub view_messages: usize,
}

/// Everything a run produced.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Outcome {
    pub scenario: RigScenario,
    /// Seed of the simulated rig (none on the real one or a replay).
    pub seed: Option<u64>,
    /// Time run (s; simulated on `Sim`).
    pub seconds: f64,
    /// Wall-clock time of the whole run (s).
    pub wall_s: f64,
    /// The executor the processes ran on (`sim` or `threads`).
    pub executor: &'static str,
    /// On `Threads`: what real-time scheduling the teleop thread got.
    pub realtime: Option<String>,
    /// The teleop controller's log: cycles, peaks, samples and faults.
    pub teleop: TeleopLog,
    /// Wall-clock cost of each 1 kHz teleop tick (us).
    pub teleop_cycle_us: Vec<f64>,
    pub link: LinkCounters,
    pub dispatches: u64,
    pub state_changes: Vec<StateChange>,
    /// Each supervisor's final state.
    pub final_states: Vec<(String, String)>,
    /// Every fault: the runtime's notices, the teleop log's faults, tracker
    /// failures, and trace records that ended in an exception or error.
    pub faults: Vec<String>,
    /// The whole rig's task (none for the teleop controller alone).
    pub task: Option<Task>,
    /// What each link of the whole rig carried and what the faults dropped
    /// (empty for the teleop controller alone).
    pub accounting: crate::faults::Accounting,
    /// Each process's runtime metrics (wall clock on `Threads`, virtual on `Sim`).
    #[serde(skip)]
    pub metrics: Vec<(String, ProcessMetrics)>,
    #[serde(skip)]
    pub trace: Vec<TraceRecord>,
    /// Every frame on the bus, when the run recorded them.
    #[serde(skip)]
    pub can_log: Vec<LogEntry>,
}

impl Outcome {
    /// The whole rig inserted the peg (never for the teleop controller alone).
    pub fn inserted(&self) -> bool {
        self.task.as_ref().is_some_and(|t| t.inserted)
    }

    /// `process`'s final state ("" if it did not run).
    pub fn final_state(&self, process: &str) -> &str {
        self.final_states
            .iter()
            .find(|(p, _)| p == process)
            .map_or("", |(_, s)| s)
    }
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

/// `process`'s state changes as `EVENT FROM -> TO`, in order, without the
/// tracker's brief Locked -> Degraded -> Locked excursions: how two runs of
/// one seed on different executors or hosts are compared. On the wall
/// clock the times move with the machine's load, and which camera frames a
/// busy tracker gets to decides such an excursion; the states the
/// supervisors go through otherwise do not move. A Lost, and every other
/// change, stays.
pub fn settled_sequence(changes: &[StateChange], process: &str) -> Vec<String> {
    const DEGRADE: &str = "Track-Degraded Locked -> Degraded";
    const RELOCK: &str = "Locked-On Degraded -> Locked";
    let mut out: Vec<String> = Vec::new();
    for c in changes.iter().filter(|c| c.process == process) {
        let line = format!("{} {} -> {}", c.event, c.from, c.to);
        if line == RELOCK && out.last().is_some_and(|l| l == DEGRADE) {
            out.pop();
        } else {
            out.push(line);
        }
    }
    out
}

/// Each process's last state in `trace`, in the order they first appear.
pub fn final_states(trace: &[TraceRecord]) -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = Vec::new();
    for r in trace {
        match out.iter_mut().find(|(p, _)| p == &*r.process) {
            Some((_, s)) => *s = r.to.to_string(),
            None => out.push((r.process.to_string(), r.to.to_string())),
        }
    }
    out
}

/// A run's faults: the runtime's `notices` (terminations are the Shutdown
/// asked for), the teleop log's faults, `others` (already prefixed with the
/// process) and the dispatches that ended in an exception, error or panic.
pub fn faults(
    notices: impl IntoIterator<Item = Notice>,
    teleop: &TeleopLog,
    others: impl IntoIterator<Item = String>,
    trace: &[TraceRecord],
) -> Vec<String> {
    let mut faults: Vec<String> = notices
        .into_iter()
        .filter(|n| !matches!(n, Notice::Terminated { .. }))
        .map(|n| format!("{n:?}"))
        .collect();
    faults.extend(teleop.faults.iter().map(|f| format!("teleop: {f}")));
    faults.extend(others);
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
    faults
}
