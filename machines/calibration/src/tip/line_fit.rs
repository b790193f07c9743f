//! Robust line fitting: RANSAC over all point pairs to find the consensus
//! set, then orthogonal (total least squares) regression on its inliers.

use nalgebra::{Matrix2, SymmetricEigen, Vector2, Vector3};

/// A line `n . p = c` with `|n| = 1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line2 {
    pub normal: Vector2<f64>,
    pub offset: f64,
}

impl Line2 {
    pub fn through(a: &Vector2<f64>, b: &Vector2<f64>) -> Option<Line2> {
        let d = b - a;
        let len = d.norm();
        if len < 1e-12 {
            return None;
        }
        let normal = Vector2::new(-d.y, d.x) / len;
        Some(Line2 {
            normal,
            offset: normal.dot(a),
        })
    }

    pub fn distance(&self, p: &Vector2<f64>) -> f64 {
        (self.normal.dot(p) - self.offset).abs()
    }

    /// Homogeneous form `[nx, ny, -c]`.
    pub fn homogeneous(&self) -> Vector3<f64> {
        Vector3::new(self.normal.x, self.normal.y, -self.offset)
    }

    /// Intersection with another line; `None` when (nearly) parallel.
    pub fn intersect(&self, other: &Line2) -> Option<Vector2<f64>> {
        let p = self.homogeneous().cross(&other.homogeneous());
        // |p.z| is the sine of the angle between the lines.
        if p.z.abs() < 1e-6 {
            return None;
        }
        Some(Vector2::new(p.x / p.z, p.y / p.z))
    }
}

/// Orthogonal regression: the line minimising the sum of squared
/// perpendicular distances (through the centroid, along the principal axis).
pub fn orthogonal_regression(points: &[Vector2<f64>]) -> Option<Line2> {
    if points.len() < 2 {
        return None;
    }
    let n = points.len() as f64;
    let mean: Vector2<f64> = points.iter().sum::<Vector2<f64>>() / n;
    let scatter: Matrix2<f64> = points
        .iter()
        .map(|p| (p - mean) * (p - mean).transpose())
        .sum();
    let eig = SymmetricEigen::new(scatter);
    let k = if eig.eigenvalues[0] <= eig.eigenvalues[1] {
        0
    } else {
        1
    };
    let normal: Vector2<f64> = eig.eigenvectors.column(k).into_owned();
    if normal.norm().is_nan() || normal.norm() <= 0.5 {
        return None;
    }
    Some(Line2 {
        normal,
        offset: normal.dot(&mean),
    })
}

/// The result of a robust fit.
#[derive(Clone, Debug, PartialEq)]
pub struct RobustLine {
    pub line: Line2,
    /// Indices of the inliers into the input.
    pub inliers: Vec<usize>,
    /// RMS perpendicular residual of the inliers, pixels.
    pub rms: f64,
}

/// RANSAC with every pair as a hypothesis (21 points give 210 pairs, so an
/// exhaustive search is cheaper than drawing and needs no random source),
/// inliers within `threshold` pixels; at least `min_inliers` are required.
pub fn ransac_line(
    points: &[Vector2<f64>],
    threshold: f64,
    min_inliers: usize,
) -> Option<RobustLine> {
    let mut best: Option<(usize, f64, Vec<usize>)> = None;
    for a in 0..points.len() {
        for b in a + 1..points.len() {
            let Some(line) = Line2::through(&points[a], &points[b]) else {
                continue;
            };
            let mut inliers = Vec::new();
            let mut spread = 0.0;
            for (k, p) in points.iter().enumerate() {
                let d = line.distance(p);
                if d <= threshold {
                    inliers.push(k);
                    spread += d * d;
                }
            }
            let better = match &best {
                None => true,
                Some((count, s, _)) => {
                    inliers.len() > *count || (inliers.len() == *count && spread < *s)
                }
            };
            if better {
                best = Some((inliers.len(), spread, inliers));
            }
        }
    }
    let (count, _, inliers) = best?;
    if count < min_inliers.max(2) {
        return None;
    }
    let chosen: Vec<Vector2<f64>> = inliers.iter().map(|&k| points[k]).collect();
    let line = orthogonal_regression(&chosen)?;
    // One refinement: re-collect inliers about the regressed line.
    let inliers: Vec<usize> = (0..points.len())
        .filter(|&k| line.distance(&points[k]) <= threshold)
        .collect();
    let chosen: Vec<Vector2<f64>> = inliers.iter().map(|&k| points[k]).collect();
    let line = orthogonal_regression(&chosen)?;
    let rms =
        (chosen.iter().map(|p| line.distance(p).powi(2)).sum::<f64>() / chosen.len() as f64).sqrt();
    Some(RobustLine { line, inliers, rms })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ransac_ignores_gross_outliers() {
        let mut pts: Vec<Vector2<f64>> = (0..21)
            .map(|k| {
                Vector2::new(
                    k as f64,
                    0.5 * k as f64 + 3.0 + 0.05 * ((k * 7 % 5) as f64 - 2.0),
                )
            })
            .collect();
        pts[4].y += 15.0;
        pts[11].y -= 9.0;
        pts[17].x += 6.0;
        let fit = ransac_line(&pts, 1.0, 10).unwrap();
        assert_eq!(fit.inliers.len(), 18);
        assert!(!fit.inliers.contains(&4) && !fit.inliers.contains(&11));
        // Slope 0.5: normal ~ (-0.447, 0.894) up to sign.
        let slope = -fit.line.normal.x / fit.line.normal.y;
        assert!((slope - 0.5).abs() < 0.01);
        assert!(fit.rms < 0.1);
    }

    #[test]
    fn intersection_of_two_lines() {
        let a = Line2::through(&Vector2::new(0.0, 0.0), &Vector2::new(1.0, 1.0)).unwrap();
        let b = Line2::through(&Vector2::new(0.0, 2.0), &Vector2::new(2.0, 0.0)).unwrap();
        let p = a.intersect(&b).unwrap();
        assert!((p - Vector2::new(1.0, 1.0)).norm() < 1e-12);
        assert!(a.intersect(&a).is_none());
    }

    #[test]
    fn too_few_inliers_is_none() {
        let pts = vec![
            Vector2::new(0.0, 0.0),
            Vector2::new(5.0, 9.0),
            Vector2::new(-3.0, 4.0),
        ];
        assert!(ransac_line(&pts, 0.5, 3).is_none());
    }
}
