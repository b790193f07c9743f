//! Bundle adjustment with the robot's measurements as priors (sections 4.2
//! to 4.4.3).
//!
//! Parameters: the ten camera parameters of every camera followed (unless the
//! world-point model is [`WorldPointModel::Fixed`]) by the estimated world
//! points `X^`. Measurements: the image points `x` (independent, variance
//! `sigma^2` per axis, section 4.3.1) and the robot's world points `X` (the
//! covariance of [`crate::world_model`]). The cost is the squared Mahalanobis
//! distance of equation (4.1),
//!
//! `e^T S^-1 e = sum |x - x^|^2 / sigma^2 + (X - X^)^T S_X^-1 (X - X^)`,
//!
//! minimised by [`crate::lm`]. The Jacobian's world rows are `[0 | I]`, so
//! the world prior adds `S_X^-1` to the point block of the normal equations
//! and nothing else; the image rows touch one camera and one point each. We
//! accumulate those blocks directly rather than forming `J`.
//!
//! # Solving the normal equations
//!
//! Ordered cameras then points, the damped normal equations are
//! `[[A, B], [B^T, C]] [dc; dp] = [gc; gp]`. `A` is block diagonal (one
//! 10x10 block per camera: no image row touches two cameras). `C` is block
//! diagonal (3x3 per point) for the uncorrelated model, but dense for the
//! correlated one, whose prior `S_X^-1` couples every pair of points. So
//! ([`LinearSolver::Structured`]):
//!
//! - fixed model: only `A`, one 10x10 solve per camera;
//! - uncorrelated: the points are eliminated, the reduced camera system
//!   `A - B C^-1 B^T` (30x30 for three cameras) is solved, and each point's
//!   step follows from its own 3x3 block;
//! - correlated: the *cameras* are eliminated (their blocks are the cheap
//!   ones), leaving the point system `C - B^T A^-1 B`, dense, factored by
//!   the blocked Cholesky of [`crate::dense`].
//!
//! The correlated model's point system changes little from one LM step to
//! the next, so a step first tries conjugate gradients preconditioned by
//! the last factorisation (a few matrix-vector products, no new `O(n^3)`
//! factorisation) and factors afresh only when they do not converge
//! within [`PCG_ITERATIONS`]; the final covariance and `ln det H` always
//! come from a fresh factorisation at the solution.
//!
//! [`LinearSolver::Dense`] factors the whole matrix instead; it is the
//! reference the structured solver is tested and benchmarked against.
//! The same reduction at the solution gives the cameras' covariance and
//! `ln det H` for the evidence ([`BundleResult::ln_evidence`]) without
//! inverting the whole matrix; [`BundleResult::covariance`] does that on
//! demand.
//!
//! # Evidence
//!
//! With flat priors on the cameras and the true points, the marginal
//! likelihood of the images and the robot's points under the
//! Gauss-Newton (Laplace) approximation at the optimum is, up to a constant
//! that is the same for every world-point model and prior scale,
//!
//! `ln Z = -chi2/2 - ln det S_X / 2 - ln det H / 2`,
//!
//! `chi2` the cost (4.1) at the solution and `H = J^T S^-1 J`. For the fixed
//! model (`S_X -> 0`) the two determinants together tend to `ln det A`, the
//! camera block alone, which is what the fixed model's `H` is; so the
//! three models' evidences are comparable. [`crate::hyper`] maximises it.
//!
//! The LM runs on unnormalised parameters (metres, pixels): Marquardt's
//! diagonal damping is unit-independent, and the covariance then needs no
//! de-normalisation (the thesis does the same for its final covariances,
//! section 4.4.4). The parameter covariance is `(J^T S^-1 J)^-1` at the
//! solution.
//!
//! # What the covariance is
//!
//! [`BundleResult::camera_covariances`] are the camera blocks of `H^-1`,
//! `H = J^T S^-1 J` at the solution: the Laplace (Gauss-Newton) posterior
//! covariance of the cameras with flat priors on them and the true world
//! points integrated out under the world prior `S_X` (section 4.4.4's
//! covariance, with the points adjusted). The images alone fix the points
//! only up to a similarity (and, with three cameras of ten parameters,
//! a few projective modes that move the intrinsics); along those modes the
//! cameras' error is the arm's error, and its size comes from `S_X` alone.
//! So the covariance is the estimator's own, and 2-sigma intervals hold the
//! truth about 95% of the time, when `S_X` is the arm's real error
//! distribution and the image noise is `sigma`: `tests/bundle.rs` checks
//! this with the arm's error drawn from the correlated prior. It leaves
//! out (a) the uncertainty of learned hyperparameters (small:
//! [`crate::hyper`]) and (b) any misfit between the prior's shape and how a real arm
//! errs, which is what the simulation study ([`crate::study`]) measures.
//! For the fixed model it is `A^-1`, the images alone, which ignores the
//! robot's error altogether and is over-confident whenever the arm errs.

