//! The profile lines of the cone tool seen from a camera (Figure 4.6).
//!
//! In the camera frame (origin at the optic centre) let `A` be the apex,
//! `B` the centre of the cone's base, `k = (B - A)/|B - A|`, `j = k x A / |k x A|`
//! and `i = j x k`. The outward surface normal along the generator at angle
//! `theta` is `n = cos(psi) (cos(theta) i + sin(theta) j) - sin(psi) k`, with
//! `psi` the half-angle. The generator is a profile line when its tangent
//! plane passes through the optic centre, `n . A = 0`; since `A . j = 0`,
//!
//! `cos(theta_P) = tan(psi) (A . k) / (A . i)`
//!
//! (we derive `tan(psi)` where the thesis prints `cos(psi) sin(psi)`; the two
//! agree to first order in `psi` only). The profile points on the base rim are
//! `P = B + R (cos(theta_P) i +- sin(theta_P) j)`, and the control points
//! `A + zeta (P - A)`, `zeta = 0.20, 0.23, ..., 0.80` (21 of them).

use nalgebra::{Isometry3, Point3};

/// The calibration tool (apex at the tool-frame origin, axis along +z,
/// radius `radius` at `cone_length`): the renderer's own description.
pub use vision::render::ConeTool;

/// Control-point positions along the profile, `zeta = 0.20 + 0.03 k`.
pub fn control_zetas() -> impl Iterator<Item = f64> {
    (0..21).map(|k| 0.20 + 0.03 * k as f64)
}

/// One profile line in camera coordinates: from the apex to the rim point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProfileLine {
    pub apex: Point3<f64>,
    pub rim: Point3<f64>,
}

impl ProfileLine {
    /// The 21 control points, camera frame.
    pub fn control_points(&self) -> Vec<Point3<f64>> {
        control_zetas()
            .map(|z| self.apex + (self.rim - self.apex) * z)
            .collect()
    }
}

/// The two profile lines of `tool` at `camera_from_tool`, or `None` when the
/// camera looks into the cone (no extremal boundary) or sits on its axis.
pub fn profile_lines(
    tool: &ConeTool,
    camera_from_tool: &Isometry3<f64>,
) -> Option<[ProfileLine; 2]> {
    let a = camera_from_tool * Point3::origin();
    let b = camera_from_tool * Point3::new(0.0, 0.0, tool.cone_length);
    let av = a.coords;
    let k = (b - a).normalize();
    let kxa = k.cross(&av);
    if kxa.norm() < 1e-12 {
        return None;
    }
    let j = kxa / kxa.norm();
    let i = j.cross(&k);
    let cos_t = tool.half_angle().tan() * av.dot(&k) / av.dot(&i);
    if cos_t.is_nan() || cos_t.abs() > 1.0 {
        return None;
    }
    let sin_t = (1.0 - cos_t * cos_t).sqrt();
    let rim = |s: f64| -> Point3<f64> { b + (i * cos_t + j * (s * sin_t)) * tool.radius };
    Some([
        ProfileLine {
            apex: a,
            rim: rim(1.0),
        },
        ProfileLine {
            apex: a,
            rim: rim(-1.0),
        },
    ])
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    #[test]
    fn profile_generators_lie_on_the_cone_and_are_tangent_to_the_view() {
        let tool = ConeTool::default();
        let pose = Isometry3::from_parts(
            Translation3::new(0.05, -0.02, 2.0),
            UnitQuaternion::from_euler_angles(1.2, 0.3, -0.4),
        );
        let lines = profile_lines(&tool, &pose).unwrap();
        let inv = pose.inverse();
        for l in &lines {
            // Rim point on the base circle.
            let r = inv * l.rim;
            assert!((r.z - tool.cone_length).abs() < 1e-12);
            assert!(((r.x * r.x + r.y * r.y).sqrt() - tool.radius).abs() < 1e-12);
            // Tangency: nearby generators at the rim bulge to one side only.
            // Equivalently, the surface normal at the rim is perpendicular to
            // the viewing ray.
            let radial = nalgebra::Vector3::new(r.x, r.y, 0.0).normalize();
            let psi = tool.half_angle();
            let n_tool = radial * psi.cos() - nalgebra::Vector3::z() * psi.sin();
            let n_cam = pose.rotation * n_tool;
            assert!(n_cam.dot(&l.rim.coords.normalize()).abs() < 1e-12);
            assert_eq!(l.control_points().len(), 21);
        }
    }

    #[test]
    fn looking_into_the_cone_has_no_profile() {
        let tool = ConeTool::default();
        // Camera on the axis in front of the apex, looking at it.
        let pose =
            Isometry3::from_parts(Translation3::new(0.0, 0.0, 1.0), UnitQuaternion::identity());
        assert!(profile_lines(&tool, &pose).is_none());
        let pose = Isometry3::from_parts(
            Translation3::new(0.0, 0.001, 1.0),
            UnitQuaternion::identity(),
        );
        assert!(profile_lines(&tool, &pose).is_none());
    }
}
