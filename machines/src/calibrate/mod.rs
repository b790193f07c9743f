//! The `rig calibrate` command: the cameras calibrated by the slave arm
//! (thesis chapter 4, Figure 4.9).
//!
//! ```text
//! rig calibrate --sim [--points N] [--seed S] --out cameras.toml [--report DIR]
//! rig calibrate --observations FILE.json --out cameras.toml [--report DIR]
//!               [--model auto|fixed|uncorrelated|correlated]
//!               [--robot-sigma MM] [--coherence METRES] [--no-gate]
//! ```
//!
//! - `--sim`: the simulated workcell (three cameras, a Puma 560 whose true
//!   kinematics differ from its nominal model, the cone tool). The procedure
//!   of Figure 4.9 runs under its supervisor, `fsm/calibrate.fsm`
//!   ([`supervisor`], over the [`workcell::Workcell`] trait): six manually
//!   placed points bootstrap a linear calibration, then the arm visits `N`
//!   points (default 80, the last 27 a 10 cm cube), the tip is located in
//!   every rendered image, gated, and the cameras re-calibrated, round after
//!   round until the focal lengths are stable. Progress is printed to
//!   stderr, one line per round; the supervisor writes the camera file.
//! - `--observations`: calibrate offline from recorded correspondences, the
//!   JSON format of [`calibration::observations`] (joint angles or world
//!   points, and the tip's pixel in every camera).
//! - `--out`: the camera file of [`vision::camera::file`] with each camera's
//!   10x10 parameter covariance, which `rig track --cameras` reads.
//! - `--report`: a directory for `calibration.json` (cameras, standard
//!   deviations, LM report, rounds) and, with `--sim`, the thesis's
//!   experiment on the located points: `table_4_1.md`, `experiment.json`,
//!   `figure_4_11.png`, `figure_4_12.png`, `figure_4_13.png`,
//!   `figure_4_14.png`, `figure_4_14_vectors.png`.
//! - `--model`: the world-point error model. `auto` (the default) fits
//!   fixed, uncorrelated and correlated and keeps the one with the largest
//!   evidence, saying which and why ([`calibration::hyper`]).
//! - `--robot-sigma`: the robot's RMS tip error in millimetres, and
//!   `--coherence`: the coherence length in metres. Both are learned from
//!   the data unless given; the estimates are printed with their
//!   uncertainty.
//! - `--no-gate`: skip the outlier gate ([`calibration::robust`]); by
//!   default every rejected observation is listed with its residual, and
//!   more than 5% rejected gives a warning.
//!
//! Both paths end in [`calibration::offline::calibrate_offline`]: with
//! `--sim` the procedure's located tips are calibrated once more that way
//! and the camera file rewritten, so both files carry the learned robot
//! error in their covariances.

pub mod supervisor;
pub mod workcell;

use calibration::experiment::{self, ScaledModel};
use calibration::hyper::{CandidateSummary, Estimate, HyperConfig, ModelChoice, prior_rms};
use calibration::observations::ObservationsFile;
use calibration::offline::{OfflineConfig, OfflineResult, calibrate_offline};
use calibration::pipeline::{Calibration, CalibrationData};
use calibration::procedure::{ProcedureConfig, RoundReport};
use calibration::robust::{GateConfig, Rejection};
use calibration::sim::{SimConfig, SimScene};
use calibration::sim_workcell::SimWorkcell;
use calibration::{LmConfig, WorldPointModel};
use serde::Serialize;
use std::path::{Path, PathBuf};
use supervisor::{CalibrateActions, Outcome, Progress};
use vision::camera::{CameraEntry, CameraFile};

