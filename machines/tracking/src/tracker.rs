//! The tracking cycle of chapter 5 for any number of calibrated cameras and
//! objects.
//!
//! Per frame and object:
//!
//! 1. **Predict** with the constant-velocity filter ([`crate::kalman`]).
//! 2. **Visibility** of the control points in every camera at the predicted
//!    poses, every object's faces occluding the others (section 5.4.3).
//! 3. Three **iterations** (section 5.3.2) of:
//!    - project each visible control point with its image Jacobian
//!      `J = ∂(u, v)/∂δs` (`δs = [v; ω]`, translation then rotation about the
//!      object origin in world axes, section 5.2.2) and the unit normal `n̂`
//!      of the projected edge;
//!    - **search** along the cardinal direction nearest `n̂`
//!      ([`crate::edge_search`]); on the first iteration within the gated
//!      window `γ √S`, `S = aPaᵀ + r`, `a = n̂ᵀJ` (section 5.4.4), later within
//!      a small fixed window;
//!    - **robust collinearity** per model line and camera
//!      ([`crate::collinearity`]);
//!    - **robust pose** by LMedS ([`crate::pose_solve::lmeds`]);
//!    - **least squares** on the inliers for `δs` (equation 5.2 stacked over
//!      cameras, section 5.2.3) and the pose increment.
//! 4. **Kalman update** with the iterated pose as an absolute measurement
//!    (section 5.3.3). The filter only predicts; the pose reported is the
//!    iterated one, and the displayed pose is that pose lightly smoothed.
//!
//! When too few measurements survive, the object keeps its predicted pose and
//! is reported as not tracked for that frame.

use crate::camera_states::{CameraStateConfig, EdgeRow, JointFilter, JointUpdate, camera_row};
use crate::collinearity::{CollinearityConfig, robust_line};
use crate::edge_search::{EdgeProbe, GrayView, SearchConfig, search};
use crate::kalman::{PoseFilter, PoseNoise, ProcessNoise, rotation_difference};
use crate::lock::{
    LockConfig, LockEvidence, LockState, LockTracker, classify, support, translation_sigma,
};
use crate::pose_solve::{LmedsConfig, Prior, Row, information, least_squares, lmeds, regularised};
use crate::report::{
    CameraCounts, FrameReport, IterationReport, ObjectReport, StageTimes, pose_array,
};
use nalgebra::{Isometry3, Matrix6, Point2, SMatrix, Vector2, Vector6};
use rand::{SeedableRng, rngs::SmallRng};
use std::time::Instant;
use vision::camera::apply_pose_increment;
use vision::model::control::{ControlPoint, Placement, Spacing};
use vision::visibility::{Occluders, VisibilityConfig, view};
use vision::{Camera, ObjectModel};

/// Which robust stages run (the four cases of Figure 5.6).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct RobustStages {
    /// Robust collinearity per model line.
    pub lines: bool,
    /// LMedS over the stacked rows.
    pub pose: bool,
}

impl RobustStages {
    /// Both stages on (the tracker's normal mode).
    pub const BOTH: RobustStages = RobustStages {
        lines: true,
        pose: true,
    };
    /// Both stages off (plain RAPiD).
    pub const NONE: RobustStages = RobustStages {
        lines: false,
        pose: false,
    };
}

/// Everything the cycle can be tuned by.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackerConfig {
    /// Pose-update iterations per frame (thesis: 3).
    pub iterations: usize,
    /// Gate on the innovation, in standard deviations (thesis: 3).
    pub gamma: f64,
    /// Search half-length limits on the first iteration, pixels.
    pub min_radius: f64,
    /// Upper limit of the gated window (thesis: 20 px).
    pub max_radius: f64,
    /// Search half-length on later iterations, pixels.
    pub refine_radius: f64,
    /// Standard deviation of one edge measurement, pixels (the `r` of the gate).
    pub measurement_sigma: f64,
    /// Control point spacing along model edges, metres.
    pub spacing: f64,
    /// At least this many control points on one edge: short edges (a peg's
    /// ends) are the only ones that hold some directions, and with too few
    /// points they are out-voted by the long ones.
    pub min_per_edge: usize,
    /// At most this many control points on one edge.
    pub max_per_edge: usize,
    /// The 1D edge search.
    pub search: SearchConfig,
    /// Learn each control point's edge polarity and require it afterwards.
    pub use_polarity: bool,
    /// Which robust stages run.
    pub robust: RobustStages,
    /// Robust collinearity settings.
    pub collinearity: CollinearityConfig,
    /// Robust pose settings.
    pub lmeds: LmedsConfig,
    /// Visibility settings (the image size is taken from each frame).
    pub visibility: VisibilityConfig,
    /// Time between frames, seconds.
    pub frame_interval: f64,
    /// Process noise of the filter.
    pub process_noise: ProcessNoise,
    /// Noise of the iterated pose as a measurement of the filter.
    pub pose_noise: PoseNoise,
    /// Initial uncertainty of a newly added object's pose.
    pub initial_sigma: PoseNoise,
    /// Weight of the previous displayed pose in the display filter, `[0, 1)`.
    pub display_smoothing: f64,
    /// Fewest rows for a pose fit (at least 6).
    pub min_rows: usize,
    /// Seed of the random sampling.
    pub seed: u64,
    /// Estimate the cameras' parameters in the filter as well (section
    /// 5.3.4, [`crate::camera_states`]); `None`: cameras held at their
    /// calibration.
    pub camera_states: Option<CameraStateConfig>,
    /// Weigh each step against the filter's prediction (its pose covariance
    /// times this factor), so directions the images do not constrain stay
    /// at the prediction; `None`: plain least squares (the thesis).
    pub prior_scale: Option<f64>,
    /// A camera keeping less than this fraction of its visible control
    /// points while another camera agrees is dropped for the frame.
    pub camera_collapse: f64,
    /// Thresholds of the lock state.
    pub lock: LockConfig,
    /// Hypotheses searched on each side along the weakest direction when
    /// an object is lost (0: no re-acquisition).
    pub reacquire_steps: usize,
    /// Image motion between neighbouring hypotheses, pixels.
    pub reacquire_step_px: f64,
}

