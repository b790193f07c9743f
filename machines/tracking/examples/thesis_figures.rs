//! Write the thesis's Figures 5.4 and 5.6 from the synthetic experiments:
//! `cargo run -p tracking --example thesis_figures -- DIR` (the same as
//! `rig track --experiments DIR`).

fn main() -> std::process::ExitCode {
    let dir = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "thesis-figures".into());
    match tracking::figures::write_thesis_figures(
        std::path::Path::new(&dir),
        &tracking::figures::FigureSettings::default(),
    ) {
        Ok(written) => {
            for f in &written.files {
                println!("wrote {}", f.display());
            }
            println!(
                "rms error along camera 0's optic axis: 1 camera {:.3} mm, 3 cameras {:.3} mm",
                written.optic_axis_rms_mm.0, written.optic_axis_rms_mm.1
            );
            println!(
                "median |error| along it: 1 camera {:.3} mm, 3 cameras {:.3} mm",
                written.optic_axis_median_mm.0, written.optic_axis_median_mm.1
            );
            for (name, mm) in &written.after_three_mm {
                println!("after 3 iterations, {name}: {mm:.3} mm");
            }
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("thesis_figures: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