/// Command-line arguments of `rig calibrate`.
#[derive(clap::Args, Clone, Debug)]
pub struct CalibrateArgs {
    /// Calibrate the simulated workcell.
    #[arg(long, conflicts_with = "observations")]
    pub sim: bool,
    /// Number of calibration points the arm visits (simulation).
    #[arg(long, default_value_t = 80)]
    pub points: usize,
    /// Seed of the simulated workcell.
    #[arg(long, default_value_t = 4)]
    pub seed: u64,
    /// Recorded observations (JSON) to calibrate from.
    #[arg(long, value_name = "FILE.json")]
    pub observations: Option<PathBuf>,
    /// World-point error model; `auto` picks by evidence.
    #[arg(long, value_enum, default_value_t = ModelArg::Auto)]
    pub model: ModelArg,
    /// The robot's RMS tip error, millimetres (learned when not given).
    #[arg(long, value_name = "MM")]
    pub robot_sigma: Option<f64>,
    /// Coherence length of the correlated model, metres (learned when not given).
    #[arg(long, value_name = "METRES")]
    pub coherence: Option<f64>,
    /// Do not reject outliers.
    #[arg(long)]
    pub no_gate: bool,
    /// The camera file to write.
    #[arg(long, value_name = "cameras.toml")]
    pub out: PathBuf,
    /// Directory for the report files.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
}

/// `--model`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ModelArg {
    /// Fit all three and keep the one the evidence favours.
    #[default]
    Auto,
    /// The robot's points are exact.
    Fixed,
    /// Independent errors per point.
    Uncorrelated,
    /// Errors correlated over the coherence length.
    Correlated,
}

impl From<ModelArg> for ModelChoice {
    fn from(m: ModelArg) -> Self {
        match m {
            ModelArg::Auto => ModelChoice::Auto,
            ModelArg::Fixed => ModelChoice::Fixed,
            ModelArg::Uncorrelated => ModelChoice::Uncorrelated,
            ModelArg::Correlated => ModelChoice::Correlated,
        }
    }
}

/// The learned (or given) world-error hyperparameters, for the summary.
#[derive(Clone, Debug, Serialize)]
pub struct WorldErrorSummary {
    /// Why this model.
    pub reason: String,
    /// The robot's RMS tip error, metres.
    pub robot_rms: Option<Estimate>,
    /// Coherence length, metres.
    pub coherence: Option<Estimate>,
    pub candidates: Vec<CandidateSummary>,
}

/// One camera's result.
#[derive(Clone, Debug, Serialize)]
pub struct CameraSummary {
    pub name: String,
    /// `[fx, fy, u0, v0]`.
    pub intrinsics: [f64; 4],
    /// Their standard deviations.
    pub sigma: [f64; 4],
}

/// What `rig calibrate` did.
#[derive(Clone, Debug, Serialize)]
pub struct CalibrationSummary {
    pub model: String,
    pub cameras: Vec<CameraSummary>,
    pub points: usize,
    pub observations: usize,
    pub rms_reprojection: f64,
    pub lm_iterations: usize,
    pub termination: String,
    /// Rounds of the procedure (simulation only).
    pub rounds: Vec<RoundReport>,
    /// Whether the procedure reached a stable calibration (simulation only).
    pub stable: Option<bool>,
    pub camera_file: PathBuf,
    pub report_files: Vec<PathBuf>,
    pub world_error: Option<WorldErrorSummary>,
    /// Observations the gate rejected.
    pub rejected: Vec<Rejection>,
    pub warnings: Vec<String>,
}

/// `value (-a/+b)` of an estimate in `unit`, scaled by `factor`.
fn show_estimate(e: &Estimate, factor: f64, unit: &str) -> String {
    match e.ln_sigma {
        None => format!("{:.3} {unit} (given)", e.value * factor),
        Some(s) if s.is_finite() => {
            let (lo, hi) = e.interval();
            format!(
                "{:.3} {unit} (1-sigma {:.3} to {:.3})",
                e.value * factor,
                lo * factor,
                hi * factor
            )
        }
        Some(_) => format!(
            "{:.3} {unit} (not determined by the data)",
            e.value * factor
        ),
    }
}

