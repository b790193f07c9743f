//! Writing the experiment's figures into a report directory: the Table 4.1
//! Markdown, the whole report as JSON, and PNG plots of Figures 4.11, 4.12,
//! 4.13 and 4.14 (through the workspace's `report` crate).

use crate::experiment::{ExperimentReport, IntrinsicsCurve};
use std::path::{Path, PathBuf};

/// Write the files; returns the paths written.
pub fn write_experiment(dir: &Path, rep: &ExperimentReport) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let mut written = Vec::new();
    let table = dir.join("table_4_1.md");
    let mut md = String::from("# Table 4.1 (simulated): intrinsics and standard deviations\n");
    md.push_str(&rep.table_markdown());
    md.push_str("\n## Summary\n\n| model | mean rel. focal error | mean principal-point error (px) | mean abs(error)/sigma | world RMS error (mm) | centred (mm) | RMS reprojection (px) | LM iterations |\n|---|---|---|---|---|---|---|---|\n");
    for s in &rep.summaries {
        md.push_str(&format!(
            "| {} | {:.4} | {:.1} | {:.2} | {:.3} | {:.3} | {:.3} | {} ({}) |\n",
            s.model,
            s.mean_relative_focal_error,
            s.mean_principal_point_error,
            s.mean_normalised_error,
            s.world_rms_error * 1e3,
            s.world_rms_error_centred * 1e3,
            s.rms_reprojection,
            s.iterations,
            s.termination
        ));
    }
    md.push_str(&format!(
        "\nRobot's own error (measured vs true world points): RMS {:.3} mm over {} points.\n",
        rep.measured_world_rms_error * 1e3,
        rep.points
    ));
    std::fs::write(&table, md).map_err(|e| format!("cannot write {}: {e}", table.display()))?;
    written.push(table);

    let json = dir.join("experiment.json");
    report::write_json(&json, rep).map_err(|e| e.to_string())?;
    written.push(json);

    if let Some(curve) = rep.focal_curves.first() {
        let cam = curve.camera;
        let mut plot = report::Plot::new(format!(
            "Figure 4.11 (simulated): camera {cam} focal length vs scene points"
        ))
        .x_label("number of scene points")
        .y_label("fx [px]");
        for c in &rep.focal_curves {
            plot = plot.line(
                c.model.clone(),
                c.samples.iter().map(|s| (s.0 as f64, s.1)).collect(),
            );
        }
        if let Some(t) = rep.table.iter().find(|r| r.camera == cam) {
            let xs: Vec<f64> = curve.samples.iter().map(|s| s.0 as f64).collect();
            if let (Some(a), Some(b)) = (xs.first(), xs.last()) {
                plot = plot.dashed("true fx", vec![(*a, t.truth[0]), (*b, t.truth[0])]);
            }
        }
        let png = dir.join("figure_4_11.png");
        plot.save_png(&png).map_err(|e| e.to_string())?;
        written.push(png);
    }

    for (name, figure, params) in [
        ("figure_4_12.png", "Figure 4.12", [(0, "fx"), (1, "fy")]),
        ("figure_4_13.png", "Figure 4.13", [(2, "u0"), (3, "v0")]),
    ] {
        let plots = parameter_panels(&rep.intrinsic_curves, figure, &params);
        if !plots.is_empty() {
            let png = dir.join(name);
            report::save_panels_png(&png, &plots, 2).map_err(|e| e.to_string())?;
            written.push(png);
        }
    }

    if !rep.movements.is_empty() {
        // Recovered movement against the robot's true error, per component:
        // points on the diagonal mean the adjustment found the robot's error.
        let mut plot =
            report::Plot::new("Figure 4.14 (simulated): recovered vs true world-point movement")
                .x_label("true error X_true - X [mm]")
                .y_label("recovered movement X^ - X [mm]");
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            plot = plot.points(
                format!("{axis} component"),
                rep.movements
                    .iter()
                    .map(|m| (m.truth[k] * 1e3, m.recovered[k] * 1e3))
                    .collect(),
            );
        }
        let lim = rep
            .movements
            .iter()
            .flat_map(|m| {
                m.truth
                    .iter()
                    .chain(m.recovered.iter())
                    .map(|v| v.abs() * 1e3)
            })
            .fold(0.1, f64::max);
        plot = plot.dashed("identity", vec![(-lim, -lim), (lim, lim)]);
        let png = dir.join("figure_4_14.png");
        plot.save_png(&png).map_err(|e| e.to_string())?;
        written.push(png);

        // The movement vectors themselves, seen from above, magnified x10.
        let mut quiver =
            report::Plot::new("Figure 4.14 (simulated): movement vectors x10, top view")
                .x_label("x [m]")
                .y_label("y [m]")
                .points(
                    "measured points",
                    rep.movements
                        .iter()
                        .map(|m| (m.measured[0], m.measured[1]))
                        .collect(),
                );
        quiver = quiver.points(
            "moved x10 (recovered)",
            rep.movements
                .iter()
                .map(|m| {
                    (
                        m.measured[0] + 10.0 * m.recovered[0],
                        m.measured[1] + 10.0 * m.recovered[1],
                    )
                })
                .collect(),
        );
        quiver = quiver.points(
            "moved x10 (true)",
            rep.movements
                .iter()
                .map(|m| {
                    (
                        m.measured[0] + 10.0 * m.truth[0],
                        m.measured[1] + 10.0 * m.truth[1],
                    )
                })
                .collect(),
        );
        let png = dir.join("figure_4_14_vectors.png");
        quiver.save_png(&png).map_err(|e| e.to_string())?;
        written.push(png);
    }
    Ok(written)
}

