//! Robust offline calibration: gating by the innovation ellipse, iterated.
//!
//! A gross tip mislocation (a reflection, the wrong blob) pulls a
//! least-squares bundle everywhere. We gate as the live procedure does
//! (section 4.5.2, [`crate::tip::gate`]), but over the whole recorded set
//! and iterated:
//!
//! 1. fit with a loose prior: the uncorrelated model with the robot's
//!    kinematic prior widened by [`GateConfig::loose_scale`], so the points
//!    follow their images and the robot's own error, whatever its size, does
//!    not show as image residual (three cameras over-determine a point, so
//!    a mislocated tip still does);
//! 2. gate every observation, kept or not, against that fit: innovation
//!    `m - f(c, X^)` with covariance `J S J^T + sigma^2 I`, `S` the fit's
//!    joint covariance of that camera and that point, against the
//!    chi-square bound of [`GateConfig::probability`];
//! 3. reject, among the kept, those outside the bound *and* within a factor
//!    [`GateConfig::shrink`] of the worst distance; readmit the rejected
//!    that are now inside the bound; refit and repeat until the kept set no
//!    longer changes ([`GateConfig::max_rounds`] at most).
//!
//! 4. once settled, check each point with a rejected view: if swapping it
//!    for one of the point's kept views lets the point (cameras held)
//!    fit its views and the robot's reading markedly better, swap and go
//!    on gating. An outlier drags its point, so one of the point's good
//!    views can look worse than the bad one; the swap undoes that.
//!
//! Taking the worst first matters: a gross outlier drags the fit, so at
//! first good observations near it (the same point in the other cameras)
//! look bad too. Removing only the worst, then testing everything again
//! (rejected ones included), readmits those once the drag is gone.
//! [`crate::offline`] then learns the hyperparameters on the kept set and
//! gates once more with the chosen model ([`innovations`]), with step 4
//! done again under that model's prior: each point's prior given its
//! neighbours ([`conditional_priors`]), which for a smoothly erring arm
//! pins the point far better than its own reading, so it tells the bad
//! view from a good one even when the bad view's error lies along the
//! epipolar line of a good one (the two remaining views then agree either
//! way).

use crate::bundle::{BundleInput, BundleResult, Observation, bundle_adjust};
use crate::error::CalibrationError;
use crate::lm::LmConfig;
use crate::pinhole::{self, CameraVector};
use crate::pipeline::CalibrationData;
use crate::tip::gate::{chi_square_2dof, gate};
use crate::world_model::WorldPointModel;
use nalgebra::{Matrix2, Matrix3, SMatrix, Vector2, Vector3};
use serde::Serialize;

/// Settings of the iterated gate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GateConfig {
    /// Probability inside the gate (chi-square, two degrees of freedom).
    pub probability: f64,
    pub max_rounds: usize,
    /// How much wider than the kinematic prior the first fits' prior is.
    pub loose_scale: f64,
    /// Above this fraction of rejections the report warns.
    pub warn_fraction: f64,
    /// Each round rejects only distances above this share of the worst.
    pub shrink: f64,
}

impl Default for GateConfig {
    fn default() -> Self {
        GateConfig {
            probability: 0.999,
            max_rounds: 30,
            loose_scale: 5.0,
            warn_fraction: 0.05,
            shrink: 0.2,
        }
    }
}

/// An observation the gate rejected.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Rejection {
    /// Index in the observation list.
    pub observation: usize,
    pub point: usize,
    pub camera: usize,
    /// `|m - f(c, X^)|`, pixels.
    pub residual: f64,
    /// Squared Mahalanobis distance of the innovation.
    pub distance2: f64,
}

/// What the gate did.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct GateReport {
    pub rejected: Vec<Rejection>,
    /// Observations tested.
    pub tested: usize,
    /// Gate-and-refit rounds run.
    pub rounds: usize,
    /// Whether the kept set stopped changing.
    pub settled: bool,
    pub warn_fraction: f64,
}

impl GateReport {
    pub fn fraction(&self) -> f64 {
        self.rejected.len() as f64 / self.tested.max(1) as f64
    }

    /// A warning when more than [`GateConfig::warn_fraction`] were rejected.
    pub fn warning(&self) -> Option<String> {
        (self.fraction() > self.warn_fraction).then(|| {
            format!(
                "warning: {} of {} observations ({:.1}%) rejected as outliers, more than {:.0}%: check the tip detection and the camera assignment",
                self.rejected.len(),
                self.tested,
                100.0 * self.fraction(),
                100.0 * self.warn_fraction
            )
        })
    }
}

/// Gate every observation of `data` against `fit`, whose world points had
/// the per-point covariances `blocks` (used for the fixed model, whose
/// points are not parameters). `None` where the observation is inside.
pub fn gate_against(
    fit: &BundleResult,
    data: &CalibrationData,
    blocks: &[Matrix3<f64>],
    chi2: f64,
) -> Result<Vec<Option<Rejection>>, CalibrationError> {
    Ok(innovations(fit, data, blocks, chi2)?
        .into_iter()
        .map(|(r, inside)| (!inside).then_some(r))
        .collect())
}