impl std::fmt::Display for CalibrationSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "calibrated {} cameras from {} points ({} observations), {} model: RMS reprojection {:.3} px, {} LM iterations ({})",
            self.cameras.len(),
            self.points,
            self.observations,
            self.model,
            self.rms_reprojection,
            self.lm_iterations,
            self.termination
        )?;
        for c in &self.cameras {
            writeln!(
                f,
                "  {}: fx {:.1} +/- {:.1}  fy {:.1} +/- {:.1}  u0 {:.1} +/- {:.1}  v0 {:.1} +/- {:.1}",
                c.name,
                c.intrinsics[0],
                c.sigma[0],
                c.intrinsics[1],
                c.sigma[1],
                c.intrinsics[2],
                c.sigma[2],
                c.intrinsics[3],
                c.sigma[3]
            )?;
        }
        if let Some(w) = &self.world_error {
            writeln!(f, "model: {}", w.reason)?;
            if let Some(r) = &w.robot_rms {
                writeln!(f, "  robot RMS tip error {}", show_estimate(r, 1e3, "mm"))?;
            }
            if let Some(c) = &w.coherence {
                writeln!(f, "  coherence length {}", show_estimate(c, 1.0, "m"))?;
            }
        }
        if !self.rejected.is_empty() {
            writeln!(f, "rejected {} observations:", self.rejected.len())?;
            for r in &self.rejected {
                writeln!(
                    f,
                    "  point {} camera {}: residual {:.2} px (observation {})",
                    r.point, r.camera, r.residual, r.observation
                )?;
            }
        }
        for w in &self.warnings {
            writeln!(f, "{w}")?;
        }
        write!(f, "camera file: {}", self.camera_file.display())
    }
}

/// The offline settings for the arguments.
pub fn offline_config(args: &CalibrateArgs) -> Result<OfflineConfig, String> {
    let positive = |v: Option<f64>, flag: &str, unit: &str| match v {
        Some(x) if !(x > 0.0 && x.is_finite()) => Err(format!(
            "{flag} must be a positive number of {unit}, got {x}"
        )),
        _ => Ok(()),
    };
    positive(args.robot_sigma, "--robot-sigma", "millimetres")?;
    positive(args.coherence, "--coherence", "metres")?;
    if args.model == ModelArg::Fixed && (args.robot_sigma.is_some() || args.coherence.is_some()) {
        return Err(
            "--model fixed takes the robot's points as exact: drop --robot-sigma and --coherence"
                .into(),
        );
    }
    Ok(OfflineConfig {
        choice: args.model.into(),
        hyper: HyperConfig {
            coherence: args.coherence,
            ..HyperConfig::default()
        },
        gate: (!args.no_gate).then(GateConfig::default),
    })
}

/// `--robot-sigma` as a scale of the data's kinematic prior.
fn with_robot_sigma(
    mut config: OfflineConfig,
    args: &CalibrateArgs,
    data: &CalibrationData,
) -> OfflineConfig {
    if let Some(mm) = args.robot_sigma {
        config.hyper.scale = Some(mm * 1e-3 / prior_rms(&data.world_blocks).max(1e-12));
    }
    config
}

/// The world-point model the live procedure runs with (it has no search).
fn procedure_model(args: &CalibrateArgs) -> WorldPointModel {
    match args.model {
        ModelArg::Fixed => WorldPointModel::Fixed,
        ModelArg::Uncorrelated => WorldPointModel::Uncorrelated,
        ModelArg::Auto | ModelArg::Correlated => WorldPointModel::Correlated {
            coherence_length: args
                .coherence
                .unwrap_or(calibration::world_model::THESIS_COHERENCE_LENGTH),
        },
    }
}

fn camera_file(cal: &Calibration, sizes: &[(String, u32, u32)]) -> CameraFile {
    let camera = cal
        .bundle
        .cameras
        .iter()
        .zip(&cal.bundle.camera_covariances)
        .zip(sizes)
        .map(|((c, cov), (name, w, h))| {
            CameraEntry::new(name.clone(), *w, *h, &vision::Camera::from_params(c))
                .with_covariance(cov)
        })
        .collect();
    CameraFile { camera }
}

