//! The world-error model's hyperparameters learned from the data, and the
//! choice of model by evidence.
//!
//! The robot's points err with covariance `s^2 S_X(lambda)`: `S_X` the
//! section 4.3.2 kinematic prior ([`crate::robot`]) with, for the correlated
//! model, the cross-covariances of coherence length `lambda`
//! ([`crate::world_model`]). The prior's size `s` (reported as the robot's
//! RMS tip error, `s` times the prior's own RMS) and `lambda` are unknown:
//! the kinematic tolerances give each point about half a millimetre whatever
//! the arm's real accuracy is.
//!
//! # Method: type-II maximum likelihood of the Laplace evidence
//!
//! We choose `(s, lambda)` to maximise the bundle's marginal likelihood
//! `ln Z(s, lambda)` ([`crate::bundle`] module docs): the probability of the
//! images and the robot's readings with the cameras and the true points
//! integrated out, in the Gauss-Newton (Laplace) approximation at each
//! optimum. Why this and not cross-validated reprojection: the evidence
//! uses every observation at once (no folds to refit, one bundle per
//! trial), it has a proper maximum in `s` (too small a prior leaves
//! residuals the cameras must absorb, `chi2` grows; too large a prior pays
//! `ln det S_X`, the Occam factor), and the same number compares the fixed,
//! uncorrelated and correlated models, which held-out reprojection of a
//! point the robot measured does not do cleanly (a held-out point's image
//! residual hardly depends on the prior when the other cameras see it).
//!
//! The search is in `ln s` and `ln lambda`: a coarse grid over
//! [`HyperConfig::scale_range`] x [`HyperConfig::coherence_range`], then
//! golden-section refinement along each axis, each bundle warm-started
//! from the best cameras so far. The uncertainty of each estimate is the
//! Laplace one: the inverse of the negated second derivatives of `ln Z` in
//! `(ln s, ln lambda)` by central differences, so an estimate is reported
//! as a value with the standard deviation of its logarithm (a factor).
//! When the learned coherence length is long against the workcell, only
//! about `s^2 / lambda` is determined (the exponential kernel's short-range
//! slope): `ln s` and `ln lambda` are then strongly correlated and each
//! factor alone looks wide. The cameras hardly move along that ridge, so
//! the hyperparameters' uncertainty adds little to theirs (law of total
//! variance, to first order); the bundle's covariance leaves it out
//! ([`crate::bundle`] module docs).
//!
//! # Choosing the model
//!
//! Each model's evidence is `ln Z` at its optimum times an Occam factor for
//! its learned hyperparameters (log-uniform priors over the search ranges,
//! integrated by Laplace): `ln Z* + sum_k ln(sqrt(2 pi) sigma_k / width_k)`.
//! A hyperparameter fixed by the user costs nothing. The fixed model has
//! none. [`ModelChoice::Auto`] takes the largest and says by how much.

use crate::bundle::{BundleInput, BundleResult, bundle_adjust, bundle_adjust_with_prior};
use crate::error::CalibrationError;
use crate::lm::LmConfig;
use crate::pinhole::CameraVector;
use crate::pipeline::CalibrationData;
use crate::world_model::{WorldPointModel, WorldPrior};
use nalgebra::Matrix3;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// Which world-point model to use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelChoice {
    /// The one with the largest evidence.
    #[default]
    Auto,
    Fixed,
    Uncorrelated,
    Correlated,
}

impl ModelChoice {
    pub fn name(&self) -> &'static str {
        match self {
            ModelChoice::Auto => "auto",
            ModelChoice::Fixed => "fixed",
            ModelChoice::Uncorrelated => "uncorrelated",
            ModelChoice::Correlated => "correlated",
        }
    }
}

/// Search settings, and the hyperparameters the user fixed.
#[derive(Clone, Debug, PartialEq)]
pub struct HyperConfig {
    /// The prior scale `s`, when fixed.
    pub scale: Option<f64>,
    /// The coherence length, metres, when fixed.
    pub coherence: Option<f64>,
    /// Search range of `s`.
    pub scale_range: (f64, f64),
    /// Search range of `lambda`, metres.
    pub coherence_range: (f64, f64),
    /// Grid points along each axis before refinement.
    pub grid: (usize, usize),
    /// Golden-section steps per axis and sweep.
    pub refine_steps: usize,
    /// Refinement sweeps over the axes.
    pub sweeps: usize,
    pub lm: LmConfig,
}

impl Default for HyperConfig {
    fn default() -> Self {
        HyperConfig {
            scale: None,
            coherence: None,
            scale_range: (0.05, 50.0),
            coherence_range: (0.05, 5.0),
            grid: (8, 5),
            refine_steps: 7,
            sweeps: 2,
            lm: LmConfig::default(),
        }
    }
}

