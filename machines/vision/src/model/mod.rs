//! Polyhedral object models: points, faces with outward normals, unique edges.
//!
//! A model lives in its own object frame B (thesis section 5.2.1). Faces list
//! their vertices counter-clockwise when seen from outside, so the outward
//! normal follows the right-hand rule (ViSP's convention for `.cao` files).
//! Edges are the unique segments of the face boundaries plus the model's free
//! lines (markings); each edge records the faces it bounds, so visibility can
//! tell crease, silhouette and marking edges apart.
//!
//! Models are read from ViSP `.cao` files by [`cao`]; control points are placed
//! on the edges by [`control`].

pub mod cao;
pub mod control;
pub(crate) mod triangulate;

use nalgebra::{Isometry3, Point3, Unit, Vector3};
use std::collections::BTreeMap;

pub use triangulate::triangulate_polygon;

/// A planar polygon of the model.
#[derive(Clone, Debug, PartialEq)]
pub struct Face {
    /// Vertex indices into [`ObjectModel::points`], counter-clockwise from outside.
    pub vertices: Vec<usize>,
    /// Outward unit normal (Newell's method over the boundary).
    pub normal: Unit<Vector3<f64>>,
    /// The `name=` attribute, if any.
    pub name: Option<String>,
}

/// A unique segment of the model.
#[derive(Clone, Debug, PartialEq)]
pub struct Edge {
    /// End points (indices into [`ObjectModel::points`]), `a < b`.
    pub a: usize,
    pub b: usize,
    /// Faces this edge bounds (two for a crease, one for an open border,
    /// none for a free line, i.e. a marking or a wire).
    pub faces: Vec<usize>,
}

/// Primitives read but not modelled (counted so callers can warn).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Ignored {
    pub cylinders: usize,
    pub circles: usize,
}

/// A polyhedral object model in its object frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ObjectModel {
    pub points: Vec<Point3<f64>>,
    pub edges: Vec<Edge>,
    pub faces: Vec<Face>,
    pub ignored: Ignored,
}

/// Why a model could not be built from points, faces and lines.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ModelError {
    #[error("index {index} is out of range ({count} points)")]
    IndexOutOfRange { index: usize, count: usize },
    #[error("a face needs at least 3 vertices, got {0}")]
    TooFewVertices(usize),
    #[error("face has zero area")]
    DegenerateFace,
    #[error("line joins a point to itself")]
    DegenerateLine,
}

/// Newell's normal of a closed polygon (not normalised; length = 2 * area).
pub fn newell_normal(points: &[Point3<f64>]) -> Vector3<f64> {
    let mut n = Vector3::zeros();
    for (i, p) in points.iter().enumerate() {
        let q = points[(i + 1) % points.len()];
        n.x += (p.y - q.y) * (p.z + q.z);
        n.y += (p.z - q.z) * (p.x + q.x);
        n.z += (p.x - q.x) * (p.y + q.y);
    }
    n
}

