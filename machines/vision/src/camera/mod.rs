//! The 10-parameter pinhole camera of chapter 4 and appendix A.
//!
//! # Model
//!
//! The parameter vector is the thesis's
//! `c = [fx fy u0 v0 ax ay az tx ty tz]` (section 4.2). A world point `X` is
//! taken into the camera frame by the extrinsics and projected by the
//! intrinsics:
//!
//! ```text
//! x_cam = R(a) X + t            (a = [ax ay az] angle-axis, world -> camera)
//! u     = fx * x_cam.x / x_cam.z + u0
//! v     = fy * x_cam.y / x_cam.z + v0
//! ```
//!
//! # Conventions
//!
//! * The camera looks along its **+z** axis; points with `z <= 0` are behind it
//!   and do not project.
//! * Image `u` grows to the right and `v` grows **downwards**, pixel centres at
//!   integer coordinates (pixel `(0, 0)` covers `[-0.5, 0.5]^2`).
//! * Focal lengths are **positive** (in pixels).
//!
//! Appendix A writes `K = [[-fx, 0, u0], [0, -fy, v0], [0, 0, 1]]` (positive
//! `fx, fy` inside the minus signs) with a camera frame in which visible points
//! have negative depth (the ideal image is `x = -X/Z`, section 5.2.2). `P` is
//! homogeneous, so `P` and `-P` are the same camera, and
//! `P_thesis = K_thesis [R_t | t_t] ~ K diag(1, 1, -1) [R_t | t_t]` with the `K`
//! used here: the thesis camera is this one with its z axis reversed
//! (`x_cam = diag(1, 1, -1) x_thesis`, the same `fx, fy, u0, v0`). Reversing one
//! axis flips handedness, so we do not carry the thesis's frame over: this
//! crate fixes the right-handed frame above (x right, y down, z forward) with
//! positive focal lengths. Calibration decomposes `P` straight into this form
//! (RQ with a positive diagonal of `K` and `det R = +1`).
//!
//! ViSP's `cMo` matrices and `px, py, u0, v0` intrinsics use exactly this
//! convention (see [`crate::visp`]).
//!
//! # Jacobians
//!
//! [`Camera::project_with_jacobians`] returns the analytic derivatives of
//! `(u, v)` with respect to the world point and the 10 parameters. The rotation
//! part uses the closed-form derivative of `R(a) X` (see [`crate::so3`]), valid
//! at and near zero angle.
//!
//! [`Camera::project_object_point_jacobian`] gives the derivative for an object
//! point under a pose increment, in the thesis's form (section 5.2.2):
//! `delta = [vx vy vz wx wy wz]` (translation first), with
//! `X_w' = X_a + w x X_a + t + v`, `X_a = R_wo X_o`: the rotation increment is
//! about the object origin, expressed in world axes.
//! [`apply_pose_increment`] applies such an increment exactly.
//!
//! # Camera file
//!
//! The TOML file that calibration writes and tracking reads is described in
//! [`file`](mod@file).

pub mod file;

use crate::so3;
use nalgebra::{
    Isometry3, Matrix2x3, Matrix3, Matrix3x4, Point2, Point3, Rotation3, SMatrix, SVector,
    Translation3, Unit, UnitQuaternion, Vector3,
};
use serde::{Deserialize, Serialize};

pub use file::{CameraEntry, CameraFile, CameraFileError};

/// Points closer to the camera plane than this (metres, along z) do not project.
pub const MIN_DEPTH: f64 = 1e-9;

/// The four intrinsic parameters, in pixels.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Intrinsics {
    pub fx: f64,
    pub fy: f64,
    pub u0: f64,
    pub v0: f64,
}

/// A calibrated pinhole camera: 4 intrinsics and 6 extrinsics (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Camera {
    /// Focal length along u, pixels (positive).
    pub fx: f64,
    /// Focal length along v, pixels (positive).
    pub fy: f64,
    /// Principal point u, pixels.
    pub u0: f64,
    /// Principal point v, pixels.
    pub v0: f64,
    /// Angle-axis of the world -> camera rotation, radians.
    #[serde(with = "vec3_as_array")]
    pub rotation: Vector3<f64>,
    /// World origin in camera coordinates (world -> camera translation).
    #[serde(with = "vec3_as_array")]
    pub translation: Vector3<f64>,
}

/// A projected point with its derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projection {
    /// Image point `(u, v)` in pixels.
    pub point: Point2<f64>,
    /// Depth of the point along the optic axis (camera z).
    pub depth: f64,
    /// `d(u, v) / d(X_world)`.
    pub d_point: Matrix2x3<f64>,
    /// `d(u, v) / d(fx fy u0 v0 ax ay az tx ty tz)`.
    pub d_params: SMatrix<f64, 2, 10>,
}

