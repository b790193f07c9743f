//! Triangle meshes for the renderer: polyhedral models, boxes and the cone
//! calibration tool (thesis Figure 4.5).

use crate::model::ObjectModel;
use nalgebra::{Isometry3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// A triangle mesh in its object frame, one albedo (0..1) per triangle.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    pub vertices: Vec<Point3<f64>>,
    /// Counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
    pub albedo: Vec<f32>,
}

/// The cone-tipped calibration tool: a cone with its apex at the object
/// origin, opening along +z, continued by a cylindrical shaft.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConeTool {
    /// Distance from the apex to the base of the cone (metres).
    pub cone_length: f64,
    /// Radius of the cone's base and of the shaft.
    pub radius: f64,
    /// Length of the shaft behind the cone.
    pub shaft_length: f64,
    /// Facets around the axis.
    pub segments: usize,
    /// Albedo (the thesis's tool is painted black).
    pub albedo: f32,
}

impl Default for ConeTool {
    fn default() -> Self {
        ConeTool {
            cone_length: 0.04,
            radius: 0.015,
            shaft_length: 0.06,
            segments: 64,
            albedo: 0.08,
        }
    }
}

impl ConeTool {
    /// The cone half-angle `atan(R / |B - A|)` (thesis section 4.5.1).
    pub fn half_angle(&self) -> f64 {
        (self.radius / self.cone_length).atan()
    }

    /// The pose placing the apex at `apex` with the axis (apex towards base)
    /// along `axis`. A zero axis leaves the tool along world +z.
    pub fn pose(apex: &Point3<f64>, axis: &Vector3<f64>) -> Isometry3<f64> {
        let rotation = Rotation3::rotation_between(&Vector3::z(), axis)
            .or_else(|| {
                // Opposite to +z: half a turn about x.
                (axis.norm() > 0.0)
                    .then(|| Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI))
            })
            .unwrap_or_else(Rotation3::identity);
        Isometry3::from_parts(
            Translation3::from(apex.coords),
            UnitQuaternion::from_rotation_matrix(&rotation),
        )
    }

    /// The tool's mesh.
    pub fn mesh(&self) -> Mesh {
        let n = self.segments.max(3);
        let mut vertices = vec![Point3::origin()];
        let ring = |z: f64| {
            (0..n).map(move |k| {
                let a = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
                Point3::new(self.radius * a.cos(), self.radius * a.sin(), z)
            })
        };
        vertices.extend(ring(self.cone_length));
        vertices.extend(ring(self.cone_length + self.shaft_length));
        vertices.push(Point3::new(0.0, 0.0, self.cone_length + self.shaft_length));
        let (base, back, cap) = (1u32, 1 + n as u32, 1 + 2 * n as u32);
        let mut triangles = Vec::new();
        for k in 0..n as u32 {
            let k1 = (k + 1) % n as u32;
            // Cone: outward normal points away from the axis and back to -z.
            triangles.push([0, base + k1, base + k]);
            // Shaft.
            triangles.push([base + k, base + k1, back + k1]);
            triangles.push([base + k, back + k1, back + k]);
            // Back cap, facing +z.
            triangles.push([cap, back + k, back + k1]);
        }
        let albedo = vec![self.albedo; triangles.len()];
        Mesh {
            vertices,
            triangles,
            albedo,
        }
    }
}

impl Mesh {
    /// The faces of a model, triangulated, all with one albedo.
    pub fn from_model(model: &ObjectModel, albedo: f32) -> Mesh {
        let tris = model.triangles();
        Mesh {
            vertices: model.points.clone(),
            albedo: vec![albedo; tris.len()],
            triangles: tris
                .iter()
                .map(|(t, _)| [t[0] as u32, t[1] as u32, t[2] as u32])
                .collect(),
        }
    }

    /// As [`Mesh::from_model`] with one albedo per model face.
    pub fn from_model_with_face_albedo(model: &ObjectModel, face_albedo: &[f32]) -> Mesh {
        let tris = model.triangles();
        Mesh {
            vertices: model.points.clone(),
            albedo: tris
                .iter()
                .map(|(_, f)| face_albedo.get(*f).copied().unwrap_or(0.5))
                .collect(),
            triangles: tris
                .iter()
                .map(|(t, _)| [t[0] as u32, t[1] as u32, t[2] as u32])
                .collect(),
        }
    }

    /// A box centred on the origin with half-sizes `h`.
    pub fn cuboid(h: Vector3<f64>, albedo: f32) -> Mesh {
        Mesh::from_model(&ObjectModel::cuboid(h), albedo)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn cone_normals_point_outwards() {
        let tool = ConeTool::default();
        let m = tool.mesh();
        let centroid_axis = |t: &[u32; 3]| {
            (m.vertices[t[0] as usize].coords
                + m.vertices[t[1] as usize].coords
                + m.vertices[t[2] as usize].coords)
                / 3.0
        };
        for t in &m.triangles {
            let (a, b, c) = (
                m.vertices[t[0] as usize],
                m.vertices[t[1] as usize],
                m.vertices[t[2] as usize],
            );
            let n = (b - a).cross(&(c - a));
            let mid = centroid_axis(t);
            // Outward: away from the axis point at the same height, or +z on the cap.
            let inside = Vector3::new(
                0.0,
                0.0,
                (tool.cone_length + tool.shaft_length / 2.0).min(mid.z),
            );
            assert!(n.dot(&(mid - inside)) > 0.0, "triangle {t:?}");
        }
        assert_relative_eq!(tool.half_angle(), (0.015f64 / 0.04).atan());
    }

    #[test]
    fn tool_pose_puts_the_apex_and_axis_in_place() {
        let apex = Point3::new(0.1, 0.2, 0.3);
        for axis in [Vector3::new(0.0, 1.0, 1.0), -Vector3::z(), Vector3::z()] {
            let p = ConeTool::pose(&apex, &axis);
            assert_relative_eq!(p * Point3::origin(), apex, epsilon = 1e-12);
            assert_relative_eq!(p * Vector3::z(), axis.normalize(), epsilon = 1e-12);
        }
    }
}
