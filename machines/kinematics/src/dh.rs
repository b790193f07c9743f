//! Serial chains as standard Denavit-Hartenberg tables.
//!
//! Link `i` moves frame `i-1` to frame `i` by
//! `A_i = Rz(theta_i + q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)` (standard, "distal"
//! convention as in Craig's and Corke's texts). The chain's tool pose is
//! `base * A_1 ... A_n * tool`.
//!
//! Derivatives used by calibration (thesis section 4.3.2) are analytic, from
//! the screw each parameter generates, for the tool point `p`:
//!
//! | parameter | d p / d parameter |
//! |---|---|
//! | `theta_i` (and `q_i`) | `z_{i-1} x (p - o_{i-1})` |
//! | `d_i` | `z_{i-1}` |
//! | `a_i` | `x_i` |
//! | `alpha_i` | `x_i x (p - o_i)` |

use nalgebra::{Isometry3, Matrix3xX, Matrix6xX, Point3, Translation3, UnitQuaternion, Vector3};

use crate::KinematicsError;

/// One link of a standard DH table. Angles in radians, lengths in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DhLink {
    /// Joint-angle offset added to the joint variable.
    pub theta: f64,
    /// Offset along the previous z axis.
    pub d: f64,
    /// Length along the new x axis.
    pub a: f64,
    /// Twist about the new x axis.
    pub alpha: f64,
}

impl DhLink {
    /// A revolute link with zero joint offset.
    pub const fn new(d: f64, a: f64, alpha: f64) -> Self {
        Self {
            theta: 0.0,
            d,
            a,
            alpha,
        }
    }

    /// The link transform `A_i` for joint value `q`.
    pub fn transform(&self, q: f64) -> Isometry3<f64> {
        let theta = self.theta + q;
        let (s, c) = theta.sin_cos();
        let rotation = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), self.alpha);
        Isometry3::from_parts(Translation3::new(self.a * c, self.a * s, self.d), rotation)
    }
}

/// Which DH parameter of a link; the column order in the DH Jacobians.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DhParam {
    Theta = 0,
    D = 1,
    A = 2,
    Alpha = 3,
}

impl DhParam {
    /// All four, in column order.
    pub const ALL: [DhParam; 4] = [DhParam::Theta, DhParam::D, DhParam::A, DhParam::Alpha];

    /// Column of parameter `self` of link `link` in a DH Jacobian.
    pub fn column(self, link: usize) -> usize {
        4 * link + self as usize
    }
}

/// A serial chain: its links, where it is mounted and where its tool point is.
#[derive(Debug, Clone, PartialEq)]
pub struct DhTable {
    pub links: Vec<DhLink>,
    /// World pose of frame 0.
    pub base: Isometry3<f64>,
    /// Tool frame in the last link's frame.
    pub tool: Isometry3<f64>,
}

impl DhTable {
    /// A table mounted at the world origin with no tool offset.
    pub fn new(links: Vec<DhLink>) -> Self {
        Self {
            links,
            base: Isometry3::identity(),
            tool: Isometry3::identity(),
        }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.links.len()
    }

    /// A parameter's value.
    pub fn param(&self, link: usize, which: DhParam) -> f64 {
        let l = &self.links[link];
        match which {
            DhParam::Theta => l.theta,
            DhParam::D => l.d,
            DhParam::A => l.a,
            DhParam::Alpha => l.alpha,
        }
    }

    /// A mutable reference to a parameter.
    pub fn param_mut(&mut self, link: usize, which: DhParam) -> &mut f64 {
        let l = &mut self.links[link];
        match which {
            DhParam::Theta => &mut l.theta,
            DhParam::D => &mut l.d,
            DhParam::A => &mut l.a,
            DhParam::Alpha => &mut l.alpha,
        }
    }

    fn check(&self, q: &[f64]) -> Result<(), KinematicsError> {
        if q.len() != self.dof() {
            return Err(KinematicsError::JointCount {
                expected: self.dof(),
                got: q.len(),
            });
        }
        if q.iter().any(|v| !v.is_finite()) {
            return Err(KinematicsError::NotFinite {
                what: "joint vector",
            });
        }
        Ok(())
    }

    /// World poses of frames `0..=n` (frame 0 is the base; the tool is not included).
    pub fn frames(&self, q: &[f64]) -> Result<Vec<Isometry3<f64>>, KinematicsError> {
        self.check(q)?;
        let mut out = Vec::with_capacity(self.dof() + 1);
        let mut t = self.base;
        out.push(t);
        for (link, &qi) in self.links.iter().zip(q) {
            t *= link.transform(qi);
            out.push(t);
        }
        Ok(out)
    }

