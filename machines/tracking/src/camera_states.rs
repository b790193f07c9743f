//! Camera-parameter states in the filter (section 5.3.4): recalibration
//! within the tracker.
//!
//! A nudged camera, a wrong calibration or a zoom lens makes the cameras'
//! parameters wrong; with several cameras looking at the same object the
//! edge measurements disagree, and the filter can move the parameters to
//! reconcile them. The state is extended from the objects' 12-states to
//!
//! ```text
//! x = [x_o1 … x_oN  x_c1 … x_cM],   x_c = [fx fy u0 v0 ax ay az tx ty tz]
//! ```
//!
//! with the joint covariance `P`. Prediction is the constant-velocity model
//! for the objects (`F`, `Q` of [`crate::kalman`]); the camera parameters are
//! held constant (`x_c ← x_c`) with a small random-walk process noise
//! `Q_c = diag(σ_c²) δτ`, and the cross-covariances follow `P_oc ← F P_oc`.
//!
//! The update uses the edge measurements themselves, not the iterated pose:
//! each control point found in camera `c` contributes one scalar
//! `m = n̂ᵀ(x' − x)` with Jacobian `∇h = [a  0  ∇h_c]`, where `a = n̂ᵀ ∂x/∂δs`
//! is the pose row of equation (5.2) and `∇h_c = n̂ᵀ ∂x/∂c` the derivative of
//! the projection with respect to that camera's ten parameters. The thesis
//! obtains `∇h_c` by finite differences; here it is analytic
//! ([`vision::Camera::project_with_jacobians`]) and tested against finite
//! differences. The scalars are applied one by one (a sequential Kalman
//! update, equivalent to the batch update for independent measurement noise
//! and far cheaper than inverting an `n × n` innovation covariance), with a
//! `3σ` gate on each innovation.
//!
//! The tracker applies the edges its first iteration found at the
//! prediction (the search windows gated by this joint covariance, so they
//! cover the cameras' uncertainty too), kept by robust collinearity but not
//! by the robust pose stage (which assumes calibrated cameras and would
//! reject a miscalibrated camera's edges wholesale); its later iterations
//! refine the pose from the updated estimate with the updated cameras.
//! In general the measurements were taken at a linearisation point; the innovation of each scalar is
//! `m − ∇h (x̂ − x_lin)`, so the update stays consistent however far the
//! prediction is from the iterated pose.
//!
//! # The gauge
//!
//! Moving every camera and the object together leaves all images unchanged,
//! so with every camera's parameters free only the priors `initial_sigma`
//! hold that direction, and in our simulation the estimate drifts along it:
//! camera 0 nudged by 0.3° and 3 px, all three cameras estimated, the pose
//! error grows from about 4 mm to 6 mm over 60 frames (the plain filter's
//! error jumps between 0.05 and 5 mm as the robust pose stage keeps or
//! drops the nudged camera). Holding one camera as the reference is not
//! enough either (camera 1 nudged, cameras 1 and 2 estimated: 1.5 mm, worse
//! than plain): one camera leaves the depth along its optic axis weak
//! (Figure 5.4). Estimating only the suspect camera, the other two holding
//! the gauge, works: with camera 0 nudged the pose error falls from the
//! plain filter's 2.8 mm / 0.58° to 0.075 mm / 0.047° and camera 0's
//! reprojection error from 9.3 px to 0.16 px; with camera 1 nudged (which
//! the plain tracker's robust stage simply drops, 0.04 mm) camera 1 is
//! recalibrated to 0.95 px at 0.09 mm (tests/camera_states.rs). So name the cameras of interest in
//! [`CameraStateConfig::estimated`], as the thesis does ("the camera
//! parameters of interest").

use crate::kalman::{
    Matrix12, PoseFilter, ProcessNoise, Vector12, process_noise, rotation_difference,
};
use nalgebra::{
    DMatrix, DVector, Isometry3, Point3, SMatrix, SVector, UnitQuaternion, Vector2, Vector3,
};
use vision::Camera;

/// Parameters per camera: `[fx fy u0 v0 ax ay az tx ty tz]`.
pub const CAMERA_PARAMS: usize = 10;

