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
    #[error("camera {index} (`{name}`) needs a positive focal length and image size")]
    Camera { index: usize, name: String },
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

    /// The mesh moved by `pose` (its vertices in the frame `pose` maps from).
    pub fn transformed(mut self, pose: &Isometry3<f64>) -> Mesh {
        for v in &mut self.vertices {
            let w = pose * Point3::from(*v);
            *v = [w.x, w.y, w.z];
        }
        self
    }

    /// A box from `a` to `b` (object frame) with a square cross-section of
    /// half-width `half`: an arm link between two joint origins. A degenerate
    /// segment gives a cube of half-size `half` at `a`.
    pub fn segment(a: [f64; 3], b: [f64; 3], half: f64) -> Mesh {
        let (a, b) = (nalgebra::Vector3::from(a), nalgebra::Vector3::from(b));
        let axis = b - a;
        let len = axis.norm();
        let Some(z) = nalgebra::Unit::try_new(axis, 1e-9) else {
            let mut m = Mesh::cuboid([half; 3]);
            m.vertices.iter_mut().for_each(|v| {
                *v = [v[0] + a.x, v[1] + a.y, v[2] + a.z];
            });
            return m;
        };
        let helper = if z.x.abs() < 0.9 {
            nalgebra::Vector3::x()
        } else {
            nalgebra::Vector3::y()
        };
        let x = z.cross(&helper).normalize();
        let y = z.cross(&x);
        let centre = (a + b) / 2.0;
        let mut m = Mesh::cuboid([half, half, len / 2.0 + half]);
        for v in &mut m.vertices {
            let w = centre + x * v[0] + y * v[1] + z.into_inner() * v[2];
            *v = [w.x, w.y, w.z];
        }
        m
    }

    /// Links of a serial arm, one mesh per moving frame: link `i` (in frame
    /// `i`'s coordinates, posed by frame `i`'s world pose) joins frame `i`'s
    /// origin to frame `i - 1`'s. `frames` are the world poses of frames
    /// `0..=n` at any joint angles: for revolute DH links (`Rz(q) Tz(d)
    /// Tx(a) Rx(alpha)`) the previous origin seen from frame `i`,
    /// `(-a, -d sin alpha, -d cos alpha)`, does not depend on `q`.
    pub fn chain(frames: &[Isometry3<f64>], half: f64) -> Vec<Mesh> {
        frames
            .windows(2)
            .map(|w| {
                let prev = (w[1].inverse() * w[0]).translation.vector;
                Mesh::segment([prev.x, prev.y, prev.z], [0.0; 3], half)
            })
            .collect()
    }

    /// A square block of half-width `half` and height `height`, top face at
    /// z = 0, with a round bore of `radius` and `depth` (`sides` facets) down
    /// from the top: the hole block as it is, not a plain box.
    pub fn block_with_bore(half: f64, height: f64, radius: f64, depth: f64, sides: usize) -> Mesh {
        // A multiple of 8 puts rim points at the square's diagonals, where
        // the four top pieces meet.
        let sides = sides.max(8).div_ceil(8) * 8;
        let depth = depth.min(height);
        let mut vertices = Vec::new();
        let mut faces = Vec::new();
        // Outer top square corners 0..4, bottom 4..8.
        for &z in &[0.0, -height] {
            for (x, y) in [(-half, -half), (half, -half), (half, half), (-half, half)] {
                vertices.push([x, y, z]);
            }
        }
        faces.push(vec![4, 7, 6, 5]); // bottom
        for k in 0..4 {
            let (a, b) = (k, (k + 1) % 4);
            faces.push(vec![a, 4 + a, 4 + b, b]);
        }
        // The rim on the top (8..8+sides) and the bore's floor.
        let rim = vertices.len();
        for z in [0.0, -depth] {
            for i in 0..sides {
                let t = std::f64::consts::TAU * i as f64 / sides as f64;
                vertices.push([radius * t.cos(), radius * t.sin(), z]);
            }
        }
        let floor = rim + sides;
        // Bore wall, facing the bore's axis.
        for i in 0..sides {
            let j = (i + 1) % sides;
            faces.push(vec![rim + i, rim + j, floor + j, floor + i]);
        }
        faces.push((0..sides).map(|i| floor + i).collect());
        // Top: the square less the disc, in four pieces, one per side of the
        // square, each a corner-to-corner fan over a quarter of the rim.
        let angle = |i: usize| std::f64::consts::TAU * i as f64 / sides as f64;
        for k in 0..4 {
            // The square's side from corner k to k+1 faces the rim points whose
            // angles lie between the corners' angles.
            let (ca, cb) = (k, (k + 1) % 4);
            let start = std::f64::consts::FRAC_PI_4 * (2 * k as i32 - 3) as f64;
            let mut face = vec![ca, cb];
            let mut rims: Vec<usize> = (0..sides)
                .filter(|&i| {
                    let d = (angle(i) - start).rem_euclid(std::f64::consts::TAU);
                    d <= std::f64::consts::FRAC_PI_2 + 1e-9
                })
                .collect();
            rims.sort_by(|&i, &j| {
                let di = (angle(i) - start).rem_euclid(std::f64::consts::TAU);
                let dj = (angle(j) - start).rem_euclid(std::f64::consts::TAU);
                dj.total_cmp(&di)
            });
            face.extend(rims.into_iter().map(|i| rim + i));
            faces.push(face);
        }
        Mesh { vertices, faces }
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

/// What a renderer is given once: the workcell objects, the rig's cameras
/// (drawn as frusta, and as the camera panel's images) and the supervisors'
/// statecharts.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scene {
    pub objects: Vec<SceneObject>,
    pub cameras: Vec<SceneCamera>,
    pub charts: Vec<crate::chart::Chart>,
}

