//! Robust statistics shared by the two robust stages of section 5.3.2.
//!
//! Least median of squares (Rousseeuw): the fit with the smallest median
//! squared residual among fits to random minimal subsets wins. Its residuals
//! give the scale estimate
//!
//! `σ = (1 / Φ⁻¹(0.75)) (1 + 5 / (n − p)) √(med eᵢ²)`,
//!
//! with `n` the number of observations and `p` the number of parameters
//! (Rousseeuw's finite-sample correction; the thesis quotes the same formula),
//! and observations split at the 95 % limit `|eᵢ| ≤ 1.96 σ` into inliers and
//! outliers.
//!
//! The number of random subsets needed so that one is outlier-free with
//! probability `Ψ` when a fraction `ε` is contaminated solves
//! `n log[1 − (1 − ε)^p] = log[1 − Ψ]`.

/// `1 / Φ⁻¹(0.75)`: the consistency factor of the median absolute residual.
pub const MAD_CONSISTENCY: f64 = 1.482_602_218_505_602;

/// The 95 % two-sided limit of the standard normal.
pub const INLIER_LIMIT: f64 = 1.96;

/// Number of random minimal subsets of size `p` needed so that at least one is
/// free of outliers with probability `confidence` at contamination `contamination`.
pub fn trials_needed(p: usize, contamination: f64, confidence: f64) -> usize {
    let good = (1.0 - contamination.clamp(0.0, 0.999)).powi(p as i32);
    if good >= 1.0 {
        return 1;
    }
    let n = (1.0 - confidence.clamp(0.0, 0.999_999)).ln() / (1.0 - good).ln();
    n.ceil().max(1.0) as usize
}

/// Median of `values` (the upper median for even counts); reorders the slice.
/// `None` for an empty slice.
pub fn median_in_place(values: &mut [f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mid = values.len() / 2;
    let (_, m, _) = values.select_nth_unstable_by(mid, f64::total_cmp);
    Some(*m)
}

/// Robust standard deviation from the LMedS median squared residual of `n`
/// observations fitted with `p` parameters. For `n ≤ p` the correction is
/// undefined and the uncorrected estimate is returned.
pub fn lmeds_sigma(median_squared: f64, n: usize, p: usize) -> f64 {
    let correction = if n > p {
        1.0 + 5.0 / (n - p) as f64
    } else {
        1.0
    };
    MAD_CONSISTENCY * correction * median_squared.max(0.0).sqrt()
}

/// Inlier flags for residuals `e` at `|eᵢ| ≤ 1.96 σ`, with a floor on σ so that
/// a perfect fit does not reject the last tenth of a pixel.
pub fn split_inliers(residuals: &[f64], sigma: f64, sigma_floor: f64) -> Vec<bool> {
    let limit = INLIER_LIMIT * sigma.max(sigma_floor);
    residuals.iter().map(|e| e.abs() <= limit).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use rand::{Rng, SeedableRng, rngs::SmallRng};

    #[test]
    fn fifteen_trials_cover_twenty_percent_contamination() {
        // The thesis: 20 % contamination, 99 % confidence, minimal sets of 6.
        assert_eq!(trials_needed(6, 0.2, 0.99), 16);
        assert_eq!(trials_needed(2, 0.0, 0.99), 1);
        assert!(trials_needed(6, 0.5, 0.99) > 200);
    }

    #[test]
    fn consistency_factor_is_inverse_normal_quartile() {
        assert_relative_eq!(
            1.0 / MAD_CONSISTENCY,
            0.674_489_750_196_081_7,
            epsilon = 1e-12
        );
    }

    #[test]
    fn thesis_example_of_the_correction() {
        // σ = 1.48 (1 + 5/9) √med for n = 15, p = 6.
        assert_relative_eq!(
            lmeds_sigma(4.0, 15, 6),
            MAD_CONSISTENCY * (1.0 + 5.0 / 9.0) * 2.0,
            epsilon = 1e-12
        );
    }

    #[test]
    fn sigma_estimate_recovers_gaussian_scale() {
        let mut rng = SmallRng::seed_from_u64(7);
        let sigma = 0.3;
        let n = 20_000;
        let mut sq: Vec<f64> = (0..n)
            .map(|_| {
                // Box-Muller
                let u1: f64 = rng.random_range(1e-12..1.0);
                let u2: f64 = rng.random();
                let g = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
                (sigma * g).powi(2)
            })
            .collect();
        let med = median_in_place(&mut sq).unwrap();
        let est = lmeds_sigma(med, n, 6);
        assert_relative_eq!(est, sigma, max_relative = 0.03);
    }

    #[test]
    fn split_keeps_within_196_sigma() {
        let flags = split_inliers(&[0.0, 1.9, 1.97, -2.5], 1.0, 0.0);
        assert_eq!(flags, vec![true, true, false, false]);
        // The floor keeps everything when the fit is perfect.
        let flags = split_inliers(&[0.0, 0.05], 0.0, 0.1);
        assert_eq!(flags, vec![true, true]);
    }

    #[test]
    fn median_of_empty_is_none() {
        assert_eq!(median_in_place(&mut []), None);
        assert_eq!(median_in_place(&mut [3.0, 1.0, 2.0]), Some(2.0));
    }
}
