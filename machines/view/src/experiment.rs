//! The noise-and-bandwidth experiment of thesis section 6.3, in simulation.
//!
//! Each trial: the [`ModelOperator`] moves a peg from some 300 mm away into a
//! fixed hole through a simple slave that follows the hand (critically damped,
//! faster than the operator), with the kinematic plate-and-hole contact of
//! [`crate::peg_in_hole`]. The operator sees the peg as the thesis's subjects
//! did (section 6.3.2): the true pose sampled at 25 Hz, Gaussian noise of
//! standard deviation `sigma` added to each component, then the single-pole
//! Tustin display filter of bandwidth `B`. The hole was measured once and is
//! shown without noise (section 6.3.1), unless [`ExperimentConfig::hole_noise`].
//! The completion time runs from engaging the master until the peg is seated.
//!
//! Conditions: `sigma` in {0.5, 2, 5} mm crossed with `B` in {0.25, 2.5, 25}
//! Hz; each seeded subject has its own motor noise, gain and movement speed
//! (log-normal spreads about the defaults), learns the display bandwidth of
//! the condition and estimates its noise from what it sees. Every subject
//! runs every condition from its own, slightly different, start.
//!
//! **Statistics.** Every subject runs every condition, so the times are
//! analysed within subjects: a two-way repeated-measures ANOVA
//! ([`crate::stats`]; p-values from `statrs`). A trial that reaches the time
//! limit ([`ExperimentConfig::max_time_s`], 60 s) is censored: it counts as a
//! failure, never as a time. The condition means and the penalty are over the
//! completed trials; the ANOVA takes the subjects who completed every
//! condition; completion itself is tested separately, by Cochran's Q over
//! the nine conditions.
//!
//! **Result.** Written by [`documented_results`] through the figures
//! command, `cargo run --example figures -- --update` (8 subjects, seed 1,
//! the defaults; the figures test, `machines/tests/figures.rs`, fails when it
//! no longer matches, to the digits shown): mean +- sd of the completion
//! time of the completed trials, in seconds, with the number completed where
//! some were not:
//!
//! <!-- figures:experiment-6-3 -->
//! ```text
//! sigma    B = 0.25 Hz         2.5 Hz              25 Hz
//! 0.5 mm   7.9 +- 0.6          6.4 +- 0.6          5.8 +- 0.4
//! 2 mm     12.7 +- 1.8 (7/8)   9.4 +- 0.7          9.0 +- 1.3
//! 5 mm     25.8 +- 16.2 (6/8)  10.7 +- 1.2         26.8 +- 11.6
//! high noise at the widest bandwidth: 2.5 x the matched bandwidth, 4.7 x low noise (Welch t = 3.9)
//! repeated-measures ANOVA of the times, subjects who completed every condition (6 of 8: 0 1 2 4 5 7):
//!   noise        F(2, 10) = 30.3, p < 0.0001
//!   bandwidth    F(2, 10) = 3.6, p = 0.065
//!   interaction  F(4, 20) = 2.3, p = 0.094
//! completed 69 of 72 trials; Cochran's Q(8) = 13.1, p = 0.11
//! penalty ratio to the matched bandwidth, other seeds: seed 2: 2.5 (7/8 completed), seed 3: 2.6 (7/8 completed)
//! penalty ratio, operator confidence 1.5 standard errors: 1.1 (8/8 completed), 2.5 standard errors: - (0/8 completed) (default 2)
//! ```
//! <!-- /figures -->
//!
//! The high-noise, high-bandwidth penalty of the thesis appears: at the
//! highest noise the raw (25 Hz) display takes clearly longer than the
//! 2.5 Hz one, while at low and mid noise widening the bandwidth changes
//! little. Within subjects the noise effect is significant; the bandwidth
//! effect and the interaction, both significant in the thesis, fall short of
//! the 5 % level here, on the subjects who completed every condition (which
//! leaves out the slowest ones). The mechanism in the model: the minimum-variance gain falls to its
//! floor at high noise, and the operator, who will not start inserting until
//! the seen alignment is within tolerance by [`OperatorConfig::confidence`]
//! standard errors of the seen mean, must watch the jittering raw display for
//! much longer. With the filter at 2.5 Hz the jitter is smaller and the lag
//! still short. At 0.25 Hz the display's one-second lag makes the peg drift
//! from where the operator last judged it, insertions stick and are
//! re-aligned: slow and erratic at mid and high noise, and the only
//! bandwidth where trials fail. The
//! thesis's subjects took about twice as long at 0.25 Hz as at 2.5 Hz even
//! at low noise, which the thesis itself puts down to mechanisms beyond this
//! model.
//!
//! The size of the penalty rests on how sure the operator must be before
//! inserting (the last line of the block). Absolute times are shorter than
//! the thesis's (about 10 s at 2.5 Hz) because the ballistic phase is a
//! fixed-speed 0.1 m/s approach.