    /// World pose of the tool frame.
    pub fn forward(&self, q: &[f64]) -> Result<Isometry3<f64>, KinematicsError> {
        self.check(q)?;
        let mut t = self.base;
        for (link, &qi) in self.links.iter().zip(q) {
            t *= link.transform(qi);
        }
        Ok(t * self.tool)
    }

    /// Geometric Jacobian at the tool point in world axes: rows 0-2 map joint
    /// rates to the tool point's linear velocity, rows 3-5 to angular velocity.
    pub fn jacobian(&self, q: &[f64]) -> Result<Matrix6xX<f64>, KinematicsError> {
        let frames = self.frames(q)?;
        let p = (frames[self.dof()] * self.tool).translation.vector;
        let mut j = Matrix6xX::zeros(self.dof());
        for (i, frame) in frames.iter().enumerate().take(self.dof()) {
            let z = frame.rotation * Vector3::z();
            let o = frame.translation.vector;
            j.fixed_view_mut::<3, 1>(0, i).copy_from(&z.cross(&(p - o)));
            j.fixed_view_mut::<3, 1>(3, i).copy_from(&z);
        }
        Ok(j)
    }

    /// Derivative of the tool position with respect to every DH parameter,
    /// 3 x 4n, columns ordered by [`DhParam::column`].
    pub fn position_jacobian_wrt_dh(&self, q: &[f64]) -> Result<Matrix3xX<f64>, KinematicsError> {
        let full = self.pose_jacobian_wrt_dh(q)?;
        Ok(full.fixed_rows::<3>(0).into_owned())
    }

    /// Derivative of the tool pose with respect to every DH parameter, 6 x 4n:
    /// rows 0-2 the tool point's displacement, rows 3-5 the small rotation
    /// (world axes), columns ordered by [`DhParam::column`].
    pub fn pose_jacobian_wrt_dh(&self, q: &[f64]) -> Result<Matrix6xX<f64>, KinematicsError> {
        let frames = self.frames(q)?;
        let p = (frames[self.dof()] * self.tool).translation.vector;
        let mut j = Matrix6xX::zeros(4 * self.dof());
        for i in 0..self.dof() {
            let prev = &frames[i];
            let next = &frames[i + 1];
            let z = prev.rotation * Vector3::z();
            let x = next.rotation * Vector3::x();
            let o_prev = prev.translation.vector;
            let o_next = next.translation.vector;
            let cols = [
                (DhParam::Theta, z.cross(&(p - o_prev)), z),
                (DhParam::D, z, Vector3::zeros()),
                (DhParam::A, x, Vector3::zeros()),
                (DhParam::Alpha, x.cross(&(p - o_next)), x),
            ];
            for (which, lin, ang) in cols {
                let c = which.column(i);
                j.fixed_view_mut::<3, 1>(0, c).copy_from(&lin);
                j.fixed_view_mut::<3, 1>(3, c).copy_from(&ang);
            }
        }
        Ok(j)
    }

    /// World position of the tool point.
    pub fn tool_position(&self, q: &[f64]) -> Result<Point3<f64>, KinematicsError> {
        Ok(Point3::from(self.forward(q)?.translation.vector))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn planar_two_link() -> DhTable {
        DhTable::new(vec![DhLink::new(0.0, 1.0, 0.0), DhLink::new(0.0, 0.5, 0.0)])
    }

    #[test]
    fn planar_chain_matches_hand_computation() {
        let t = planar_two_link();
        let q = [0.3, -0.7];
        let p = t.forward(&q).unwrap().translation.vector;
        assert_relative_eq!(p.x, 0.3f64.cos() + 0.5 * (-0.4f64).cos(), epsilon = 1e-12);
        assert_relative_eq!(p.y, 0.3f64.sin() + 0.5 * (-0.4f64).sin(), epsilon = 1e-12);
        assert_relative_eq!(p.z, 0.0, epsilon = 1e-12);
    }

    #[test]
    fn wrong_joint_count_is_an_error() {
        let t = planar_two_link();
        assert_eq!(
            t.forward(&[0.0]),
            Err(KinematicsError::JointCount {
                expected: 2,
                got: 1
            })
        );
        assert_eq!(
            t.jacobian(&[0.0, f64::NAN]).unwrap_err(),
            KinematicsError::NotFinite {
                what: "joint vector"
            }
        );
    }
}
