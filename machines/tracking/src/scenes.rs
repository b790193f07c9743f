//! The peg-and-hole scenes of issue 15, rendered by [`vision::render`]: a
//! 20 × 20 × 100 mm peg moving over a 100 × 100 × 60 mm block, watched by
//! three 768 × 576 cameras (fx = 1400 px) about 1.5 m away.
//!
//! [`run`] renders a [`Scene`] frame by frame, tracks both objects from
//! their true starting poses and returns the per-frame error of each object
//! with the tracker's [`LockState`]. The motions:
//!
//! - [`Motion::Still`]: the static scene;
//! - [`Motion::Sinusoid`]: `A sin(2π f t)` along the peg's long axis (the
//!   insertion direction, the one only the short end edges observe);
//! - [`Motion::Reach`]: a minimum-jerk reach carrying the peg across the
//!   block, from beside it, over it and down beside it ([`reach_centre`]);
//!
//! and the disturbances: textured clutter behind the scene (rectangles and
//! line segments of the background's texture) and an occluder that covers
//! the peg in one camera for a while ([`scene_occluder`]). [`cases`] are
//! the scenes of the issue with the tracker that runs each.

use crate::edge_search::GrayView;
use crate::experiments::pose_error;
use crate::kalman::ProcessNoise;
use crate::lock::LockState;
use crate::report::FrameReport;
use crate::tracker::{Tracker, TrackerConfig};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use vision::render::{CameraView, Distractors, Mesh, RenderConfig, Renderer, SceneObject};
use vision::{Camera, ObjectModel};

/// Image width of the scene cameras, pixels.
pub const WIDTH: u32 = 768;
/// Image height of the scene cameras, pixels.
pub const HEIGHT: u32 = 576;
/// Focal length of the scene cameras, pixels.
pub const FOCAL_PX: f64 = 1400.0;

/// Where the scene's three cameras look from (about 1.5 m, elevated, views
/// about 110° apart around the vertical).
pub fn camera_rig() -> Vec<CameraView> {
    let target = Point3::new(0.0, 0.0, 0.04);
    [(0.0f64, 0.45f64), (110.0, 0.35), (230.0, 0.55)]
        .iter()
        .filter_map(|&(az, el)| {
            let (a, d) = (az.to_radians(), 1.5);
            let eye = Point3::new(
                d * el.cos() * a.cos(),
                d * el.cos() * a.sin(),
                0.04 + d * el.sin(),
            );
            Camera::look_at(
                &eye,
                &target,
                &Vector3::z(),
                FOCAL_PX,
                FOCAL_PX,
                (WIDTH as f64 - 1.0) / 2.0,
                (HEIGHT as f64 - 1.0) / 2.0,
            )
            .ok()
        })
        .map(|camera| CameraView {
            camera,
            width: WIDTH,
            height: HEIGHT,
        })
        .collect()
}

/// The peg: 20 × 20 × 100 mm, origin at its centre, long axis along z.
pub fn peg_model() -> ObjectModel {
    ObjectModel::cuboid(Vector3::new(0.01, 0.01, 0.05))
}

/// The hole block: 100 × 100 × 60 mm, origin at the centre of its top face.
pub fn block_model() -> ObjectModel {
    ObjectModel::cuboid(Vector3::new(0.05, 0.05, 0.03))
        .transformed(&Isometry3::translation(0.0, 0.0, -0.03))
}

/// The block's pose (world from block), turned a little about the vertical.
pub fn block_pose() -> Isometry3<f64> {
    Isometry3::new(Vector3::zeros(), Vector3::new(0.0, 0.0, 0.3))
}

/// How the peg moves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Motion {
    /// At rest above the hole.
    Still,
    /// `amplitude` (m) at `frequency` (Hz) along the peg's long axis.
    Sinusoid { amplitude: f64, frequency: f64 },
    /// From one side of the block to the other in `duration` seconds.
    Reach { duration: f64 },
}