fn summarise(cal: &Calibration, names: &[(String, u32, u32)], out: &Path) -> CalibrationSummary {
    let b = &cal.bundle;
    CalibrationSummary {
        model: b.model.name().into(),
        cameras: b
            .cameras
            .iter()
            .enumerate()
            .map(|(j, c)| CameraSummary {
                name: names
                    .get(j)
                    .map(|n| n.0.clone())
                    .unwrap_or_else(|| format!("cam{j}")),
                intrinsics: [c[0], c[1], c[2], c[3]],
                sigma: std::array::from_fn(|k| b.camera_sigma(j, k)),
            })
            .collect(),
        points: b.points.len(),
        observations: 0,
        rms_reprojection: b.rms_reprojection,
        lm_iterations: b.report.iterations,
        termination: format!("{:?}", b.report.termination),
        rounds: Vec::new(),
        stable: None,
        camera_file: out.to_path_buf(),
        report_files: Vec::new(),
        world_error: None,
        rejected: Vec::new(),
        warnings: Vec::new(),
    }
}

/// Fill in what the offline calibration learned and rejected.
fn add_offline(summary: &mut CalibrationSummary, off: &OfflineResult) {
    let chosen = &off.selection.chosen;
    summary.world_error = Some(WorldErrorSummary {
        reason: off.selection.reason.clone(),
        robot_rms: chosen.robot_rms,
        coherence: chosen.coherence,
        candidates: off.selection.candidates.clone(),
    });
    summary.rejected = off.gate.rejected.clone();
    summary.warnings.extend(off.gate.warning());
}

/// The report's three models: the thesis's, each with the hyperparameters
/// this run learned for it where it fitted that model (so Table 4.1 and the
/// figures show the models as calibrated, not the raw kinematic prior).
fn report_models(candidates: &[CandidateSummary]) -> Vec<ScaledModel> {
    experiment::thesis_scaled_models()
        .into_iter()
        .map(|m| {
            let Some(c) = candidates.iter().find(|c| c.model == m.model.name()) else {
                return m;
            };
            let scale = c.scale.map_or(m.scale, |e| e.value);
            let model = match (m.model, c.coherence) {
                (WorldPointModel::Correlated { .. }, Some(e)) => WorldPointModel::Correlated {
                    coherence_length: e.value,
                },
                (model, _) => model,
            };
            ScaledModel { model, scale }
        })
        .collect()
}

#[derive(Serialize)]
struct CalibrationJson<'a> {
    summary: &'a CalibrationSummary,
    lm: &'a calibration::LmReport,
}

/// The most workcell replies one simulated run may take (80 points, a few
/// rounds, two replies per point: far below this).
const MAX_SUPERVISOR_EVENTS: usize = 100_000;

/// One line per supervisor progress report, on stderr.
fn show_progress(p: &Progress) {
    match p {
        Progress::Round(r) => eprintln!(
            "round {}: {} of {} tips accepted ({} gated out, {} not found); fx {:?}; RMS {:.3} px",
            r.round,
            r.accepted,
            r.attempted,
            r.gated_out,
            r.failed,
            r.focal.iter().map(|f| f[0].round()).collect::<Vec<_>>(),
            r.rms_reprojection
        ),
        Progress::Written(path) => eprintln!("camera file written: {}", path.display()),
        Progress::Failed(why) => eprintln!("calibration failed: {why}"),
    }
}

