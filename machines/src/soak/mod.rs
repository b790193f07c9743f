//! The soak: the whole simulated rig for a long stretch of simulated time
//! (an hour is 3.6 million teleop cycles), checking as it runs that
//!
//! - no CAN frame, event or frame set is lost unless a fault dropped it
//!   ([`crate::faults::account`], per link);
//! - resident memory stays bounded after the warm-up (`/proc/self/statm`);
//! - every supervisor's trace replays to the same states through fsm-lang's
//!   interpreter ([`replay`]), streamed out of a small trace ring chunk by
//!   chunk, so the whole trace is checked without being kept.
//!
//! The cameras run at the task's 25 Hz (the rendering is the run's cost; at
//! 5 Hz the tracker cannot follow the operator's reach and loses the peg);
//! the model operator inserts the peg, lets go of the deadman,
//! rests for [`Soak::rest_s`], pulls the peg out, carries it back and does
//! the task again, for as long as the soak lasts.

pub mod replay;

use crate::faults::account::{self, Accounting, Dispatches};
use crate::run::whole_rig::WholeRig;
use crate::wiring::{self, GRABBER, OPERATOR, TELEOP, TRACKER, VIEW};
use runtime::{ExecutorKind, StopMode};
use std::time::{Duration, Instant};

/// What to soak.
#[derive(Debug, Clone)]
pub struct Soak {
    /// Simulated seconds.
    pub seconds: f64,
    pub seed: u64,
    /// The cameras' frame rate (Hz).
    pub camera_hz: f64,
    /// Simulated seconds between two reads of the trace and of the memory.
    pub chunk_s: f64,
    /// Memory growth is measured from this simulated time on (s).
    pub warmup_s: f64,
    /// The operator's rest, deadman released, between two tasks (s).
    pub rest_s: f64,
}

impl Default for Soak {
    fn default() -> Self {
        Soak {
            seconds: 3600.0,
            seed: 1,
            camera_hz: 25.0,
            chunk_s: 1.0,
            warmup_s: 60.0,
            rest_s: 1.0,
        }
    }
}

/// One process's replay.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Replayed {
    pub process: String,
    pub records: u64,
    /// The first record that replayed differently: (time s, recorded, replayed).
    pub divergence: Option<(f64, String, String)>,
}

/// What a soak measured.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SoakReport {
    pub seconds: f64,
    pub wall_s: f64,
    pub teleop_cycles: u64,
    pub state_changes: u64,
    /// Times a supervisor entered Safe-Hold (none is injected: 0).
    pub safe_holds: u64,
    pub accounting: Accounting,
    /// Resident memory (kB) sampled every chunk: (simulated s, kB).
    pub rss_kb: Vec<(f64, u64)>,
    /// Resident memory growth from the warm-up's end to the end (kB).
    pub rss_growth_kb: i64,
    /// The growth the run's own logs account for (kB), plus
    /// [`RSS_SLACK_KB`]: the rig keeps, for its report, each teleop cycle's
    /// wall-clock time and one sample every ten cycles ([`LOG_BYTES_PER_CYCLE`]).
    pub rss_bound_kb: i64,
    pub replays: Vec<Replayed>,
    pub final_states: Vec<(String, String)>,
    pub operator_done_s: Option<f64>,
    /// Tasks the operator finished.
    pub tasks_done: u32,
}

/// Bytes the rig's logs keep per teleop cycle: a cycle time (one f64) and a
/// tenth of a five-f64 sample, doubled for the vectors' growth by doubling.
pub const LOG_BYTES_PER_CYCLE: f64 = 2.0 * (8.0 + 5.0 * 8.0 / 10.0);

/// Slack on the memory bound for the allocator's own growth (kB).
pub const RSS_SLACK_KB: i64 = 16 * 1024;

/// Resident memory now (kB), from `/proc/self/statm` (4 KiB pages).
pub fn resident_kb() -> Option<u64> {
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = statm.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4)
}

