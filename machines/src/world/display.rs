//! What the web viewer is given in the whole-rig run: the workcell's objects
//! once ([`scene`]) and, each time the view controller publishes, its camera,
//! the displayed poses and the supervisors' states ([`update`]); [`arm`],
//! [`forces`], [`signals`] and [`transition`] turn the rest of the rig's
//! data into the update's other fields.

use super::layout::Workcell;
use super::scenario::Progress;
use kinematics::{Joints, Puma560};
use nalgebra::{Isometry3, Point3, Vector3};
use viewer::{
    Camera, CameraImage, Chart, Force, Mesh, Scene, SceneCamera, SceneObject, Transition,
    ViewUpdate,
};

/// The supervisors' dialogs, built into the binary.
const DIALOGS: [(&str, &str, &[u8]); 3] = [
    (
        "teleop",
        "teleop.fsm",
        include_bytes!("../../fsm/teleop.fsm"),
    ),
    (
        "tracker",
        "tracker.fsm",
        include_bytes!("../../fsm/tracker.fsm"),
    ),
    ("view", "view.fsm", include_bytes!("../../fsm/view.fsm")),
];

/// [`scene_with_arm`] for the whole rig's arm (`WholeRig::workcell` lays the
/// cell out for the default rig, whose Puma this is).
pub fn scene(cell: &Workcell) -> Scene {
    scene_with_arm(cell, &drivers::sim::RigConfig::default().puma)
}

/// The arm's links (named `link1`..), the table, the block with its bore,
/// the peg, the three cameras and the supervisors' statecharts.
pub fn scene_with_arm(cell: &Workcell, puma: &Puma560) -> Scene {
    let s = &cell.spec;
    let rest = frames(puma, &cell.slave_start);
    // Placed at the starting joints, so the arm stands right before any
    // update names its links; [`arm`] moves them from there.
    let mut objects: Vec<SceneObject> = Mesh::chain(&rest, 0.03)
        .into_iter()
        .zip(rest.iter().skip(1))
        .enumerate()
        .map(|(i, (mesh, at))| SceneObject {
            name: format!("link{}", i + 1),
            mesh: mesh.transformed(at),
            colour: [70, 110, 200],
        })
        .collect();
    objects.extend([
        SceneObject {
            name: "table".into(),
            // Never moves: placed in world coordinates, so no update names it.
            mesh: Mesh::cuboid([0.5, 0.5, 0.01]).transformed(&table_pose(cell)),
            colour: [120, 100, 80],
        },
        SceneObject {
            name: "hole".into(),
            mesh: Mesh::block_with_bore(
                s.block_half_size,
                s.block_height,
                s.hole_radius,
                s.hole_depth,
                32,
            ),
            colour: [90, 140, 200],
        },
        SceneObject {
            name: "peg".into(),
            mesh: Mesh::from_model(&cell.peg_model()),
            colour: [230, 140, 40],
        },
    ]);
    Scene {
        objects,
        cameras: cell
            .cameras
            .iter()
            .enumerate()
            .map(|(i, c)| SceneCamera {
                name: format!("camera {}", i + 1),
                pose: c.camera.world_from_camera(),
                focal_px: c.camera.fy,
                width: c.width,
                height: c.height,
            })
            .collect(),
        charts: DIALOGS
            .iter()
            .filter_map(|(m, f, src)| Chart::from_source(m, f, src).ok())
            .collect(),
    }
}

/// The table's pose: under the block, its top where the block stands.
fn table_pose(cell: &Workcell) -> Isometry3<f64> {
    let m = cell.hole.translation.vector;
    let top = m.z - cell.spec.block_height;
    Isometry3::translation(m.x, m.y, top - 0.01)
}

fn frames(puma: &Puma560, q: &Joints) -> Vec<Isometry3<f64>> {
    // Six finite joints always suit the Puma's six-link table.
    puma.table.frames(q.as_slice()).unwrap_or_default()
}

/// The links' poses at joints `q`: each link moved from where the scene
/// placed it (at the cell's starting joints).
pub fn arm(cell: &Workcell, puma: &Puma560, q: &Joints) -> Vec<(String, Isometry3<f64>)> {
    let rest = frames(puma, &cell.slave_start);
    frames(puma, q)
        .iter()
        .zip(&rest)
        .skip(1)
        .enumerate()
        .map(|(i, (now, at))| (format!("link{}", i + 1), now * at.inverse()))
        .collect()
}

/// The contact force on the peg's tip and the force reflected to the
/// operator, as arrows from the tip (world, N).
pub fn forces(tip: Point3<f64>, contact: Vector3<f64>, reflected: Vector3<f64>) -> Vec<Force> {
    vec![
        Force {
            name: "contact".into(),
            at: tip,
            newtons: contact,
        },
        Force {
            name: "reflected".into(),
            at: tip,
            newtons: reflected,
        },
    ]
}

/// The plotted values.
pub fn signals(
    contact_n: f64,
    reflected_n: f64,
    peg_error_mm: Option<f64>,
    cycle_ms: f64,
) -> Vec<(String, f64)> {
    vec![
        ("contact force (N)".into(), contact_n),
        ("reflected force (N)".into(), reflected_n),
        (
            "tracking error (mm)".into(),
            peg_error_mm.unwrap_or(f64::NAN),
        ),
        ("cycle time (ms)".into(), cycle_ms),
    ]
}