/// A learned (or given) hyperparameter.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Estimate {
    pub value: f64,
    /// Standard deviation of `ln value`; `None` when the user fixed it.
    pub ln_sigma: Option<f64>,
}

impl Estimate {
    /// The one-sigma interval `value */ exp(ln_sigma)`.
    pub fn interval(&self) -> (f64, f64) {
        let f = self.ln_sigma.unwrap_or(0.0).exp();
        (self.value / f, self.value * f)
    }
}

/// One model fitted with its hyperparameters.
#[derive(Clone, Debug)]
pub struct ModelFit {
    pub model: WorldPointModel,
    /// The prior scale `s` (absent for the fixed model).
    pub scale: Option<Estimate>,
    /// The coherence length, metres (correlated only).
    pub coherence: Option<Estimate>,
    /// The robot's RMS tip error implied by `s`, metres.
    pub robot_rms: Option<Estimate>,
    /// `ln Z` at the hyperparameters.
    pub ln_evidence: f64,
    /// `ln Z` with the Occam factor of the learned hyperparameters.
    pub ln_model_evidence: f64,
    /// Bundle adjustments run.
    pub evaluations: usize,
    pub bundle: BundleResult,
}

/// The chosen model and why.
#[derive(Clone, Debug)]
pub struct Selection {
    pub chosen: ModelFit,
    /// Every model tried (the chosen one too), for the report.
    pub candidates: Vec<CandidateSummary>,
    pub reason: String,
}

/// A tried model, for tables.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CandidateSummary {
    pub model: String,
    pub scale: Option<Estimate>,
    pub coherence: Option<Estimate>,
    pub robot_rms_m: Option<Estimate>,
    pub ln_evidence: f64,
    pub ln_model_evidence: f64,
}

impl ModelFit {
    pub fn summary(&self) -> CandidateSummary {
        CandidateSummary {
            model: self.model.name().into(),
            scale: self.scale,
            coherence: self.coherence,
            robot_rms_m: self.robot_rms,
            ln_evidence: self.ln_evidence,
            ln_model_evidence: self.ln_model_evidence,
        }
    }
}

/// RMS of the prior's per-point errors, metres: `sqrt(mean trace S_ii)`.
pub fn prior_rms(blocks: &[Matrix3<f64>]) -> f64 {
    let n = blocks.len().max(1) as f64;
    (blocks.iter().map(|b| b.trace()).sum::<f64>() / n).sqrt()
}

/// The model's evaluator: one bundle per hyperparameter setting, warm
/// started from the best cameras seen.
struct Evaluator<'a> {
    data: &'a CalibrationData,
    lm: &'a LmConfig,
    warm: Vec<CameraVector>,
    best: Option<(f64, BundleResult, (f64, f64))>,
    evaluations: usize,
    /// The unit-scale prior per coherence length (`ln lambda` bits; 0 for
    /// the uncorrelated model).
    priors: HashMap<u64, WorldPrior>,
}

impl<'a> Evaluator<'a> {
    /// `ln Z` at `(ln s, ln lambda)` (`lambda` ignored unless correlated).
    fn ln_z(&mut self, correlated: bool, u: f64, v: f64) -> f64 {
        let s = u.exp();
        let model = if correlated {
            WorldPointModel::Correlated {
                coherence_length: v.exp(),
            }
        } else {
            WorldPointModel::Uncorrelated
        };
        let input = BundleInput {
            cameras: self.warm.clone(),
            world: self.data.world.clone(),
            world_blocks: Vec::new(),
            observations: self.data.observations.clone(),
            image_sigma: self.data.image_sigma,
            model,
        };
        self.evaluations += 1;
        // One factorisation of the prior per coherence length; a scale
        // only rescales it.
        let key = if correlated { v.to_bits() } else { 0 };
        let unit = match self.priors.get(&key) {
            Some(p) => Ok(p.clone()),
            None => {
                WorldPrior::new(&self.data.world, &self.data.world_blocks, model).and_then(|p| {
                    let p = p.ok_or(CalibrationError::CovarianceNotPositiveDefinite(
                        "world-point covariance",
                    ))?;
                    self.priors.insert(key, p.clone());
                    Ok(p)
                })
            }
        };
        match unit.and_then(|p| bundle_adjust_with_prior(&input, p.scaled(s * s), self.lm)) {
            Ok(r) if r.ln_evidence.is_finite() => {
                let z = r.ln_evidence;
                if self.best.as_ref().is_none_or(|(b, _, _)| z > *b) {
                    self.warm = r.cameras.clone();
                    self.best = Some((z, r, (u, v)));
                }
                z
            }
            _ => f64::NEG_INFINITY,
        }
    }
}