use crate::arm_plant::CriticallyDamped;
use crate::display_filter::PoseFilter;
use crate::model_operator::{ModelOperator, OperatorConfig, Phase};
use crate::peg_in_hole::{HoleGeometry, PegInHole};
use nalgebra::{Isometry3, SVector, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal, StandardNormal};
use std::path::{Path, PathBuf};

/// The experiment's set-up.
#[derive(Clone, Debug, PartialEq)]
pub struct ExperimentConfig {
    /// Display noise standard deviations, m.
    pub noises_m: Vec<f64>,
    /// Display filter bandwidths, Hz.
    pub bandwidths_hz: Vec<f64>,
    /// Number of seeded subjects.
    pub subjects: usize,
    pub seed: u64,
    /// A trial not finished by then counts as failed at this time, s.
    pub max_time_s: f64,
    /// Start distance of the peg tip from the hole's mouth, m.
    pub start_distance_m: f64,
    /// Natural frequency of the slave following the hand, Hz.
    pub slave_bandwidth_hz: f64,
    /// Rate of the displayed poses, Hz.
    pub display_rate_hz: f64,
    /// Rotational display noise is `sigma` divided by this, rad per m.
    pub rotation_noise_length_m: f64,
    /// Whether the hole's displayed pose gets noise too.
    pub hole_noise: bool,
    /// Log-normal spread of each subject's motor noise, gain and speed.
    pub subject_spread: f64,
    /// The operator every subject varies.
    pub operator: OperatorConfig,
    pub geometry: HoleGeometry,
}

impl Default for ExperimentConfig {
    fn default() -> Self {
        ExperimentConfig {
            noises_m: vec![0.5e-3, 2e-3, 5e-3],
            bandwidths_hz: vec![0.25, 2.5, 25.0],
            subjects: 8,
            seed: 1,
            max_time_s: 60.0,
            start_distance_m: 0.3,
            slave_bandwidth_hz: 25.0,
            display_rate_hz: 25.0,
            rotation_noise_length_m: 0.2,
            hole_noise: false,
            subject_spread: 0.2,
            operator: OperatorConfig::default(),
            geometry: HoleGeometry::default(),
        }
    }
}

impl ExperimentConfig {
    /// A small, quick variant: two subjects, low and high noise at the
    /// matched and the wide bandwidth.
    pub fn quick() -> Self {
        ExperimentConfig {
            noises_m: vec![0.5e-3, 5e-3],
            bandwidths_hz: vec![2.5, 25.0],
            subjects: 2,
            max_time_s: 30.0,
            ..Self::default()
        }
    }
}

/// One subject's run of one condition.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Trial {
    pub subject: usize,
    pub noise_m: f64,
    pub bandwidth_hz: f64,
    /// Whether the peg was seated before the time limit.
    pub completed: bool,
    /// Seconds from engaging to seated; for a trial that did not complete
    /// (censored), the limit, which no statistic uses as a time.
    pub time_s: f64,
    /// The gain the operator adapted to.
    pub gain: f64,
    /// The noise the operator took from the display, m.
    pub noise_estimate_m: f64,
    /// Times the operator went back from inserting to aligning.
    pub realignments: usize,
    /// Seconds spent in each phase: ballistic, align, insert.
    pub phase_s: [f64; 3],
}

/// Completion times of one condition over the subjects. The times are those
/// of the completed trials only (a censored trial has no time); `NaN` when
/// none completed.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Condition {
    pub noise_m: f64,
    pub bandwidth_hz: f64,
    pub trials: usize,
    pub completed: usize,
    pub mean_s: f64,
    pub sd_s: f64,
    pub min_s: f64,
    pub max_s: f64,
    pub mean_gain: f64,
}

/// The thesis's key contrast: high noise at the widest bandwidth against the
/// matched bandwidth and against low noise at the widest bandwidth.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Penalty {
    /// Mean time, highest noise, widest bandwidth, s.
    pub high_noise_wide_s: f64,
    /// Mean time, highest noise, bandwidth nearest 2.5 Hz, s.
    pub high_noise_matched_s: f64,
    /// Mean time, lowest noise, widest bandwidth, s.
    pub low_noise_wide_s: f64,
    /// Mean time, lowest noise, bandwidth nearest 2.5 Hz, s.
    pub low_noise_matched_s: f64,
    /// `high_noise_wide / high_noise_matched`.
    pub ratio_to_matched: f64,
    /// `high_noise_wide / low_noise_wide`.
    pub ratio_to_low_noise: f64,
    /// Welch's t of high noise, wide against high noise, matched.
    pub welch_t: f64,
    /// Both ratios above 1.2 and the t above 2.
    pub appears: bool,
}

