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
//! **Result.** `cargo run -p view --example experiment_6_3 -- DIR 8 1` or the
//! test `full_experiment` (8 subjects, seed 1, the defaults); mean +- sd of
//! the completion time in seconds, all 8 trials completed unless marked:
//!
//! ```text
//!   sigma     B = 0.25 Hz        2.5 Hz          25 Hz
//!   0.5 mm    7.9 +- 0.6       6.4 +- 0.6      5.8 +- 0.4
//!   2 mm     18.6 +- 16.8 (7/8) 9.4 +- 0.7     9.0 +- 1.3
//!   5 mm     34.4 +- 20.9 (6/8) 10.7 +- 1.2    26.8 +- 11.6
//! ```
//!
//! The high-noise, high-bandwidth penalty of the thesis appears: at 5 mm the
//! raw (25 Hz) display takes 2.5 times as long as the 2.5 Hz one (Welch
//! t = 3.9), and 4.7 times as long as the raw display at 0.5 mm, while at
//! low and mid noise widening the bandwidth changes little (5.8 against 6.4 s,
//! 9.0 against 9.4 s). Seeds 2 and 3 give ratios of 2.9 and 2.9. Two-way
//! ANOVA: F(noise) = 19.4 and F(bandwidth) = 8.3 on (2, 63) degrees of
//! freedom, F(interaction) = 3.2 on (4, 63), all beyond the 5 % points (3.14,
//! 2.52) — the thesis found all three significant too. The mechanism in the
//! model: the minimum-variance gain falls to its floor at high noise, and the
//! operator, who will not start inserting until the seen alignment is within
//! tolerance by two standard errors of the seen mean, must watch the jittering
//! raw display for much longer. With the filter at 2.5 Hz the jitter is
//! smaller and the lag still short. At 0.25 Hz the display's one-second lag
//! makes the peg drift from where the operator last judged it, insertions
//! stick and are re-aligned (up to 11 times a trial at 5 mm): slow and
//! erratic at mid and high noise; at low noise only 24 % slower than 2.5 Hz,
//! where the thesis's subjects took twice as long (22 s against 10 s, which
//! the thesis itself puts down to mechanisms beyond this model).
//!
//! The size of the penalty rests on how sure the operator must be before
//! inserting ([`OperatorConfig::confidence`]): at 1.5 standard errors the
//! 5 mm, 25 Hz condition takes only 1.1 times the 2.5 Hz one (11.4 against
//! 10.4 s, no penalty by [`Penalty::appears`]); at 2.5, 5.2 times. Absolute
//! times are shorter than the thesis's (about 10 s at 2.5 Hz) because the
//! ballistic phase is a fixed-speed 0.1 m/s approach of about 3.7 s.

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
    /// Seconds from engaging to seated (the limit if not completed).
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

/// Completion times of one condition over the subjects.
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

/// One effect's F statistic in the two-way analysis of variance.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FTest {
    pub f: f64,
    pub df_effect: usize,
    pub df_error: usize,
}

/// Two-way analysis of variance of the completion times (noise x
/// bandwidth, subjects as replicates), as the thesis analysed its runs.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Anova {
    pub noise: FTest,
    pub bandwidth: FTest,
    pub interaction: FTest,
}

/// Everything the experiment measured.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ExperimentResult {
    pub trials: Vec<Trial>,
    pub conditions: Vec<Condition>,
    /// `None` when the conditions do not span two noises and two bandwidths.
    pub penalty: Option<Penalty>,
    /// `None` with fewer than two levels of a factor or two subjects.
    pub anova: Option<Anova>,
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
            Phase::Done => {}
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

