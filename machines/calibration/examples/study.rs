//! The simulation study of `calibration::study`, in full:
//! `cargo run --release -p calibration --example study [-- seeds=N] [rms=MM,..] [coherence=M,..] [outliers]`
//!
//! Prints the table of mean `|dfx|` (pixels) per model and cell, the
//! learned model's ratios to the oracle and to the better baseline, its
//! 2-sigma coverage and which model the evidence chose; then, with
//! `outliers`, the 5% gross-outlier check.
use calibration::study::{self, StudyConfig};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mut config = StudyConfig::full();
    if let Some(n) = args
        .iter()
        .find_map(|a| a.strip_prefix("seeds=").and_then(|v| v.parse::<u64>().ok()))
    {
        config.seeds = (1..=n).collect();
    }
    // `rms=0.5,1` (mm) and `coherence=0.5` (m) run part of the table.
    let list = |key: &str, scale: f64| {
        args.iter().find_map(|a| a.strip_prefix(key)).map(|v| {
            v.split(',')
                .filter_map(|x| x.parse::<f64>().ok())
                .map(|x| x * scale)
                .collect::<Vec<_>>()
        })
    };
    if let Some(r) = list("rms=", 1e-3) {
        config.rms = r;
    }
    if let Some(c) = list("coherence=", 1.0) {
        config.coherence = c;
    }
    let t = std::time::Instant::now();
    let cells = study::run(&config, |c| {
        eprintln!(
            "{:.1} mm, {:.1} m: learned {:.1} px, oracle {:.1}, fixed {:.1}, uncorrelated {:.1}, coverage {:.0}% (oracle {:.0}%) ({:.0?})",
            c.rms * 1e3,
            c.coherence,
            c.dfx_learned,
            c.dfx_oracle,
            c.dfx_fixed,
            c.dfx_uncorrelated,
            100.0 * c.coverage,
            100.0 * c.coverage_oracle,
            t.elapsed()
        )
    })
    .expect("study");
    println!(
        "{} seeds per cell, {} points, 3 cameras, image noise {} px; mean |dfx| in pixels\n",
        config.seeds.len(),
        config.points,
        config.image_sigma
    );
    println!("{}", study::table_markdown(&cells));
    if args.iter().any(|a| a == "outliers") {
        println!("5% gross outliers (5-20 px), 3 mm robot, 0.5 m coherence:\n");
        println!(
            "| seed | clean |dfx| | with outliers | change | clean without the planted views | planted | missed | false rejections |\n|---|---|---|---|---|---|---|---|"
        );
        for &seed in &config.seeds {
            let o = study::outlier_trial(&config, 3e-3, 0.5, seed, 0.05).expect("outlier trial");
            println!(
                "| {} | {:.1} | {:.1} | {:+.0}% | {:.1} | {} | {} | {} |",
                o.seed,
                o.dfx_clean,
                o.dfx_with_outliers,
                100.0 * (o.dfx_with_outliers / o.dfx_clean - 1.0),
                o.dfx_without_planted,
                o.planted.len(),
                o.missed.len(),
                o.false_rejections
            );
        }
    }
}