pub use crate::stats::{ChiSquaredTest, FTest};

/// Two-way within-subject (repeated-measures) analysis of variance of the
/// completion times, noise x bandwidth ([`crate::stats`]). Trials that hit
/// the time limit are censored: they are failures, analysed in
/// [`ExperimentResult::completion`], and a subject with a failure is left out
/// here (the design needs every subject in every condition).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Anova {
    pub noise: FTest,
    pub bandwidth: FTest,
    pub interaction: FTest,
    /// The subjects analysed: those who completed every condition.
    pub subjects: Vec<usize>,
}

/// Everything the experiment measured.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ExperimentResult {
    pub trials: Vec<Trial>,
    pub conditions: Vec<Condition>,
    /// `None` when the conditions do not span two noises and two bandwidths.
    pub penalty: Option<Penalty>,
    /// `None` with fewer than two levels of a factor or two subjects who
    /// completed every condition.
    pub anova: Option<Anova>,
    /// Cochran's Q over the conditions of whether each trial completed;
    /// `None` when every trial had the same outcome, or with one subject.
    pub completion: Option<ChiSquaredTest>,
}

/// What varies between subjects.
#[derive(Clone, Copy, Debug)]
struct Subject {
    motor: f64,
    gain: f64,
    speed: f64,
}

fn subject(config: &ExperimentConfig, index: usize) -> Subject {
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed ^ (0x5eed_0000 + index as u64));
    let spread = config.subject_spread.abs();
    let mut factor = || {
        let z: f64 = StandardNormal.sample(&mut rng);
        (spread * z).exp()
    };
    Subject {
        motor: factor(),
        gain: factor(),
        speed: factor(),
    }
}

/// Pose coordinates about a reference orientation (as the operator's).
fn coords(pose: &Isometry3<f64>, r0: &UnitQuaternion<f64>) -> SVector<f64, 6> {
    let t = pose.translation.vector;
    let r = (pose.rotation * r0.inverse()).scaled_axis();
    SVector::<f64, 6>::new(t.x, t.y, t.z, r.x, r.y, r.z)
}

fn pose(c: &SVector<f64, 6>, r0: &UnitQuaternion<f64>) -> Isometry3<f64> {
    let r = UnitQuaternion::from_scaled_axis(c.fixed_rows::<3>(3).into_owned()) * r0;
    Isometry3::from_parts(Translation3::new(c[0], c[1], c[2]), r)
}

/// `pose` with Gaussian noise of `sigma` (m) on each position component and
/// `sigma / length` (rad) on each component of a small rotation.
fn noisy(pose: &Isometry3<f64>, sigma: f64, length: f64, rng: &mut ChaCha8Rng) -> Isometry3<f64> {
    let Ok(n) = Normal::new(0.0, sigma.abs()) else {
        return *pose;
    };
    let mut draw = || Vector3::new(n.sample(rng), n.sample(rng), n.sample(rng));
    let dt = draw();
    let dr = draw() / length.abs().max(1e-6);
    Isometry3::from_parts(
        Translation3::from(pose.translation.vector + dt),
        UnitQuaternion::from_scaled_axis(dr) * pose.rotation,
    )
}

/// The hole's place in the world.
fn hole_pose() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.6, 0.0, 0.05),
        UnitQuaternion::from_euler_angles(0.0, 0.0, 0.4),
    )
}

/// Where the peg hangs in the operator's hand: the tip 120 mm below the grip.
fn grasp() -> Isometry3<f64> {
    Isometry3::translation(0.0, 0.0, -0.12)
}

