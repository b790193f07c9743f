//! The constant-velocity pose filter of section 5.3.3.
//!
//! The state is the 12-vector
//! `x = (t_x, t_y, t_z, a_x, a_y, a_z, ṫ_x, ṫ_y, ṫ_z, ȧ_x, ȧ_y, ȧ_z)`, where `t` is
//! the object origin in the world frame and `a` is a small rotation vector about
//! world-aligned axes through the object origin (frame A of section 5.2.1),
//! measured from a nominal orientation `R₀`: the orientation is `exp(a) R₀`.
//! After every prediction and update the rotation part is folded into `R₀` with
//! the quaternion product of section 5.3.3 and reset to zero, so `a` never
//! grows large and the linear model stays valid.
//!
//! Prediction is equation (5.3) with `F = [I₆ δτ I₆; 0 I₆]` and the discrete
//! white-acceleration process noise
//! `Q = [δτ⁴/4 D, δτ³/2 D; δτ³/2 D, δτ² D]`, `D = diag(σ_t², σ_t², σ_t², σ_a², σ_a², σ_a²)`.
//! Updates are (5.4)-(5.5), either with an absolute pose measurement
//! (`H = [I₆ 0]`) or with a stack of scalar control-point measurements whose
//! rows are the image Jacobians `a_i` of equation (5.2). The innovation
//! covariance is inverted through an SVD pseudo-inverse, as the thesis does,
//! so a rank-deficient measurement set cannot blow the filter up.

use nalgebra::{
    DMatrix, DVector, Isometry3, Matrix6, SMatrix, SVector, Translation3, UnitQuaternion, Vector3,
    Vector6,
};

/// 12×12 matrix of the filter.
pub type Matrix12 = SMatrix<f64, 12, 12>;
/// 12-vector of the filter.
pub type Vector12 = SVector<f64, 12>;

/// Typical sizes of the unmodelled accelerations (the σ's of section 5.3.3).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ProcessNoise {
    /// Translational acceleration, m/s² (thesis: √0.04 mm/frame² at 25 Hz ≈ 0.125 m/s²).
    pub translation: f64,
    /// Angular acceleration, rad/s² (thesis: √5e-6 rad/frame² at 25 Hz ≈ 1.4 rad/s²).
    pub rotation: f64,
}

impl Default for ProcessNoise {
    fn default() -> Self {
        Self {
            translation: 0.125,
            rotation: 1.4,
        }
    }
}

impl ProcessNoise {
    /// The noise for a motion whose accelerations reach `peak` (m/s²): that
    /// translational acceleration (never less than the thesis's), the
    /// thesis's angular one.
    pub fn for_acceleration(peak: f64) -> Self {
        let thesis = Self::default();
        Self {
            translation: peak.max(thesis.translation),
            ..thesis
        }
    }
}

/// Standard deviations of an absolute pose measurement.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PoseNoise {
    /// Per translation component, m (thesis: 1 mm).
    pub translation: f64,
    /// Per rotation-vector component, rad (thesis: 0.1 rad).
    pub rotation: f64,
}

impl Default for PoseNoise {
    fn default() -> Self {
        Self {
            translation: 1e-3,
            rotation: 0.1,
        }
    }
}

/// The 12-state constant-velocity pose filter.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseFilter {
    nominal: UnitQuaternion<f64>,
    x: Vector12,
    p: Matrix12,
    noise: ProcessNoise,
}

/// Rotation vector (angle-axis, world axes) taking `from` to `to`: `to = exp(a) from`.
pub fn rotation_difference(to: &UnitQuaternion<f64>, from: &UnitQuaternion<f64>) -> Vector3<f64> {
    (to * from.inverse()).scaled_axis()
}

/// The transition matrix `F` of section 5.3.3.
pub fn transition(dt: f64) -> Matrix12 {
    let mut f = Matrix12::identity();
    for i in 0..6 {
        f[(i, i + 6)] = dt;
    }
    f
}

