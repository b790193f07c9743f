//! Pose initialisation from operator-picked points (section 5.4.2).
//!
//! The operator marks the same model vertices in two (or more) calibrated
//! cameras. Each vertex is triangulated linearly: for a camera with projection
//! matrix `P` and image point `(x, y)`, the rows
//! `(P₂ⱼ x − P₀ⱼ) X = −(P₂₃ x − P₀₃)` and `(P₂ⱼ y − P₁ⱼ) X = −(P₂₃ y − P₁₃)`
//! (`j = 0..2`) are stacked over the cameras and solved in least squares.
//! The rotation is then found with the quaternion method of Hébert and
//! Faugeras: with unit vectors `n̂ᵢ` from the first world point to the others
//! and `b̂ᵢ` between the matching object points, the unit quaternion `q`
//! minimising `Σ |n̂ᵢ q − q b̂ᵢ|² = qᵀ (Σ AᵢᵀAᵢ) q` is the eigenvector of the
//! smallest eigenvalue, where `Aᵢ q = n̂ᵢ q − q b̂ᵢ` is linear in `q`
//! (quaternions ordered `(w, x, y, z)`). The translation maps the object
//! centroid onto the world centroid: `t = X̄ʷ − q X̄ᵒ q*`.

use nalgebra::{
    Isometry3, Matrix3, Matrix3x4, Matrix4, Point2, Point3, Quaternion, SymmetricEigen,
    Translation3, UnitQuaternion, Vector3, Vector4,
};

/// Why initialisation failed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum InitError {
    /// Point `index` was seen in fewer than two cameras.
    TooFewViews {
        /// Index of the picked point.
        index: usize,
    },
    /// The views of point `index` do not fix a 3D point (parallel rays).
    DegenerateTriangulation {
        /// Index of the picked point.
        index: usize,
    },
    /// Fewer than three points, or all on one line: the rotation is not fixed.
    TooFewPoints,
}

impl std::fmt::Display for InitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::TooFewViews { index } => {
                write!(f, "picked point {index} is seen in fewer than two cameras")
            }
            Self::DegenerateTriangulation { index } => {
                write!(
                    f,
                    "picked point {index} cannot be triangulated: its rays are parallel"
                )
            }
            Self::TooFewPoints => write!(
                f,
                "at least three picked points not on one line are needed to fix the rotation"
            ),
        }
    }
}

impl std::error::Error for InitError {}

/// One picked vertex: its model coordinates and where it was seen.
#[derive(Clone, Debug, PartialEq)]
pub struct PickedPoint {
    /// The vertex in the object frame.
    pub object: Point3<f64>,
    /// `(projection matrix, image point)` per camera that saw it.
    pub views: Vec<(Matrix3x4<f64>, Point2<f64>)>,
}

/// Linear triangulation of one point from two or more views.
pub fn triangulate(views: &[(Matrix3x4<f64>, Point2<f64>)]) -> Option<Point3<f64>> {
    if views.len() < 2 {
        return None;
    }
    let mut ata = Matrix3::zeros();
    let mut atb = Vector3::zeros();
    for (p, x) in views {
        for (coord, r) in [(x.x, 0usize), (x.y, 1usize)] {
            let row = Vector3::new(
                p[(2, 0)] * coord - p[(r, 0)],
                p[(2, 1)] * coord - p[(r, 1)],
                p[(2, 2)] * coord - p[(r, 2)],
            );
            let rhs = -(p[(2, 3)] * coord - p[(r, 3)]);
            ata += row * row.transpose();
            atb += row * rhs;
        }
    }
    let eig = SymmetricEigen::new(ata);
    let (lo, hi) = (eig.eigenvalues.min(), eig.eigenvalues.max());
    if lo <= hi * 1e-12 {
        return None;
    }
    ata.try_inverse().map(|inv| Point3::from(inv * atb))
}

/// Left and right multiplication matrices of a pure quaternion, `(w, x, y, z)` order.
fn left(v: &Vector3<f64>) -> Matrix4<f64> {
    Matrix4::new(
        0.0, -v.x, -v.y, -v.z, //
        v.x, 0.0, -v.z, v.y, //
        v.y, v.z, 0.0, -v.x, //
        v.z, -v.y, v.x, 0.0,
    )
}

fn right(v: &Vector3<f64>) -> Matrix4<f64> {
    Matrix4::new(
        0.0, -v.x, -v.y, -v.z, //
        v.x, 0.0, v.z, -v.y, //
        v.y, -v.z, 0.0, v.x, //
        v.z, v.y, -v.x, 0.0,
    )
}

