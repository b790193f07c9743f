//! The calibration procedure of Figure 4.9, as a step-by-step [`Procedure`]
//! that a supervisor drives (the `calibrate.fsm` machine of the `machines`
//! crate), and [`run_simulated`], the same steps in a plain loop over the
//! simulated workcell.
//!
//! 1. Initialise: the operator places the tool at six well-spread points and
//!    clicks the tip in every image ([`Procedure::manual_target`],
//!    [`Procedure::record_click`]); linear calibration of each camera, then
//!    the bundle adjustment, give cameras and covariances
//!    ([`Procedure::bootstrap`]). Should six be too poorly spread for a linear
//!    calibration, the operator places more, up to [`MAX_MANUAL_POINTS`].
//! 2. Iterate: the arm visits the point set; in every camera the tip is
//!    located from the predicted tool pose and the current calibration
//!    ([`crate::tip`]) and gated by the innovation ellipse
//!    ([`Procedure::measure`]); all accepted correspondences go to the linear
//!    calibration and the bundle adjustment ([`Procedure::finish_round`]).
//!    The measurements are then discarded and the round repeated with the
//!    improved calibration,
//! 3. until the focal lengths change by less than
//!    [`ProcedureConfig::stable_sigmas`] standard deviations between rounds (or
//!    [`ProcedureConfig::max_rounds`] is reached); output the last
//!    calibration.
//!
//! Nothing here moves an arm or grabs an image: the caller does, and hands
//! the procedure what it saw.

use crate::bundle::Observation;
use crate::error::CalibrationError;
use crate::lm::LmConfig;
use crate::pinhole;
use crate::pipeline::{Calibration, CalibrationData, calibrate};
use crate::sim::{SimScene, render_config, render_tool};
use crate::tip::{TipLocator, TipPrediction, chi_square_2dof};
use crate::world_model::WorldPointModel;
use image::GrayImage;
use nalgebra::{Isometry3, Matrix3, Vector2, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::Serialize;

/// The fewest points the operator places by hand (a linear calibration
/// needs six).
pub const MIN_MANUAL_POINTS: usize = 6;

/// The most points the operator is asked to place by hand.
pub const MAX_MANUAL_POINTS: usize = 12;

/// Settings of the procedure.
#[derive(Clone, Debug, PartialEq)]
pub struct ProcedureConfig {
    pub model: WorldPointModel,
    pub lm: LmConfig,
    pub locator: TipLocator,
    /// Gate probability (chi-square, two degrees of freedom).
    pub gate_probability: f64,
    /// Noise of the operator's manual tip clicks, pixels.
    pub click_sigma: f64,
    pub max_rounds: usize,
    /// The calibration is stable when no focal length moved by more than
    /// this many of its standard deviations since the last round (the
    /// measurements are re-taken every round, so a relative tolerance would
    /// chase the measurement noise).
    pub stable_sigmas: f64,
    pub seed: u64,
}

impl Default for ProcedureConfig {
    fn default() -> Self {
        ProcedureConfig {
            model: WorldPointModel::correlated(),
            lm: LmConfig::default(),
            locator: TipLocator::default(),
            gate_probability: 0.99,
            click_sigma: 0.3,
            max_rounds: 5,
            stable_sigmas: 0.5,
            seed: 1,
        }
    }
}

/// What one round did.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RoundReport {
    /// 0 is the six-point bootstrap.
    pub round: usize,
    /// Tip measurements tried (points x cameras).
    pub attempted: usize,
    pub accepted: usize,
    /// Rejected by the gate.
    pub gated_out: usize,
    /// The locator found no tip.
    pub failed: usize,
    /// `[fx, fy]` per camera after the round.
    pub focal: Vec<[f64; 2]>,
    pub rms_reprojection: f64,
    pub lm_iterations: usize,
}

/// The procedure's outcome.
#[derive(Clone, Debug)]
pub struct ProcedureResult {
    pub calibration: Calibration,
    /// The data of the last round.
    pub data: CalibrationData,
    pub rounds: Vec<RoundReport>,
    /// Whether the stability criterion was met.
    pub stable: bool,
}