/// Run `rig calibrate`.
pub fn run(args: &CalibrateArgs) -> Result<CalibrationSummary, String> {
    let offline = offline_config(args)?;
    let lm = LmConfig::default();
    let (data, sizes, rounds, stable, scene) = if args.sim {
        if args.points < 6 {
            return Err(format!("--points must be at least 6, got {}", args.points));
        }
        let config = SimConfig {
            seed: args.seed,
            points: args.points,
            cube_points: (args.points / 3).min(27),
            ..SimConfig::default()
        };
        let scene = SimScene::thesis(config);
        let procedure = ProcedureConfig {
            model: procedure_model(args),
            lm,
            seed: args.seed,
            ..ProcedureConfig::default()
        };
        let workcell = SimWorkcell::new(scene.clone(), &procedure);
        let actions = CalibrateActions::new(
            Box::new(workcell),
            procedure,
            args.out.clone(),
            Box::new(show_progress),
        );
        let mut machine = actions.machine();
        let result = match supervisor::run(&mut machine, &mut (), MAX_SUPERVISOR_EVENTS) {
            Outcome::Calibrated(result) => *result,
            Outcome::Failed(message) => return Err(format!("calibration failed: {message}")),
        };
        let sizes: Vec<(String, u32, u32)> = machine
            .actions()
            .cameras()
            .iter()
            .map(|c| (c.name.clone(), c.width, c.height))
            .collect();
        (
            result.data,
            sizes,
            result.rounds,
            Some(result.stable),
            Some(scene),
        )
    } else {
        let path = args
            .observations
            .as_ref()
            .ok_or("give --sim or --observations FILE.json")?;
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let file =
            ObservationsFile::parse(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        let data = file
            .to_data()
            .map_err(|e| format!("{}: {e}", path.display()))?;
        let sizes = file
            .cameras
            .iter()
            .map(|c| (c.name.clone(), c.width, c.height))
            .collect();
        (data, sizes, Vec::new(), None, None)
    };
    let off = calibrate_offline(&data, &with_robot_sigma(offline, args, &data))
        .map_err(|e| e.to_string())?;
    let cal = &off.calibration;
    if let Some(parent) = args.out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .map_err(|e| format!("cannot create {}: {e}", parent.display()))?;
    }
    camera_file(cal, &sizes)
        .save(&args.out)
        .map_err(|e| e.to_string())?;
    let mut summary = summarise(cal, &sizes, &args.out);
    add_offline(&mut summary, &off);
    summary.observations = data.observations.len();
    summary.rounds = rounds;
    summary.stable = stable;
    if let Some(dir) = &args.report {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        if let Some(scene) = &scene {
            let counts: Vec<usize> = (10..=scene.points.len()).step_by(5).collect();
            let models = report_models(&off.selection.candidates);
            let rep = experiment::run_models(scene, &data.observations, &counts, 0, &lm, &models)
                .map_err(|e| e.to_string())?;
            summary.report_files = calibration::figures::write_experiment(dir, &rep)?;
        }
        let json = dir.join("calibration.json");
        summary.report_files.push(json.clone());
        let text = serde_json::to_string_pretty(&CalibrationJson {
            summary: &summary,
            lm: &cal.bundle.report,
        })
        .map_err(|e| e.to_string())?;
        std::fs::write(&json, text).map_err(|e| format!("cannot write {}: {e}", json.display()))?;
    }
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(model: ModelArg, robot_sigma: Option<f64>, coherence: Option<f64>) -> CalibrateArgs {
        CalibrateArgs {
            sim: false,
            points: 80,
            seed: 4,
            observations: None,
            model,
            robot_sigma,
            coherence,
            no_gate: false,
            out: PathBuf::from("cameras.toml"),
            report: None,
        }
    }

    #[test]
    fn hyperparameter_flags_are_checked_and_passed_on() {
        let c = offline_config(&args(ModelArg::Correlated, None, Some(0.3))).unwrap();
        assert_eq!(c.choice, ModelChoice::Correlated);
        assert_eq!(c.hyper.coherence, Some(0.3));
        assert!(c.gate.is_some());
        let e = offline_config(&args(ModelArg::Auto, None, Some(-1.0))).unwrap_err();
        assert!(e.contains("--coherence") && e.contains("-1"), "{e}");
        let e = offline_config(&args(ModelArg::Auto, Some(0.0), None)).unwrap_err();
        assert!(e.contains("--robot-sigma"), "{e}");
        let e = offline_config(&args(ModelArg::Fixed, Some(2.0), None)).unwrap_err();
        assert!(e.contains("fixed"), "{e}");
        assert_eq!(ModelChoice::from(ModelArg::default()), ModelChoice::Auto);
    }

    #[test]
    fn the_report_shows_the_models_with_their_learned_hyperparameters() {
        let learned = |v: f64| {
            Some(Estimate {
                value: v,
                ln_sigma: Some(0.1),
            })
        };
        let candidates = vec![
            CandidateSummary {
                model: "uncorrelated".into(),
                scale: learned(0.4),
                coherence: None,
                robot_rms_m: None,
                ln_evidence: 0.0,
                ln_model_evidence: 0.0,
            },
            CandidateSummary {
                model: "correlated".into(),
                scale: learned(2.5),
                coherence: learned(1.2),
                robot_rms_m: None,
                ln_evidence: 0.0,
                ln_model_evidence: 0.0,
            },
        ];
        let m = report_models(&candidates);
        assert_eq!(m.len(), 3);
        assert_eq!(m[0].model, WorldPointModel::Fixed);
        assert_eq!(m[1].scale, 0.4);
        assert_eq!(m[2].scale, 2.5);
        assert_eq!(
            m[2].model,
            WorldPointModel::Correlated {
                coherence_length: 1.2
            }
        );
        // A model this run did not fit keeps the kinematic prior.
        let m = report_models(&candidates[..1]);
        assert_eq!(m[2].scale, 1.0);
        assert_eq!(m[2].model, WorldPointModel::correlated());
    }
}

