//! The figures of a run ([`Figures`], the report's `summary.json`) and its
//! human-readable summary, for every scenario: what every run has, and the
//! whole rig's task ([`TaskFigures`]) when it ran.

use super::config::RigScenario;
use super::outcome::{Outcome, StateChange, Task, TrackingSample};
use view::model_operator::Phase;

/// Order statistics of a set of cycle times.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CycleStats {
    pub count: usize,
    pub mean_us: f64,
    pub median_us: f64,
    pub p99_us: f64,
    pub max_us: f64,
    /// The cycle's period (us) and how many cycles took longer.
    pub budget_us: f64,
    pub over_budget: usize,
}

impl CycleStats {
    /// The statistics of `us` against a period of `budget_us`.
    pub fn of(us: &[f64], budget_us: f64) -> CycleStats {
        let mut sorted: Vec<f64> = us.iter().copied().filter(|v| v.is_finite()).collect();
        sorted.sort_by(f64::total_cmp);
        let n = sorted.len();
        let at = |q: f64| {
            if n == 0 {
                0.0
            } else {
                sorted[((q * (n - 1) as f64).round() as usize).min(n - 1)]
            }
        };
        CycleStats {
            count: n,
            mean_us: if n == 0 {
                0.0
            } else {
                sorted.iter().sum::<f64>() / n as f64
            },
            median_us: at(0.5),
            p99_us: at(0.99),
            max_us: at(1.0),
            budget_us,
            over_budget: sorted.iter().filter(|v| **v > budget_us).count(),
        }
    }
}

/// One process's runtime metrics ([`runtime::ProcessMetrics`]), in
/// microseconds: on `Threads` wall-clock figures, on `Sim` virtual-clock
/// ones (zero lateness and dispatch time by construction).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ProcessFigures {
    pub process: String,
    pub dispatches: u64,
    pub timer_lateness_p50_us: f64,
    pub timer_lateness_p99_us: f64,
    pub timer_lateness_max_us: f64,
    pub deadline_misses: u64,
    pub dispatch_p50_us: f64,
    pub dispatch_p99_us: f64,
    pub dispatch_max_us: f64,
}

impl ProcessFigures {
    pub fn of(process: &str, m: &runtime::ProcessMetrics) -> ProcessFigures {
        let us = |h: &hdrhistogram::Histogram<u64>, q: f64| {
            if h.is_empty() {
                0.0
            } else {
                h.value_at_quantile(q) as f64 * 1e-3
            }
        };
        let max = |h: &hdrhistogram::Histogram<u64>| {
            if h.is_empty() {
                0.0
            } else {
                h.max() as f64 * 1e-3
            }
        };
        ProcessFigures {
            process: process.to_string(),
            dispatches: m.dispatch_latency.len(),
            timer_lateness_p50_us: us(&m.timer_lateness, 0.5),
            timer_lateness_p99_us: us(&m.timer_lateness, 0.99),
            timer_lateness_max_us: max(&m.timer_lateness),
            deadline_misses: m.deadline_misses(),
            dispatch_p50_us: us(&m.dispatch_latency, 0.5),
            dispatch_p99_us: us(&m.dispatch_latency, 0.99),
            dispatch_max_us: max(&m.dispatch_latency),
        }
    }
}

/// Translation and rotation error of one tracked object.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ErrorStats {
    pub frames: usize,
    pub rms_mm: f64,
    pub max_mm: f64,
    pub rms_deg: f64,
    pub max_deg: f64,
}

impl ErrorStats {
    fn of(samples: impl Iterator<Item = (f64, f64)>) -> ErrorStats {
        let (mut n, mut sum_t, mut sum_r, mut max_t, mut max_r) =
            (0usize, 0.0, 0.0, 0.0f64, 0.0f64);
        for (t, r) in samples {
            n += 1;
            sum_t += t * t;
            sum_r += r * r;
            max_t = max_t.max(t);
            max_r = max_r.max(r);
        }
        let rms = |s: f64| if n == 0 { 0.0 } else { (s / n as f64).sqrt() };
        ErrorStats {
            frames: n,
            rms_mm: rms(sum_t),
            max_mm: max_t,
            rms_deg: rms(sum_r),
            max_deg: max_r,
        }
    }
}

