//! Robust collinearity (section 5.3.2, Figure 5.5).
//!
//! The edge locations found for the control points of one model line must lie
//! on one image line. Pairs of locations define candidate lines; the pair
//! whose line has the least median squared perpendicular distance wins
//! (LMedS with `p = 2`), its residuals give σ, and locations farther than
//! 1.96 σ from it are outliers ("siren" edges from shadows, other objects or
//! other edges of the object itself).
//!
//! With few points every pair is tried; beyond `max_trials` pairs, random
//! pairs are drawn from the caller's generator, so runs are reproducible.

use crate::robust::{lmeds_sigma, median_in_place, split_inliers};
use nalgebra::{Point2, Vector2};
use rand::Rng;

/// Settings of the collinearity check.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CollinearityConfig {
    /// Most candidate pairs tried per line.
    pub max_trials: usize,
    /// Floor on σ in pixels, so an exact fit keeps points a fraction of a pixel off.
    pub sigma_floor: f64,
}

impl Default for CollinearityConfig {
    fn default() -> Self {
        Self {
            // Pairs are minimal sets of 2: at 30 % contamination 7 random
            // pairs find a clean one with 99 % probability (robust::trials_needed).
            max_trials: 10,
            sigma_floor: 0.4,
        }
    }
}

/// Result of the check on one line.
#[derive(Clone, Debug, PartialEq)]
pub struct LineFit {
    /// One flag per input point.
    pub inliers: Vec<bool>,
    /// Robust scale of the perpendicular distances, pixels.
    pub sigma: f64,
    /// Unit normal of the winning image line (zero if fewer than 3 points).
    pub normal: Vector2<f64>,
}

/// Classify `points` (edge locations of one model line) as inliers or outliers
/// of the best line through a pair of them. Fewer than three points carry no
/// collinearity constraint and are all kept.
pub fn robust_line(
    points: &[Point2<f64>],
    config: &CollinearityConfig,
    rng: &mut impl Rng,
) -> LineFit {
    let n = points.len();
    if n < 3 {
        return LineFit {
            inliers: vec![true; n],
            sigma: 0.0,
            normal: Vector2::zeros(),
        };
    }
    let pairs = n * (n - 1) / 2;
    let mut best: Option<(f64, usize, usize)> = None;
    let mut scratch = vec![0.0; n];
    let mut consider = |i: usize, j: usize, best: &mut Option<(f64, usize, usize)>| {
        let Some(normal) = line_normal(&points[i], &points[j]) else {
            return;
        };
        for (s, p) in scratch.iter_mut().zip(points) {
            *s = normal.dot(&(p - points[i])).powi(2);
        }
        if let Some(med) = median_in_place(&mut scratch)
            && best.is_none_or(|(b, _, _)| med < b)
        {
            *best = Some((med, i, j));
        }
    };
    if pairs <= config.max_trials {
        for i in 0..n {
            for j in i + 1..n {
                consider(i, j, &mut best);
            }
        }
    } else {
        for _ in 0..config.max_trials {
            let i = rng.random_range(0..n);
            let mut j = rng.random_range(0..n - 1);
            if j >= i {
                j += 1;
            }
            consider(i, j, &mut best);
        }
    }
    let Some((med, i, j)) = best else {
        // All points coincide: they are trivially collinear.
        return LineFit {
            inliers: vec![true; n],
            sigma: 0.0,
            normal: Vector2::zeros(),
        };
    };
    let normal = line_normal(&points[i], &points[j]).unwrap_or_else(Vector2::zeros);
    let residuals: Vec<f64> = points
        .iter()
        .map(|p| normal.dot(&(p - points[i])))
        .collect();
    let sigma = lmeds_sigma(med, n, 2);
    LineFit {
        inliers: split_inliers(&residuals, sigma, config.sigma_floor),
        sigma,
        normal,
    }
}

fn line_normal(a: &Point2<f64>, b: &Point2<f64>) -> Option<Vector2<f64>> {
    let d = b - a;
    let len = d.norm();
    (len > 1e-9).then(|| Vector2::new(-d.y, d.x) / len)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{SeedableRng, rngs::SmallRng};

    #[test]
    fn siren_edge_is_rejected() {
        // Seven control points: five on the line y = 0.5 x + 3, one siren 6 px off.
        let mut pts: Vec<Point2<f64>> = (0..6)
            .map(|k| {
                let x = 10.0 * k as f64;
                Point2::new(x, 0.5 * x + 3.0 + if k % 2 == 0 { 0.1 } else { -0.1 })
            })
            .collect();
        pts.push(Point2::new(70.0, 0.5 * 70.0 + 3.0 + 6.0));
        let mut rng = SmallRng::seed_from_u64(1);
        let fit = robust_line(&pts, &CollinearityConfig::default(), &mut rng);
        assert_eq!(fit.inliers, vec![true, true, true, true, true, true, false]);
    }

    #[test]
    fn short_lines_are_kept() {
        let mut rng = SmallRng::seed_from_u64(1);
        let pts = [Point2::new(0.0, 0.0), Point2::new(5.0, 9.0)];
        let fit = robust_line(&pts, &CollinearityConfig::default(), &mut rng);
        assert_eq!(fit.inliers, vec![true, true]);
    }

    #[test]
    fn random_pairs_used_on_long_lines() {
        let mut pts: Vec<Point2<f64>> = (0..40).map(|k| Point2::new(k as f64, 2.0)).collect();
        for k in [3, 17, 30] {
            pts[k].y += 5.0;
        }
        let mut rng = SmallRng::seed_from_u64(3);
        let fit = robust_line(&pts, &CollinearityConfig::default(), &mut rng);
        let outliers: Vec<usize> = (0..40).filter(|&k| !fit.inliers[k]).collect();
        assert_eq!(outliers, vec![3, 17, 30]);
    }

    #[test]
    fn coincident_points_are_all_inliers() {
        let mut rng = SmallRng::seed_from_u64(3);
        let pts = [Point2::new(1.0, 1.0); 4];
        let fit = robust_line(&pts, &CollinearityConfig::default(), &mut rng);
        assert!(fit.inliers.iter().all(|&b| b));
    }
}
