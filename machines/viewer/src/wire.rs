//! The web viewer's WebSocket messages (JSON text frames), server to page.
//!
//! On connect the page gets a `scene` message, then the latest `update` (if
//! any), then every `update` published after it (older ones are dropped for a
//! slow page, never queued):
//!
//! ```text
//! {"type":"scene","objects":[{"name":..,"colour":[r,g,b],
//!   "vertices":[[x,y,z],..],"faces":[[i,j,k,..],..],"edges":[[a,b],..],
//!   "triangles":[[i,j,k,face],..]}],
//!   "cameras":[{"name":..,"pose":POSE,"focal_px":..,"width":..,"height":..}],
//!   "charts":[{"machine":..,"initial":i,"states":[{"name":..,"parent":i|null,
//!     "rows":[{"event":..,"next":..,"actions":[..]}]}]}]}
//! {"type":"update","time_s":..,"camera":{"id":..,"fov_y_deg":..,"pose":POSE},
//!   "poses":[{"name":..,"pose":POSE}],"states":[{"machine":..,"state":..}],
//!   "true_poses":[{"name":..,"pose":POSE}],
//!   "errors":[{"name":..,"mm":..,"deg":..}],
//!   "forces":[{"name":..,"at":[x,y,z],"newtons":[x,y,z]}],
//!   "signals":[{"name":..,"value":..}],
//!   "transitions":[{"machine":..,"event":..,"from":..,"to":..}],
//!   "images":[{"camera":i,"width":..,"height":..,"grey"|"rgb":BASE64}],
//!   "locks":[{"name":..,"state":..}]}
//! {"type":"replay","updates":[UPDATE,..]}
//! ```
//!
//! `errors` is, for each object in both `poses` and `true_poses`, the
//! distance between the two origins (mm) and the angle of the rotation
//! between them (degrees). `replay` replaces the live stream after the run:
//! every recorded update, oldest first, for the page's time slider.
//! An image carries `grey` (one byte a pixel) or `rgb` (three, with the
//! tracker's model drawn in); `locks` is each tracked object's lock state
//! (`Locked`, `Degraded`, `Lost`).
//!
//! `triangles` cover the faces (concave ones ear-clipped), counter-clockwise
//! from outside like the faces, each with the index of its face; `edges` are the faces' unique boundary
//! segments. `POSE` is `{"r":[9 numbers, row-major],"t":[x,y,z]}`, the world-from-frame
//! rotation matrix and translation.

use crate::chart::Chart;
use crate::scene::{Mesh, Pixels, Scene, ViewUpdate};
use base64::Engine as _;
use nalgebra::{Isometry3, Point3, Unit};
use serde::Serialize;
use vision::model::{newell_normal, triangulate_polygon};

#[derive(Serialize)]
struct Pose {
    r: [f64; 9],
    t: [f64; 3],
}

impl From<&Isometry3<f64>> for Pose {
    fn from(p: &Isometry3<f64>) -> Pose {
        let m = p.rotation.to_rotation_matrix();
        let m = m.matrix();
        let mut r = [0.0; 9];
        for i in 0..3 {
            for j in 0..3 {
                r[3 * i + j] = m[(i, j)];
            }
        }
        let t = p.translation.vector;
        Pose {
            r,
            t: [t.x, t.y, t.z],
        }
    }
}

#[derive(Serialize)]
struct SceneObjectMsg<'a> {
    name: &'a str,
    colour: [u8; 3],
    vertices: &'a [[f64; 3]],
    faces: &'a [Vec<usize>],
    edges: Vec<[usize; 2]>,
    triangles: Vec<[usize; 4]>,
}

#[derive(Serialize)]
#[serde(tag = "type", rename = "scene")]
struct SceneMsg<'a> {
    objects: Vec<SceneObjectMsg<'a>>,
    cameras: Vec<SceneCameraMsg<'a>>,
    charts: &'a [Chart],
}

#[derive(Serialize)]
struct SceneCameraMsg<'a> {
    name: &'a str,
    pose: Pose,
    focal_px: f64,
    width: u32,
    height: u32,
}

#[derive(Serialize)]
struct ErrorMsg<'a> {
    name: &'a str,
    mm: f64,
    deg: f64,
}

#[derive(Serialize)]
struct ForceMsg<'a> {
    name: &'a str,
    at: [f64; 3],
    newtons: [f64; 3],
}