/// A point of the set the arm visits: the tool pose its controller reports
/// there (nominal kinematics; the apex at the tool origin) and the robot's
/// covariance of the apex position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VisitPoint {
    pub pose: Isometry3<f64>,
    pub covariance: Matrix3<f64>,
}

impl VisitPoint {
    /// The apex's measured world position.
    pub fn position(&self) -> Vector3<f64> {
        self.pose.translation.vector
    }
}

/// What became of one tip measurement.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Measurement {
    /// Located and inside the gate: kept for this round.
    Accepted,
    /// Located, but outside the innovation ellipse.
    GatedOut,
    /// The locator found no tip (no image, no profile lines, too few edgels).
    NotFound,
}

/// Why the six-point bootstrap gave no calibration.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BootstrapError {
    /// The manual points do not determine the cameras yet; the operator
    /// should place one more ([`Procedure::manual_target`] names it).
    #[error("the manual points do not determine the cameras ({0}); place one more")]
    NeedMorePoints(CalibrationError),
    /// No number of manual points will help (a camera saw none of them, or
    /// twelve were not enough).
    #[error("{0}")]
    Failed(CalibrationError),
}

/// What [`Procedure::finish_round`] concluded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum RoundVerdict {
    /// The focal lengths moved by less than the stability threshold.
    Stable,
    /// Another round is needed.
    Unstable,
    /// [`ProcedureConfig::max_rounds`] rounds ran without settling.
    RoundsExhausted,
}

/// Indices of six well-spread points: greedy farthest-point selection.
pub fn spread_points(points: &[nalgebra::Vector3<f64>], k: usize) -> Vec<usize> {
    let mut chosen: Vec<usize> = Vec::new();
    if points.is_empty() {
        return chosen;
    }
    let mean: nalgebra::Vector3<f64> =
        points.iter().sum::<nalgebra::Vector3<f64>>() / points.len() as f64;
    let first = (0..points.len())
        .max_by(|&a, &b| {
            (points[a] - mean)
                .norm()
                .total_cmp(&(points[b] - mean).norm())
        })
        .unwrap_or(0);
    chosen.push(first);
    while chosen.len() < k.min(points.len()) {
        let next = (0..points.len())
            .filter(|i| !chosen.contains(i))
            .max_by(|&a, &b| {
                let da = chosen
                    .iter()
                    .map(|&c| (points[a] - points[c]).norm())
                    .fold(f64::INFINITY, f64::min);
                let db = chosen
                    .iter()
                    .map(|&c| (points[b] - points[c]).norm())
                    .fold(f64::INFINITY, f64::min);
                da.total_cmp(&db)
            });
        match next {
            Some(n) => chosen.push(n),
            None => break,
        }
    }
    chosen
}

fn report(round: usize, cal: &Calibration, counts: [usize; 4]) -> RoundReport {
    RoundReport {
        round,
        attempted: counts[0],
        accepted: counts[1],
        gated_out: counts[2],
        failed: counts[3],
        focal: cal.bundle.cameras.iter().map(|c| [c[0], c[1]]).collect(),
        rms_reprojection: cal.bundle.rms_reprojection,
        lm_iterations: cal.bundle.report.iterations,
    }
}

/// The Figure 4.9 procedure's state between steps.
#[derive(Clone, Debug)]
pub struct Procedure {
    config: ProcedureConfig,
    camera_count: usize,
    points: Vec<VisitPoint>,
    /// How many manual points are wanted now (six, more on failure).
    manual_wanted: usize,
    /// The manual points in the order placed (indices into `points`).
    manual: Vec<usize>,
    /// Clicked tips of the manual points (`point` indexes `manual`).
    clicks: Vec<Observation>,
    calibration: Option<Calibration>,
    data: CalibrationData,
    round: usize,
    round_obs: Vec<Observation>,
    /// attempted, accepted, gated out, not found.
    counts: [usize; 4],
    rounds: Vec<RoundReport>,
    verdict: Option<RoundVerdict>,
    chi2: f64,
}

