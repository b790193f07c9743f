//! The report of a run: `summary.json`, the supervisor's dispatch trace as
//! JSON lines (`trace.jsonl`), and PNG plots of the run.

use super::teleop_only::Outcome;
use report::Plot;
use std::path::Path;

/// Write the run's files into `dir` (created if needed).
pub fn write(outcome: &Outcome, dir: &Path) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    report::write_json(dir.join("summary.json"), outcome).map_err(|e| e.to_string())?;
    let trace: String = outcome.trace.iter().map(|r| r.to_json() + "\n").collect();
    std::fs::write(dir.join("trace.jsonl"), trace)
        .map_err(|e| format!("cannot write trace.jsonl: {e}"))?;
    let samples = &outcome.log.samples;
    if !samples.is_empty() {
        let mm = |v: f64| v * 1e3;
        Plot::new("Slave tool height")
            .x_label("t [s]")
            .y_label("z [mm]")
            .line("measured", samples.iter().map(|s| (s.t, mm(s.z))).collect())
            .dashed(
                "commanded",
                samples.iter().map(|s| (s.t, mm(s.z_command))).collect(),
            )
            .save_png(dir.join("teleop_height.png"))
            .map_err(|e| e.to_string())?;
        Plot::new("Wrist force and force reflected to the master")
            .x_label("t [s]")
            .y_label("|F| [N]")
            .line("wrist", samples.iter().map(|s| (s.t, s.force)).collect())
            .line(
                "reflected",
                samples.iter().map(|s| (s.t, s.reflected)).collect(),
            )
            .save_png(dir.join("teleop_force.png"))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// A short human-readable summary of the run.
pub fn summary_text(outcome: &Outcome) -> String {
    let mut s = String::new();
    let log = &outcome.log;
    s += &format!(
        "ran {:.1} s simulated: {} control cycles, {} dispatches, final state {}\n",
        outcome.seconds, log.cycles, outcome.dispatches, outcome.final_state
    );
    s += &format!(
        "peak wrist force {:.1} N, peak reflected force {:.1} N\n",
        log.peak_force, log.peak_reflected
    );
    s += &format!(
        "{:.1} us of wall-clock time per control cycle (supervisor, numerics, CAN, simulated physics)\n",
        outcome.wall_us_per_cycle
    );
    s += &crate::run::summary::metrics_text(
        outcome.executor,
        &[crate::run::summary::ProcessFigures::of(
            crate::wiring::TELEOP,
            &outcome.metrics,
        )],
    );
    let l = &outcome.link;
    s += &format!(
        "CAN: {} frames, {} messages, {} missing, {} rejected, {} bus errors\n",
        l.frames,
        l.messages,
        l.missing,
        l.unknown_ids + l.malformed + l.out_of_range + l.mismatched,
        l.bus_errors
    );
    s += &format!("state changes ({}):\n", outcome.state_changes.len());
    for c in outcome.state_changes.iter().take(12) {
        s += &format!("  {:7.3} s  {:<16} {} -> {}\n", c.t, c.event, c.from, c.to);
    }
    if outcome.state_changes.len() > 12 {
        s += &format!(
            "  ... {} more in trace.jsonl\n",
            outcome.state_changes.len() - 12
        );
    }
    if log.faults.is_empty() {
        s += "faults: none\n";
    } else {
        s += &format!("faults: {}\n", log.faults.join("; "));
    }
    s
}
