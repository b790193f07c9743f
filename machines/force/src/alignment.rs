//! Master-to-slave frame alignment (thesis section 3.3.1).
//!
//! The master's displacements are expressed in its own frame (x to the
//! operator's right, y away from the operator, z up). Under direct viewing the
//! slave frame is turned about the vertical by a fixed `base_yaw` so that a
//! rightwards push moves the slave rightwards as the operator sees it.
//!
//! When the virtual camera is turned by `R(phi, e, c)` from its starting pose,
//! only `R^-1(phi, 0, 0)` is applied to the slave frame: elevation `e` and
//! cyclotorsion `c` are ignored so that up at the master stays up (along
//! gravity) at the slave. In vectors, a master displacement `d` becomes the
//! slave displacement `Rz(base_yaw + phi) d`.

use nalgebra::{Rotation3, UnitQuaternion, Vector3};

/// The rotation from master axes to slave axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Alignment {
    /// Fixed rotation about the vertical found once at installation (rad).
    pub base_yaw: f64,
    /// The virtual camera's rotation about the vertical, `phi` (rad).
    pub camera_yaw: f64,
}

impl Default for Alignment {
    fn default() -> Self {
        Self {
            base_yaw: 0.0,
            camera_yaw: 0.0,
        }
    }
}

impl Alignment {
    /// Direct viewing with the given installation yaw.
    pub fn direct(base_yaw: f64) -> Self {
        Self {
            base_yaw,
            camera_yaw: 0.0,
        }
    }

    /// The same installation viewed through a camera turned by
    /// `R(phi, elevation, cyclotorsion)`: only `phi` is used.
    pub fn with_camera(self, phi: f64, _elevation: f64, _cyclotorsion: f64) -> Self {
        Self {
            camera_yaw: phi,
            ..self
        }
    }

    /// Master-to-slave rotation `Rz(base_yaw + phi)`.
    pub fn rotation(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.base_yaw + self.camera_yaw)
    }

    /// A master-frame vector in slave axes.
    pub fn to_slave(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.rotation() * v
    }

    /// A slave-frame vector (e.g. a force) in master axes.
    pub fn to_master(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.rotation().inverse() * v
    }
}

/// The orientation of a virtual camera turned by `R(phi, e, c)` from a
/// starting view that looks along the operator's direct line of sight (slave
/// axes after `base_yaw`): yaw `phi` about the vertical, then elevation `e`
/// (looking down by `e`), then cyclotorsion `c` about the optic axis. Columns:
/// the image's right, down, and the optic axis. Used to check alignment.
pub fn camera_axes(base_yaw: f64, phi: f64, elevation: f64, cyclotorsion: f64) -> Rotation3<f64> {
    // Starting camera: right = +x, optic axis = +y (away from the operator), down = -z.
    let start = Rotation3::from_matrix_unchecked(nalgebra::Matrix3::new(
        1.0, 0.0, 0.0, //
        0.0, 0.0, 1.0, //
        0.0, -1.0, 0.0,
    ));
    Rotation3::from_axis_angle(&Vector3::z_axis(), base_yaw + phi)
        * start
        * Rotation3::from_axis_angle(&Vector3::x_axis(), -elevation)
        * Rotation3::from_axis_angle(&Vector3::z_axis(), cyclotorsion)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    #[test]
    fn rightwards_stays_rightwards_and_up_stays_up() {
        let d = PI / 180.0;
        for base in [0.0, 30.0 * d, -120.0 * d] {
            for phi_deg in (-180..=180).step_by(30) {
                for e_deg in [0.0, 30.0, 45.0, 60.0] {
                    for c_deg in [-20.0, 0.0, 20.0] {
                        let phi = f64::from(phi_deg) * d;
                        let a = Alignment::direct(base).with_camera(phi, e_deg * d, c_deg * d);
                        let cam = camera_axes(base, phi, e_deg * d, c_deg * d);
                        let right = cam.matrix().column(0).into_owned();
                        let slave_move = a.to_slave(&Vector3::x());
                        assert!(
                            slave_move.dot(&right) > 0.9,
                            "phi {phi_deg} e {e_deg} c {c_deg}"
                        );
                        // The camera's horizontal right when c = 0 is matched exactly.
                        if c_deg == 0.0 {
                            assert_relative_eq!(slave_move, right, epsilon = 1e-12);
                        }
                        // Gravity stays aligned whatever e and c are.
                        assert_relative_eq!(
                            a.to_slave(&Vector3::z()),
                            Vector3::z(),
                            epsilon = 1e-12
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn force_mapping_is_the_inverse() {
        let a = Alignment::direct(0.4).with_camera(1.1, 0.2, 0.0);
        let v = Vector3::new(0.3, -1.0, 2.0);
        assert_relative_eq!(a.to_master(&a.to_slave(&v)), v, epsilon = 1e-12);
    }
}