/// Control points would be this many or more: refused (see
/// [`Tracker::check_model`]).
pub const MAX_CONTROL_POINTS: usize = 100_000;

impl Default for TrackerConfig {
    fn default() -> Self {
        Self {
            iterations: 3,
            gamma: 3.0,
            min_radius: 4.0,
            max_radius: 20.0,
            refine_radius: 5.0,
            measurement_sigma: 0.5,
            spacing: 0.01,
            min_per_edge: 3,
            max_per_edge: 32,
            search: SearchConfig::default(),
            use_polarity: true,
            robust: RobustStages::BOTH,
            collinearity: CollinearityConfig::default(),
            lmeds: LmedsConfig::default(),
            visibility: VisibilityConfig::default(),
            frame_interval: 0.04,
            process_noise: ProcessNoise::default(),
            pose_noise: PoseNoise {
                translation: 1e-3,
                rotation: 0.01,
            },
            initial_sigma: PoseNoise {
                translation: 2e-3,
                rotation: 0.02,
            },
            display_smoothing: 0.3,
            min_rows: 8,
            seed: 0x5eed,
            camera_states: None,
            prior_scale: Some(4.0),
            camera_collapse: 0.15,
            lock: LockConfig::default(),
            reacquire_steps: 8,
            reacquire_step_px: 3.0,
        }
    }
}

impl TrackerConfig {
    /// The tracker as the thesis has it, without the stages added for
    /// issue 15: one control point at least per edge, plain least-squares
    /// steps, no camera dropped, no hypothesis search, edges of any
    /// orientation (the lock state is
    /// still computed). For comparisons.
    pub fn thesis() -> Self {
        let default = Self::default();
        Self {
            min_per_edge: 1,
            search: SearchConfig {
                min_alignment: 0.0,
                ..default.search
            },
            prior_scale: None,
            camera_collapse: 0.0,
            reacquire_steps: 0,
            ..default
        }
    }
}

/// Why a cycle could not run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum TrackError {
    /// A frame set must hold one image per camera.
    ImageCount {
        /// Cameras of the tracker.
        cameras: usize,
        /// Images given.
        images: usize,
    },
}

impl std::fmt::Display for TrackError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::ImageCount { cameras, images } => write!(
                f,
                "frame set has {images} images but the tracker has {cameras} cameras"
            ),
        }
    }
}

impl std::error::Error for TrackError {}

/// Control points `model` would need at `spacing` (metres) with no cap per
/// edge: the total edge length over the spacing. Callers refuse a spacing
/// that makes this exceed [`MAX_CONTROL_POINTS`] (an infinite or NaN
/// demand included).
pub fn control_point_demand(model: &ObjectModel, spacing: f64) -> f64 {
    let length: f64 = (0..model.edges.len())
        .map(|e| {
            let (a, b) = model.edge_points(e);
            (b - a).norm()
        })
        .sum();
    let n = length / spacing;
    if n.is_nan() { f64::INFINITY } else { n }
}

/// One tracked object.
#[derive(Clone, Debug)]
pub struct TrackedObject {
    /// Name used in reports.
    pub name: String,
    /// The model, object frame.
    pub model: ObjectModel,
    /// Control points on the model's edges.
    pub points: Vec<ControlPoint>,
    filter: PoseFilter,
    pose: Isometry3<f64>,
    display: Isometry3<f64>,
    /// Learned polarity per camera and control point (0: unknown).
    polarity: Vec<Vec<i8>>,
    lock: LockTracker,
    edges: Vec<EdgeMark>,
}

/// One control point of the latest frame's final iteration, for display:
/// where it projected and where its edge was found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EdgeMark {
    /// Camera index.
    pub camera: usize,
    /// The projected control point, pixels.
    pub control: Point2<f64>,
    /// The edge found, pixels.
    pub found: Point2<f64>,
    /// Used in the final fit.
    pub inlier: bool,
}

impl TrackedObject {
    /// The latest iterated pose (object to world).
    pub fn pose(&self) -> Isometry3<f64> {
        self.pose
    }

    /// The displayed (lightly filtered) pose.
    pub fn display_pose(&self) -> Isometry3<f64> {
        self.display
    }

    /// The Kalman filter.
    pub fn filter(&self) -> &PoseFilter {
        &self.filter
    }

    /// The lock state after the latest frame, with its evidence.
    pub fn lock(&self) -> &LockTracker {
        &self.lock
    }

    /// The latest frame's control points and the edges they found.
    pub fn edges(&self) -> &[EdgeMark] {
        &self.edges
    }
}

/// One measured control point of one iteration.
#[derive(Clone, Copy, Debug)]
struct Measurement {
    camera: usize,
    point: usize,
    projected: Point2<f64>,
    edge: usize,
    location: Point2<f64>,
    contrast: f64,
    normal: Vector2<f64>,
    row: Row,
}

/// What one iteration produced.
struct Outcome {
    /// The updated pose, `None` when too few measurements survived.
    pose: Option<Isometry3<f64>>,
    report: IterationReport,
    measurements: Vec<Measurement>,
    /// Per measurement: used in the final fit.
    inliers: Vec<bool>,
    /// Per measurement: kept by robust collinearity (the camera-state
    /// update takes these: the pose stage assumes calibrated cameras and
    /// would reject a miscalibrated camera's edges wholesale).
    line_inliers: Vec<bool>,
    /// Information of every visible control point's row, found or not.
    visible_info: Matrix6<f64>,
    /// Information of the rows used in the fit.
    used_info: Matrix6<f64>,
    /// Per camera: control points projected.
    camera_visible: Vec<usize>,
    /// Per camera: rows used in the fit.
    camera_used: Vec<usize>,
    /// Cameras dropped because their inliers collapsed.
    dropped: Vec<usize>,
    /// Per camera: median distance of its collinear edges from the
    /// projection of the pose the other cameras give, pixels.
    camera_residual_px: Vec<Option<f64>>,
}

