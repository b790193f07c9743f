//! Gating a measured tip by the innovation covariance (section 4.5.2).
//!
//! The predicted tip `a` has innovation covariance
//! `S_a = J_c S_c J_c^T + J_X S_X J_X^T + S_x` (camera uncertainty, robot
//! uncertainty and the measurement noise). A measurement `m` is accepted when
//! its squared Mahalanobis distance `(m - a)^T S_a^-1 (m - a)` lies inside the
//! chi-square bound for two degrees of freedom.

use nalgebra::{Matrix2, Vector2};

/// The two-degree-of-freedom chi-square quantile for probability `p`:
/// `-2 ln(1 - p)` (exact for two degrees of freedom).
pub fn chi_square_2dof(p: f64) -> f64 {
    -2.0 * (1.0 - p.clamp(0.0, 1.0 - 1e-15)).ln()
}

/// What the gate decided, with the distance that decided it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GateDecision {
    pub accepted: bool,
    /// Squared Mahalanobis distance of the innovation.
    pub distance2: f64,
}

/// Gate `measured` against `predicted` with innovation covariance `s`
/// and bound `chi2`. A covariance that cannot be inverted rejects.
pub fn gate(
    measured: &Vector2<f64>,
    predicted: &Vector2<f64>,
    s: &Matrix2<f64>,
    chi2: f64,
) -> GateDecision {
    let d = measured - predicted;
    match s.cholesky() {
        Some(c) => {
            let distance2 = d.dot(&c.solve(&d));
            GateDecision {
                accepted: distance2.is_finite() && distance2 <= chi2,
                distance2,
            }
        }
        None => GateDecision {
            accepted: false,
            distance2: f64::INFINITY,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chi_square_quantiles() {
        assert!((chi_square_2dof(0.99) - 9.2103).abs() < 1e-3);
        assert!((chi_square_2dof(0.95) - 5.9915).abs() < 1e-3);
    }

    #[test]
    fn accepts_inside_the_ellipse_and_rejects_outside() {
        let s = Matrix2::new(4.0, 0.0, 0.0, 0.25);
        let p = Vector2::new(100.0, 100.0);
        let chi2 = chi_square_2dof(0.99);
        assert!(gate(&Vector2::new(105.0, 100.0), &p, &s, chi2).accepted);
        assert!(!gate(&Vector2::new(100.0, 102.0), &p, &s, chi2).accepted);
        assert!(!gate(&p, &p, &Matrix2::zeros(), chi2).accepted);
    }
}
