//! Reading ViSP's simulated castle sequence (`visp-castle-simu`).
//!
//! Layout of the data folder:
//!
//! ```text
//! Models/chateau.cao            castle (loads chateau_parts/*.cao)
//! Models/cube.cao               a cube placed beside it (see castle_cube_placement)
//! Config/chateau.xml            <camera><px/><py/><u0/><v0/></camera>
//! Images/Image_0001.png ...     640x480 grayscale frames
//! CameraPose/Camera_001.txt ... ground truth cMo per frame, 4x4 row-major
//! ```
//!
//! ViSP's `cMo` takes object (here: world) points into the camera frame with
//! the same conventions as [`crate::camera`] (z forward, v down, positive
//! `px = fx`, `py = fy`), so `Camera::from_pose(intrinsics, &cMo)` is the
//! camera of a frame. No distortion is modelled (the sequence has none).

use crate::camera::{Camera, Intrinsics};
use crate::model::{ObjectModel, cao};
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use std::path::{Path, PathBuf};

/// Why the castle data could not be read.
#[derive(Debug, thiserror::Error)]
pub enum VispError {
    #[error("cannot read {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: {message}")]
    Format { path: PathBuf, message: String },
    #[error(transparent)]
    Model(#[from] cao::CaoError),
}

fn read(path: &Path) -> Result<String, VispError> {
    std::fs::read_to_string(path).map_err(|source| VispError::Io {
        path: path.to_path_buf(),
        source,
    })
}

fn format_error(path: &Path, message: impl Into<String>) -> VispError {
    VispError::Format {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// Parse a 4x4 homogeneous matrix (16 numbers, row-major) into a rigid
/// transform; the rotation is re-orthonormalised.
pub fn parse_homogeneous(text: &str, path: &Path) -> Result<Isometry3<f64>, VispError> {
    let values = text
        .split_whitespace()
        .map(|w| {
            w.parse::<f64>()
                .map_err(|_| format_error(path, format!("`{w}` is not a number")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    if values.len() != 16 {
        return Err(format_error(
            path,
            format!("expected 16 numbers, found {}", values.len()),
        ));
    }
    let m = |r: usize, c: usize| values[4 * r + c];
    let last = [m(3, 0), m(3, 1), m(3, 2), m(3, 3)];
    if (last[0].abs() + last[1].abs() + last[2].abs() + (last[3] - 1.0).abs()) > 1e-6 {
        return Err(format_error(path, "last row must be 0 0 0 1"));
    }
    let r = Matrix3::from_fn(m);
    let det = r.determinant();
    let orthogonality = (r.transpose() * r - Matrix3::identity()).abs().max();
    if det <= 0.0 || orthogonality > 1e-3 {
        return Err(format_error(path, "the 3x3 block is not a rotation"));
    }
    let rotation = Rotation3::from_matrix_eps(&r, 1e-12, 100, Rotation3::identity());
    Ok(Isometry3::from_parts(
        Translation3::new(m(0, 3), m(1, 3), m(2, 3)),
        UnitQuaternion::from_rotation_matrix(&rotation),
    ))
}

/// Read a `CameraPose/Camera_NNN.txt` file (the camera_from_object `cMo`).
pub fn read_cmo(path: impl AsRef<Path>) -> Result<Isometry3<f64>, VispError> {
    let path = path.as_ref();
    parse_homogeneous(&read(path)?, path)
}

/// The text between `<tag>` and `</tag>`.
fn element<'a>(xml: &'a str, tag: &str) -> Option<&'a str> {
    let open = format!("<{tag}>");
    let close = format!("</{tag}>");
    let start = xml.find(&open)? + open.len();
    let end = start + xml[start..].find(&close)?;
    Some(&xml[start..end])
}

/// Parse the `<camera>` intrinsics (`px py u0 v0`) of a ViSP XML configuration.
pub fn parse_intrinsics(xml: &str, path: &Path) -> Result<Intrinsics, VispError> {
    let camera = element(xml, "camera").ok_or_else(|| format_error(path, "no <camera> element"))?;
    let value = |tag: &str| -> Result<f64, VispError> {
        let text = element(camera, tag)
            .ok_or_else(|| format_error(path, format!("<camera> has no <{tag}>")))?;
        text.trim()
            .parse::<f64>()
            .map_err(|_| format_error(path, format!("<{tag}> is not a number: `{}`", text.trim())))
    };
    let k = Intrinsics {
        fx: value("px")?,
        fy: value("py")?,
        u0: value("u0")?,
        v0: value("v0")?,
    };
    if !(k.fx > 0.0 && k.fy > 0.0) {
        return Err(format_error(path, "px and py must be positive"));
    }
    Ok(k)
}

/// Read the intrinsics of a ViSP XML configuration file.
pub fn read_intrinsics(path: impl AsRef<Path>) -> Result<Intrinsics, VispError> {
    let path = path.as_ref();
    parse_intrinsics(&read(path)?, path)
}

/// Where ViSP's own castle test places `cube.cao` in the castle frame:
/// `t = (-0.2, 0.12, -0.15)` m, rotation rows `(-1 0 0), (0 0 1), (0 1 0)`.
pub fn castle_cube_placement() -> Isometry3<f64> {
    let r = Matrix3::new(-1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0);
    Isometry3::from_parts(
        Translation3::new(-0.2, 0.12, -0.15),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)),
    )
}

/// The castle sequence: intrinsics, ground truth and frames.
#[derive(Clone, Debug)]
pub struct CastleSequence {
    pub root: PathBuf,
    pub intrinsics: Intrinsics,
    /// Ground-truth `cMo` (camera_from_world, the castle frame being the
    /// world) per frame, in frame order.
    pub poses: Vec<Isometry3<f64>>,
    /// Image files, in frame order (same length as `poses`).
    pub images: Vec<PathBuf>,
}

/// Files in `dir` whose names start with `prefix` and end with `suffix`, sorted.
fn numbered_files(dir: &Path, prefix: &str, suffix: &str) -> Result<Vec<PathBuf>, VispError> {
    let entries = std::fs::read_dir(dir).map_err(|source| VispError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with(prefix) && n.ends_with(suffix))
        })
        .collect();
    files.sort();
    Ok(files)
}

impl CastleSequence {
    /// Open the data folder (e.g. `../shared/data/visp-castle-simu`).
    pub fn open(root: impl AsRef<Path>) -> Result<CastleSequence, VispError> {
        let root = root.as_ref().to_path_buf();
        let intrinsics = read_intrinsics(root.join("Config/chateau.xml"))?;
        let pose_files = numbered_files(&root.join("CameraPose"), "Camera_", ".txt")?;
        let poses = pose_files
            .iter()
            .map(read_cmo)
            .collect::<Result<Vec<_>, _>>()?;
        let images = numbered_files(&root.join("Images"), "Image_", ".png")?;
        if images.len() != poses.len() || poses.is_empty() {
            return Err(format_error(
                &root,
                format!("{} images but {} poses", images.len(), poses.len()),
            ));
        }
        Ok(CastleSequence {
            root,
            intrinsics,
            poses,
            images,
        })
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.poses.len()
    }

