//! Ear-clipping triangulation of a planar polygon (convex or concave).

use nalgebra::{Point2, Point3, Unit, Vector3};

/// Coordinates of the polygon in its own plane, counter-clockwise about `normal`.
pub(crate) fn planar_coordinates(
    points: &[Point3<f64>],
    normal: &Unit<Vector3<f64>>,
) -> Vec<Point2<f64>> {
    let n = normal.into_inner();
    let helper = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let e1 = n.cross(&helper).normalize();
    let e2 = n.cross(&e1);
    points
        .iter()
        .map(|p| Point2::new(p.coords.dot(&e1), p.coords.dot(&e2)))
        .collect()
}

fn cross(o: &Point2<f64>, a: &Point2<f64>, b: &Point2<f64>) -> f64 {
    (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
}

fn inside_triangle(p: &Point2<f64>, a: &Point2<f64>, b: &Point2<f64>, c: &Point2<f64>) -> bool {
    cross(a, b, p) >= 0.0 && cross(b, c, p) >= 0.0 && cross(c, a, p) >= 0.0
}

/// Triangles (local vertex indices, counter-clockwise about `normal`) covering
/// the polygon. Falls back to a fan if the polygon is not simple.
pub fn triangulate_polygon(points: &[Point3<f64>], normal: &Unit<Vector3<f64>>) -> Vec<[usize; 3]> {
    let n = points.len();
    if n < 3 {
        return Vec::new();
    }
    if n == 3 {
        return vec![[0, 1, 2]];
    }
    // With e1 x e2 = n the polygon is counter-clockwise in 2D when its
    // outward normal is `normal`, which holds for Newell's normal.
    let q = planar_coordinates(points, normal);
    let mut remaining: Vec<usize> = (0..n).collect();
    let mut out = Vec::with_capacity(n - 2);
    let mut guard = 0;
    while remaining.len() > 3 && guard < n * n {
        guard += 1;
        let m = remaining.len();
        let mut clipped = false;
        for k in 0..m {
            let (ia, ib, ic) = (
                remaining[(k + m - 1) % m],
                remaining[k],
                remaining[(k + 1) % m],
            );
            let (a, b, c) = (q[ia], q[ib], q[ic]);
            if cross(&a, &b, &c) <= 1e-18 {
                continue; // reflex or flat corner
            }
            let blocked = remaining
                .iter()
                .filter(|&&j| j != ia && j != ib && j != ic)
                .any(|&j| inside_triangle(&q[j], &a, &b, &c));
            if !blocked {
                out.push([ia, ib, ic]);
                remaining.remove(k);
                clipped = true;
                break;
            }
        }
        if !clipped {
            break;
        }
    }
    if remaining.len() == 3 {
        out.push([remaining[0], remaining[1], remaining[2]]);
    } else {
        // Not simple (or numerically flat): fan over what is left.
        for k in 1..remaining.len() - 1 {
            out.push([remaining[0], remaining[k], remaining[k + 1]]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(points: &[Point3<f64>], tris: &[[usize; 3]]) -> f64 {
        tris.iter()
            .map(|t| {
                (points[t[1]] - points[t[0]])
                    .cross(&(points[t[2]] - points[t[0]]))
                    .norm()
                    / 2.0
            })
            .sum()
    }

    #[test]
    fn concave_l_shape_is_covered_exactly() {
        // An L of area 3 in the z = 0 plane, counter-clockwise about +z.
        let pts: Vec<_> = [
            (0.0, 0.0),
            (2.0, 0.0),
            (2.0, 1.0),
            (1.0, 1.0),
            (1.0, 2.0),
            (0.0, 2.0),
        ]
        .iter()
        .map(|&(x, y)| Point3::new(x, y, 0.0))
        .collect();
        let tris = triangulate_polygon(&pts, &Vector3::z_axis());
        assert_eq!(tris.len(), 4);
        assert!((area(&pts, &tris) - 3.0).abs() < 1e-12);
        for t in &tris {
            let n = (pts[t[1]] - pts[t[0]]).cross(&(pts[t[2]] - pts[t[0]]));
            assert!(n.z > 0.0, "triangle winding must follow the normal");
        }
    }
}
