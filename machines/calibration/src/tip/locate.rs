//! The model-based tip locator of section 4.5.1.
//!
//! Search half-length per control point: `2 sigma_cp` with
//! `sigma_cp^2 = n^T (J_c S_c J_c^T + J_X S_X J_X^T) n + r^2`, the projection
//! of the camera uncertainty `S_c` (and of the robot's tip uncertainty `S_X`,
//! which the thesis folds into the prediction) onto the search direction `n`,
//! plus the control-point measurement uncertainty `r`.

use super::edge::{self, EDGE_SIGMA};
use super::gate::{self, GateDecision};
use super::line_fit::{Line2, ransac_line};
use super::profile::{ConeTool, profile_lines};
use crate::error::CalibrationError;
use crate::pinhole::{self, CameraVector};
use image::GrayImage;
use nalgebra::{Isometry3, Matrix2, Matrix3, Point3, SMatrix, Vector2};

/// What the locator knows before looking at the image.
#[derive(Clone, Debug)]
pub struct TipPrediction {
    /// The current calibration of the camera.
    pub camera: CameraVector,
    /// Its covariance (`None`: treated as exact).
    pub camera_covariance: Option<SMatrix<f64, 10, 10>>,
    /// The tool pose from the robot's forward kinematics (apex at the tool
    /// origin, axis along tool +z).
    pub world_from_tool: Isometry3<f64>,
    /// Covariance of the apex position from the robot (`None`: exact).
    pub tip_covariance: Option<Matrix3<f64>>,
}

/// Settings of the locator; defaults follow the thesis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TipLocator {
    pub tool: ConeTool,
    /// Gaussian smoothing of the 1D edge search, pixels (thesis: 3).
    pub edge_sigma: f64,
    /// Control-point measurement uncertainty `r`, pixels.
    pub control_point_sigma: f64,
    /// Bounds on the search half-length, pixels.
    pub min_half_length: f64,
    pub max_half_length: f64,
    /// RANSAC inlier distance, pixels.
    pub ransac_threshold: f64,
    /// Inliers needed per profile line (of 21).
    pub min_inliers: usize,
    /// Tip measurement noise in the innovation covariance, pixels
    /// (thesis: 0.1).
    pub image_sigma: f64,
}

impl Default for TipLocator {
    fn default() -> Self {
        TipLocator {
            tool: ConeTool::default(),
            edge_sigma: EDGE_SIGMA,
            control_point_sigma: 1.0,
            min_half_length: 4.0,
            max_half_length: 40.0,
            ransac_threshold: 1.0,
            min_inliers: 8,
            image_sigma: 0.1,
        }
    }
}

/// A located tip.
#[derive(Clone, Debug)]
pub struct TipLocation {
    /// The measured tip, pixels.
    pub tip: Vector2<f64>,
    /// The predicted tip.
    pub predicted: Vector2<f64>,
    /// Innovation covariance of `tip - predicted`.
    pub innovation_covariance: Matrix2<f64>,
    /// Edgels found on each profile line.
    pub edgels: [Vec<Vector2<f64>>; 2],
    /// How many of them were RANSAC inliers.
    pub inliers: [usize; 2],
    /// The fitted profile lines.
    pub lines: [Line2; 2],
}

impl TipLocation {
    /// Gate the measurement against the prediction.
    pub fn gate(&self, chi2: f64) -> GateDecision {
        gate::gate(
            &self.tip,
            &self.predicted,
            &self.innovation_covariance,
            chi2,
        )
    }
}

fn fail(msg: impl Into<String>) -> CalibrationError {
    CalibrationError::TipLocation(msg.into())
}

/// Where the line through `a` and `b` crosses the line `p + t n`: `t`, or
/// `None` when they are parallel.
fn crossing(p: &Vector2<f64>, n: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>) -> Option<f64> {
    let d = b - a;
    // Solve p + t n = a + s d for t.
    let det = n.x * (-d.y) - n.y * (-d.x);
    if det.abs() < 1e-12 {
        return None;
    }
    let r = a - p;
    Some((r.x * (-d.y) - r.y * (-d.x)) / det)
}

