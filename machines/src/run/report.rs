//! The report directory of a run, whatever ran:
//!
//! - `summary.json`: the [`Figures`];
//! - `run.json`: the teleop samples and, for the whole rig, the operator
//!   samples and the per-frame tracking errors;
//! - `trace.jsonl`: every supervisor dispatch (the runtime's trace records);
//! - `state_changes.txt`: the supervisors' state changes, one per line;
//! - PNG plots: `teleop_height.png` (the slave tool's height, measured and
//!   commanded), `teleop_force.png` (wrist and reflected force),
//!   `teleop_cycles.png` (the teleop cycle's wall-clock time by percentile,
//!   on a log axis); for the whole rig also `workcell_insertion.png` (the
//!   peg's depth and distance from the hole's axis), `workcell_tracking.png`
//!   (tracking error against the truth), `workcell_forces.png` (contact force).

use super::outcome::{Outcome, Task};
use super::summary::{Figures, state_change_lines};
use report::Plot;
use std::path::Path;

/// Write the report of `outcome` (with its `figures`) into `dir`, created if needed.
pub fn write(outcome: &Outcome, figures: &Figures, dir: &Path) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let e = |e: report::PlotError| e.to_string();
    report::write_json(dir.join("summary.json"), figures).map_err(e)?;
    let task = outcome.task.as_ref();
    report::write_json(
        dir.join("run.json"),
        &serde_json::json!({
            "teleop_samples": outcome.teleop.samples,
            "samples": task.map(|t| &t.samples),
            "tracking": task.map(|t| &t.tracking),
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
    teleop_plots(outcome, dir)?;
    if let Some(task) = task {
        task_plots(task, dir)?;
    }
    Ok(())
}

/// The teleop controller's height, force and cycle-time plots.
fn teleop_plots(outcome: &Outcome, dir: &Path) -> Result<(), String> {
    let e = |e: report::PlotError| e.to_string();
    let samples = &outcome.teleop.samples;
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
            .map_err(e)?;
        Plot::new("Wrist force and force reflected to the master")
            .x_label("t [s]")
            .y_label("|F| [N]")
            .line("wrist", samples.iter().map(|s| (s.t, s.force)).collect())
            .line(
                "reflected",
                samples.iter().map(|s| (s.t, s.reflected)).collect(),
            )
            .save_png(dir.join("teleop_force.png"))
            .map_err(e)?;
    }
    let cycles = cycle_percentiles(&outcome.teleop_cycle_us);
    if !cycles.is_empty() {
        // A log axis: the bulk of the cycles and a tail of milliseconds both show.
        Plot::new("Teleop control cycle, wall clock")
            .x_label("percentile of cycles")
            .y_label("cycle time [us], log scale")
            .log_y()
            .line("teleop tick", cycles)
            .dashed("1 kHz budget", vec![(0.0, 1000.0), (100.0, 1000.0)])
            .save_png(dir.join("teleop_cycles.png"))
            .map_err(e)?;
    }
    Ok(())
}

/// The cycle time (us) at each percentile from 0 to 100 in steps of 0.1,
/// for a log axis: zero and non-finite times are left out.
pub fn cycle_percentiles(us: &[f64]) -> Vec<(f64, f64)> {
    let mut sorted: Vec<f64> = us
        .iter()
        .copied()
        .filter(|v| v.is_finite() && *v > 0.0)
        .collect();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    if n == 0 {
        return Vec::new();
    }
    (0..=1000)
        .map(|k| {
            let q = k as f64 / 1000.0;
            let i = ((q * (n - 1) as f64).round() as usize).min(n - 1);
            (q * 100.0, sorted[i])
        })
        .collect()
}

/// The whole rig's insertion, force and tracking plots.
fn task_plots(task: &Task, dir: &Path) -> Result<(), String> {
    let e = |e: report::PlotError| e.to_string();
    let mm = 1e3;
    let s = &task.samples;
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
    let tr = &task.tracking;
    if !tr.is_empty() {
        Plot::new("Tracking error against the simulation's truth")
            .x_label("t [s]")
            .y_label("translation error [mm]")
            .line("peg", tr.iter().map(|p| (p.t, p.peg_mm)).collect())
            .line("hole", tr.iter().map(|p| (p.t, p.hole_mm)).collect())
            .save_png(dir.join("workcell_tracking.png"))
            .map_err(e)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cycle_percentiles_run_from_the_fastest_to_the_slowest() {
        let us: Vec<f64> = (1..=100)
            .map(f64::from)
            .chain([0.0, f64::NAN, 4000.0])
            .collect();
        let p = cycle_percentiles(&us);
        assert_eq!(p.len(), 1001);
        assert_eq!(p[0], (0.0, 1.0));
        assert_eq!(p[1000], (100.0, 4000.0));
        assert!(p.windows(2).all(|w| w[0].1 <= w[1].1));
        assert!(cycle_percentiles(&[0.0]).is_empty());
    }
}
