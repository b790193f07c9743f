//! RQ decomposition of a 3x3 matrix, `M = U Q`, with `U` upper triangular
//! with a positive diagonal and `Q` orthogonal.
//!
//! This is the step of section 4.4.2 / appendix A.2.2 that splits `KR` into
//! intrinsics and rotation. We obtain it from nalgebra's QR of the
//! row-reversed transpose: with `E` the exchange matrix, `(E M)^T = Q' U'`
//! gives `M = (E U'^T E)(E Q'^T)`, and `E U'^T E` is upper triangular. The
//! signs are then fixed so that `U` has a positive diagonal — the one sign
//! convention of this crate (positive focal lengths). `det Q` then has the
//! sign of `det M`.

use nalgebra::Matrix3;

/// `(upper, orthogonal)` with `m = upper * orthogonal` and `upper`'s diagonal
/// non-negative.
pub fn rq3(m: &Matrix3<f64>) -> (Matrix3<f64>, Matrix3<f64>) {
    let e = Matrix3::new(0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0);
    let qr = (e * m).transpose().qr();
    let (q1, u1) = (qr.q(), qr.r());
    let mut upper = e * u1.transpose() * e;
    let mut orth = e * q1.transpose();
    for i in 0..3 {
        if upper[(i, i)] < 0.0 {
            // U D and D Q with D = diag(.., -1, ..): the product is unchanged.
            upper.column_mut(i).neg_mut();
            orth.row_mut(i).neg_mut();
        }
    }
    (upper, orth)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Rotation3;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn rq_round_trips(
            fx in 100.0f64..5000.0, fy in 100.0f64..5000.0,
            s in -50.0f64..50.0, u0 in -500.0f64..1500.0, v0 in -500.0f64..1500.0,
            ax in -2.0f64..2.0, ay in -2.0f64..2.0, az in -2.0f64..2.0,
            scale in prop_oneof![0.001f64..10.0, -10.0f64..-0.001],
        ) {
            let k = Matrix3::new(fx, s, u0, 0.0, fy, v0, 0.0, 0.0, 1.0);
            let r = Rotation3::from_scaled_axis(nalgebra::Vector3::new(ax, ay, az)).into_inner();
            let m = k * r * scale;
            let (u, q) = rq3(&m);
            prop_assert!((u * q - m).norm() <= 1e-9 * m.norm());
            prop_assert!((q * q.transpose() - Matrix3::identity()).norm() < 1e-12);
            prop_assert!(u[(1, 0)].abs() < 1e-9 * m.norm() && u[(2, 0)].abs() < 1e-9 * m.norm() && u[(2, 1)].abs() < 1e-9 * m.norm());
            prop_assert!(u[(0, 0)] >= 0.0 && u[(1, 1)] >= 0.0 && u[(2, 2)] >= 0.0);
            if scale > 0.0 {
                // Unique decomposition: we get K and R back.
                let kk = u / u[(2, 2)];
                prop_assert!((kk - k).norm() < 1e-7 * k.norm());
                prop_assert!((q - r).norm() < 1e-9);
            } else {
                prop_assert!(q.determinant() < 0.0);
            }
        }
    }

    #[test]
    fn identity_decomposes_to_itself() {
        let (u, q) = rq3(&Matrix3::identity());
        assert_relative_eq!(u, Matrix3::identity(), epsilon = 1e-15);
        assert_relative_eq!(q, Matrix3::identity(), epsilon = 1e-15);
    }
}