impl Procedure {
    /// A procedure for `camera_count` cameras over the point set `points`.
    pub fn new(
        config: ProcedureConfig,
        camera_count: usize,
        points: Vec<VisitPoint>,
    ) -> Result<Self, CalibrationError> {
        if camera_count == 0 {
            return Err(CalibrationError::NoObservations { camera: 0 });
        }
        if points.len() < MIN_MANUAL_POINTS {
            return Err(CalibrationError::TooFewPoints {
                camera: 0,
                found: points.len(),
            });
        }
        if let Some(index) = points.iter().position(|p| {
            !(p.position().iter().all(|v| v.is_finite())
                && p.covariance.iter().all(|v| v.is_finite()))
        }) {
            return Err(CalibrationError::NonFinite {
                what: "visit point",
                index,
            });
        }
        let chi2 = chi_square_2dof(config.gate_probability);
        Ok(Procedure {
            config,
            camera_count,
            points,
            manual_wanted: MIN_MANUAL_POINTS,
            manual: Vec::new(),
            clicks: Vec::new(),
            calibration: None,
            data: CalibrationData::default(),
            round: 0,
            round_obs: Vec::new(),
            counts: [0; 4],
            rounds: Vec::new(),
            verdict: None,
            chi2,
        })
    }

    pub fn config(&self) -> &ProcedureConfig {
        &self.config
    }

    pub fn camera_count(&self) -> usize {
        self.camera_count
    }

    pub fn points(&self) -> &[VisitPoint] {
        &self.points
    }

    /// The next point the operator should place the tool at, or `None` when
    /// enough manual points are placed. The targets are the point set's
    /// farthest-point spread, so each larger set extends the smaller one.
    pub fn manual_target(&self) -> Option<usize> {
        if self.manual.len() >= self.manual_wanted {
            return None;
        }
        let world: Vec<Vector3<f64>> = self.points.iter().map(VisitPoint::position).collect();
        spread_points(&world, self.manual_wanted)
            .into_iter()
            .find(|i| !self.manual.contains(i))
    }

    /// Manual points placed so far.
    pub fn manual_points(&self) -> &[usize] {
        &self.manual
    }

    /// The operator placed the tool at `point` and clicked the tip in every
    /// camera (`None` where the camera could not see it).
    pub fn record_click(&mut self, point: usize, pixels: &[Option<[f64; 2]>]) {
        let k = match self.manual.iter().position(|&m| m == point) {
            Some(k) => k,
            None => {
                self.manual.push(point);
                self.manual.len() - 1
            }
        };
        self.clicks.retain(|o| o.point != k);
        for (camera, px) in pixels.iter().enumerate().take(self.camera_count) {
            if let Some(px) = px.filter(|p| p[0].is_finite() && p[1].is_finite()) {
                self.clicks.push(Observation {
                    camera,
                    point: k,
                    pixel: px,
                });
            }
        }
    }

    /// Step 1: calibrate from the manual points. On
    /// [`BootstrapError::NeedMorePoints`] one more manual point is wanted.
    pub fn bootstrap(&mut self) -> Result<&RoundReport, BootstrapError> {
        if let Some(camera) =
            (0..self.camera_count).find(|&j| !self.clicks.iter().any(|o| o.camera == j))
        {
            return Err(BootstrapError::Failed(CalibrationError::NoObservations {
                camera,
            }));
        }
        let data = CalibrationData {
            camera_count: self.camera_count,
            world: self
                .manual
                .iter()
                .map(|&i| self.points[i].position())
                .collect(),
            world_blocks: self
                .manual
                .iter()
                .map(|&i| self.points[i].covariance)
                .collect(),
            observations: self.clicks.clone(),
            image_sigma: self.config.click_sigma.max(self.config.locator.image_sigma),
        };
        match calibrate(&data, self.config.model, &self.config.lm) {
            Ok(cal) => {
                let n = self.manual.len();
                let counts = [n * self.camera_count, data.observations.len(), 0, 0];
                self.rounds = vec![report(0, &cal, counts)];
                self.calibration = Some(cal);
                self.data = data;
                Ok(&self.rounds[0])
            }
            Err(e) if self.manual_wanted < MAX_MANUAL_POINTS.min(self.points.len()) => {
                self.manual_wanted += 1;
                Err(BootstrapError::NeedMorePoints(e))
            }
            Err(e) => Err(BootstrapError::Failed(e)),
        }
    }

