//! Bundle adjustment: the Jacobian against finite differences, the normal
//! equations against the dense form, recovery of a known scene.

use approx::assert_relative_eq;
use calibration::bundle::{BundleProblem, LinearSolver, bundle_adjust_with};
use calibration::lm::LeastSquaresProblem;
use calibration::sim::{SimConfig, SimScene};
use calibration::{
    BundleInput, CalibrationError, LmConfig, Observation, Termination, WorldPointModel,
    bundle_adjust,
};
use nalgebra::DVector;

fn small_scene() -> SimScene {
    SimScene::thesis(SimConfig {
        points: 14,
        cube_points: 4,
        ..SimConfig::default()
    })
}

fn input(scene: &SimScene, model: WorldPointModel, obs: Vec<Observation>) -> BundleInput {
    BundleInput {
        cameras: scene.true_cameras(),
        world: scene.measured_points(),
        world_blocks: scene.point_covariances(),
        observations: obs,
        image_sigma: 0.1,
        model,
    }
}

#[test]
fn jacobian_matches_finite_differences() {
    let scene = small_scene();
    for model in [WorldPointModel::Fixed, WorldPointModel::correlated()] {
        let problem =
            BundleProblem::new(&input(&scene, model, scene.synthetic_observations(0.1, 1)))
                .unwrap();
        let x = problem.initial_parameters(&scene.true_cameras());
        let j = problem.jacobian(&x).unwrap();
        for k in 0..x.len() {
            // Relative steps for the focal lengths and principal point.
            let h = if k % 10 < 4 && k < 30 { 1e-3 } else { 1e-7 };
            let mut xp = x.clone();
            let mut xm = x.clone();
            xp[k] += h;
            xm[k] -= h;
            let fd = (problem.predict(&xp).unwrap() - problem.predict(&xm).unwrap()) / (2.0 * h);
            let an = j.column(k).into_owned();
            assert!(
                (&fd - &an).amax() <= 1e-5 * an.amax().max(1.0),
                "{model:?} column {k}: fd {} vs analytic {}",
                fd.amax(),
                an.amax()
            );
        }
    }
}

#[test]
fn normal_equations_equal_the_dense_form() {
    let scene = small_scene();
    let problem = BundleProblem::new(&input(
        &scene,
        WorldPointModel::correlated(),
        scene.synthetic_observations(0.1, 2),
    ))
    .unwrap();
    let mut x = problem.initial_parameters(&scene.true_cameras());
    // Move away from the measurements so the world term is non-zero.
    for k in 30..x.len() {
        x[k] += 1e-4 * ((k % 7) as f64 - 3.0);
    }
    let j = problem.jacobian(&x).unwrap();
    let w = problem.measurement_information();
    let e = problem.measurements() - problem.predict(&x).unwrap();
    let ne = problem.normal_equations(&x).unwrap();
    let h = j.transpose() * &w * &j;
    let g = j.transpose() * &w * &e;
    assert_relative_eq!(
        ne.curvature,
        h,
        max_relative = 1e-9,
        epsilon = 1e-6 * h.amax()
    );
    assert_relative_eq!(
        ne.gradient,
        g,
        max_relative = 1e-9,
        epsilon = 1e-6 * g.amax()
    );
    assert_relative_eq!(ne.cost, e.dot(&(&w * &e)), max_relative = 1e-9);
    assert_relative_eq!(problem.cost(&x).unwrap(), ne.cost, max_relative = 1e-12);
}