/// Settings of the camera-parameter states.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CameraStateConfig {
    /// Standard deviation of the calibration per parameter
    /// `[fx fy u0 v0 ax ay az tx ty tz]` (pixels, radians, metres). A zero
    /// (with a zero process noise) holds that parameter at its value.
    pub initial_sigma: [f64; CAMERA_PARAMS],
    /// Random-walk process noise per parameter, per √second.
    pub process_sigma: [f64; CAMERA_PARAMS],
    /// The cameras whose parameters are estimated (the thesis's "camera
    /// parameters of interest"); `None`: every camera (see the module docs
    /// on the gauge: naming the suspect cameras works far better).
    pub estimated: Option<Vec<usize>>,
    /// Gate on each scalar innovation, standard deviations.
    pub gate: f64,
}

impl Default for CameraStateConfig {
    /// A calibration good to a few pixels, 0.3° and 5 mm; slow drift.
    fn default() -> Self {
        Self {
            initial_sigma: [5.0, 5.0, 3.0, 3.0, 5e-3, 5e-3, 5e-3, 5e-3, 5e-3, 5e-3],
            process_sigma: [0.05, 0.05, 0.05, 0.05, 5e-5, 5e-5, 5e-5, 5e-5, 5e-5, 5e-5],
            estimated: None,
            gate: 3.0,
        }
    }
}

/// `∇h_c = n̂ᵀ ∂x/∂c`: how the perpendicular distance of object point `x_obj`
/// (object frame, object at `pose`) along the image normal `normal` changes
/// with the camera's ten parameters. `None` behind the camera.
pub fn camera_row(
    camera: &Camera,
    pose: &Isometry3<f64>,
    x_obj: &Point3<f64>,
    normal: &Vector2<f64>,
) -> Option<[f64; CAMERA_PARAMS]> {
    let p = camera.project_with_jacobians(&(pose * x_obj))?;
    Some((p.d_params.transpose() * normal).into())
}

/// One scalar edge measurement of the joint update.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EdgeRow {
    /// The camera it was seen in.
    pub camera: usize,
    /// `a = n̂ᵀ ∂x/∂δs` (pose increment, translation then rotation).
    pub pose_row: [f64; 6],
    /// `∇h_c` ([`camera_row`]).
    pub camera_row: [f64; CAMERA_PARAMS],
    /// Measured perpendicular distance at the linearisation point, pixels.
    pub m: f64,
}

/// What one joint update did.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct JointUpdate {
    /// Scalars applied.
    pub applied: usize,
    /// Scalars rejected by the gate.
    pub gated: usize,
}

/// The objects' 12-states and the cameras' parameters in one filter.
#[derive(Clone, Debug, PartialEq)]
pub struct JointFilter {
    nominal: Vec<UnitQuaternion<f64>>,
    noise: Vec<ProcessNoise>,
    cameras: usize,
    x: DVector<f64>,
    p: DMatrix<f64>,
    camera_process: [f64; CAMERA_PARAMS],
    estimated: Vec<bool>,
    gate: f64,
}

impl JointFilter {
    /// The joint filter of the objects' filters (their states and
    /// covariances, no cross terms) and the cameras at their calibration with
    /// covariance `diag(initial_sigma²)` (zero for cameras not estimated).
    pub fn new(objects: &[&PoseFilter], cameras: &[Camera], config: &CameraStateConfig) -> Self {
        let no = objects.len();
        let d = 12 * no + CAMERA_PARAMS * cameras.len();
        let mut x = DVector::zeros(d);
        let mut p = DMatrix::zeros(d, d);
        for (k, f) in objects.iter().enumerate() {
            x.rows_mut(12 * k, 12).copy_from(f.state());
            p.view_mut((12 * k, 12 * k), (12, 12))
                .copy_from(f.covariance());
        }
        let estimated: Vec<bool> = (0..cameras.len())
            .map(|c| config.estimated.as_ref().is_none_or(|e| e.contains(&c)))
            .collect();
        for (c, cam) in cameras.iter().enumerate() {
            let o = 12 * no + CAMERA_PARAMS * c;
            x.rows_mut(o, CAMERA_PARAMS).copy_from(&cam.params());
            if estimated[c] {
                for (j, s) in config.initial_sigma.iter().enumerate() {
                    p[(o + j, o + j)] = s * s;
                }
            }
        }
        Self {
            nominal: objects.iter().map(|f| f.nominal()).collect(),
            noise: objects.iter().map(|f| f.process()).collect(),
            cameras: cameras.len(),
            x,
            p,
            camera_process: config.process_sigma,
            estimated,
            gate: config.gate,
        }
    }

