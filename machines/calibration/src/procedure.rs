//! The calibration procedure of Figure 4.9, as plain code over the simulated
//! workcell.
//!
//! 1. Initialise: the operator places the tool at six well-spread points and
//!    clicks the tip in every image (simulated: the true tip plus
//!    [`ProcedureConfig::click_sigma`] of noise); linear calibration of each
//!    camera, then the bundle adjustment, give cameras and covariances.
//! 2. Iterate: the arm visits the point set; in every camera the tip is
//!    located from the predicted tool pose and the current calibration
//!    ([`crate::tip`]) and gated by the innovation ellipse; all accepted
//!    correspondences go to the linear calibration and the bundle
//!    adjustment. The measurements are then discarded and the round repeated
//!    with the improved calibration,
//! 3. until the focal lengths change by less than
//!    [`ProcedureConfig::stable_sigmas`] standard deviations between rounds (or
//!    [`ProcedureConfig::max_rounds`] is reached); output the last
//!    calibration.

use crate::bundle::Observation;
use crate::error::CalibrationError;
use crate::lm::LmConfig;
use crate::pinhole;
use crate::pipeline::{Calibration, CalibrationData, calibrate};
use crate::sim::{SimScene, render_config, render_tool};
use crate::tip::{TipLocator, TipPrediction, chi_square_2dof};
use crate::world_model::WorldPointModel;
use nalgebra::Vector2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::Serialize;

/// The most points the operator is asked to place by hand.
pub const MAX_MANUAL_POINTS: usize = 12;

/// Settings of the procedure.
#[derive(Clone, Debug, PartialEq)]
pub struct ProcedureConfig {
    pub model: WorldPointModel,
    pub lm: LmConfig,
    pub locator: TipLocator,
    /// Gate probability (chi-square, two degrees of freedom).
    pub gate_probability: f64,
    /// Noise of the operator's manual tip clicks, pixels.
    pub click_sigma: f64,
    pub max_rounds: usize,
    /// The calibration is stable when no focal length moved by more than
    /// this many of its standard deviations since the last round (the
    /// measurements are re-taken every round, so a relative tolerance would
    /// chase the measurement noise).
    pub stable_sigmas: f64,
    pub seed: u64,
}

impl Default for ProcedureConfig {
    fn default() -> Self {
        ProcedureConfig {
            model: WorldPointModel::correlated(),
            lm: LmConfig::default(),
            locator: TipLocator::default(),
            gate_probability: 0.99,
            click_sigma: 0.3,
            max_rounds: 5,
            stable_sigmas: 0.5,
            seed: 1,
        }
    }
}

/// What one round did.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RoundReport {
    /// 0 is the six-point bootstrap.
    pub round: usize,
    /// Tip measurements tried (points x cameras).
    pub attempted: usize,
    pub accepted: usize,
    /// Rejected by the gate.
    pub gated_out: usize,
    /// The locator found no tip.
    pub failed: usize,
    /// `[fx, fy]` per camera after the round.
    pub focal: Vec<[f64; 2]>,
    pub rms_reprojection: f64,
    pub lm_iterations: usize,
}

/// The procedure's outcome.
#[derive(Clone, Debug)]
pub struct ProcedureResult {
    pub calibration: Calibration,
    /// The data of the last round.
    pub data: CalibrationData,
    pub rounds: Vec<RoundReport>,
    /// Whether the stability criterion was met.
    pub stable: bool,
}

/// Indices of six well-spread points: greedy farthest-point selection.
pub fn spread_points(points: &[nalgebra::Vector3<f64>], k: usize) -> Vec<usize> {
    let mut chosen: Vec<usize> = Vec::new();
    if points.is_empty() {
        return chosen;
    }
    let mean: nalgebra::Vector3<f64> =
        points.iter().sum::<nalgebra::Vector3<f64>>() / points.len() as f64;
    let first = (0..points.len())
        .max_by(|&a, &b| {
            (points[a] - mean)
                .norm()
                .total_cmp(&(points[b] - mean).norm())
        })
        .unwrap_or(0);
    chosen.push(first);
    while chosen.len() < k.min(points.len()) {
        let next = (0..points.len())
            .filter(|i| !chosen.contains(i))
            .max_by(|&a, &b| {
                let da = chosen
                    .iter()
                    .map(|&c| (points[a] - points[c]).norm())
                    .fold(f64::INFINITY, f64::min);
                let db = chosen
                    .iter()
                    .map(|&c| (points[b] - points[c]).norm())
                    .fold(f64::INFINITY, f64::min);
                da.total_cmp(&db)
            });
        match next {
            Some(n) => chosen.push(n),
            None => break,
        }
    }
    chosen
}