/// Golden-section maximisation of `f` on `[a, b]` in `steps` evaluations
/// beyond the two interior points; returns the best abscissa seen.
fn golden(mut f: impl FnMut(f64) -> f64, mut a: f64, mut b: f64, steps: usize) -> f64 {
    let r = (5f64.sqrt() - 1.0) / 2.0;
    let mut c = b - r * (b - a);
    let mut d = a + r * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..steps {
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - r * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + r * (b - a);
            fd = f(d);
        }
    }
    if fc > fd { c } else { d }
}

/// `ln(sqrt(2 pi) sigma / width)`, at most zero: the Laplace Occam factor of
/// one hyperparameter with a log-uniform prior of `width` (in logs).
fn occam(ln_sigma: Option<f64>, width: f64) -> f64 {
    match ln_sigma {
        Some(s) if s.is_finite() => ((2.0 * std::f64::consts::PI).sqrt() * s / width)
            .ln()
            .min(0.0),
        _ => 0.0,
    }
}

/// Fit one model: the hyperparameters the user did not fix are learned.
pub fn fit(
    data: &CalibrationData,
    model: ModelChoice,
    seed: &[CameraVector],
    config: &HyperConfig,
) -> Result<ModelFit, CalibrationError> {
    let prior = prior_rms(&data.world_blocks);
    if model == ModelChoice::Fixed {
        let input = BundleInput {
            cameras: seed.to_vec(),
            world: data.world.clone(),
            world_blocks: data.world_blocks.clone(),
            observations: data.observations.clone(),
            image_sigma: data.image_sigma,
            model: WorldPointModel::Fixed,
        };
        let bundle = bundle_adjust(&input, &config.lm)?;
        return Ok(ModelFit {
            model: WorldPointModel::Fixed,
            scale: None,
            coherence: None,
            robot_rms: None,
            ln_evidence: bundle.ln_evidence,
            ln_model_evidence: bundle.ln_evidence,
            evaluations: 1,
            bundle,
        });
    }
    // The evaluator builds its priors without the bundle's input checks:
    // name a bad point covariance here.
    crate::error::check_point_covariances(&data.world_blocks)?;
    let correlated = matches!(model, ModelChoice::Correlated | ModelChoice::Auto);
    let mut ev = Evaluator {
        data,
        lm: &config.lm,
        warm: seed.to_vec(),
        best: None,
        evaluations: 0,
        priors: HashMap::new(),
    };
    let (u0, u1) = (config.scale_range.0.ln(), config.scale_range.1.ln());
    let (v0, v1) = (config.coherence_range.0.ln(), config.coherence_range.1.ln());
    let fixed_u = config.scale.map(f64::ln);
    let fixed_v = if correlated {
        config.coherence.map(f64::ln)
    } else {
        Some(0.0)
    };
    let axis = |lo: f64, hi: f64, n: usize| -> Vec<f64> {
        let n = n.max(2);
        (0..n)
            .map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64)
            .collect()
    };
    let us = fixed_u.map_or_else(|| axis(u0, u1, config.grid.0), |u| vec![u]);
    let vs = fixed_v.map_or_else(|| axis(v0, v1, config.grid.1), |v| vec![v]);
    // Coarse grid, from the loosest prior down (a loose prior converges
    // from a rough seed; tighter ones then start from its cameras).
    for &v in &vs {
        for &u in us.iter().rev() {
            ev.ln_z(correlated, u, v);
        }
    }
    let Some((_, _, (mut bu, mut bv))) = ev.best.clone() else {
        // Every trial failed: report the first failure.
        let input = BundleInput {
            cameras: seed.to_vec(),
            world: data.world.clone(),
            world_blocks: data.world_blocks.clone(),
            observations: data.observations.clone(),
            image_sigma: data.image_sigma,
            model: WorldPointModel::Uncorrelated,
        };
        return Err(bundle_adjust(&input, &config.lm)
            .err()
            .unwrap_or(CalibrationError::SingularCurvature));
    };
    let du = if us.len() > 1 { us[1] - us[0] } else { 0.0 };
    let dv = if vs.len() > 1 { vs[1] - vs[0] } else { 0.0 };
    for _ in 0..config.sweeps {
        if fixed_u.is_none() {
            let v = bv;
            bu = golden(
                |u| ev.ln_z(correlated, u, v),
                (bu - du).max(u0 - du),
                (bu + du).min(u1 + du),
                config.refine_steps,
            );
        }
        if fixed_v.is_none() {
            let u = bu;
            bv = golden(
                |v| ev.ln_z(correlated, u, v),
                (bv - dv).max(v0 - dv),
                (bv + dv).min(v1 + dv),
                config.refine_steps,
            );
        }
        if let Some((_, _, (u, v))) = ev.best {
            bu = u;
            bv = v;
        }
    }
    // Laplace uncertainty of the learned ones.
    let h = 0.15;
    let z0 = ev.best.as_ref().map_or(f64::NEG_INFINITY, |b| b.0);
    let best = ev.best.clone();
    let mut second = |du: f64, dv: f64| {
        let zp = ev.ln_z(correlated, bu + du, bv + dv);
        let zm = ev.ln_z(correlated, bu - du, bv - dv);
        (zp - 2.0 * z0 + zm) / (h * h)
    };
    let learn_u = fixed_u.is_none();
    let learn_v = fixed_v.is_none();
    let huu = if learn_u { second(h, 0.0) } else { 0.0 };
    let hvv = if learn_v { second(0.0, h) } else { 0.0 };
    let (su, sv) = if learn_u && learn_v {
        // Mixed derivative from the diagonal direction.
        let hdd = second(h, h);
        let huv = 0.5 * (hdd - huu - hvv);
        let det = huu * hvv - huv * huv;
        if huu < 0.0 && det > 0.0 {
            (Some((-hvv / det).sqrt()), Some((-huu / det).sqrt()))
        } else {
            (
                (huu < 0.0).then(|| (-1.0 / huu).sqrt()),
                (hvv < 0.0).then(|| (-1.0 / hvv).sqrt()),
            )
        }
    } else {
        (
            (learn_u && huu < 0.0).then(|| (-1.0 / huu).sqrt()),
            (learn_v && hvv < 0.0).then(|| (-1.0 / hvv).sqrt()),
        )
    };
    // The difference probes may have found a (slightly) better point; keep
    // the optimum the uncertainties were computed at.
    let (z, bundle, _) = best.ok_or(CalibrationError::SingularCurvature)?;
    let evaluations = ev.evaluations;
    let mut ln_model = z;
    if learn_u {
        ln_model += if su.is_some() {
            occam(su, u1 - u0)
        } else {
            -(u1 - u0).ln().max(0.0)
        };
    }
    if learn_v && correlated {
        ln_model += if sv.is_some() {
            occam(sv, v1 - v0)
        } else {
            -(v1 - v0).ln().max(0.0)
        };
    }
    let scale = Estimate {
        value: config.scale.unwrap_or(bu.exp()),
        ln_sigma: if learn_u {
            Some(su.unwrap_or(f64::INFINITY))
        } else {
            None
        },
    };
    let coherence = correlated.then(|| Estimate {
        value: config.coherence.unwrap_or(bv.exp()),
        ln_sigma: if learn_v {
            Some(sv.unwrap_or(f64::INFINITY))
        } else {
            None
        },
    });
    Ok(ModelFit {
        model: bundle.model,
        scale: Some(scale),
        coherence,
        robot_rms: Some(Estimate {
            value: scale.value * prior,
            ln_sigma: scale.ln_sigma,
        }),
        ln_evidence: z,
        ln_model_evidence: ln_model,
        evaluations,
        bundle,
    })
}