/// The outward unit normal of a face given by vertex indices, checking the
/// indices, the vertex count and the area.
pub fn face_normal(
    points: &[Point3<f64>],
    vertices: &[usize],
) -> Result<Unit<Vector3<f64>>, ModelError> {
    if vertices.len() < 3 {
        return Err(ModelError::TooFewVertices(vertices.len()));
    }
    let corners = vertices
        .iter()
        .map(|&i| {
            points.get(i).copied().ok_or(ModelError::IndexOutOfRange {
                index: i,
                count: points.len(),
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    // Relative threshold: zero area compared with the face's size.
    let n = newell_normal(&corners);
    let scale = corners
        .iter()
        .map(|p| (p - corners[0]).norm_squared())
        .fold(0.0, f64::max);
    if n.norm() <= 1e-12 * scale || scale == 0.0 {
        return Err(ModelError::DegenerateFace);
    }
    Ok(Unit::new_normalize(n))
}

impl ObjectModel {
    /// Build a model from points, faces (vertex lists with optional names) and
    /// free lines. Edges are derived: face boundaries plus lines, deduplicated.
    pub fn new(
        points: Vec<Point3<f64>>,
        faces: Vec<(Vec<usize>, Option<String>)>,
        lines: &[(usize, usize)],
    ) -> Result<ObjectModel, ModelError> {
        let check = |i: usize| {
            if i < points.len() {
                Ok(i)
            } else {
                Err(ModelError::IndexOutOfRange {
                    index: i,
                    count: points.len(),
                })
            }
        };
        let mut built = Vec::with_capacity(faces.len());
        for (vertices, name) in faces {
            let normal = face_normal(&points, &vertices)?;
            built.push(Face {
                vertices,
                normal,
                name,
            });
        }
        let mut edge_faces: BTreeMap<(usize, usize), Vec<usize>> = BTreeMap::new();
        for (fi, f) in built.iter().enumerate() {
            for (k, &a) in f.vertices.iter().enumerate() {
                let b = f.vertices[(k + 1) % f.vertices.len()];
                if a == b {
                    continue;
                }
                let faces = edge_faces.entry((a.min(b), a.max(b))).or_default();
                if !faces.contains(&fi) {
                    faces.push(fi);
                }
            }
        }
        for &(a, b) in lines {
            check(a)?;
            check(b)?;
            if a == b {
                return Err(ModelError::DegenerateLine);
            }
            edge_faces.entry((a.min(b), a.max(b))).or_default();
        }
        let edges = edge_faces
            .into_iter()
            .map(|((a, b), faces)| Edge { a, b, faces })
            .collect();
        Ok(ObjectModel {
            points,
            edges,
            faces: built,
            ignored: Ignored::default(),
        })
    }

    /// The model with every point moved by `t` (the model expressed in the
    /// frame in which `t` places it).
    pub fn transformed(&self, t: &Isometry3<f64>) -> ObjectModel {
        let mut m = self.clone();
        for p in &mut m.points {
            *p = t * *p;
        }
        for f in &mut m.faces {
            f.normal = Unit::new_unchecked(t.rotation * f.normal.into_inner());
        }
        m
    }

    /// Both models in one (indices of `other` are shifted). Edges shared by
    /// coincident points are not merged: the models stay separate parts.
    pub fn merged(&self, other: &ObjectModel) -> ObjectModel {
        let mut m = self.clone();
        let po = m.points.len();
        let fo = m.faces.len();
        m.points.extend_from_slice(&other.points);
        m.faces.extend(other.faces.iter().map(|f| Face {
            vertices: f.vertices.iter().map(|i| i + po).collect(),
            ..f.clone()
        }));
        m.edges.extend(other.edges.iter().map(|e| Edge {
            a: e.a + po,
            b: e.b + po,
            faces: e.faces.iter().map(|i| i + fo).collect(),
        }));
        m.ignored.cylinders += other.ignored.cylinders;
        m.ignored.circles += other.ignored.circles;
        m
    }

    /// The corners of a face.
    pub fn face_points(&self, face: usize) -> Vec<Point3<f64>> {
        self.faces[face]
            .vertices
            .iter()
            .map(|&i| self.points[i])
            .collect()
    }

    /// The centroid of a face's corners.
    pub fn face_center(&self, face: usize) -> Point3<f64> {
        let f = &self.faces[face];
        let sum = f
            .vertices
            .iter()
            .fold(Vector3::zeros(), |s, &i| s + self.points[i].coords);
        Point3::from(sum / f.vertices.len() as f64)
    }

    /// The end points of an edge.
    pub fn edge_points(&self, edge: usize) -> (Point3<f64>, Point3<f64>) {
        let e = &self.edges[edge];
        (self.points[e.a], self.points[e.b])
    }

    /// Triangles covering every face (indices into `points`, outward winding),
    /// with the face each came from. Concave faces are ear-clipped.
    pub fn triangles(&self) -> Vec<([usize; 3], usize)> {
        let mut out = Vec::new();
        for (fi, f) in self.faces.iter().enumerate() {
            let corners = self.face_points(fi);
            for t in triangulate_polygon(&corners, &f.normal) {
                out.push(([f.vertices[t[0]], f.vertices[t[1]], f.vertices[t[2]]], fi));
            }
        }
        out
    }

    /// A closed box centred on the origin with half-sizes `h` (useful for
    /// tests and scenes).
    pub fn cuboid(h: Vector3<f64>) -> ObjectModel {
        let p = |x: f64, y: f64, z: f64| Point3::new(x * h.x, y * h.y, z * h.z);
        let points = vec![
            p(-1.0, -1.0, -1.0),
            p(1.0, -1.0, -1.0),
            p(1.0, 1.0, -1.0),
            p(-1.0, 1.0, -1.0),
            p(-1.0, -1.0, 1.0),
            p(1.0, -1.0, 1.0),
            p(1.0, 1.0, 1.0),
            p(-1.0, 1.0, 1.0),
        ];
        let faces = [
            [0, 3, 2, 1], // -z
            [4, 5, 6, 7], // +z
            [0, 1, 5, 4], // -y
            [2, 3, 7, 6], // +y
            [1, 2, 6, 5], // +x
            [0, 4, 7, 3], // -x
        ];
        let faces = faces.iter().map(|f| (f.to_vec(), None)).collect();
        // Fixed, valid input: cannot fail.
        ObjectModel::new(points, faces, &[]).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn cuboid_has_outward_normals_and_twelve_creases() {
        let m = ObjectModel::cuboid(Vector3::new(0.1, 0.2, 0.3));
        assert_eq!(m.faces.len(), 6);
        assert_eq!(m.edges.len(), 12);
        assert!(m.edges.iter().all(|e| e.faces.len() == 2));
        for fi in 0..6 {
            let c = m.face_center(fi);
            assert!(
                m.faces[fi].normal.dot(&c.coords) > 0.0,
                "face {fi} points inwards"
            );
        }
        assert_eq!(m.triangles().len(), 12);
    }

    #[test]
    fn bad_faces_are_errors() {
        let pts = vec![
            Point3::origin(),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(2.0, 0.0, 0.0),
        ];
        assert_eq!(
            ObjectModel::new(pts.clone(), vec![(vec![0, 1, 2], None)], &[]),
            Err(ModelError::DegenerateFace)
        );
        assert_eq!(
            ObjectModel::new(pts.clone(), vec![(vec![0, 1, 7], None)], &[]),
            Err(ModelError::IndexOutOfRange { index: 7, count: 3 })
        );
        assert_eq!(
            ObjectModel::new(pts.clone(), vec![(vec![0, 1], None)], &[]),
            Err(ModelError::TooFewVertices(2))
        );
        assert_eq!(
            ObjectModel::new(pts, vec![], &[(1, 1)]),
            Err(ModelError::DegenerateLine)
        );
    }

    #[test]
    fn transform_moves_points_and_normals() {
        let m = ObjectModel::cuboid(Vector3::new(1.0, 1.0, 1.0));
        let t = Isometry3::new(
            Vector3::new(1.0, 2.0, 3.0),
            Vector3::new(0.0, 0.0, std::f64::consts::FRAC_PI_2),
        );
        let moved = m.transformed(&t);
        assert_relative_eq!(moved.points[6], t * m.points[6], epsilon = 1e-12);
        // +x face now points along +y.
        assert_relative_eq!(
            moved.faces[4].normal.into_inner(),
            Vector3::y(),
            epsilon = 1e-12
        );
    }

    #[test]
    fn merge_offsets_indices() {
        let a = ObjectModel::cuboid(Vector3::new(1.0, 1.0, 1.0));
        let m = a.merged(&a);
        assert_eq!(m.points.len(), 16);
        assert_eq!(m.edges.len(), 24);
        assert_eq!(m.faces[6].vertices, vec![8, 11, 10, 9]);
        assert!(
            m.edges[12..]
                .iter()
                .all(|e| e.faces.iter().all(|&f| f >= 6))
        );
    }
}