fn report(round: usize, cal: &Calibration, counts: [usize; 4]) -> RoundReport {
    RoundReport {
        round,
        attempted: counts[0],
        accepted: counts[1],
        gated_out: counts[2],
        failed: counts[3],
        focal: cal.bundle.cameras.iter().map(|c| [c[0], c[1]]).collect(),
        rms_reprojection: cal.bundle.rms_reprojection,
        lm_iterations: cal.bundle.report.iterations,
    }
}

/// Run Figure 4.9 on a simulated scene; `progress` sees every round.
pub fn run_simulated(
    scene: &SimScene,
    config: &ProcedureConfig,
    mut progress: impl FnMut(&RoundReport),
) -> Result<ProcedureResult, CalibrationError> {
    let nc = scene.cameras.len();
    let world = scene.measured_points();
    let blocks = scene.point_covariances();
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    let click = Normal::new(0.0, config.click_sigma.max(0.0))
        .unwrap_or_else(|_| Normal::new(0.0, 0.0).expect("zero normal"));

    // 1. Bootstrap from six manually identified points; should the six be
    //    too poorly spread for a linear calibration under the click noise,
    //    the operator places further points, up to twelve.
    let mut manual = 6;
    let (mut cal, mut data) = loop {
        let chosen = spread_points(&world, manual);
        let mut data = CalibrationData {
            camera_count: nc,
            world: chosen.iter().map(|&i| world[i]).collect(),
            world_blocks: chosen.iter().map(|&i| blocks[i]).collect(),
            observations: Vec::new(),
            image_sigma: config.click_sigma.max(config.locator.image_sigma),
        };
        for (k, &i) in chosen.iter().enumerate() {
            for (j, cam) in scene.cameras.iter().enumerate() {
                if let Some(u) = pinhole::project(&cam.params, &scene.points[i].truth) {
                    let u = u + Vector2::new(click.sample(&mut rng), click.sample(&mut rng));
                    data.observations.push(Observation {
                        camera: j,
                        point: k,
                        pixel: [u.x, u.y],
                    });
                }
            }
        }
        match calibrate(&data, config.model, &config.lm) {
            Ok(cal) => break (cal, data),
            Err(e) if manual >= MAX_MANUAL_POINTS.min(world.len()) => return Err(e),
            Err(_) => manual += 1,
        }
    };
    let mut rounds = vec![report(
        0,
        &cal,
        [manual * nc, data.observations.len(), 0, 0],
    )];
    progress(&rounds[0]);

    // 2. Iterate over the whole point set with the model-based locator.
    let chi2 = chi_square_2dof(config.gate_probability);
    let mut renderer = vision::render::Renderer::new(render_config(config.seed));
    let mut stable = false;
    for round in 1..=config.max_rounds {
        let mut obs = Vec::new();
        let mut counts = [0usize; 4];
        for (i, p) in scene.points.iter().enumerate() {
            for (j, cam) in scene.cameras.iter().enumerate() {
                counts[0] += 1;
                let img = render_tool(
                    &mut renderer,
                    cam,
                    j,
                    &scene.tool,
                    &p.true_pose,
                    (round * 100_000 + i) as u64,
                );
                let pred = TipPrediction {
                    camera: cal.bundle.cameras[j],
                    camera_covariance: Some(cal.bundle.camera_covariances[j]),
                    world_from_tool: p.measured_pose,
                    tip_covariance: Some(p.covariance),
                };
                match config.locator.locate(&img, &pred) {
                    Ok(loc) if loc.gate(chi2).accepted => {
                        counts[1] += 1;
                        obs.push(Observation {
                            camera: j,
                            point: i,
                            pixel: [loc.tip.x, loc.tip.y],
                        });
                    }
                    Ok(_) => counts[2] += 1,
                    Err(_) => counts[3] += 1,
                }
            }
        }
        let next = CalibrationData {
            camera_count: nc,
            world: world.clone(),
            world_blocks: blocks.clone(),
            observations: obs,
            image_sigma: config.locator.image_sigma,
        };
        let new_cal = calibrate(&next, config.model, &config.lm)?;
        let change = (0..nc)
            .flat_map(|j| {
                let (a, b) = (&new_cal.bundle.cameras[j], &cal.bundle.cameras[j]);
                let s = |k: usize| new_cal.bundle.camera_sigma(j, k).max(1e-9);
                [(a[0] - b[0]).abs() / s(0), (a[1] - b[1]).abs() / s(1)]
            })
            .fold(0.0, f64::max);
        cal = new_cal;
        data = next;
        rounds.push(report(round, &cal, counts));
        progress(&rounds[round]);
        if round > 1 && change < config.stable_sigmas {
            stable = true;
            break;
        }
    }
    Ok(ProcedureResult {
        calibration: cal,
        data,
        rounds,
        stable,
    })
}
