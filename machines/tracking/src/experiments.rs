//! The experiments of section 5.3 on synthetic images, as data.
//!
//! A rig of three cameras about 1.5 m from the object with near-orthogonal
//! views (section 5.3.1) renders a shaded box ([`vision::render`]); the
//! functions here run the tracker on it and return series that a report can
//! plot or a test can check:
//!
//! - [`static_accuracy`]: pose error after settling at a set of still poses;
//! - [`optic_axis_comparison`]: Figure 5.4, one camera against three, the
//!   translation error split along and across camera 0's optic axis, while
//!   the object is rotated about its x axis in 10° steps;
//! - [`convergence_comparison`]: Figure 5.6, convergence from a wrong pose
//!   without robust stages, with robust lines, with robust pose, with both;
//! - [`dynamic_run`]: tracking a moving object (e.g. the 2.5 Hz, 20 mm
//!   sinusoid) with distractor edges and optional occlusion of one camera.

use crate::edge_search::GrayView;
use crate::kalman::ProcessNoise;
use crate::scenes::Panel;
use crate::tracker::{RobustStages, Tracker, TrackerConfig};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use vision::render::{CameraView, Distractors, Mesh, RenderConfig, Renderer, SceneObject};
use vision::{Camera, ObjectModel};

/// A named series of `(x, y)` points.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// The points.
    pub points: Vec<(f64, f64)>,
}

/// A figure's worth of series.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Figure {
    /// Title.
    pub title: String,
    /// Axis labels.
    pub x_label: String,
    /// Axis labels.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
}

/// Image width of the synthetic cameras, pixels.
pub const WIDTH: u32 = 640;
/// Image height of the synthetic cameras, pixels.
pub const HEIGHT: u32 = 480;

/// The three-camera rig of section 5.3.1: each camera about 1.5 m from the
/// origin, views near-orthogonal, focal length 1200 px.
pub fn three_camera_rig() -> Vec<CameraView> {
    let target = Point3::origin();
    let cams = [
        (Point3::new(1.45, 0.1, 0.35), Vector3::z()),
        (Point3::new(-0.1, 1.45, 0.4), Vector3::z()),
        (Point3::new(0.25, -0.2, 1.5), Vector3::x()),
    ];
    cams.iter()
        .filter_map(|(eye, up)| {
            Camera::look_at(eye, &target, up, 1200.0, 1200.0, 319.5, 239.5).ok()
        })
        .map(|camera| CameraView {
            camera,
            width: WIDTH,
            height: HEIGHT,
        })
        .collect()
}

/// The tracked test object: a 200 × 120 × 80 mm box.
pub fn test_object() -> ObjectModel {
    ObjectModel::cuboid(Vector3::new(0.1, 0.06, 0.04))
}

/// The box's mesh, each face a different albedo so every crease has contrast.
pub fn test_mesh(model: &ObjectModel) -> Mesh {
    Mesh::from_model_with_face_albedo(model, &[0.9, 0.55, 0.75, 0.65, 0.85, 0.6])
}

/// The frame the benchmark and `examples/cycle_cpu` time: the test box seen by
/// [`three_camera_rig`] with 30 distractor edges in front, rendered once, and
/// a tracker started 2 mm / 0.01 rad off the truth.
pub struct BenchmarkFrame {
    pub images: Vec<image::GrayImage>,
    pub tracker: Tracker,
}

impl BenchmarkFrame {
    pub fn new() -> Self {
        let rig = three_camera_rig();
        let model = test_object();
        let truth = Isometry3::new(
            Vector3::new(0.01, -0.005, 0.0),
            Vector3::new(0.3, -0.2, 0.4),
        );
        let mut renderer = Renderer::new(RenderConfig {
            distractors: Distractors {
                count: 30,
                in_front: true,
                ..Distractors::default()
            },
            ..RenderConfig::default()
        });
        let images = renderer.render_all(&rig, &[SceneObject::new(test_mesh(&model), truth)], 0);
        let mut tracker = Tracker::new(
            rig.iter().map(|v| v.camera).collect(),
            TrackerConfig::default(),
        );
        tracker.add_object("box", model, perturbed(&truth, 2e-3, 0.01));
        Self { images, tracker }
    }

    /// The rendered images as the tracker reads them, in camera order.
    pub fn views(&self) -> Vec<GrayView<'_>> {
        GrayView::all(&self.images)
    }
}

