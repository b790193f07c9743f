//! Whether a tracked pose can be trusted: the lock state of one object.
//!
//! Each cycle gathers, per object, [`LockEvidence`]:
//!
//! - **support**: how much of the image evidence every degree of freedom
//!   still has. With `H_v = Σ aᵢaᵢᵀ` over all visible control points (what
//!   the images could tell, measured or not) and `H_m` over the inliers of
//!   the final fit, support is the smallest generalised eigenvalue
//!   `min_v vᵀH_m v / vᵀH_v v` (`= λ_min(H_v^{-½} H_m H_v^{-½})`). A pose
//!   that slid 20 mm along the peg's axis still fits the long edges; only
//!   the short end edges see it, they stop matching, and the support along
//!   the axis falls to nothing although most rows are inliers.
//! - **inlier fraction per camera** (inliers / visible control points) and
//!   how many cameras **agree** (keep at least a set fraction);
//! - **agreement between cameras**: per camera, the median distance of its
//!   edges (those robust collinearity kept) from the projection of the pose
//!   fitted to the other cameras' inliers; one camera far above the others (over a floor and a
//!   ratio) disagrees. Each camera's edges match the pose the others hold only if
//!   they see the same object where the calibration says; a camera fed a
//!   shifted image, a nudged camera or one tracking a distractor stands
//!   out although its rows may still pass the pose stage;
//! - the **innovation test**: the normalised innovation squared of the
//!   iterated pose against the filter's prediction, `zᵀS⁻¹z` (6 DoF, χ²);
//! - the RMS residual of the inliers after the fit;
//! - the **pose's own uncertainty**: the largest translation standard
//!   deviation of `s² H_m⁻¹` (`s` the residual scale). Support is relative
//!   to what the visible points could tell; this is absolute, and catches
//!   what every camera sees poorly (one camera's depth).
//!
//! [`classify`] turns them into [`LockState`]: Locked when all agree,
//! Degraded when one of them is marginal (a camera dropped, a weakly held
//! direction, a large innovation), Lost when the pose is no longer measured
//! or its evidence contradicts it. [`LockTracker`] adds the hysteresis: a
//! single good frame after Lost gives Degraded, two in a row give Locked
//! again, so a recovering pose is never called Locked on one frame's word.

use serde::Serialize;

/// How far a pose can be trusted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub enum LockState {
    /// Measured, every degree of freedom held, cameras agree.
    #[default]
    Locked,
    /// Measured, but some evidence is marginal; usable with care.
    Degraded,
    /// Not measured, or the measurements contradict the pose.
    Lost,
}

/// The per-object, per-frame evidence [`classify`] reads.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct LockEvidence {
    /// The cycle produced a pose from measurements.
    pub measured: bool,
    /// Smallest generalised eigenvalue of the inliers' information against
    /// that of every visible control point, `[0, 1]`.
    pub support: f64,
    /// Per camera: inliers of the final fit over visible control points
    /// (`None`: the camera sees none of the object).
    pub camera_fraction: Vec<Option<f64>>,
    /// Cameras dropped this frame because their inliers collapsed.
    pub dropped_cameras: Vec<usize>,
    /// Per camera: median distance (pixels) of its collinear edges from the
    /// projection of the pose the other cameras' inliers give (`None`: too
    /// few edges to tell, or a single camera).
    pub camera_residual_px: Vec<Option<f64>>,
    /// Normalised innovation squared of the pose against the prediction.
    pub nis: f64,
    /// RMS residual of the inliers after the fit, pixels.
    pub rms_px: f64,
    /// Largest translation standard deviation of the fit, mm.
    pub sigma_mm: f64,
}

/// Thresholds of [`classify`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct LockConfig {
    /// Support below this: Lost (a direction has lost its evidence).
    pub support_lost: f64,
    /// Support below this: Degraded.
    pub support_degraded: f64,
    /// A camera keeping at least this fraction of its visible control
    /// points agrees with the pose.
    pub camera_agrees: f64,
    /// A camera whose [`LockEvidence::camera_residual_px`] exceeds this
    /// (pixels) and [`LockConfig::camera_disagrees_ratio`] times every other
    /// camera's disagrees with the pose: Degraded.
    pub camera_disagrees_px: f64,
    /// See [`LockConfig::camera_disagrees_px`].
    pub camera_disagrees_ratio: f64,
    /// NIS above this: Lost (χ²₆ at 1 - 1e-6 is 39.3).
    pub nis_lost: f64,
    /// NIS above this: Degraded (χ²₆ at 99 % is 16.8).
    pub nis_degraded: f64,
    /// RMS residual above this: Degraded, pixels.
    pub rms_degraded_px: f64,
    /// Translation standard deviation above this: Degraded, mm (three of
    /// them stay under the 5 mm a Locked pose must keep).
    pub sigma_degraded_mm: f64,
    /// Good frames in a row after Lost before Locked again.
    pub relock_frames: u32,
}

