//! What the renderers draw: plain input types, independent of the rig.
//!
//! A [`Scene`] (the workcell objects' meshes, in their own object frames) is
//! given once when a renderer starts; a [`ViewUpdate`] (the virtual camera,
//! the displayed object poses and the supervisors' states) is published on
//! every change of the view controller's frame.
//!
//! Conventions, shared with `vision::camera` and `view::viewpoint`:
//!
//! - poses are `Isometry3<f64>` mapping the named frame into world
//!   coordinates (world-from-object, world-from-camera), metres;
//! - the camera frame has x to the image right, y to the image bottom and z
//!   along the optic axis (the camera looks along +z);
//! - mesh faces list their vertices counter-clockwise seen from outside, so
//!   the outward normal follows the right-hand rule (as in `.cao` files).

use nalgebra::{Isometry3, Point3};
use std::collections::BTreeSet;
use std::path::Path;
use vision::ObjectModel;
use vision::cao::CaoError;

/// A polyhedral mesh in its object frame.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Mesh {
    /// Vertex positions (m, object frame).
    pub vertices: Vec<[f64; 3]>,
    /// Planar polygons, indices into `vertices`, counter-clockwise seen from
    /// outside.
    pub faces: Vec<Vec<usize>>,
}

/// Why a mesh (or a scene) cannot be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    #[error("vertex {vertex} has a coordinate that is not finite")]
    NonFiniteVertex { vertex: usize },
    #[error("face {face} has {count} vertices (at least 3 needed)")]
    TooFewVertices { face: usize, count: usize },
    #[error("face {face} refers to vertex {index}, but there are {count}")]
    IndexOutOfRange {
        face: usize,
        index: usize,
        count: usize,
    },
}

/// A [`MeshError`] in one object of a scene.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SceneError {
    #[error("object `{object}`: {error}")]
    Mesh { object: String, error: MeshError },
    #[error("two objects are named `{0}`")]
    DuplicateName(String),
    #[error("object {index} has an empty name")]
    EmptyName { index: usize },
}

impl Mesh {
    /// A checked mesh.
    pub fn new(vertices: Vec<[f64; 3]>, faces: Vec<Vec<usize>>) -> Result<Mesh, MeshError> {
        let mesh = Mesh { vertices, faces };
        mesh.validate()?;
        Ok(mesh)
    }

    /// Every vertex finite, every face at least a triangle of valid indices.
    pub fn validate(&self) -> Result<(), MeshError> {
        if let Some(vertex) = self
            .vertices
            .iter()
            .position(|v| v.iter().any(|c| !c.is_finite()))
        {
            return Err(MeshError::NonFiniteVertex { vertex });
        }
        for (face, f) in self.faces.iter().enumerate() {
            if f.len() < 3 {
                return Err(MeshError::TooFewVertices {
                    face,
                    count: f.len(),
                });
            }
            if let Some(&index) = f.iter().find(|&&i| i >= self.vertices.len()) {
                return Err(MeshError::IndexOutOfRange {
                    face,
                    index,
                    count: self.vertices.len(),
                });
            }
        }
        Ok(())
    }

    /// A closed box centred on the object origin with half-sizes `half` (m).
    pub fn cuboid(half: [f64; 3]) -> Mesh {
        let [hx, hy, hz] = half;
        let p = |x: f64, y: f64, z: f64| [x * hx, y * hy, z * hz];
        Mesh {
            vertices: vec![
                p(-1.0, -1.0, -1.0),
                p(1.0, -1.0, -1.0),
                p(1.0, 1.0, -1.0),
                p(-1.0, 1.0, -1.0),
                p(-1.0, -1.0, 1.0),
                p(1.0, -1.0, 1.0),
                p(1.0, 1.0, 1.0),
                p(-1.0, 1.0, 1.0),
            ],
            faces: vec![
                vec![0, 3, 2, 1], // -z
                vec![4, 5, 6, 7], // +z
                vec![0, 1, 5, 4], // -y
                vec![2, 3, 7, 6], // +y
                vec![1, 2, 6, 5], // +x
                vec![0, 4, 7, 3], // -x
            ],
        }
    }

    /// The faces of a polyhedral model (`.cao` free lines are not faces and
    /// are left out).
    pub fn from_model(model: &ObjectModel) -> Mesh {
        Mesh {
            vertices: model.points.iter().map(|p| [p.x, p.y, p.z]).collect(),
            faces: model.faces.iter().map(|f| f.vertices.clone()).collect(),
        }
    }

    /// Read a ViSP `.cao` model file (see `vision::cao`).
    pub fn from_cao(path: impl AsRef<Path>) -> Result<Mesh, CaoError> {
        vision::cao::load(path).map(|m| Mesh::from_model(&m))
    }

    /// The unique segments of the face boundaries, `[a, b]` with `a < b`,
    /// sorted.
    pub fn edges(&self) -> Vec<[usize; 2]> {
        let mut set = BTreeSet::new();
        for f in &self.faces {
            for (k, &a) in f.iter().enumerate() {
                let b = f[(k + 1) % f.len()];
                if a != b {
                    set.insert([a.min(b), a.max(b)]);
                }
            }
        }
        set.into_iter().collect()
    }

    /// The mean of the vertices (the object origin for an empty mesh).
    pub fn centroid(&self) -> Point3<f64> {
        if self.vertices.is_empty() {
            return Point3::origin();
        }
        let sum = self
            .vertices
            .iter()
            .fold(nalgebra::Vector3::zeros(), |s, v| {
                s + nalgebra::Vector3::from(*v)
            });
        Point3::from(sum / self.vertices.len() as f64)
    }
}

