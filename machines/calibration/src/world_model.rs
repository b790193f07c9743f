//! World-point measurement models (section 4.3.2).
//!
//! The robot reports each calibration point `X_i` through its forward
//! kinematics. Its error is modelled in one of three ways:
//!
//! - [`WorldPointModel::Fixed`]: zero noise, the points are taken as exact and
//!   not adjusted (a test-field calibration);
//! - [`WorldPointModel::Uncorrelated`]: independent Gaussian errors with the
//!   per-point covariance `S_ii = dF S_Theta dF^T` (zero coherence length);
//! - [`WorldPointModel::Correlated`]: the same diagonal blocks plus
//!   cross-covariances that fall off with distance `l = |X_i - X_j|` as
//!   `R(l) = exp(-l / lambda)`.
//!
//! The thesis scales the correlation by `k = 1/(2 lambda)`, which equals 1 only
//! at `lambda = 0.5 m` and for shorter coherence lengths makes the
//! cross-covariance exceed the variances (not positive definite). We use
//! `R(l) = exp(-l/lambda)` and cross blocks `S_ij = R(l_ij) A_i A_j` with
//! `A_i = S_ii^(1/2)` the symmetric square root. This agrees with the thesis's
//! element-wise `R(l) sqrt(S_ii[a,b] S_jj[a,b])` when the blocks are
//! proportional, and is positive definite for every `lambda > 0`: the whole
//! matrix is `A (C (x) I3) A^T` with `A = blockdiag(A_i)` and `C_ij = R(l_ij)`
//! the exponential (Laplacian) kernel matrix, which is positive definite for
//! distinct points in any dimension.

use crate::dense::BlockedCholesky;
use crate::error::CalibrationError;
use nalgebra::{DMatrix, DVector, Matrix3, SymmetricEigen, Vector3};
use serde::{Deserialize, Serialize};

/// The thesis's coherence length, metres.
pub const THESIS_COHERENCE_LENGTH: f64 = 0.5;

/// How the robot's world-point measurements are believed to err.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "model")]
pub enum WorldPointModel {
    Fixed,
    Uncorrelated,
    Correlated { coherence_length: f64 },
}

impl WorldPointModel {
    /// The correlated model with the thesis's 0.5 m coherence length.
    pub fn correlated() -> Self {
        WorldPointModel::Correlated {
            coherence_length: THESIS_COHERENCE_LENGTH,
        }
    }

    /// A short name for tables: `fixed`, `uncorrelated`, `correlated`.
    pub fn name(&self) -> &'static str {
        match self {
            WorldPointModel::Fixed => "fixed",
            WorldPointModel::Uncorrelated => "uncorrelated",
            WorldPointModel::Correlated { .. } => "correlated",
        }
    }

    /// Whether the bundle adjustment moves the world points.
    pub fn adjusts_points(&self) -> bool {
        !matches!(self, WorldPointModel::Fixed)
    }
}

/// The correlation between errors of points `l` apart.
pub fn correlation(l: f64, coherence_length: f64) -> f64 {
    (-l.abs() / coherence_length).exp()
}

/// Symmetric square root of a positive semi-definite 3x3 matrix.
pub fn sqrt_psd(m: &Matrix3<f64>) -> Matrix3<f64> {
    let eig = SymmetricEigen::new(0.5 * (m + m.transpose()));
    let d = Matrix3::from_diagonal(&eig.eigenvalues.map(|v| v.max(0.0).sqrt()));
    eig.eigenvectors * d * eig.eigenvectors.transpose()
}