use crate::dense::BlockedCholesky;
use crate::error::{self, CalibrationError};
use crate::lm::{self, LeastSquaresProblem, LmConfig, LmReport, NormalEquations};
use crate::pinhole::{self, CameraVector};
use crate::world_model::{WorldPointModel, WorldPrior};
use nalgebra::{DMatrix, DVector, Matrix3, SMatrix, Vector2, Vector3};
use serde::{Deserialize, Serialize};
use std::cell::RefCell;

/// Conjugate-gradient iterations tried on a stale factorisation before
/// the point system is factored afresh.
pub const PCG_ITERATIONS: usize = 12;
/// The preconditioned residual, relative to the step, at which a
/// conjugate-gradient step counts as solved.
pub const PCG_TOLERANCE: f64 = 1e-11;

/// The thesis's image noise, pixels (section 4.5.1: sigma ~ 0.1 px).
pub const THESIS_IMAGE_SIGMA: f64 = 0.1;

/// Camera `camera` saw world point `point` at `pixel`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Observation {
    pub camera: usize,
    pub point: usize,
    pub pixel: [f64; 2],
}

/// Everything the bundle adjustment needs.
#[derive(Clone, Debug)]
pub struct BundleInput {
    /// Initial cameras (from [`crate::linear`]).
    pub cameras: Vec<CameraVector>,
    /// The robot's measured world points `X`.
    pub world: Vec<Vector3<f64>>,
    /// Per-point covariance of `X` (ignored by the fixed model).
    pub world_blocks: Vec<Matrix3<f64>>,
    pub observations: Vec<Observation>,
    /// Image noise standard deviation, pixels.
    pub image_sigma: f64,
    pub model: WorldPointModel,
}

/// How the bundle solves its normal equations (module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum LinearSolver {
    /// Eliminate the cheap blocks first (the default).
    #[default]
    Structured,
    /// One dense Cholesky of the whole matrix (the reference).
    Dense,
}

/// The adjusted calibration.
#[derive(Clone, Debug)]
pub struct BundleResult {
    pub cameras: Vec<CameraVector>,
    /// Adjusted world points (the measurements themselves for the fixed model).
    pub points: Vec<Vector3<f64>>,
    /// The per-camera 10x10 blocks of the parameter covariance.
    pub camera_covariances: Vec<SMatrix<f64, 10, 10>>,
    /// `J^T S^-1 J` at the solution (cameras, then points when they were
    /// adjusted); [`Self::covariance`] inverts it.
    pub curvature: DMatrix<f64>,
    pub report: LmReport,
    /// RMS image residual at the solution, pixels.
    pub rms_reprojection: f64,
    /// The Laplace evidence `ln Z` of the module docs (up to a constant
    /// shared by every model of the same data).
    pub ln_evidence: f64,
    pub model: WorldPointModel,
}