/// One of the rig's (real or simulated) cameras: a pinhole with its principal
/// point at the image centre.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneCamera {
    pub name: String,
    /// World-from-camera; x right, y down, z along the optic axis.
    pub pose: Isometry3<f64>,
    /// Focal length (pixels).
    pub focal_px: f64,
    /// Image size (pixels).
    pub width: u32,
    pub height: u32,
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
        for (index, c) in self.cameras.iter().enumerate() {
            if !(c.focal_px.is_finite() && c.focal_px > 0.0) || c.width == 0 || c.height == 0 {
                return Err(SceneError::Camera {
                    index,
                    name: c.name.clone(),
                });
            }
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
    /// The true (simulated) pose of tracked objects, drawn as a ghost beside
    /// the tracked pose in `poses`; the wire adds the error between them.
    pub true_poses: Vec<(String, Isometry3<f64>)>,
    /// Forces drawn as arrows (the contact force, the reflected force).
    pub forces: Vec<Force>,
    /// Named values plotted against time (`contact force (N)`, ...).
    pub signals: Vec<(String, f64)>,
    /// Transitions fired since the previous update, oldest first (from the
    /// runtime's trace records): the statecharts mark the last one.
    pub transitions: Vec<Transition>,
    /// Camera images, by index into [`Scene::cameras`].
    pub images: Vec<CameraImage>,
    /// Each tracked object's lock state as the tracker reports it
    /// (`Locked`, `Degraded` or `Lost`): the page badges the object with it
    /// and marks it under the tracking-error plot.
    pub locks: Vec<(String, String)>,
}

/// A force drawn as an arrow from `at`.
#[derive(Debug, Clone, PartialEq)]
pub struct Force {
    pub name: String,
    /// Where it acts (world, m).
    pub at: Point3<f64>,
    /// The force (world, N).
    pub newtons: nalgebra::Vector3<f64>,
}

/// One fired transition of a supervisor, as a trace record gives it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Transition {
    pub machine: String,
    pub event: String,
    pub from: String,
    pub to: String,
}

/// An image from one of the scene's cameras, row-major.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CameraImage {
    /// Index into [`Scene::cameras`].
    pub camera: usize,
    pub width: u32,
    pub height: u32,
    pub pixels: Pixels,
}

/// A camera image's pixels: 8-bit grey (the camera's own picture) or 8-bit
/// RGB (the picture with the tracker's model drawn over it).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Pixels {
    /// `width * height` bytes.
    Grey(Vec<u8>),
    /// `3 * width * height` bytes, red, green, blue.
    Rgb(Vec<u8>),
}

impl CameraImage {
    /// A grey image of camera `camera`.
    pub fn grey(camera: usize, width: u32, height: u32, grey: Vec<u8>) -> CameraImage {
        CameraImage {
            camera,
            width,
            height,
            pixels: Pixels::Grey(grey),
        }
    }