impl Default for BenchmarkFrame {
    fn default() -> Self {
        Self::new()
    }
}

/// A pose perturbed by `dt` (m, along (1, -1, 1)/√3) and `da` (rad, about (1, 1, 0)/√2).
pub fn perturbed(pose: &Isometry3<f64>, dt: f64, da: f64) -> Isometry3<f64> {
    let t = Vector3::new(1.0, -1.0, 1.0).normalize() * dt;
    let r = UnitQuaternion::from_scaled_axis(Vector3::new(1.0, 1.0, 0.0).normalize() * da);
    Isometry3::from_parts(
        Translation3::from(pose.translation.vector + t),
        r * pose.rotation,
    )
}

/// Translation (mm) and rotation (deg) error of `est` against `truth`.
pub fn pose_error(est: &Isometry3<f64>, truth: &Isometry3<f64>) -> (f64, f64) {
    (
        (est.translation.vector - truth.translation.vector).norm() * 1e3,
        (est.rotation * truth.rotation.inverse())
            .angle()
            .to_degrees(),
    )
}

fn cameras_of(rig: &[CameraView]) -> Vec<Camera> {
    rig.iter().map(|v| v.camera).collect()
}

/// Per-pose result of [`static_accuracy`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct StaticResult {
    /// Rotation of the object about its x axis, degrees.
    pub angle_deg: f64,
    /// Translation error after settling, mm.
    pub translation_mm: f64,
    /// Rotation error after settling, degrees.
    pub rotation_deg: f64,
}

/// The object at rest at `base` rotated by each of `angles_deg` about the
/// world x axis; the tracker starts 2 mm / 0.5° off and runs `frames` frames
/// (fresh sensor noise each) on the cameras `use_cameras` of the rig.
pub fn static_accuracy(
    base: &Isometry3<f64>,
    angles_deg: &[f64],
    use_cameras: &[usize],
    frames: usize,
) -> Vec<StaticResult> {
    let rig: Vec<CameraView> = three_camera_rig()
        .into_iter()
        .enumerate()
        .filter(|(i, _)| use_cameras.contains(i))
        .map(|(_, v)| v)
        .collect();
    let model = test_object();
    let mesh = test_mesh(&model);
    let mut renderer = Renderer::new(RenderConfig::default());
    angles_deg
        .iter()
        .map(|&angle| {
            let truth = Isometry3::from_parts(
                base.translation,
                UnitQuaternion::from_scaled_axis(Vector3::x() * angle.to_radians()) * base.rotation,
            );
            let scene = [SceneObject::new(mesh.clone(), truth)];
            let mut tracker = Tracker::new(cameras_of(&rig), TrackerConfig::default());
            tracker.add_object(
                "box",
                model.clone(),
                perturbed(&truth, 2e-3, 0.5f64.to_radians()),
            );
            for f in 0..frames {
                let images = renderer.render_all(&rig, &scene, f as u64);
                let _ = tracker.track(&GrayView::all(&images));
            }
            let (t, r) = pose_error(&tracker.objects()[0].pose(), &truth);
            StaticResult {
                angle_deg: angle,
                translation_mm: t,
                rotation_deg: r,
            }
        })
        .collect()
}

/// One still pose of the Figure 5.4 sweep.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SweepPoint {
    /// Set rotation of the object about the world x axis, degrees.
    pub set_deg: f64,
    /// Recovered rotation angle about x (signed, from the recovered
    /// orientation's rotation vector projected on x), degrees.
    pub recovered_deg: f64,
    /// Translation error along camera 0's optic axis (signed), mm.
    pub along_mm: f64,
    /// Translation error across camera 0's optic axis (magnitude), mm.
    pub across_mm: f64,
}