impl BundleResult {
    /// Standard deviation of parameter `k` of camera `j`.
    pub fn camera_sigma(&self, j: usize, k: usize) -> f64 {
        self.camera_covariances[j][(k, k)].max(0.0).sqrt()
    }

    /// Covariance of the whole parameter vector (cameras, then points when
    /// they were adjusted), or `None` if the curvature is singular.
    pub fn covariance(&self) -> Option<DMatrix<f64>> {
        BlockedCholesky::new(self.curvature.clone())?.inverse()
    }
}

/// The structured solve's products: the step, and at `lambda = 0` the
/// camera covariance and `ln det H`.
struct Reduced {
    step: DVector<f64>,
    ln_det: f64,
    /// The cameras' joint covariance (10 per camera), when asked for.
    camera_covariance: Option<DMatrix<f64>>,
}

/// The bundle adjustment as a [`LeastSquaresProblem`].
#[derive(Clone, Debug)]
pub struct BundleProblem {
    cameras: usize,
    points: usize,
    observations: Vec<Observation>,
    weight: f64,
    world: DVector<f64>,
    /// `S_X^-1` and `ln det S_X`, `None` for the fixed model.
    prior: Option<WorldPrior>,
    /// Whether `S_X^-1` couples points (the correlated model).
    dense_prior: bool,
    solver: LinearSolver,
    /// The last factored point system of the correlated model, the
    /// preconditioner of the next steps (module docs).
    preconditioner: RefCell<Option<BlockedCholesky>>,
}

impl BundleProblem {
    /// Check the input and precompute the world-point information matrix.
    pub fn new(input: &BundleInput) -> Result<Self, CalibrationError> {
        Self::checked(input, None)
    }

    /// [`Self::new`] with the world prior already built (by
    /// [`WorldPrior::new`] from `input.world`, `input.model` and blocks
    /// that `input.world_blocks` then need not repeat): the hyperparameter
    /// search builds one per coherence length and rescales it.
    pub fn with_prior(input: &BundleInput, prior: WorldPrior) -> Result<Self, CalibrationError> {
        Self::checked(input, Some(prior))
    }

    fn checked(input: &BundleInput, given: Option<WorldPrior>) -> Result<Self, CalibrationError> {
        let (nc, np) = (input.cameras.len(), input.world.len());
        error::check_image_sigma(input.image_sigma)?;
        let mut seen = vec![0usize; nc];
        for (index, o) in input.observations.iter().enumerate() {
            if o.camera >= nc {
                return Err(CalibrationError::BadIndex {
                    index,
                    what: "camera",
                    id: o.camera,
                    count: nc,
                });
            }
            if o.point >= np {
                return Err(CalibrationError::BadIndex {
                    index,
                    what: "point",
                    id: o.point,
                    count: np,
                });
            }
            error::check_pixel(&o.pixel, index)?;
            seen[o.camera] += 1;
        }
        if let Some(camera) = seen.iter().position(|&s| s == 0) {
            return Err(CalibrationError::NoObservations { camera });
        }
        error::check_world(&input.world)?;
        let prior = match given {
            _ if !input.model.adjusts_points() => None,
            Some(p) => Some(p),
            None => {
                if input.world_blocks.len() != np {
                    return Err(CalibrationError::CovarianceCount {
                        blocks: input.world_blocks.len(),
                        points: np,
                    });
                }
                error::check_point_covariances(&input.world_blocks)?;
                WorldPrior::new(&input.world, &input.world_blocks, input.model)?
            }
        };
        let world =
            DVector::from_iterator(3 * np, input.world.iter().flat_map(|p| p.iter().copied()));
        Ok(BundleProblem {
            cameras: nc,
            points: np,
            observations: input.observations.clone(),
            weight: 1.0 / (input.image_sigma * input.image_sigma),
            world,
            prior,
            dense_prior: matches!(input.model, WorldPointModel::Correlated { .. }),
            solver: LinearSolver::default(),
            preconditioner: RefCell::new(None),
        })
    }