/// One trial; `rng` gives the start pose, the display noise and the
/// operator's seed.
fn trial(
    config: &ExperimentConfig,
    subject_index: usize,
    noise: f64,
    bandwidth: f64,
    rng: &mut ChaCha8Rng,
) -> Trial {
    let who = subject(config, subject_index);
    let hole = hole_pose();
    // A start "similar but not identical": 300 mm from the hole, above the
    // plate, in a random direction, slightly misoriented.
    let azimuth = rng.random_range(0.0..std::f64::consts::TAU);
    let elevation = rng.random_range(0.5..1.0_f64);
    let d = config.start_distance_m;
    let offset = Vector3::new(
        d * elevation.cos() * azimuth.cos(),
        d * elevation.cos() * azimuth.sin(),
        d * elevation.sin(),
    );
    let tilt = Vector3::new(
        rng.random_range(-0.2..0.2),
        rng.random_range(-0.2..0.2),
        rng.random_range(-0.3..0.3),
    );
    let start_peg = Isometry3::from_parts(
        Translation3::from(hole.translation.vector + offset),
        UnitQuaternion::from_scaled_axis(tilt) * hole.rotation,
    );
    let start_hand = start_peg * grasp().inverse();

    let mut op_config = config.operator.clone();
    op_config.motor_noise *= who.motor;
    op_config.gain_scale *= who.gain;
    op_config.approach_speed_m_s *= who.speed;
    op_config.display_rate_hz = config.display_rate_hz;
    op_config.display_bandwidth_hz = bandwidth;
    let dt = 1.0 / op_config.sample_hz;
    let mut operator = ModelOperator::new(op_config, rng.random(), start_hand);

    let r0 = start_hand.rotation;
    let mut slave =
        CriticallyDamped::<6>::new(config.slave_bandwidth_hz, dt, coords(&start_hand, &r0));
    let mut task = PegInHole::new(hole, config.geometry);
    let frame_period = 1.0 / config.display_rate_hz;
    let mut peg_filter = PoseFilter::from_bandwidth(bandwidth, frame_period)
        .unwrap_or_else(|_| PoseFilter::from_tau(0.0, frame_period));
    let mut hole_filter = peg_filter.clone();
    let (mut shown_peg, mut shown_hole) = (start_peg, hole);
    let mut next_frame = 0.0;
    let mut peg = start_peg;
    let mut time = 0.0;
    let mut phase_s = [0.0; 3];
    let mut realignments = 0;
    let mut last_phase = Phase::Ballistic;
    let length = config.rotation_noise_length_m;
    let completed = loop {
        if time + 1e-9 >= next_frame {
            shown_peg = peg_filter.step(&noisy(&peg, noise, length, rng));
            let h = if config.hole_noise {
                noisy(&hole, noise, length, rng)
            } else {
                hole
            };
            shown_hole = hole_filter.step(&h);
            next_frame += frame_period;
        }
        let command = operator.step(&shown_peg, &shown_hole);
        if last_phase == Phase::Insert && command.phase == Phase::Align {
            realignments += 1;
        }
        last_phase = command.phase;
        match command.phase {
            Phase::Ballistic => phase_s[0] += dt,
            Phase::Align => phase_s[1] += dt,
            Phase::Insert => phase_s[2] += dt,
            // The experiment's operator does the task once.
            Phase::Done | Phase::Extract | Phase::Return => {}
        }
        if command.deadman {
            let hand = slave.step(&coords(&command.hand, &r0));
            peg = task.constrain(&(pose(&hand, &r0) * grasp()));
        }
        time += dt;
        if task.seated(&peg) {
            break true;
        }
        if time >= config.max_time_s || !command.deadman {
            break false;
        }
    };
    Trial {
        subject: subject_index,
        noise_m: noise,
        bandwidth_hz: bandwidth,
        completed,
        time_s: if completed { time } else { config.max_time_s },
        gain: operator.gain().unwrap_or(f64::NAN),
        noise_estimate_m: operator.noise_estimate().unwrap_or(f64::NAN),
        realignments,
        phase_s,
    }
}

