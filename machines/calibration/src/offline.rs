//! Offline calibration from recorded correspondences, as `rig calibrate
//! --observations` runs it: linear seed, robust gate ([`crate::robust`]),
//! hyperparameters and model learned from the kept data
//! ([`crate::hyper`]), and a last gate with the chosen model (a point the
//! loose fit tolerated may not fit the learned one). When that gate changes
//! the kept set, the hyperparameters and the model are learned again on
//! the new set and it gates again ([`MAX_RELEARN`] times at most; then the
//! last set is refitted with the hyperparameters it has): hyperparameters
//! learned with an outlier still in are inflated by it.

use crate::bundle::BundleInput;
use crate::error::CalibrationError;
use crate::hyper::{self, HyperConfig, ModelChoice, Selection};
use crate::linear::LinearCalibration;
use crate::pipeline::{Calibration, CalibrationData, linear_seed};
use crate::robust::{self, GateConfig, GateReport};
use crate::tip::gate::chi_square_2dof;
use crate::world_model::WorldPrior;
use nalgebra::Matrix3;

/// What to do.
#[derive(Clone, Debug, PartialEq)]
pub struct OfflineConfig {
    pub choice: ModelChoice,
    pub hyper: HyperConfig,
    /// `None`: no outlier rejection.
    pub gate: Option<GateConfig>,
}

impl Default for OfflineConfig {
    /// Auto model, everything learned, outliers gated.
    fn default() -> Self {
        OfflineConfig {
            choice: ModelChoice::Auto,
            hyper: HyperConfig::default(),
            gate: Some(GateConfig::default()),
        }
    }
}

/// Everything the offline calibration found.
#[derive(Clone, Debug)]
pub struct OfflineResult {
    pub calibration: Calibration,
    pub selection: Selection,
    pub gate: GateReport,
    /// The observations kept.
    pub kept: CalibrationData,
}

/// How many times the hyperparameters are learned again when the last
/// gate changes the kept set.
pub const MAX_RELEARN: usize = 2;

/// The world blocks the chosen model used (the prior times `s^2`).
fn scaled_blocks(data: &CalibrationData, selection: &Selection) -> Vec<Matrix3<f64>> {
    let s = selection.chosen.scale.map_or(0.0, |e| e.value);
    data.world_blocks.iter().map(|b| b * (s * s)).collect()
}

/// Calibrate `data` as the module docs say.
pub fn calibrate_offline(
    data: &CalibrationData,
    config: &OfflineConfig,
) -> Result<OfflineResult, CalibrationError> {
    let linear: Vec<LinearCalibration> = linear_seed(data)?;
    let seed: Vec<_> = linear.iter().map(|l| l.params).collect();
    let (mut keep, mut gate) = match &config.gate {
        Some(g) => robust::iterated_gate(data, &seed, g, &config.hyper.lm)?,
        None => (
            vec![true; data.observations.len()],
            GateReport {
                tested: data.observations.len(),
                settled: true,
                ..GateReport::default()
            },
        ),
    };
    let mut kept = robust::kept(data, &keep);
    let mut selection = hyper::select(&kept, config.choice, &seed, &config.hyper)?;
    if let Some(g) = &config.gate {
        // Gate with the chosen model; when that changes the kept set, learn
        // the hyperparameters again on the new set (ones learned with an
        // outlier still in are inflated by it) and gate again, until the
        // set settles or MAX_RELEARN rounds have run.
        let mut relearned = 0;
        loop {
            let blocks = scaled_blocks(data, &selection);
            let fit = &selection.chosen.bundle;
            let inn = robust::innovations(fit, data, &blocks, chi_square_2dof(g.probability))?;
            let mut last: Vec<bool> = inn.iter().map(|(_, inside)| *inside).collect();
            // A point whose bad view two good ones cannot outvote: its
            // neighbours under the learned prior say which view to drop.
            if let Some(prior) = WorldPrior::new(&data.world, &blocks, fit.model)? {
                let priors = robust::conditional_priors(fit, &data.world, &prior);
                robust::swap_views(fit, data, &priors, &mut last);
            }
            gate.rejected = inn
                .into_iter()
                .zip(&last)
                .filter(|(_, k)| !**k)
                .map(|((r, _), _)| r)
                .collect();
            if last == keep {
                break;
            }
            gate.rounds += 1;
            keep = last;
            kept = robust::kept(data, &keep);
            if relearned < MAX_RELEARN {
                relearned += 1;
                let warm = selection.chosen.bundle.cameras.clone();
                selection = hyper::select(&kept, config.choice, &warm, &config.hyper)?;
                continue;
            }
            // Out of rounds: the last set, refitted with the hyperparameters
            // learned before it.
            let chosen = &selection.chosen;
            selection.chosen.bundle = crate::bundle::bundle_adjust(
                &BundleInput {
                    cameras: chosen.bundle.cameras.clone(),
                    world: kept.world.clone(),
                    world_blocks: blocks,
                    observations: kept.observations.clone(),
                    image_sigma: kept.image_sigma,
                    model: chosen.model,
                },
                &config.hyper.lm,
            )?;
            break;
        }
    }
    Ok(OfflineResult {
        calibration: Calibration {
            linear,
            bundle: selection.chosen.bundle.clone(),
        },
        selection,
        gate,
        kept,
    })
}