#[cfg(test)]
mod offline_tests {
    use super::*;
    use calibration::observations::{CameraInfo, ObservationsFile, PointRecord};
    use calibration::sim::{SimConfig, SimScene};

    #[test]
    fn offline_calibration_writes_a_camera_file_that_vision_reads() {
        let scene = SimScene::thesis(SimConfig {
            points: 20,
            cube_points: 0,
            // An accurate arm: this checks the file path, not the models.
            robot: calibration::sim_robot::RobotErrorSpec {
                rms: 0.5e-3,
                coherence: 0.5,
            },
            ..SimConfig::default()
        });
        let obs = scene.synthetic_observations(0.1, 3);
        let file = ObservationsFile {
            cameras: (0..3)
                .map(|j| CameraInfo {
                    name: format!("cam{j}"),
                    width: 768,
                    height: 576,
                })
                .collect(),
            image_sigma: Some(0.1),
            tool_offset: Some(scene.config.tool_offset),
            points: scene
                .points
                .iter()
                .enumerate()
                .map(|(i, p)| PointRecord {
                    joints: Some(std::array::from_fn(|k| p.joints[k])),
                    world: None,
                    world_sigma: None,
                    covariance: None,
                    images: (0..3)
                        .map(|j| {
                            obs.iter()
                                .find(|o| o.point == i && o.camera == j)
                                .map(|o| o.pixel)
                        })
                        .collect(),
                })
                .collect(),
        };
        let dir = std::env::temp_dir().join(format!("rig-calibrate-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let input = dir.join("observations.json");
        std::fs::write(&input, serde_json::to_string(&file).unwrap()).unwrap();
        let args = CalibrateArgs {
            sim: false,
            points: 80,
            seed: 4,
            observations: Some(input),
            model: ModelArg::Auto,
            robot_sigma: None,
            coherence: None,
            no_gate: false,
            out: dir.join("cameras.toml"),
            report: Some(dir.join("report")),
        };
        let summary = run(&args).unwrap();
        assert_eq!(summary.cameras.len(), 3);
        assert_eq!(summary.observations, 60);
        let loaded = CameraFile::load(&args.out).unwrap();
        assert_eq!(loaded.camera.len(), 3);
        for (entry, truth) in loaded.camera.iter().zip(scene.true_cameras()) {
            assert!(
                ((entry.fx - truth[0]) / truth[0]).abs() < 0.03,
                "{} vs {}",
                entry.fx,
                truth[0]
            );
            assert!(entry.covariance_matrix().is_some());
        }
        assert!(dir.join("report/calibration.json").exists());
        assert!(summary.to_string().contains("cam0: fx"));
        let missing = CalibrateArgs {
            observations: Some(dir.join("nope.json")),
            ..args.clone()
        };
        assert!(run(&missing).unwrap_err().contains("nope.json"));
        std::fs::remove_dir_all(&dir).ok();
    }
}
