//! The ten-parameter camera of section 4.2 as a plain parameter vector
//! `c = [fx fy u0 v0 ax ay az tx ty tz]`, over [`vision::Camera`].
//!
//! Convention (`vision::camera`): the angle-axis rotates world into camera
//! coordinates, `Xc = R(a) X + t`, `u = fx Xc.x / Xc.z + u0`,
//! `v = fy Xc.y / Xc.z + v0`, positive focal lengths, so
//! `P = K [R | t]` with `K = [[fx, 0, u0], [0, fy, v0], [0, 0, 1]]`.
//! (Appendix A of the thesis writes `K` with `-fx, -fy` and a reversed z axis;
//! we do not.) The optimisers work on vectors, so this module only adapts.

use nalgebra::{Matrix2x3, Point3, SMatrix, SVector, Vector2, Vector3};
use vision::Camera;

/// The ten camera parameters.
pub type CameraVector = SVector<f64, 10>;

/// Points closer to the image plane than this (camera z) do not project.
pub const MIN_DEPTH: f64 = vision::camera::MIN_DEPTH;

/// A projection and its derivatives.
#[derive(Clone, Debug)]
pub struct PinholeProjection {
    pub point: Vector2<f64>,
    /// d(pixel)/d(world point).
    pub d_point: Matrix2x3<f64>,
    /// d(pixel)/d(camera parameters).
    pub d_params: SMatrix<f64, 2, 10>,
}

/// The [`vision::Camera`] for a parameter vector.
pub fn camera(c: &CameraVector) -> Camera {
    Camera::from_params(c)
}

/// The point in camera coordinates.
pub fn to_camera(c: &CameraVector, x: &Vector3<f64>) -> Vector3<f64> {
    camera(c).to_camera(&Point3::from(*x)).coords
}

/// Pixel position of `x`, or `None` when it is not in front of the camera.
pub fn project(c: &CameraVector, x: &Vector3<f64>) -> Option<Vector2<f64>> {
    camera(c).project(&Point3::from(*x)).map(|p| p.coords)
}

/// Projection with analytic derivatives, or `None` behind the camera.
pub fn project_with_jacobians(c: &CameraVector, x: &Vector3<f64>) -> Option<PinholeProjection> {
    camera(c)
        .project_with_jacobians(&Point3::from(*x))
        .map(|p| PinholeProjection {
            point: p.point.coords,
            d_point: p.d_point,
            d_params: p.d_params,
        })
}

/// The 3x4 projection matrix `K [R | t]`.
pub fn projection_matrix(c: &CameraVector) -> SMatrix<f64, 3, 4> {
    camera(c).projection_matrix()
}