/// The run in figures.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Figures {
    pub scenario: RigScenario,
    pub seed: Option<u64>,
    /// Time run (s; simulated on `sim`) and the wall-clock time it took.
    pub seconds: f64,
    pub wall_s: f64,
    pub control_cycles: u64,
    pub peak_wrist_n: f64,
    pub peak_reflected_n: f64,
    pub teleop_cycle: CycleStats,
    pub state_changes: usize,
    pub final_states: Vec<(String, String)>,
    pub faults: Vec<String>,
    pub dispatches: u64,
    pub can_frames: u64,
    pub can_messages: u64,
    pub can_missing: u64,
    /// Frames refused: unknown ids, malformed, out of range, mismatched.
    pub can_rejected: u64,
    pub can_bus_errors: u64,
    /// The executor (`sim` or `threads`) and each process's runtime metrics.
    pub executor: String,
    pub realtime: Option<String>,
    pub processes: Vec<ProcessFigures>,
    /// The whole rig's task (none for the teleop controller alone).
    pub task: Option<TaskFigures>,
}

/// The whole rig's task in figures.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TaskFigures {
    pub inserted: bool,
    pub task_time_s: Option<f64>,
    pub operator_done_s: Option<f64>,
    pub operator_gain: Option<f64>,
    pub operator_noise_mm: Option<f64>,
    /// When the operator entered each phase (s).
    pub phases: Vec<(String, f64)>,
    /// Tracking error against the simulation's truth over every frame set,
    /// and over those after the first `settle_s` (the tracker converging
    /// from its initial poses).
    pub peg_error: ErrorStats,
    pub hole_error: ErrorStats,
    pub peg_error_settled: ErrorStats,
    pub hole_error_settled: ErrorStats,
    pub settle_s: f64,
    pub peak_contact_n: f64,
    pub tracker_cycle: CycleStats,
    pub render: CycleStats,
}

/// Frames in the first this many seconds are the tracker converging.
pub const SETTLE_S: f64 = 0.5;

impl TaskFigures {
    pub fn of(task: &Task) -> TaskFigures {
        let settled = |s: &&TrackingSample| s.t >= SETTLE_S;
        let peg = |s: &TrackingSample| (s.peg_mm, s.peg_deg);
        let hole = |s: &TrackingSample| (s.hole_mm, s.hole_deg);
        let tr = &task.tracking;
        let frame_us = 1e6 / task.camera_hz;
        TaskFigures {
            inserted: task.inserted,
            task_time_s: task.task_time_s,
            operator_done_s: task.operator_done_s,
            operator_gain: task.operator_gain,
            operator_noise_mm: task.operator_noise_m.map(|n| n * 1e3),
            phases: task
                .phases
                .iter()
                .map(|p| (phase_name(p.phase).to_string(), p.t))
                .collect(),
            peg_error: ErrorStats::of(tr.iter().map(peg)),
            hole_error: ErrorStats::of(tr.iter().map(hole)),
            peg_error_settled: ErrorStats::of(tr.iter().filter(settled).map(peg)),
            hole_error_settled: ErrorStats::of(tr.iter().filter(settled).map(hole)),
            settle_s: SETTLE_S,
            peak_contact_n: task.peak_contact_n,
            tracker_cycle: CycleStats::of(&task.tracker_cycle_us, frame_us),
            render: CycleStats::of(&task.render_us, frame_us),
        }
    }
}