    /// The same problem solved by `solver`.
    pub fn with_solver(mut self, solver: LinearSolver) -> Self {
        self.solver = solver;
        self
    }

    /// `ln det S_X` of the world prior (zero for the fixed model).
    pub fn prior_ln_det(&self) -> f64 {
        self.prior.as_ref().map_or(0.0, |p| p.ln_det)
    }

    /// The structured solution of the damped normal equations (module
    /// docs); with `covariance`, also the cameras' joint covariance (only
    /// meaningful at `lambda = 0`).
    fn reduce(&self, ne: &NormalEquations, lambda: f64, covariance: bool) -> Option<Reduced> {
        let nc = 10 * self.cameras;
        let h = &ne.curvature;
        let g = &ne.gradient;
        let damping = 1.0 + lambda;
        // The camera blocks, damped, factored once.
        let mut blocks = Vec::with_capacity(self.cameras);
        let mut ln_det = 0.0;
        for j in 0..self.cameras {
            let mut a: SMatrix<f64, 10, 10> = h.fixed_view::<10, 10>(10 * j, 10 * j).into_owned();
            for i in 0..10 {
                a[(i, i)] *= damping;
            }
            let chol = a.cholesky()?;
            ln_det += crate::dense::ln_det_of(&chol);
            blocks.push(chol);
        }
        if !self.adjusts_points() {
            let mut step = DVector::zeros(nc);
            let mut cov = covariance.then(|| DMatrix::zeros(nc, nc));
            for (j, chol) in blocks.iter().enumerate() {
                step.fixed_rows_mut::<10>(10 * j)
                    .copy_from(&chol.solve(&g.fixed_rows::<10>(10 * j)));
                if let Some(c) = cov.as_mut() {
                    c.fixed_view_mut::<10, 10>(10 * j, 10 * j)
                        .copy_from(&chol.inverse());
                }
            }
            return Some(Reduced {
                step,
                ln_det,
                camera_covariance: cov,
            });
        }
        let np3 = 3 * self.points;
        let b = h.view((0, nc), (nc, np3));
        let (gc, gp) = (g.rows(0, nc), g.rows(nc, np3));
        if self.dense_prior {
            // Eliminate the cameras: S = C - B^T A^-1 B.
            let mut ainv_b = DMatrix::zeros(nc, np3);
            let mut ainv_gc = DVector::zeros(nc);
            for (j, chol) in blocks.iter().enumerate() {
                ainv_b
                    .fixed_rows_mut::<10>(10 * j)
                    .copy_from(&chol.solve(&b.fixed_rows::<10>(10 * j)));
                ainv_gc
                    .fixed_rows_mut::<10>(10 * j)
                    .copy_from(&chol.solve(&gc.fixed_rows::<10>(10 * j)));
            }
            let bt = b.transpose();
            let rhs = gp - &bt * &ainv_gc;
            let c = h.view((nc, nc), (np3, np3));
            if !covariance {
                // The point system changes little from one step to the
                // next: conjugate gradients preconditioned by the last
                // factorisation usually solve it in a few products.
                let stale = self.preconditioner.borrow();
                let apply = |v: &DVector<f64>| -> DVector<f64> {
                    let mut out = c * v;
                    for i in 0..np3 {
                        out[i] += (damping - 1.0) * c[(i, i)] * v[i];
                    }
                    out - &bt * (&ainv_b * v)
                };
                if let Some(dp) = stale.as_ref().and_then(|m| pcg(&apply, &rhs, m)) {
                    let dc = &ainv_gc - &ainv_b * &dp;
                    let mut step = DVector::zeros(nc + np3);
                    step.rows_mut(0, nc).copy_from(&dc);
                    step.rows_mut(nc, np3).copy_from(&dp);
                    return Some(Reduced {
                        step,
                        ln_det: f64::NAN,
                        camera_covariance: None,
                    });
                }
            }
            let mut s = c.clone_owned();
            for i in 0..np3 {
                s[(i, i)] *= damping;
            }
            s.gemm(-1.0, &bt, &ainv_b, 1.0);
            let chol = BlockedCholesky::new(s)?;
            let dp = chol.solve(&rhs)?;
            let dc = &ainv_gc - &ainv_b * &dp;
            let camera_covariance = if covariance {
                // A^-1 + (A^-1 B) S^-1 (B^T A^-1) = A^-1 + W^T W, W = L^-1 B^T A^-1.
                let w = chol.forward(&ainv_b.transpose())?;
                let mut c = DMatrix::zeros(nc, nc);
                for (j, a) in blocks.iter().enumerate() {
                    c.fixed_view_mut::<10, 10>(10 * j, 10 * j)
                        .copy_from(&a.inverse());
                }
                c.gemm(1.0, &w.transpose(), &w, 1.0);
                Some(c)
            } else {
                None
            };
            let mut step = DVector::zeros(nc + np3);
            step.rows_mut(0, nc).copy_from(&dc);
            step.rows_mut(nc, np3).copy_from(&dp);
            let ln_det = ln_det + chol.ln_det();
            if !covariance {
                *self.preconditioner.borrow_mut() = Some(chol);
            }
            return Some(Reduced {
                step,
                ln_det,
                camera_covariance,
            });
        }
        // Eliminate the points: S = A - B C^-1 B^T, C block diagonal.
        let mut s = DMatrix::zeros(nc, nc);
        for j in 0..self.cameras {
            let mut a = h.view((10 * j, 10 * j), (10, 10)).clone_owned();
            for i in 0..10 {
                a[(i, i)] *= damping;
            }
            s.view_mut((10 * j, 10 * j), (10, 10)).copy_from(&a);
        }
        let mut rhs = gc.clone_owned();
        let mut ln_det = 0.0;
        let mut point_solves = Vec::with_capacity(self.points);
        for i in 0..self.points {
            let mut c: Matrix3<f64> = h.fixed_view::<3, 3>(nc + 3 * i, nc + 3 * i).into_owned();
            for k in 0..3 {
                c[(k, k)] *= damping;
            }
            let chol = c.cholesky()?;
            ln_det += crate::dense::ln_det_of(&chol);
            let bi = h.view((0, nc + 3 * i), (nc, 3)).clone_owned();
            // B_i C_i^-1, via C_i^-1 B_i^T.
            let cinv_bt = chol.solve(&bi.transpose());
            s.gemm(-1.0, &bi, &cinv_bt, 1.0);
            let gpi = gp.fixed_rows::<3>(3 * i).into_owned();
            rhs -= cinv_bt.transpose() * gpi;
            point_solves.push((chol, bi, gpi));
        }
        let chol = BlockedCholesky::new(s)?;
        let dc = chol.solve(&rhs)?;
        let mut step = DVector::zeros(nc + np3);
        step.rows_mut(0, nc).copy_from(&dc);
        for (i, (c, bi, gpi)) in point_solves.iter().enumerate() {
            let dpi = c.solve(&(gpi - bi.transpose() * &dc));
            step.fixed_rows_mut::<3>(nc + 3 * i).copy_from(&dpi);
        }
        let camera_covariance = if covariance {
            Some(chol.inverse()?)
        } else {
            None
        };
        Some(Reduced {
            step,
            ln_det: ln_det + chol.ln_det(),
            camera_covariance,
        })
    }

