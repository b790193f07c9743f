//! Is the simulated robot's error what the world-point models say it is, and
//! which model recovers the cameras best on average over many workcells?
//!
//! `cargo run --release -p calibration --example model_consistency -- [SEEDS] [deflection=MM] [lambda=M] [points=N]
//!   [constant=F] [bias=F] [exact=0|1] [noise=PX]`
//!
//! For every seed: the robot's true error `e = X_true - X` against the
//! covariance `S` of the uncorrelated and correlated models (`e^T S^-1 e / 3n`
//! is about 1 when the model is consistent), then the three models on
//! synthetic observations (true projections plus 0.1 px), and the mean over
//! seeds of each model's focal and principal-point errors.
use calibration::LmConfig;
use calibration::experiment::{self, thesis_models};
use calibration::robot::KinematicSigmas;
use calibration::sim::{SimConfig, SimScene};
use calibration::world_model::{WorldPointModel, information, world_covariance};
use nalgebra::DVector;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seeds: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(10);
    let value = |key: &str| {
        args.iter()
            .find_map(|a| a.strip_prefix(key).and_then(|v| v.parse::<f64>().ok()))
    };
    let defaults = SimConfig::default();
    let deflection = value("deflection=")
        .map(|mm| mm * 1e-3)
        .unwrap_or(defaults.deflection_rms);
    let lambda = value("lambda=").unwrap_or(0.5);
    let points = value("points=").map(|v| v as usize).unwrap_or(80);
    let models = {
        let mut m = thesis_models();
        m[2] = WorldPointModel::Correlated {
            coherence_length: lambda,
        };
        m
    };
    let mut focal = [0.0f64; 3];
    let mut pp = [0.0f64; 3];
    let mut nerr = [0.0f64; 3];
    let mut wins = [0usize; 3];
    let mut chi = [0.0f64; 2];
    for seed in 1..=seeds {
        let scene = SimScene::thesis(SimConfig {
            seed,
            points,
            cube_points: (points / 3).min(27),
            deflection_rms: deflection,
            kinematic_errors: KinematicSigmas::default().scaled(value("constant=").unwrap_or(0.1)),
            local_biases: KinematicSigmas::default().scaled(value("bias=").unwrap_or(1.0)),
            ..defaults.clone()
        });
        let mut scene = scene;
        let world = scene.measured_points();
        let blocks = scene.point_covariances();
        if let Some(scale) = value("exact=") {
            // Replace the simulated error by a draw from a model's own
            // covariance: "exact=1" the correlated one, "exact=0" uncorrelated.
            let m = if scale > 0.5 {
                models[2]
            } else {
                WorldPointModel::Uncorrelated
            };
            let s = world_covariance(&world, &blocks, m).expect("covariance");
            let l = s.cholesky().expect("positive definite").l();
            use rand::SeedableRng;
            use rand_distr::Distribution;
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(100 + seed);
            let z = DVector::from_fn(3 * world.len(), |_, _| {
                rand_distr::StandardNormal.sample(&mut rng)
            });
            let e = l * z;
            for (i, p) in scene.points.iter_mut().enumerate() {
                p.truth = p.measured + e.fixed_rows::<3>(3 * i);
            }
        }
        let e = DVector::from_iterator(
            3 * world.len(),
            scene
                .points
                .iter()
                .flat_map(|p| (p.truth - p.measured).iter().copied().collect::<Vec<_>>()),
        );
        let mut line = format!(
            "seed {seed:2}: robot rms {:.3} mm",
            (e.norm_squared() / world.len() as f64).sqrt() * 1e3
        );
        for (k, m) in [WorldPointModel::Uncorrelated, models[2]]
            .iter()
            .enumerate()
        {
            let s = world_covariance(&world, &blocks, *m).expect("covariance");
            let w = information(&s).expect("information");
            let c = e.dot(&(&w * &e)) / e.len() as f64;
            chi[k] += c;
            line += &format!("  chi2/dof {} {:.2}", m.name(), c);
        }
        let obs = scene.synthetic_observations(value("noise=").unwrap_or(0.1), 7 + seed);
        let rep = match experiment::run(&scene, &obs, &[], 0, &LmConfig::default()) {
            Ok(r) => r,
            Err(err) => {
                println!("{line}  experiment failed: {err}");
                continue;
            }
        };
        let mut best = (f64::INFINITY, 0);
        for (k, s) in rep.summaries.iter().enumerate() {
            focal[k] += s.mean_relative_focal_error;
            pp[k] += s.mean_principal_point_error;
            nerr[k] += s.mean_normalised_error;
            if s.mean_relative_focal_error < best.0 {
                best = (s.mean_relative_focal_error, k);
            }
            line += &format!("  {} {:.4}", &s.model[..3], s.mean_relative_focal_error);
        }
        wins[best.1] += 1;
        println!("{line}");
    }
    let n = seeds as f64;
    println!(
        "mean chi2/dof of the robot error: uncorrelated {:.2}, correlated {:.2}",
        chi[0] / n,
        chi[1] / n
    );
    for (k, m) in models.iter().enumerate() {
        println!(
            "{:12} mean rel. focal error {:.4}  mean pp error {:.1} px  mean |err|/sigma {:.2}  best on focal {} of {}",
            m.name(),
            focal[k] / n,
            pp[k] / n,
            nerr[k] / n,
            wins[k],
            seeds
        );
    }
}