impl Figures {
    pub fn of(outcome: &Outcome) -> Figures {
        let l = &outcome.link;
        Figures {
            scenario: outcome.scenario,
            seed: outcome.seed,
            seconds: outcome.seconds,
            wall_s: outcome.wall_s,
            control_cycles: outcome.teleop.cycles,
            peak_wrist_n: outcome.teleop.peak_force,
            peak_reflected_n: outcome.teleop.peak_reflected,
            teleop_cycle: CycleStats::of(&outcome.teleop_cycle_us, 1e3),
            state_changes: outcome.state_changes.len(),
            final_states: outcome.final_states.clone(),
            faults: outcome.faults.clone(),
            dispatches: outcome.dispatches,
            can_frames: l.frames,
            can_messages: l.messages,
            can_missing: l.missing,
            can_rejected: l.unknown_ids + l.malformed + l.out_of_range + l.mismatched,
            can_bus_errors: l.bus_errors,
            executor: outcome.executor.to_string(),
            realtime: outcome.realtime.clone(),
            processes: outcome
                .metrics
                .iter()
                .map(|(name, m)| ProcessFigures::of(name, m))
                .collect(),
            task: outcome.task.as_ref().map(TaskFigures::of),
        }
    }
}

/// The phase's name as the report writes it.
pub fn phase_name(phase: Phase) -> &'static str {
    match phase {
        Phase::Ballistic => "ballistic",
        Phase::Align => "align",
        Phase::Insert => "insert",
        Phase::Done => "done",
        Phase::Extract => "extract",
        Phase::Return => "return",
    }
}

/// The state changes as text lines: time (ms), process, event, from -> to.
pub fn state_change_lines(changes: &[StateChange]) -> Vec<String> {
    changes
        .iter()
        .map(|c| {
            format!(
                "{:8.3} s  {:<8} {:<22} {} -> {}",
                c.t, c.process, c.event, c.from, c.to
            )
        })
        .collect()
}

/// The runtime metrics of each process, as text.
pub fn metrics_text(executor: &str, processes: &[ProcessFigures]) -> String {
    let mut s = format!(
        "runtime metrics on {} ({}), us: timer lateness p50 / p99 / max, deadline misses, dispatch p50 / p99 / max:\n",
        executor,
        if executor == "sim" {
            "virtual clock: lateness and dispatch time are zero by construction"
        } else {
            "wall clock"
        }
    );
    for p in processes {
        s += &format!(
            "  {:<9} {:7.1} / {:7.1} / {:8.1}, {:5} misses, {:7.1} / {:7.1} / {:8.1} over {} dispatches\n",
            p.process,
            p.timer_lateness_p50_us,
            p.timer_lateness_p99_us,
            p.timer_lateness_max_us,
            p.deadline_misses,
            p.dispatch_p50_us,
            p.dispatch_p99_us,
            p.dispatch_max_us,
            p.dispatches
        );
    }
    s
}

/// How many state changes the summary lists (the rest are in the report).
const LISTED_CHANGES: usize = 16;