/// The process noise `Q` of section 5.3.3.
pub fn process_noise(dt: f64, noise: &ProcessNoise) -> Matrix12 {
    let mut q = Matrix12::zeros();
    for i in 0..6 {
        let s2 = if i < 3 {
            noise.translation.powi(2)
        } else {
            noise.rotation.powi(2)
        };
        q[(i, i)] = dt.powi(4) / 4.0 * s2;
        q[(i, i + 6)] = dt.powi(3) / 2.0 * s2;
        q[(i + 6, i)] = dt.powi(3) / 2.0 * s2;
        q[(i + 6, i + 6)] = dt.powi(2) * s2;
    }
    q
}

impl PoseFilter {
    /// A filter at rest at `pose`, with standard deviations `sigma_pose`
    /// (translation m, rotation rad) and `sigma_velocity` (m/s, rad/s).
    pub fn new(
        pose: &Isometry3<f64>,
        sigma_pose: PoseNoise,
        sigma_velocity: PoseNoise,
        noise: ProcessNoise,
    ) -> Self {
        let mut x = Vector12::zeros();
        x.fixed_rows_mut::<3>(0).copy_from(&pose.translation.vector);
        let mut p = Matrix12::zeros();
        for i in 0..3 {
            p[(i, i)] = sigma_pose.translation.powi(2);
            p[(i + 3, i + 3)] = sigma_pose.rotation.powi(2);
            p[(i + 6, i + 6)] = sigma_velocity.translation.powi(2);
            p[(i + 9, i + 9)] = sigma_velocity.rotation.powi(2);
        }
        Self {
            nominal: pose.rotation,
            x,
            p,
            noise,
        }
    }

    /// The current pose estimate (object to world).
    pub fn pose(&self) -> Isometry3<f64> {
        let rot =
            UnitQuaternion::from_scaled_axis(self.x.fixed_rows::<3>(3).into_owned()) * self.nominal;
        Isometry3::from_parts(
            Translation3::from(self.x.fixed_rows::<3>(0).into_owned()),
            rot,
        )
    }

    /// Linear velocity (m/s) and angular velocity (rad/s, world axes).
    pub fn velocity(&self) -> (Vector3<f64>, Vector3<f64>) {
        (
            self.x.fixed_rows::<3>(6).into_owned(),
            self.x.fixed_rows::<3>(9).into_owned(),
        )
    }

    /// The state vector (rotation part relative to the nominal orientation).
    pub fn state(&self) -> &Vector12 {
        &self.x
    }

    /// The state covariance.
    pub fn covariance(&self) -> &Matrix12 {
        &self.p
    }

    /// The 6×6 covariance of the pose part.
    pub fn pose_covariance(&self) -> Matrix6<f64> {
        self.p.fixed_view::<6, 6>(0, 0).into_owned()
    }

    /// Equation (5.3): `x ← F x`, `P ← F P Fᵀ + Q`, for an interval `dt` seconds.
    pub fn predict(&mut self, dt: f64) {
        let f = transition(dt);
        self.x = f * self.x;
        self.p = f * self.p * f.transpose() + process_noise(dt, &self.noise);
        self.fold_rotation();
    }

    /// Update with an absolute pose measurement of standard deviations `noise`
    /// (`H = [I₆ 0]`). Returns the normalised innovation squared.
    pub fn update_pose(&mut self, measured: &Isometry3<f64>, noise: &PoseNoise) -> f64 {
        let mut z = Vector6::zeros();
        z.fixed_rows_mut::<3>(0)
            .copy_from(&(measured.translation.vector - self.x.fixed_rows::<3>(0)));
        let current = self.pose().rotation;
        z.fixed_rows_mut::<3>(3)
            .copy_from(&rotation_difference(&measured.rotation, &current));
        let mut r = Matrix6::zeros();
        for i in 0..3 {
            r[(i, i)] = noise.translation.powi(2);
            r[(i + 3, i + 3)] = noise.rotation.powi(2);
        }
        let s = self.pose_covariance() + r;
        let s_inv = pseudo_inverse6(&s);
        // W = P Hᵀ S⁻¹ with H = [I 0]: P Hᵀ is the first six columns of P.
        let pht: SMatrix<f64, 12, 6> = self.p.fixed_view::<12, 6>(0, 0).into_owned();
        let w = pht * s_inv;
        self.x += w * z;
        self.p -= w * s * w.transpose();
        self.symmetrise();
        self.fold_rotation();
        (z.transpose() * s_inv * z)[0]
    }