/// The cameras' latest images (in the scene's camera order), for the camera
/// panel; without them the page draws each camera's view of the scene.
pub fn images(frames: &[calibration::GrayImage]) -> Vec<CameraImage> {
    frames
        .iter()
        .enumerate()
        .map(|(camera, f)| CameraImage {
            camera,
            width: f.width(),
            height: f.height(),
            grey: f.as_raw().clone(),
        })
        .collect()
}

/// A trace record's transition (the init step, with no event, is none).
pub fn transition(r: &runtime::trace::TraceRecord) -> Option<Transition> {
    Some(Transition {
        machine: r.process.to_string(),
        event: r.event.as_deref()?.to_string(),
        from: r.from.as_deref()?.to_string(),
        to: r.to.to_string(),
    })
}

/// The view controller's frame as the viewer draws it, with the arm, the
/// ghost of the true peg, the contact force and the plotted values from the
/// simulation's truth (the whole rig's arm: see [`scene`]).
pub fn update(p: &Progress<'_>, cell: &Workcell) -> ViewUpdate {
    let truth = p.truth;
    let mut poses: Vec<_> = p
        .view
        .objects
        .iter()
        .map(|o| (o.name.clone(), o.pose))
        .collect();
    poses.extend(arm(
        cell,
        &drivers::sim::RigConfig::default().puma,
        &truth.q,
    ));
    let tip = Point3::from(truth.peg.translation.vector);
    ViewUpdate {
        time_s: p.t,
        camera: Camera::new(0, p.view.camera),
        poses,
        states: p
            .states
            .iter()
            .map(|(name, state)| (name.to_string(), state.clone()))
            .collect(),
        true_poses: vec![("peg".to_string(), truth.peg)],
        // The truth board carries the contact force only: the reflected
        // force and the cycle time are not plotted here (NaN).
        forces: forces(tip, truth.contact, Vector3::zeros())
            .into_iter()
            .take(1)
            .collect(),
        signals: signals(truth.contact.norm(), f64::NAN, p.peg_error_mm, f64::NAN),
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::view::{ObjectPose, ViewFrame};
    use drivers::sim::RigConfig;
    use nalgebra::Isometry3;
    use view::model_operator::Phase;

    #[test]
    fn images_forces_and_signals_keep_their_order() {
        let frames = vec![
            calibration::GrayImage::new(4, 3),
            calibration::GrayImage::new(2, 2),
        ];
        let im = images(&frames);
        assert_eq!((im[1].camera, im[1].width, im[1].grey.len()), (1, 2, 4));
        let f = forces(Point3::origin(), Vector3::z(), Vector3::x());
        assert_eq!(
            (f[0].name.as_str(), f[1].newtons),
            ("contact", Vector3::x())
        );
        let s = signals(1.0, 2.0, None, 0.5);
        assert_eq!(s.len(), 4);
        assert!(s[2].1.is_nan(), "no tracking error yet: not plotted");
    }

    #[test]
    fn the_scene_is_valid_and_updates_carry_poses_and_states() {
        let rig = RigConfig::default();
        let cell = Workcell::new(Default::default(), &rig);
        let scene = scene(&cell);
        assert_eq!(scene.validate(), Ok(()));
        // Six links, table, block, peg; three cameras; three charts.
        assert_eq!(scene.objects.len(), 9);
        assert_eq!((scene.cameras.len(), scene.charts.len()), (3, 3));
        // At the starting joints the links stay where the scene put them.
        let still = arm(&cell, &rig.puma, &cell.slave_start);
        assert_eq!(still.len(), 6);
        assert!(still.iter().all(|(_, p)| {
            (p.to_homogeneous() - Isometry3::identity().to_homogeneous()).norm() < 1e-9
        }));
        let mut q = cell.slave_start;
        q[0] += 0.5;
        assert!(arm(&cell, &rig.puma, &q)[0].1.rotation.angle() > 0.4);
        let frame = ViewFrame {
            camera: Isometry3::translation(0.0, 0.0, -1.0),
            objects: vec![ObjectPose {
                name: "peg".into(),
                pose: cell.peg_start,
            }],
        };
        let states = [
            ("teleop", "Position-Force".to_string()),
            ("tracker", "Locked".to_string()),
            ("view", "Showing-Fine".to_string()),
        ];
        let truth = super::super::io::Truth {
            t: 1.5,
            peg: cell.peg_start,
            contact: Vector3::new(0.0, 0.0, 2.0),
            peak_contact: 2.0,
            q,
        };
        let u = update(
            &Progress {
                t: 1.5,
                limit_s: 10.0,
                phase: Phase::Align,
                states: &states,
                view: &frame,
                view_version: 3,
                peg_error_mm: None,
                truth: &truth,
            },
            &cell,
        );
        assert_eq!(u.time_s, 1.5);
        assert_eq!(u.poses[0], ("peg".to_string(), cell.peg_start));
        assert_eq!(u.poses.len(), 1 + 6, "the peg and the arm's six links");
        assert_eq!(u.poses[1..], arm(&cell, &rig.puma, &q)[..]);
        assert_eq!(u.true_poses, vec![("peg".to_string(), truth.peg)]);
        assert_eq!(u.forces.len(), 1);
        assert_eq!(u.forces[0].newtons, truth.contact);
        assert_eq!(u.states[1], ("tracker".to_string(), "Locked".to_string()));
        assert_eq!(u.camera.pose, frame.camera);
    }
}
