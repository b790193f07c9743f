//! The simulation study in its fast form: one cell of the table, a few
//! seeds, 80 points and a coarser hyperparameter search. The full table is
//! `cargo run --release -p calibration --example study`.

use calibration::hyper::HyperConfig;
use calibration::offline::OfflineConfig;
use calibration::study::{self, StudyConfig};

fn fast(rms: f64, coherence: f64, seeds: std::ops::RangeInclusive<u64>) -> StudyConfig {
    StudyConfig {
        rms: vec![rms],
        coherence: vec![coherence],
        seeds: seeds.collect(),
        points: 80,
        image_sigma: 0.1,
        offline: OfflineConfig {
            hyper: HyperConfig {
                grid: (6, 4),
                refine_steps: 5,
                sweeps: 1,
                ..HyperConfig::default()
            },
            ..OfflineConfig::default()
        },
    }
}

#[test]
fn the_learned_model_meets_the_study_targets_in_a_cell() {
    let config = fast(3e-3, 0.5, 1..=4);
    let mut seen = 0;
    let cells = study::run(&config, |_| seen += 1).unwrap();
    assert_eq!(seen, 1);
    let c = &cells[0];
    let table = study::table_markdown(&cells);
    println!("{table}");
    assert_eq!(c.trials, 4);
    assert_eq!(c.chosen.iter().sum::<usize>(), 4);
    for v in [c.dfx_fixed, c.dfx_uncorrelated, c.dfx_learned, c.dfx_oracle] {
        assert!(v.is_finite() && v >= 0.0, "{c:?}");
    }
    // A 3 mm arm: taking its points as exact is the worst choice.
    assert!(c.dfx_learned < c.dfx_fixed, "{table}");
    // The three targets, in this cell (the whole table misses some
    // elsewhere: see the example; tests/bundle.rs checks the covariance on
    // its own with more arms).
    assert!(c.oracle_ratio() <= 1.5, "{table}");
    assert!(c.baseline_ratio() <= 1.1, "{table}");
    assert!((0.85..=0.99).contains(&c.coverage), "{table}");
    assert!(table.contains("| 3.0 | 0.5 |"), "{table}");
}