    /// Whether the sequence has no frames (never true once opened).
    pub fn is_empty(&self) -> bool {
        self.poses.is_empty()
    }

    /// The ground-truth camera of frame `i` (castle frame = world).
    pub fn camera(&self, i: usize) -> Option<Camera> {
        self.poses
            .get(i)
            .map(|p| Camera::from_pose(self.intrinsics, p))
    }

    /// The castle model alone.
    pub fn castle_model(&self) -> Result<ObjectModel, VispError> {
        Ok(cao::load(self.root.join("Models/chateau.cao"))?)
    }

    /// The castle with the cube at [`castle_cube_placement`], as one model in
    /// the castle frame (the model ViSP's test tracks).
    pub fn castle_with_cube(&self) -> Result<ObjectModel, VispError> {
        let castle = self.castle_model()?;
        let cube = cao::load(self.root.join("Models/cube.cao"))?;
        Ok(castle.merged(&cube.transformed(&castle_cube_placement())))
    }

    /// The object pose `world_from_object` in camera-as-world terms: with the
    /// camera at the world origin (identity extrinsics), the castle is at
    /// `cMo` of frame `i`. Useful when tracking an object from a fixed camera.
    pub fn object_pose_in_camera(&self, i: usize) -> Option<Isometry3<f64>> {
        self.poses.get(i).copied()
    }
}

/// The camera at the world origin looking along +z (identity extrinsics).
pub fn camera_at_origin(intrinsics: Intrinsics) -> Camera {
    Camera {
        fx: intrinsics.fx,
        fy: intrinsics.fy,
        u0: intrinsics.u0,
        v0: intrinsics.v0,
        rotation: Vector3::zeros(),
        translation: Vector3::zeros(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Point3;

    #[test]
    fn parses_a_pose_file() {
        let text = "1 0 0 0.1\n0 -1 0 0.2\n0 0 -1 0.5\n0 0 0 1\n";
        let p = parse_homogeneous(text, Path::new("c.txt")).unwrap();
        assert_relative_eq!(
            p * Point3::new(0.0, 1.0, 1.0),
            Point3::new(0.1, -0.8, -0.5),
            epsilon = 1e-12
        );
    }

    #[test]
    fn rejects_bad_pose_files() {
        let p = Path::new("c.txt");
        let e = parse_homogeneous("1 0 0 0\n0 1 0 0\n0 0 1 0\n", p).unwrap_err();
        assert!(
            e.to_string().contains("expected 16 numbers, found 12"),
            "{e}"
        );
        let e = parse_homogeneous("1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 2", p).unwrap_err();
        assert!(e.to_string().contains("0 0 0 1"), "{e}");
        let e = parse_homogeneous("2 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1", p).unwrap_err();
        assert!(e.to_string().contains("not a rotation"), "{e}");
        let e = parse_homogeneous("1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 x", p).unwrap_err();
        assert!(e.to_string().contains("`x`"), "{e}");
    }

    #[test]
    fn parses_intrinsics() {
        let xml = "<conf><x><px>1</px></x><camera>\n<px>700</px><py>710</py><u0>320</u0><v0>240</v0></camera></conf>";
        let k = parse_intrinsics(xml, Path::new("a.xml")).unwrap();
        assert_eq!(
            k,
            Intrinsics {
                fx: 700.0,
                fy: 710.0,
                u0: 320.0,
                v0: 240.0
            }
        );
        let e = parse_intrinsics("<camera><px>7</px></camera>", Path::new("a.xml")).unwrap_err();
        assert!(e.to_string().contains("no <py>"), "{e}");
    }

    #[test]
    fn cube_placement_is_a_rotation() {
        let p = castle_cube_placement();
        assert_relative_eq!(
            p * Point3::new(1.0, 2.0, 3.0),
            Point3::new(-1.2, 0.12 + 3.0, -0.15 + 2.0),
            epsilon = 1e-12
        );
    }

    fn data() -> Option<CastleSequence> {
        let root =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/visp-castle-simu");
        if !root.is_dir() {
            eprintln!("skipped: {} not found", root.display());
            return None;
        }
        Some(CastleSequence::open(root).unwrap())
    }

    #[test]
    fn castle_sequence_opens_and_projects_into_the_image() {
        let Some(seq) = data() else { return };
        assert_eq!(seq.len(), 40);
        assert_eq!(seq.intrinsics.fx, 700.0);
        let model = seq.castle_with_cube().unwrap();
        assert_eq!(model.points.len(), 14 + 10);
        let cfg = crate::visibility::VisibilityConfig::default();
        for i in 0..seq.len() {
            let cam = seq.camera(i).unwrap();
            let facing =
                crate::visibility::facing_faces(&model, &Isometry3::identity(), &cam, &cfg);
            assert!(facing.iter().filter(|f| **f).count() >= 3, "frame {i}");
            // Everything is in front of the camera; the cube leaves the image
            // for a while, the tower front stays in it.
            assert!(model.points.iter().all(|p| cam.project(p).is_some()));
            let px = cam.project(&model.face_center(1)).unwrap();
            let inside = (0.0..640.0).contains(&px.x) && (0.0..480.0).contains(&px.y);
            assert!(facing[1] && inside, "frame {i}: tower front at {px}");
        }
        // Frame 1: the cube is left of the tower (see Images/Image_0001.png).
        let cam = seq.camera(0).unwrap();
        let cube_u = cam.project(&model.points[14]).unwrap().x;
        let tower_u = cam.project(&model.points[6]).unwrap().x;
        assert!(cube_u < tower_u);
    }
}

#[cfg(test)]
mod render_check {
    use super::*;
    use crate::render::{CameraView, Mesh, RenderConfig, Renderer, SceneObject};

    /// The renderer, driven by the ground-truth cameras, must cover the same
    /// pixels as the objects in ViSP's own images: this pins down the camera
    /// conventions (axes, principal point, pixel centres) against ViSP.
    #[test]
    fn rendered_castle_matches_the_visp_images() {
        let root =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/visp-castle-simu");
        if !root.is_dir() {
            eprintln!("skipped: {} not found", root.display());
            return;
        }
        let seq = CastleSequence::open(&root).unwrap();
        let model = seq.castle_with_cube().unwrap();
        let objects = [SceneObject::new(
            Mesh::from_model(&model, 1.0),
            Isometry3::identity(),
        )];
        let config = RenderConfig {
            background: 0.0,
            noise_sigma: 0.0,
            supersample: 1,
            lighting: crate::render::Lighting {
                ambient: 1.0,
                diffuse: 0.0,
                ..Default::default()
            },
            ..RenderConfig::default()
        };
        let mut renderer = Renderer::new(config);
        for i in [0, 20, 39] {
            let view = CameraView {
                camera: seq.camera(i).unwrap(),
                width: 640,
                height: 480,
            };
            let mask = renderer.render(&view, 0, &objects, 0);
            let real = crate::source::sequence::read_gray(&seq.images[i]).unwrap();
            // The background of the ViSP images is a flat dark gray (~64).
            let bg = real.get_pixel(2, 2).0[0] as i32;
            let (mut both, mut either) = (0usize, 0usize);
            for (m, r) in mask.as_raw().iter().zip(real.as_raw()) {
                let ours = *m > 128;
                let theirs = (*r as i32 - bg).abs() > 6;
                both += (ours && theirs) as usize;
                either += (ours || theirs) as usize;
            }
            // The images show more than the .cao models (the pillar under the
            // tower), so check that what we draw is there, and that it is most
            // of what is there.
            let drawn = mask.as_raw().iter().filter(|m| **m > 128).count();
            let precision = both as f64 / drawn as f64;
            let iou = both as f64 / either as f64;
            if std::env::var_os("VISION_DUMP").is_some() {
                mask.save(format!("/tmp/castle_mask_{i}.png")).unwrap();
            }
            assert!(
                precision > 0.98 && iou > 0.75,
                "frame {i}: precision {precision:.3}, overlap {iou:.3}"
            );
        }
    }
}