    /// Objects in the state.
    pub fn objects(&self) -> usize {
        self.nominal.len()
    }

    /// Cameras in the state.
    pub fn cameras(&self) -> usize {
        self.cameras
    }

    /// Size of the state.
    pub fn dim(&self) -> usize {
        self.x.len()
    }

    fn camera_offset(&self, c: usize) -> usize {
        12 * self.objects() + CAMERA_PARAMS * c
    }

    /// Camera `c` at its current estimate.
    pub fn camera(&self, c: usize) -> Camera {
        let o = self.camera_offset(c);
        Camera::from_params(&SVector::<f64, CAMERA_PARAMS>::from_iterator(
            self.x.rows(o, CAMERA_PARAMS).iter().copied(),
        ))
    }

    /// The 10 × 10 covariance of camera `c`'s parameters.
    pub fn camera_covariance(&self, c: usize) -> SMatrix<f64, CAMERA_PARAMS, CAMERA_PARAMS> {
        let o = self.camera_offset(c);
        self.p
            .view((o, o), (CAMERA_PARAMS, CAMERA_PARAMS))
            .into_owned()
            .fixed_view::<CAMERA_PARAMS, CAMERA_PARAMS>(0, 0)
            .into_owned()
    }

    /// Replace camera `c`'s mean and covariance block (cross terms dropped),
    /// e.g. to carry them over into a rebuilt filter.
    pub fn set_camera(&mut self, c: usize, camera: &Camera, cov: &SMatrix<f64, 10, 10>) {
        let o = self.camera_offset(c);
        self.x
            .rows_mut(o, CAMERA_PARAMS)
            .copy_from(&camera.params());
        self.p.rows_mut(o, CAMERA_PARAMS).fill(0.0);
        self.p.columns_mut(o, CAMERA_PARAMS).fill(0.0);
        self.p
            .view_mut((o, o), (CAMERA_PARAMS, CAMERA_PARAMS))
            .copy_from(cov);
    }

    /// Object `k`'s nominal orientation, 12-state and 12 × 12 covariance
    /// (for [`PoseFilter::set_state`]).
    pub fn object_parts(&self, k: usize) -> (UnitQuaternion<f64>, Vector12, Matrix12) {
        let x = Vector12::from_iterator(self.x.rows(12 * k, 12).iter().copied());
        let p = Matrix12::from_iterator(self.p.view((12 * k, 12 * k), (12, 12)).iter().copied());
        (self.nominal[k], x, p)
    }

    /// Object `k`'s pose estimate.
    pub fn pose(&self, k: usize) -> Isometry3<f64> {
        let o = 12 * k;
        let a = Vector3::new(self.x[o + 3], self.x[o + 4], self.x[o + 5]);
        Isometry3::from_parts(
            Vector3::new(self.x[o], self.x[o + 1], self.x[o + 2]).into(),
            UnitQuaternion::from_scaled_axis(a) * self.nominal[k],
        )
    }

    /// Predict `dt` seconds ahead: `x ← F x`, `P ← F P Fᵀ + Q` with `F` the
    /// constant-velocity transition on every object and the identity on the
    /// cameras (so `P_oc ← F P_oc`, `P_cc ← P_cc + Q_c`).
    pub fn predict(&mut self, dt: f64) {
        let d = self.dim();
        for k in 0..self.objects() {
            let o = 12 * k;
            for i in 0..6 {
                let (pos, vel) = (o + i, o + 6 + i);
                self.x[pos] += dt * self.x[vel];
                // F P: row pos += dt row vel; then (F P) Fᵀ: column pos += dt column vel.
                for j in 0..d {
                    let v = self.p[(vel, j)];
                    self.p[(pos, j)] += dt * v;
                }
                for j in 0..d {
                    let v = self.p[(j, vel)];
                    self.p[(j, pos)] += dt * v;
                }
            }
            let q = process_noise(dt, &self.noise[k]);
            let mut block = self.p.view_mut((o, o), (12, 12));
            block += q;
        }
        for c in 0..self.cameras {
            if !self.estimated[c] {
                continue;
            }
            let o = self.camera_offset(c);
            for (j, s) in self.camera_process.iter().enumerate() {
                self.p[(o + j, o + j)] += s * s * dt;
            }
        }
        self.fold_rotations();
    }

