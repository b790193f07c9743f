//! What the web viewer is given in the whole-rig run: the workcell's objects
//! once ([`scene`]) and, each time the view controller publishes, a
//! [`Feed`]'s update: its camera, the displayed poses and the supervisors'
//! states, with the arm, the ghost of the true peg and the contact force
//! from the simulation's truth, and from the rig's own processes through
//! [`Taps`]: the reflected force, the teleop cycle time, the transitions the
//! supervisors fired (from the runtime's trace), the tracker's lock state
//! per object and the three camera images with the tracker's model drawn
//! over them ([`CameraPanel`]).
//!
//! Nothing here may slow the rig: every tap is a board (latest value, the
//! writer never waits) or a short read of what the run records anyway; the
//! camera panel is drawn in the tracker's process after its cycle, a few
//! times a second, downscaled, and only while a [`Feed`] reads it.

use super::layout::Workcell;
use crate::run::hooks::SharedTimes;
use crate::run::outcome::state_changes;
use crate::run::scenario::Progress;
use crate::tracker::supervisor::TrackedPoses;
use image::RgbImage;
use kinematics::{Joints, Puma560};
use nalgebra::{Isometry3, Point3, Vector3};
use runtime::Tracer;
use runtime::board::{BoardReader, BoardWriter, board};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use tracking::edge_search::GrayView;
use tracking::tracker::Tracker;
use viewer::{
    Camera, CameraImage, Chart, Force, Mesh, Scene, SceneCamera, SceneObject, Transition,
    ViewUpdate,
};
use vision::source::FrameSet;

/// How often the camera panel is redrawn (Hz of frame-set time) and the
/// widest image it sends (pixels): a few Hz, small enough for a page.
pub const PANEL_HZ: f64 = 4.0;
pub const PANEL_WIDTH: u32 = 384;

/// The supervisors whose statecharts the viewer draws.
const CHARTS: [&str; 3] = ["teleop", "tracker", "view"];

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
        charts: CHARTS
            .iter()
            .filter_map(|m| {
                let (file, src) = crate::dialogs::of(m)?;
                Chart::from_source(m, file, src).ok()
            })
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

/// What the viewer reads from the running rig besides the view frame.
#[derive(Debug)]
pub struct Taps {
    /// The force the teleop controller reflects to the master, in the
    /// slave's (world) axes (N).
    reflected: BoardReader<Vector3<f64>>,
    images: BoardReader<Arc<Vec<CameraImage>>>,
    /// Set by the [`Feed`]: someone looks at the camera panel.
    wanted: Arc<AtomicBool>,
    tracer: Tracer,
    times: SharedTimes,
    poses: BoardReader<TrackedPoses>,
}

/// The writing ends of the [`Taps`], for the processes that feed them.
pub struct TapWriters {
    /// Given to the teleop actions (`TimedTeleop::with_reflected`).
    pub reflected: BoardWriter<Vector3<f64>>,
    /// Given to the tracker actions (`TimedTracker::with_panel`).
    pub panel: CameraPanel,
}

/// Taps on the rig's trace, cycle times and tracked poses, and the boards
/// for the reflected force and the camera panel.
pub fn taps(
    tracer: &Tracer,
    times: &SharedTimes,
    poses: &BoardReader<TrackedPoses>,
) -> (Taps, TapWriters) {
    let (reflected_out, reflected) = board(Vector3::zeros());
    let (images_out, images) = board(Arc::new(Vec::new()));
    let wanted = Arc::new(AtomicBool::new(false));
    let taps = Taps {
        reflected,
        images,
        wanted: wanted.clone(),
        tracer: tracer.clone(),
        times: times.clone(),
        poses: poses.clone(),
    };
    let panel = CameraPanel {
        out: images_out,
        wanted,
        last_s: f64::NEG_INFINITY,
    };
    (
        taps,
        TapWriters {
            reflected: reflected_out,
            panel,
        },
    )
}

