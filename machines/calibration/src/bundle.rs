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
//! accumulate those blocks directly rather than forming `J`. With the
//! correlated model `S_X^-1` is dense, so the point block is dense too and a
//! Schur complement on the cameras would save little; for the thesis's
//! problem size (80 points, 3 cameras: 270 unknowns) a dense Cholesky of the
//! normal equations is a fraction of a millisecond.
//!
//! The LM runs on unnormalised parameters (metres, pixels): Marquardt's
//! diagonal damping is unit-independent, and the covariance then needs no
//! de-normalisation (the thesis does the same for its final covariances,
//! section 4.4.4). The parameter covariance is `(J^T S^-1 J)^-1` at the
//! solution.

use crate::error::CalibrationError;
use crate::lm::{self, LeastSquaresProblem, LmConfig, LmReport, NormalEquations};
use crate::pinhole::{self, CameraVector};
use crate::world_model::{self, WorldPointModel};
use nalgebra::{DMatrix, DVector, Matrix3, SMatrix, Vector2, Vector3};
use serde::{Deserialize, Serialize};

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

/// The adjusted calibration.
#[derive(Clone, Debug)]
pub struct BundleResult {
    pub cameras: Vec<CameraVector>,
    /// Adjusted world points (the measurements themselves for the fixed model).
    pub points: Vec<Vector3<f64>>,
    /// Covariance of the whole parameter vector (cameras, then points when
    /// they were adjusted).
    pub covariance: DMatrix<f64>,
    /// The per-camera 10x10 blocks of `covariance`.
    pub camera_covariances: Vec<SMatrix<f64, 10, 10>>,
    pub report: LmReport,
    /// RMS image residual at the solution, pixels.
    pub rms_reprojection: f64,
    pub model: WorldPointModel,
}

impl BundleResult {
    /// Standard deviation of parameter `k` of camera `j`.
    pub fn camera_sigma(&self, j: usize, k: usize) -> f64 {
        self.camera_covariances[j][(k, k)].max(0.0).sqrt()
    }
}

/// The bundle adjustment as a [`LeastSquaresProblem`].
#[derive(Clone, Debug)]
pub struct BundleProblem {
    cameras: usize,
    points: usize,
    observations: Vec<Observation>,
    weight: f64,
    world: DVector<f64>,
    /// `S_X^-1`, `None` for the fixed model.
    information: Option<DMatrix<f64>>,
}

impl BundleProblem {
    /// Check the input and precompute the world-point information matrix.
    pub fn new(input: &BundleInput) -> Result<Self, CalibrationError> {
        let (nc, np) = (input.cameras.len(), input.world.len());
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
            if !(o.pixel[0].is_finite() && o.pixel[1].is_finite()) {
                return Err(CalibrationError::NonFinite {
                    what: "observation pixel",
                    index,
                });
            }
            seen[o.camera] += 1;
        }
        if let Some(camera) = seen.iter().position(|&s| s == 0) {
            return Err(CalibrationError::NoObservations { camera });
        }
        if let Some(index) = input
            .world
            .iter()
            .position(|p| !p.iter().all(|v| v.is_finite()))
        {
            return Err(CalibrationError::NonFinite {
                what: "world point",
                index,
            });
        }
        if !(input.image_sigma > 0.0 && input.image_sigma.is_finite()) {
            return Err(CalibrationError::NonFinite {
                what: "image sigma",
                index: 0,
            });
        }
        let information = if input.model.adjusts_points() {
            if input.world_blocks.len() != np {
                return Err(CalibrationError::CovarianceNotPositiveDefinite(
                    "one world-point covariance block per point is needed",
                ));
            }
            let cov = world_model::world_covariance(&input.world, &input.world_blocks, input.model)
                .ok_or(CalibrationError::CovarianceNotPositiveDefinite(
                    "no covariance",
                ))?;
            Some(world_model::information(&cov)?)
        } else {
            None
        };
        let world =
            DVector::from_iterator(3 * np, input.world.iter().flat_map(|p| p.iter().copied()));
        Ok(BundleProblem {
            cameras: nc,
            points: np,
            observations: input.observations.clone(),
            weight: 1.0 / (input.image_sigma * input.image_sigma),
            world,
            information,
        })
    }

    fn adjusts_points(&self) -> bool {
        self.information.is_some()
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
        if let Some(info) = &self.information {
            w.view_mut((m, m), (extra, extra)).copy_from(info);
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
        let info = self.information.as_ref()?;
        let d = &self.world - x.rows(10 * self.cameras, 3 * self.points);
        let wd = info * &d;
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
        if let (Some(info), Some((wd, c))) = (&self.information, self.world_term(x)) {
            let np = 3 * self.points;
            let mut b = h.view_mut((pbase, pbase), (np, np));
            b += info;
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
}

/// Run the bundle adjustment of Figure 4.4 from `input.cameras`.
pub fn bundle_adjust(
    input: &BundleInput,
    config: &LmConfig,
) -> Result<BundleResult, CalibrationError> {
    let problem = BundleProblem::new(input)?;
    let mut x = problem.initial_parameters(&input.cameras);
    let report = lm::minimise(&problem, &mut x, config);
    let normal = problem
        .normal_equations(&x)
        .ok_or(CalibrationError::PointsBehindCamera {
            camera: 0,
            count: 1,
        })?;
    let covariance = normal
        .curvature
        .cholesky()
        .map(|c| c.inverse())
        .ok_or(CalibrationError::SingularCurvature)?;
    let cameras: Vec<CameraVector> = (0..problem.cameras)
        .map(|j| problem.camera(&x, j))
        .collect();
    let points: Vec<Vector3<f64>> = (0..problem.points).map(|i| problem.point(&x, i)).collect();
    let camera_covariances = (0..problem.cameras)
        .map(|j| covariance.fixed_view::<10, 10>(10 * j, 10 * j).into_owned())
        .collect();
    let rms_reprojection = problem.rms_reprojection(&x).unwrap_or(f64::NAN);
    Ok(BundleResult {
        cameras,
        points,
        covariance,
        camera_covariances,
        report,
        rms_reprojection,
        model: input.model,
    })
}
