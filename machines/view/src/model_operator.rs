//! The model operator of thesis chapter 6: an adaptive-gain, minimum-variance
//! controller that performs the peg-in-hole task through the master while
//! looking at the displayed (noisy, display-filtered) poses.
//!
//! **The loop** (section 6.2.2, Figure 6.5(a)). The operator's arm together
//! with master and slave is the critically damped 2.5 Hz plant `D(s)`
//! ([`crate::arm_plant`]); Gaussian motor noise is added to the neural signal
//! that drives it. Each pose coordinate is controlled on its own by
//!
//! ```text
//! u = r + k (r - y) + trim + m,
//! ```
//!
//! with `r` the operator's reference, `y` the displayed peg, `k` the gain and
//! `m` the motor noise. About a fixed `r` the deviation of the peg obeys
//! exactly the thesis's `P = H_m m - H_p n` with `1 + k F D` in the
//! denominators. `trim` is a slow integral of the seen error, on only while
//! aligning and inserting: it removes the steady offset a proportional loop
//! leaves when the operator's idea of where the peg sits in the hand is off.
//! Coordinates: the tip position (m) and the rotation vector of the peg
//! relative to its starting orientation (rad).
//!
//! **The gain** is adapted once, at the start of the task, and then held
//! (the thesis's assumption): during the reaction time the operator holds
//! still and watches the displayed peg jitter, takes the sensor noise from it
//! (the jitter's variance is the noise's, times `B / f_c`, for the display
//! bandwidth `B` the operator has learnt), and picks the `k` that minimises
//! the output variance of the analytic loop ([`crate::operator_models::Loop`])
//! between [`OperatorConfig::gain_min`] and an upper bound: the least of
//! [`OperatorConfig::gain_max`] and the gain at which the loop would
//! oscillate once the display's sampling delay is counted
//! ([`delay_limited_gain`]), divided by [`OperatorConfig::gain_margin`]. The
//! thesis's continuous loop has no delay and would allow gains the sampled
//! display cannot carry. Noisier displays give lower gains.
//!
//! **The task** (section 6.3), in phases:
//!
//! - [`Phase::Ballistic`]: after the reaction time the reference travels at
//!   a bounded speed from where the peg is seen to a hover point above the
//!   seen hole, oriented like the hole; when the reference is there and the
//!   peg is seen near it, alignment starts;
//! - [`Phase::Align`]: the reference holds the hover point; the operator
//!   judges the peg against the hole from the display frames seen while
//!   aligning (the last [`OperatorConfig::evidence_s`] of them), and starts
//!   inserting once the mean lateral offset and misorientation are within
//!   tolerance by [`OperatorConfig::confidence`] standard errors of the mean:
//!   a jittering display takes longer to be sure of (a filtered one looks
//!   surer than it is, its frames being correlated);
//! - [`Phase::Insert`]: the reference descends along the hole's axis to the
//!   bottom and a little beyond (a push); if the peg is seen stuck on the
//!   plate for a while, the operator lifts back to the hover point and aligns
//!   again; once the peg is seen at depth the task is done;
//! - [`Phase::Done`]: the hand holds still and the deadman is released.
//!
//! With [`OperatorConfig::repeat_after_s`] (the soak's repeating task) the
//! operator rests that long, then presses the deadman again and goes on:
//!
//! - [`Phase::Extract`]: the reference rises along the hole's axis to the
//!   hover point at the insertion speed, pulling the peg out;
//! - [`Phase::Return`]: the reference carries the peg back to where it was
//!   seen at the start, then the task begins again at [`Phase::Ballistic`]
//!   (with the gain already learnt).
//!
//! The operator knows nothing of the true poses: only the displayed ones, its
//! own hand (proprioception) and the hole's depth.

