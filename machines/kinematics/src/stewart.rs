//! The 6-DoF parallel master (a Stewart platform).
//!
//! The Oxford master is a Stewart-like mechanism whose legs are driven by
//! limited-angle torque motors (thesis section 3.2); here each leg is modelled
//! by its length, the quantity its encoder determines, and its actuator effort
//! is the force along the leg. A real driver maps both through its crank.
//!
//! # Geometry ([`StewartGeometry::master`])
//!
//! Base joints `b_i` lie on a circle of radius 0.15 m in the base plane, in
//! pairs at 0, 120 and 240 degrees +/- 15 degrees; platform joints `p_i` lie on
//! a circle of radius 0.08 m in the platform plane, in pairs at 60, 180 and
//! 300 degrees +/- 10 degrees; leg `i` joins `b_i` to `p_i` so the legs zig-zag.
//! The platform centre (the joystick's reference point) sits 0.20 m above the
//! base centre at the home pose. The thesis's working volume is a vertical
//! cylinder of radius 50 mm and length 120 mm centred on home, with +/-30
//! degrees of roll, pitch and yaw.
//!
//! # Kinematics
//!
//! Inverse: `l_i = |p + R p_i - b_i|`. Forward: Newton's method on
//! `l(x) - L = 0` over the pose `x`, updating `p += dp`, `R = exp(dw) R`, with
//! the Jacobian rows `[n_i^T, ((R p_i) x n_i)^T]` (`n_i` the unit leg vector).
//! The same matrix `J` maps leg forces to the platform wrench, `w = J^T f`,
//! so the actuator efforts for a wanted wrench solve `J^T f = w`.

use std::f64::consts::PI;

use nalgebra::{Isometry3, Matrix6, Point3, Translation3, UnitQuaternion, Vector3, Vector6};

use crate::KinematicsError;

/// Joint positions of a 6-6 Stewart platform.
#[derive(Debug, Clone, PartialEq)]
pub struct StewartGeometry {
    /// Base joints in the base frame.
    pub base: [Point3<f64>; 6],
    /// Platform joints in the platform frame.
    pub platform: [Point3<f64>; 6],
    /// Home pose of the platform in the base frame.
    pub home: Isometry3<f64>,
}

impl StewartGeometry {
    /// The master of the module docs.
    pub fn master() -> Self {
        Self::symmetric(0.15, 15.0, 0.08, 10.0, 0.20)
    }

    /// A symmetric 6-6 platform: joint circle radii (m), half-separations of
    /// each joint pair (degrees) and the home height (m).
    pub fn symmetric(
        base_radius: f64,
        base_half_deg: f64,
        platform_radius: f64,
        platform_half_deg: f64,
        height: f64,
    ) -> Self {
        let d = PI / 180.0;
        let on_circle =
            |r: f64, deg: f64| Point3::new(r * (deg * d).cos(), r * (deg * d).sin(), 0.0);
        let mut base = [Point3::origin(); 6];
        let mut platform = [Point3::origin(); 6];
        for k in 0..3 {
            let c = 120.0 * k as f64;
            base[2 * k] = on_circle(base_radius, c + base_half_deg);
            base[2 * k + 1] = on_circle(base_radius, c + 120.0 - base_half_deg);
            platform[2 * k] = on_circle(platform_radius, c + 60.0 - platform_half_deg);
            platform[2 * k + 1] = on_circle(platform_radius, c + 60.0 + platform_half_deg);
        }
        Self {
            base,
            platform,
            home: Isometry3::translation(0.0, 0.0, height),
        }
    }
}

/// Outcome of one forward-kinematics solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForwardReport {
    /// The platform pose found.
    pub pose: Isometry3<f64>,
    /// Newton steps taken.
    pub iterations: usize,
    /// Largest leg-length error at `pose` (m).
    pub residual: f64,
    /// Whether `residual` reached the tolerance.
    pub converged: bool,
}

/// A Stewart platform with solver settings.
#[derive(Debug, Clone, PartialEq)]
pub struct StewartPlatform {
    pub geometry: StewartGeometry,
    /// Leg-length tolerance of the forward solve (m).
    pub tolerance: f64,
    /// Newton step limit.
    pub max_iterations: usize,
}

impl Default for StewartPlatform {
    fn default() -> Self {
        Self::new(StewartGeometry::master())
    }
}

impl StewartPlatform {
    /// Tolerance 1e-10 m, at most 20 steps.
    pub fn new(geometry: StewartGeometry) -> Self {
        Self {
            geometry,
            tolerance: 1e-10,
            max_iterations: 20,
        }
    }

    /// The home pose.
    pub fn home(&self) -> Isometry3<f64> {
        self.geometry.home
    }