#[test]
fn recovers_the_cameras_from_exact_data() {
    let scene = small_scene();
    // Exact world points and images: every model must return the truth.
    let mut inp = input(&scene, WorldPointModel::Fixed, Vec::new());
    inp.world = scene.points.iter().map(|p| p.truth).collect();
    inp.observations = scene.synthetic_observations(0.0, 3);
    let truth = scene.true_cameras();
    inp.cameras = truth
        .iter()
        .map(|c| {
            let mut c = *c;
            c[0] *= 1.01;
            c[1] *= 0.99;
            c[2] += 5.0;
            c[6] += 0.002;
            c[9] += 0.01;
            c
        })
        .collect();
    for model in [
        WorldPointModel::Fixed,
        WorldPointModel::Uncorrelated,
        WorldPointModel::correlated(),
    ] {
        inp.model = model;
        let r = bundle_adjust(&inp, &LmConfig::default()).unwrap();
        assert_eq!(r.report.termination, Termination::Converged, "{model:?}");
        for (c, t) in r.cameras.iter().zip(&truth) {
            assert_relative_eq!(*c, *t, max_relative = 1e-6, epsilon = 1e-6);
        }
        assert!(r.rms_reprojection < 1e-6);
        assert!(r.report.cost_history.windows(2).all(|w| w[1] <= w[0]));
        // The covariance is symmetric positive definite.
        let cov = &r.covariance().unwrap();
        assert!((cov - cov.transpose()).amax() <= 1e-9 * cov.amax());
        assert!(cov.clone().cholesky().is_some());
        assert!(r.camera_sigma(0, 0) > 0.0);
        let expected = 30
            + if model.adjusts_points() {
                3 * scene.points.len()
            } else {
                0
            };
        assert_eq!(cov.nrows(), expected);
    }
}

#[test]
fn bad_input_gives_clear_errors() {
    let scene = small_scene();
    let mut obs = scene.synthetic_observations(0.1, 4);
    obs.retain(|o| o.camera != 1);
    let err = bundle_adjust(
        &input(&scene, WorldPointModel::Fixed, obs.clone()),
        &LmConfig::default(),
    )
    .unwrap_err();
    assert_eq!(err, CalibrationError::NoObservations { camera: 1 });
    obs.push(Observation {
        camera: 0,
        point: 99,
        pixel: [1.0, 2.0],
    });
    let err = BundleProblem::new(&input(&scene, WorldPointModel::Fixed, obs)).unwrap_err();
    assert!(matches!(
        err,
        CalibrationError::BadIndex {
            what: "point",
            id: 99,
            ..
        }
    ));
    assert!(err.to_string().contains("point 99"));
    let _ = DVector::<f64>::zeros(1);
}

#[test]
fn the_structured_solver_agrees_with_the_dense_reference() {
    let scene = small_scene();
    let obs = scene.synthetic_observations(0.1, 5);
    for model in [
        WorldPointModel::Fixed,
        WorldPointModel::Uncorrelated,
        WorldPointModel::correlated(),
    ] {
        let mut inp = input(&scene, model, obs.clone());
        // Start away from the truth so the LM has work to do.
        for c in &mut inp.cameras {
            c[0] *= 1.02;
            c[3] -= 4.0;
            c[8] += 0.01;
        }
        let fast =
            bundle_adjust_with(&inp, &LmConfig::default(), LinearSolver::Structured).unwrap();
        let slow = bundle_adjust_with(&inp, &LmConfig::default(), LinearSolver::Dense).unwrap();
        assert_eq!(fast.report.iterations, slow.report.iterations, "{model:?}");
        for (a, b) in fast.cameras.iter().zip(&slow.cameras) {
            assert_relative_eq!(*a, *b, max_relative = 1e-8, epsilon = 1e-8);
        }
        for (a, b) in fast.camera_covariances.iter().zip(&slow.camera_covariances) {
            assert_relative_eq!(*a, *b, max_relative = 1e-6, epsilon = 1e-6 * b.amax());
        }
        assert_relative_eq!(fast.ln_evidence, slow.ln_evidence, max_relative = 1e-9);
        // The camera blocks are those of the full inverse.
        let full = fast.covariance().unwrap();
        let block: nalgebra::SMatrix<f64, 10, 10> = full.fixed_view::<10, 10>(10, 10).into_owned();
        assert_relative_eq!(
            block,
            fast.camera_covariances[1],
            max_relative = 1e-6,
            epsilon = 1e-6 * block.amax()
        );
    }
}