fn mean_sd(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    if xs.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mean = xs.iter().sum::<f64>() / n;
    let var = if xs.len() > 1 {
        xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (mean, var.sqrt())
}

/// The times of the trials that completed (censored ones have none).
fn completed_times(trials: &[&Trial]) -> Vec<f64> {
    trials
        .iter()
        .filter(|t| t.completed)
        .map(|t| t.time_s)
        .collect()
}

fn summarise(trials: &[Trial], noise: f64, bandwidth: f64) -> Condition {
    let of: Vec<&Trial> = trials
        .iter()
        .filter(|t| t.noise_m == noise && t.bandwidth_hz == bandwidth)
        .collect();
    let times = completed_times(&of);
    let (mean_s, sd_s) = mean_sd(&times);
    let gains: Vec<f64> = of.iter().map(|t| t.gain).collect();
    Condition {
        noise_m: noise,
        bandwidth_hz: bandwidth,
        trials: of.len(),
        completed: of.iter().filter(|t| t.completed).count(),
        mean_s,
        sd_s,
        min_s: times.iter().copied().reduce(f64::min).unwrap_or(f64::NAN),
        max_s: times.iter().copied().reduce(f64::max).unwrap_or(f64::NAN),
        mean_gain: mean_sd(&gains).0,
    }
}

fn penalty(
    config: &ExperimentConfig,
    trials: &[Trial],
    conditions: &[Condition],
) -> Option<Penalty> {
    let fmin = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let fmax = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (lo_n, hi_n) = (fmin(&config.noises_m), fmax(&config.noises_m));
    let wide = fmax(&config.bandwidths_hz);
    let matched = config.bandwidths_hz.iter().copied().min_by(|a, b| {
        (a.ln() - 2.5f64.ln())
            .abs()
            .total_cmp(&(b.ln() - 2.5f64.ln()).abs())
    })?;
    if lo_n == hi_n || matched == wide {
        return None;
    }
    let mean = |n: f64, b: f64| {
        conditions
            .iter()
            .find(|c| c.noise_m == n && c.bandwidth_hz == b)
            .map(|c| c.mean_s)
    };
    let times = |n: f64, b: f64| -> Vec<f64> {
        let of: Vec<&Trial> = trials
            .iter()
            .filter(|t| t.noise_m == n && t.bandwidth_hz == b)
            .collect();
        completed_times(&of)
    };
    let (hw, hm, lw, lm) = (
        mean(hi_n, wide)?,
        mean(hi_n, matched)?,
        mean(lo_n, wide)?,
        mean(lo_n, matched)?,
    );
    let (a, b) = (times(hi_n, wide), times(hi_n, matched));
    let ((ma, sa), (mb, sb)) = (mean_sd(&a), mean_sd(&b));
    let se = (sa * sa / a.len() as f64 + sb * sb / b.len() as f64).sqrt();
    let welch_t = if se > 0.0 { (ma - mb) / se } else { f64::NAN };
    let (r1, r2) = (hw / hm, hw / lw);
    Some(Penalty {
        high_noise_wide_s: hw,
        high_noise_matched_s: hm,
        low_noise_wide_s: lw,
        low_noise_matched_s: lm,
        ratio_to_matched: r1,
        ratio_to_low_noise: r2,
        welch_t,
        appears: r1 > 1.2 && r2 > 1.2 && welch_t > 2.0,
    })
}

/// The trial of `subject` under noise `i`, bandwidth `j` of `config`.
fn find<'t>(
    config: &ExperimentConfig,
    trials: &'t [Trial],
    subject: usize,
    i: usize,
    j: usize,
) -> Option<&'t Trial> {
    trials.iter().find(|t| {
        t.subject == subject
            && t.noise_m == config.noises_m[i]
            && t.bandwidth_hz == config.bandwidths_hz[j]
    })
}

fn anova(config: &ExperimentConfig, trials: &[Trial]) -> Option<Anova> {
    let (a, b) = (config.noises_m.len(), config.bandwidths_hz.len());
    // times[s][i][j] of the subjects with every trial completed.
    let mut subjects = Vec::new();
    let mut times = Vec::new();
    for s in 0..config.subjects {
        let of: Option<Vec<Vec<f64>>> = (0..a)
            .map(|i| {
                (0..b)
                    .map(|j| {
                        find(config, trials, s, i, j)
                            .filter(|t| t.completed)
                            .map(|t| t.time_s)
                    })
                    .collect()
            })
            .collect();
        if let Some(of) = of {
            subjects.push(s);
            times.push(of);
        }
    }
    let r = crate::stats::repeated_measures_anova(&times)?;
    Some(Anova {
        noise: r.a,
        bandwidth: r.b,
        interaction: r.interaction,
        subjects,
    })
}

/// Cochran's Q of completion over every condition, for the subjects who ran
/// them all.
fn completion(config: &ExperimentConfig, trials: &[Trial]) -> Option<ChiSquaredTest> {
    let (a, b) = (config.noises_m.len(), config.bandwidths_hz.len());
    let outcomes: Vec<Vec<bool>> = (0..config.subjects)
        .filter_map(|s| {
            (0..a)
                .flat_map(|i| (0..b).map(move |j| (i, j)))
                .map(|(i, j)| find(config, trials, s, i, j).map(|t| t.completed))
                .collect()
        })
        .collect();
    crate::stats::cochran_q(&outcomes)
}