    /// The current calibration (after the bootstrap).
    pub fn calibration(&self) -> Option<&Calibration> {
        self.calibration.as_ref()
    }

    /// The round in progress or last finished (0 is the bootstrap).
    pub fn round(&self) -> usize {
        self.round
    }

    pub fn rounds(&self) -> &[RoundReport] {
        &self.rounds
    }

    /// The last round's verdict, `None` before the first round ends.
    pub fn verdict(&self) -> Option<RoundVerdict> {
        self.verdict
    }

    /// Step 2: start a round of measurements (the previous ones are dropped).
    pub fn begin_round(&mut self) {
        self.round += 1;
        self.round_obs.clear();
        self.counts = [0; 4];
    }

    /// The tip of point `point` in camera `camera`'s image: locate it from the
    /// predicted pose and the current calibration, gate it, keep it if it
    /// passes. Without a calibration, an image or a known camera the tip
    /// counts as not found.
    pub fn measure(
        &mut self,
        point: usize,
        camera: usize,
        image: Option<&GrayImage>,
    ) -> Measurement {
        self.counts[0] += 1;
        let outcome = match (&self.calibration, image, self.points.get(point)) {
            (Some(cal), Some(img), Some(p)) if camera < self.camera_count => {
                let pred = TipPrediction {
                    camera: cal.bundle.cameras[camera],
                    camera_covariance: Some(cal.bundle.camera_covariances[camera]),
                    world_from_tool: p.pose,
                    tip_covariance: Some(p.covariance),
                };
                match self.config.locator.locate(img, &pred) {
                    Ok(loc) if loc.gate(self.chi2).accepted => {
                        self.round_obs.push(Observation {
                            camera,
                            point,
                            pixel: [loc.tip.x, loc.tip.y],
                        });
                        Measurement::Accepted
                    }
                    Ok(_) => Measurement::GatedOut,
                    Err(_) => Measurement::NotFound,
                }
            }
            _ => Measurement::NotFound,
        };
        match outcome {
            Measurement::Accepted => self.counts[1] += 1,
            Measurement::GatedOut => self.counts[2] += 1,
            Measurement::NotFound => self.counts[3] += 1,
        }
        outcome
    }

    /// Steps 2(d-f) and 3: re-calibrate from this round's accepted tips and
    /// judge stability. An error when a camera kept no tip or the
    /// calibration fails; the previous calibration then stands.
    pub fn finish_round(&mut self) -> Result<(RoundVerdict, &RoundReport), CalibrationError> {
        let Some(previous) = &self.calibration else {
            return Err(CalibrationError::NoObservations { camera: 0 });
        };
        if let Some(camera) =
            (0..self.camera_count).find(|&j| !self.round_obs.iter().any(|o| o.camera == j))
        {
            return Err(CalibrationError::NoObservations { camera });
        }
        let next = CalibrationData {
            camera_count: self.camera_count,
            world: self.points.iter().map(VisitPoint::position).collect(),
            world_blocks: self.points.iter().map(|p| p.covariance).collect(),
            observations: std::mem::take(&mut self.round_obs),
            image_sigma: self.config.locator.image_sigma,
        };
        let new_cal = calibrate(&next, self.config.model, &self.config.lm)?;
        let change = (0..self.camera_count)
            .flat_map(|j| {
                let (a, b) = (&new_cal.bundle.cameras[j], &previous.bundle.cameras[j]);
                let s = |k: usize| new_cal.bundle.camera_sigma(j, k).max(1e-9);
                [(a[0] - b[0]).abs() / s(0), (a[1] - b[1]).abs() / s(1)]
            })
            .fold(0.0, f64::max);
        self.rounds.push(report(self.round, &new_cal, self.counts));
        self.calibration = Some(new_cal);
        self.data = next;
        // The first round compares with the six-point bootstrap, which says
        // little about stability: at least two rounds are run.
        let verdict = if self.round > 1 && change < self.config.stable_sigmas {
            RoundVerdict::Stable
        } else if self.round >= self.config.max_rounds {
            RoundVerdict::RoundsExhausted
        } else {
            RoundVerdict::Unstable
        };
        self.verdict = Some(verdict);
        let last = self.rounds.len() - 1;
        Ok((verdict, &self.rounds[last]))
    }

