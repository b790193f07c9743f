//! Figures 5.4 and 5.6 as PNG files (the coarse settings; `rig track
//! --experiments DIR` writes the full ones).

use tracking::figures::{FigureSettings, write_thesis_figures};

#[test]
fn thesis_figures_are_written_as_non_trivial_pngs() {
    let dir = std::env::temp_dir().join(format!("tracking-figures-{}", std::process::id()));
    let written = write_thesis_figures(&dir, &FigureSettings::quick()).expect("figures");
    eprintln!("{written:?}");
    for (name, size) in [
        ("figure_5_4.png", (1200, 900)),
        ("figure_5_6.png", (1200, 450)),
    ] {
        let path = dir.join(name);
        assert!(written.files.contains(&path), "{name} not reported");
        let img = image::open(&path).expect(name).to_luma8();
        assert_eq!((img.width(), img.height()), size, "{name}");
        // Axes, labels and curves: a good share of the pixels is ink.
        let ink = img.pixels().filter(|p| p.0[0] < 160).count();
        assert!(ink > 5000, "{name}: only {ink} dark pixels");
    }
    for name in ["figure_5_4.json", "figure_5_6.json"] {
        let text = std::fs::read_to_string(dir.join(name)).expect(name);
        assert!(text.len() > 200, "{name}");
    }
    // The figures say what the thesis's say.
    let (one, three) = written.optic_axis_rms_mm;
    assert!(one > 2.0 * three, "one camera {one} mm, three {three} mm");
    let (one, three) = written.optic_axis_median_mm;
    assert!(
        one > 2.0 * three,
        "median: one camera {one} mm, three {three} mm"
    );
    let after = |n: &str| {
        written
            .after_three_mm
            .iter()
            .find(|(k, _)| k == n)
            .map(|(_, v)| *v)
            .expect(n)
    };
    assert!(after("both") < 1.0, "{:?}", written.after_three_mm);
    let _ = std::fs::remove_dir_all(&dir);
}