/// The camera panel's images: each camera's latest frame with the tracker's
/// model drawn over it by [`crate::tracker::overlay::draw`] (the same
/// drawing as `rig track --overlay`), downscaled by [`shrink`].
pub struct CameraPanel {
    out: BoardWriter<Arc<Vec<CameraImage>>>,
    wanted: Arc<AtomicBool>,
    last_s: f64,
}

impl CameraPanel {
    /// After the tracker's cycle over `set`: draw the panel if a viewer
    /// reads it and `1 / PANEL_HZ` of frame time has passed.
    pub fn after_cycle(&mut self, tracker: &Tracker, set: &FrameSet) {
        if !self.wanted.load(Ordering::Relaxed) || set.timestamp - self.last_s < 1.0 / PANEL_HZ {
            return;
        }
        self.last_s = set.timestamp;
        let images = set
            .images
            .iter()
            .enumerate()
            .filter_map(|(camera, image)| {
                let (w, h) = (image.width() as usize, image.height() as usize);
                let view = GrayView::new(w, h, image.as_raw())?;
                let drawn = crate::tracker::overlay::draw(tracker, camera, &view);
                Some(shrink(camera, &drawn, PANEL_WIDTH))
            })
            .collect();
        self.out.publish(Arc::new(images));
    }
}

/// `image` at most `width` pixels wide, shrunk by a whole factor. Each
/// block keeps its most colourful pixel, so the overlay's one-pixel lines
/// stay whole where plain subsampling would break them up.
pub fn shrink(camera: usize, image: &RgbImage, width: u32) -> CameraImage {
    let k = image.width().div_ceil(width.max(1)).max(1);
    let (w, h) = (image.width() / k, image.height() / k);
    let chroma = |p: &image::Rgb<u8>| {
        let [r, g, b] = p.0;
        r.max(g).max(b) - r.min(g).min(b)
    };
    let mut rgb = Vec::with_capacity(3 * (w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let mut best = image.get_pixel(x * k, y * k);
            for dy in 0..k {
                for dx in 0..k {
                    let p = image.get_pixel(x * k + dx, y * k + dy);
                    if chroma(p) > chroma(best) {
                        best = p;
                    }
                }
            }
            rgb.extend_from_slice(&best.0);
        }
    }
    CameraImage::rgb(camera, w, h, rgb)
}

/// Turns the run's progress into the viewer's updates; keeps what it has
/// already sent (trace records, cycle times, camera images).
pub struct Feed {
    cell: Workcell,
    puma: Puma560,
    trace_seen: u64,
    cycles_seen: usize,
    images_seen: u64,
}

impl Feed {
    /// For the whole rig's workcell and arm (see [`scene`]).
    pub fn new(cell: &Workcell) -> Feed {
        Feed {
            cell: cell.clone(),
            puma: drivers::sim::RigConfig::default().puma,
            trace_seen: 0,
            cycles_seen: 0,
            images_seen: 0,
        }
    }

