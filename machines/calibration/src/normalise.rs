//! Data normalisation (section 4.4.1).
//!
//! Points are translated to zero mean and scaled isotropically so that their
//! mean squared distance from the origin is 2 for image points and 3 for world
//! points (an RMS distance of sqrt 2 and sqrt 3). The thesis writes a per-axis
//! scale; one isotropic scale per point set keeps the DLT's zero-skew
//! structure and conditions it just as well (Hartley's normalisation).

use nalgebra::{Matrix3, Matrix4, Vector2, Vector3};

/// A similarity `x' = s (x - mean)`, stored as its homogeneous matrix.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Normalisation<const D: usize> {
    pub mean: [f64; D],
    pub scale: f64,
}

/// Image-point normalisation `S2`.
pub type ImageNormalisation = Normalisation<2>;
/// World-point normalisation `S3`.
pub type WorldNormalisation = Normalisation<3>;

fn fit<const D: usize>(points: &[[f64; D]]) -> Normalisation<D> {
    let n = points.len().max(1) as f64;
    let mut mean = [0.0; D];
    for p in points {
        for k in 0..D {
            mean[k] += p[k] / n;
        }
    }
    let msd: f64 = points
        .iter()
        .map(|p| (0..D).map(|k| (p[k] - mean[k]).powi(2)).sum::<f64>())
        .sum::<f64>()
        / n;
    // A single point (or coincident points) cannot be scaled; keep scale 1
    // and let the caller's degeneracy checks report the problem.
    let scale = if msd > 0.0 && msd.is_finite() {
        (D as f64 / msd).sqrt()
    } else {
        1.0
    };
    Normalisation { mean, scale }
}

impl ImageNormalisation {
    pub fn from_points(points: &[Vector2<f64>]) -> Self {
        let pts: Vec<[f64; 2]> = points.iter().map(|p| [p.x, p.y]).collect();
        fit(&pts)
    }
    pub fn apply(&self, p: &Vector2<f64>) -> Vector2<f64> {
        Vector2::new(
            self.scale * (p.x - self.mean[0]),
            self.scale * (p.y - self.mean[1]),
        )
    }
    /// Homogeneous `S2`.
    pub fn matrix(&self) -> Matrix3<f64> {
        let s = self.scale;
        Matrix3::new(
            s,
            0.0,
            -s * self.mean[0],
            0.0,
            s,
            -s * self.mean[1],
            0.0,
            0.0,
            1.0,
        )
    }
    /// Homogeneous `S2^-1`.
    pub fn inverse_matrix(&self) -> Matrix3<f64> {
        let s = 1.0 / self.scale;
        Matrix3::new(s, 0.0, self.mean[0], 0.0, s, self.mean[1], 0.0, 0.0, 1.0)
    }
}

impl WorldNormalisation {
    pub fn from_points(points: &[Vector3<f64>]) -> Self {
        let pts: Vec<[f64; 3]> = points.iter().map(|p| [p.x, p.y, p.z]).collect();
        fit(&pts)
    }
    pub fn apply(&self, p: &Vector3<f64>) -> Vector3<f64> {
        (p - Vector3::from(self.mean)) * self.scale
    }
    /// Homogeneous `S3`.
    pub fn matrix(&self) -> Matrix4<f64> {
        let s = self.scale;
        let m = self.mean;
        Matrix4::new(
            s,
            0.0,
            0.0,
            -s * m[0],
            0.0,
            s,
            0.0,
            -s * m[1],
            0.0,
            0.0,
            s,
            -s * m[2],
            0.0,
            0.0,
            0.0,
            1.0,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn image_points_get_zero_mean_and_msd_two() {
        let pts = vec![
            Vector2::new(10.0, 20.0),
            Vector2::new(400.0, 30.0),
            Vector2::new(200.0, 500.0),
            Vector2::new(700.0, 90.0),
        ];
        let n = ImageNormalisation::from_points(&pts);
        let q: Vec<_> = pts.iter().map(|p| n.apply(p)).collect();
        let mean: Vector2<f64> = q.iter().sum::<Vector2<f64>>() / 4.0;
        let msd: f64 = q.iter().map(|p| p.norm_squared()).sum::<f64>() / 4.0;
        assert_relative_eq!(mean, Vector2::zeros(), epsilon = 1e-12);
        assert_relative_eq!(msd, 2.0, epsilon = 1e-12);
        let h = n.matrix() * pts[1].push(1.0);
        assert_relative_eq!(h.xy(), q[1], epsilon = 1e-12);
        assert_relative_eq!(
            n.inverse_matrix() * n.matrix(),
            Matrix3::identity(),
            epsilon = 1e-12
        );
    }

    #[test]
    fn world_points_get_zero_mean_and_msd_three() {
        let pts = vec![
            Vector3::new(0.1, 0.2, 0.3),
            Vector3::new(0.5, -0.2, 0.0),
            Vector3::new(-0.3, 0.4, 0.9),
        ];
        let n = WorldNormalisation::from_points(&pts);
        let q: Vec<_> = pts.iter().map(|p| n.apply(p)).collect();
        let msd: f64 = q.iter().map(|p| p.norm_squared()).sum::<f64>() / 3.0;
        assert_relative_eq!(msd, 3.0, epsilon = 1e-12);
        let h = n.matrix() * pts[2].push(1.0);
        assert_relative_eq!(h.xyz(), q[2], epsilon = 1e-12);
    }
}