/// One panel per camera and parameter (rows: cameras; columns: `params`),
/// each with a line per world-point model and the true value dashed: the
/// thesis's Figures 4.12 (focal lengths) and 4.13 (principal point), parts
/// (a-f). Cameras whose curves are all empty are left out.
pub fn parameter_panels(
    curves: &[IntrinsicsCurve],
    figure: &str,
    params: &[(usize, &str)],
) -> Vec<report::Plot> {
    let mut cameras: Vec<usize> = curves.iter().map(|c| c.camera).collect();
    cameras.sort_unstable();
    cameras.dedup();
    let mut plots = Vec::new();
    let mut part = b'a';
    for cam in cameras {
        let of_cam: Vec<&IntrinsicsCurve> = curves
            .iter()
            .filter(|c| c.camera == cam && !c.samples.is_empty())
            .collect();
        let Some(first) = of_cam.first() else {
            continue;
        };
        for &(k, label) in params {
            let mut plot = report::Plot::new(format!(
                "{figure}({}) (simulated): camera {cam} {label}",
                part as char
            ))
            .x_label("number of scene points")
            .y_label(format!("{label} [px]"))
            .size(640, 420);
            part = part.saturating_add(1);
            for c in &of_cam {
                plot = plot.line(
                    c.model.clone(),
                    c.samples
                        .iter()
                        .map(|s| (s.points as f64, s.value[k]))
                        .collect(),
                );
            }
            let xs = of_cam
                .iter()
                .flat_map(|c| c.samples.iter().map(|s| s.points as f64));
            let (lo, hi) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x), b.max(x))
            });
            plot = plot.dashed(
                format!("true {label}"),
                vec![(lo, first.truth[k]), (hi, first.truth[k])],
            );
            plots.push(plot);
        }
    }
    plots
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::IntrinsicsSample;

    fn curve(model: &str, camera: usize, n: usize) -> IntrinsicsCurve {
        IntrinsicsCurve {
            model: model.into(),
            camera,
            samples: (0..n)
                .map(|i| IntrinsicsSample {
                    points: 10 + 5 * i,
                    value: [3000.0 + i as f64, 2990.0, 400.0, 380.0 - i as f64],
                    sigma: [10.0; 4],
                })
                .collect(),
            truth: [3001.0, 2991.0, 401.0, 379.0],
        }
    }

    #[test]
    fn panels_are_one_per_camera_and_parameter_with_every_model() {
        let curves: Vec<IntrinsicsCurve> = ["fixed", "uncorrelated", "correlated"]
            .iter()
            .flat_map(|m| (0..3).map(move |c| curve(m, c, 4)))
            .chain([curve("fixed", 3, 0)])
            .collect();
        let plots = parameter_panels(&curves, "Figure 4.12", &[(0, "fx"), (1, "fy")]);
        // Camera 3 has no samples: three cameras x two parameters.
        assert_eq!(plots.len(), 6);
        assert!(plots[0].title.contains("4.12(a)") && plots[0].title.contains("camera 0 fx"));
        assert!(plots[5].title.contains("(f)") && plots[5].title.contains("camera 2 fy"));
        for p in &plots {
            assert_eq!(p.series.len(), 4, "three models and the truth");
            assert_eq!(
                p.series[3].points,
                vec![
                    (10.0, p.series[3].points[0].1),
                    (25.0, p.series[3].points[0].1)
                ]
            );
        }
        assert_eq!(plots[1].series[0].points[2], (20.0, 2990.0));
        assert!(parameter_panels(&[], "x", &[(0, "fx")]).is_empty());
    }
}