    /// The view controller's frame as the viewer draws it, with the arm,
    /// the ghost of the true peg and the forces, the plotted values, the
    /// transitions fired since the last update, the lock states and, when
    /// the tracker has drawn new ones, the camera images.
    pub fn update(&mut self, p: &Progress<'_>) -> ViewUpdate {
        let taps = p.taps;
        taps.wanted.store(true, Ordering::Relaxed);
        let truth = p.truth;
        let mut poses: Vec<_> = p
            .view
            .objects
            .iter()
            .map(|o| (o.name.clone(), o.pose))
            .collect();
        poses.extend(arm(&self.cell, &self.puma, &truth.q));
        let tip = Point3::from(truth.peg.translation.vector);
        let reflected = taps.reflected.get();
        let (records, seen) = taps.tracer.records_after(self.trace_seen);
        self.trace_seen = seen;
        let transitions = state_changes(&records)
            .into_iter()
            .map(|c| Transition {
                machine: c.process,
                event: c.event,
                from: c.from,
                to: c.to,
            })
            .collect();
        let images = match taps.images.newer_than(self.images_seen) {
            Some(latest) => {
                self.images_seen = latest.version;
                latest.value.to_vec()
            }
            None => Vec::new(),
        };
        let locks = taps.poses.with(|poses| {
            poses
                .value
                .objects
                .iter()
                .map(|o| (o.name.clone(), format!("{:?}", o.lock)))
                .collect()
        });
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
            forces: forces(tip, truth.contact, reflected),
            signals: signals(
                truth.contact.norm(),
                reflected.norm(),
                p.peg_error_mm,
                self.worst_cycle_ms(&taps.times),
            ),
            transitions,
            images,
            locks,
        }
    }

    /// The slowest teleop cycle since the last update (ms; NaN when none
    /// ran): the tail a real-time loop is judged by.
    fn worst_cycle_ms(&mut self, times: &SharedTimes) -> f64 {
        let Ok(t) = times.lock() else {
            return f64::NAN;
        };
        let fresh = t.teleop_us.get(self.cycles_seen..).unwrap_or_default();
        self.cycles_seen = t.teleop_us.len();
        fresh.iter().copied().fold(f64::NAN, f64::max) * 1e-3
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::whole_rig::{WholeRig, run};
    use crate::tracker::supervisor::{Lock, LockState, ObjectPose as TrackedObject};
    use crate::view::{ObjectPose, ViewFrame};
    use drivers::sim::RigConfig;
    use nalgebra::Isometry3;
    use view::model_operator::Phase;
    use viewer::Pixels;

    #[test]
    fn forces_and_signals_keep_their_order() {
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
    fn shrinking_keeps_the_overlays_thin_lines_whole() {
        // Grey 8 x 4 with a one-pixel green diagonal on odd pixels: plain
        // subsampling by 2 (even pixels) would drop all of it.
        let mut image = RgbImage::from_pixel(8, 4, image::Rgb([90, 90, 90]));
        for k in 0..4 {
            image.put_pixel(2 * k + 1, k | 1, image::Rgb([0, 220, 0]));
        }
        let small = shrink(2, &image, 4);
        assert_eq!((small.camera, small.width, small.height), (2, 4, 2));
        let Pixels::Rgb(rgb) = &small.pixels else {
            panic!("not RGB")
        };
        let green = rgb.chunks(3).filter(|p| p == &[0, 220, 0]).count();
        assert_eq!(green, 4, "every block the line crosses keeps it");
        assert!(rgb.chunks(3).all(|p| p == [90; 3] || p == [0, 220, 0]));
        // Narrow enough already: kept as it is.
        assert_eq!(shrink(0, &image, 8).width, 8);
    }

    fn tracked(name: &str, lock: LockState) -> TrackedObject {
        TrackedObject {
            name: name.into(),
            pose: Isometry3::identity(),
            display_pose: Isometry3::identity(),
            tracked: lock != LockState::Lost,
            lock,
            reacquired: false,
        }
    }

    #[test]
    fn updates_carry_poses_states_forces_and_the_planted_loss() {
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
            tracker_lost: false,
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
        let (mut poses_out, poses_in) = board(TrackedPoses::default());
        let times = SharedTimes::default();
        let (taps, mut writers) = taps(&Tracer::ring(16), &times, &poses_in);
        let progress = Progress {
            t: 1.5,
            limit_s: 10.0,
            phase: Phase::Align,
            states: &states,
            view: &frame,
            view_version: 3,
            peg_error_mm: None,
            truth: &truth,
            taps: &taps,
        };
        let mut feed = Feed::new(&cell);
        let u = feed.update(&progress);
        assert_eq!(u.time_s, 1.5);
        assert_eq!(u.poses[0], ("peg".to_string(), cell.peg_start));
        assert_eq!(u.poses.len(), 1 + 6, "the peg and the arm's six links");
        assert_eq!(u.poses[1..], arm(&cell, &rig.puma, &q)[..]);
        assert_eq!(u.true_poses, vec![("peg".to_string(), truth.peg)]);
        assert_eq!(u.forces[0].newtons, truth.contact);
        assert_eq!(u.states[1], ("tracker".to_string(), "Locked".to_string()));
        assert_eq!(u.camera.pose, frame.camera);
        assert!(u.locks.is_empty() && u.images.is_empty() && u.transitions.is_empty());
        assert!(u.signals[3].1.is_nan(), "no teleop cycle ran yet");

        // The teleop reflects a force and runs two cycles; the tracker
        // loses the peg (a planted loss): the next update says so.
        writers.reflected.publish(Vector3::new(0.0, 0.0, -1.0));
        times.lock().unwrap().teleop_us.extend([200.0, 900.0]);
        poses_out.publish(TrackedPoses {
            lock: Lock::Lost,
            objects: vec![
                tracked("hole", LockState::Locked),
                tracked("peg", LockState::Lost),
            ],
            ..TrackedPoses::default()
        });
        let u = feed.update(&progress);
        assert_eq!(u.forces[1].newtons, Vector3::new(0.0, 0.0, -1.0));
        assert_eq!(u.signals[1].1, 1.0, "reflected force (N)");
        assert!((u.signals[3].1 - 0.9).abs() < 1e-12, "the worst cycle, ms");
        assert_eq!(
            u.locks,
            vec![
                ("hole".to_string(), "Locked".to_string()),
                ("peg".to_string(), "Lost".to_string())
            ]
        );
        // Cycles already sent are not sent again.
        assert!(feed.update(&progress).signals[3].1.is_nan());
    }

    #[test]
    fn a_real_run_feeds_transitions_cycle_times_locks_and_the_camera_panel() {
        let rig = WholeRig {
            limit_s: 1.2,
            ..WholeRig::default()
        };
        let mut feed = Feed::new(&rig.workcell());
        let mut updates = Vec::new();
        let mut shown = 0;
        run(&rig, |p| {
            if p.view_version != shown {
                shown = p.view_version;
                updates.push(feed.update(p));
            }
        })
        .unwrap();
        assert!(updates.len() > 10, "{} updates", updates.len());
        let fired: Vec<&Transition> = updates.iter().flat_map(|u| &u.transitions).collect();
        assert!(
            fired
                .iter()
                .any(|t| t.machine == "tracker" && t.to == "Locked"),
            "{fired:?}"
        );
        assert!(
            fired.iter().all(|t| t.from != t.to),
            "only changes of state"
        );
        let cycles: Vec<f64> = updates.iter().map(|u| u.signals[3].1).collect();
        assert!(cycles.iter().filter(|c| c.is_finite() && **c > 0.0).count() > 10);
        assert!(
            updates
                .iter()
                .any(|u| u.locks.iter().any(|(_, s)| s == "Locked"))
        );
        // The panel: all three cameras, shrunk, with the tracker's model
        // (coloured pixels) drawn in, a few times a second.
        let sets: Vec<&Vec<CameraImage>> = updates
            .iter()
            .map(|u| &u.images)
            .filter(|i| !i.is_empty())
            .collect();
        assert!(
            (2..=8).contains(&sets.len()),
            "{} panels in 1.2 s",
            sets.len()
        );
        let last = sets[sets.len() - 1];
        assert_eq!(last.iter().map(|i| i.camera).collect::<Vec<_>>(), [0, 1, 2]);
        for image in last {
            assert!(image.is_whole() && image.width <= PANEL_WIDTH);
            let Pixels::Rgb(rgb) = &image.pixels else {
                panic!("not RGB")
            };
            let coloured = rgb
                .chunks(3)
                .filter(|p| p.iter().max().unwrap() - p.iter().min().unwrap() > 60)
                .count();
            assert!(
                coloured > 50,
                "camera {}: {coloured} overlay px",
                image.camera
            );
        }
    }
}