impl TipLocator {
    /// The projected uncertainty of a world point's image, `J S J^T`.
    fn projected_covariance(
        &self,
        pred: &TipPrediction,
        x: &Point3<f64>,
    ) -> Option<(Vector2<f64>, Matrix2<f64>)> {
        let p = pinhole::project_with_jacobians(&pred.camera, &x.coords)?;
        let mut s = Matrix2::zeros();
        if let Some(sc) = &pred.camera_covariance {
            s += p.d_params * sc * p.d_params.transpose();
        }
        if let Some(sx) = &pred.tip_covariance {
            s += p.d_point * sx * p.d_point.transpose();
        }
        Some((p.point, s))
    }

    /// The predicted tip and its innovation covariance.
    pub fn predict(&self, pred: &TipPrediction) -> Option<(Vector2<f64>, Matrix2<f64>)> {
        let apex = pred.world_from_tool * Point3::origin();
        let (a, s) = self.projected_covariance(pred, &apex)?;
        Some((a, s + Matrix2::identity() * self.image_sigma.powi(2)))
    }

    /// Locate the tip in `img`.
    pub fn locate(
        &self,
        img: &GrayImage,
        pred: &TipPrediction,
    ) -> Result<TipLocation, CalibrationError> {
        let cam = pinhole::camera(&pred.camera);
        let camera_from_tool = cam.pose() * pred.world_from_tool;
        let world_from_camera = cam.world_from_camera();
        let lines = profile_lines(&self.tool, &camera_from_tool).ok_or_else(|| {
            fail("the camera looks along the tool axis: the cone has no profile lines")
        })?;
        let (predicted, innovation_covariance) = self
            .predict(pred)
            .ok_or_else(|| fail("the predicted tip is behind the camera"))?;
        let mut edgels: [Vec<Vector2<f64>>; 2] = [Vec::new(), Vec::new()];
        let mut fits = Vec::with_capacity(2);
        let mut image_lines = Vec::with_capacity(2);
        for line in &lines {
            let a = cam
                .project_camera_point(&line.apex)
                .ok_or_else(|| fail("apex behind the camera"))?;
            let r = cam
                .project_camera_point(&line.rim)
                .ok_or_else(|| fail("profile rim behind the camera"))?;
            image_lines.push((a, r));
        }
        for (side, line) in lines.iter().enumerate() {
            let (a, r) = image_lines[side];
            let (oa, or) = image_lines[1 - side];
            let d = r - a;
            if d.norm() < 2.0 {
                return Err(fail(format!(
                    "profile line {side} is shorter than 2 px in the image"
                )));
            }
            let d = d.normalize();
            let n = Vector2::new(-d.y, d.x);
            for xc in line.control_points() {
                let xw = world_from_camera * xc;
                let Some((u, s)) = self.projected_covariance(pred, &xw) else {
                    continue;
                };
                let sigma_cp = (n.dot(&(s * n)) + self.control_point_sigma.powi(2)).sqrt();
                let half = (2.0 * sigma_cp).clamp(self.min_half_length, self.max_half_length);
                if let Some(e) = edge::search(img, &u, &n, half, self.edge_sigma) {
                    let found = u + n * e.offset;
                    // The other profile edge (opposite sign) crosses the
                    // search line `t` pixels away; near the apex the
                    // smoothing pushes the peak away from it.
                    let correction = crossing(&found, &n, &oa.coords, &or.coords)
                        .map(|t| t.signum() * edge::stripe_bias(t, self.edge_sigma))
                        .unwrap_or(0.0);
                    edgels[side].push(found + n * correction);
                }
            }
            let fit = ransac_line(&edgels[side], self.ransac_threshold, self.min_inliers)
                .ok_or_else(|| {
                    fail(format!(
                        "profile line {side}: too few consistent edgels ({} found)",
                        edgels[side].len()
                    ))
                })?;
            fits.push(fit);
        }
        let tip = fits[0]
            .line
            .intersect(&fits[1].line)
            .ok_or_else(|| fail("the two profile lines are parallel"))?;
        Ok(TipLocation {
            tip,
            predicted,
            innovation_covariance,
            inliers: [fits[0].inliers.len(), fits[1].inliers.len()],
            lines: [fits[0].line, fits[1].line],
            edgels,
        })
    }
}