/// One scene to render and track.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Frames to run.
    pub frames: usize,
    /// Frame rate, Hz.
    pub fps: f64,
    /// The peg's motion.
    pub motion: Motion,
    /// Textured clutter behind the scene: rectangles per camera (line
    /// segments of the same texture: a third as many).
    pub clutter: usize,
    /// Cover camera 0's view of the peg with a panel from the first time
    /// to the second (s), sliding in before and out after
    /// ([`scene_occluder`]).
    pub occluder: Option<(f64, f64)>,
    /// Cameras used (indices into [`camera_rig`]).
    pub cameras: Vec<usize>,
    /// Track the block as well (and draw it).
    pub with_block: bool,
}

impl Default for Scene {
    fn default() -> Self {
        Scene {
            frames: 25,
            fps: 25.0,
            motion: Motion::Still,
            clutter: 0,
            occluder: None,
            cameras: vec![0, 1, 2],
            with_block: true,
        }
    }
}

/// Per-frame result of [`run`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SceneFrame {
    /// Time, s.
    pub t: f64,
    /// Peg translation error, mm.
    pub peg_mm: f64,
    /// Peg rotation error, degrees.
    pub peg_deg: f64,
    /// Peg error along its long axis, mm (signed).
    pub peg_axis_mm: f64,
    /// Block translation error, mm (0 without the block).
    pub block_mm: f64,
    /// Worst translation error over the tracked objects, mm.
    pub worst_mm: f64,
    /// The tracker's lock state of the peg.
    pub peg_lock: LockState,
    /// The tracker's lock state of the block (`Locked` without it).
    pub block_lock: LockState,
}

impl SceneFrame {
    /// The lock state claimed for the object with the worst error.
    pub fn claims_locked_while_off(&self, limit_mm: f64) -> bool {
        (self.peg_mm > limit_mm && self.peg_lock == LockState::Locked)
            || (self.block_mm > limit_mm && self.block_lock == LockState::Locked)
    }
}

/// The peg's true pose at time `t` (world from peg).
pub fn peg_truth(motion: &Motion, t: f64) -> Isometry3<f64> {
    let tilt = UnitQuaternion::from_scaled_axis(Vector3::new(0.05, -0.08, 0.4));
    let centre = match *motion {
        Motion::Still => Vector3::new(0.0, 0.0, HOVER),
        Motion::Sinusoid {
            amplitude,
            frequency,
        } => {
            Vector3::new(0.0, 0.0, HOVER)
                + tilt * Vector3::z() * amplitude * (std::f64::consts::TAU * frequency * t).sin()
        }
        Motion::Reach { duration } => reach_centre(t / duration),
    };
    Isometry3::from_parts(Translation3::from(centre), tilt)
}

/// Height of the peg's centre over the block's top when it hovers, m.
const HOVER: f64 = 0.12;

/// Half the reach's travel along world x, m: from beside the block on one
/// side to beside it on the other.
const REACH_HALF: f64 = 0.13;

/// The peg's centre at fraction `s` of the reach: a minimum-jerk profile
/// from `x = −0.13` m to `+0.13` m (y following at 0.3 x), starting and
/// ending beside the block with its lower end 38 mm below the block's top,
/// lifted over the block in between (lower end 17 mm above the top in the
/// middle, about 3 mm as it crosses the block's edges): in every view the
/// peg's edges run in front of, beside and along the block's.
pub fn reach_centre(s: f64) -> Vector3<f64> {
    let s = s.clamp(0.0, 1.0);
    let p = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
    let x = REACH_HALF * (2.0 * p - 1.0);
    Vector3::new(x, 0.3 * x, 0.012 + 0.055 * (std::f64::consts::PI * p).sin())
}

/// The tracker configuration for a scene: the frame interval and a process
/// noise large enough for the motion's accelerations.
pub fn tracker_config(scene: &Scene) -> TrackerConfig {
    let accel = match scene.motion {
        Motion::Still => 0.0,
        Motion::Sinusoid {
            amplitude,
            frequency,
        } => amplitude * (std::f64::consts::TAU * frequency).powi(2),
        // Peak acceleration of a minimum-jerk move: 5.77 D / T².
        Motion::Reach { duration } => 5.8 * 2.0 * REACH_HALF / (duration * duration),
    };
    TrackerConfig {
        frame_interval: 1.0 / scene.fps,
        process_noise: ProcessNoise::for_acceleration(accel),
        ..TrackerConfig::default()
    }
}

