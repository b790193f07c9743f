//! The noise-and-bandwidth experiment of thesis section 6.3 with the model
//! operator: prints completion times by condition and writes the report.
//!
//! `cargo run --release -p view --example experiment_6_3 -- [DIR] [SUBJECTS] [SEED] [CONFIDENCE]`
//!
//! What `view::experiment`'s docs quote (the default experiment and its
//! variants, [`view::experiment::documented_results`]) is renewed with the
//! other figures: `cargo run --example figures -- --update`.

use view::experiment::{ExperimentConfig, run};

fn main() {
    let mut args = std::env::args().skip(1);
    let dir = args
        .next()
        .unwrap_or_else(|| "target/experiment_6_3".into());
    let mut config = ExperimentConfig::default();
    if let Some(n) = args.next().and_then(|s| s.parse().ok()) {
        config.subjects = n;
    }
    if let Some(s) = args.next().and_then(|s| s.parse().ok()) {
        config.seed = s;
    }
    // How sure the operator must be of alignment, in standard errors.
    if let Some(z) = args.next().and_then(|s| s.parse().ok()) {
        config.operator.confidence = z;
    }
    let result = run(&config);
    print!("{}", result.summary_text());
    println!();
    println!("sigma[mm]  B[Hz]   mean[s]    sd[s]  done  gain  realign  ballistic/align/insert[s]");
    for c in &result.conditions {
        let of = result
            .trials
            .iter()
            .filter(|t| t.noise_m == c.noise_m && t.bandwidth_hz == c.bandwidth_hz);
        let n = c.trials.max(1) as f64;
        let (mut re, mut ph) = (0.0, [0.0; 3]);
        for t in of {
            re += t.realignments as f64 / n;
            for (acc, s) in ph.iter_mut().zip(t.phase_s) {
                *acc += s / n;
            }
        }
        println!(
            "{:>8.1} {:>6.2} {:>9.2} {:>8.2} {:>3}/{} {:>5.2} {:>7.2}  {:.2}/{:.2}/{:.2}",
            c.noise_m * 1e3,
            c.bandwidth_hz,
            c.mean_s,
            c.sd_s,
            c.completed,
            c.trials,
            c.mean_gain,
            re,
            ph[0],
            ph[1],
            ph[2]
        );
    }
    match result.write_report(&dir) {
        Ok(files) => {
            for f in files {
                println!("wrote {}", f.display());
            }
        }
        Err(e) => {
            eprintln!("cannot write the report: {e}");
            std::process::exit(1);
        }
    }
}