/// Every observation's innovation against `fit` (as [`gate_against`]), as
/// a [`Rejection`] record whether or not it is rejected, with whether it
/// lies inside the gate.
pub fn innovations(
    fit: &BundleResult,
    data: &CalibrationData,
    blocks: &[Matrix3<f64>],
    chi2: f64,
) -> Result<Vec<(Rejection, bool)>, CalibrationError> {
    let cov = fit
        .covariance()
        .ok_or(CalibrationError::SingularCurvature)?;
    let nc = 10 * fit.cameras.len();
    let adjusted = cov.nrows() > nc;
    let sigma2 = data.image_sigma * data.image_sigma;
    Ok(data
        .observations
        .iter()
        .enumerate()
        .map(|(index, o)| {
            let camera: &CameraVector = &fit.cameras[o.camera];
            let point = fit.points[o.point];
            let Some(p) = pinhole::project_with_jacobians(camera, &point) else {
                let r = Rejection {
                    observation: index,
                    point: o.point,
                    camera: o.camera,
                    residual: f64::INFINITY,
                    distance2: f64::INFINITY,
                };
                return (r, false);
            };
            let (cj, pi) = (10 * o.camera, nc + 3 * o.point);
            let scc: SMatrix<f64, 10, 10> = cov.fixed_view::<10, 10>(cj, cj).into_owned();
            let mut s: Matrix2<f64> = p.d_params * scc * p.d_params.transpose();
            if adjusted {
                let spp: Matrix3<f64> = cov.fixed_view::<3, 3>(pi, pi).into_owned();
                let scp: SMatrix<f64, 10, 3> = cov.fixed_view::<10, 3>(cj, pi).into_owned();
                let cross = p.d_params * scp * p.d_point.transpose();
                s += p.d_point * spp * p.d_point.transpose() + cross + cross.transpose();
            } else if let Some(b) = blocks.get(o.point) {
                s += p.d_point * b * p.d_point.transpose();
            }
            s += Matrix2::identity() * sigma2;
            let m = Vector2::from(o.pixel);
            let d = gate(&m, &p.point, &s, chi2);
            let r = Rejection {
                observation: index,
                point: o.point,
                camera: o.camera,
                residual: (m - p.point).norm(),
                distance2: d.distance2,
            };
            (r, d.accepted)
        })
        .collect())
}

/// Each point's prior with the other points given, under the world prior
/// `prior` (scaled as the fit used it) and the fit's adjusted points: the
/// reading minus the offset its neighbours predict, `X_i - m_i` with
/// `m_i = -P_ii^-1 sum_(j != i) P_ij d_j`, `d = X - X^`, and covariance
/// `P_ii^-1` (`P = S_X^-1`). For the uncorrelated model it is the point's
/// own reading and block. What tells a point's bad view from its good ones
/// when two views agree either way (step 4): the arm errs smoothly, so the
/// neighbours say where the point is far better than its own reading.
pub fn conditional_priors(
    fit: &BundleResult,
    world: &[Vector3<f64>],
    prior: &crate::world_model::WorldPrior,
) -> Vec<(Vector3<f64>, Matrix3<f64>)> {
    let n = world.len();
    let d = nalgebra::DVector::from_iterator(
        3 * n,
        world
            .iter()
            .zip(&fit.points)
            .flat_map(|(x, xh)| (x - xh).iter().copied().collect::<Vec<_>>()),
    );
    let pd = prior.information.apply(&d);
    let dense = prior.information.to_dense();
    (0..n)
        .map(|i| {
            let pii: Matrix3<f64> = dense.fixed_view::<3, 3>(3 * i, 3 * i).into_owned();
            let di: Vector3<f64> = d.fixed_rows::<3>(3 * i).into_owned();
            let rest: Vector3<f64> = pd.fixed_rows::<3>(3 * i).into_owned() - pii * di;
            match pii.try_inverse() {
                Some(c) => (world[i] + c * rest, c),
                None => (world[i], Matrix3::identity()),
            }
        })
        .collect()
}

/// `data` with only the observations whose `keep` is true.
pub fn kept(data: &CalibrationData, keep: &[bool]) -> CalibrationData {
    CalibrationData {
        observations: data
            .observations
            .iter()
            .zip(keep)
            .filter(|(_, k)| **k)
            .map(|(o, _)| *o)
            .collect::<Vec<Observation>>(),
        ..data.clone()
    }
}

