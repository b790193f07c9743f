//! The simulation study of the world-point models: simulated arms of
//! several accuracies and coherence lengths ([`crate::sim_robot`]), many
//! seeds each, every model's focal-length error and the learned model's
//! coverage. `examples/study.rs` prints the full table; the tests run a
//! small one.
//!
//! Per trial, on synthetic observations (true tips through the true
//! cameras plus `image_sigma` noise):
//!
//! - `fixed`: the robot's points taken as exact;
//! - `uncorrelated`: the kinematic prior as it stands (no learning);
//! - `learned`: [`crate::offline::calibrate_offline`], everything learned,
//!   model chosen by evidence (what `rig calibrate` does by default);
//! - `oracle`: the correlated model given the true hyperparameters: the
//!   prior scaled to the arm's realised RMS error and the simulated
//!   coherence length.
//!
//! `|dfx|` is the mean over cameras of `|fx - fx_true|`; coverage is the
//! share of all camera parameters within two reported standard deviations
//! of the truth, for the learned model and, to tell the covariance's
//! misses from the learned hyperparameters', for the oracle.
//! [`prior_draw_coverage`] checks the covariance alone, with the arm's
//! error drawn from the prior.

use crate::bundle::{BundleInput, BundleResult, Observation, bundle_adjust};
use crate::error::CalibrationError;
use crate::experiment::scene_data;
use crate::hyper::prior_rms;
use crate::offline::{OfflineConfig, calibrate_offline};
use crate::pinhole::CameraVector;
use crate::pipeline::{CalibrationData, linear_seed};
use crate::sim::{SimConfig, SimScene};
use crate::sim_robot::RobotErrorSpec;
use crate::world_model::{WorldPointModel, world_covariance};
use nalgebra::{DVector, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::Serialize;

/// What to run.
#[derive(Clone, Debug)]
pub struct StudyConfig {
    /// Nominal RMS tip errors, metres.
    pub rms: Vec<f64>,
    /// Coherence lengths, metres.
    pub coherence: Vec<f64>,
    pub seeds: Vec<u64>,
    pub points: usize,
    pub image_sigma: f64,
    pub offline: OfflineConfig,
}

impl StudyConfig {
    /// The study: 0.5/1/3/6 mm x 0.2/0.5/1 m x 10 seeds, 80 points.
    pub fn full() -> Self {
        StudyConfig {
            rms: vec![0.5e-3, 1e-3, 3e-3, 6e-3],
            coherence: vec![0.2, 0.5, 1.0],
            seeds: (1..=10).collect(),
            points: 80,
            image_sigma: 0.1,
            offline: OfflineConfig::default(),
        }
    }
}

/// One simulated arm.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Trial {
    pub rms: f64,
    pub coherence: f64,
    pub seed: u64,
    /// The arm's realised RMS tip error over the points, metres.
    pub realised_rms: f64,
    pub dfx_fixed: f64,
    pub dfx_uncorrelated: f64,
    pub dfx_learned: f64,
    pub dfx_oracle: f64,
    /// Camera parameters of the learned model within 2 sigma, and in all.
    pub covered: usize,
    pub parameters: usize,
    /// The same for the oracle (the correlated model at the true
    /// hyperparameters): whether the misses are the covariance's or the
    /// learned hyperparameters'.
    pub covered_oracle: usize,
    pub chosen: String,
    pub learned_rms: Option<f64>,
    pub learned_coherence: Option<f64>,
}

/// One cell of the table: the means over its seeds.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Cell {
    pub rms: f64,
    pub coherence: f64,
    pub trials: usize,
    pub dfx_fixed: f64,
    pub dfx_uncorrelated: f64,
    pub dfx_learned: f64,
    pub dfx_oracle: f64,
    pub coverage: f64,
    pub coverage_oracle: f64,
    /// How often each model was chosen: fixed, uncorrelated, correlated.
    pub chosen: [usize; 3],
}

impl Cell {
    /// Learned `|dfx|` over the oracle's.
    pub fn oracle_ratio(&self) -> f64 {
        self.dfx_learned / self.dfx_oracle
    }
    /// Learned `|dfx|` over the better of fixed and uncorrelated.
    pub fn baseline_ratio(&self) -> f64 {
        self.dfx_learned / self.dfx_fixed.min(self.dfx_uncorrelated)
    }
    /// The three targets for this cell.
    pub fn meets_targets(&self) -> [bool; 3] {
        [
            self.oracle_ratio() <= 1.5,
            self.baseline_ratio() <= 1.1,
            (0.85..=0.99).contains(&self.coverage),
        ]
    }
}

