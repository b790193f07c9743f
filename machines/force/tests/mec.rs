//! The MEC trajectories of Figure 5.11.

use force_reflection::impact::{MecProblem, mec_trajectory};

fn impact_speed(lambda: f64, sigma: f64) -> f64 {
    let t = mec_trajectory(&MecProblem::figure_5_11(lambda, sigma), 1e-3, 20.0).unwrap();
    t.impact_speed.expect("reaches contact")
}

#[test]
fn unimpeded_path_hits_at_full_speed() {
    let t = mec_trajectory(&MecProblem::figure_5_11(0.0, 0.01), 1e-3, 5.0).unwrap();
    assert!((t.impact_speed.unwrap() - 0.2).abs() < 1e-9);
    assert!((t.impact_time.unwrap() - 0.75).abs() < 1e-6);
}

#[test]
fn larger_lambda_hits_slower() {
    let speeds: Vec<f64> = [1e1, 1e2, 1e3, 1e4]
        .iter()
        .map(|&l| impact_speed(l, 0.01))
        .collect();
    println!("impact speeds over lambda: {speeds:?}");
    for w in speeds.windows(2) {
        assert!(w[1] < w[0], "{speeds:?}");
    }
    assert!(speeds[0] < 0.2);
}

/// Time at which the trajectory's speed first falls below `fraction` of the command.
fn braking_onset(lambda: f64, sigma: f64, fraction: f64) -> f64 {
    let t = mec_trajectory(&MecProblem::figure_5_11(lambda, sigma), 1e-3, 20.0).unwrap();
    t.samples
        .iter()
        .find(|s| s.velocity < fraction * 0.2)
        .map(|s| s.t)
        .expect("brakes")
}

/// The thesis: "the larger the sensor variance the more conservative the
/// controller". With its law the slave starts braking earlier and reaches the
/// contact later the larger sigma is. (Its speed at the mean contact position,
/// though, rises with sigma: the law reaches it with a larger lag to make up.
/// See the report.)
#[test]
fn larger_sigma_brakes_earlier_and_arrives_later() {
    let sigmas = [0.005, 0.01, 0.015, 0.02];
    let onsets: Vec<f64> = sigmas.iter().map(|&s| braking_onset(1e3, s, 0.9)).collect();
    let arrivals: Vec<f64> = sigmas
        .iter()
        .map(|&s| {
            mec_trajectory(&MecProblem::figure_5_11(1e3, s), 1e-3, 20.0)
                .unwrap()
                .impact_time
                .unwrap()
        })
        .collect();
    let speeds: Vec<f64> = sigmas.iter().map(|&s| impact_speed(1e3, s)).collect();
    println!("onsets {onsets:?} arrivals {arrivals:?} speeds {speeds:?}");
    for w in onsets.windows(2) {
        assert!(w[1] < w[0], "{onsets:?}");
    }
    for w in arrivals.windows(2) {
        assert!(w[1] > w[0], "{arrivals:?}");
    }
    for s in speeds {
        assert!(s < 0.1);
    }
}

#[test]
fn trajectory_lags_nominal_and_never_reverses() {
    let t = mec_trajectory(&MecProblem::figure_5_11(1e3, 0.01), 1e-3, 20.0).unwrap();
    for w in t.samples.windows(2) {
        assert!(w[1].position >= w[0].position);
        assert!(w[1].position <= w[1].nominal + 1e-12);
    }
}

#[test]
fn bad_parameters_are_errors() {
    assert!(mec_trajectory(&MecProblem::figure_5_11(-1.0, 0.01), 1e-3, 1.0).is_err());
    assert!(mec_trajectory(&MecProblem::figure_5_11(10.0, 0.0), 1e-3, 1.0).is_err());
    assert!(mec_trajectory(&MecProblem::figure_5_11(10.0, 0.01), 0.0, 1.0).is_err());
}