/// Run every subject through every condition.
pub fn run(config: &ExperimentConfig) -> ExperimentResult {
    let mut trials = Vec::new();
    for s in 0..config.subjects {
        for (i, &noise) in config.noises_m.iter().enumerate() {
            for (j, &bandwidth) in config.bandwidths_hz.iter().enumerate() {
                let stream = ((s as u64) << 16) | ((i as u64) << 8) | j as u64;
                let mut rng =
                    ChaCha8Rng::seed_from_u64(config.seed.wrapping_mul(0x9e37_79b9) ^ stream);
                trials.push(trial(config, s, noise, bandwidth, &mut rng));
            }
        }
    }
    let mut conditions = Vec::new();
    for &noise in &config.noises_m {
        for &bandwidth in &config.bandwidths_hz {
            conditions.push(summarise(&trials, noise, bandwidth));
        }
    }
    let penalty = penalty(config, &trials, &conditions);
    let anova = anova(config, &trials);
    let completion = completion(config, &trials);
    ExperimentResult {
        trials,
        conditions,
        penalty,
        anova,
        completion,
    }
}

impl ExperimentResult {
    /// Write `experiment_6_3.json` and the completion-time plots (one panel
    /// per noise level, mean +- sd and every trial, as Figure 6.7; and the
    /// means of all noise levels together) into `dir`. Returns the files.
    pub fn write_report(&self, dir: impl AsRef<Path>) -> Result<Vec<PathBuf>, report::PlotError> {
        let dir = dir.as_ref();
        let mut files = Vec::new();
        let json = dir.join("experiment_6_3.json");
        report::write_json(&json, self)?;
        files.push(json);
        let mut noises: Vec<f64> = self.conditions.iter().map(|c| c.noise_m).collect();
        noises.dedup();
        let mut all = report::Plot::new("Completion time by condition (mean over subjects)")
            .x_label("display filter bandwidth B [Hz]")
            .y_label("time to complete [s]")
            .log_x();
        for (i, &noise) in noises.iter().enumerate() {
            let of: Vec<&Condition> = self
                .conditions
                .iter()
                .filter(|c| c.noise_m == noise)
                .collect();
            let line = |f: &dyn Fn(&Condition) -> f64| -> Vec<(f64, f64)> {
                of.iter().map(|c| (c.bandwidth_hz, f(c))).collect()
            };
            let label = format!("sigma = {} mm", noise * 1e3);
            all = all.line(label.clone(), line(&|c| c.mean_s));
            let trials: Vec<(f64, f64)> = self
                .trials
                .iter()
                .filter(|t| t.noise_m == noise)
                .map(|t| (t.bandwidth_hz, t.time_s))
                .collect();
            let panel = report::Plot::new(format!(
                "Figure 6.7({}) in simulation: {label}",
                (b'a' + i as u8) as char
            ))
            .x_label("display filter bandwidth B [Hz]")
            .y_label("time to complete [s]")
            .log_x()
            .line("mean", line(&|c| c.mean_s))
            .dashed("mean + sd", line(&|c| c.mean_s + c.sd_s))
            .dashed("mean - sd", line(&|c| c.mean_s - c.sd_s))
            .points("trials", trials);
            let path = dir.join(format!("experiment_6_3_sigma_{}mm.png", noise * 1e3));
            panel.save_png(&path)?;
            files.push(path);
        }
        let path = dir.join("experiment_6_3_means.png");
        all.save_png(&path)?;
        files.push(path);
        files.extend(crate::figures::write_analytic(dir)?);
        Ok(files)
    }
}