/// A scene ready to render frame by frame, with its tracker.
pub struct SceneRun {
    /// The scene.
    pub scene: Scene,
    /// The cameras used.
    pub rig: Vec<CameraView>,
    /// The tracker (peg first, then the block if tracked).
    pub tracker: Tracker,
    renderer: Renderer,
}

impl SceneRun {
    /// Render set-up and a tracker started at the true poses.
    pub fn new(scene: &Scene) -> Self {
        Self::with_config(scene, tracker_config(scene))
    }

    /// As [`SceneRun::new`] with a given tracker configuration.
    pub fn with_config(scene: &Scene, config: TrackerConfig) -> Self {
        let all = camera_rig();
        let rig: Vec<CameraView> = scene
            .cameras
            .iter()
            .filter_map(|&i| all.get(i).copied())
            .collect();
        let renderer = Renderer::new(RenderConfig {
            clutter: scene.clutter,
            clutter_contrast: 45.0,
            distractors: Distractors {
                count: scene.clutter / 3,
                in_front: false,
                per_frame: false,
                width: 2.0,
                min_level: 20.0,
                max_level: 200.0,
                ..Distractors::default()
            },
            ..RenderConfig::default()
        });
        let mut tracker = Tracker::new(rig.iter().map(|v| v.camera).collect(), config);
        tracker.add_object("peg", peg_model(), peg_truth(&scene.motion, 0.0));
        if scene.with_block {
            tracker.add_object("block", block_model(), block_pose());
        }
        SceneRun {
            scene: scene.clone(),
            rig,
            tracker,
            renderer,
        }
    }

    /// The images of frame `k`.
    pub fn render(&mut self, k: usize) -> Vec<image::GrayImage> {
        let t = k as f64 / self.scene.fps;
        let mut objects = vec![SceneObject::new(
            Mesh::from_model_with_face_albedo(&peg_model(), &[0.95, 0.35, 0.45, 0.3, 0.4, 0.5]),
            peg_truth(&self.scene.motion, t),
        )];
        if self.scene.with_block {
            objects.push(SceneObject::new(
                Mesh::from_model_with_face_albedo(&block_model(), &[0.5, 0.7, 0.6, 0.8, 0.9, 0.55]),
                block_pose(),
            ));
        }
        if let Some(cover) = self.scene.occluder
            && let Some(view) = self.rig.first()
        {
            objects.push(scene_occluder(&view.camera, cover, t));
        }
        self.renderer.render_all(&self.rig, &objects, k as u64)
    }

    /// Render and track frame `k`; the report and the frame's errors.
    pub fn step(&mut self, k: usize) -> (Option<FrameReport>, SceneFrame) {
        let images = self.render(k);
        let report = self.tracker.track(&GrayView::all(&images)).ok();
        (report, self.errors(k))
    }

    /// The errors of the tracker's current estimates at frame `k`.
    pub fn errors(&self, k: usize) -> SceneFrame {
        let t = k as f64 / self.scene.fps;
        let truth = peg_truth(&self.scene.motion, t);
        let objects = self.tracker.objects();
        let peg = &objects[0];
        let (peg_mm, peg_deg) = pose_error(&peg.pose(), &truth);
        let axis = truth.rotation * Vector3::z();
        let peg_axis_mm =
            (peg.pose().translation.vector - truth.translation.vector).dot(&axis) * 1e3;
        let (block_mm, block_lock) = match objects.get(1) {
            Some(b) => (pose_error(&b.pose(), &block_pose()).0, b.lock().state),
            None => (0.0, LockState::Locked),
        };
        SceneFrame {
            t,
            peg_mm,
            peg_deg,
            peg_axis_mm,
            block_mm,
            worst_mm: peg_mm.max(block_mm),
            peg_lock: peg.lock().state,
            block_lock,
        }
    }
}