/// A viewing ray in world coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// The optic centre.
    pub origin: Point3<f64>,
    /// Unit direction, pointing into the scene.
    pub direction: Unit<Vector3<f64>>,
}

impl Ray {
    /// The point at distance `s` along the ray.
    pub fn at(&self, s: f64) -> Point3<f64> {
        self.origin + self.direction.into_inner() * s
    }
}

/// Why a camera could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CameraError {
    #[error(
        "look-at camera is degenerate: eye equals target or up is parallel to the view direction"
    )]
    DegenerateLookAt,
}

impl Camera {
    /// The camera from intrinsics and its `camera_from_world` pose.
    pub fn from_pose(intrinsics: Intrinsics, camera_from_world: &Isometry3<f64>) -> Camera {
        Camera {
            fx: intrinsics.fx,
            fy: intrinsics.fy,
            u0: intrinsics.u0,
            v0: intrinsics.v0,
            rotation: camera_from_world.rotation.scaled_axis(),
            translation: camera_from_world.translation.vector,
        }
    }

    /// A camera at `eye` looking at `target`, with `up` appearing upwards in
    /// the image (towards smaller v).
    pub fn look_at(
        eye: &Point3<f64>,
        target: &Point3<f64>,
        up: &Vector3<f64>,
        fx: f64,
        fy: f64,
        u0: f64,
        v0: f64,
    ) -> Result<Camera, CameraError> {
        let forward = target - eye;
        let z = forward
            .try_normalize(1e-12)
            .ok_or(CameraError::DegenerateLookAt)?;
        let x = z
            .cross(up)
            .try_normalize(1e-9)
            .ok_or(CameraError::DegenerateLookAt)?;
        let y = z.cross(&x);
        // Rows of the world -> camera rotation are the camera axes in world.
        let r = Matrix3::from_rows(&[x.transpose(), y.transpose(), z.transpose()]);
        let rotation = Rotation3::from_matrix_unchecked(r);
        let t = -(rotation * eye.coords);
        let pose = Isometry3::from_parts(
            Translation3::from(t),
            UnitQuaternion::from_rotation_matrix(&rotation),
        );
        Ok(Camera::from_pose(Intrinsics { fx, fy, u0, v0 }, &pose))
    }

    /// The thesis's parameter vector `[fx fy u0 v0 ax ay az tx ty tz]`.
    pub fn params(&self) -> SVector<f64, 10> {
        let a = self.rotation;
        let t = self.translation;
        SVector::<f64, 10>::from_column_slice(&[
            self.fx, self.fy, self.u0, self.v0, a.x, a.y, a.z, t.x, t.y, t.z,
        ])
    }

    /// The camera for a parameter vector (inverse of [`Camera::params`]).
    pub fn from_params(p: &SVector<f64, 10>) -> Camera {
        Camera {
            fx: p[0],
            fy: p[1],
            u0: p[2],
            v0: p[3],
            rotation: Vector3::new(p[4], p[5], p[6]),
            translation: Vector3::new(p[7], p[8], p[9]),
        }
    }

    /// The intrinsics.
    pub fn intrinsics(&self) -> Intrinsics {
        Intrinsics {
            fx: self.fx,
            fy: self.fy,
            u0: self.u0,
            v0: self.v0,
        }
    }

    /// The world -> camera rotation.
    pub fn rotation_matrix(&self) -> Rotation3<f64> {
        so3::rotation(&self.rotation)
    }