/// A short human-readable summary.
pub fn text(f: &Figures, changes: &[StateChange]) -> String {
    let mut s = String::new();
    let what = match f.scenario {
        RigScenario::WholeRig => "the whole rig",
        RigScenario::TeleopOnly => "the teleop controller",
    };
    s += &format!(
        "{what}: {:.1} s run in {:.1} s of wall time ({:.2} run s per wall s), {} control cycles\n",
        f.seconds,
        f.wall_s,
        f.seconds / f.wall_s.max(1e-9),
        f.control_cycles
    );
    if let Some(task) = &f.task {
        s += &task_text(task);
    }
    s += "peak forces: ";
    if let Some(task) = &f.task {
        s += &format!("contact {:.1} N, ", task.peak_contact_n);
    }
    s += &format!(
        "wrist sensor {:.1} N, reflected to the master {:.1} N\n",
        f.peak_wrist_n, f.peak_reflected_n
    );
    s += "loop timing (wall clock, us: mean / p99 / max, over budget):\n";
    let mut loops = vec![("teleop 1 kHz cycle", &f.teleop_cycle)];
    if let Some(task) = &f.task {
        loops.push(("tracking cycle", &task.tracker_cycle));
        loops.push(("rendering 3 cameras", &task.render));
    }
    for (name, c) in loops {
        s += &format!(
            "  {name:<20} {:8.1} / {:8.1} / {:8.1}, {} of {} over {:.0}\n",
            c.mean_us, c.p99_us, c.max_us, c.over_budget, c.count, c.budget_us
        );
    }
    s += &metrics_text(&f.executor, &f.processes);
    if let Some(rt) = &f.realtime {
        s += &format!("real-time: {rt}\n");
    }
    s += &format!(
        "{} dispatches; CAN: {} frames, {} messages, {} missing, {} rejected, {} bus errors\n",
        f.dispatches, f.can_frames, f.can_messages, f.can_missing, f.can_rejected, f.can_bus_errors
    );
    s += &format!("state changes ({}):\n", changes.len());
    for line in state_change_lines(changes).iter().take(LISTED_CHANGES) {
        s += &format!("  {line}\n");
    }
    if changes.len() > LISTED_CHANGES {
        s += &format!(
            "  ... {} more in state_changes.txt\n",
            changes.len() - LISTED_CHANGES
        );
    }
    let finals: Vec<String> = f
        .final_states
        .iter()
        .map(|(p, st)| format!("{p} {st}"))
        .collect();
    s += &format!("final states: {}\n", finals.join(", "));
    if f.faults.is_empty() {
        s += "faults: none\n";
    } else {
        s += &format!("faults ({}): {}\n", f.faults.len(), f.faults.join("; "));
    }
    s
}

/// The task's lines of the summary: insertion, the operator, tracking.
fn task_text(t: &TaskFigures) -> String {
    let secs = |v: Option<f64>| v.map_or("never".to_string(), |v| format!("{v:.2} s"));
    let mut s = format!(
        "peg {} (task time {}, operator done {})\n",
        if t.inserted {
            "inserted"
        } else {
            "NOT inserted"
        },
        secs(t.task_time_s),
        secs(t.operator_done_s),
    );
    let phases: Vec<String> = t
        .phases
        .iter()
        .map(|(p, at)| format!("{p} {at:.2} s"))
        .collect();
    s += &format!("operator phases: {}", phases.join(", "));
    if let (Some(k), Some(n)) = (t.operator_gain, t.operator_noise_mm) {
        s += &format!(" (gain {k:.2}, display noise seen {n:.2} mm)");
    }
    s += "\n";
    s += "tracking error against the truth (rms / max):\n";
    for (name, all, settled) in [
        ("peg", &t.peg_error, &t.peg_error_settled),
        ("hole", &t.hole_error, &t.hole_error_settled),
    ] {
        s += &format!(
            "  {name:<4} {:.2} / {:.2} mm, {:.2} / {:.2} deg over {} frames; after {:.1} s: {:.2} / {:.2} mm\n",
            all.rms_mm,
            all.max_mm,
            all.rms_deg,
            all.max_deg,
            all.frames,
            t.settle_s,
            settled.rms_mm,
            settled.max_mm
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cycle_stats_count_what_is_over_budget() {
        let c = CycleStats::of(&[1.0, 2.0, 3.0, 10.0, f64::NAN], 2.5);
        assert_eq!(c.count, 4);
        assert_eq!(c.over_budget, 2);
        assert_eq!(c.max_us, 10.0);
        assert_eq!(c.median_us, 3.0);
        assert!((c.mean_us - 4.0).abs() < 1e-12);
        assert_eq!(CycleStats::of(&[], 1.0).count, 0);
    }

    #[test]
    fn error_stats_are_rms_and_max() {
        let e = ErrorStats::of([(3.0, 1.0), (4.0, 0.0)].into_iter());
        assert_eq!(e.frames, 2);
        assert!((e.rms_mm - 12.5f64.sqrt()).abs() < 1e-12);
        assert_eq!(e.max_mm, 4.0);
        assert_eq!(e.max_deg, 1.0);
    }
}