/// A dark panel held square in front of one camera, drawn in that camera
/// only: `distance` from its centre along the optic axis, `offset` to the
/// side (along the camera's x axis).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Panel {
    /// The camera it hides part of the view of (index in the rendered rig).
    pub camera: usize,
    /// Distance from the camera centre, m.
    pub distance: f64,
    /// Offset along the camera's x axis, m.
    pub offset: f64,
    /// Half extents (camera x, y, z), m.
    pub half_extents: Vector3<f64>,
    /// Albedo.
    pub albedo: f32,
}

impl Panel {
    /// The panel as a scene object in front of `camera`.
    pub fn object(&self, camera: &Camera) -> SceneObject {
        let from = camera.world_from_camera();
        let centre =
            camera.center().coords + from.rotation * Vector3::new(self.offset, 0.0, self.distance);
        let pose = Isometry3::from_parts(Translation3::from(centre), from.rotation);
        let mut o = SceneObject::new(Mesh::cuboid(self.half_extents, self.albedo), pose);
        o.cameras = Some(vec![self.camera]);
        o
    }
}

/// Seconds the scene's occluder takes to slide in front of the peg (and
/// out again).
pub const OCCLUDER_SLIDE_S: f64 = 0.2;

/// The scene's occluder at time `t` when it covers the peg in camera 0
/// from `t0` to `t1` s: a panel 60 mm wide, 0.5 m from the camera (it
/// hides about 170 px across, the peg and most of the block), sliding in
/// from the left over [`OCCLUDER_SLIDE_S`] before `t0` and out to the right
/// after `t1`; out of view otherwise.
pub fn scene_occluder(camera: &Camera, (t0, t1): (f64, f64), t: f64) -> SceneObject {
    let reach = 0.2;
    let offset = if t < t0 - OCCLUDER_SLIDE_S || t > t1 + OCCLUDER_SLIDE_S {
        10.0
    } else if t < t0 {
        -reach * (t0 - t) / OCCLUDER_SLIDE_S
    } else if t > t1 {
        reach * (t - t1) / OCCLUDER_SLIDE_S
    } else {
        0.0
    };
    Panel {
        camera: 0,
        distance: 0.5,
        offset,
        half_extents: Vector3::new(0.03, 0.3, 0.005),
        albedo: 0.25,
    }
    .object(camera)
}

/// Run a whole scene.
pub fn run(scene: &Scene) -> Vec<SceneFrame> {
    run_with(scene, tracker_config(scene))
}

/// Run a whole scene with a given tracker configuration.
pub fn run_with(scene: &Scene, config: TrackerConfig) -> Vec<SceneFrame> {
    let mut r = SceneRun::with_config(scene, config);
    (0..scene.frames).map(|k| r.step(k).1).collect()
}

/// Summary of a run.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Mean of the worst object error per frame, mm.
    pub mean_mm: f64,
    /// Largest error, mm.
    pub max_mm: f64,
    /// Fraction of frames with every object within 2 mm.
    pub within_2mm: f64,
    /// Frames claimed Locked while more than 5 mm off.
    pub false_locks: usize,
}

/// Summarise the frames of a run.
pub fn summarise(frames: &[SceneFrame]) -> Summary {
    let n = frames.len().max(1) as f64;
    Summary {
        mean_mm: frames.iter().map(|f| f.worst_mm).sum::<f64>() / n,
        max_mm: frames.iter().map(|f| f.worst_mm).fold(0.0, f64::max),
        within_2mm: frames.iter().filter(|f| f.worst_mm <= 2.0).count() as f64 / n,
        false_locks: frames
            .iter()
            .filter(|f| f.claims_locked_while_off(5.0))
            .count(),
    }
}

/// Which tracker runs a [`Case`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stages {
    /// [`TrackerConfig::default`]: every stage of issue 15.
    Full,
    /// [`TrackerConfig::thesis`]: the thesis's stages alone.
    Thesis,
}