    fn leg_vectors(&self, pose: &Isometry3<f64>) -> [Vector3<f64>; 6] {
        let g = &self.geometry;
        std::array::from_fn(|i| (pose * g.platform[i]) - g.base[i])
    }

    /// Inverse kinematics: leg lengths for a platform pose.
    pub fn leg_lengths(&self, pose: &Isometry3<f64>) -> Vector6<f64> {
        let v = self.leg_vectors(pose);
        Vector6::from_fn(|i, _| v[i].norm())
    }

    /// The inverse Jacobian: leg rates = `J` * (linear velocity, angular velocity).
    pub fn jacobian(&self, pose: &Isometry3<f64>) -> Matrix6<f64> {
        let v = self.leg_vectors(pose);
        let mut j = Matrix6::zeros();
        for (i, vi) in v.iter().enumerate() {
            let n = vi.normalize();
            let arm = pose.rotation * self.geometry.platform[i].coords;
            let m = arm.cross(&n);
            for c in 0..3 {
                j[(i, c)] = n[c];
                j[(i, c + 3)] = m[c];
            }
        }
        j
    }

    /// Actuator efforts (leg forces, N) that put the wrench `(force, torque)`
    /// (world axes, about the platform centre) on the platform: solves `J^T f = w`.
    pub fn actuator_forces(
        &self,
        pose: &Isometry3<f64>,
        wrench: &Vector6<f64>,
    ) -> Result<Vector6<f64>, KinematicsError> {
        let jt = self.jacobian(pose).transpose();
        jt.lu().solve(wrench).ok_or(KinematicsError::Singular {
            what: "stewart jacobian",
        })
    }

    /// The platform wrench that leg forces `f` produce: `J^T f`.
    pub fn wrench_from_forces(&self, pose: &Isometry3<f64>, f: &Vector6<f64>) -> Vector6<f64> {
        self.jacobian(pose).transpose() * f
    }

    /// Forward kinematics by Newton iteration from `start` (warm start: the
    /// previous cycle's pose).
    pub fn forward(
        &self,
        legs: &Vector6<f64>,
        start: &Isometry3<f64>,
    ) -> Result<ForwardReport, KinematicsError> {
        if legs.iter().any(|l| !l.is_finite() || *l <= 0.0) {
            return Err(KinematicsError::NotFinite {
                what: "leg lengths (finite and positive)",
            });
        }
        let mut pose = *start;
        let mut iterations = 0;
        loop {
            let r = self.leg_lengths(&pose) - legs;
            let residual = r.amax();
            if residual <= self.tolerance || iterations >= self.max_iterations {
                return Ok(ForwardReport {
                    pose,
                    iterations,
                    residual,
                    converged: residual <= self.tolerance,
                });
            }
            let step = self
                .jacobian(&pose)
                .lu()
                .solve(&(-r))
                .ok_or(KinematicsError::Singular {
                    what: "stewart jacobian",
                })?;
            let dp = Vector3::new(step[0], step[1], step[2]);
            let dw = Vector3::new(step[3], step[4], step[5]);
            pose = Isometry3::from_parts(
                Translation3::from(pose.translation.vector + dp),
                UnitQuaternion::from_scaled_axis(dw) * pose.rotation,
            );
            iterations += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn home_legs_are_equal_and_forward_recovers_home() {
        let s = StewartPlatform::default();
        let l = s.leg_lengths(&s.home());
        for i in 1..6 {
            assert_relative_eq!(l[i], l[0], epsilon = 1e-12);
        }
        let start = Isometry3::translation(0.01, -0.02, 0.19);
        let rep = s.forward(&l, &start).unwrap();
        assert!(rep.converged);
        assert_relative_eq!(
            rep.pose.translation.vector,
            s.home().translation.vector,
            epsilon = 1e-9
        );
    }

    #[test]
    fn actuator_forces_reproduce_the_wrench() {
        let s = StewartPlatform::default();
        let pose = Isometry3::from_parts(
            Translation3::new(0.02, 0.01, 0.23),
            UnitQuaternion::from_euler_angles(0.2, -0.1, 0.3),
        );
        let w = Vector6::new(1.0, -2.0, 3.0, 0.1, 0.2, -0.3);
        let f = s.actuator_forces(&pose, &w).unwrap();
        assert_relative_eq!(s.wrench_from_forces(&pose, &f), w, epsilon = 1e-9);
    }

    #[test]
    fn bad_leg_readings_are_errors() {
        let s = StewartPlatform::default();
        let mut l = s.leg_lengths(&s.home());
        l[2] = f64::NAN;
        assert!(s.forward(&l, &s.home()).is_err());
    }
}