/// How far to search from each control point.
#[derive(Clone, Copy, Debug)]
enum Window {
    /// `γ √S` from the filter's predicted covariance (section 5.4.4).
    Gated,
    /// A fixed half-length, pixels.
    Fixed(f64),
}

/// What the iterations of one object in one frame produced.
#[derive(Default)]
struct Run {
    /// The final pose, `None` when an iteration had too few measurements.
    pose: Option<Isometry3<f64>>,
    reports: Vec<IterationReport>,
    /// The last iteration's outcome.
    outcome: Option<Outcome>,
    /// The last successful iteration's measurements and inlier flags.
    last: Vec<Measurement>,
    last_inliers: Vec<bool>,
}

/// The direction `v` (unit in `δs`) minimising `vᵀ measured v / vᵀ visible v`:
/// the one the fit's rows hold least compared with what the visible control
/// points could hold.
fn weakest_direction(measured: &Matrix6<f64>, visible: &Matrix6<f64>) -> Option<Vector6<f64>> {
    let l = visible.cholesky()?.l();
    let l_inv = l.try_inverse()?;
    let m = l_inv * measured * l_inv.transpose();
    let eig = ((m + m.transpose()) * 0.5).symmetric_eigen();
    let k = eig.eigenvalues.imin();
    let v = l_inv.transpose() * eig.eigenvectors.column(k);
    v.try_normalize(1e-12)
}

/// The multi-camera, multi-object tracker.
#[derive(Clone, Debug)]
pub struct Tracker {
    cameras: Vec<Camera>,
    objects: Vec<TrackedObject>,
    config: TrackerConfig,
    rng: SmallRng,
    frame: usize,
    /// Camera covariances kept while the joint filter is rebuilt.
    camera_cov: Vec<SMatrix<f64, 10, 10>>,
    /// Objects and cameras in one filter while camera states are on; rebuilt
    /// from the objects' filters when objects are added or reset.
    joint: Option<JointFilter>,
}

/// Where a control point projects, and how it moves with the pose.
#[derive(Clone, Copy, Debug)]
pub struct ProjectedPoint {
    /// Image position, pixels.
    pub point: Point2<f64>,
    /// Unit normal of the projected edge.
    pub normal: Vector2<f64>,
    /// `∂(u, v)/∂δs`.
    pub jacobian: SMatrix<f64, 2, 6>,
}

/// Project control point `cp` of `model` at `pose` into `camera`, with the
/// normal of its projected edge. `None` behind the camera or for an edge
/// seen end-on.
pub fn project_control_point(
    camera: &Camera,
    model: &ObjectModel,
    pose: &Isometry3<f64>,
    cp: &ControlPoint,
) -> Option<ProjectedPoint> {
    let (point, jacobian) = camera.project_object_point_jacobian(pose, &cp.position)?;
    // The first three columns are ∂(u, v)/∂X_world: they carry the edge tangent.
    let dir = pose.rotation * model.edge_vector(cp.edge);
    let tangent = jacobian.fixed_view::<2, 3>(0, 0) * dir;
    let len = tangent.norm();
    if len < 1e-9 {
        return None;
    }
    Some(ProjectedPoint {
        point,
        normal: Vector2::new(-tangent.y, tangent.x) / len,
        jacobian,
    })
}

impl Tracker {
    /// A tracker for calibrated `cameras` (their order is the order of the
    /// images in every frame set).
    pub fn new(cameras: Vec<Camera>, config: TrackerConfig) -> Self {
        let rng = SmallRng::seed_from_u64(config.seed);
        Self {
            cameras,
            objects: Vec::new(),
            config,
            rng,
            frame: 0,
            camera_cov: Vec::new(),
            joint: None,
        }
    }

    /// Start tracking `model` at `pose` (object to world); returns its index.
    pub fn add_object(
        &mut self,
        name: impl Into<String>,
        model: ObjectModel,
        pose: Isometry3<f64>,
    ) -> usize {
        let points = model.control_points(
            &Spacing::Model(self.config.spacing),
            &Placement {
                min_per_edge: self.config.min_per_edge,
                max_per_edge: self.config.max_per_edge,
            },
        );
        let filter = PoseFilter::new(
            &pose,
            self.config.initial_sigma,
            PoseNoise {
                translation: 0.05,
                rotation: 0.5,
            },
            self.config.process_noise,
        );
        let polarity = vec![vec![0i8; points.len()]; self.cameras.len()];
        self.forget_joint();
        self.objects.push(TrackedObject {
            name: name.into(),
            model,
            points,
            filter,
            pose,
            display: pose,
            polarity,
            lock: LockTracker::default(),
            edges: Vec::new(),
        });
        self.objects.len() - 1
    }

    /// Re-initialise object `index` at `pose` (e.g. after the operator picked
    /// points); velocities are kept, learned polarities forgotten.
    pub fn reset_object(&mut self, index: usize, pose: Isometry3<f64>) {
        if let Some(o) = self.objects.get_mut(index) {
            o.filter.set_pose(&pose);
            o.pose = pose;
            o.display = pose;
            for p in &mut o.polarity {
                p.fill(0);
            }
            o.lock.reset();
            self.forget_joint();
        }
    }

    /// Overwrite object `index`'s estimate with `pose` as if the tracker had
    /// drifted there: filter covariance, velocities, polarities and lock
    /// history are kept. A fault injection, for testing that a wrong pose
    /// is noticed.
    pub fn plant_pose(&mut self, index: usize, pose: Isometry3<f64>) {
        if let Some(o) = self.objects.get_mut(index) {
            o.filter.set_pose(&pose);
            o.pose = pose;
            o.display = pose;
        }
    }

    /// The cameras' estimated parameter covariances (camera states on and at
    /// least one frame tracked), in camera order.
    pub fn camera_covariances(&self) -> Option<Vec<SMatrix<f64, 10, 10>>> {
        let j = self.joint.as_ref()?;
        Some((0..j.cameras()).map(|c| j.camera_covariance(c)).collect())
    }