/// One scene of the issue with the tracker that runs it: the tests check
/// each, `examples/scene_table.rs` prints them as the tracking README's
/// table.
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    /// Short name (a test looks its case up by it).
    pub name: &'static str,
    /// What the README's table calls it.
    pub label: &'static str,
    /// The scene.
    pub scene: Scene,
    /// The tracker.
    pub stages: Stages,
}

impl Case {
    /// The tracker configuration: the scene's frame interval and process
    /// noise with the case's stages.
    pub fn config(&self) -> TrackerConfig {
        let base = tracker_config(&self.scene);
        match self.stages {
            Stages::Full => base,
            Stages::Thesis => TrackerConfig {
                frame_interval: base.frame_interval,
                process_noise: base.process_noise,
                ..TrackerConfig::thesis()
            },
        }
    }

    /// Render and track the whole case.
    pub fn run(&self) -> Vec<SceneFrame> {
        run_with(&self.scene, self.config())
    }

    /// The case's row of the README table.
    pub fn row(&self, s: &Summary) -> String {
        format!(
            "| {} | {:.3} mm | {:.3} mm | {:.0} % | {} |",
            self.label,
            s.mean_mm,
            s.max_mm,
            100.0 * s.within_2mm,
            s.false_locks
        )
    }
}

/// The README's table: every case of [`cases`] run and summarised, a row
/// each (slow: it renders and tracks every scene).
pub fn table() -> String {
    let mut table = TABLE_HEADER.to_string();
    for case in cases() {
        table.push_str(&case.row(&summarise(&case.run())));
        table.push('\n');
    }
    table
}

/// Header of the README table of [`cases`].
pub const TABLE_HEADER: &str =
    "| scene | mean | max | within 2 mm | Locked while > 5 mm off |\n|---|---|---|---|---|\n";

/// The 2.5 Hz, 20 mm sinusoid along the peg's axis.
const FAST: Motion = Motion::Sinusoid {
    amplitude: 0.02,
    frequency: 2.5,
};

/// A 1 Hz, 20 mm sinusoid along the peg's axis.
const SLOW: Motion = Motion::Sinusoid {
    amplitude: 0.02,
    frequency: 1.0,
};

/// The reach: across the block in 0.6 s, peak speed 0.81 m/s.
const REACH: Motion = Motion::Reach { duration: 0.6 };

/// The scenes of issue 15, then three of them with the thesis's stages
/// alone.
pub fn cases() -> Vec<Case> {
    let full = |name, label, scene| Case {
        name,
        label,
        scene,
        stages: Stages::Full,
    };
    let thesis = |name, label, scene| Case {
        name,
        label,
        scene,
        stages: Stages::Thesis,
    };
    let sinusoid = Scene {
        frames: 25,
        motion: FAST,
        ..Scene::default()
    };
    let reach = Scene {
        frames: 30,
        motion: REACH,
        ..Scene::default()
    };
    let clutter = Scene {
        frames: 20,
        motion: SLOW,
        clutter: 120,
        ..Scene::default()
    };
    let occluder = Scene {
        frames: 40,
        motion: FAST,
        occluder: Some((0.3, 1.3)),
        ..Scene::default()
    };
    vec![
        full(
            "sinusoid",
            "2.5 Hz, 20 mm sinusoid along the peg's axis",
            sinusoid.clone(),
        ),
        full(
            "reach",
            "reach carrying the peg across the block in 0.6 s",
            reach.clone(),
        ),
        full(
            "clutter",
            "textured clutter (120 rectangles, 40 segments per camera), 1 Hz",
            clutter,
        ),
        full(
            "occluder",
            "occluder covering the peg in camera 0 for 1 s, 2.5 Hz sinusoid",
            occluder.clone(),
        ),
        thesis(
            "thesis sinusoid",
            "the 2.5 Hz sinusoid, thesis's stages alone",
            sinusoid,
        ),
        thesis("thesis reach", "the reach, thesis's stages alone", reach),
        thesis(
            "thesis occluder",
            "the occluder, thesis's stages alone",
            occluder,
        ),
    ]
}