#[derive(Serialize)]
struct SignalMsg<'a> {
    name: &'a str,
    value: f64,
}

#[derive(Serialize)]
struct TransitionMsg<'a> {
    machine: &'a str,
    event: &'a str,
    from: &'a str,
    to: &'a str,
}

#[derive(Serialize)]
struct ImageMsg {
    camera: usize,
    width: u32,
    height: u32,
    #[serde(skip_serializing_if = "Option::is_none")]
    grey: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    rgb: Option<String>,
}

#[derive(Serialize)]
struct LockMsg<'a> {
    name: &'a str,
    state: &'a str,
}

#[derive(Serialize)]
struct CameraMsg {
    id: usize,
    fov_y_deg: f64,
    pose: Pose,
}

#[derive(Serialize)]
struct NamedPose<'a> {
    name: &'a str,
    pose: Pose,
}

#[derive(Serialize)]
struct StateMsg<'a> {
    machine: &'a str,
    state: &'a str,
}

#[derive(Serialize)]
#[serde(tag = "type", rename = "update")]
struct UpdateMsg<'a> {
    time_s: f64,
    camera: CameraMsg,
    poses: Vec<NamedPose<'a>>,
    states: Vec<StateMsg<'a>>,
    true_poses: Vec<NamedPose<'a>>,
    errors: Vec<ErrorMsg<'a>>,
    forces: Vec<ForceMsg<'a>>,
    signals: Vec<SignalMsg<'a>>,
    transitions: Vec<TransitionMsg<'a>>,
    images: Vec<ImageMsg>,
    locks: Vec<LockMsg<'a>>,
}

fn named_poses(poses: &[(String, Isometry3<f64>)]) -> Vec<NamedPose<'_>> {
    poses
        .iter()
        .map(|(name, pose)| NamedPose {
            name,
            pose: Pose::from(pose),
        })
        .collect()
}

/// For each object with both a shown and a true pose: the distance between
/// them (mm) and the angle between their orientations (degrees).
pub fn pose_errors(update: &ViewUpdate) -> Vec<(&str, f64, f64)> {
    update
        .poses
        .iter()
        .filter_map(|(name, shown)| {
            let (_, truth) = update.true_poses.iter().find(|(n, _)| n == name)?;
            let d = truth.inverse() * shown;
            Some((
                name.as_str(),
                d.translation.vector.norm() * 1e3,
                d.rotation.angle().to_degrees(),
            ))
        })
        .collect()
}

/// Triangles covering every face: vertex indices of the mesh and the face's
/// index. Faces of no area are left out.
pub fn triangles(mesh: &Mesh) -> Vec<[usize; 4]> {
    let mut out = Vec::new();
    for (fi, face) in mesh.faces.iter().enumerate() {
        let Some(points) = face
            .iter()
            .map(|&i| mesh.vertices.get(i).map(|v| Point3::from(*v)))
            .collect::<Option<Vec<_>>>()
        else {
            continue;
        };
        let Some(normal) = Unit::try_new(newell_normal(&points), 1e-12) else {
            continue;
        };
        for t in triangulate_polygon(&points, &normal) {
            out.push([face[t[0]], face[t[1]], face[t[2]], fi]);
        }
    }
    out
}

/// The `scene` message.
pub fn scene_message(scene: &Scene) -> String {
    let msg = SceneMsg {
        objects: scene
            .objects
            .iter()
            .map(|o| SceneObjectMsg {
                name: &o.name,
                colour: o.colour,
                vertices: &o.mesh.vertices,
                faces: &o.mesh.faces,
                edges: o.mesh.edges(),
                triangles: triangles(&o.mesh),
            })
            .collect(),
        cameras: scene
            .cameras
            .iter()
            .map(|c| SceneCameraMsg {
                name: &c.name,
                pose: Pose::from(&c.pose),
                focal_px: c.focal_px,
                width: c.width,
                height: c.height,
            })
            .collect(),
        charts: &scene.charts,
    };
    // Plain structs of numbers and strings: serialisation cannot fail.
    serde_json::to_string(&msg).unwrap_or_default()
}

/// An `update` message. Non-finite numbers become `null` (the page skips
/// what it cannot draw).
pub fn update_message(update: &ViewUpdate) -> String {
    update_json(update, true)
}

/// The `update` message less its camera images: what the replay records
/// (a run's worth of images would not fit a page).
pub fn update_message_without_images(update: &ViewUpdate) -> String {
    update_json(update, false)
}