impl Default for LockConfig {
    fn default() -> Self {
        Self {
            support_lost: 0.05,
            support_degraded: 0.2,
            camera_agrees: 0.35,
            camera_disagrees_px: 0.35,
            camera_disagrees_ratio: 1.5,
            nis_lost: 39.3,
            nis_degraded: 16.8,
            rms_degraded_px: 1.2,
            sigma_degraded_mm: 1.0,
            relock_frames: 2,
        }
    }
}

/// The state one frame's evidence calls for, with no memory.
pub fn classify(e: &LockEvidence, config: &LockConfig) -> LockState {
    let seen: Vec<f64> = e.camera_fraction.iter().flatten().copied().collect();
    let agreeing = seen.iter().filter(|&&f| f >= config.camera_agrees).count();
    if !e.measured || e.support < config.support_lost || e.nis > config.nis_lost || agreeing == 0 {
        return LockState::Lost;
    }
    let marginal = e.support < config.support_degraded
        || e.nis > config.nis_degraded
        || e.rms_px > config.rms_degraded_px
        || e.sigma_mm.is_nan()
        || e.sigma_mm > config.sigma_degraded_mm
        || agreeing < seen.len()
        || !e.dropped_cameras.is_empty()
        || cameras_disagree(
            &e.camera_residual_px,
            config.camera_disagrees_px,
            config.camera_disagrees_ratio,
        );
    if marginal {
        LockState::Degraded
    } else {
        LockState::Locked
    }
}

/// Some camera's edges lie further than `floor_px` from the pose the others give and
/// further than `ratio` times every other camera's (of which there is at
/// least one): the pixel noise of every camera is alike, so one camera far
/// above the others sees the object elsewhere.
pub fn cameras_disagree(residuals: &[Option<f64>], floor_px: f64, ratio: f64) -> bool {
    let known: Vec<f64> = residuals.iter().flatten().copied().collect();
    known.iter().enumerate().any(|(c, &r)| {
        let others = known
            .iter()
            .enumerate()
            .filter(|&(k, _)| k != c)
            .map(|(_, &o)| o)
            .fold(f64::NEG_INFINITY, f64::max);
        others.is_finite() && r > floor_px && r > ratio * others
    })
}

/// An object's lock state over frames: [`classify`] with hysteresis on the
/// way back from Lost.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct LockTracker {
    /// The state after the latest frame.
    pub state: LockState,
    /// Good (Locked-quality) frames in a row.
    pub good_run: u32,
    /// The latest frame's evidence.
    pub evidence: LockEvidence,
    /// The latest frame re-acquired the pose by a hypothesis search.
    pub reacquired: bool,
}

impl LockTracker {
    /// Take one frame's evidence; the new state.
    pub fn observe(&mut self, evidence: LockEvidence, config: &LockConfig) -> LockState {
        let now = classify(&evidence, config);
        self.reacquired = false;
        self.good_run = if now == LockState::Locked {
            self.good_run.saturating_add(1)
        } else {
            0
        };
        self.state = match (self.state, now) {
            (LockState::Locked, s) => s,
            (_, LockState::Locked) if self.good_run < config.relock_frames.max(1) => {
                LockState::Degraded
            }
            (_, s) => s,
        };
        self.evidence = evidence;
        self.state
    }

    /// Record a frame in which the pose was lost and re-acquired: reported
    /// Lost, so the usual run of good frames is needed to lock again.
    pub fn lose(&mut self, evidence: LockEvidence) -> LockState {
        self.state = LockState::Lost;
        self.good_run = 0;
        self.evidence = evidence;
        self.reacquired = true;
        self.state
    }

    /// Forget the history (pose re-initialised).
    pub fn reset(&mut self) {
        *self = LockTracker::default();
    }
}

/// The largest translation standard deviation (m) of a fit with unit
/// information `info` (`Σ aaᵀ`) and residual scale `scale` (px): the
/// square root of the largest eigenvalue of the translation block of
/// `scale² info⁻¹`. Infinite when `info` is singular.
pub fn translation_sigma(info: &nalgebra::Matrix6<f64>, scale: f64) -> f64 {
    let Some(cov) = info.try_inverse() else {
        return f64::INFINITY;
    };
    let tt = cov.fixed_view::<3, 3>(0, 0).into_owned() * scale * scale;
    let tt = (tt + tt.transpose()) * 0.5;
    let max = tt.symmetric_eigenvalues().max();
    if max.is_finite() && max >= 0.0 {
        max.sqrt()
    } else {
        f64::INFINITY
    }
}