fn dfx(cameras: &[CameraVector], truth: &[CameraVector]) -> f64 {
    cameras
        .iter()
        .zip(truth)
        .map(|(c, t)| (c[0] - t[0]).abs())
        .sum::<f64>()
        / truth.len().max(1) as f64
}

fn bundle(
    data: &CalibrationData,
    seed: &[CameraVector],
    model: WorldPointModel,
    scale: f64,
    lm: &crate::lm::LmConfig,
) -> Result<BundleResult, CalibrationError> {
    bundle_adjust(
        &BundleInput {
            cameras: seed.to_vec(),
            world: data.world.clone(),
            world_blocks: data
                .world_blocks
                .iter()
                .map(|b| b * (scale * scale))
                .collect(),
            observations: data.observations.clone(),
            image_sigma: data.image_sigma,
            model,
        },
        lm,
    )
}

/// The simulated scene of one trial.
pub fn scene(config: &StudyConfig, rms: f64, coherence: f64, seed: u64) -> SimScene {
    SimScene::thesis(SimConfig {
        seed,
        points: config.points,
        cube_points: (config.points / 3).min(27),
        robot: RobotErrorSpec { rms, coherence },
        image_sigma: config.image_sigma,
        ..SimConfig::default()
    })
}

/// The arm's realised RMS tip error over the scene's points, metres.
pub fn realised_rms(scene: &SimScene) -> f64 {
    let ss: f64 = scene
        .points
        .iter()
        .map(|p| (p.truth - p.measured).norm_squared())
        .sum();
    (ss / scene.points.len().max(1) as f64).sqrt()
}

/// Run one trial.
pub fn trial(
    config: &StudyConfig,
    rms: f64,
    coherence: f64,
    seed: u64,
) -> Result<Trial, CalibrationError> {
    let scene = scene(config, rms, coherence, seed);
    let obs = scene.synthetic_observations(config.image_sigma, seed ^ 0x5eed);
    let data = scene_data(&scene, &obs);
    let truth = scene.true_cameras();
    let lm = &config.offline.hyper.lm;
    let start: Vec<CameraVector> = linear_seed(&data)?.iter().map(|l| l.params).collect();
    let fixed = bundle(&data, &start, WorldPointModel::Fixed, 1.0, lm)?;
    let unc = bundle(&data, &start, WorldPointModel::Uncorrelated, 1.0, lm)?;
    let realised = realised_rms(&scene);
    let oracle = bundle(
        &data,
        &start,
        WorldPointModel::Correlated {
            coherence_length: coherence,
        },
        realised / prior_rms(&data.world_blocks),
        lm,
    )?;
    let learned = calibrate_offline(&data, &config.offline)?;
    let b = &learned.calibration.bundle;
    let (covered, parameters) = coverage(b, &truth);
    let (covered_oracle, _) = coverage(&oracle, &truth);
    let chosen = &learned.selection.chosen;
    Ok(Trial {
        rms,
        coherence,
        seed,
        realised_rms: realised,
        dfx_fixed: dfx(&fixed.cameras, &truth),
        dfx_uncorrelated: dfx(&unc.cameras, &truth),
        dfx_learned: dfx(&b.cameras, &truth),
        dfx_oracle: dfx(&oracle.cameras, &truth),
        covered,
        parameters,
        covered_oracle,
        chosen: chosen.model.name().into(),
        learned_rms: chosen.robot_rms.map(|e| e.value),
        learned_coherence: chosen.coherence.map(|e| e.value),
    })
}

/// Camera parameters within two reported standard deviations of the
/// truth, and in all.
pub fn coverage(b: &BundleResult, truth: &[CameraVector]) -> (usize, usize) {
    let mut covered = 0;
    let mut parameters = 0;
    for (j, t) in truth.iter().enumerate() {
        for k in 0..10 {
            parameters += 1;
            if (b.cameras[j][k] - t[k]).abs() <= 2.0 * b.camera_sigma(j, k) {
                covered += 1;
            }
        }
    }
    (covered, parameters)
}