use crate::arm_plant::CriticallyDamped;
use crate::display_filter::tau_for_bandwidth;
use crate::operator_models::{Loop, sampled_noise_psd};
use nalgebra::{Isometry3, SVector, Translation3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use std::collections::VecDeque;

/// One pose as the controller's six coordinates: tip position, rotation vector.
type Coords = SVector<f64, 6>;

/// The model operator's parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct OperatorConfig {
    /// Natural frequency of the critically damped arm-master-slave plant, Hz.
    pub plant_bandwidth_hz: f64,
    /// Two-sided spectral level of the motor noise on each position
    /// coordinate, m^2/Hz (as [`crate::operator_models::Loop::motor_psd`]).
    pub motor_noise: f64,
    /// Steps per second ([`ModelOperator::step`] is one `1/sample_hz`).
    pub sample_hz: f64,
    /// Rate at which the display shows new poses, Hz (noise is white up to
    /// half of it).
    pub display_rate_hz: f64,
    /// The display filter bandwidth the operator has learnt, Hz.
    pub display_bandwidth_hz: f64,
    /// The pose noise the operator assumes, m; `None`: estimated from the
    /// displayed jitter during the reaction time.
    pub display_noise_m: Option<f64>,
    /// Length that converts rotation to position for noise: the rotational
    /// motor noise is the positional one divided by this squared, m.
    pub rotation_length_m: f64,
    /// Least gain the operator uses (below it the peg barely moves).
    pub gain_min: f64,
    /// Greatest gain the operator uses.
    pub gain_max: f64,
    /// This subject's gain relative to the minimum-variance one.
    pub gain_scale: f64,
    /// Rate of the integral trim while aligning and inserting, 1/s.
    pub trim_rate: f64,
    /// Time holding still at the start, watching the display, s.
    pub reaction_s: f64,
    /// Speed of the ballistic reference, m/s.
    pub approach_speed_m_s: f64,
    /// Turning rate of the ballistic reference, rad/s.
    pub approach_turn_rad_s: f64,
    /// Height of the hover point above the hole's mouth, m.
    pub hover_m: f64,
    /// Distance of the seen peg from the hover point that ends the
    /// ballistic phase, m.
    pub near_m: f64,
    /// Averaged seen lateral offset from the hole's axis that counts as
    /// aligned, m.
    pub align_tol_m: f64,
    /// Averaged seen misorientation that counts as aligned, rad.
    pub align_tol_rad: f64,
    /// The delay between moving and seeing the move that the operator has
    /// learnt (display sampling and filter start, slave), s.
    pub display_delay_s: f64,
    /// The operator keeps its gain this factor below the gain at which the
    /// loop, delay included, would oscillate.
    pub gain_margin: f64,
    /// The shortest time the seen poses are watched before a judgement, s.
    pub judge_s: f64,
    /// The longest stretch of display frames a judgement weighs, s.
    pub evidence_s: f64,
    /// Standard errors of the seen mean that must fit within a tolerance.
    pub confidence: f64,
    /// Descent speed of the reference while inserting, m/s.
    pub insert_speed_m_s: f64,
    /// Hole depth the operator knows, m.
    pub depth_m: f64,
    /// How far past the bottom the reference pushes, m.
    pub push_m: f64,
    /// The peg seen within this of the bottom counts as inserted, m.
    pub depth_tol_m: f64,
    /// Time the peg may be seen stuck on the plate before re-aligning, s.
    pub stuck_s: f64,
    /// Where the peg's frame must be, relative to the displayed hole's, with
    /// its tip at the mouth ready to go in: the operator's frames are the
    /// hole's with this applied (identity: the frames of
    /// [`crate::peg_in_hole`], tip at the origin, `z` out of the hole).
    pub mating: Isometry3<f64>,
    /// After a task, rest this long with the deadman released, then pull
    /// the peg out, carry it back and do the task again, s; `None`: once.
    pub repeat_after_s: Option<f64>,
}

impl Default for OperatorConfig {
    fn default() -> Self {
        OperatorConfig {
            plant_bandwidth_hz: 2.5,
            motor_noise: crate::operator_models::MOTOR_PSD * 0.5,
            sample_hz: 100.0,
            display_rate_hz: 25.0,
            display_bandwidth_hz: crate::display_filter::DEFAULT_BANDWIDTH_HZ,
            display_noise_m: None,
            rotation_length_m: 0.1,
            gain_min: 0.3,
            gain_max: 8.0,
            gain_scale: 1.0,
            trim_rate: 1.0,
            reaction_s: 0.4,
            approach_speed_m_s: 0.1,
            approach_turn_rad_s: 0.5,
            hover_m: 0.015,
            near_m: 0.01,
            align_tol_m: 1e-3,
            align_tol_rad: 2f64.to_radians(),
            display_delay_s: 0.06,
            gain_margin: 2.0,
            judge_s: 0.3,
            evidence_s: 4.0,
            confidence: 2.0,
            insert_speed_m_s: 0.03,
            depth_m: 0.03,
            push_m: 0.005,
            depth_tol_m: 4e-3,
            stuck_s: 0.6,
            mating: Isometry3::identity(),
            repeat_after_s: None,
        }
    }
}

/// The phase of the task the operator is in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub enum Phase {
    Ballistic,
    Align,
    Insert,
    Done,
    /// Pulling the peg out, after a rest (a repeating task only).
    Extract,
    /// Carrying the peg back to where it started (a repeating task only).
    Return,
}

/// What the operator does with the master in one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OperatorCommand {
    /// The hand (master-side) pose, in the world/slave frame, absolute.
    pub hand: Isometry3<f64>,
    pub phase: Phase,
    /// Whether the operator holds the deadman (engaged until done).
    pub deadman: bool,
}