mod summary;
pub use summary::documented_results;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_quick_experiment_has_every_cell_and_completes_at_low_noise() {
        let config = ExperimentConfig::quick();
        let result = run(&config);
        assert_eq!(result.trials.len(), 2 * 2 * 2);
        assert_eq!(result.conditions.len(), 4);
        for c in &result.conditions {
            assert_eq!(c.trials, 2);
            assert!(c.completed == 0 || c.mean_s.is_finite() && c.mean_s > 0.0);
        }
        for t in result.trials.iter().filter(|t| t.noise_m < 1e-3) {
            assert!(t.completed, "low-noise trial did not complete: {t:?}");
            assert!(t.time_s < config.max_time_s);
        }
        // Noisier displays, lower adapted gains (at the same bandwidth, subject).
        for t in result.trials.iter().filter(|t| t.noise_m > 1e-3) {
            let quiet = result
                .trials
                .iter()
                .find(|q| {
                    q.noise_m < 1e-3 && q.subject == t.subject && q.bandwidth_hz == t.bandwidth_hz
                })
                .unwrap();
            assert!(t.gain < quiet.gain, "{} !< {}", t.gain, quiet.gain);
        }
        assert!(result.penalty.is_some());
    }

    #[test]
    fn the_anova_of_a_run_is_within_subject() {
        // Noises at which every trial completes.
        let config = ExperimentConfig {
            noises_m: vec![0.5e-3, 2e-3],
            ..ExperimentConfig::quick()
        };
        let result = run(&config);
        assert!(result.trials.iter().all(|t| t.completed));
        // Within subjects: error degrees of freedom (a-1)(b-1)(n-1), not ab(n-1).
        let anova = result.anova.as_ref().unwrap();
        assert_eq!(anova.subjects, [0, 1]);
        assert_eq!(
            (anova.interaction.df_effect, anova.interaction.df_error),
            (1, 1)
        );
        // The F and p of the experiment's own times, against the analysis
        // recomputed by hand for this 2 x 2 x 2 case: the noise effect's
        // error term is the noise x subject interaction of the subject means.
        let t = |s: usize, n: f64, b: f64| {
            result
                .trials
                .iter()
                .find(|t| t.subject == s && t.noise_m == n && t.bandwidth_hz == b)
                .unwrap()
                .time_s
        };
        let (lo, hi) = (config.noises_m[0], config.noises_m[1]);
        let d: Vec<f64> = (0..2)
            .map(|s| {
                config
                    .bandwidths_hz
                    .iter()
                    .map(|&b| (t(s, hi, b) - t(s, lo, b)) / 2.0)
                    .sum()
            })
            .collect();
        // For two levels, F is the squared paired t of the per-subject differences.
        let mean = (d[0] + d[1]) / 2.0;
        let var = (d[0] - mean).powi(2) + (d[1] - mean).powi(2);
        let f = mean * mean / (var / 2.0);
        approx::assert_relative_eq!(anova.noise.f, f, max_relative = 1e-9);
    }

    #[test]
    fn censored_trials_are_failures_not_times() {
        let config = ExperimentConfig {
            noises_m: vec![1.0, 2.0],
            bandwidths_hz: vec![1.0, 2.0],
            subjects: 3,
            max_time_s: 60.0,
            ..ExperimentConfig::default()
        };
        let mut trials = planted(&config, |_, _, _| 5.0);
        // Subject 1 hits the limit at high noise, high bandwidth.
        let hit = trials
            .iter_mut()
            .find(|t| t.subject == 1 && t.noise_m == 2.0 && t.bandwidth_hz == 2.0)
            .unwrap();
        hit.completed = false;
        hit.time_s = 60.0;
        let c = summarise(&trials, 2.0, 2.0);
        assert_eq!((c.completed, c.trials), (2, 3));
        assert_eq!((c.mean_s, c.max_s), (5.0, 5.0), "the 60 s are not a time");
        let a = anova(&config, &trials).unwrap();
        assert_eq!(a.subjects, [0, 2]);
        assert_eq!(a.noise.df_error, 1);
        let q = completion(&config, &trials).unwrap();
        assert_eq!((q.df, q.statistic), (3, 3.0));
    }

    /// One trial per subject and condition of `config`, timed by `time`.
    fn planted(config: &ExperimentConfig, time: impl Fn(usize, f64, f64) -> f64) -> Vec<Trial> {
        let mut trials = Vec::new();
        for s in 0..config.subjects {
            for &noise in &config.noises_m {
                for &bw in &config.bandwidths_hz {
                    trials.push(Trial {
                        subject: s,
                        noise_m: noise,
                        bandwidth_hz: bw,
                        completed: true,
                        time_s: time(s, noise, bw),
                        gain: 1.0,
                        noise_estimate_m: 0.0,
                        realignments: 0,
                        phase_s: [0.0; 3],
                    });
                }
            }
        }
        trials
    }

    #[test]
    fn the_anova_finds_a_planted_interaction_and_nothing_in_a_constant() {
        let config = ExperimentConfig {
            noises_m: vec![1.0, 2.0],
            bandwidths_hz: vec![1.0, 2.0],
            subjects: 3,
            ..ExperimentConfig::default()
        };
        // Only the high-high cell is slow, by an amount that varies a little
        // between subjects; each subject has its own level.
        let slow = |s: usize, noise: f64, bw: f64| {
            let extra = if noise == 2.0 && bw == 2.0 {
                10.0 + 0.3 * s as f64 * s as f64
            } else {
                0.0
            };
            5.0 + extra + 2.0 * s as f64
        };
        let a = anova(&config, &planted(&config, slow)).unwrap();
        // Every effect's error term is its interaction with the 3 subjects.
        assert_eq!((a.noise.df_effect, a.noise.df_error), (1, 2));
        assert_eq!((a.interaction.df_effect, a.interaction.df_error), (1, 2));
        // In a 2 x 2 design with one slow cell the three effects are equal.
        approx::assert_relative_eq!(a.interaction.f, a.noise.f, max_relative = 1e-9);
        approx::assert_relative_eq!(a.bandwidth.f, a.noise.f, max_relative = 1e-9);
        assert!(a.noise.f > 100.0 && a.noise.p < 0.01, "{a:?}");
        // A pure subject level is no effect: zero F, p = 1.
        let level = |s: usize, noise: f64, bw: f64| {
            5.0 + 2.0 * s as f64 + 0.01 * (noise + bw) * (s as f64 - 1.0)
        };
        let a = anova(&config, &planted(&config, level)).unwrap();
        assert!(a.noise.f.abs() < 1e-9, "{a:?}");
        assert!((a.noise.p - 1.0).abs() < 1e-9, "{a:?}");
    }

    #[test]
    fn the_experiment_is_deterministic_for_a_seed() {
        let config = ExperimentConfig {
            noises_m: vec![2e-3],
            bandwidths_hz: vec![2.5],
            subjects: 1,
            ..ExperimentConfig::quick()
        };
        assert_eq!(run(&config), run(&config));
        let other = ExperimentConfig {
            seed: 7,
            ..config.clone()
        };
        assert_ne!(run(&config).trials[0].time_s, run(&other).trials[0].time_s);
    }

    #[test]
    fn the_report_writes_json_and_plots() {
        let dir = std::env::temp_dir().join(format!("view-experiment-{}", std::process::id()));
        let config = ExperimentConfig {
            noises_m: vec![0.5e-3, 5e-3],
            bandwidths_hz: vec![2.5, 25.0],
            subjects: 1,
            ..ExperimentConfig::quick()
        };
        let files = run(&config).write_report(&dir).unwrap();
        for f in &files {
            assert!(f.exists(), "{}", f.display());
        }
        assert!(files.iter().any(|f| f.ends_with("experiment_6_3.json")));
        assert!(
            files
                .iter()
                .filter(|f| f.extension().is_some_and(|e| e == "png"))
                .count()
                >= 5
        );
        let text = std::fs::read_to_string(dir.join("experiment_6_3.json")).unwrap();
        assert!(text.contains("\"conditions\""));
    }

    #[test]
    fn extreme_noise_gives_finite_results_without_panics() {
        let config = ExperimentConfig {
            noises_m: vec![0.1, 1.0, 1e3],
            bandwidths_hz: vec![0.25, 25.0],
            subjects: 1,
            max_time_s: 3.0,
            ..ExperimentConfig::quick()
        };
        let result = run(&config);
        assert_eq!(result.trials.len(), 6);
        for t in &result.trials {
            assert!(t.time_s.is_finite() && t.gain.is_finite() && t.noise_estimate_m.is_finite());
        }
        for c in result.conditions.iter().filter(|c| c.completed > 0) {
            assert!(c.mean_s.is_finite() && c.sd_s.is_finite());
        }
        let _ = result.summary_text();
    }

    /// The full experiment of section 6.3 (8 subjects, 9 conditions; under a
    /// second with the test profile's optimisation): the thesis's
    /// high-noise, high-bandwidth penalty appears. `--nocapture` prints the
    /// table; `VIEW_EXPERIMENT_DIR` says where the report goes.
    #[test]
    fn full_experiment() {
        let result = run(&ExperimentConfig::default());
        for c in &result.conditions {
            println!(
                "sigma {:>4.1} mm  B {:>5.2} Hz  {:>6.2} +- {:>5.2} s  ({}/{} done, gain {:.2})",
                c.noise_m * 1e3,
                c.bandwidth_hz,
                c.mean_s,
                c.sd_s,
                c.completed,
                c.trials,
                c.mean_gain
            );
        }
        print!("{}", result.summary_text());
        let dir = std::env::var("VIEW_EXPERIMENT_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|_| std::env::temp_dir().join("view-experiment-6-3"));
        let files = result.write_report(&dir).unwrap();
        println!("wrote {files:#?}");
        let penalty = result.penalty.unwrap();
        assert!(penalty.appears, "{penalty:?}");
        let anova = result.anova.unwrap();
        assert!(anova.noise.p < 0.05, "{anova:?}");
        for c in result.conditions.iter().filter(|c| c.noise_m < 1e-3) {
            assert_eq!(c.completed, c.trials, "{c:?}");
        }
        // At the matched bandwidth every subject finishes at every noise.
        for c in result.conditions.iter().filter(|c| c.bandwidth_hz == 2.5) {
            assert_eq!(c.completed, c.trials, "{c:?}");
        }
    }
}