    fn adjusts_points(&self) -> bool {
        self.prior.is_some()
    }

    /// The starting parameter vector: cameras, then the measured points.
    pub fn initial_parameters(&self, cameras: &[CameraVector]) -> DVector<f64> {
        let mut x = DVector::zeros(self.parameter_count());
        for (j, c) in cameras.iter().enumerate().take(self.cameras) {
            x.rows_mut(10 * j, 10).copy_from(c);
        }
        if self.adjusts_points() {
            x.rows_mut(10 * self.cameras, 3 * self.points)
                .copy_from(&self.world);
        }
        x
    }

    pub fn camera(&self, x: &DVector<f64>, j: usize) -> CameraVector {
        CameraVector::from_iterator(x.rows(10 * j, 10).iter().copied())
    }

    pub fn point(&self, x: &DVector<f64>, i: usize) -> Vector3<f64> {
        let base = if self.adjusts_points() {
            10 * self.cameras
        } else {
            0
        };
        let src = if self.adjusts_points() {
            x
        } else {
            &self.world
        };
        Vector3::new(
            src[base + 3 * i],
            src[base + 3 * i + 1],
            src[base + 3 * i + 2],
        )
    }

    /// The predicted measurements `f(c, X^)`: every observation's pixel, then
    /// (when adjusted) the world points.
    pub fn predict(&self, x: &DVector<f64>) -> Option<DVector<f64>> {
        let extra = if self.adjusts_points() {
            3 * self.points
        } else {
            0
        };
        let mut out = DVector::zeros(2 * self.observations.len() + extra);
        for (k, o) in self.observations.iter().enumerate() {
            let p = pinhole::project(&self.camera(x, o.camera), &self.point(x, o.point))?;
            out[2 * k] = p.x;
            out[2 * k + 1] = p.y;
        }
        if extra > 0 {
            out.rows_mut(2 * self.observations.len(), extra)
                .copy_from(&x.rows(10 * self.cameras, extra));
        }
        Some(out)
    }