/// The Figure 5.4 sweep for one set of cameras `use_cameras` of the rig:
/// the object at each set rotation about x, the tracker started 2 mm / 0.5°
/// off and settled over `frames` frames.
pub fn optic_axis_sweep(
    use_cameras: &[usize],
    angles_deg: &[f64],
    frames: usize,
) -> Vec<SweepPoint> {
    let rig = three_camera_rig();
    let axis = rig[0].camera.world_from_camera().rotation * Vector3::z();
    let model = test_object();
    let mesh = test_mesh(&model);
    let sub: Vec<CameraView> = use_cameras
        .iter()
        .filter_map(|&i| rig.get(i).copied())
        .collect();
    let mut renderer = Renderer::new(RenderConfig::default());
    angles_deg
        .iter()
        .map(|&angle| {
            let truth = Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_scaled_axis(Vector3::x() * angle.to_radians()),
            );
            let scene = [SceneObject::new(mesh.clone(), truth)];
            let mut tracker = Tracker::new(cameras_of(&sub), TrackerConfig::default());
            tracker.add_object(
                "box",
                model.clone(),
                perturbed(&truth, 2e-3, 0.5f64.to_radians()),
            );
            for f in 0..frames {
                let images = renderer.render_all(&sub, &scene, f as u64);
                let _ = tracker.track(&GrayView::all(&images));
            }
            let est = tracker.objects()[0].pose();
            let err = est.translation.vector - truth.translation.vector;
            let along = err.dot(&axis);
            // The error rotation on top of the set one, read about x.
            let extra = (est.rotation * truth.rotation.inverse()).scaled_axis().x;
            SweepPoint {
                set_deg: angle,
                recovered_deg: angle + extra.to_degrees(),
                along_mm: along * 1e3,
                across_mm: (err - axis * along).norm() * 1e3,
            }
        })
        .collect()
}

/// Figure 5.4: translation error along and across camera 0's optic axis, one
/// camera (camera 0) against all three, as the object is rotated about x.
pub fn optic_axis_comparison(angles_deg: &[f64], frames: usize) -> Figure {
    let mut series = Vec::new();
    for (label, cams) in [("1 camera", vec![0usize]), ("3 cameras", vec![0, 1, 2])] {
        let sweep = optic_axis_sweep(&cams, angles_deg, frames);
        series.push(Series {
            name: format!("{label}: along optic axis"),
            points: sweep.iter().map(|p| (p.set_deg, p.along_mm)).collect(),
        });
        series.push(Series {
            name: format!("{label}: across optic axis"),
            points: sweep.iter().map(|p| (p.set_deg, p.across_mm)).collect(),
        });
    }
    Figure {
        title: "Translation error, one camera against three (Figure 5.4)".into(),
        x_label: "set rotation about x [deg]".into(),
        y_label: "error [mm]".into(),
        series,
    }
}

/// The four robust configurations of Figure 5.6, with their legend names.
pub const ROBUST_CASES: [(&str, RobustStages); 4] = [
    ("no robust stage", RobustStages::NONE),
    (
        "robust lines",
        RobustStages {
            lines: true,
            pose: false,
        },
    ),
    (
        "robust pose",
        RobustStages {
            lines: false,
            pose: true,
        },
    ),
    ("both", RobustStages::BOTH),
];

/// Figure 5.6: translation (mm) and rotation (deg) error per iteration,
/// starting `dt` m and `da` rad off on one still frame set with `distractors`
/// distractor segments per camera. Iteration 0 is the starting error.
pub fn convergence_comparison(
    dt: f64,
    da: f64,
    iterations: usize,
    distractors: usize,
) -> (Figure, Figure) {
    let rig = three_camera_rig();
    let model = test_object();
    let mesh = test_mesh(&model);
    let truth = Isometry3::new(
        Vector3::new(0.01, -0.005, 0.0),
        Vector3::new(0.3, -0.2, 0.4),
    );
    let config = RenderConfig {
        distractors: Distractors {
            count: distractors,
            in_front: true,
            width: 1.5,
            min_level: 100.0,
            max_level: 255.0,
            ..Distractors::default()
        },
        ..RenderConfig::default()
    };
    let mut renderer = Renderer::new(config);
    let images = renderer.render_all(&rig, &[SceneObject::new(mesh, truth)], 0);
    let start = perturbed(&truth, dt, da);
    let mut ts = Vec::new();
    let mut rs = Vec::new();
    for (name, robust) in ROBUST_CASES {
        let mut tracker = Tracker::new(
            cameras_of(&rig),
            TrackerConfig {
                robust,
                ..TrackerConfig::default()
            },
        );
        tracker.add_object("box", model.clone(), start);
        let (t0, r0) = pose_error(&start, &truth);
        let mut tp = vec![(0.0, t0)];
        let mut rp = vec![(0.0, r0)];
        if let Ok(steps) = tracker.refine(0, &start, &GrayView::all(&images), iterations) {
            for (k, (pose, _)) in steps.iter().enumerate() {
                let (t, r) = pose_error(pose, &truth);
                tp.push(((k + 1) as f64, t));
                rp.push(((k + 1) as f64, r));
            }
        }
        ts.push(Series {
            name: name.into(),
            points: tp,
        });
        rs.push(Series {
            name: name.into(),
            points: rp,
        });
    }
    (
        Figure {
            title: "Convergence: translation error (Figure 5.6)".into(),
            x_label: "iteration".into(),
            y_label: "translation error [mm]".into(),
            series: ts,
        },
        Figure {
            title: "Convergence: rotation error (Figure 5.6)".into(),
            x_label: "iteration".into(),
            y_label: "rotation error [deg]".into(),
            series: rs,
        },
    )
}