/// The object-to-world pose that best maps `object` points onto `world`
/// points (same order), by the quaternion method of section 5.4.2.
pub fn absolute_orientation(
    object: &[Point3<f64>],
    world: &[Point3<f64>],
) -> Result<Isometry3<f64>, InitError> {
    let n = object.len().min(world.len());
    if n < 3 {
        return Err(InitError::TooFewPoints);
    }
    let mut m = Matrix4::zeros();
    let mut dirs = Vec::with_capacity(n - 1);
    for i in 1..n {
        let nw = world[i] - world[0];
        let bo = object[i] - object[0];
        let (lw, lo) = (nw.norm(), bo.norm());
        if lw < 1e-12 || lo < 1e-12 {
            continue;
        }
        let (nw, bo) = (nw / lw, bo / lo);
        let a = left(&nw) - right(&bo);
        m += a.transpose() * a;
        dirs.push(bo);
    }
    // The directions must span a plane, or the rotation about their line is free.
    let spans_plane = dirs
        .iter()
        .any(|d| dirs.first().is_some_and(|d0| d0.cross(d).norm() > 1e-6));
    if !spans_plane {
        return Err(InitError::TooFewPoints);
    }
    let eig = SymmetricEigen::new(m);
    let k = eig.eigenvalues.imin();
    let v: Vector4<f64> = eig.eigenvectors.column(k).into_owned();
    let q = UnitQuaternion::from_quaternion(Quaternion::new(v[0], v[1], v[2], v[3]));
    let cw = centroid(&world[..n]);
    let co = centroid(&object[..n]);
    let t = cw.coords - q * co.coords;
    Ok(Isometry3::from_parts(Translation3::from(t), q))
}

fn centroid(p: &[Point3<f64>]) -> Point3<f64> {
    let s: Vector3<f64> = p.iter().map(|p| p.coords).sum();
    Point3::from(s / p.len() as f64)
}

/// Triangulate every picked point and fit the object pose to them.
pub fn initialise_pose(picks: &[PickedPoint]) -> Result<Isometry3<f64>, InitError> {
    let mut world = Vec::with_capacity(picks.len());
    for (index, p) in picks.iter().enumerate() {
        if p.views.len() < 2 {
            return Err(InitError::TooFewViews { index });
        }
        world.push(triangulate(&p.views).ok_or(InitError::DegenerateTriangulation { index })?);
    }
    let object: Vec<Point3<f64>> = picks.iter().map(|p| p.object).collect();
    absolute_orientation(&object, &world)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn camera(eye: Vector3<f64>) -> Matrix3x4<f64> {
        let view = Isometry3::look_at_rh(&Point3::from(eye), &Point3::origin(), &Vector3::z());
        let k = Matrix3::new(800.0, 0.0, 320.0, 0.0, 800.0, 240.0, 0.0, 0.0, 1.0);
        // look_at_rh looks down −z; flip to a +z-forward camera.
        let flip = Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0);
        let rt = view.to_homogeneous().fixed_view::<3, 4>(0, 0).into_owned();
        k * flip * rt
    }

    fn project(p: &Matrix3x4<f64>, x: &Point3<f64>) -> Point2<f64> {
        let h = p * x.to_homogeneous();
        Point2::new(h.x / h.z, h.y / h.z)
    }

    #[test]
    fn recovers_pose_from_two_views() {
        let truth = Isometry3::new(Vector3::new(0.1, -0.05, 0.2), Vector3::new(0.3, -0.5, 1.1));
        let pa = camera(Vector3::new(1.5, 0.0, 0.3));
        let pb = camera(Vector3::new(0.0, 1.5, 0.4));
        let verts = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(0.1, 0.0, 0.0),
            Point3::new(0.0, 0.08, 0.0),
            Point3::new(0.0, 0.0, 0.05),
        ];
        let picks: Vec<PickedPoint> = verts
            .iter()
            .map(|v| {
                let w = truth * v;
                PickedPoint {
                    object: *v,
                    views: vec![(pa, project(&pa, &w)), (pb, project(&pb, &w))],
                }
            })
            .collect();
        let pose = initialise_pose(&picks).unwrap();
        assert_relative_eq!(
            pose.translation.vector,
            truth.translation.vector,
            epsilon = 1e-9
        );
        assert_relative_eq!(pose.rotation, truth.rotation, epsilon = 1e-9);
    }

    #[test]
    fn triangulation_of_noisy_pick_is_close() {
        let pa = camera(Vector3::new(1.5, 0.0, 0.3));
        let pb = camera(Vector3::new(0.0, 1.5, 0.4));
        let x = Point3::new(0.05, 0.02, -0.03);
        let xa = project(&pa, &x) + nalgebra::Vector2::new(0.5, 0.0);
        let xb = project(&pb, &x);
        let est = triangulate(&[(pa, xa), (pb, xb)]).unwrap();
        assert!((est - x).norm() < 2e-3);
    }

    #[test]
    fn errors_name_the_problem() {
        let pa = camera(Vector3::new(1.5, 0.0, 0.3));
        let picks = vec![PickedPoint {
            object: Point3::origin(),
            views: vec![(pa, Point2::new(1.0, 1.0))],
        }];
        assert_eq!(
            initialise_pose(&picks),
            Err(InitError::TooFewViews { index: 0 })
        );
        let line = [
            Point3::origin(),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(2.0, 0.0, 0.0),
        ];
        assert_eq!(
            absolute_orientation(&line, &line),
            Err(InitError::TooFewPoints)
        );
        assert!(
            InitError::DegenerateTriangulation { index: 2 }
                .to_string()
                .contains("point 2")
        );
    }
}