/// The minimum-variance gain for a display of noise `noise_m` (m) under
/// `config`: the operator's adaptation, clamped to the configured range and
/// scaled by the subject's `gain_scale`. Non-finite noise counts as none.
pub fn minimum_variance_gain(config: &OperatorConfig, noise_m: f64) -> f64 {
    let noise = if noise_m.is_finite() {
        noise_m.abs()
    } else {
        0.0
    };
    let rate = if config.display_rate_hz.is_finite() && config.display_rate_hz > 0.0 {
        config.display_rate_hz
    } else {
        25.0
    };
    let tau = tau_for_bandwidth(config.display_bandwidth_hz, rate / 2.0).unwrap_or(0.0);
    let lo = config.gain_min.max(1e-3);
    let hi = config.gain_max.max(lo);
    let lp = Loop {
        plant_hz: config.plant_bandwidth_hz,
        tau,
        motor_psd: config.motor_noise.abs(),
        sensor_psd: sampled_noise_psd(noise, rate),
    };
    let hi = hi
        .min(
            delay_limited_gain(config.plant_bandwidth_hz, tau, config.display_delay_s)
                / config.gain_margin.max(1.0),
        )
        .max(lo);
    let k = lp.minimum_variance_above(lo).0;
    let k = if k.is_finite() { k.clamp(lo, hi) } else { lo };
    let scale = if config.gain_scale.is_finite() && config.gain_scale > 0.0 {
        config.gain_scale
    } else {
        1.0
    };
    k * scale
}