#[test]
fn bad_numbers_are_named() {
    let scene = small_scene();
    let obs = scene.synthetic_observations(0.1, 6);
    let mut zero = input(&scene, WorldPointModel::correlated(), obs.clone());
    zero.image_sigma = 0.0;
    let err = bundle_adjust(&zero, &LmConfig::default()).unwrap_err();
    assert!(err.to_string().contains("is zero"), "{err}");
    let mut far = input(&scene, WorldPointModel::correlated(), obs.clone());
    far.world[2].x = 1e30;
    let err = bundle_adjust(&far, &LmConfig::default()).unwrap_err();
    assert!(err.to_string().contains("world point 2"), "{err}");
    assert!(err.to_string().contains("plausible"), "{err}");
    let mut bad = input(&scene, WorldPointModel::Uncorrelated, obs);
    bad.world_blocks[5] =
        nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(1e-6, -1e-6, 1e-6));
    let err = bundle_adjust(&bad, &LmConfig::default()).unwrap_err();
    assert_eq!(
        err,
        CalibrationError::PointCovarianceNotPositiveDefinite { point: 5 }
    );
    assert!(err.to_string().contains("world point 5"), "{err}");
}

#[test]
fn structured_damped_steps_equal_the_dense_ones() {
    let scene = small_scene();
    for model in [
        WorldPointModel::Fixed,
        WorldPointModel::Uncorrelated,
        WorldPointModel::correlated(),
    ] {
        let inp = input(&scene, model, scene.synthetic_observations(0.1, 7));
        let fast = BundleProblem::new(&inp).unwrap();
        let slow = BundleProblem::new(&inp)
            .unwrap()
            .with_solver(LinearSolver::Dense);
        let mut x = fast.initial_parameters(&scene.true_cameras());
        x[0] *= 1.01;
        x[13] += 3.0;
        let ne = fast.normal_equations(&x).unwrap();
        for lambda in [0.0, 1e-3, 1.0, 100.0] {
            let a = fast.damped_step(&ne, lambda).unwrap();
            let b = slow.damped_step(&ne, lambda).unwrap();
            let worst = (&a - &b)
                .abs()
                .component_div(&b.abs().add_scalar(1e-12))
                .max();
            assert!(
                worst < 1e-5,
                "{model:?} lambda {lambda}: relative difference {worst}"
            );
        }
    }
}

#[test]
fn a_rescaled_prior_gives_the_bundle_of_the_scaled_blocks() {
    use calibration::bundle::bundle_adjust_with_prior;
    use calibration::world_model::WorldPrior;
    let scene = small_scene();
    let obs = scene.synthetic_observations(0.1, 6);
    for model in [WorldPointModel::Uncorrelated, WorldPointModel::correlated()] {
        let mut inp = input(&scene, model, obs.clone());
        let s2 = 9.0;
        let unit = WorldPrior::new(&inp.world, &inp.world_blocks, model)
            .unwrap()
            .unwrap();
        let via_prior =
            bundle_adjust_with_prior(&inp, unit.scaled(s2), &LmConfig::default()).unwrap();
        inp.world_blocks.iter_mut().for_each(|b| *b *= s2);
        let direct = bundle_adjust(&inp, &LmConfig::default()).unwrap();
        assert_relative_eq!(
            via_prior.ln_evidence,
            direct.ln_evidence,
            max_relative = 1e-9
        );
        // The same minimum to the LM's tolerance (the two priors differ in
        // rounding, so the iterations do too).
        for (a, b) in via_prior.cameras.iter().zip(&direct.cameras) {
            assert_relative_eq!(*a, *b, max_relative = 1e-6, epsilon = 1e-8);
        }
    }
}

#[test]
fn the_reported_covariance_covers_the_truth_when_the_prior_is_right() {
    // The arm's error drawn from the correlated prior itself, the bundle
    // given its hyperparameters: the 2-sigma intervals of the camera
    // parameters hold the truth about 95% of the time (30 arms, 900
    // parameters, strongly correlated within an arm).
    use calibration::study::{StudyConfig, prior_draw_coverage};
    let config = StudyConfig::full();
    let (mut covered, mut all) = (0, 0);
    for seed in 1..=30 {
        let (c, n) = prior_draw_coverage(&config, 3e-3, 0.5, seed).unwrap();
        covered += c;
        all += n;
    }
    let share = covered as f64 / all as f64;
    assert!((0.85..=0.99).contains(&share), "2-sigma coverage {share}");
}