    /// `∇h P ∇hᵀ + r` of one scalar of object `k` seen in `camera` with pose
    /// row `a` and camera row `h_c` (the search window's gate).
    pub fn innovation_variance(
        &self,
        k: usize,
        camera: usize,
        a: &[f64; 6],
        h_c: &[f64; CAMERA_PARAMS],
        variance: f64,
    ) -> f64 {
        if k >= self.objects() || camera >= self.cameras {
            return f64::INFINITY;
        }
        let (o, co) = (12 * k, self.camera_offset(camera));
        let idx = (0..6)
            .map(|j| o + j)
            .chain((0..CAMERA_PARAMS).map(|j| co + j));
        let h: Vec<(usize, f64)> = idx.zip(a.iter().chain(h_c.iter()).copied()).collect();
        let mut s = variance;
        for &(i, hi) in &h {
            for &(j, hj) in &h {
                s += hi * self.p[(i, j)] * hj;
            }
        }
        s
    }

    /// The sequential update of object `k` with scalar edge measurements taken
    /// at `lin_pose` and `lin_cameras`, each of variance `variance` (px²).
    pub fn update_edges(
        &mut self,
        k: usize,
        lin_pose: &Isometry3<f64>,
        lin_cameras: &[Camera],
        rows: &[EdgeRow],
        variance: f64,
    ) -> JointUpdate {
        let mut out = JointUpdate::default();
        if k >= self.objects() {
            return out;
        }
        let d = self.dim();
        let o = 12 * k;
        // δ = x̂ − x_lin on the blocks the rows touch.
        let mut delta = DVector::<f64>::zeros(d);
        let current = self.pose(k);
        let dt = current.translation.vector - lin_pose.translation.vector;
        let da = rotation_difference(&current.rotation, &lin_pose.rotation);
        for i in 0..3 {
            delta[o + i] = dt[i];
            delta[o + 3 + i] = da[i];
        }
        for (c, cam) in lin_cameras.iter().enumerate().take(self.cameras) {
            let co = self.camera_offset(c);
            let lin = cam.params();
            for j in 0..CAMERA_PARAMS {
                delta[co + j] = self.x[co + j] - lin[j];
            }
        }
        // Gate every scalar against the prior of this update (gating inside
        // the sequential loop would depend on the order of the rows).
        let indexed: Vec<([usize; 16], [f64; 16], f64)> = rows
            .iter()
            .filter(|row| row.camera < self.cameras)
            .map(|row| {
                let co = self.camera_offset(row.camera);
                let idx: [usize; 16] =
                    std::array::from_fn(|j| if j < 6 { o + j } else { co + j - 6 });
                let h: [f64; 16] = std::array::from_fn(|j| {
                    if j < 6 {
                        row.pose_row[j]
                    } else {
                        row.camera_row[j - 6]
                    }
                });
                (idx, h, row.m)
            })
            .collect();
        let mut kept = Vec::with_capacity(indexed.len());
        for (idx, h, m) in indexed {
            let mut s = variance;
            for (&i, &hi) in idx.iter().zip(&h) {
                for (&j, &hj) in idx.iter().zip(&h) {
                    s += hi * self.p[(i, j)] * hj;
                }
            }
            let predicted: f64 = idx.iter().zip(&h).map(|(&i, &hv)| hv * delta[i]).sum();
            let nu = m - predicted;
            if s.is_finite() && s > 0.0 && nu * nu <= self.gate * self.gate * s {
                kept.push((idx, h, m));
            } else {
                out.gated += 1;
            }
        }
        let mut ph = DVector::<f64>::zeros(d);
        for (idx, h, m) in kept {
            ph.fill(0.0);
            for (&i, &hv) in idx.iter().zip(&h) {
                ph.axpy(hv, &self.p.column(i), 1.0);
            }
            let s: f64 = idx.iter().zip(&h).map(|(&i, &hv)| hv * ph[i]).sum::<f64>() + variance;
            if !(s.is_finite() && s > 0.0) {
                continue;
            }
            let predicted: f64 = idx.iter().zip(&h).map(|(&i, &hv)| hv * delta[i]).sum();
            let nu = m - predicted;
            // x += k ν, P −= k (P h)ᵀ with k = P h / s.
            self.x.axpy(nu / s, &ph, 1.0);
            delta.axpy(nu / s, &ph, 1.0);
            self.p.ger(-1.0 / s, &ph, &ph, 1.0);
            out.applied += 1;
        }
        self.p = (&self.p + self.p.transpose()) * 0.5;
        self.fold_rotations();
        out
    }