/// The `3I x 3I` world-point covariance, or `None` for the fixed model.
/// `blocks[i]` is the covariance of point `i` alone.
pub fn world_covariance(
    points: &[Vector3<f64>],
    blocks: &[Matrix3<f64>],
    model: WorldPointModel,
) -> Option<DMatrix<f64>> {
    let n = points.len();
    let mut cov = DMatrix::zeros(3 * n, 3 * n);
    match model {
        WorldPointModel::Fixed => return None,
        WorldPointModel::Uncorrelated => {
            for (i, b) in blocks.iter().enumerate().take(n) {
                cov.fixed_view_mut::<3, 3>(3 * i, 3 * i).copy_from(b);
            }
        }
        WorldPointModel::Correlated { coherence_length } => {
            let roots: Vec<Matrix3<f64>> = blocks.iter().map(sqrt_psd).collect();
            for i in 0..n.min(blocks.len()) {
                cov.fixed_view_mut::<3, 3>(3 * i, 3 * i)
                    .copy_from(&blocks[i]);
                for j in 0..i {
                    let r = correlation((points[i] - points[j]).norm(), coherence_length);
                    let c = roots[i] * roots[j] * r;
                    cov.fixed_view_mut::<3, 3>(3 * i, 3 * j).copy_from(&c);
                    cov.fixed_view_mut::<3, 3>(3 * j, 3 * i)
                        .copy_from(&c.transpose());
                }
            }
        }
    }
    Some(cov)
}

/// The inverse (information matrix) of a covariance, by Cholesky; an error
/// when the covariance is not positive definite.
pub fn information(cov: &DMatrix<f64>) -> Result<DMatrix<f64>, CalibrationError> {
    information_and_ln_det(cov).map(|(info, _)| info)
}

/// The information matrix and `ln det` of the covariance.
pub fn information_and_ln_det(cov: &DMatrix<f64>) -> Result<(DMatrix<f64>, f64), CalibrationError> {
    let not_pd = CalibrationError::CovarianceNotPositiveDefinite("world-point covariance");
    let chol = BlockedCholesky::new(cov.clone()).ok_or(not_pd.clone())?;
    let info = chol.inverse().ok_or(not_pd)?;
    Ok((info, chol.ln_det()))
}

/// The world prior's information `S_X^-1`, in the form its model allows:
/// 3x3 blocks for the uncorrelated model (no point couples another, so
/// nothing larger is ever formed), one dense matrix for the correlated one.
#[derive(Clone, Debug, PartialEq)]
pub enum Information {
    Blocks(Vec<Matrix3<f64>>),
    Dense(DMatrix<f64>),
}

impl Information {
    /// `S_X^-1 d` for the stacked point vector `d`.
    pub fn apply(&self, d: &DVector<f64>) -> DVector<f64> {
        match self {
            Information::Dense(m) => m * d,
            Information::Blocks(b) => {
                let mut out = DVector::zeros(d.len());
                for (i, m) in b.iter().enumerate() {
                    out.fixed_rows_mut::<3>(3 * i)
                        .copy_from(&(m * d.fixed_rows::<3>(3 * i)));
                }
                out
            }
        }
    }

    /// Add `S_X^-1` to the square block of `h` that starts at `base`.
    pub fn add_to(&self, h: &mut DMatrix<f64>, base: usize) {
        match self {
            Information::Dense(m) => {
                let n = m.nrows();
                let mut v = h.view_mut((base, base), (n, n));
                v += m;
            }
            Information::Blocks(b) => {
                for (i, m) in b.iter().enumerate() {
                    let mut v = h.fixed_view_mut::<3, 3>(base + 3 * i, base + 3 * i);
                    v += m;
                }
            }
        }
    }

    /// The whole matrix (for checks).
    pub fn to_dense(&self) -> DMatrix<f64> {
        match self {
            Information::Dense(m) => m.clone(),
            Information::Blocks(b) => {
                let mut m = DMatrix::zeros(3 * b.len(), 3 * b.len());
                self.add_to(&mut m, 0);
                m
            }
        }
    }

    /// The information of the covariance scaled by `s2`.
    pub fn scaled(&self, s2: f64) -> Information {
        match self {
            Information::Dense(m) => Information::Dense(m / s2),
            Information::Blocks(b) => Information::Blocks(b.iter().map(|m| m / s2).collect()),
        }
    }
}

