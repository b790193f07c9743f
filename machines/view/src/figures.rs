//! Figures 6.4(b) and 6.5(b) of the thesis drawn from the analytic operator
//! models ([`crate::operator_models`]), as PNG plots with their data as JSON.

use crate::operator_models::{Curve, MOTOR_PSD, bandwidths, figure_6_4b, figure_6_5b};
use std::path::{Path, PathBuf};

/// Signal-to-noise ratios of the Figure 6.4(b) curves.
pub const SNRS: [f64; 4] = [1.0, 10.0, 100.0, 1000.0];
/// Pose noise levels of the Figure 6.5(b) curves, m (the experiment's).
pub const SIGMAS: [f64; 3] = [0.5e-3, 2e-3, 5e-3];

#[derive(serde::Serialize)]
struct CurveJson<'a> {
    label: &'a str,
    points: &'a [(f64, f64)],
}

fn plot(title: &str, y_label: &str, curves: &[Curve]) -> report::Plot {
    curves.iter().fold(
        report::Plot::new(title)
            .x_label("display filter bandwidth B [Hz]")
            .y_label(y_label)
            .log_x()
            .log_y(),
        |p, c| p.line(c.label.clone(), c.points.clone()),
    )
}

fn write(
    dir: &Path,
    name: &str,
    plot: &report::Plot,
    curves: &[Curve],
) -> Result<Vec<PathBuf>, report::PlotError> {
    let png = dir.join(format!("{name}.png"));
    let json = dir.join(format!("{name}.json"));
    let data: Vec<CurveJson> = curves
        .iter()
        .map(|c| CurveJson {
            label: &c.label,
            points: &c.points,
        })
        .collect();
    report::write_json(&json, &data)?;
    plot.save_png(&png)?;
    Ok(vec![json, png])
}

/// Write `figure_6_4b` and `figure_6_5b` (PNG and JSON) into `dir`.
pub fn write_analytic(dir: impl AsRef<Path>) -> Result<Vec<PathBuf>, report::PlotError> {
    let dir = dir.as_ref();
    let bs = bandwidths(0.1, 25.0, 60);
    let capacity = figure_6_4b(&SNRS, &bs);
    let variance = figure_6_5b(&SIGMAS, &bs, MOTOR_PSD);
    let mut files = write(
        dir,
        "figure_6_4b",
        &plot(
            "Figure 6.4(b): inverse channel capacity",
            "1/K [s/bit]",
            &capacity,
        ),
        &capacity,
    )?;
    files.extend(write(
        dir,
        "figure_6_5b",
        &plot(
            "Figure 6.5(b): minimum output variance",
            "min_k E[p^2] [mm^2]",
            &variance,
        ),
        &variance,
    )?);
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_figures_are_written_as_png_and_json() {
        let dir = std::env::temp_dir().join(format!("view-figures-{}", std::process::id()));
        let files = write_analytic(&dir).unwrap();
        assert_eq!(files.len(), 4);
        for f in &files {
            let len = std::fs::metadata(f).unwrap().len();
            assert!(len > 100, "{} is {len} bytes", f.display());
        }
        let png = std::fs::read(dir.join("figure_6_5b.png")).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        let json = std::fs::read_to_string(dir.join("figure_6_4b.json")).unwrap();
        assert!(json.contains("S/N = 10"));
    }
}