    /// Fold every object's rotation part into its nominal orientation.
    fn fold_rotations(&mut self) {
        for k in 0..self.objects() {
            let o = 12 * k + 3;
            let a = Vector3::new(self.x[o], self.x[o + 1], self.x[o + 2]);
            let mut n = UnitQuaternion::from_scaled_axis(a) * self.nominal[k];
            n.renormalize();
            self.nominal[k] = n;
            self.x.rows_mut(o, 3).fill(0.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kalman::PoseNoise;
    use approx::assert_relative_eq;
    use nalgebra::Point2;

    fn camera() -> Camera {
        Camera::look_at(
            &Point3::new(1.2, 0.4, 0.5),
            &Point3::origin(),
            &Vector3::z(),
            900.0,
            950.0,
            320.0,
            240.0,
        )
        .unwrap()
    }

    fn filter(pose: &Isometry3<f64>) -> PoseFilter {
        PoseFilter::new(
            pose,
            PoseNoise {
                translation: 2e-3,
                rotation: 0.02,
            },
            PoseNoise {
                translation: 0.05,
                rotation: 0.5,
            },
            ProcessNoise::default(),
        )
    }

    /// `∇h_c` against central differences of the perpendicular distance.
    #[test]
    fn camera_row_matches_finite_differences() {
        let cam = camera();
        let pose = Isometry3::new(
            Vector3::new(0.02, -0.01, 0.03),
            Vector3::new(0.3, -0.4, 0.2),
        );
        let normal = Vector2::new(0.6, -0.8);
        let steps = [1e-3, 1e-3, 1e-3, 1e-3, 1e-7, 1e-7, 1e-7, 1e-7, 1e-7, 1e-7];
        for x in [Point3::new(0.1, 0.06, 0.04), Point3::new(-0.1, 0.02, -0.04)] {
            let row = camera_row(&cam, &pose, &x, &normal).unwrap();
            for (j, h) in steps.iter().enumerate() {
                let shifted = |s: f64| -> Point2<f64> {
                    let mut p = cam.params();
                    p[j] += s;
                    Camera::from_params(&p).project(&(pose * x)).unwrap()
                };
                let numeric = normal.dot(&(shifted(*h) - shifted(-*h))) / (2.0 * h);
                assert_relative_eq!(row[j], numeric, epsilon = 1e-4, max_relative = 1e-5);
            }
        }
    }

    #[test]
    fn prediction_carries_cross_covariance_through_f() {
        let pose = Isometry3::identity();
        let f = filter(&pose);
        let mut j = JointFilter::new(&[&f], &[camera()], &CameraStateConfig::default());
        // A made-up correlation between object velocity x and camera u0.
        let (vel, u0) = (6, 12 + 2);
        j.p[(vel, u0)] = 1e-4;
        j.p[(u0, vel)] = 1e-4;
        let before = j.p.clone();
        j.predict(0.04);
        // P_oc ← F P_oc: the position row picks up dt × the velocity row.
        assert_relative_eq!(j.p[(0, u0)], before[(0, u0)] + 0.04 * 1e-4, epsilon = 1e-15);
        assert_relative_eq!(j.p[(u0, 0)], j.p[(0, u0)], epsilon = 1e-18);
        // P_cc ← P_cc + Q_c dt.
        let s = CameraStateConfig::default().process_sigma[2];
        assert_relative_eq!(
            j.p[(u0, u0)],
            before[(u0, u0)] + s * s * 0.04,
            epsilon = 1e-12
        );
        // The object block follows the plain filter.
        let mut plain = f.clone();
        plain.predict(0.04);
        let (_, _, p12) = j.object_parts(0);
        assert_relative_eq!(p12, *plain.covariance(), epsilon = 1e-15);
    }

    #[test]
    fn innovation_variance_adds_the_camera_term() {
        let pose = Isometry3::identity();
        let f = filter(&pose);
        let j = JointFilter::new(&[&f], &[camera()], &CameraStateConfig::default());
        let a = [0.5, -1.0, 2.0, 0.1, 0.2, -0.3];
        // No camera term: the plain filter's figure.
        let s0 = j.innovation_variance(0, 0, &a, &[0.0; 10], 0.25);
        assert_relative_eq!(s0, f.innovation_variance(&a, 0.25), epsilon = 1e-12);
        // A pure u0 row adds σ_u0².
        let mut h = [0.0; 10];
        h[2] = 1.0;
        let s1 = j.innovation_variance(0, 0, &a, &h, 0.25);
        let sigma = CameraStateConfig::default().initial_sigma[2];
        assert_relative_eq!(s1, s0 + sigma * sigma, epsilon = 1e-12);
        assert!(j.innovation_variance(1, 0, &a, &h, 0.25).is_infinite());
    }

    /// A camera whose principal point is 4 px off: edge measurements of a
    /// known object pull u0 back, and the pose stays put.
    #[test]
    fn edge_updates_recover_a_principal_point_offset() {
        let truth_cam = camera();
        let mut wrong = truth_cam;
        wrong.u0 += 4.0;
        let pose = Isometry3::new(Vector3::new(0.01, 0.0, 0.0), Vector3::new(0.2, 0.1, -0.1));
        // Object pose known well (a tight prior), camera intrinsics uncertain.
        let mut f = filter(&pose);
        f.set_state(
            pose.rotation,
            {
                let mut x = Vector12::zeros();
                x.fixed_rows_mut::<3>(0).copy_from(&pose.translation.vector);
                x
            },
            Matrix12::identity() * 1e-10,
        );
        let config = CameraStateConfig {
            initial_sigma: [5.0, 5.0, 5.0, 5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            ..CameraStateConfig::default()
        };
        let mut j = JointFilter::new(&[&f], &[wrong], &config);
        // Points on a small grid of the object; normals alternate u and v.
        let mut rows = Vec::new();
        for (i, x) in (0..40)
            .map(|i| Point3::new(-0.1 + 0.005 * i as f64, 0.03 * ((i % 3) as f64 - 1.0), 0.04))
            .enumerate()
        {
            let normal = if i % 2 == 0 {
                Vector2::x()
            } else {
                Vector2::y()
            };
            let seen = truth_cam.project(&(pose * x)).unwrap();
            let predicted = wrong.project(&(pose * x)).unwrap();
            let (_, jac) = wrong.project_object_point_jacobian(&pose, &x).unwrap();
            rows.push(EdgeRow {
                camera: 0,
                pose_row: (jac.transpose() * normal).into(),
                camera_row: camera_row(&wrong, &pose, &x, &normal).unwrap(),
                m: normal.dot(&(seen - predicted)),
            });
        }
        let u = j.update_edges(0, &pose, &[wrong], &rows, 0.25);
        assert_eq!(u.applied, rows.len());
        assert_relative_eq!(j.camera(0).u0, truth_cam.u0, epsilon = 0.05);
        assert_relative_eq!(j.camera(0).v0, truth_cam.v0, epsilon = 0.05);
        assert_relative_eq!(
            j.pose(0).translation.vector,
            pose.translation.vector,
            epsilon = 1e-6
        );
        // The camera's uncertainty shrank.
        assert!(j.camera_covariance(0)[(2, 2)] < 0.1);
    }
}
