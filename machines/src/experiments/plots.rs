//! Writes the experiments' figures (PNG through `report`) and data (JSON).

use std::path::Path;

use super::bode::Bode;
use super::impact::{ImpactExperiment, ImpactRun};
use super::mec::MecFamily;
use super::tapping::TappingResult;

fn save(plot: report::Plot, dir: &Path, name: &str) -> Result<(), String> {
    plot.save_png(dir.join(name))
        .map_err(|e| format!("{name}: {e}"))
}

/// The notch's Bode magnitude and the force channel's.
pub fn write_bode(b: &Bode, dir: &Path) -> Result<(), String> {
    let mag = |v: &[f64]| {
        b.hz.iter()
            .copied()
            .zip(v.iter().copied())
            .collect::<Vec<_>>()
    };
    save(
        report::Plot::new("Force-path notch (5-25 Hz band-stop)")
            .x_label("frequency (Hz)")
            .y_label("gain (dB)")
            .log_x()
            .line("notch", mag(&b.notch_db))
            .line(
                format!("force channel, ratio {}", b.ratio),
                mag(&b.channel_db),
            ),
        dir,
        "notch_bode.png",
    )?;
    save(
        report::Plot::new("Force-path notch phase")
            .x_label("frequency (Hz)")
            .y_label("phase (deg)")
            .log_x()
            .line("notch", mag(&b.notch_phase_deg)),
        dir,
        "notch_phase.png",
    )?;
    report::write_json(dir.join("notch_bode.json"), b).map_err(|e| e.to_string())
}

/// Figure 5.11: positions and velocities of the two families.
pub fn write_mec(
    over_lambda: &MecFamily,
    over_sigma: &MecFamily,
    dir: &Path,
) -> Result<(), String> {
    for (fam, tag, label) in [
        (over_lambda, "lambda", "sigma 10 mm"),
        (over_sigma, "sigma", "lambda 1000"),
    ] {
        let mut pos = report::Plot::new(format!("MEC position over {tag} ({label})"))
            .x_label("time (s)")
            .y_label("position (m)");
        let mut vel = report::Plot::new(format!("MEC velocity over {tag} ({label})"))
            .x_label("time (s)")
            .y_label("velocity (m/s)");
        for (&(l, s), t) in fam.parameters.iter().zip(&fam.trajectories) {
            let name = format!("lambda {l}, sigma {} mm", s * 1e3);
            pos = pos.line(
                name.clone(),
                t.samples.iter().map(|p| (p.t, p.position)).collect(),
            );
            vel = vel.line(name, t.samples.iter().map(|p| (p.t, p.velocity)).collect());
        }
        save(pos, dir, &format!("mec_position_{tag}.png"))?;
        save(vel, dir, &format!("mec_velocity_{tag}.png"))?;
    }
    report::write_json(dir.join("mec.json"), &(over_lambda, over_sigma)).map_err(|e| e.to_string())
}

/// Figure 5.13: force against time for the three conditions.
pub fn write_impact(e: &ImpactExperiment, dir: &Path) -> Result<(), String> {
    for (runs, tag, title) in [
        (
            &e.no_proximity,
            "none",
            "Impact without proximity information",
        ),
        (
            &e.brake_2s,
            "brake2s",
            "Impact, braking 2 s before predicted contact",
        ),
        (
            &e.brake_1s,
            "brake1s",
            "Impact, braking 1 s before predicted contact",
        ),
    ] {
        let mut p = report::Plot::new(title)
            .x_label("time (s)")
            .y_label("force (N)");
        for r in runs.iter() {
            p = p.line(format!("seed {}", r.seed), r.force.clone());
        }
        save(p, dir, &format!("impact_{tag}.png"))?;
    }
    let summary: Vec<(&str, Vec<f64>)> = vec![
        ("no_proximity_peak", peaks(&e.no_proximity)),
        ("brake_2s_peak", peaks(&e.brake_2s)),
        ("brake_1s_peak", peaks(&e.brake_1s)),
    ];
    report::write_json(dir.join("impact.json"), &(summary, e)).map_err(|e| e.to_string())
}

fn peaks(runs: &[ImpactRun]) -> Vec<f64> {
    runs.iter().map(|r| r.peak_force).collect()
}

/// The tapping trial with and without the notch.
pub fn write_tapping(
    with_notch: &TappingResult,
    without: &TappingResult,
    dir: &Path,
) -> Result<(), String> {
    let series = |r: &TappingResult, v: &[f64]| {
        r.trace
            .t
            .iter()
            .copied()
            .zip(v.iter().copied())
            .step_by(2)
            .collect::<Vec<_>>()
    };
    save(
        report::Plot::new(format!(
            "Tapping trial, force reflection ratio {}",
            with_notch.summary.force_ratio
        ))
        .x_label("time (s)")
        .y_label("contact force (N)")
        .line(
            "with notch",
            series(with_notch, &with_notch.trace.contact_force),
        )
        .line(
            "notch removed",
            series(without, &without.trace.contact_force),
        ),
        dir,
        "tapping_force.png",
    )?;
    save(
        report::Plot::new("Tapping trial: master handle height")
            .x_label("time (s)")
            .y_label("height above home (m)")
            .line("with notch", series(with_notch, &with_notch.trace.master_z))
            .line("notch removed", series(without, &without.trace.master_z)),
        dir,
        "tapping_master.png",
    )?;
    report::write_json(
        dir.join("tapping.json"),
        &(with_notch.summary, without.summary),
    )
    .map_err(|e| e.to_string())
}

/// The experiments [`write_all`] runs, in order.
pub const EXPERIMENTS: [&str; 4] = [
    "notch Bode plot",
    "MEC trajectories",
    "impacts (10 runs per mode)",
    "tapping with and without the notch",
];

/// Run every experiment and write its figures and data into `dir`;
/// `starting(k)` is called as the k-th of [`EXPERIMENTS`] starts.
pub fn write_all(dir: &Path, mut starting: impl FnMut(usize)) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    starting(0);
    write_bode(&super::bode::notch_bode(0.3)?, dir)?;
    starting(1);
    write_mec(&super::mec::over_lambda()?, &super::mec::over_sigma()?, dir)?;
    starting(2);
    write_impact(
        &super::impact::impact_experiment(&super::impact::ImpactConfig::default(), 10)?,
        dir,
    )?;
    starting(3);
    let cfg = super::tapping::TappingConfig::default();
    let with = super::tapping::tapping_trial(&cfg)?;
    let without = super::tapping::tapping_trial(&super::tapping::TappingConfig {
        notch: false,
        ..cfg
    })?;
    write_tapping(&with, &without, dir)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_bode_and_mec_figures() {
        let dir = std::env::temp_dir().join(format!("teleop-plots-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        write_bode(&super::super::bode::notch_bode(0.3).unwrap(), &dir).unwrap();
        write_mec(
            &super::super::mec::over_lambda().unwrap(),
            &super::super::mec::over_sigma().unwrap(),
            &dir,
        )
        .unwrap();
        for f in [
            "notch_bode.png",
            "notch_phase.png",
            "notch_bode.json",
            "mec_position_lambda.png",
            "mec_velocity_sigma.png",
        ] {
            assert!(
                std::fs::metadata(dir.join(f))
                    .map(|m| m.len() > 0)
                    .unwrap_or(false),
                "{f}"
            );
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