/// A world prior ready for the bundle: its information and `ln det S_X`.
/// Built once per covariance shape (model and coherence length); a prior
/// scale only rescales it ([`Self::scaled`]), which is what lets the
/// hyperparameter search reuse one factorisation for every scale.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldPrior {
    pub information: Information,
    pub ln_det: f64,
}

impl WorldPrior {
    /// The prior of `model` over `points` with per-point covariances
    /// `blocks`, or `None` for the fixed model.
    pub fn new(
        points: &[Vector3<f64>],
        blocks: &[Matrix3<f64>],
        model: WorldPointModel,
    ) -> Result<Option<WorldPrior>, CalibrationError> {
        let not_pd = CalibrationError::CovarianceNotPositiveDefinite("world-point covariance");
        match model {
            WorldPointModel::Fixed => Ok(None),
            WorldPointModel::Uncorrelated => {
                let mut ln_det = 0.0;
                let mut info = Vec::with_capacity(blocks.len());
                for b in blocks.iter().take(points.len()) {
                    let chol = b.cholesky().ok_or(not_pd.clone())?;
                    ln_det += crate::dense::ln_det_of(&chol);
                    info.push(chol.inverse());
                }
                Ok(Some(WorldPrior {
                    information: Information::Blocks(info),
                    ln_det,
                }))
            }
            WorldPointModel::Correlated { .. } => {
                let cov = world_covariance(points, blocks, model).ok_or(not_pd)?;
                let (info, ln_det) = information_and_ln_det(&cov)?;
                Ok(Some(WorldPrior {
                    information: Information::Dense(info),
                    ln_det,
                }))
            }
        }
    }

