//! The thesis's experiment (section 4.6) reproduced in simulation, as data:
//! a Table 4.1 of intrinsics with standard deviations per world-point model,
//! the focal length against the number of scene points (Figure 4.11), every
//! camera's focal lengths and principal point against the number of scene
//! points (Figures 4.12 and 4.13), and the world-point movement vectors
//! (Figure 4.14).

use crate::bundle::Observation;
use crate::error::CalibrationError;
use crate::lm::LmConfig;
use crate::pipeline::{CalibrationData, calibrate};
use crate::sim::SimScene;
use crate::world_model::WorldPointModel;
use serde::Serialize;

/// The three models in the thesis's order.
pub fn thesis_models() -> [WorldPointModel; 3] {
    [
        WorldPointModel::Fixed,
        WorldPointModel::Uncorrelated,
        WorldPointModel::correlated(),
    ]
}

/// One row of Table 4.1: a camera's intrinsics and their standard deviations.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IntrinsicsRow {
    pub model: String,
    pub camera: usize,
    /// `[fx, fy, u0, v0]`.
    pub value: [f64; 4],
    pub sigma: [f64; 4],
    pub truth: [f64; 4],
}

impl IntrinsicsRow {
    /// Error in units of the reported standard deviation, per parameter.
    pub fn normalised_error(&self) -> [f64; 4] {
        std::array::from_fn(|k| (self.value[k] - self.truth[k]) / self.sigma[k].max(1e-12))
    }
}

/// Focal length of one camera against the number of points, one model.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FocalCurve {
    pub model: String,
    pub camera: usize,
    /// `(points, fx, sigma_fx)`.
    pub samples: Vec<(usize, f64, f64)>,
}

/// One calibration of a camera from the first `points` scene points.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IntrinsicsSample {
    pub points: usize,
    /// `[fx, fy, u0, v0]`.
    pub value: [f64; 4],
    pub sigma: [f64; 4],
}

/// A camera's intrinsics against the number of scene points, one model
/// (Figure 4.12 plots `fx, fy`, Figure 4.13 `u0, v0`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IntrinsicsCurve {
    pub model: String,
    pub camera: usize,
    pub samples: Vec<IntrinsicsSample>,
    /// The true `[fx, fy, u0, v0]`.
    pub truth: [f64; 4],
}

/// A world point's movement in the adjustment, beside its true error.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MovementVector {
    pub measured: [f64; 3],
    /// `X^ - X`: how far the bundle adjustment moved the point.
    pub recovered: [f64; 3],
    /// `X_true - X`: the robot's actual error there.
    pub truth: [f64; 3],
}

/// How close each model came, summarised.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModelSummary {
    pub model: String,
    /// Mean over cameras of `|fx - fx_true| / fx_true` and the same for `fy`.
    pub mean_relative_focal_error: f64,
    /// Mean over cameras of the principal-point error, pixels.
    pub mean_principal_point_error: f64,
    /// RMS of `|X^ - X_true|` over the points, metres.
    pub world_rms_error: f64,
    /// The same after removing the mean offset (a common shift of points and
    /// cameras together is not observable from the images).
    pub world_rms_error_centred: f64,
    /// Mean over cameras and `fx, fy, u0, v0` of `|error| / sigma`: about
    /// 0.8 when the reported standard deviations are honest.
    pub mean_normalised_error: f64,
    pub rms_reprojection: f64,
    pub iterations: usize,
    pub termination: String,
}

/// Everything the experiment produces.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ExperimentReport {
    pub points: usize,
    pub table: Vec<IntrinsicsRow>,
    pub focal_curves: Vec<FocalCurve>,
    /// Every camera under every model (model-major, then camera).
    pub intrinsic_curves: Vec<IntrinsicsCurve>,
    /// For the correlated model.
    pub movements: Vec<MovementVector>,
    pub summaries: Vec<ModelSummary>,
    /// RMS of `|X - X_true|`: the robot's own error before adjustment.
    pub measured_world_rms_error: f64,
}

/// The data of a simulated scene with its observations.
pub fn scene_data(scene: &SimScene, observations: &[Observation]) -> CalibrationData {
    CalibrationData {
        camera_count: scene.cameras.len(),
        world: scene.measured_points(),
        world_blocks: scene.point_covariances(),
        observations: observations.to_vec(),
        image_sigma: scene.config.image_sigma,
    }
}

fn arr3(v: &nalgebra::Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// A world-point model with the scale of its prior: the kinematic prior's
/// covariance times `scale^2` (1 is the prior as it stands).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScaledModel {
    pub model: WorldPointModel,
    pub scale: f64,
}

/// The thesis's three models with the kinematic prior as it stands.
pub fn thesis_scaled_models() -> Vec<ScaledModel> {
    thesis_models()
        .into_iter()
        .map(|model| ScaledModel { model, scale: 1.0 })
        .collect()
}

/// Run the three models on all points, and on the first `n` for each `n` in
/// `counts` (Figure 4.11, camera `curve_camera`).
pub fn run(
    scene: &SimScene,
    observations: &[Observation],
    counts: &[usize],
    curve_camera: usize,
    config: &LmConfig,
) -> Result<ExperimentReport, CalibrationError> {
    run_models(
        scene,
        observations,
        counts,
        curve_camera,
        config,
        &thesis_scaled_models(),
    )
}

