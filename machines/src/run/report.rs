//! The report directory of a whole-rig run:
//!
//! - `summary.json`: the [`Figures`];
//! - `run.json`: the operator samples and the per-frame tracking errors;
//! - `trace.jsonl`: every supervisor dispatch (the runtime's trace records);
//! - `state_changes.txt`: the supervisors' state changes, one per line;
//! - PNG plots: `workcell_insertion.png` (the peg's depth and distance from
//!   the hole's axis), `workcell_tracking.png` (tracking error against the
//!   truth), `workcell_forces.png` (contact force), `workcell_cycles.png`
//!   (the teleop cycle's wall-clock time, sorted).

use super::summary::{Figures, state_change_lines};
use super::whole_rig::Outcome;
use report::Plot;
use std::path::Path;

/// Write the report of `outcome` (with its `figures`) into `dir`, created if needed.
pub fn write(outcome: &Outcome, figures: &Figures, dir: &Path) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let e = |e: report::PlotError| e.to_string();
    report::write_json(dir.join("summary.json"), figures).map_err(e)?;
    report::write_json(
        dir.join("run.json"),
        &serde_json::json!({
            "samples": outcome.samples,
            "tracking": outcome.tracking,
            "state_changes": outcome.state_changes,
        }),
    )
    .map_err(e)?;
    let write_text = |name: &str, text: String| {
        std::fs::write(dir.join(name), text).map_err(|e| format!("cannot write {name}: {e}"))
    };
    write_text(
        "trace.jsonl",
        outcome.trace.iter().map(|r| r.to_json() + "\n").collect(),
    )?;
    write_text(
        "state_changes.txt",
        state_change_lines(&outcome.state_changes)
            .into_iter()
            .map(|l| l + "\n")
            .collect(),
    )?;
    let mm = 1e3;
    let s = &outcome.samples;
    if !s.is_empty() {
        Plot::new("Peg in hole (truth)")
            .x_label("t [s]")
            .y_label("[mm]")
            .line(
                "depth below the mouth",
                s.iter().map(|p| (p.t, p.depth * mm)).collect(),
            )
            .line(
                "distance from the hole's axis",
                s.iter().map(|p| (p.t, p.off_axis * mm)).collect(),
            )
            .save_png(dir.join("workcell_insertion.png"))
            .map_err(e)?;
        Plot::new("Contact force on the peg (truth)")
            .x_label("t [s]")
            .y_label("|F| [N]")
            .line("contact", s.iter().map(|p| (p.t, p.contact)).collect())
            .save_png(dir.join("workcell_forces.png"))
            .map_err(e)?;
    }
    let tr = &outcome.tracking;
    if !tr.is_empty() {
        Plot::new("Tracking error against the simulation's truth")
            .x_label("t [s]")
            .y_label("translation error [mm]")
            .line("peg", tr.iter().map(|p| (p.t, p.peg_mm)).collect())
            .line("hole", tr.iter().map(|p| (p.t, p.hole_mm)).collect())
            .save_png(dir.join("workcell_tracking.png"))
            .map_err(e)?;
    }
    let mut cycles = outcome.teleop_cycle_us.clone();
    cycles.sort_by(f64::total_cmp);
    if !cycles.is_empty() {
        let n = cycles.len() as f64;
        // At most about 2000 points: every k-th of the sorted times.
        let every = (cycles.len() / 2000).max(1);
        Plot::new("Teleop control cycle, wall clock (sorted)")
            .x_label("fraction of cycles")
            .y_label("cycle time [us]")
            .line(
                "teleop tick",
                cycles
                    .iter()
                    .enumerate()
                    .step_by(every)
                    .map(|(i, us)| (i as f64 / n, *us))
                    .collect(),
            )
            .dashed("1 kHz budget", vec![(0.0, 1000.0), (1.0, 1000.0)])
            .save_png(dir.join("workcell_cycles.png"))
            .map_err(e)?;
    }
    Ok(())
}
