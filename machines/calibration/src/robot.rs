//! The robot's world-point covariance blocks (section 4.3.2, "well-separated
//! points").
//!
//! A calibration point is the tool tip `X = F(Theta)`, with `Theta` the 24
//! joint angles and DH parameters of the arm. With independent errors of
//! covariance `S_Theta` the point's covariance is `dF S_Theta dF^T`, the
//! Jacobian `dF = dX/dTheta` coming from [`kinematics::DhTable`]'s
//! `position_jacobian_wrt_dh` (its `theta` column per link is the joint
//! angle's, because the table adds the joint variable to the offset).

use kinematics::{DhParam, DhTable};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// Standard deviations of the arm's kinematic parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct KinematicSigmas {
    /// Joint angles, radians.
    pub joint_angle: f64,
    /// Link twists alpha, radians.
    pub twist: f64,
    /// Link lengths a, metres.
    pub length: f64,
    /// Link offsets d (the thesis's s), metres.
    pub offset: f64,
}

impl Default for KinematicSigmas {
    /// The thesis's values: 0.01 deg for angles, 0.157 mm for lengths.
    fn default() -> Self {
        KinematicSigmas {
            joint_angle: 0.01f64.to_radians(),
            twist: 0.01f64.to_radians(),
            length: 0.157e-3,
            offset: 0.157e-3,
        }
    }
}

impl KinematicSigmas {
    /// Every sigma multiplied by `factor`.
    pub fn scaled(&self, factor: f64) -> Self {
        KinematicSigmas {
            joint_angle: self.joint_angle * factor,
            twist: self.twist * factor,
            length: self.length * factor,
            offset: self.offset * factor,
        }
    }

    /// The sigma of parameter kind `which`.
    pub fn of(&self, which: DhParam) -> f64 {
        match which {
            DhParam::Theta => self.joint_angle,
            DhParam::D => self.offset,
            DhParam::A => self.length,
            DhParam::Alpha => self.twist,
        }
    }
}

/// Covariance of the tool point at joints `q`, or `None` when `q` does not
/// suit the table.
pub fn tip_covariance(
    table: &DhTable,
    q: &[f64],
    sigmas: &KinematicSigmas,
) -> Option<Matrix3<f64>> {
    let j = table.position_jacobian_wrt_dh(q).ok()?;
    let mut cov = Matrix3::zeros();
    for link in 0..table.dof() {
        for which in DhParam::ALL {
            let col: Vector3<f64> = j.column(which.column(link)).into_owned();
            cov += col * col.transpose() * sigmas.of(which).powi(2);
        }
    }
    Some(cov)
}

#[cfg(test)]
mod tests {
    use super::*;
    use kinematics::Puma560;
    use nalgebra::SymmetricEigen;

    #[test]
    fn puma_tip_covariance_is_sub_millimetre_and_positive_definite() {
        let mut table = Puma560::nominal().table;
        table.tool = nalgebra::Isometry3::translation(0.0, 0.0, 0.15);
        let q = [0.3, -0.6, 0.4, 0.2, 0.5, 0.1];
        let cov = tip_covariance(&table, &q, &KinematicSigmas::default()).unwrap();
        let eig = SymmetricEigen::new(cov).eigenvalues;
        assert!(eig.min() > 0.0);
        // The thesis quotes end-effector accuracies of ~0.3 mm.
        let rms = cov.trace().sqrt();
        assert!(rms > 0.1e-3 && rms < 1.0e-3, "rms {rms}");
    }

    #[test]
    fn wrong_joint_count_gives_none() {
        let table = Puma560::nominal().table;
        assert!(tip_covariance(&table, &[0.0; 5], &KinematicSigmas::default()).is_none());
    }
}