/// The covariance checked where the model is right: the arm's error is
/// drawn from the correlated prior itself (RMS `rms`, coherence
/// `coherence`, over the scene's own points and kinematic blocks), and the
/// bundle is given those hyperparameters. Returns the camera parameters
/// within 2 sigma of the truth, and in all; over many seeds the share is
/// about 95% when the Laplace covariance is the estimator's (module docs
/// of [`crate::bundle`]), whatever the physical arm does.
pub fn prior_draw_coverage(
    config: &StudyConfig,
    rms: f64,
    coherence: f64,
    seed: u64,
) -> Result<(usize, usize), CalibrationError> {
    let mut scene = scene(config, rms, coherence, seed);
    let model = WorldPointModel::Correlated {
        coherence_length: coherence,
    };
    let blocks = scene.point_covariances();
    let s = rms / prior_rms(&blocks);
    let k = world_covariance(&scene.measured_points(), &blocks, model)
        .ok_or(CalibrationError::SingularCurvature)?
        * (s * s);
    let l = k
        .cholesky()
        .ok_or(CalibrationError::CovarianceNotPositiveDefinite(
            "world-point covariance",
        ))?
        .unpack();
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x9e37);
    let z = DVector::from_fn(l.nrows(), |_, _| StandardNormal.sample(&mut rng));
    let e = l * z;
    for (i, p) in scene.points.iter_mut().enumerate() {
        p.truth = p.measured + Vector3::new(e[3 * i], e[3 * i + 1], e[3 * i + 2]);
    }
    let obs = scene.synthetic_observations(config.image_sigma, seed ^ 0x5eed);
    let data = scene_data(&scene, &obs);
    let start: Vec<CameraVector> = linear_seed(&data)?.iter().map(|l| l.params).collect();
    let b = bundle(&data, &start, model, s, &config.offline.hyper.lm)?;
    Ok(coverage(&b, &scene.true_cameras()))
}

/// Summarise trials of one cell.
pub fn cell(trials: &[Trial]) -> Cell {
    let n = trials.len().max(1) as f64;
    let mean = |f: fn(&Trial) -> f64| trials.iter().map(f).sum::<f64>() / n;
    let mut chosen = [0; 3];
    for t in trials {
        let k = match t.chosen.as_str() {
            "fixed" => 0,
            "uncorrelated" => 1,
            _ => 2,
        };
        chosen[k] += 1;
    }
    Cell {
        rms: trials.first().map_or(0.0, |t| t.rms),
        coherence: trials.first().map_or(0.0, |t| t.coherence),
        trials: trials.len(),
        dfx_fixed: mean(|t| t.dfx_fixed),
        dfx_uncorrelated: mean(|t| t.dfx_uncorrelated),
        dfx_learned: mean(|t| t.dfx_learned),
        dfx_oracle: mean(|t| t.dfx_oracle),
        coverage: trials.iter().map(|t| t.covered).sum::<usize>() as f64
            / trials.iter().map(|t| t.parameters).sum::<usize>().max(1) as f64,
        coverage_oracle: trials.iter().map(|t| t.covered_oracle).sum::<usize>() as f64
            / trials.iter().map(|t| t.parameters).sum::<usize>().max(1) as f64,
        chosen,
    }
}

/// Run the whole study, one cell at a time (`progress` after each).
pub fn run(
    config: &StudyConfig,
    mut progress: impl FnMut(&Cell),
) -> Result<Vec<Cell>, CalibrationError> {
    let mut cells = Vec::new();
    for &rms in &config.rms {
        for &coherence in &config.coherence {
            let trials = config
                .seeds
                .iter()
                .map(|&s| trial(config, rms, coherence, s))
                .collect::<Result<Vec<_>, _>>()?;
            let c = cell(&trials);
            progress(&c);
            cells.push(c);
        }
    }
    Ok(cells)
}