    /// The dense Jacobian of [`Self::predict`] (for checks; the solver never
    /// forms it).
    pub fn jacobian(&self, x: &DVector<f64>) -> Option<DMatrix<f64>> {
        let n = self.parameter_count();
        let extra = if self.adjusts_points() {
            3 * self.points
        } else {
            0
        };
        let m = 2 * self.observations.len();
        let mut j = DMatrix::zeros(m + extra, n);
        for (k, o) in self.observations.iter().enumerate() {
            let p = pinhole::project_with_jacobians(
                &self.camera(x, o.camera),
                &self.point(x, o.point),
            )?;
            j.view_mut((2 * k, 10 * o.camera), (2, 10))
                .copy_from(&p.d_params);
            if self.adjusts_points() {
                j.view_mut((2 * k, 10 * self.cameras + 3 * o.point), (2, 3))
                    .copy_from(&p.d_point);
            }
        }
        for r in 0..extra {
            j[(m + r, 10 * self.cameras + r)] = 1.0;
        }
        Some(j)
    }

    /// `S^-1` of the measurements in [`Self::predict`]'s order (dense; for checks).
    pub fn measurement_information(&self) -> DMatrix<f64> {
        let m = 2 * self.observations.len();
        let extra = if self.adjusts_points() {
            3 * self.points
        } else {
            0
        };
        let mut w = DMatrix::zeros(m + extra, m + extra);
        for r in 0..m {
            w[(r, r)] = self.weight;
        }
        if let Some(p) = &self.prior {
            w.view_mut((m, m), (extra, extra))
                .copy_from(&p.information.to_dense());
        }
        w
    }

    /// The measurement vector `{x, X}` in [`Self::predict`]'s order.
    pub fn measurements(&self) -> DVector<f64> {
        let extra = if self.adjusts_points() {
            3 * self.points
        } else {
            0
        };
        let m = 2 * self.observations.len();
        let mut z = DVector::zeros(m + extra);
        for (k, o) in self.observations.iter().enumerate() {
            z[2 * k] = o.pixel[0];
            z[2 * k + 1] = o.pixel[1];
        }
        if extra > 0 {
            z.rows_mut(m, extra).copy_from(&self.world);
        }
        z
    }