    /// Update with scalar measurements `m_i = a_i δs + w_i` (equation 5.2),
    /// `rows[i] = a_i` with respect to the pose part of the state, each with
    /// variance `variance`. Returns the number of rows used.
    pub fn update_rows(&mut self, rows: &[[f64; 6]], m: &[f64], variance: f64) -> usize {
        let n = rows.len().min(m.len());
        if n == 0 {
            return 0;
        }
        let mut h = DMatrix::<f64>::zeros(n, 12);
        for (i, row) in rows.iter().take(n).enumerate() {
            for j in 0..6 {
                h[(i, j)] = row[j];
            }
        }
        let p = DMatrix::from_column_slice(12, 12, self.p.as_slice());
        let mut s = &h * &p * h.transpose();
        for i in 0..n {
            s[(i, i)] += variance;
        }
        let Ok(s_inv) = s.clone().pseudo_inverse(1e-12) else {
            return 0;
        };
        let w = &p * h.transpose() * s_inv;
        let innovation = DVector::from_column_slice(&m[..n]);
        let dx = &w * innovation;
        let dp = &w * s * w.transpose();
        for i in 0..12 {
            self.x[i] += dx[i];
            for j in 0..12 {
                self.p[(i, j)] -= dp[(i, j)];
            }
        }
        self.symmetrise();
        self.fold_rotation();
        n
    }

    /// Innovation variance `a P aᵀ + r` of one scalar measurement with pose
    /// Jacobian `a` (used for gating, section 5.4.4).
    pub fn innovation_variance(&self, a: &[f64; 6], variance: f64) -> f64 {
        let a = Vector6::from_column_slice(a);
        (a.transpose() * self.pose_covariance() * a)[0] + variance
    }

    /// Replace the pose, keeping velocities and covariance (re-initialisation).
    pub fn set_pose(&mut self, pose: &Isometry3<f64>) {
        self.nominal = pose.rotation;
        self.x
            .fixed_rows_mut::<3>(0)
            .copy_from(&pose.translation.vector);
        self.x.fixed_rows_mut::<3>(3).fill(0.0);
    }

    /// Replace the whole state: nominal orientation, 12-state and covariance
    /// (used by the joint filter of [`crate::camera_states`], which owns the
    /// estimate while camera states are on). The rotation part is folded in.
    pub fn set_state(&mut self, nominal: UnitQuaternion<f64>, x: Vector12, p: Matrix12) {
        self.nominal = nominal;
        self.x = x;
        self.p = p;
        self.symmetrise();
        self.fold_rotation();
    }

    /// The nominal orientation the rotation part of the state is measured from.
    pub fn nominal(&self) -> UnitQuaternion<f64> {
        self.nominal
    }

    /// The process noise.
    pub fn process(&self) -> ProcessNoise {
        self.noise
    }

    fn fold_rotation(&mut self) {
        let a: Vector3<f64> = self.x.fixed_rows::<3>(3).into_owned();
        self.nominal = UnitQuaternion::from_scaled_axis(a) * self.nominal;
        self.nominal.renormalize();
        self.x.fixed_rows_mut::<3>(3).fill(0.0);
    }

    fn symmetrise(&mut self) {
        self.p = (self.p + self.p.transpose()) * 0.5;
    }
}