/// Run the soak.
pub fn run(soak: &Soak, mut progress: impl FnMut(f64)) -> Result<SoakReport, String> {
    if !(soak.seconds.is_finite() && soak.seconds > 0.0 && soak.seconds <= 86_400.0) {
        return Err(format!(
            "soak: {} s is not a duration from 0 to a day",
            soak.seconds
        ));
    }
    let rig = WholeRig {
        seed: soak.seed,
        limit_s: soak.seconds,
        camera_hz: soak.camera_hz,
        // A chunk's records and then some (about 1100 a simulated second):
        // the replay reads them every chunk.
        trace_capacity: 1 << 13,
        operator: view::model_operator::OperatorConfig {
            repeat_after_s: Some(soak.rest_s),
            ..WholeRig::default().operator
        },
        ..WholeRig::default()
    };
    let processes = [TELEOP, TRACKER, VIEW, GRABBER, OPERATOR];
    let dialogs = processes
        .iter()
        .map(|p| replay::dialog(p))
        .collect::<Result<Vec<_>, _>>()?;
    let mut replays: Vec<replay::Replay<'_>> = dialogs.iter().map(replay::Replay::new).collect();
    let started = Instant::now();
    let mut w = wiring::build(&rig, ExecutorKind::Sim)?;
    let mut seen = 0u64;
    let mut dispatches = Dispatches::default();
    let mut state_changes = 0u64;
    let mut safe_holds = 0u64;
    let mut teleop_cycles = 0u64;
    let mut drain = |tracer: &runtime::Tracer| -> Result<(), String> {
        let total = tracer.total();
        let fresh = (total - seen) as usize;
        let ring = tracer.records();
        if fresh > ring.len() {
            return Err(format!(
                "soak: {fresh} records since the last read overflow the trace ring of {}",
                ring.len()
            ));
        }
        seen = total;
        let new = &ring[ring.len() - fresh..];
        for r in new {
            dispatches.count(r);
            let changed = r.from.as_deref().is_some_and(|f| f != &*r.to);
            state_changes += u64::from(changed);
            safe_holds += u64::from(changed && &*r.to == "Safe-Hold");
            teleop_cycles += u64::from(
                r.chain == 0 && &*r.process == TELEOP && r.event.as_deref() == Some("Tick"),
            );
        }
        for (p, replay) in processes.iter().zip(replays.iter_mut()) {
            let mine: Vec<runtime::TraceRecord> =
                new.iter().filter(|r| &*r.process == *p).cloned().collect();
            replay.feed(&mine);
        }
        Ok(())
    };
    let mut rss = Vec::new();
    let chunk = soak.chunk_s.max(1e-3);
    let mut t = 0.0;
    while t < soak.seconds {
        t = (t + chunk).min(soak.seconds);
        w.executor.run_until(Duration::from_secs_f64(t));
        drain(&w.tracer)?;
        if let Some(kb) = resident_kb() {
            rss.push((t, kb));
        }
        progress(t);
    }
    let final_states = w.end();
    let _ = w.executor.shutdown(StopMode::Drain);
    drain(&w.tracer)?;
    let handback = crate::run::hooks::TeleopHandback::take(&w.handback)?;
    let accounting = account::counted(&w.probes, &dispatches, &handback.link);
    let after_warmup = rss.iter().find(|(at, _)| *at >= soak.warmup_s).copied();
    let rss_growth_kb = match (after_warmup, rss.last()) {
        (Some((_, a)), Some((_, b))) => *b as i64 - a as i64,
        _ => 0,
    };
    let measured_cycles = (soak.seconds - soak.warmup_s).max(0.0) * 1000.0;
    let rss_bound_kb = (measured_cycles * LOG_BYTES_PER_CYCLE / 1024.0) as i64 + RSS_SLACK_KB;
    Ok(SoakReport {
        seconds: soak.seconds,
        wall_s: started.elapsed().as_secs_f64(),
        teleop_cycles,
        state_changes,
        safe_holds,
        accounting,
        rss_kb: rss,
        rss_growth_kb,
        rss_bound_kb,
        replays: processes
            .iter()
            .zip(&replays)
            .map(|(p, r)| Replayed {
                process: p.to_string(),
                records: r.compared,
                divergence: r
                    .divergence
                    .as_ref()
                    .map(|d| (d.t_ns as f64 * 1e-9, d.recorded.clone(), d.replayed.clone())),
            })
            .collect(),
        final_states,
        operator_done_s: w.status.get().done_at,
        tasks_done: w.status.get().tasks_done,
    })
}

/// The report as text.
pub fn text(r: &SoakReport) -> String {
    let mut out = format!(
        "soak: {:.0} s simulated in {:.1} s wall, {} teleop cycles, {} state changes, \
         {} tasks done, {} safe holds\n",
        r.seconds, r.wall_s, r.teleop_cycles, r.state_changes, r.tasks_done, r.safe_holds
    );
    out.push_str(&crate::faults::table::links_markdown(&r.accounting));
    out.push_str(&format!(
        "unexplained losses: {}\n",
        r.accounting.unexplained()
    ));
    let first = r.rss_kb.first().map_or(0, |x| x.1);
    let last = r.rss_kb.last().map_or(0, |x| x.1);
    out.push_str(&format!(
        "resident memory: {first} kB after the first chunk, {last} kB at the end; \
         growth after the warm-up {} kB (bound {} kB)\n",
        r.rss_growth_kb, r.rss_bound_kb
    ));
    for p in &r.replays {
        match &p.divergence {
            None => out.push_str(&format!(
                "replay {}: {} records, same states\n",
                p.process, p.records
            )),
            Some((t, a, b)) => out.push_str(&format!(
                "replay {}: DIVERGED at {t:.3} s: recorded `{a}`, replayed `{b}`\n",
                p.process
            )),
        }
    }
    out.push_str(&format!(
        "final states: {}\noperator first done at: {}\n",
        r.final_states
            .iter()
            .map(|(p, s)| format!("{p} {s}"))
            .collect::<Vec<_>>()
            .join(", "),
        r.operator_done_s
            .map_or("-".to_string(), |t| format!("{t:.2} s"))
    ));
    out
}