/// The table as Markdown, with each target's verdict.
pub fn table_markdown(cells: &[Cell]) -> String {
    let mut s = String::from(
        "| robot RMS mm | coherence m | fixed | uncorrelated | learned | oracle | learned/oracle | learned/best baseline | 2-sigma coverage | oracle's coverage | chosen f/u/c | targets |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for c in cells {
        let ok = c.meets_targets();
        let verdict = if ok.iter().all(|v| *v) {
            "met".to_string()
        } else {
            let names = ["oracle", "baseline", "coverage"];
            format!(
                "missed: {}",
                names
                    .iter()
                    .zip(ok)
                    .filter(|(_, v)| !v)
                    .map(|(n, _)| *n)
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        s.push_str(&format!(
            "| {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.2} | {:.2} | {:.0}% | {:.0}% | {}/{}/{} | {} |\n",
            c.rms * 1e3,
            c.coherence,
            c.dfx_fixed,
            c.dfx_uncorrelated,
            c.dfx_learned,
            c.dfx_oracle,
            c.oracle_ratio(),
            c.baseline_ratio(),
            100.0 * c.coverage,
            100.0 * c.coverage_oracle,
            c.chosen[0],
            c.chosen[1],
            c.chosen[2],
            verdict
        ));
    }
    s
}

/// Observations with a share `fraction` replaced by gross mislocations of
/// 5 to 20 pixels in a random direction, at most one per point (a point
/// whose views are mostly wrong cannot be told from a point the robot
/// misplaced); returns them and the planted indices.
pub fn plant_outliers(
    observations: &[Observation],
    fraction: f64,
    seed: u64,
) -> (Vec<Observation>, Vec<usize>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = observations.to_vec();
    let n = ((observations.len() as f64) * fraction).round() as usize;
    let mut planted: Vec<usize> = Vec::new();
    while planted.len() < n.min(out.len()) {
        let k = rng.random_range(0..out.len());
        if planted.iter().any(|&p| out[p].point == out[k].point) {
            continue;
        }
        let r = rng.random_range(5.0..20.0);
        let a = rng.random_range(0.0..std::f64::consts::TAU);
        out[k].pixel[0] += r * a.cos();
        out[k].pixel[1] += r * a.sin();
        planted.push(k);
    }
    planted.sort_unstable();
    (out, planted)
}

/// One outlier trial: the learned calibration with and without planted
/// outliers.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct OutlierTrial {
    pub seed: u64,
    pub dfx_clean: f64,
    pub dfx_with_outliers: f64,
    /// The clean observations without the planted ones: what a perfect
    /// gate leaves.
    pub dfx_without_planted: f64,
    pub planted: Vec<usize>,
    /// Planted outliers the gate did not report.
    pub missed: Vec<usize>,
    /// Reported observations that were not planted.
    pub false_rejections: usize,
    pub warning: Option<String>,
}

/// Run an outlier trial at `rms`, `coherence`.
pub fn outlier_trial(
    config: &StudyConfig,
    rms: f64,
    coherence: f64,
    seed: u64,
    fraction: f64,
) -> Result<OutlierTrial, CalibrationError> {
    let scene = scene(config, rms, coherence, seed);
    let obs = scene.synthetic_observations(config.image_sigma, seed ^ 0x5eed);
    let truth = scene.true_cameras();
    let clean = calibrate_offline(&scene_data(&scene, &obs), &config.offline)?;
    let (bad, planted) = plant_outliers(&obs, fraction, seed ^ 0xbad);
    let dirty = calibrate_offline(&scene_data(&scene, &bad), &config.offline)?;
    let without: Vec<Observation> = obs
        .iter()
        .enumerate()
        .filter(|(k, _)| !planted.contains(k))
        .map(|(_, o)| *o)
        .collect();
    let reference = calibrate_offline(&scene_data(&scene, &without), &config.offline)?;
    // Reported: by its index, and with the planted observation's camera.
    let reported: Vec<usize> = dirty
        .gate
        .rejected
        .iter()
        .filter(|r| bad.get(r.observation).is_some_and(|o| o.camera == r.camera))
        .map(|r| r.observation)
        .collect();
    Ok(OutlierTrial {
        seed,
        dfx_clean: dfx(&clean.calibration.bundle.cameras, &truth),
        dfx_with_outliers: dfx(&dirty.calibration.bundle.cameras, &truth),
        dfx_without_planted: dfx(&reference.calibration.bundle.cameras, &truth),
        missed: planted
            .iter()
            .copied()
            .filter(|k| !reported.contains(k))
            .collect(),
        false_rejections: reported.iter().filter(|k| !planted.contains(k)).count(),
        planted,
        warning: dirty.gate.warning(),
    })
}