/// The gain at which the loop `k F(s) D(s) exp(-s delay)` oscillates: the
/// inverse of its magnitude where its phase reaches -180 degrees (infinite
/// when it never does: no filter, no delay).
pub fn delay_limited_gain(plant_hz: f64, tau: f64, delay: f64) -> f64 {
    let w0 = 2.0 * std::f64::consts::PI * plant_hz;
    let (tau, delay) = (tau.max(0.0), delay.max(0.0));
    if !(w0.is_finite() && w0 > 0.0 && tau.is_finite() && delay.is_finite())
        || (tau == 0.0 && delay == 0.0)
    {
        return f64::INFINITY;
    }
    let phase = |w: f64| 2.0 * (w / w0).atan() + (w * tau).atan() + w * delay;
    let (mut lo, mut hi) = (0.0, w0);
    while phase(hi) < std::f64::consts::PI {
        hi *= 2.0;
        if hi > 1e9 {
            return f64::INFINITY;
        }
    }
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if phase(mid) < std::f64::consts::PI {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let w = 0.5 * (lo + hi);
    (1.0 + (w / w0).powi(2)) * (1.0 + (w * tau).powi(2)).sqrt()
}

/// `to` approached from `from` by at most `step_t` (positions) and `step_r`
/// (rotations), coordinate group by group.
fn approach(from: &Coords, to: &Coords, step_t: f64, step_r: f64) -> Coords {
    let limit = |d: Vector3<f64>, max: f64| {
        let n = d.norm();
        if n > max { d * (max / n) } else { d }
    };
    let dt = limit(to.fixed_rows::<3>(0) - from.fixed_rows::<3>(0), step_t);
    let dr = limit(to.fixed_rows::<3>(3) - from.fixed_rows::<3>(3), step_r);
    let mut out = *from;
    for i in 0..3 {
        out[i] += dt[i];
        out[i + 3] += dr[i];
    }
    out
}

/// Both halves of `c` (position, rotation vector) rotated by `r`.
fn rotate(r: &UnitQuaternion<f64>, c: &Coords) -> Coords {
    let t = r * c.fixed_rows::<3>(0).into_owned();
    let w = r * c.fixed_rows::<3>(3).into_owned();
    Coords::new(t.x, t.y, t.z, w.x, w.y, w.z)
}

fn finite(p: &Isometry3<f64>) -> bool {
    p.translation.vector.iter().all(|x| x.is_finite())
        && p.rotation.coords.iter().all(|x| x.is_finite())
}

/// The peg relative to the hole as six numbers: tip in the hole frame, then
/// the rotation vector of the peg relative to the hole.
fn relative(hole: &Isometry3<f64>, peg: &Isometry3<f64>) -> Coords {
    let rel = hole.inverse() * peg;
    let t = rel.translation.vector;
    let r = rel.rotation.scaled_axis();
    Coords::new(t.x, t.y, t.z, r.x, r.y, r.z)
}

/// The model operator (see the module documentation).
#[derive(Clone, Debug)]
pub struct ModelOperator {
    config: OperatorConfig,
    rng: ChaCha8Rng,
    dt: f64,
    start_hand: Isometry3<f64>,
    /// Set at the first step: the peg in the hand, the starting orientation.
    grasp: Option<(Isometry3<f64>, UnitQuaternion<f64>)>,
    arm: CriticallyDamped<6>,
    phase: Phase,
    time: f64,
    phase_since: f64,
    gain: Option<f64>,
    noise_estimate: Option<f64>,
    reference: Coords,
    trim: Coords,
    /// The distinct displayed peg positions seen during the reaction time.
    frames: Vec<Vector3<f64>>,
    /// The distinct display frames of the peg relative to the hole seen in
    /// this phase (time, pose), for judging.
    window: VecDeque<(f64, Coords)>,
    stuck_since: Option<f64>,
    last_seen: Option<(Isometry3<f64>, Isometry3<f64>)>,
    /// Where the peg was seen at the first step (the repeating task's start).
    start: Coords,
    /// Tasks judged done so far.
    tasks_done: u32,
    /// The seen depth the peg is pulled out from (along the hole's axis, m).
    extract_from: f64,
}

impl ModelOperator {
    pub fn new(config: OperatorConfig, seed: u64, start_hand: Isometry3<f64>) -> Self {
        let hz = if config.sample_hz.is_finite() && config.sample_hz > 0.0 {
            config.sample_hz
        } else {
            100.0
        };
        let dt = 1.0 / hz;
        let arm = CriticallyDamped::new(config.plant_bandwidth_hz, dt, Coords::zeros());
        ModelOperator {
            config,
            rng: ChaCha8Rng::seed_from_u64(seed),
            dt,
            start_hand,
            grasp: None,
            arm,
            phase: Phase::Ballistic,
            time: 0.0,
            phase_since: 0.0,
            gain: None,
            noise_estimate: None,
            reference: Coords::zeros(),
            trim: Coords::zeros(),
            frames: Vec::new(),
            window: VecDeque::new(),
            stuck_since: None,
            last_seen: None,
            start: Coords::zeros(),
            tasks_done: 0,
            extract_from: 0.0,
        }
    }

    /// Tasks judged done so far (more than one only when repeating).
    pub fn tasks_done(&self) -> u32 {
        self.tasks_done
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The adapted gain, once the reaction time is over.
    pub fn gain(&self) -> Option<f64> {
        self.gain
    }

    /// The pose noise the operator took from the display (or was given), m.
    pub fn noise_estimate(&self) -> Option<f64> {
        self.noise_estimate
    }

    /// Seconds since the first step.
    pub fn time(&self) -> f64 {
        self.time
    }

    fn set_phase(&mut self, phase: Phase) {
        self.phase = phase;
        self.phase_since = self.time;
        self.window.clear();
        self.stuck_since = None;
    }

    /// A world pose as coordinates about the starting orientation `r0`.
    fn coords(pose: &Isometry3<f64>, r0: &UnitQuaternion<f64>) -> Coords {
        let t = pose.translation.vector;
        let r = (pose.rotation * r0.inverse()).scaled_axis();
        Coords::new(t.x, t.y, t.z, r.x, r.y, r.z)
    }

    fn pose(c: &Coords, r0: &UnitQuaternion<f64>) -> Isometry3<f64> {
        let r = UnitQuaternion::from_scaled_axis(c.fixed_rows::<3>(3).into_owned()) * r0;
        Isometry3::from_parts(Translation3::new(c[0], c[1], c[2]), r)
    }

    /// The reference for the hole seen at `hole`: over the mouth at `height`
    /// along its axis, oriented like it.
    fn goal(hole: &Isometry3<f64>, height: f64, r0: &UnitQuaternion<f64>) -> Coords {
        Self::coords(&(hole * Translation3::new(0.0, 0.0, height)), r0)
    }

    /// The mean of the frames seen in this phase over the last `span`
    /// seconds and its standard error, once the phase has lasted `judge_s`
    /// (with fewer than three frames in the span, the last one, exact).
    fn judged(&self, span: f64) -> Option<(Coords, Coords)> {
        let recent: Vec<&Coords> = self
            .window
            .iter()
            .filter(|(t, _)| self.time - t <= span)
            .map(|(_, c)| c)
            .collect();
        let n = recent.len();
        if self.time - self.phase_since < self.config.judge_s {
            return None;
        }
        if n < 3 {
            // A display that has hardly changed: the last frame, no doubt.
            return self.window.back().map(|(_, c)| (*c, Coords::zeros()));
        }
        let mean = recent.iter().copied().sum::<Coords>() / n as f64;
        let var = recent
            .iter()
            .map(|c| (*c - mean).component_mul(&(*c - mean)))
            .sum::<Coords>()
            / (n - 1) as f64;
        Some((mean, var.map(|v| (v / n as f64).sqrt())))
    }

    fn adapt_gain(&mut self) {
        let c = &self.config;
        let noise = c.display_noise_m.unwrap_or_else(|| {
            let n = self.frames.len();
            if n < 2 {
                return 0.0;
            }
            let mean = self.frames.iter().sum::<Vector3<f64>>() / n as f64;
            let var = self
                .frames
                .iter()
                .map(|f| (f - mean).norm_squared())
                .sum::<f64>()
                / (3 * (n - 1)) as f64;
            // Display jitter has the noise's variance times B / f_c.
            let fc = c.display_rate_hz / 2.0;
            let ratio = (c.display_bandwidth_hz / fc).clamp(1e-6, 1.0);
            (var / ratio).sqrt()
        });
        self.noise_estimate = Some(noise);
        self.gain = Some(minimum_variance_gain(c, noise));
    }

    fn motor_noise(&mut self) -> Coords {
        let c = &self.config;
        let sd = (c.motor_noise.abs() * self.config.sample_hz).sqrt();
        let sd_r = sd / c.rotation_length_m.abs().max(1e-6);
        let mut m = Coords::zeros();
        for i in 0..6 {
            let z: f64 = StandardNormal.sample(&mut self.rng);
            m[i] = z * if i < 3 { sd } else { sd_r };
        }
        if m.iter().all(|x| x.is_finite()) {
            m
        } else {
            Coords::zeros()
        }
    }

    /// One step of `1/sample_hz` seconds: sees the displayed peg and hole
    /// poses (world frame), returns the hand command. Non-finite poses are
    /// ignored (the last finite ones are used).
    pub fn step(
        &mut self,
        seen_peg: &Isometry3<f64>,
        seen_hole: &Isometry3<f64>,
    ) -> OperatorCommand {
        if finite(seen_peg) && finite(seen_hole) {
            self.last_seen = Some((*seen_peg, *seen_hole));
        }
        let Some((peg, seen_hole)) = self.last_seen else {
            // Nothing sensible seen yet: hold the hand where it is.
            return OperatorCommand {
                hand: self.start_hand,
                phase: self.phase,
                deadman: true,
            };
        };
        let hole = seen_hole * self.config.mating;
        let (grasp, r0) = *self
            .grasp
            .get_or_insert_with(|| (self.start_hand.inverse() * peg, peg.rotation));
        if self.time == 0.0 {
            let start = Self::coords(&peg, &r0);
            self.arm = CriticallyDamped::new(self.config.plant_bandwidth_hz, self.dt, start);
            self.reference = start;
            self.start = start;
        }
        self.time += self.dt;
        let y = Self::coords(&peg, &r0);
        let rel = relative(&hole, &peg);
        if self.window.back().is_none_or(|(_, last)| *last != rel) {
            self.window.push_back((self.time, rel));
        }
        while self
            .window
            .front()
            .is_some_and(|(t, _)| self.time - t > self.config.evidence_s)
        {
            self.window.pop_front();
        }
        let cfg = self.config.clone();
        let step_t = cfg.approach_speed_m_s * self.dt;
        let step_r = cfg.approach_turn_rad_s * self.dt;
        let hover = Self::goal(&hole, cfg.hover_m, &r0);
        let mut trimming = false;
        let mut trim_mask = Coords::repeat(1.0);
        match self.phase {
            Phase::Ballistic => {
                if self.gain.is_none() {
                    let t = peg.translation.vector;
                    if self.frames.last() != Some(&t) {
                        self.frames.push(t);
                    }
                    if self.time >= cfg.reaction_s {
                        self.adapt_gain();
                        // The movement is planned from where the peg is seen.
                        self.reference = self.arm.position().to_owned();
                    }
                } else {
                    self.reference = approach(&self.reference, &hover, step_t, step_r);
                    let arrived = (self.reference - hover).fixed_rows::<3>(0).norm() < 1e-9;
                    let near = (y - hover).fixed_rows::<3>(0).norm() < cfg.near_m;
                    if arrived && near {
                        self.set_phase(Phase::Align);
                    }
                }
            }
            Phase::Align => {
                self.reference = approach(&self.reference, &hover, step_t, step_r);
                trimming = true;
                if let Some((m, se)) = self.judged(cfg.evidence_s) {
                    // Aligned when the seen mean is within tolerance by a
                    // margin of `confidence` standard errors.
                    let z = cfg.confidence.max(0.0);
                    let lateral = m.fixed_rows::<2>(0).norm() + z * se.fixed_rows::<2>(0).norm();
                    let angle = m.fixed_rows::<3>(3).norm() + z * se.fixed_rows::<3>(3).norm();
                    if lateral < cfg.align_tol_m && angle < cfg.align_tol_rad {
                        self.set_phase(Phase::Insert);
                    }
                }
            }
            Phase::Insert => {
                trimming = true;
                // No trim along the hole's axis: the push is meant.
                trim_mask = Coords::new(1.0, 1.0, 0.0, 1.0, 1.0, 1.0);
                let descended = cfg.insert_speed_m_s * (self.time - self.phase_since);
                let height = (cfg.hover_m - descended).max(-(cfg.depth_m + cfg.push_m));
                let goal = Self::goal(&hole, height, &r0);
                self.reference = approach(&self.reference, &goal, f64::INFINITY, step_r);
                if let Some((m, se)) = self.judged(cfg.judge_s) {
                    if m[2] + cfg.confidence.max(0.0) * se[2] <= -(cfg.depth_m - cfg.depth_tol_m) {
                        self.tasks_done += 1;
                        self.set_phase(Phase::Done);
                    } else if height < -cfg.push_m && m[2] > -cfg.push_m / 2.0 {
                        let since = *self.stuck_since.get_or_insert(self.time);
                        if self.time - since >= cfg.stuck_s {
                            self.set_phase(Phase::Align);
                        }
                    } else {
                        self.stuck_since = None;
                    }
                }
            }
            Phase::Done => {
                if cfg
                    .repeat_after_s
                    .is_some_and(|rest| self.time - self.phase_since >= rest)
                {
                    self.extract_from = rel[2];
                    self.set_phase(Phase::Extract);
                }
            }
            Phase::Extract => {
                // Out the way it went in: up the hole's axis from the depth
                // the peg is seen at. No trim: the hole holds the peg, and
                // an error across the axis would only wind the trim up.
                let risen = cfg.insert_speed_m_s * (self.time - self.phase_since);
                let height = (self.extract_from + risen).min(cfg.hover_m);
                let goal = Self::goal(&hole, height, &r0);
                self.reference = approach(&self.reference, &goal, f64::INFINITY, step_r);
                let near = (y - hover).fixed_rows::<3>(0).norm() < cfg.near_m;
                if height >= cfg.hover_m && near {
                    self.set_phase(Phase::Return);
                }
            }
            Phase::Return => {
                let start = self.start;
                self.reference = approach(&self.reference, &start, step_t, step_r);
                let arrived = (self.reference - start).fixed_rows::<3>(0).norm() < 1e-9;
                let near = (y - start).fixed_rows::<3>(0).norm() < cfg.near_m;
                if arrived && near {
                    self.set_phase(Phase::Ballistic);
                }
            }
        }
        let x = if self.phase == Phase::Done || self.gain.is_none() {
            // Holding still: the arm settles where it is commanded.
            let hold = self.arm.position().to_owned();
            self.arm.step(&hold)
        } else {
            let k = self.gain.unwrap_or(cfg.gain_min);
            let error = self.reference - y;
            if trimming {
                // The trim works in the hole's frame so that the push along
                // its axis can be left out; then back to world coordinates.
                let e_hole = rotate(&hole.rotation.inverse(), &error).component_mul(&trim_mask);
                let e_world = rotate(&hole.rotation, &e_hole);
                self.trim += e_world * (cfg.trim_rate * self.dt);
            }
            let u = self.reference + error * k + self.trim + self.motor_noise();
            let u = if u.iter().all(|v| v.is_finite()) {
                u
            } else {
                self.arm.position().to_owned()
            };
            self.arm.step(&u)
        };
        let hand = Self::pose(&x, &r0) * grasp.inverse();
        let hand = if finite(&hand) { hand } else { self.start_hand };
        OperatorCommand {
            hand,
            phase: self.phase,
            deadman: self.phase != Phase::Done,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::peg_in_hole::{HoleGeometry, PegInHole};
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    fn config_at(bandwidth: f64) -> OperatorConfig {
        OperatorConfig {
            display_bandwidth_hz: bandwidth,
            ..OperatorConfig::default()
        }
    }

    #[test]
    fn the_minimum_variance_gain_falls_as_the_display_noise_rises() {
        for b in [0.25, 2.5, 25.0] {
            let c = config_at(b);
            let gains: Vec<f64> = [0.0, 0.2e-3, 0.5e-3, 1e-3, 2e-3, 5e-3]
                .iter()
                .map(|&n| minimum_variance_gain(&c, n))
                .collect();
            for w in gains.windows(2) {
                assert!(w[1] <= w[0] + 1e-9, "B {b}: {gains:?}");
            }
            assert!(gains[0] > gains[5], "B {b}: {gains:?}");
            for g in &gains {
                assert!(*g >= c.gain_min && *g <= c.gain_max);
            }
        }
        // Where the bounds do not bind, the gain is the analytic loop's minimum.
        let c = OperatorConfig {
            gain_min: 0.01,
            gain_margin: 1.0,
            gain_max: 1e3,
            display_delay_s: 0.0,
            ..config_at(2.5)
        };
        let k = minimum_variance_gain(&c, 1e-3);
        let tau = tau_for_bandwidth(2.5, 12.5).unwrap();
        let lp = Loop {
            plant_hz: 2.5,
            tau,
            motor_psd: c.motor_noise,
            sensor_psd: sampled_noise_psd(1e-3, 25.0),
        };
        assert!(k > 0.02 && k < lp.marginal_gain());
        assert!(lp.variance(0.9 * k) >= lp.variance(k) && lp.variance(1.1 * k) >= lp.variance(k));
        // A subject's scale multiplies it; nonsense noise counts as none.
        let scaled = OperatorConfig {
            gain_scale: 1.5,
            ..c.clone()
        };
        assert_relative_eq!(
            minimum_variance_gain(&scaled, 1e-3),
            1.5 * k,
            max_relative = 1e-9
        );
        assert_eq!(
            minimum_variance_gain(&c, f64::NAN),
            minimum_variance_gain(&c, 0.0)
        );
    }

    #[test]
    fn the_delay_limited_gain_is_where_the_loop_crosses_minus_one() {
        let (f0, tau, delay) = (2.5, 0.1, 0.06);
        let k = delay_limited_gain(f0, tau, delay);
        let w0 = 2.0 * PI * f0;
        // Find the -180 degree frequency independently by scanning.
        let loop_at = |w: f64| {
            let s = nalgebra::Complex::new(0.0, w);
            let d = w0 * w0 / ((s + w0) * (s + w0));
            let f = 1.0 / (s * tau + 1.0);
            k * d * f * (-s * delay).exp()
        };
        // The first frequency at which the phase passes -180 degrees: the
        // imaginary part turns from negative to positive there.
        let w180 = (1..200_000)
            .map(|i| i as f64 * 1e-3)
            .find(|&w| loop_at(w).im >= 0.0)
            .unwrap();
        let l = loop_at(w180);
        assert_relative_eq!(l.re, -1.0, epsilon = 1e-2);
        // No delay and no filter: the loop never oscillates.
        assert!(delay_limited_gain(f0, 0.0, 0.0).is_infinite());
        // More delay, less gain; without delay the cubic's Routh-Hurwitz limit.
        assert!(delay_limited_gain(f0, tau, 0.2) < k);
        let lp = Loop {
            plant_hz: f0,
            tau,
            motor_psd: 1.0,
            sensor_psd: 1.0,
        };
        assert_relative_eq!(
            delay_limited_gain(f0, tau, 0.0),
            lp.marginal_gain(),
            max_relative = 1e-6
        );
    }

    /// A perfect display and a slave that is the hand: the operator goes
    /// through every phase in order and seats the peg.
    /// `mating`: the displayed hole is the task's hole with this undone, and
    /// the operator is told so.
    fn perfect_run(seed: u64, mating: Isometry3<f64>) -> (Vec<Phase>, bool, f64) {
        let hole = Isometry3::from_parts(
            Translation3::new(0.4, 0.1, 0.0),
            UnitQuaternion::from_euler_angles(0.0, 0.0, 0.5),
        );
        let grasp = Isometry3::translation(0.0, 0.0, -0.1);
        let start_peg = Isometry3::from_parts(
            Translation3::new(0.3, -0.1, 0.2),
            UnitQuaternion::from_euler_angles(0.1, -0.1, 0.2),
        );
        let mut task = PegInHole::new(hole, HoleGeometry::default());
        let config = OperatorConfig {
            mating,
            ..OperatorConfig::default()
        };
        let mut op = ModelOperator::new(config, seed, start_peg * grasp.inverse());
        let shown_hole = hole * mating.inverse();
        let mut peg = start_peg;
        let mut phases = vec![Phase::Ballistic];
        for _ in 0..3000 {
            let cmd = op.step(&peg, &shown_hole);
            assert!(finite(&cmd.hand));
            if phases.last() != Some(&cmd.phase) {
                phases.push(cmd.phase);
            }
            if cmd.phase == Phase::Done {
                assert!(!cmd.deadman);
                break;
            }
            assert!(cmd.deadman);
            peg = task.constrain(&(cmd.hand * grasp));
        }
        (phases, task.seated(&peg), op.time())
    }

    #[test]
    fn a_repeating_operator_pulls_the_peg_out_carries_it_back_and_inserts_it_again() {
        let hole = Isometry3::translation(0.4, 0.1, 0.0);
        let grasp = Isometry3::translation(0.0, 0.0, -0.1);
        let start_peg = Isometry3::translation(0.3, -0.1, 0.2);
        let mut task = PegInHole::new(hole, HoleGeometry::default());
        let config = OperatorConfig {
            repeat_after_s: Some(0.5),
            ..OperatorConfig::default()
        };
        let mut op = ModelOperator::new(config, 3, start_peg * grasp.inverse());
        let mut peg = start_peg;
        let mut phases = vec![Phase::Ballistic];
        let mut deepest_after_extract = f64::INFINITY;
        while op.tasks_done() < 2 && op.time() < 60.0 {
            let cmd = op.step(&peg, &hole);
            if phases.last() != Some(&cmd.phase) {
                phases.push(cmd.phase);
            }
            // The deadman is released only while resting.
            assert_eq!(cmd.deadman, cmd.phase != Phase::Done, "{:?}", cmd.phase);
            if cmd.deadman {
                peg = task.constrain(&(cmd.hand * grasp));
            }
            if cmd.phase == Phase::Return {
                deepest_after_extract = deepest_after_extract.min(peg.translation.z);
            }
        }
        use Phase::*;
        assert_eq!(
            phases[..9],
            [
                Ballistic, Align, Insert, Done, Extract, Return, Ballistic, Align, Insert
            ],
            "{phases:?}"
        );
        assert_eq!(op.tasks_done(), 2, "{phases:?}");
        assert!(task.seated(&peg));
        // Carried back out of the hole: above the mouth all the way.
        assert!(deepest_after_extract > 0.0, "{deepest_after_extract}");
    }

    #[test]
    fn with_a_perfect_display_the_peg_is_inserted_phase_by_phase() {
        let (phases, seated, time) = perfect_run(3, Isometry3::identity());
        assert_eq!(
            phases,
            [Phase::Ballistic, Phase::Align, Phase::Insert, Phase::Done]
        );
        assert!(seated);
        // 300 mm or so at 0.1 m/s, then alignment and insertion.
        assert!(time > 2.0 && time < 15.0, "{time}");
        // A hole displayed in other axes (z into the plate, origin 5 mm
        // below the mouth) with the mating transform saying so.
        let mating = Isometry3::from_parts(
            Translation3::new(0.0, 0.0, -0.005),
            UnitQuaternion::from_euler_angles(PI, 0.0, 0.0),
        );
        let (phases, seated, _) = perfect_run(3, mating);
        assert_eq!(
            phases,
            [Phase::Ballistic, Phase::Align, Phase::Insert, Phase::Done]
        );
        assert!(seated);
    }

    #[test]
    fn without_motor_noise_a_still_display_is_judged_too() {
        let hole = Isometry3::translation(0.3, 0.0, 0.0);
        let config = OperatorConfig {
            motor_noise: 0.0,
            ..OperatorConfig::default()
        };
        let mut task = PegInHole::new(hole, HoleGeometry::default());
        let start = Isometry3::translation(0.3, 0.05, 0.1);
        let mut op = ModelOperator::new(config, 1, start);
        let mut peg = start;
        for _ in 0..3000 {
            let cmd = op.step(&peg, &hole);
            if cmd.phase == Phase::Done {
                break;
            }
            // The display draws the peg on a 0.1 mm grid, so once the arm
            // settles the frames repeat exactly.
            let p = task.constrain(&cmd.hand).translation.vector;
            let q = p.map(|x| (x * 1e4).round() / 1e4);
            peg = Isometry3::translation(q.x, q.y, q.z);
        }
        assert_eq!(op.phase(), Phase::Done);
    }

    #[test]
    fn an_operator_is_deterministic_for_its_seed() {
        let run = |seed: u64| {
            let mut op = ModelOperator::new(OperatorConfig::default(), seed, Isometry3::identity());
            let hole = Isometry3::translation(0.2, 0.0, -0.1);
            (0..200)
                .map(|i| {
                    let peg = Isometry3::translation(1e-3 * (i as f64).sin(), 0.0, 0.0);
                    op.step(&peg, &hole).hand
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(run(5), run(5));
        assert_ne!(run(5), run(6));
    }

    #[test]
    fn the_noise_is_taken_from_the_displayed_jitter() {
        let estimate = |sigma: f64| {
            let mut rng = ChaCha8Rng::seed_from_u64(9);
            let mut op = ModelOperator::new(config_at(25.0), 1, Isometry3::identity());
            let hole = Isometry3::translation(0.3, 0.0, 0.0);
            let mut peg = Isometry3::identity();
            for i in 0..60 {
                if i % 4 == 0 {
                    let z: [f64; 3] = std::array::from_fn(|_| StandardNormal.sample(&mut rng));
                    peg = Isometry3::translation(sigma * z[0], sigma * z[1], sigma * z[2]);
                }
                op.step(&peg, &hole);
            }
            (op.noise_estimate().unwrap(), op.gain().unwrap())
        };
        let (quiet, k_quiet) = estimate(0.5e-3);
        let (loud, k_loud) = estimate(5e-3);
        assert!(quiet > 0.2e-3 && quiet < 1e-3, "{quiet}");
        assert!(loud > 2e-3 && loud < 10e-3, "{loud}");
        assert!(k_loud < k_quiet);
    }

    #[test]
    fn extreme_or_broken_displays_give_finite_commands() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let start = Isometry3::translation(0.1, 0.2, 0.3);
        let mut op = ModelOperator::new(OperatorConfig::default(), 4, start);
        let hole = Isometry3::identity();
        // Nothing finite seen yet: the hand stays put.
        let nan = Isometry3::translation(f64::NAN, 0.0, 0.0);
        assert_eq!(op.step(&nan, &hole).hand, start);
        for i in 0..2000 {
            let z: [f64; 6] = std::array::from_fn(|_| StandardNormal.sample(&mut rng));
            let peg = if i % 7 == 0 {
                Isometry3::translation(f64::INFINITY, 0.0, 0.0)
            } else {
                Isometry3::from_parts(
                    Translation3::new(10.0 * z[0], 10.0 * z[1], 10.0 * z[2]),
                    UnitQuaternion::from_euler_angles(z[3], z[4], z[5]),
                )
            };
            let cmd = op.step(&peg, &hole);
            assert!(finite(&cmd.hand), "step {i}");
        }
        let mut odd = OperatorConfig {
            sample_hz: f64::NAN,
            motor_noise: f64::INFINITY,
            gain_scale: -1.0,
            ..OperatorConfig::default()
        };
        odd.display_bandwidth_hz = 0.0;
        let mut op = ModelOperator::new(odd, 4, start);
        for _ in 0..100 {
            assert!(finite(&op.step(&start, &hole).hand));
        }
    }
}