/// The support of [`LockEvidence::support`]: the smallest generalised
/// eigenvalue of `measured` against `visible` (both 6 × 6 information
/// matrices, `Σ aaᵀ`). 0 when `visible` itself does not hold every
/// direction.
pub fn support(measured: &nalgebra::Matrix6<f64>, visible: &nalgebra::Matrix6<f64>) -> f64 {
    let Some(ch) = visible.cholesky() else {
        return 0.0;
    };
    // L⁻¹ H_m L⁻ᵀ has the generalised eigenvalues of (H_m, H_v).
    let l = ch.l();
    let Some(l_inv) = l.try_inverse() else {
        return 0.0;
    };
    let m = l_inv * measured * l_inv.transpose();
    let m = (m + m.transpose()) * 0.5;
    m.symmetric_eigenvalues().min().clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix6, Vector6};

    fn evidence() -> LockEvidence {
        LockEvidence {
            measured: true,
            support: 0.8,
            camera_fraction: vec![Some(0.9), Some(0.8), None],
            dropped_cameras: vec![],
            camera_residual_px: vec![Some(0.3), Some(0.25), None],
            nis: 3.0,
            rms_px: 0.4,
            sigma_mm: 0.2,
        }
    }

    #[test]
    fn good_evidence_is_locked_and_each_fault_degrades_or_loses() {
        let c = LockConfig::default();
        assert_eq!(classify(&evidence(), &c), LockState::Locked);
        let with = |f: &dyn Fn(&mut LockEvidence)| {
            let mut e = evidence();
            f(&mut e);
            classify(&e, &c)
        };
        assert_eq!(with(&|e| e.measured = false), LockState::Lost);
        assert_eq!(with(&|e| e.support = 0.01), LockState::Lost);
        assert_eq!(with(&|e| e.support = 0.1), LockState::Degraded);
        assert_eq!(with(&|e| e.nis = 100.0), LockState::Lost);
        assert_eq!(with(&|e| e.nis = 20.0), LockState::Degraded);
        assert_eq!(with(&|e| e.rms_px = 2.0), LockState::Degraded);
        assert_eq!(with(&|e| e.sigma_mm = 3.0), LockState::Degraded);
        assert_eq!(with(&|e| e.sigma_mm = f64::NAN), LockState::Degraded);
        assert_eq!(with(&|e| e.dropped_cameras = vec![1]), LockState::Degraded);
        assert_eq!(
            with(&|e| e.camera_residual_px[1] = Some(1.2)),
            LockState::Degraded
        );
        // Above the floor but like the others: agreement.
        assert_eq!(
            with(&|e| e.camera_residual_px[1] = Some(0.4)),
            LockState::Locked
        );
        // One camera alone cannot disagree.
        assert_eq!(
            with(&|e| e.camera_residual_px = vec![Some(2.0), None, None]),
            LockState::Locked
        );
        // Every camera equally far off is not a disagreement (the RMS and
        // the innovation judge that).
        assert_eq!(
            with(&|e| e.camera_residual_px = vec![Some(1.5), Some(1.6), None]),
            LockState::Locked
        );
        assert_eq!(
            with(&|e| e.camera_fraction[1] = Some(0.1)),
            LockState::Degraded
        );
        assert_eq!(
            with(&|e| e.camera_fraction = vec![Some(0.1), Some(0.2), None]),
            LockState::Lost
        );
    }

    #[test]
    fn relock_after_lost_takes_two_good_frames() {
        let c = LockConfig::default();
        let mut t = LockTracker::default();
        assert_eq!(t.observe(evidence(), &c), LockState::Locked);
        let lost = LockEvidence {
            measured: false,
            ..evidence()
        };
        assert_eq!(t.observe(lost, &c), LockState::Lost);
        assert_eq!(t.observe(evidence(), &c), LockState::Degraded);
        assert_eq!(t.observe(evidence(), &c), LockState::Locked);
    }

    #[test]
    fn support_is_the_weakest_direction_kept() {
        let rows: Vec<Vector6<f64>> = (0..12)
            .map(|k| {
                let mut v = Vector6::zeros();
                v[k % 6] = 1.0 + k as f64 * 0.1;
                v[(k + 1) % 6] = 0.3;
                v
            })
            .collect();
        let info = |keep: &dyn Fn(usize) -> bool| {
            rows.iter()
                .enumerate()
                .filter(|(k, _)| keep(*k))
                .fold(Matrix6::zeros(), |m, (_, a)| m + a * a.transpose())
        };
        let all = info(&|_| true);
        assert!((support(&all, &all) - 1.0).abs() < 1e-9);
        // Half the rows: support about a half, never above one.
        let half = support(&info(&|k| k < 6), &all);
        assert!(half > 0.1 && half < 0.9, "{half}");
        // The rows that carry direction 2 gone: that direction unsupported.
        let blind = support(&info(&|k| k % 6 != 2 && (k + 1) % 6 != 2), &all);
        assert!(blind < 1e-9, "{blind}");
        assert_eq!(support(&all, &Matrix6::zeros()), 0.0);
        // Four times the information halves the standard deviation.
        let s1 = translation_sigma(&all, 1.0);
        let s4 = translation_sigma(&(all * 4.0), 1.0);
        assert!((s1 / s4 - 2.0).abs() < 1e-9 && s1.is_finite());
        assert!(translation_sigma(&Matrix6::zeros(), 1.0).is_infinite());
    }
}
