//! The fault table: for each injected fault, the reaction the dialogs
//! prescribe, the reaction the run showed, the time from the fault to it,
//! and what was lost (only what the fault itself dropped).

use super::spec::{FaultKind, FaultSpec};
use crate::run::outcome::{Outcome, StateChange};

/// What a supervisor must do about a fault (read from the dialogs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Expected {
    pub process: &'static str,
    /// The states that count as the reaction; empty: none (the run goes on).
    pub states: &'static [&'static str],
}

/// Cycles of silence before teleop.fsm's Device-Silent (the rig's default).
pub const SILENCE_CYCLES: u32 = 3;

/// The wrist force above which teleop.fsm raises Force-Limit (the rig's default).
pub const FORCE_LIMIT_N: f64 = 120.0;

/// The reaction the dialogs prescribe for `spec`.
pub fn expected(spec: &FaultSpec) -> Expected {
    use crate::wiring::{TELEOP, TRACKER};
    const HOLD: &[&str] = &["Safe-Hold"];
    const NONE: &[&str] = &[];
    let teleop = |states| Expected {
        process: TELEOP,
        states,
    };
    let tracker = |states| Expected {
        process: TRACKER,
        states,
    };
    match spec.kind {
        // A message missing three cycles running is a silent device.
        FaultKind::CanLoss { rate } | FaultKind::CanCorrupt { rate, .. } if rate >= 0.1 => {
            teleop(HOLD)
        }
        FaultKind::CanLoss { .. } | FaultKind::CanCorrupt { .. } => teleop(NONE),
        FaultKind::Silent { cycles, .. } if cycles >= SILENCE_CYCLES => teleop(HOLD),
        FaultKind::Silent { .. } => teleop(NONE),
        FaultKind::SensorStuck => teleop(HOLD),
        FaultKind::SensorSpike { newtons } if newtons.abs() > FORCE_LIMIT_N => teleop(HOLD),
        FaultKind::SensorSpike { .. } => teleop(NONE),
        FaultKind::JointLimit { .. } | FaultKind::DriverPanic => teleop(HOLD),
        // Leaving Teleoperating holds the slave (teleop.fsm's $exit).
        FaultKind::DeadmanRelease => teleop(&["Idle"]),
        // A camera repeating half its frames is outvoted by the other two
        // (robust pose); one gone black leaves the evidence marginal.
        FaultKind::CameraDrop { .. } => tracker(NONE),
        FaultKind::CameraBlack { .. } => tracker(&["Degraded", "Lost"]),
        FaultKind::PegPlanted { .. } => tracker(&["Lost"]),
        FaultKind::MailboxFlood { .. } => tracker(NONE),
    }
}

/// One row of the table.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Row {
    pub fault: String,
    pub expected: String,
    /// The first state change of the process into an expected state after
    /// the fault started (or, with none expected, the first change to a
    /// state the dialogs keep for faults), as `process: from -> to (event)`.
    pub reaction: String,
    /// From the fault's start to the reaction (ms).
    pub time_ms: Option<f64>,
    /// The same in 1 kHz cycles, rounded up.
    pub cycles: Option<u64>,
    pub lost: String,
    /// Frames, events or frame sets lost that no fault explains.
    pub unexplained: u64,
}

impl Row {
    /// The row for `spec` in `outcome` (a run with that one fault).
    pub fn of(spec: &FaultSpec, outcome: &Outcome) -> Row {
        let want = expected(spec);
        // With no reaction expected, any move to a fault state is one.
        let watched: &[&str] = if want.states.is_empty() {
            &["Safe-Hold", "Lost", "Initialised"]
        } else {
            want.states
        };
        let first = first_change(&outcome.state_changes, want.process, spec.start_s, watched);
        let time_ms = first.map(|c| (c.t - spec.start_s) * 1e3);
        Row {
            fault: spec.to_string(),
            expected: if want.states.is_empty() {
                format!("{}: none", want.process)
            } else {
                format!("{}: {}", want.process, want.states.join(" or "))
            },
            reaction: first.map_or("none".to_string(), |c| {
                format!("{}: {} -> {} ({})", c.process, c.from, c.to, c.event)
            }),
            time_ms: time_ms.map(|t| (t * 1e3).round() / 1e3),
            cycles: time_ms.map(|t| (t - 1e-6).ceil().max(0.0) as u64),
            lost: outcome.accounting.lost_by_faults(),
            unexplained: outcome.accounting.unexplained(),
        }
    }

    /// Whether the run reacted as the dialogs say.
    pub fn as_expected(&self, spec: &FaultSpec) -> bool {
        let want = expected(spec);
        want.states.is_empty() == self.time_ms.is_none()
    }
}

fn first_change<'a>(
    changes: &'a [StateChange],
    process: &str,
    from_s: f64,
    states: &[&str],
) -> Option<&'a StateChange> {
    changes
        .iter()
        .find(|c| c.process == process && c.t >= from_s - 1e-9 && states.contains(&&*c.to))
}

/// The table as Markdown.
pub fn markdown(rows: &[Row]) -> String {
    let mut out = String::from(
        "| fault | expected | reaction | time to it | lost | unexplained |\n\
         |---|---|---|---|---|---|\n",
    );
    for r in rows {
        let time = match (r.time_ms, r.cycles) {
            (Some(ms), Some(c)) => {
                format!("{ms:.3} ms ({c} cycle{})", if c == 1 { "" } else { "s" })
            }
            _ => "-".to_string(),
        };
        out.push_str(&format!(
            "| `{}` | {} | {} | {} | {} | {} |\n",
            r.fault, r.expected, r.reaction, time, r.lost, r.unexplained
        ));
    }
    out
}

/// What each link carried, as Markdown.
pub fn links_markdown(a: &super::Accounting) -> String {
    let mut out = String::from(
        "| link | sent | received | lost by the fault | corrupted by the fault | in flight | unexplained |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for c in &a.can {
        out.push_str(&format!(
            "| CAN {} | {} | {} | {} | {} | {} | {} |\n",
            c.link,
            c.sent,
            c.received,
            c.lost_by_fault,
            c.corrupted_by_fault,
            c.in_flight,
            c.unexplained()
        ));
    }
    let f = a.frames;
    out.push_str(&format!(
        "| frame sets grabber -> tracker | {} | {} | {} | 0 | 0 | {} |\n",
        f.grabbed,
        f.tracked,
        f.refused,
        f.grabbed.saturating_sub(f.tracked + f.refused)
    ));
    for m in &a.mail {
        out.push_str(&format!(
            "| mail {} (refused) | - | - | {} | 0 | 0 | - |\n",
            m.link, m.refused
        ));
    }
    out
}

/// The fault table of a run with `plan`'s faults, and its links.
pub fn summary(plan: &super::FaultPlan, outcome: &Outcome) -> String {
    let rows: Vec<Row> = plan.specs.iter().map(|s| Row::of(s, outcome)).collect();
    format!(
        "\nfaults injected (reaction measured from each fault's start):\n{}\nlinks:\n{}\
         controller refused {} frames; unexplained losses: {}\n",
        markdown(&rows),
        links_markdown(&outcome.accounting),
        outcome.accounting.controller_rejected,
        outcome.accounting.unexplained()
    )
}