fn update_json(update: &ViewUpdate, with_images: bool) -> String {
    let msg = UpdateMsg {
        time_s: update.time_s,
        camera: CameraMsg {
            id: update.camera.id,
            fov_y_deg: update.camera.fov_y_deg,
            pose: Pose::from(&update.camera.pose),
        },
        poses: named_poses(&update.poses),
        states: update
            .states
            .iter()
            .map(|(machine, state)| StateMsg { machine, state })
            .collect(),
        true_poses: named_poses(&update.true_poses),
        errors: pose_errors(update)
            .into_iter()
            .map(|(name, mm, deg)| ErrorMsg { name, mm, deg })
            .collect(),
        forces: update
            .forces
            .iter()
            .map(|f| ForceMsg {
                name: &f.name,
                at: [f.at.x, f.at.y, f.at.z],
                newtons: [f.newtons.x, f.newtons.y, f.newtons.z],
            })
            .collect(),
        signals: update
            .signals
            .iter()
            .map(|(name, value)| SignalMsg {
                name,
                value: *value,
            })
            .collect(),
        transitions: update
            .transitions
            .iter()
            .map(|t| TransitionMsg {
                machine: &t.machine,
                event: &t.event,
                from: &t.from,
                to: &t.to,
            })
            .collect(),
        images: update
            .images
            .iter()
            .filter(|i| with_images && i.is_whole())
            .map(|i| {
                let b64 = |p: &[u8]| Some(base64::engine::general_purpose::STANDARD.encode(p));
                let (grey, rgb) = match &i.pixels {
                    Pixels::Grey(p) => (b64(p), None),
                    Pixels::Rgb(p) => (None, b64(p)),
                };
                ImageMsg {
                    camera: i.camera,
                    width: i.width,
                    height: i.height,
                    grey,
                    rgb,
                }
            })
            .collect(),
        locks: update
            .locks
            .iter()
            .map(|(name, state)| LockMsg { name, state })
            .collect(),
    };
    serde_json::to_string(&msg).unwrap_or_default()
}