/// Pseudo-inverse of a symmetric 6×6 matrix through its SVD.
fn pseudo_inverse6(s: &Matrix6<f64>) -> Matrix6<f64> {
    s.pseudo_inverse(1e-15).unwrap_or_else(|_| Matrix6::zeros())
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn at_rest() -> PoseFilter {
        PoseFilter::new(
            &Isometry3::identity(),
            PoseNoise::default(),
            PoseNoise::default(),
            ProcessNoise::default(),
        )
    }

    #[test]
    fn prediction_moves_with_constant_velocity() {
        let mut f = at_rest();
        f.x[6] = 0.1; // 0.1 m/s along x
        f.x[11] = 0.5; // 0.5 rad/s about z
        for _ in 0..10 {
            f.predict(0.04);
        }
        let pose = f.pose();
        assert_relative_eq!(pose.translation.vector.x, 0.04, epsilon = 1e-12);
        assert_relative_eq!(pose.rotation.angle(), 0.2, epsilon = 1e-12);
        assert_relative_eq!(pose.rotation.axis().unwrap().z, 1.0, epsilon = 1e-12);
    }

    #[test]
    fn prediction_grows_covariance_by_fpf_plus_q() {
        let mut f = at_rest();
        let p0 = *f.covariance();
        f.predict(0.04);
        let fm = transition(0.04);
        let expected = fm * p0 * fm.transpose() + process_noise(0.04, &ProcessNoise::default());
        assert_relative_eq!(*f.covariance(), expected, epsilon = 1e-15);
    }

    #[test]
    fn process_noise_matches_thesis_per_frame_figures() {
        // σ_t² = 0.04 mm² frame⁻⁴ with a frame of 40 ms.
        let q = process_noise(0.04, &ProcessNoise::default());
        let per_frame_var = q[(6, 6)] / 0.04f64.powi(2) * 0.04f64.powi(4) * 1e6;
        assert_relative_eq!(per_frame_var, 0.0400, epsilon = 1e-3);
        let rot_var = q[(9, 9)] / 0.04f64.powi(2) * 0.04f64.powi(4);
        assert_relative_eq!(rot_var, 5e-6, max_relative = 0.03);
        assert_relative_eq!(q[(0, 6)], q[(6, 0)]);
    }

    #[test]
    fn pose_updates_learn_velocity() {
        let mut f = at_rest();
        let dt = 0.04;
        for k in 1..=60 {
            f.predict(dt);
            let t = k as f64 * dt;
            let meas = Isometry3::new(
                Vector3::new(0.05 * t, 0.0, 0.0),
                Vector3::new(0.0, 0.0, 0.3 * t),
            );
            f.update_pose(
                &meas,
                &PoseNoise {
                    translation: 1e-4,
                    rotation: 1e-3,
                },
            );
        }
        let (v, w) = f.velocity();
        assert_relative_eq!(v.x, 0.05, epsilon = 2e-3);
        assert_relative_eq!(w.z, 0.3, epsilon = 2e-2);
    }

    #[test]
    fn row_updates_equal_pose_update_for_identity_rows() {
        let mut a = at_rest();
        let mut b = at_rest();
        let meas = Isometry3::new(
            Vector3::new(1e-3, -2e-3, 5e-4),
            Vector3::new(0.01, 0.0, -0.02),
        );
        let noise = PoseNoise {
            translation: 1e-3,
            rotation: 1e-2,
        };
        a.update_pose(&meas, &noise);
        // Six rows, scaled so every row has the same variance.
        let mut rows = Vec::new();
        let mut m = Vec::new();
        let z = [1e-3, -2e-3, 5e-4, 0.01, 0.0, -0.02];
        for i in 0..6 {
            let scale = if i < 3 {
                1.0 / noise.translation
            } else {
                1.0 / noise.rotation
            };
            let mut row = [0.0; 6];
            row[i] = scale;
            rows.push(row);
            m.push(z[i] * scale);
        }
        b.update_rows(&rows, &m, 1.0);
        assert_relative_eq!(
            a.pose().translation.vector,
            b.pose().translation.vector,
            epsilon = 1e-9
        );
        assert_relative_eq!(a.pose().rotation, b.pose().rotation, epsilon = 1e-5);
    }

    #[test]
    fn innovation_variance_adds_measurement_variance() {
        let f = at_rest();
        let a = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        assert_relative_eq!(f.innovation_variance(&a, 2.0), 2.0 + 1e-6, epsilon = 1e-15);
    }
}