fn summarise(trials: &[Trial], noise: f64, bandwidth: f64) -> Condition {
    let of: Vec<&Trial> = trials
        .iter()
        .filter(|t| t.noise_m == noise && t.bandwidth_hz == bandwidth)
        .collect();
    let times: Vec<f64> = of.iter().map(|t| t.time_s).collect();
    let (mean_s, sd_s) = mean_sd(&times);
    let gains: Vec<f64> = of.iter().map(|t| t.gain).collect();
    Condition {
        noise_m: noise,
        bandwidth_hz: bandwidth,
        trials: of.len(),
        completed: of.iter().filter(|t| t.completed).count(),
        mean_s,
        sd_s,
        min_s: times.iter().copied().fold(f64::INFINITY, f64::min),
        max_s: times.iter().copied().fold(f64::NEG_INFINITY, f64::max),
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
        trials
            .iter()
            .filter(|t| t.noise_m == n && t.bandwidth_hz == b)
            .map(|t| t.time_s)
            .collect()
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

fn anova(config: &ExperimentConfig, trials: &[Trial]) -> Option<Anova> {
    let (a, b, n) = (
        config.noises_m.len(),
        config.bandwidths_hz.len(),
        config.subjects,
    );
    if a < 2 || b < 2 || n < 2 {
        return None;
    }
    // cells[i][j]: the times of noise i, bandwidth j.
    let cells: Vec<Vec<Vec<f64>>> = config
        .noises_m
        .iter()
        .map(|&noise| {
            config
                .bandwidths_hz
                .iter()
                .map(|&bw| {
                    trials
                        .iter()
                        .filter(|t| t.noise_m == noise && t.bandwidth_hz == bw)
                        .map(|t| t.time_s)
                        .collect()
                })
                .collect()
        })
        .collect();
    if cells.iter().flatten().any(|c: &Vec<f64>| c.len() != n) {
        return None;
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let cell: Vec<Vec<f64>> = cells
        .iter()
        .map(|r| r.iter().map(|c| mean(c)).collect())
        .collect();
    let row: Vec<f64> = cell.iter().map(|r| mean(r)).collect();
    let col: Vec<f64> = (0..b)
        .map(|j| mean(&cell.iter().map(|r| r[j]).collect::<Vec<_>>()))
        .collect();
    let grand = mean(&row);
    let nf = n as f64;
    let ss_a = b as f64 * nf * row.iter().map(|m| (m - grand).powi(2)).sum::<f64>();
    let ss_b = a as f64 * nf * col.iter().map(|m| (m - grand).powi(2)).sum::<f64>();
    let mut ss_ab = 0.0;
    let mut ss_e = 0.0;
    for i in 0..a {
        for j in 0..b {
            ss_ab += nf * (cell[i][j] - row[i] - col[j] + grand).powi(2);
            ss_e += cells[i][j]
                .iter()
                .map(|x| (x - cell[i][j]).powi(2))
                .sum::<f64>();
        }
    }
    let df_e = a * b * (n - 1);
    let ms_e = ss_e / df_e as f64;
    let test = |ss: f64, df: usize| FTest {
        f: if ms_e > 0.0 {
            ss / df as f64 / ms_e
        } else {
            f64::NAN
        },
        df_effect: df,
        df_error: df_e,
    };
    Some(Anova {
        noise: test(ss_a, a - 1),
        bandwidth: test(ss_b, b - 1),
        interaction: test(ss_ab, (a - 1) * (b - 1)),
    })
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
    ExperimentResult {
        trials,
        conditions,
        penalty,
        anova,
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
            assert!(c.mean_s.is_finite() && c.mean_s > 0.0);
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
        let anova = result.anova.as_ref().unwrap();
        assert_eq!(
            (anova.interaction.df_effect, anova.interaction.df_error),
            (1, 4)
        );
        assert!(anova.noise.f.is_finite() && anova.noise.f >= 0.0);
    }

    #[test]
    fn the_anova_finds_a_planted_interaction_and_nothing_in_a_constant() {
        let config = ExperimentConfig {
            noises_m: vec![1.0, 2.0],
            bandwidths_hz: vec![1.0, 2.0],
            subjects: 3,
            ..ExperimentConfig::default()
        };
        let mut trials = Vec::new();
        for s in 0..3 {
            for (noise, bw) in [(1.0, 1.0), (1.0, 2.0), (2.0, 1.0), (2.0, 2.0)] {
                // Only the high-high cell is slow, plus a little scatter.
                let slow = if noise == 2.0 && bw == 2.0 { 10.0 } else { 0.0 };
                trials.push(Trial {
                    subject: s,
                    noise_m: noise,
                    bandwidth_hz: bw,
                    completed: true,
                    time_s: 5.0 + slow + 0.1 * s as f64,
                    gain: 1.0,
                    noise_estimate_m: 0.0,
                    realignments: 0,
                    phase_s: [0.0; 3],
                });
            }
        }
        let a = anova(&config, &trials).unwrap();
        assert!(a.interaction.f > 100.0 && a.noise.f > 100.0 && a.bandwidth.f > 100.0);
        assert_eq!(a.noise.df_error, 8);
        // The three F values of a 2x2 design with one slow cell are equal.
        assert!((a.interaction.f - a.noise.f).abs() < 1e-6 * a.noise.f);
        for t in &mut trials {
            t.time_s = 5.0 + 0.1 * t.subject as f64;
        }
        let a = anova(&config, &trials).unwrap();
        assert!(a.interaction.f.abs() < 1e-9 && a.noise.f.abs() < 1e-9);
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
        for c in &result.conditions {
            assert!(c.mean_s.is_finite() && c.sd_s.is_finite());
        }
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
        println!("{:#?}", result.penalty);
        println!("{:#?}", result.anova);
        let dir = std::env::var("VIEW_EXPERIMENT_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|_| std::env::temp_dir().join("view-experiment-6-3"));
        let files = result.write_report(&dir).unwrap();
        println!("wrote {files:#?}");
        let penalty = result.penalty.unwrap();
        assert!(penalty.appears, "{penalty:?}");
        for c in result.conditions.iter().filter(|c| c.noise_m < 1e-3) {
            assert_eq!(c.completed, c.trials, "{c:?}");
        }
        // At the matched bandwidth every subject finishes at every noise.
        for c in result.conditions.iter().filter(|c| c.bandwidth_hz == 2.5) {
            assert_eq!(c.completed, c.trials, "{c:?}");
        }
    }
}