/// The iterated gate of the module docs, from cameras `seed`. Returns the
/// kept mask (one entry per observation of `data`) and the report.
pub fn iterated_gate(
    data: &CalibrationData,
    seed: &[CameraVector],
    config: &GateConfig,
    lm: &LmConfig,
) -> Result<(Vec<bool>, GateReport), CalibrationError> {
    let chi2 = chi_square_2dof(config.probability);
    let loose: Vec<Matrix3<f64>> = data
        .world_blocks
        .iter()
        .map(|b| b * config.loose_scale.powi(2))
        .collect();
    let mut keep = vec![true; data.observations.len()];
    let mut cameras = seed.to_vec();
    let mut report = GateReport {
        tested: data.observations.len(),
        warn_fraction: config.warn_fraction,
        ..GateReport::default()
    };
    for _ in 0..config.max_rounds.max(1) {
        report.rounds += 1;
        let subset = kept(data, &keep);
        let fit = bundle_adjust(
            &BundleInput {
                cameras: cameras.clone(),
                world: data.world.clone(),
                world_blocks: loose.clone(),
                observations: subset.observations,
                image_sigma: data.image_sigma,
                model: WorldPointModel::Uncorrelated,
            },
            lm,
        )?;
        cameras = fit.cameras.clone();
        let verdict = gate_against(&fit, data, &loose, chi2)?;
        let d2 = |v: &Option<Rejection>| v.as_ref().map_or(0.0, |r| r.distance2);
        let worst = verdict
            .iter()
            .zip(&keep)
            .filter(|(_, k)| **k)
            .map(|(v, _)| d2(v))
            .fold(0.0, f64::max);
        let bound = if worst.is_finite() {
            chi2.max(config.shrink * worst)
        } else {
            chi2
        };
        let next: Vec<bool> = verdict
            .iter()
            .zip(&keep)
            .map(|(v, &k)| if k { d2(v) <= bound } else { v.is_none() })
            .collect();
        report.rejected = verdict
            .into_iter()
            .zip(&next)
            .filter(|(_, n)| !**n)
            .filter_map(|(v, _)| v)
            .collect();
        if next == keep {
            let priors: Vec<_> = data
                .world
                .iter()
                .copied()
                .zip(loose.iter().copied())
                .collect();
            if swap_views(&fit, data, &priors, &mut keep) {
                continue;
            }
            report.settled = true;
            break;
        }
        keep = next;
    }
    Ok((keep, report))
}

/// The cost of point `i` seen through `views` by the fixed `cameras`, its
/// position free under the robot's reading `x0` with covariance `block`:
/// a few Gauss-Newton steps from `start`.
fn point_cost(
    cameras: &[CameraVector],
    views: &[Observation],
    x0: &Vector3<f64>,
    block: &Matrix3<f64>,
    start: Vector3<f64>,
    sigma2: f64,
) -> f64 {
    let Some(info) = block.try_inverse() else {
        return f64::INFINITY;
    };
    let cost = |x: &Vector3<f64>| -> f64 {
        let prior = (x0 - x).dot(&(info * (x0 - x)));
        views
            .iter()
            .map(|o| {
                pinhole::project(&cameras[o.camera], x).map_or(f64::INFINITY, |p| {
                    (Vector2::from(o.pixel) - p).norm_squared() / sigma2
                })
            })
            .sum::<f64>()
            + prior
    };
    let mut x = start;
    for _ in 0..10 {
        let mut h = info;
        let mut g = info * (x0 - x);
        for o in views {
            let Some(p) = pinhole::project_with_jacobians(&cameras[o.camera], &x) else {
                return f64::INFINITY;
            };
            let e = Vector2::from(o.pixel) - p.point;
            h += p.d_point.transpose() * p.d_point / sigma2;
            g += p.d_point.transpose() * e / sigma2;
        }
        let Some(dx) = h.cholesky().map(|c| c.solve(&g)) else {
            break;
        };
        x += dx;
        if dx.norm() < 1e-10 {
            break;
        }
    }
    cost(&x)
}

/// Step 4 of the module docs; whether anything was swapped. `priors[i]`
/// is point `i`'s prior (mean, covariance) with the other points given.
pub fn swap_views(
    fit: &BundleResult,
    data: &CalibrationData,
    priors: &[(Vector3<f64>, Matrix3<f64>)],
    keep: &mut [bool],
) -> bool {
    let sigma2 = data.image_sigma * data.image_sigma;
    let mut changed = false;
    for (i, (x0, block)) in priors.iter().enumerate() {
        let views: Vec<usize> = (0..data.observations.len())
            .filter(|&k| data.observations[k].point == i)
            .collect();
        let (kept_v, rejected_v): (Vec<usize>, Vec<usize>) = views.iter().partition(|&&k| keep[k]);
        if rejected_v.is_empty() || kept_v.len() < 2 {
            continue;
        }
        let cost = |set: &[usize]| {
            let obs: Vec<Observation> = set.iter().map(|&k| data.observations[k]).collect();
            point_cost(&fit.cameras, &obs, x0, block, fit.points[i], sigma2)
        };
        let base = cost(&kept_v);
        let mut best = (base, None);
        for &r in &rejected_v {
            for &k in &kept_v {
                let set: Vec<usize> = kept_v.iter().map(|&v| if v == k { r } else { v }).collect();
                let c = cost(&set);
                if c < best.0 {
                    best = (c, Some((r, k)));
                }
            }
        }
        // Markedly better: by more than the gate's own scale.
        if let (c, Some((r, k))) = best
            && c < 0.5 * base
            && base - c > 10.0
        {
            keep[r] = true;
            keep[k] = false;
            changed = true;
        }
    }
    changed
}
