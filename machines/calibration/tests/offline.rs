//! Learning the world-error hyperparameters, choosing the model, the
//! robust gate, and the offline pipeline that ties them together.

use calibration::experiment::scene_data;
use calibration::hyper::{self, HyperConfig, ModelChoice};
use calibration::offline::{OfflineConfig, calibrate_offline};
use calibration::pipeline::linear_seed;
use calibration::sim::{SimConfig, SimScene};
use calibration::sim_robot::RobotErrorSpec;
use calibration::study::{plant_outliers, realised_rms};

fn scene(rms: f64, coherence: f64, seed: u64) -> SimScene {
    SimScene::thesis(SimConfig {
        seed,
        points: 40,
        cube_points: 8,
        robot: RobotErrorSpec { rms, coherence },
        ..SimConfig::default()
    })
}

/// A coarser search than the default, for test speed.
fn quick() -> HyperConfig {
    HyperConfig {
        grid: (6, 4),
        refine_steps: 5,
        sweeps: 1,
        ..HyperConfig::default()
    }
}

#[test]
fn the_learned_robot_error_follows_the_real_one() {
    let mut learned = Vec::new();
    for rms in [0.5e-3, 4e-3] {
        let s = scene(rms, 0.5, 3);
        let data = scene_data(&s, &s.synthetic_observations(0.1, 1));
        let seed: Vec<_> = linear_seed(&data)
            .unwrap()
            .iter()
            .map(|l| l.params)
            .collect();
        let fit = hyper::fit(&data, ModelChoice::Correlated, &seed, &quick()).unwrap();
        let r = fit.robot_rms.unwrap();
        let truth = realised_rms(&s);
        assert!(
            r.value > truth / 3.0 && r.value < truth * 3.0,
            "learned {} m for a {} m arm",
            r.value,
            truth
        );
        let sigma = r.ln_sigma.unwrap();
        assert!(sigma.is_finite() && sigma > 0.0, "{sigma}");
        assert!(fit.coherence.unwrap().ln_sigma.is_some());
        learned.push(r.value);
    }
    assert!(learned[1] > 3.0 * learned[0], "{learned:?}");
}

#[test]
fn given_hyperparameters_are_used_as_given() {
    let s = scene(2e-3, 0.5, 4);
    let data = scene_data(&s, &s.synthetic_observations(0.1, 2));
    let seed: Vec<_> = linear_seed(&data)
        .unwrap()
        .iter()
        .map(|l| l.params)
        .collect();
    let config = HyperConfig {
        scale: Some(3.0),
        coherence: Some(0.3),
        ..quick()
    };
    let fit = hyper::fit(&data, ModelChoice::Correlated, &seed, &config).unwrap();
    assert_eq!(fit.evaluations, 1);
    assert_eq!(fit.scale.unwrap().value, 3.0);
    assert_eq!(fit.scale.unwrap().ln_sigma, None);
    assert_eq!(fit.coherence.unwrap().value, 0.3);
    assert_eq!(fit.ln_model_evidence, fit.ln_evidence);
}

#[test]
fn auto_picks_by_evidence_and_says_why() {
    let s = scene(4e-3, 0.5, 5);
    let data = scene_data(&s, &s.synthetic_observations(0.1, 3));
    let seed: Vec<_> = linear_seed(&data)
        .unwrap()
        .iter()
        .map(|l| l.params)
        .collect();
    let sel = hyper::select(&data, ModelChoice::Auto, &seed, &quick()).unwrap();
    assert_eq!(sel.candidates.len(), 3);
    let best = sel
        .candidates
        .iter()
        .map(|c| c.ln_model_evidence)
        .fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(sel.chosen.ln_model_evidence, best);
    // A 4 mm arm seen to 0.1 px is far from exact.
    assert_ne!(sel.chosen.model.name(), "fixed", "{}", sel.reason);
    assert!(
        sel.reason.contains(sel.chosen.model.name()),
        "{}",
        sel.reason
    );
    assert!(sel.reason.contains("fixed by"), "{}", sel.reason);
}

#[test]
fn every_planted_outlier_is_reported_and_the_result_barely_moves() {
    let s = scene(3e-3, 0.5, 6);
    let obs = s.synthetic_observations(0.1, 4);
    let config = OfflineConfig {
        hyper: quick(),
        ..OfflineConfig::default()
    };
    let truth = s.true_cameras();
    let dfx = |c: &[calibration::CameraVector]| {
        c.iter()
            .zip(&truth)
            .map(|(a, t)| (a[0] - t[0]).abs())
            .sum::<f64>()
            / 3.0
    };
    let clean = calibrate_offline(&scene_data(&s, &obs), &config).unwrap();
    let (bad, planted) = plant_outliers(&obs, 0.05, 9);
    assert_eq!(planted.len(), 6);
    let dirty = calibrate_offline(&scene_data(&s, &bad), &config).unwrap();
    // Every planted outlier is reported, by its index and its camera.
    for &k in &planted {
        let r = dirty.gate.rejected.iter().find(|r| r.observation == k);
        assert!(
            r.is_some_and(|r| r.camera == bad[k].camera && r.point == bad[k].point),
            "outlier {k} (camera {}) not reported: {:?}",
            bad[k].camera,
            dirty.gate.rejected
        );
    }
    let r = dirty.gate.rejected[0];
    assert_eq!(
        (r.point, r.camera),
        (bad[r.observation].point, bad[r.observation].camera)
    );
    assert!(r.residual > 2.0, "{r:?}");
    // Nothing of the outliers is left in the result: it is the calibration
    // of the clean data without the planted views.
    assert_eq!(
        dirty.gate.rejected.len(),
        planted.len(),
        "no false rejections"
    );
    let without: Vec<_> = obs
        .iter()
        .enumerate()
        .filter(|(k, _)| !planted.contains(k))
        .map(|(_, o)| *o)
        .collect();
    let reference = calibrate_offline(&scene_data(&s, &without), &config).unwrap();
    let (a, b, r) = (
        dfx(&clean.calibration.bundle.cameras),
        dfx(&dirty.calibration.bundle.cameras),
        dfx(&reference.calibration.bundle.cameras),
    );
    assert!(
        (b - r).abs() <= 0.01 * r,
        "without the planted views {r} px, with outliers {b} px"
    );
    // Losing 5% of the views moves it by much less than its uncertainty.
    let sigma = (0..3)
        .map(|j| dirty.calibration.bundle.camera_sigma(j, 0))
        .sum::<f64>()
        / 3.0;
    assert!(
        (b - a).abs() <= 0.25 * sigma,
        "clean {a} px, with outliers {b} px, sigma {sigma} px"
    );
    // More than 5% rejected: a warning.
    let (worse, _) = plant_outliers(&obs, 0.15, 10);
    let w = calibrate_offline(&scene_data(&s, &worse), &config).unwrap();
    assert!(w.gate.warning().is_some_and(|m| m.contains("5%")));
    assert!(dirty.gate.fraction() <= 0.06);
}