    /// The outcome so far: the last calibration, its data and every round.
    pub fn result(&self) -> Option<ProcedureResult> {
        Some(ProcedureResult {
            calibration: self.calibration.clone()?,
            data: self.data.clone(),
            rounds: self.rounds.clone(),
            stable: self.verdict == Some(RoundVerdict::Stable),
        })
    }
}

/// The operator's manual clicks in the simulation: the true tip projected
/// by every true camera, plus noise (`None` where it leaves the image).
pub fn simulated_clicks(
    scene: &SimScene,
    point: usize,
    noise: &Normal<f64>,
    rng: &mut ChaCha8Rng,
) -> Vec<Option<[f64; 2]>> {
    scene
        .cameras
        .iter()
        .map(|cam| {
            let truth = scene.points.get(point)?.truth;
            let u = pinhole::project(&cam.params, &truth)?;
            let u = u + Vector2::new(noise.sample(rng), noise.sample(rng));
            let inside =
                u.x >= 0.0 && u.y >= 0.0 && u.x < cam.width as f64 && u.y < cam.height as f64;
            inside.then_some([u.x, u.y])
        })
        .collect()
}

/// The visit points of a simulated scene (what its controller reports).
pub fn simulated_visit_points(scene: &SimScene) -> Vec<VisitPoint> {
    scene
        .points
        .iter()
        .map(|p| VisitPoint {
            pose: p.measured_pose,
            covariance: p.covariance,
        })
        .collect()
}

/// The click noise of `config` as a distribution.
pub fn click_noise(config: &ProcedureConfig) -> Normal<f64> {
    Normal::new(0.0, config.click_sigma.max(0.0))
        .unwrap_or_else(|_| Normal::new(0.0, 0.0).expect("zero normal"))
}

/// Run Figure 4.9 on a simulated scene in a plain loop; `progress` sees
/// every round.
pub fn run_simulated(
    scene: &SimScene,
    config: &ProcedureConfig,
    mut progress: impl FnMut(&RoundReport),
) -> Result<ProcedureResult, CalibrationError> {
    let mut proc = Procedure::new(
        config.clone(),
        scene.cameras.len(),
        simulated_visit_points(scene),
    )?;
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    let noise = click_noise(config);
    loop {
        while let Some(i) = proc.manual_target() {
            let clicks = simulated_clicks(scene, i, &noise, &mut rng);
            proc.record_click(i, &clicks);
        }
        match proc.bootstrap() {
            Ok(r) => {
                progress(r);
                break;
            }
            Err(BootstrapError::NeedMorePoints(_)) => continue,
            Err(BootstrapError::Failed(e)) => return Err(e),
        }
    }
    let mut renderer = vision::render::Renderer::new(render_config(config.seed));
    loop {
        proc.begin_round();
        let round = proc.round();
        for (i, p) in scene.points.iter().enumerate() {
            for (j, cam) in scene.cameras.iter().enumerate() {
                let frame = (round * 100_000 + i) as u64;
                let img = render_tool(&mut renderer, cam, j, &scene.tool, &p.true_pose, frame);
                proc.measure(i, j, Some(&img));
            }
        }
        let (verdict, r) = proc.finish_round()?;
        progress(r);
        if verdict != RoundVerdict::Unstable {
            break;
        }
    }
    proc.result()
        .ok_or(CalibrationError::NoObservations { camera: 0 })
}