/// [`run`] with the given models and prior scales (`rig calibrate --sim
/// --report` passes the hyperparameters it learned).
pub fn run_models(
    scene: &SimScene,
    observations: &[Observation],
    counts: &[usize],
    curve_camera: usize,
    config: &LmConfig,
    models: &[ScaledModel],
) -> Result<ExperimentReport, CalibrationError> {
    let data = scene_data(scene, observations);
    let scaled = |m: &ScaledModel| CalibrationData {
        world_blocks: data
            .world_blocks
            .iter()
            .map(|b| b * m.scale.powi(2))
            .collect(),
        ..data.clone()
    };
    let truth: Vec<[f64; 4]> = scene
        .cameras
        .iter()
        .map(|c| [c.params[0], c.params[1], c.params[2], c.params[3]])
        .collect();
    let n = scene.points.len();
    let rms = |d: &mut dyn Iterator<Item = f64>| {
        let v: Vec<f64> = d.collect();
        (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
    };
    let measured_world_rms_error =
        rms(&mut scene.points.iter().map(|p| (p.measured - p.truth).norm()));
    let mut table = Vec::new();
    let mut summaries = Vec::new();
    let mut movements = Vec::new();
    for m in models {
        let model = m.model;
        let cal = calibrate(&scaled(m), model, config)?;
        let b = &cal.bundle;
        let mut focal = 0.0;
        let mut pp = 0.0;
        for (j, t) in truth.iter().enumerate() {
            let c = &b.cameras[j];
            let row = IntrinsicsRow {
                model: model.name().into(),
                camera: j,
                value: [c[0], c[1], c[2], c[3]],
                sigma: std::array::from_fn(|k| b.camera_sigma(j, k)),
                truth: *t,
            };
            focal += 0.5 * ((c[0] - t[0]).abs() / t[0] + (c[1] - t[1]).abs() / t[1]);
            pp += ((c[2] - t[2]).powi(2) + (c[3] - t[3]).powi(2)).sqrt();
            table.push(row);
        }
        let nc = truth.len().max(1) as f64;
        summaries.push(ModelSummary {
            model: model.name().into(),
            mean_relative_focal_error: focal / nc,
            mean_principal_point_error: pp / nc,
            world_rms_error: rms(&mut b
                .points
                .iter()
                .zip(&scene.points)
                .map(|(x, p)| (x - p.truth).norm())),
            world_rms_error_centred: {
                let mean: nalgebra::Vector3<f64> = b
                    .points
                    .iter()
                    .zip(&scene.points)
                    .map(|(x, p)| x - p.truth)
                    .sum::<nalgebra::Vector3<f64>>()
                    / n.max(1) as f64;
                rms(&mut b
                    .points
                    .iter()
                    .zip(&scene.points)
                    .map(|(x, p)| (x - p.truth - mean).norm()))
            },
            mean_normalised_error: table[table.len() - truth.len()..]
                .iter()
                .flat_map(|r| r.normalised_error())
                .map(f64::abs)
                .sum::<f64>()
                / (4.0 * nc),
            rms_reprojection: b.rms_reprojection,
            iterations: b.report.iterations,
            termination: format!("{:?}", b.report.termination),
        });
        if matches!(model, WorldPointModel::Correlated { .. }) {
            movements = b
                .points
                .iter()
                .zip(&scene.points)
                .map(|(x, p)| MovementVector {
                    measured: arr3(&p.measured),
                    recovered: arr3(&(x - p.measured)),
                    truth: arr3(&(p.truth - p.measured)),
                })
                .collect();
        }
    }
    let mut intrinsic_curves = Vec::new();
    for m in models {
        let model = m.model;
        let data = scaled(m);
        let mut curves: Vec<IntrinsicsCurve> = truth
            .iter()
            .enumerate()
            .map(|(camera, t)| IntrinsicsCurve {
                model: model.name().into(),
                camera,
                samples: Vec::new(),
                truth: *t,
            })
            .collect();
        for &k in counts.iter().filter(|&&k| k >= 6 && k <= n) {
            // A subset too small for some camera is left out of the curve.
            if let Ok(cal) = calibrate(&data.first_points(k), model, config) {
                let b = &cal.bundle;
                for (j, curve) in curves.iter_mut().enumerate() {
                    let c = &b.cameras[j];
                    curve.samples.push(IntrinsicsSample {
                        points: k,
                        value: [c[0], c[1], c[2], c[3]],
                        sigma: std::array::from_fn(|p| b.camera_sigma(j, p)),
                    });
                }
            }
        }
        intrinsic_curves.extend(curves);
    }
    let focal_curves = intrinsic_curves
        .iter()
        .filter(|c| c.camera == curve_camera)
        .map(|c| FocalCurve {
            model: c.model.clone(),
            camera: curve_camera,
            samples: c
                .samples
                .iter()
                .map(|s| (s.points, s.value[0], s.sigma[0]))
                .collect(),
        })
        .collect();
    Ok(ExperimentReport {
        points: n,
        table,
        focal_curves,
        intrinsic_curves,
        movements,
        summaries,
        measured_world_rms_error,
    })
}

impl ExperimentReport {
    /// Table 4.1 as Markdown.
    pub fn table_markdown(&self) -> String {
        let mut s = String::new();
        let mut last = String::new();
        for row in &self.table {
            if row.model != last {
                s.push_str(&format!(
                    "\n{} world points\n\n| camera | fx | dfx | fy | dfy | u0 | du0 | v0 | dv0 | true fx | true fy | true u0 | true v0 |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
                    row.model
                ));
                last = row.model.clone();
            }
            s.push_str(&format!(
                "| {} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} |\n",
                row.camera,
                row.value[0], row.sigma[0], row.value[1], row.sigma[1],
                row.value[2], row.sigma[2], row.value[3], row.sigma[3],
                row.truth[0], row.truth[1], row.truth[2], row.truth[3],
            ));
        }
        s
    }
}