/// The `replay` message over recorded `update` messages (already JSON).
pub fn replay_message<S: AsRef<str>>(updates: &[S]) -> String {
    let total: usize = updates.iter().map(|u| u.as_ref().len() + 1).sum();
    let mut out = String::with_capacity(total + 32);
    out.push_str(r#"{"type":"replay","updates":["#);
    for (i, u) in updates.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        out.push_str(u.as_ref());
    }
    out.push_str("]}");
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Camera, SceneObject};
    use nalgebra::{Translation3, UnitQuaternion, Vector3};

    #[test]
    fn scene_message_snapshot() {
        let scene = Scene {
            objects: vec![SceneObject {
                name: "peg".into(),
                mesh: Mesh {
                    vertices: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
                    faces: vec![vec![0, 1, 2]],
                },
                colour: [200, 100, 50],
            }],
            ..Default::default()
        };
        insta::assert_snapshot!(scene_message(&scene));
    }

    #[test]
    fn update_message_snapshot() {
        let pose = Isometry3::from_parts(
            Translation3::new(0.1, 0.2, 0.3),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2),
        );
        let update = ViewUpdate {
            time_s: 1.5,
            camera: Camera {
                id: 1,
                pose: Isometry3::translation(0.0, 0.0, -1.0),
                fov_y_deg: 45.0,
            },
            poses: vec![("peg".into(), pose)],
            states: vec![("teleop".into(), "Teleoperating".into())],
            ..Default::default()
        };
        let text = update_message(&update);
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        // Rotation about z by 90 degrees: row-major [[0,-1,0],[1,0,0],[0,0,1]].
        let r: Vec<f64> = v["poses"][0]["pose"]["r"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| (x.as_f64().unwrap() * 1e9).round() / 1e9)
            .collect();
        assert_eq!(r, vec![0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
        insta::assert_snapshot!(text);
    }

    #[test]
    fn concave_faces_are_ear_clipped_and_degenerate_ones_dropped() {
        // An L-shaped hexagon: a fan from vertex 0 would cover the notch.
        let l = Mesh {
            vertices: vec![
                [0.0, 0.0, 0.0],
                [2.0, 0.0, 0.0],
                [2.0, 1.0, 0.0],
                [1.0, 1.0, 0.0],
                [1.0, 2.0, 0.0],
                [0.0, 2.0, 0.0],
            ],
            faces: vec![vec![0, 1, 2, 3, 4, 5], vec![0, 1, 0]],
        };
        let tris = triangles(&l);
        assert_eq!(tris.len(), 4);
        let area: f64 = tris
            .iter()
            .map(|t| {
                assert_eq!(t[3], 0);
                let [a, b, c] = [t[0], t[1], t[2]].map(|i| Point3::from(l.vertices[i]));
                (b - a).cross(&(c - a)).z / 2.0
            })
            .inspect(|&a| assert!(a > 0.0, "clockwise triangle"))
            .sum();
        assert!((area - 3.0).abs() < 1e-12);
        assert_eq!(triangles(&Mesh::cuboid([1.0; 3])).len(), 12);
    }

    #[test]
    fn non_finite_numbers_become_null() {
        let update = ViewUpdate {
            time_s: f64::NAN,
            ..ViewUpdate::default()
        };
        let v: serde_json::Value = serde_json::from_str(&update_message(&update)).unwrap();
        assert!(v["time_s"].is_null());
    }

    #[test]
    fn errors_images_and_transitions_reach_the_message() {
        use crate::scene::{CameraImage, Force, Transition};
        let truth = Isometry3::translation(0.1, 0.0, 0.0);
        let shown = Isometry3::from_parts(
            Translation3::new(0.1, 0.003, 0.004),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 2f64.to_radians()),
        );
        let update = ViewUpdate {
            poses: vec![("peg".into(), shown), ("hole".into(), truth)],
            true_poses: vec![("peg".into(), truth)],
            forces: vec![Force {
                name: "contact".into(),
                at: Point3::new(0.0, 0.0, 0.1),
                newtons: Vector3::new(0.0, 0.0, -2.5),
            }],
            signals: vec![("contact force (N)".into(), 2.5)],
            transitions: vec![Transition {
                machine: "teleop".into(),
                event: "Touch".into(),
                from: "Free".into(),
                to: "Contact".into(),
            }],
            images: vec![
                CameraImage::grey(1, 2, 1, vec![0, 255]),
                // The wrong size: left out, not sent half-drawn.
                CameraImage::grey(2, 2, 2, vec![0]),
                CameraImage::rgb(0, 1, 1, vec![255, 0, 0]),
                CameraImage::rgb(0, 1, 1, vec![255, 0]),
            ],
            locks: vec![("peg".into(), "Lost".into())],
            ..ViewUpdate::default()
        };
        let v: serde_json::Value = serde_json::from_str(&update_message(&update)).unwrap();
        let e = &v["errors"];
        assert_eq!(e.as_array().unwrap().len(), 1, "only objects with a truth");
        assert_eq!(e[0]["name"], "peg");
        assert!((e[0]["mm"].as_f64().unwrap() - 5.0).abs() < 1e-9);
        assert!((e[0]["deg"].as_f64().unwrap() - 2.0).abs() < 1e-9);
        assert_eq!(v["forces"][0]["newtons"][2], -2.5);
        assert_eq!(v["signals"][0]["value"], 2.5);
        assert_eq!(v["transitions"][0]["to"], "Contact");
        assert_eq!(v["images"].as_array().unwrap().len(), 2);
        assert_eq!(v["images"][0]["grey"], "AP8=");
        assert!(v["images"][0]["rgb"].is_null());
        assert_eq!(v["images"][1]["rgb"], "/wAA");
        assert_eq!(v["locks"][0]["name"], "peg");
        assert_eq!(v["locks"][0]["state"], "Lost");
        let bare: serde_json::Value =
            serde_json::from_str(&update_message_without_images(&update)).unwrap();
        assert_eq!(bare["images"].as_array().unwrap().len(), 0);
        assert_eq!(bare["errors"], v["errors"]);
    }

    #[test]
    fn replay_wraps_the_recorded_updates_in_order() {
        let a = update_message(&ViewUpdate {
            time_s: 1.0,
            ..ViewUpdate::default()
        });
        let b = update_message(&ViewUpdate {
            time_s: 2.0,
            ..ViewUpdate::default()
        });
        let v: serde_json::Value = serde_json::from_str(&replay_message(&[a, b])).unwrap();
        assert_eq!(v["type"], "replay");
        assert_eq!(v["updates"][1]["time_s"], 2.0);
        let empty: serde_json::Value = serde_json::from_str(&replay_message::<&str>(&[])).unwrap();
        assert_eq!(empty["updates"].as_array().unwrap().len(), 0);
    }
}
