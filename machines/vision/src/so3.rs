//! Angle-axis rotations and their derivatives.
//!
//! A rotation is stored as the 3-vector `a = theta * axis` (the thesis's
//! angle-axis form, section 4.2). The derivative of a rotated vector with
//! respect to `a` uses the left Jacobian of SO(3):
//!
//! `R(a + da) ~ exp([J_l(a) da]x) R(a)`, so `d(R(a) X)/da = -[R(a) X]x J_l(a)`,
//! with `J_l(a) = I + (1 - cos t)/t^2 [a]x + (t - sin t)/t^3 [a]x^2`.
//! Near `t = 0` the two coefficients are evaluated from their Taylor series,
//! so the derivative is exact to rounding at and around the identity.

use nalgebra::{Matrix3, Rotation3, Vector3};

/// Below this angle (radians) the Jacobian coefficients use Taylor series.
const SMALL_ANGLE: f64 = 1e-4;

/// The cross-product matrix: `skew(a) * b == a.cross(&b)`.
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// The rotation for an angle-axis vector (identity at zero).
pub fn rotation(a: &Vector3<f64>) -> Rotation3<f64> {
    Rotation3::new(*a)
}

/// The angle-axis vector of a rotation, angle in `[0, pi]`.
pub fn angle_axis(r: &Rotation3<f64>) -> Vector3<f64> {
    r.scaled_axis()
}

/// The left Jacobian `J_l(a)` of SO(3) (see the module docs).
pub fn left_jacobian(a: &Vector3<f64>) -> Matrix3<f64> {
    let (c1, c2) = jacobian_coefficients(a.norm(), a.norm() < SMALL_ANGLE);
    let k = skew(a);
    Matrix3::identity() + k * c1 + k * k * c2
}

/// `(1 - cos t)/t^2` and `(t - sin t)/t^3`, from the series when `series`.
fn jacobian_coefficients(t: f64, series: bool) -> (f64, f64) {
    let t2 = t * t;
    if series {
        (
            0.5 - t2 / 24.0 + t2 * t2 / 720.0,
            1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0,
        )
    } else {
        ((1.0 - t.cos()) / t2, (t - t.sin()) / (t2 * t))
    }
}

/// `d(R(a) x)/da`, a 3x3 matrix (see the module docs).
pub fn d_rotated_d_angle_axis(a: &Vector3<f64>, x: &Vector3<f64>) -> Matrix3<f64> {
    let rx = rotation(a) * x;
    -skew(&rx) * left_jacobian(a)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn numeric(a: &Vector3<f64>, x: &Vector3<f64>) -> Matrix3<f64> {
        let h = 1e-6;
        let mut j = Matrix3::zeros();
        for k in 0..3 {
            let mut ap = *a;
            let mut am = *a;
            ap[k] += h;
            am[k] -= h;
            let d = (rotation(&ap) * x - rotation(&am) * x) / (2.0 * h);
            j.set_column(k, &d);
        }
        j
    }

    #[test]
    fn skew_is_cross_product() {
        let a = Vector3::new(0.3, -1.2, 2.0);
        let b = Vector3::new(-0.7, 0.1, 0.4);
        assert_relative_eq!(skew(&a) * b, a.cross(&b), epsilon = 1e-15);
    }

    #[test]
    fn derivative_matches_finite_differences_at_various_angles() {
        let x = Vector3::new(0.4, -0.2, 1.3);
        for a in [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(1e-7, -2e-7, 5e-8),
            Vector3::new(3e-5, 1e-5, -2e-5),
            Vector3::new(0.3, -0.1, 0.2),
            Vector3::new(1.0, 2.0, -0.5),
            Vector3::new(0.0, 3.0, 0.0),
        ] {
            let analytic = d_rotated_d_angle_axis(&a, &x);
            assert_relative_eq!(analytic, numeric(&a, &x), epsilon = 1e-7);
        }
    }

    #[test]
    fn taylor_branch_is_continuous() {
        let (s1, s2) = jacobian_coefficients(SMALL_ANGLE, true);
        let (c1, c2) = jacobian_coefficients(SMALL_ANGLE, false);
        // The closed form loses ~1e-8 relative precision to cancellation here.
        assert_relative_eq!(s1, c1, max_relative = 1e-7);
        assert_relative_eq!(s2, c2, max_relative = 1e-3);
    }

    #[test]
    fn angle_axis_round_trip() {
        let a = Vector3::new(0.5, -1.0, 0.25);
        assert_relative_eq!(angle_axis(&rotation(&a)), a, epsilon = 1e-12);
    }
}