/// Settings of [`dynamic_run`].
#[derive(Clone, Debug, PartialEq)]
pub struct DynamicSetup {
    /// Frames to run.
    pub frames: usize,
    /// Frame rate, Hz.
    pub fps: f64,
    /// Sinusoid amplitude (m) along world x.
    pub amplitude: f64,
    /// Sinusoid frequency, Hz.
    pub frequency: f64,
    /// Distractor segments per camera, redrawn every frame.
    pub distractors: usize,
    /// Cover part of the object in camera 0 with a box in front of it.
    pub occlude_camera0: bool,
}

/// Per-frame result of [`dynamic_run`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct DynamicFrame {
    /// Time, seconds.
    pub t: f64,
    /// Translation error, mm.
    pub translation_mm: f64,
    /// Rotation error, degrees.
    pub rotation_deg: f64,
    /// The tracker produced a measured pose this frame.
    pub tracked: bool,
    /// Fraction of found edges rejected by the robust stages, final iteration.
    pub rejected: f64,
    /// Pose inliers in camera 0, final iteration.
    pub camera0_inliers: usize,
    /// Cycle time, microseconds.
    pub cycle_us: f64,
    /// The tracker's iteration reports.
    pub iterations: Vec<crate::report::IterationReport>,
}

/// The object moving as `x(t) = A sin(2π f t)` along world x, tracked by all
/// three cameras from the true starting pose.
pub fn dynamic_run(setup: &DynamicSetup) -> Vec<DynamicFrame> {
    let rig = three_camera_rig();
    let model = test_object();
    let mesh = test_mesh(&model);
    let base = Isometry3::new(Vector3::zeros(), Vector3::new(0.2, -0.3, 0.5));
    let mut renderer = Renderer::new(RenderConfig {
        distractors: Distractors {
            count: setup.distractors,
            in_front: true,
            per_frame: true,
            width: 1.5,
            min_level: 100.0,
            max_level: 255.0,
            ..Distractors::default()
        },
        ..RenderConfig::default()
    });
    let dt = 1.0 / setup.fps;
    // Peak acceleration of the sinusoid sets the process noise.
    let accel = setup.amplitude * (std::f64::consts::TAU * setup.frequency).powi(2);
    let config = TrackerConfig {
        frame_interval: dt,
        process_noise: ProcessNoise::for_acceleration(accel),
        ..TrackerConfig::default()
    };
    let mut tracker = Tracker::new(cameras_of(&rig), config);
    tracker.add_object("box", model, base);
    // An occluder between camera 0 and the object, covering about half of it.
    let occluder = Panel {
        camera: 0,
        distance: 0.4 * rig[0].camera.center().coords.norm(),
        offset: 0.035,
        half_extents: Vector3::new(0.03, 0.2, 0.01),
        albedo: 0.3,
    }
    .object(&rig[0].camera);
    (0..setup.frames)
        .map(|k| {
            let t = k as f64 * dt;
            let x = setup.amplitude * (std::f64::consts::TAU * setup.frequency * t).sin();
            let truth = Isometry3::from_parts(Translation3::new(x, 0.0, 0.0), base.rotation);
            let mut scene = vec![SceneObject::new(mesh.clone(), truth)];
            if setup.occlude_camera0 {
                scene.push(occluder.clone());
            }
            let images = renderer.render_all(&rig, &scene, k as u64);
            let report = tracker.track(&GrayView::all(&images)).ok();
            let (te, re) = pose_error(&tracker.objects()[0].pose(), &truth);
            let (tracked, rejected, camera0_inliers, cycle_us) = report
                .as_ref()
                .and_then(|r| r.objects.first().map(|o| (r, o)))
                .map(|(r, o)| {
                    let last = o.iterations.last().cloned().unwrap_or_default();
                    let rejected = if last.found > 0 {
                        1.0 - last.pose_inliers as f64 / last.found as f64
                    } else {
                        1.0
                    };
                    (
                        o.tracked,
                        rejected,
                        o.cameras.first().map_or(0, |c| c.inliers),
                        r.times.total_us,
                    )
                })
                .unwrap_or((false, 1.0, 0, 0.0));
            DynamicFrame {
                t,
                translation_mm: te,
                rotation_deg: re,
                tracked,
                rejected,
                camera0_inliers,
                cycle_us,
                iterations: report
                    .and_then(|r| r.objects.into_iter().next())
                    .map(|o| o.iterations)
                    .unwrap_or_default(),
            }
        })
        .collect()
}