    fn world_term(&self, x: &DVector<f64>) -> Option<(DVector<f64>, f64)> {
        let info = &self.prior.as_ref()?.information;
        let d = &self.world - x.rows(10 * self.cameras, 3 * self.points);
        let wd = info.apply(&d);
        let c = d.dot(&wd);
        Some((wd, c))
    }

    /// RMS image residual at `x`, pixels.
    pub fn rms_reprojection(&self, x: &DVector<f64>) -> Option<f64> {
        let mut ss = 0.0;
        for o in &self.observations {
            let p = pinhole::project(&self.camera(x, o.camera), &self.point(x, o.point))?;
            ss += (Vector2::from(o.pixel) - p).norm_squared();
        }
        Some((ss / self.observations.len().max(1) as f64).sqrt())
    }
}

/// Solve `S x = r` (`apply` computes `S v`) by conjugate gradients
/// preconditioned by the factorisation `m` of a nearby matrix; `None` when
/// [`PCG_ITERATIONS`] do not bring the preconditioned residual below
/// [`PCG_TOLERANCE`] of the solution.
fn pcg(
    apply: &dyn Fn(&DVector<f64>) -> DVector<f64>,
    r0: &DVector<f64>,
    m: &BlockedCholesky,
) -> Option<DVector<f64>> {
    let mut x = m.solve(r0)?;
    let mut r = r0 - apply(&x);
    let mut z = m.solve(&r)?;
    let mut p = z.clone();
    let mut rz = r.dot(&z);
    for _ in 0..PCG_ITERATIONS {
        if z.norm() <= PCG_TOLERANCE * x.norm() {
            return Some(x);
        }
        let sp = apply(&p);
        let psp = p.dot(&sp);
        if psp.is_nan() || psp <= 0.0 {
            return None;
        }
        let alpha = rz / psp;
        x.axpy(alpha, &p, 1.0);
        r.axpy(-alpha, &sp, 1.0);
        z = m.solve(&r)?;
        let rz_next = r.dot(&z);
        p = &z + &p * (rz_next / rz);
        rz = rz_next;
    }
    (z.norm() <= PCG_TOLERANCE * x.norm()).then_some(x)
}

impl LeastSquaresProblem for BundleProblem {
    fn parameter_count(&self) -> usize {
        10 * self.cameras
            + if self.adjusts_points() {
                3 * self.points
            } else {
                0
            }
    }

    fn cost(&self, x: &DVector<f64>) -> Option<f64> {
        let mut cost = 0.0;
        for o in &self.observations {
            let p = pinhole::project(&self.camera(x, o.camera), &self.point(x, o.point))?;
            cost += self.weight * (Vector2::from(o.pixel) - p).norm_squared();
        }
        if let Some((_, c)) = self.world_term(x) {
            cost += c;
        }
        Some(cost)
    }

    fn normal_equations(&self, x: &DVector<f64>) -> Option<NormalEquations> {
        let n = self.parameter_count();
        let pbase = 10 * self.cameras;
        let mut h = DMatrix::zeros(n, n);
        let mut g = DVector::zeros(n);
        let mut cost = 0.0;
        let w = self.weight;
        for o in &self.observations {
            let p = pinhole::project_with_jacobians(
                &self.camera(x, o.camera),
                &self.point(x, o.point),
            )?;
            let e = Vector2::from(o.pixel) - p.point;
            cost += w * e.norm_squared();
            let (cj, pi) = (10 * o.camera, pbase + 3 * o.point);
            let jc_t = p.d_params.transpose() * w;
            let mut hcc = h.view_mut((cj, cj), (10, 10));
            hcc += jc_t * p.d_params;
            let mut gc = g.rows_mut(cj, 10);
            gc += jc_t * e;
            if self.adjusts_points() {
                let hcp = jc_t * p.d_point;
                let mut b = h.view_mut((cj, pi), (10, 3));
                b += hcp;
                let mut b = h.view_mut((pi, cj), (3, 10));
                b += hcp.transpose();
                let jp_t = p.d_point.transpose() * w;
                let mut b = h.view_mut((pi, pi), (3, 3));
                b += jp_t * p.d_point;
                let mut gp = g.rows_mut(pi, 3);
                gp += jp_t * e;
            }
        }
        if let (Some(prior), Some((wd, c))) = (&self.prior, self.world_term(x)) {
            let np = 3 * self.points;
            prior.information.add_to(&mut h, pbase);
            let mut gp = g.rows_mut(pbase, np);
            gp += wd;
            cost += c;
        }
        Some(NormalEquations {
            curvature: h,
            gradient: g,
            cost,
        })
    }