/// The case called `name` in [`cases`].
pub fn case(name: &str) -> Option<Case> {
    cases().into_iter().find(|c| c.name == name)
}

/// Settings of [`lock_sweeps`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SweepSettings {
    /// Motion frequencies, Hz (20 mm amplitude along the peg's axis).
    pub frequencies: Vec<f64>,
    /// Clutter densities: rectangles per camera behind the scene.
    pub clutter: Vec<usize>,
    /// Frequency of the motion in the clutter sweep, Hz.
    pub clutter_frequency: f64,
    /// Frames per run (25 Hz).
    pub frames: usize,
    /// The camera sets compared, as indices into [`camera_rig`].
    pub camera_sets: Vec<Vec<usize>>,
}

impl Default for SweepSettings {
    /// 0.25-5 Hz and 0-400 rectangles, one camera against three, 50 frames.
    fn default() -> Self {
        SweepSettings {
            frequencies: vec![0.25, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0],
            clutter: vec![0, 50, 100, 200, 400],
            clutter_frequency: 1.0,
            frames: 50,
            camera_sets: vec![vec![0], vec![0, 1, 2]],
        }
    }
}

/// One run of a sweep.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SweepPoint {
    /// Cameras used.
    pub cameras: Vec<usize>,
    /// Motion frequency, Hz.
    pub frequency: f64,
    /// Clutter rectangles per camera.
    pub clutter: usize,
    /// The run's summary.
    pub summary: Summary,
}

/// The two sweeps of the lock experiment: fraction of frames within 2 mm
/// against motion frequency (no clutter) and against clutter density.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LockSweeps {
    /// The settings run.
    pub settings: SweepSettings,
    /// Against frequency.
    pub frequency: Vec<SweepPoint>,
    /// Against clutter.
    pub clutter: Vec<SweepPoint>,
}

/// Run the lock experiment.
pub fn lock_sweeps(settings: &SweepSettings) -> LockSweeps {
    let one = |cameras: &[usize], frequency: f64, clutter: usize| SweepPoint {
        cameras: cameras.to_vec(),
        frequency,
        clutter,
        summary: summarise(&run(&Scene {
            frames: settings.frames,
            motion: Motion::Sinusoid {
                amplitude: 0.02,
                frequency,
            },
            clutter,
            cameras: cameras.to_vec(),
            ..Scene::default()
        })),
    };
    let mut frequency = Vec::new();
    let mut clutter = Vec::new();
    for cams in &settings.camera_sets {
        for &f in &settings.frequencies {
            frequency.push(one(cams, f, 0));
        }
        for &c in &settings.clutter {
            clutter.push(one(cams, settings.clutter_frequency, c));
        }
    }
    LockSweeps {
        settings: settings.clone(),
        frequency,
        clutter,
    }
}

/// The frame the two-object benchmark times: the peg and the block seen by
/// the three scene cameras with clutter behind them, rendered once, the
/// tracker locked on them for a few frames first (so the lock state, the
/// prior and the camera checks all run) and then given the frame again.
pub struct BenchmarkScene {
    /// The rendered images, camera order.
    pub images: Vec<image::GrayImage>,
    /// The tracker, locked.
    pub tracker: Tracker,
}

impl BenchmarkScene {
    /// Render and lock on.
    pub fn new() -> Self {
        let scene = Scene {
            clutter: 100,
            ..Scene::default()
        };
        let mut r = SceneRun::new(&scene);
        for k in 0..4 {
            r.step(k);
        }
        let images = r.render(4);
        BenchmarkScene {
            images,
            tracker: r.tracker,
        }
    }

    /// The images as the tracker reads them.
    pub fn views(&self) -> Vec<GrayView<'_>> {
        GrayView::all(&self.images)
    }
}

impl Default for BenchmarkScene {
    fn default() -> Self {
        Self::new()
    }
}