/// Fit `choice` (every model, for [`ModelChoice::Auto`]) and say which
/// was taken and why.
pub fn select(
    data: &CalibrationData,
    choice: ModelChoice,
    seed: &[CameraVector],
    config: &HyperConfig,
) -> Result<Selection, CalibrationError> {
    let models: &[ModelChoice] = match choice {
        ModelChoice::Auto => &[
            ModelChoice::Fixed,
            ModelChoice::Uncorrelated,
            ModelChoice::Correlated,
        ],
        one => std::slice::from_ref(match one {
            ModelChoice::Fixed => &ModelChoice::Fixed,
            ModelChoice::Uncorrelated => &ModelChoice::Uncorrelated,
            _ => &ModelChoice::Correlated,
        }),
    };
    let mut fits = Vec::new();
    let mut first_error = None;
    for &m in models {
        match fit(data, m, seed, config) {
            Ok(f) => fits.push(f),
            Err(e) => {
                first_error.get_or_insert(e);
            }
        }
    }
    let candidates: Vec<CandidateSummary> = fits.iter().map(ModelFit::summary).collect();
    let best = fits
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.ln_model_evidence.total_cmp(&b.1.ln_model_evidence))
        .map(|(i, _)| i);
    let Some(best) = best else {
        return Err(first_error.unwrap_or(CalibrationError::SingularCurvature));
    };
    let chosen = fits.swap_remove(best);
    let reason = if choice == ModelChoice::Auto {
        let others: Vec<String> = candidates
            .iter()
            .filter(|c| c.model != chosen.model.name())
            .map(|c| {
                format!(
                    "{} by {:.1}",
                    c.model,
                    chosen.ln_model_evidence - c.ln_model_evidence
                )
            })
            .collect();
        format!(
            "{} has the largest evidence (ln Z with the Occam factor of its learned hyperparameters); it beats {}",
            chosen.model.name(),
            others.join(" and ")
        )
    } else {
        format!("{} as asked (--model)", chosen.model.name())
    };
    Ok(Selection {
        chosen,
        candidates,
        reason,
    })
}