/// One workcell object: a name (the key of its pose in [`ViewUpdate::poses`]),
/// its mesh and its colour.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneObject {
    pub name: String,
    pub mesh: Mesh,
    /// sRGB, 0-255.
    pub colour: [u8; 3],
}

/// The workcell objects.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scene {
    pub objects: Vec<SceneObject>,
}

impl Scene {
    /// Every mesh valid, names non-empty and unique.
    pub fn validate(&self) -> Result<(), SceneError> {
        let mut names = BTreeSet::new();
        for (index, o) in self.objects.iter().enumerate() {
            if o.name.is_empty() {
                return Err(SceneError::EmptyName { index });
            }
            if !names.insert(o.name.as_str()) {
                return Err(SceneError::DuplicateName(o.name.clone()));
            }
            o.mesh.validate().map_err(|error| SceneError::Mesh {
                object: o.name.clone(),
                error,
            })?;
        }
        Ok(())
    }
}

/// The virtual camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Which stored viewpoint this is (`view::viewpoint::ViewPair::current`);
    /// shown by the renderers so a switch can be seen.
    pub id: usize,
    /// World-from-camera; x right, y down, z along the optic axis.
    pub pose: Isometry3<f64>,
    /// Vertical field of view (degrees).
    pub fov_y_deg: f64,
}

impl Camera {
    /// The field of view used where none is given (degrees).
    pub const DEFAULT_FOV_Y_DEG: f64 = 40.0;

    pub fn new(id: usize, pose: Isometry3<f64>) -> Camera {
        Camera {
            id,
            pose,
            fov_y_deg: Camera::DEFAULT_FOV_Y_DEG,
        }
    }
}

impl Default for Camera {
    fn default() -> Self {
        Camera::new(0, Isometry3::identity())
    }
}

/// One frame of the view controller, as the renderers receive it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ViewUpdate {
    /// Rig time (s).
    pub time_s: f64,
    pub camera: Camera,
    /// World-from-object pose by object name. Objects not listed keep their
    /// last pose (the identity until they get one); unknown names are ignored.
    pub poses: Vec<(String, Isometry3<f64>)>,
    /// Supervisor name and its current state, in display order.
    pub states: Vec<(String, String)>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cuboid_is_valid_with_twelve_edges() {
        let m = Mesh::cuboid([0.1, 0.2, 0.3]);
        assert_eq!(m.validate(), Ok(()));
        assert_eq!(m.edges().len(), 12);
        assert!(m.centroid().coords.norm() < 1e-12);
    }

    #[test]
    fn bad_meshes_name_the_face_or_vertex() {
        assert_eq!(
            Mesh::new(vec![[0.0; 3]; 3], vec![vec![0, 1]]),
            Err(MeshError::TooFewVertices { face: 0, count: 2 })
        );
        assert_eq!(
            Mesh::new(vec![[0.0; 3]; 3], vec![vec![0, 1, 2], vec![0, 1, 7]]),
            Err(MeshError::IndexOutOfRange {
                face: 1,
                index: 7,
                count: 3
            })
        );
        assert_eq!(
            Mesh::new(vec![[0.0; 3], [f64::NAN, 0.0, 0.0]], vec![]),
            Err(MeshError::NonFiniteVertex { vertex: 1 })
        );
    }

    #[test]
    fn scene_errors_name_the_object() {
        let obj = |name: &str, mesh: Mesh| SceneObject {
            name: name.into(),
            mesh,
            colour: [1, 2, 3],
        };
        let bad = Mesh {
            vertices: vec![],
            faces: vec![vec![0, 1, 2]],
        };
        let s = Scene {
            objects: vec![obj("peg", Mesh::cuboid([1.0; 3])), obj("hole", bad)],
        };
        let e = s.validate().unwrap_err();
        assert_eq!(
            e.to_string(),
            "object `hole`: face 0 refers to vertex 0, but there are 0"
        );
        let s = Scene {
            objects: vec![
                obj("peg", Mesh::cuboid([1.0; 3])),
                obj("peg", Mesh::default()),
            ],
        };
        assert_eq!(s.validate(), Err(SceneError::DuplicateName("peg".into())));
        let s = Scene {
            objects: vec![obj("", Mesh::default())],
        };
        assert_eq!(s.validate(), Err(SceneError::EmptyName { index: 0 }));
    }

    #[test]
    fn model_converts_face_for_face() {
        let model = ObjectModel::cuboid(nalgebra::Vector3::new(0.1, 0.2, 0.3));
        let m = Mesh::from_model(&model);
        assert_eq!(m.vertices.len(), 8);
        assert_eq!(m.faces.len(), 6);
        assert_eq!(m.edges().len(), model.edges.len());
        assert_eq!(m.validate(), Ok(()));
    }

    #[test]
    fn castle_cao_model_converts() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../../shared/data/visp-castle-simu/Models/chateau.cao"
        );
        if !Path::new(path).exists() {
            eprintln!("skipped: {path} not found");
            return;
        }
        let mesh = Mesh::from_cao(path).unwrap();
        assert!(!mesh.faces.is_empty() && mesh.vertices.len() >= 3);
        assert_eq!(mesh.validate(), Ok(()));
    }

    #[test]
    fn missing_cao_file_is_an_error() {
        assert!(Mesh::from_cao("/nonexistent/model.cao").is_err());
    }
}