    fn damped_step(&self, normal: &NormalEquations, lambda: f64) -> Option<DVector<f64>> {
        match self.solver {
            LinearSolver::Structured => self.reduce(normal, lambda, false).map(|r| r.step),
            LinearSolver::Dense => lm::dense_step(normal, lambda),
        }
    }
}

/// Run the bundle adjustment of Figure 4.4 from `input.cameras`.
pub fn bundle_adjust(
    input: &BundleInput,
    config: &LmConfig,
) -> Result<BundleResult, CalibrationError> {
    bundle_adjust_with(input, config, LinearSolver::default())
}

/// [`bundle_adjust`] with a chosen linear solver.
pub fn bundle_adjust_with(
    input: &BundleInput,
    config: &LmConfig,
    solver: LinearSolver,
) -> Result<BundleResult, CalibrationError> {
    adjust(
        BundleProblem::new(input)?.with_solver(solver),
        input,
        config,
    )
}

/// [`bundle_adjust`] under a world prior already built for `input`
/// ([`BundleProblem::with_prior`]).
pub fn bundle_adjust_with_prior(
    input: &BundleInput,
    prior: WorldPrior,
    config: &LmConfig,
) -> Result<BundleResult, CalibrationError> {
    adjust(BundleProblem::with_prior(input, prior)?, input, config)
}

fn adjust(
    problem: BundleProblem,
    input: &BundleInput,
    config: &LmConfig,
) -> Result<BundleResult, CalibrationError> {
    let solver = problem.solver;
    let mut x = problem.initial_parameters(&input.cameras);
    let report = lm::minimise(&problem, &mut x, config);
    let normal = problem
        .normal_equations(&x)
        .ok_or(CalibrationError::PointsBehindCamera {
            camera: 0,
            count: 1,
        })?;
    let (camera_cov, ln_det) = match solver {
        LinearSolver::Structured => {
            let r = problem
                .reduce(&normal, 0.0, true)
                .ok_or(CalibrationError::SingularCurvature)?;
            (
                r.camera_covariance
                    .ok_or(CalibrationError::SingularCurvature)?,
                r.ln_det,
            )
        }
        LinearSolver::Dense => {
            let chol = BlockedCholesky::new(normal.curvature.clone())
                .ok_or(CalibrationError::SingularCurvature)?;
            let full = chol.inverse().ok_or(CalibrationError::SingularCurvature)?;
            let nc = 10 * problem.cameras;
            (full.view((0, 0), (nc, nc)).clone_owned(), chol.ln_det())
        }
    };
    let cameras: Vec<CameraVector> = (0..problem.cameras)
        .map(|j| problem.camera(&x, j))
        .collect();
    let points: Vec<Vector3<f64>> = (0..problem.points).map(|i| problem.point(&x, i)).collect();
    let camera_covariances = (0..problem.cameras)
        .map(|j| camera_cov.fixed_view::<10, 10>(10 * j, 10 * j).into_owned())
        .collect();
    let rms_reprojection = problem.rms_reprojection(&x).unwrap_or(f64::NAN);
    let ln_evidence = -0.5 * (normal.cost + problem.prior_ln_det() + ln_det);
    Ok(BundleResult {
        cameras,
        points,
        camera_covariances,
        curvature: normal.curvature,
        report,
        rms_reprojection,
        ln_evidence,
        model: input.model,
    })
}