    /// Drop the joint filter (it is rebuilt from the objects' filters next
    /// frame); the cameras keep their estimates and covariances.
    fn forget_joint(&mut self) {
        if let Some(j) = self.joint.take() {
            self.camera_cov = (0..j.cameras()).map(|c| j.camera_covariance(c)).collect();
        }
    }

    /// Predict every object (and, with camera states, the cameras).
    fn predict(&mut self) {
        let dt = self.config.frame_interval;
        let Some(config) = self.config.camera_states.clone() else {
            for o in &mut self.objects {
                o.filter.predict(dt);
            }
            return;
        };
        let joint = self.joint.get_or_insert_with(|| {
            let filters: Vec<&PoseFilter> = self.objects.iter().map(|o| &o.filter).collect();
            let mut j = JointFilter::new(&filters, &self.cameras, &config);
            for (c, cov) in self.camera_cov.iter().enumerate().take(self.cameras.len()) {
                j.set_camera(c, &self.cameras[c], cov);
            }
            j
        });
        joint.predict(dt);
        for (k, o) in self.objects.iter_mut().enumerate() {
            let (n, x, p) = joint.object_parts(k);
            o.filter.set_state(n, x, p);
        }
    }

    /// The joint update of object `oi` with the edges of its first
    /// iteration kept by robust collinearity (measured at `lin_pose`); writes the new estimates back to
    /// the objects' filters and the cameras. `None` when camera states are off.
    fn update_camera_states(
        &mut self,
        oi: usize,
        lin_pose: &Isometry3<f64>,
        measurements: &[Measurement],
        inliers: &[bool],
    ) -> Option<JointUpdate> {
        let joint = self.joint.as_mut()?;
        let points = &self.objects.get(oi)?.points;
        let rows: Vec<EdgeRow> = measurements
            .iter()
            .zip(inliers)
            .filter(|(_, inl)| **inl)
            .filter_map(|(m, _)| {
                let cam = self.cameras.get(m.camera)?;
                let cp = points.get(m.point)?;
                Some(EdgeRow {
                    camera: m.camera,
                    pose_row: m.row.a,
                    camera_row: camera_row(cam, lin_pose, &cp.position, &m.normal)?,
                    m: m.row.m,
                })
            })
            .collect();
        let variance = self.config.measurement_sigma.powi(2);
        let update = joint.update_edges(oi, lin_pose, &self.cameras, &rows, variance);
        for (k, o) in self.objects.iter_mut().enumerate() {
            let (n, x, p) = joint.object_parts(k);
            o.filter.set_state(n, x, p);
        }
        for (c, cam) in self.cameras.iter_mut().enumerate() {
            *cam = joint.camera(c);
        }
        Some(update)
    }

    /// The tracked objects.
    pub fn objects(&self) -> &[TrackedObject] {
        &self.objects
    }

    /// The cameras.
    pub fn cameras(&self) -> &[Camera] {
        &self.cameras
    }

    /// The configuration.
    pub fn config(&self) -> &TrackerConfig {
        &self.config
    }

    /// Change the configuration (control points are kept).
    pub fn config_mut(&mut self) -> &mut TrackerConfig {
        &mut self.config
    }