    /// An RGB image of camera `camera`.
    pub fn rgb(camera: usize, width: u32, height: u32, rgb: Vec<u8>) -> CameraImage {
        CameraImage {
            camera,
            width,
            height,
            pixels: Pixels::Rgb(rgb),
        }
    }

    /// Whether the pixels fill the image exactly (a renderer draws no other).
    pub fn is_whole(&self) -> bool {
        let n = self.width as usize * self.height as usize;
        match &self.pixels {
            Pixels::Grey(p) => p.len() == n,
            Pixels::Rgb(p) => p.len() == 3 * n,
        }
    }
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
            ..Default::default()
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
            ..Default::default()
        };
        assert_eq!(s.validate(), Err(SceneError::DuplicateName("peg".into())));
        let s = Scene {
            objects: vec![obj("", Mesh::default())],
            ..Default::default()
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

    #[test]
    fn a_segment_runs_from_one_end_to_the_other() {
        let m = Mesh::segment([0.0, 0.0, 0.0], [0.0, 0.3, 0.4], 0.02);
        assert_eq!(m.validate(), Ok(()));
        let c = m.centroid();
        assert!((c - Point3::new(0.0, 0.15, 0.2)).norm() < 1e-12);
        let far = m
            .vertices
            .iter()
            .map(|v| nalgebra::Vector3::from(*v).norm())
            .fold(0.0, f64::max);
        assert!(far > 0.5 && far < 0.55, "{far}");
        // Outward faces: the wire's triangles all have area.
        assert_eq!(crate::wire::triangles(&m).len(), 12);
        let point = Mesh::segment([1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.1);
        assert!((point.centroid() - Point3::new(1.0, 0.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn the_block_has_a_bore_open_at_the_top() {
        let m = Mesh::block_with_bore(0.05, 0.04, 0.01, 0.03, 12);
        assert_eq!(m.validate(), Ok(()));
        // Rounded up to 16 sides: 8 box corners, 16 rim and 16 floor points.
        assert_eq!(m.vertices.len(), 8 + 32);
        // The top's area is the square less the disc (the triangles of faces
        // facing +z at z = 0).
        let tris = crate::wire::triangles(&m);
        let up: f64 = tris
            .iter()
            .map(|t| {
                let [a, b, c] = [t[0], t[1], t[2]].map(|i| Point3::from(m.vertices[i]));
                ((b - a).cross(&(c - a)).z / 2.0, a.z)
            })
            .filter(|&(_, z)| z.abs() < 1e-12)
            .map(|(area, _)| area)
            .sum();
        let polygon = 16.0 / 2.0 * 0.01f64.powi(2) * (std::f64::consts::TAU / 16.0).sin();
        assert!((up - (0.1f64.powi(2) - polygon)).abs() < 1e-9, "{up}");
        // The bore's floor is at its depth, facing up.
        assert!(m.vertices.iter().any(|v| (v[2] + 0.03).abs() < 1e-12));
    }

    #[test]
    fn cameras_need_a_focal_length_and_a_size() {
        let s = Scene {
            cameras: vec![SceneCamera {
                name: "left".into(),
                pose: Isometry3::identity(),
                focal_px: 0.0,
                width: 640,
                height: 480,
            }],
            ..Default::default()
        };
        assert_eq!(
            s.validate().unwrap_err().to_string(),
            "camera 0 (`left`) needs a positive focal length and image size"
        );
    }

    #[test]
    fn chain_links_join_the_frames_origins() {
        // Two links along x then y, posed by their frames.
        let f0 = Isometry3::identity();
        let f1 = Isometry3::translation(0.3, 0.0, 0.0);
        let f2 = f1 * Isometry3::translation(0.0, 0.2, 0.0);
        let links = Mesh::chain(&[f0, f1, f2], 0.01);
        assert_eq!(links.len(), 2);
        let world_centre = |m: &Mesh, f: &Isometry3<f64>| f * m.centroid();
        assert!((world_centre(&links[0], &f1) - Point3::new(0.15, 0.0, 0.0)).norm() < 1e-12);
        assert!((world_centre(&links[1], &f2) - Point3::new(0.3, 0.1, 0.0)).norm() < 1e-12);
    }
}