    /// The `camera_from_world` pose (`x_cam = pose * X_world`).
    pub fn pose(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::from(self.translation),
            UnitQuaternion::from_scaled_axis(self.rotation),
        )
    }

    /// The `world_from_camera` pose: the camera's placement in the world.
    pub fn world_from_camera(&self) -> Isometry3<f64> {
        self.pose().inverse()
    }

    /// The calibration matrix `K` (positive focal lengths).
    pub fn k_matrix(&self) -> Matrix3<f64> {
        Matrix3::new(self.fx, 0.0, self.u0, 0.0, self.fy, self.v0, 0.0, 0.0, 1.0)
    }

    /// The 3x4 projection matrix `P = K [R | t]`.
    pub fn projection_matrix(&self) -> Matrix3x4<f64> {
        let mut rt = Matrix3x4::zeros();
        rt.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(self.rotation_matrix().matrix());
        rt.set_column(3, &self.translation);
        self.k_matrix() * rt
    }

    /// The optic centre in world coordinates, `-R^T t`.
    pub fn center(&self) -> Point3<f64> {
        Point3::from(-(self.rotation_matrix().inverse() * self.translation))
    }

    /// A world point in camera coordinates.
    pub fn to_camera(&self, x_world: &Point3<f64>) -> Point3<f64> {
        Point3::from(self.rotation_matrix() * x_world.coords + self.translation)
    }

    /// The viewing ray through a pixel.
    pub fn ray(&self, pixel: &Point2<f64>) -> Ray {
        let d_cam = Vector3::new(
            (pixel.x - self.u0) / self.fx,
            (pixel.y - self.v0) / self.fy,
            1.0,
        );
        let d_world = self.rotation_matrix().inverse() * d_cam;
        Ray {
            origin: self.center(),
            direction: Unit::new_normalize(d_world),
        }
    }

    /// Project a point given in camera coordinates; `None` behind the camera.
    pub fn project_camera_point(&self, x_cam: &Point3<f64>) -> Option<Point2<f64>> {
        if x_cam.z <= MIN_DEPTH {
            return None;
        }
        Some(Point2::new(
            self.fx * x_cam.x / x_cam.z + self.u0,
            self.fy * x_cam.y / x_cam.z + self.v0,
        ))
    }

    /// Project a world point; `None` behind the camera.
    pub fn project(&self, x_world: &Point3<f64>) -> Option<Point2<f64>> {
        self.project_camera_point(&self.to_camera(x_world))
    }

    /// `d(u, v)/d(x_cam)` at a camera-frame point in front of the camera.
    fn d_image_d_camera(&self, x_cam: &Point3<f64>) -> Matrix2x3<f64> {
        let iz = 1.0 / x_cam.z;
        Matrix2x3::new(
            self.fx * iz,
            0.0,
            -self.fx * x_cam.x * iz * iz,
            0.0,
            self.fy * iz,
            -self.fy * x_cam.y * iz * iz,
        )
    }

    /// Project a world point with analytic Jacobians; `None` behind the camera.
    pub fn project_with_jacobians(&self, x_world: &Point3<f64>) -> Option<Projection> {
        let r = self.rotation_matrix();
        let x_cam = Point3::from(r * x_world.coords + self.translation);
        let point = self.project_camera_point(&x_cam)?;
        let j_cam = self.d_image_d_camera(&x_cam);
        let d_point = j_cam * r.matrix();
        let d_rot = j_cam * so3::d_rotated_d_angle_axis(&self.rotation, &x_world.coords);
        let mut d_params = SMatrix::<f64, 2, 10>::zeros();
        let (xn, yn) = (x_cam.x / x_cam.z, x_cam.y / x_cam.z);
        d_params[(0, 0)] = xn;
        d_params[(1, 1)] = yn;
        d_params[(0, 2)] = 1.0;
        d_params[(1, 3)] = 1.0;
        d_params.fixed_view_mut::<2, 3>(0, 4).copy_from(&d_rot);
        d_params.fixed_view_mut::<2, 3>(0, 7).copy_from(&j_cam);
        Some(Projection {
            point,
            depth: x_cam.z,
            d_point,
            d_params,
        })
    }

    /// Project an object point under the pose `world_from_object`, with the
    /// derivative with respect to the pose increment `[v; w]` of the module
    /// docs (thesis section 5.2.2). `None` behind the camera.
    pub fn project_object_point_jacobian(
        &self,
        world_from_object: &Isometry3<f64>,
        x_obj: &Point3<f64>,
    ) -> Option<(Point2<f64>, SMatrix<f64, 2, 6>)> {
        let x_a = world_from_object.rotation * x_obj.coords;
        let x_world = Point3::from(x_a + world_from_object.translation.vector);
        let p = self.project_with_jacobians(&x_world)?;
        // d X_w / d[v w] = [I | -[X_a]x]  (the thesis's G matrix).
        let mut g = SMatrix::<f64, 3, 6>::zeros();
        g.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&Matrix3::identity());
        g.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(-so3::skew(&x_a)));
        Some((p.point, p.d_point * g))
    }
}

/// Apply a pose increment `delta = [vx vy vz wx wy wz]` (module docs):
/// rotation `exp(w)` about the object origin in world axes, then translation
/// `v` in world axes. To first order this is `X_w' = X_w + G delta`.
pub fn apply_pose_increment(
    world_from_object: &Isometry3<f64>,
    delta: &SVector<f64, 6>,
) -> Isometry3<f64> {
    let v = Vector3::new(delta[0], delta[1], delta[2]);
    let w = Vector3::new(delta[3], delta[4], delta[5]);
    Isometry3::from_parts(
        Translation3::from(world_from_object.translation.vector + v),
        UnitQuaternion::from_scaled_axis(w) * world_from_object.rotation,
    )
}

/// Serialise a `Vector3` as a plain `[x, y, z]` array.
pub(crate) mod vec3_as_array {
    use nalgebra::Vector3;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(v: &Vector3<f64>, s: S) -> Result<S::Ok, S::Error> {
        [v.x, v.y, v.z].serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vector3<f64>, D::Error> {
        let a = <[f64; 3]>::deserialize(d)?;
        Ok(Vector3::new(a[0], a[1], a[2]))
    }
}

#[cfg(test)]
mod tests;