/// Per-frame result of [`recalibration_run`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RecalibrationFrame {
    /// Translation error, mm.
    pub translation_mm: f64,
    /// Rotation error, degrees.
    pub rotation_deg: f64,
    /// Mean reprojection error of the object's vertices in the nudged camera:
    /// the tracker's estimate of it against the true one, pixels.
    pub camera_px: f64,
}

/// A camera "nudged" after calibration: rotated by `nudge_rad` about its own
/// y axis (about its optic centre) and its principal point moved by `u0_px`.
pub fn nudged_camera(camera: &Camera, nudge_rad: f64, u0_px: f64) -> Camera {
    let turn = UnitQuaternion::from_scaled_axis(Vector3::y() * nudge_rad);
    let pose = camera.pose();
    let nudged = Isometry3::from_parts(
        Translation3::from(turn * pose.translation.vector),
        turn * pose.rotation,
    );
    let mut c = Camera::from_pose(camera.intrinsics(), &nudged);
    c.u0 += u0_px;
    c
}

/// The three-camera rig tracking the box moving as a slow sinusoid (10 mm,
/// 0.5 Hz, along world x, with a slow turn) for `frames` frames, camera
/// `camera`'s calibration wrong by [`nudged_camera`]`(nudge_rad, u0_px)` (the
/// images come from the true cameras, the tracker is given the wrong one),
/// and the tracker configured by `config` (camera states on or off).
pub fn recalibration_run(
    camera: usize,
    nudge_rad: f64,
    u0_px: f64,
    frames: usize,
    config: TrackerConfig,
) -> Vec<RecalibrationFrame> {
    let rig = three_camera_rig();
    let model = test_object();
    let mesh = test_mesh(&model);
    let mut believed = cameras_of(&rig);
    let camera = camera.min(believed.len() - 1);
    believed[camera] = nudged_camera(&believed[camera], nudge_rad, u0_px);
    let base = Isometry3::new(Vector3::zeros(), Vector3::new(0.2, -0.3, 0.5));
    let mut renderer = Renderer::new(RenderConfig::default());
    let mut tracker = Tracker::new(believed, config.clone());
    tracker.add_object("box", model.clone(), base);
    let dt = config.frame_interval;
    (0..frames)
        .map(|k| {
            let t = k as f64 * dt;
            let phase = std::f64::consts::TAU * 0.5 * t;
            let truth = Isometry3::from_parts(
                Translation3::new(0.01 * phase.sin(), 0.0, 0.0),
                UnitQuaternion::from_scaled_axis(Vector3::z() * 0.1 * phase.sin()) * base.rotation,
            );
            let scene = [SceneObject::new(mesh.clone(), truth)];
            let images = renderer.render_all(&rig, &scene, k as u64);
            let _ = tracker.track(&GrayView::all(&images));
            let (te, re) = pose_error(&tracker.objects()[0].pose(), &truth);
            let cam = tracker.cameras()[camera];
            let vertices = &model.points;
            let px = vertices
                .iter()
                .filter_map(|v| {
                    let x = truth * v;
                    Some((cam.project(&x)? - rig[camera].camera.project(&x)?).norm())
                })
                .sum::<f64>()
                / vertices.len().max(1) as f64;
            RecalibrationFrame {
                translation_mm: te,
                rotation_deg: re,
                camera_px: px,
            }
        })
        .collect()
}