    /// One cycle on a frame set (one image per camera, in camera order).
    pub fn track(&mut self, images: &[GrayView<'_>]) -> Result<FrameReport, TrackError> {
        if images.len() != self.cameras.len() {
            return Err(TrackError::ImageCount {
                cameras: self.cameras.len(),
                images: images.len(),
            });
        }
        let start = Instant::now();
        let mut times = StageTimes::default();

        let t = Instant::now();
        self.predict();
        times.predict_us = micros(t);

        // Visibility at the predicted poses; every object occludes the others.
        let t = Instant::now();
        let predicted: Vec<Isometry3<f64>> = self.objects.iter().map(|o| o.filter.pose()).collect();
        let scene: Vec<(&ObjectModel, Isometry3<f64>)> = self
            .objects
            .iter()
            .zip(&predicted)
            .map(|(o, p)| (&o.model, *p))
            .collect();
        let occluders = Occluders::new(&scene);
        let visible: Vec<Vec<Vec<usize>>> = self
            .objects
            .iter()
            .enumerate()
            .map(|(oi, o)| {
                self.cameras
                    .iter()
                    .zip(images)
                    .map(|(cam, img)| {
                        let mut vis = self.config.visibility;
                        vis.image_size = Some((img.width as u32, img.height as u32));
                        view(
                            cam,
                            &o.model,
                            &predicted[oi],
                            oi,
                            &occluders,
                            &o.points,
                            &vis,
                        )
                        .visible_indices()
                    })
                    .collect()
            })
            .collect();
        times.visibility_us = micros(t);

        let mut reports = Vec::with_capacity(self.objects.len());
        for (oi, vis) in visible.iter().enumerate() {
            let joint_on = self.joint.is_some();
            // With camera states the joint filter owns the update; the prior
            // and the hypothesis search belong to the plain filter.
            let prior = (!joint_on).then_some(predicted[oi]);
            let mut run = self.run_iterations(
                oi,
                &predicted[oi],
                prior.as_ref(),
                vis,
                images,
                true,
                &mut times,
            );
            let mut evidence = self.evidence(oi, &run, &predicted[oi]);
            let mut state = classify(&evidence, &self.config.lock);
            let mut reacquired = false;
            if state == LockState::Lost && !joint_on {
                let weak_held = evidence.support >= self.config.lock.support_lost;
                if evidence.measured && weak_held {
                    // Every direction measured, but far from the prediction:
                    // the images are trusted over the motion model.
                    reacquired = true;
                } else if let Some((r, e)) =
                    self.reacquire(oi, &predicted[oi], &run, vis, images, &mut times)
                {
                    run = r;
                    evidence = e;
                    reacquired = true;
                }
            }
            if reacquired {
                state = classify(
                    &LockEvidence {
                        nis: 0.0,
                        ..evidence.clone()
                    },
                    &self.config.lock,
                );
            }
            let t = Instant::now();
            let config = &self.config;
            let o = &mut self.objects[oi];
            let mut cameras = vec![CameraCounts::default(); self.cameras.len()];
            for (c, v) in vis.iter().enumerate() {
                cameras[c].visible = v.len();
            }
            let accepted = run.pose.filter(|_| state != LockState::Lost);
            o.edges.clear();
            o.edges.extend(
                run.last
                    .iter()
                    .zip(&run.last_inliers)
                    .map(|(m, &inl)| EdgeMark {
                        camera: m.camera,
                        control: m.projected,
                        found: m.location,
                        inlier: inl,
                    }),
            );
            for (m, &inl) in run.last.iter().zip(&run.last_inliers) {
                cameras[m.camera].found += 1;
                if inl {
                    cameras[m.camera].inliers += 1;
                    if config.use_polarity && accepted.is_some() {
                        o.polarity[m.camera][m.point] = if m.contrast > 0.0 { 1 } else { -1 };
                    }
                }
            }
            let lock = if reacquired {
                o.lock.lose(evidence)
            } else {
                o.lock.observe(evidence, &config.lock)
            };
            match accepted {
                Some(pose) => {
                    if !joint_on {
                        if reacquired {
                            o.filter.set_pose(&pose);
                        }
                        o.filter.update_pose(&pose, &config.pose_noise);
                    }
                    o.pose = pose;
                    let w = 1.0 - config.display_smoothing.clamp(0.0, 0.999);
                    let rot = o.display.rotation.slerp(&pose.rotation, w);
                    let tr = o
                        .display
                        .translation
                        .vector
                        .lerp(&pose.translation.vector, w);
                    o.display = Isometry3::from_parts(tr.into(), rot);
                }
                None => o.pose = o.filter.pose(),
            }
            times.update_us += micros(t);
            reports.push(ObjectReport {
                name: o.name.clone(),
                tracked: accepted.is_some(),
                lock,
                reacquired,
                evidence: o.lock.evidence.clone(),
                pose: pose_array(&o.pose),
                display_pose: pose_array(&o.display),
                iterations: run.reports,
                cameras,
            });
        }
        times.total_us = micros(start);
        let frame = self.frame;
        self.frame += 1;
        Ok(FrameReport {
            frame,
            objects: reports,
            times,
        })
    }

    /// The pose-update iterations of object `oi` from `start` (the first
    /// within the gated window when `gated`, the rest within the refine
    /// radius), each step weighed against `prior` when given.
    #[allow(clippy::too_many_arguments)]
    fn run_iterations(
        &mut self,
        oi: usize,
        start: &Isometry3<f64>,
        prior: Option<&Isometry3<f64>>,
        vis: &[Vec<usize>],
        images: &[GrayView<'_>],
        gated: bool,
        times: &mut StageTimes,
    ) -> Run {
        let mut pose = *start;
        let mut run = Run::default();
        for it in 0..self.config.iterations {
            let window = if it == 0 && gated {
                Window::Gated
            } else {
                Window::Fixed(self.config.refine_radius)
            };
            let outcome = self.iterate(oi, &pose, vis, images, window, prior, times);
            run.reports.push(outcome.report.clone());
            let Some(p) = outcome.pose else {
                run.pose = None;
                run.outcome = Some(outcome);
                break;
            };
            pose = p;
            // With camera states, the first iteration's edges (found at
            // the prediction) are the Kalman update of objects and cameras
            // together; the later iterations refine the pose from there
            // with the new cameras.
            if it == 0
                && gated
                && self
                    .update_camera_states(oi, start, &outcome.measurements, &outcome.line_inliers)
                    .is_some()
            {
                pose = self.objects[oi].filter.pose();
            }
            run.pose = Some(pose);
            run.last = outcome.measurements.clone();
            run.last_inliers = outcome.inliers.clone();
            run.outcome = Some(outcome);
        }
        run
    }

    /// The lock evidence of a run of object `oi` against its prediction.
    fn evidence(&self, oi: usize, run: &Run, predicted: &Isometry3<f64>) -> LockEvidence {
        let Some(out) = &run.outcome else {
            return LockEvidence::default();
        };
        let nis = run
            .pose
            .map_or(0.0, |pose| self.evidence_nis(oi, &pose, predicted));
        LockEvidence {
            measured: run.pose.is_some(),
            support: support(&out.used_info, &out.visible_info),
            camera_fraction: out
                .camera_visible
                .iter()
                .zip(&out.camera_used)
                .map(|(&v, &u)| (v > 0).then(|| u as f64 / v as f64))
                .collect(),
            dropped_cameras: out.dropped.clone(),
            camera_residual_px: out.camera_residual_px.clone(),
            nis,
            rms_px: out.report.rms_after_px,
            sigma_mm: translation_sigma(
                &out.used_info,
                out.report.rms_after_px.max(self.config.measurement_sigma),
            ) * 1e3,
        }
    }

    /// Re-acquisition of a lost object `oi`: hypotheses from the prediction
    /// along the direction the failed run held least, each scored by the
    /// evidence along that direction its control points find close by; the
    /// best is iterated and kept if its evidence no longer says Lost.
    fn reacquire(
        &mut self,
        oi: usize,
        predicted: &Isometry3<f64>,
        failed: &Run,
        vis: &[Vec<usize>],
        images: &[GrayView<'_>],
        times: &mut StageTimes,
    ) -> Option<(Run, LockEvidence)> {
        let steps = self.config.reacquire_steps;
        let out = failed.outcome.as_ref()?;
        if steps == 0 {
            return None;
        }
        let dir = weakest_direction(&out.used_info, &out.visible_info)?;
        let t = Instant::now();
        let score = |pose: &Isometry3<f64>| -> (f64, f64) {
            let o = &self.objects[oi];
            let (mut found, mut total) = (0.0, 0.0);
            for (c, (cam, img)) in self.cameras.iter().zip(images).enumerate() {
                for &pi in &vis[c] {
                    let cp = &o.points[pi];
                    let Some(pp) = project_control_point(cam, &o.model, pose, cp) else {
                        continue;
                    };
                    let w = (pp.jacobian.transpose() * pp.normal).dot(&dir).powi(2);
                    total += w;
                    let probe = EdgeProbe {
                        point: pp.point,
                        normal: pp.normal,
                        radius: self.config.reacquire_step_px,
                        polarity: if self.config.use_polarity {
                            o.polarity[c][pi]
                        } else {
                            0
                        },
                    };
                    if search(img, &probe, &self.config.search).is_some() {
                        found += w;
                    }
                }
            }
            (found, total)
        };
        // Step so that neighbouring hypotheses move the most sensitive
        // control point by `reacquire_step_px`.
        let (_, total) = score(predicted);
        let count = vis.iter().map(Vec::len).sum::<usize>().max(1) as f64;
        let rate = (total / count).sqrt() * 2.0;
        if rate.is_nan() || rate <= 0.0 {
            return None;
        }
        let h = self.config.reacquire_step_px / rate;
        let mut best: Option<(f64, Isometry3<f64>)> = None;
        for k in -(steps as i64)..=steps as i64 {
            let pose = apply_pose_increment(predicted, &(dir * (h * k as f64)));
            let (found, total) = score(&pose);
            let s = if total > 0.0 { found / total } else { 0.0 };
            if best.as_ref().is_none_or(|(b, _)| s > *b) {
                best = Some((s, pose));
            }
        }
        times.search_us += micros(t);
        let (_, start) = best?;
        let run = self.run_iterations(oi, &start, Some(&start), vis, images, false, times);
        let mut evidence = self.evidence(oi, &run, &start);
        let good = classify(
            &LockEvidence {
                nis: 0.0,
                ..evidence.clone()
            },
            &self.config.lock,
        ) != LockState::Lost;
        // Record the jump from the prediction in the evidence.
        evidence.nis = run
            .pose
            .map_or(f64::INFINITY, |p| self.evidence_nis(oi, &p, predicted));
        good.then_some((run, evidence))
    }

    /// Normalised innovation squared of `pose` as a measurement of object
    /// `oi`'s filter, predicted at `predicted`.
    fn evidence_nis(&self, oi: usize, pose: &Isometry3<f64>, predicted: &Isometry3<f64>) -> f64 {
        let z = offset(pose, predicted);
        let n = &self.config.pose_noise;
        let mut s = self.objects[oi].filter.pose_covariance();
        for i in 0..3 {
            s[(i, i)] += n.translation.powi(2);
            s[(i + 3, i + 3)] += n.rotation.powi(2);
        }
        s.try_inverse()
            .map_or(f64::INFINITY, |si| (z.transpose() * si * z)[0])
    }

    /// Run `iterations` pose updates of object `index` on a still frame set,
    /// starting from `start`, without touching the filter. Returns the pose
    /// after each iteration (the convergence experiment of Figure 5.6).
    pub fn refine(
        &mut self,
        index: usize,
        start: &Isometry3<f64>,
        images: &[GrayView<'_>],
        iterations: usize,
    ) -> Result<Vec<(Isometry3<f64>, IterationReport)>, TrackError> {
        if images.len() != self.cameras.len() {
            return Err(TrackError::ImageCount {
                cameras: self.cameras.len(),
                images: images.len(),
            });
        }
        let mut out = Vec::with_capacity(iterations);
        if index >= self.objects.len() {
            return Ok(out);
        }
        let mut pose = *start;
        let mut times = StageTimes::default();
        for it in 0..iterations {
            // Visibility follows the estimate: the start may be far off.
            let o = &self.objects[index];
            let occluders = Occluders::new(&[(&o.model, pose)]);
            let vis: Vec<Vec<usize>> = self
                .cameras
                .iter()
                .zip(images)
                .map(|(cam, img)| {
                    let mut v = self.config.visibility;
                    v.image_size = Some((img.width as u32, img.height as u32));
                    view(cam, &o.model, &pose, 0, &occluders, &o.points, &v).visible_indices()
                })
                .collect();
            // Without a filter to gate by, the window halves from the largest.
            let radius =
                (self.config.max_radius * 0.5f64.powi(it as i32)).max(self.config.refine_radius);
            let outcome = self.iterate(
                index,
                &pose,
                &vis,
                images,
                Window::Fixed(radius),
                None,
                &mut times,
            );
            if let Some(p) = outcome.pose {
                pose = p;
            }
            out.push((pose, outcome.report));
        }
        Ok(out)
    }

    /// One pose-update iteration of object `oi` from `pose`, each step
    /// weighed against the filter's prediction `prior` when given.
    // The cycle's state is passed in pieces so one object's iteration
    // borrows only what it reads.
    #[allow(clippy::too_many_arguments)]
    fn iterate(
        &mut self,
        oi: usize,
        pose: &Isometry3<f64>,
        visible: &[Vec<usize>],
        images: &[GrayView<'_>],
        window: Window,
        prior: Option<&Isometry3<f64>>,
        times: &mut StageTimes,
    ) -> Outcome {
        let config = &self.config;
        let o = &self.objects[oi];
        let mut report = IterationReport::default();
        let r = config.measurement_sigma.powi(2);
        let mut visible_info = Matrix6::zeros();
        let mut camera_visible = vec![0usize; self.cameras.len()];

        // Search.
        let t = Instant::now();
        let mut meas: Vec<Measurement> = Vec::new();
        for (c, (cam, img)) in self.cameras.iter().zip(images).enumerate() {
            for &pi in &visible[c] {
                report.control_points += 1;
                let cp = &o.points[pi];
                let Some(pp) = project_control_point(cam, &o.model, pose, cp) else {
                    continue;
                };
                let a_vec = pp.jacobian.transpose() * pp.normal;
                visible_info.syger(1.0, &a_vec, &a_vec, 1.0);
                camera_visible[c] += 1;
                let a: [f64; 6] = a_vec.into();
                let radius = match window {
                    Window::Gated => {
                        // With camera states the window also covers the
                        // cameras' uncertainty.
                        let s = match &self.joint {
                            Some(j) => camera_row(cam, pose, &cp.position, &pp.normal)
                                .map_or(f64::INFINITY, |h| j.innovation_variance(oi, c, &a, &h, r)),
                            None => o.filter.innovation_variance(&a, r),
                        };
                        (config.gamma * s.sqrt()).clamp(config.min_radius, config.max_radius)
                    }
                    Window::Fixed(radius) => radius,
                };
                let probe = EdgeProbe {
                    point: pp.point,
                    normal: pp.normal,
                    radius,
                    polarity: if config.use_polarity {
                        o.polarity[c][pi]
                    } else {
                        0
                    },
                };
                if let Some(hit) = search(img, &probe, &config.search) {
                    meas.push(Measurement {
                        camera: c,
                        point: pi,
                        projected: pp.point,
                        edge: cp.edge,
                        location: hit.location,
                        contrast: hit.contrast,
                        normal: pp.normal,
                        row: Row { a, m: hit.distance },
                    });
                }
            }
        }
        report.found = meas.len();
        times.search_us += micros(t);

        // Robust collinearity, per camera and model edge.
        let t = Instant::now();
        let mut keep = vec![true; meas.len()];
        if config.robust.lines {
            let mut order: Vec<usize> = (0..meas.len()).collect();
            order.sort_by_key(|&i| (meas[i].camera, meas[i].edge));
            let mut start = 0;
            let mut locs = Vec::new();
            while start < order.len() {
                let key = (meas[order[start]].camera, meas[order[start]].edge);
                let mut end = start;
                while end < order.len() && (meas[order[end]].camera, meas[order[end]].edge) == key {
                    end += 1;
                }
                locs.clear();
                locs.extend(order[start..end].iter().map(|&i| meas[i].location));
                let fit = robust_line(&locs, &config.collinearity, &mut self.rng);
                for (k, &i) in order[start..end].iter().enumerate() {
                    keep[i] = fit.inliers[k];
                }
                start = end;
            }
        }
        report.line_inliers = keep.iter().filter(|&&k| k).count();
        times.lines_us += micros(t);

        // Robust pose and least squares.
        let t = Instant::now();
        let candidates: Vec<usize> = (0..meas.len()).filter(|&i| keep[i]).collect();
        let rows: Vec<Row> = candidates.iter().map(|&i| meas[i].row).collect();
        let mut use_row = vec![true; rows.len()];
        if config.robust.pose
            && let Some(fit) = lmeds(&rows, &config.lmeds, &mut self.rng)
        {
            use_row = fit.inliers;
            report.sigma_px = fit.sigma;
        }
        // A camera whose inliers collapsed while another camera agrees is
        // dropped for the frame: its few surviving rows are more likely
        // clutter that happened to fit than the object.
        let mut camera_used = vec![0usize; self.cameras.len()];
        for (k, &i) in candidates.iter().enumerate() {
            if use_row[k] {
                camera_used[meas[i].camera] += 1;
            }
        }
        let fraction = |c: usize| camera_used[c] as f64 / camera_visible[c].max(1) as f64;
        let agreeing = (0..camera_used.len())
            .filter(|&c| camera_visible[c] > 0 && fraction(c) >= config.lock.camera_agrees)
            .count();
        let dropped: Vec<usize> = (0..camera_used.len())
            .filter(|&c| {
                camera_visible[c] > 0 && camera_used[c] > 0 && fraction(c) < config.camera_collapse
            })
            .filter(|_| agreeing > 0)
            .collect();
        for (k, &i) in candidates.iter().enumerate() {
            if dropped.contains(&meas[i].camera) {
                use_row[k] = false;
            }
        }
        for &c in &dropped {
            camera_used[c] = 0;
        }
        let mut inliers = vec![false; meas.len()];
        for (k, &i) in candidates.iter().enumerate() {
            inliers[i] = use_row[k];
        }
        let used: Vec<&Row> = rows
            .iter()
            .zip(&use_row)
            .filter(|(_, u)| **u)
            .map(|(r, _)| r)
            .collect();
        visible_info.fill_upper_triangle_with_lower_triangle();
        let used_info = information(used.iter().map(|r| &r.a));
        report.pose_inliers = used.len();
        report.rms_before_px = rms(used.iter().map(|r| r.m));
        let prior = prior.and_then(|predicted| {
            let scale = config.prior_scale?;
            let info = (o.filter.pose_covariance() * scale).try_inverse()?;
            let back = offset(predicted, pose);
            Some(Prior { mean: back, info })
        });
        let ds = if used.len() >= config.min_rows.max(6) {
            match &prior {
                Some(p) => regularised(used.iter().copied(), r, p),
                None => least_squares(used.iter().copied()),
            }
        } else {
            None
        };
        times.pose_us += micros(t);
        let Some(ds) = ds.filter(|d| d.iter().all(|v| v.is_finite())) else {
            return Outcome {
                pose: None,
                report,
                measurements: meas,
                inliers,
                line_inliers: keep,
                visible_info,
                used_info,
                camera_visible,
                camera_used,
                dropped,
                camera_residual_px: vec![None; self.cameras.len()],
            };
        };
        report.rms_after_px = rms(used.iter().map(|r| r.residual(&ds)));
        report.correction_m = ds.fixed_rows::<3>(0).norm();
        report.correction_rad = ds.fixed_rows::<3>(3).norm();
        let new_pose = apply_pose_increment(pose, &Vector6::from(ds));
        // Agreement: each camera's collinear edges against the pose the
        // other cameras' inliers give on their own (the fused pose is
        // pulled towards a camera that disagrees; without it, it is not).
        let solve = |without: usize| {
            let rest = candidates
                .iter()
                .zip(&rows)
                .zip(&use_row)
                .filter(|((i, _), u)| **u && meas[**i].camera != without)
                .map(|((_, row), _)| row);
            match &prior {
                Some(p) => regularised(rest, r, p),
                None => least_squares(rest),
            }
        };
        let mut camera_residual_px = vec![None; self.cameras.len()];
        if self.cameras.len() > 1 {
            for (c, slot) in camera_residual_px.iter_mut().enumerate() {
                if camera_used[c] == 0 {
                    continue;
                }
                let Some(others) = solve(c) else { continue };
                *slot = camera_medians(
                    self.cameras.len(),
                    candidates
                        .iter()
                        .zip(&rows)
                        .filter(|(i, _)| meas[**i].camera == c)
                        .map(|(&i, row)| (meas[i].camera, row.residual(&others).abs())),
                )[c];
            }
        }
        Outcome {
            pose: Some(new_pose),
            report,
            measurements: meas,
            inliers,
            line_inliers: keep,
            visible_info,
            used_info,
            camera_visible,
            camera_used,
            dropped,
            camera_residual_px,
        }
    }
}

/// Fewest edges a camera needs for its median residual to count.
const MIN_EDGES_FOR_AGREEMENT: usize = 6;

/// Per camera, the median of the `(camera, value)` pairs' values (`None`
/// with fewer than [`MIN_EDGES_FOR_AGREEMENT`]).
fn camera_medians(cameras: usize, values: impl Iterator<Item = (usize, f64)>) -> Vec<Option<f64>> {
    let mut per: Vec<Vec<f64>> = vec![Vec::new(); cameras];
    for (c, v) in values {
        if let Some(p) = per.get_mut(c) {
            p.push(v);
        }
    }
    per.into_iter()
        .map(|mut v| {
            if v.len() < MIN_EDGES_FOR_AGREEMENT {
                return None;
            }
            let mid = v.len() / 2;
            Some(*v.select_nth_unstable_by(mid, f64::total_cmp).1)
        })
        .collect()
}

/// The pose increment `δs` taking `from` to `to` (the inverse of
/// [`apply_pose_increment`] to first order).
fn offset(to: &Isometry3<f64>, from: &Isometry3<f64>) -> Vector6<f64> {
    let t = to.translation.vector - from.translation.vector;
    let a = rotation_difference(&to.rotation, &from.rotation);
    Vector6::new(t.x, t.y, t.z, a.x, a.y, a.z)
}

fn micros(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e6
}

fn rms(values: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for v in values {
        s += v * v;
        n += 1;
    }
    if n == 0 { 0.0 } else { (s / n as f64).sqrt() }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::{Point3, Vector3};

    fn camera() -> Camera {
        Camera::look_at(
            &Point3::new(1.2, 0.4, 0.5),
            &Point3::origin(),
            &Vector3::z(),
            900.0,
            950.0,
            320.0,
            240.0,
        )
        .unwrap()
    }

    /// The measurement row `a = n̂ᵀ J` against central differences of the
    /// perpendicular image distance under the pose increment.
    #[test]
    fn measurement_row_matches_finite_differences() {
        let model = ObjectModel::cuboid(Vector3::new(0.1, 0.06, 0.04));
        let points = model.control_points(&Spacing::Model(0.03), &Placement::default());
        let pose = Isometry3::new(
            Vector3::new(0.02, -0.01, 0.03),
            Vector3::new(0.3, -0.4, 0.2),
        );
        let cam = camera();
        let h = 1e-6;
        for cp in points.iter().step_by(5) {
            let pp = project_control_point(&cam, &model, &pose, cp).unwrap();
            let a = pp.jacobian.transpose() * pp.normal;
            for k in 0..6 {
                let mut d = Vector6::zeros();
                d[k] = h;
                let plus = cam
                    .project(&(apply_pose_increment(&pose, &d) * cp.position))
                    .unwrap();
                let minus = cam
                    .project(&(apply_pose_increment(&pose, &(-d)) * cp.position))
                    .unwrap();
                let numeric = pp.normal.dot(&(plus - minus)) / (2.0 * h);
                assert_relative_eq!(a[k], numeric, epsilon = 1e-3, max_relative = 1e-5);
            }
        }
    }

    #[test]
    fn edge_normal_is_perpendicular_to_projected_edge() {
        let model = ObjectModel::cuboid(Vector3::new(0.1, 0.06, 0.04));
        let points = model.control_points(&Spacing::Model(0.05), &Placement::default());
        let pose = Isometry3::new(Vector3::zeros(), Vector3::new(0.1, 0.2, -0.3));
        let cam = camera();
        for cp in &points {
            let pp = project_control_point(&cam, &model, &pose, cp).unwrap();
            let (a, b) = model.edge_points(cp.edge);
            let (pa, pb) = (
                cam.project(&(pose * a)).unwrap(),
                cam.project(&(pose * b)).unwrap(),
            );
            let along = (pb - pa).normalize();
            assert_relative_eq!(pp.normal.dot(&along), 0.0, epsilon = 1e-9);
            assert_relative_eq!(pp.normal.norm(), 1.0, epsilon = 1e-12);
        }
    }

    #[test]
    fn wrong_image_count_is_an_error() {
        let mut t = Tracker::new(vec![camera(), camera()], TrackerConfig::default());
        let data = vec![0u8; 4];
        let img = GrayView::new(2, 2, &data).unwrap();
        assert_eq!(
            t.track(&[img]),
            Err(TrackError::ImageCount {
                cameras: 2,
                images: 1
            })
        );
        assert!(
            TrackError::ImageCount {
                cameras: 2,
                images: 1
            }
            .to_string()
            .contains("1 images")
        );
    }

    #[test]
    fn blank_frames_leave_the_object_on_its_prediction() {
        let mut t = Tracker::new(vec![camera()], TrackerConfig::default());
        let pose = Isometry3::identity();
        t.add_object(
            "box",
            ObjectModel::cuboid(Vector3::new(0.1, 0.06, 0.04)),
            pose,
        );
        let data = vec![90u8; 640 * 480];
        let img = GrayView::new(640, 480, &data).unwrap();
        let r = t.track(&[img]).unwrap();
        assert!(!r.objects[0].tracked);
        assert!(r.objects[0].iterations[0].control_points > 0);
        assert_eq!(r.objects[0].iterations[0].found, 0);
        assert_relative_eq!(
            t.objects()[0].pose().translation.vector,
            pose.translation.vector,
            epsilon = 1e-12
        );
    }
}