    /// The prior of the covariance `s2 S_X`.
    pub fn scaled(&self, s2: f64) -> WorldPrior {
        let n = match &self.information {
            Information::Dense(m) => m.nrows(),
            Information::Blocks(b) => 3 * b.len(),
        };
        WorldPrior {
            information: self.information.scaled(s2),
            ln_det: self.ln_det + n as f64 * s2.ln(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn scene(n: usize, seed: u64) -> (Vec<Vector3<f64>>, Vec<Matrix3<f64>>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut pts = Vec::new();
        let mut blocks = Vec::new();
        for _ in 0..n {
            pts.push(Vector3::new(
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.5..0.5),
                rng.random_range(0.0..0.8),
            ));
            // A random anisotropic, non-proportional block of ~0.3 mm.
            let a = Matrix3::from_fn(|_, _| rng.random_range(-3e-4..3e-4));
            blocks.push(a * a.transpose() + Matrix3::identity() * 1e-9);
        }
        // Proximate points, as in the thesis's 10 cm cube.
        for k in 0..8 {
            let p = Vector3::new(
                0.05 * (k & 1) as f64,
                0.05 * ((k >> 1) & 1) as f64,
                0.05 * (k >> 2) as f64,
            );
            pts.push(p);
            blocks.push(blocks[k]);
        }
        (pts, blocks)
    }

    fn min_eigenvalue(m: &DMatrix<f64>) -> f64 {
        SymmetricEigen::new(m.clone()).eigenvalues.min()
    }

    #[test]
    fn correlated_covariance_is_positive_definite_for_several_lambdas() {
        let (pts, blocks) = scene(40, 1);
        for lambda in [0.01, 0.1, 0.25, 0.5, 1.0, 2.0, 10.0] {
            let cov = world_covariance(
                &pts,
                &blocks,
                WorldPointModel::Correlated {
                    coherence_length: lambda,
                },
            )
            .unwrap();
            assert!((&cov - cov.transpose()).norm() < 1e-18);
            assert!(min_eigenvalue(&cov) > 0.0, "lambda {lambda}");
            assert!(information(&cov).is_ok(), "lambda {lambda}");
        }
    }

    #[test]
    fn thesis_scaling_k_over_two_lambda_is_not_positive_definite_at_short_lambda() {
        // Documents why we use exp(-l/lambda): with k = 1/(2 lambda) = 5 at
        // lambda = 0.1 m, nearby points' cross-covariances exceed the variances.
        let (pts, blocks) = scene(20, 2);
        let lambda = 0.1;
        let mut cov = world_covariance(
            &pts,
            &blocks,
            WorldPointModel::Correlated {
                coherence_length: lambda,
            },
        )
        .unwrap();
        let n = pts.len();
        let k = 1.0 / (2.0 * lambda);
        for i in 0..n {
            for j in 0..n {
                if i != j {
                    let mut b = cov.view_mut((3 * i, 3 * j), (3, 3));
                    b *= k;
                }
            }
        }
        assert!(min_eigenvalue(&cov) < 0.0);
    }

    #[test]
    fn diagonal_blocks_are_the_per_point_covariances() {
        let (pts, blocks) = scene(5, 3);
        for model in [WorldPointModel::Uncorrelated, WorldPointModel::correlated()] {
            let cov = world_covariance(&pts, &blocks, model).unwrap();
            for (i, b) in blocks.iter().enumerate() {
                let d: Matrix3<f64> = cov.fixed_view::<3, 3>(3 * i, 3 * i).into_owned();
                assert!((d - b).norm() < 1e-15);
            }
        }
        assert!(world_covariance(&pts, &blocks, WorldPointModel::Fixed).is_none());
        let unc = world_covariance(&pts, &blocks, WorldPointModel::Uncorrelated).unwrap();
        assert_eq!(unc[(0, 3)], 0.0);
    }

    #[test]
    fn the_prior_in_blocks_equals_the_dense_inverse_and_rescales() {
        let (pts, blocks) = scene(12, 4);
        for model in [WorldPointModel::Uncorrelated, WorldPointModel::correlated()] {
            let prior = WorldPrior::new(&pts, &blocks, model).unwrap().unwrap();
            let cov = world_covariance(&pts, &blocks, model).unwrap();
            let (info, ln_det) = information_and_ln_det(&cov).unwrap();
            let dense = prior.information.to_dense();
            assert!((&dense - &info).amax() <= 1e-6 * info.amax(), "{model:?}");
            assert!((prior.ln_det - ln_det).abs() <= 1e-9 * ln_det.abs());
            // Rescaling equals building the prior of the scaled blocks.
            let s2 = 7.5;
            let scaled: Vec<Matrix3<f64>> = blocks.iter().map(|b| b * s2).collect();
            let direct = WorldPrior::new(&pts, &scaled, model).unwrap().unwrap();
            let r = prior.scaled(s2);
            let (a, b) = (r.information.to_dense(), direct.information.to_dense());
            assert!((&a - &b).amax() <= 1e-6 * b.amax(), "{model:?}");
            assert!((r.ln_det - direct.ln_det).abs() <= 1e-9 * direct.ln_det.abs());
            let d = DVector::from_fn(3 * pts.len(), |i, _| (i as f64 * 0.37).sin() * 1e-4);
            let (ra, rb) = (prior.information.apply(&d), &info * &d);
            assert!((&ra - &rb).amax() <= 1e-6 * rb.amax(), "{model:?}");
        }
        assert!(
            WorldPrior::new(&pts, &blocks, WorldPointModel::Fixed)
                .unwrap()
                .is_none()
        );
        let mut bad = blocks.clone();
        bad[3] = -bad[3];
        assert!(WorldPrior::new(&pts, &bad, WorldPointModel::Uncorrelated).is_err());
    }

    #[test]
    fn coincident_points_are_fully_correlated() {
        let b = Matrix3::from_diagonal(&Vector3::new(1e-7, 2e-7, 3e-7));
        let pts = vec![Vector3::zeros(), Vector3::zeros()];
        let cov = world_covariance(&pts, &[b, b], WorldPointModel::correlated()).unwrap();
        let cross: Matrix3<f64> = cov.fixed_view::<3, 3>(3, 0).into_owned();
        assert!((cross - b).norm() < 1e-15);
    }
}
