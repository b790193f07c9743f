//! The `rig calibrate` command: the cameras calibrated by the slave arm
//! (thesis chapter 4, Figure 4.9).
//!
//! ```text
//! rig calibrate --sim [--points N] [--seed S] --out cameras.toml [--report DIR]
//! rig calibrate --observations FILE.json --out cameras.toml [--report DIR]
//!               [--model fixed|uncorrelated|correlated] [--coherence METRES]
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
//! - `--model`: the world-point error model (default correlated, coherence
//!   `--coherence`, default 0.5 m).

pub mod supervisor;
pub mod workcell;

use calibration::experiment;
use calibration::observations::ObservationsFile;
use calibration::pipeline::{Calibration, calibrate};
use calibration::procedure::{ProcedureConfig, RoundReport};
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
    /// World-point error model: fixed, uncorrelated or correlated.
    #[arg(long, default_value = "correlated")]
    pub model: String,
    /// Coherence length of the correlated model, metres.
    #[arg(long, default_value_t = 0.5)]
    pub coherence: f64,
    /// The camera file to write.
    #[arg(long, value_name = "cameras.toml")]
    pub out: PathBuf,
    /// Directory for the report files.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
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
        write!(f, "camera file: {}", self.camera_file.display())
    }
}

/// Parse `--model`.
pub fn parse_model(name: &str, coherence: f64) -> Result<WorldPointModel, String> {
    match name {
        "fixed" => Ok(WorldPointModel::Fixed),
        "uncorrelated" => Ok(WorldPointModel::Uncorrelated),
        "correlated" if coherence > 0.0 && coherence.is_finite() => {
            Ok(WorldPointModel::Correlated {
                coherence_length: coherence,
            })
        }
        "correlated" => Err(format!(
            "--coherence must be a positive length in metres, got {coherence}"
        )),
        other => Err(format!(
            "unknown --model `{other}`: expected fixed, uncorrelated or correlated"
        )),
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

fn summarise(
    cal: &Calibration,
    names: &[(String, u32, u32)],
    model: WorldPointModel,
    out: &Path,
) -> CalibrationSummary {
    let b = &cal.bundle;
    CalibrationSummary {
        model: model.name().into(),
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
    }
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
    let model = parse_model(&args.model, args.coherence)?;
    let lm = LmConfig::default();
    let (cal, sizes, observations, rounds, stable, scene) = if args.sim {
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
            model,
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
        let n_obs = result.data.observations.len();
        (
            result.calibration,
            sizes,
            n_obs,
            result.rounds,
            Some(result.stable),
            Some((scene, result.data)),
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
        let cal = calibrate(&data, model, &lm).map_err(|e| e.to_string())?;
        let sizes = file
            .cameras
            .iter()
            .map(|c| (c.name.clone(), c.width, c.height))
            .collect();
        (cal, sizes, data.observations.len(), Vec::new(), None, None)
    };
    if !args.sim {
        // The supervisor wrote the simulated run's file itself.
        if let Some(parent) = args.out.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent)
                .map_err(|e| format!("cannot create {}: {e}", parent.display()))?;
        }
        camera_file(&cal, &sizes)
            .save(&args.out)
            .map_err(|e| e.to_string())?;
    }
    let mut summary = summarise(&cal, &sizes, model, &args.out);
    summary.observations = observations;
    summary.rounds = rounds;
    summary.stable = stable;
    if let Some(dir) = &args.report {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        if let Some((scene, data)) = &scene {
            let counts: Vec<usize> = (10..=scene.points.len()).step_by(5).collect();
            let rep = experiment::run(scene, &data.observations, &counts, 0, &lm)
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

    #[test]
    fn model_names_parse_and_bad_ones_are_explained() {
        assert_eq!(parse_model("fixed", 0.5), Ok(WorldPointModel::Fixed));
        assert_eq!(
            parse_model("correlated", 0.3),
            Ok(WorldPointModel::Correlated {
                coherence_length: 0.3
            })
        );
        assert!(
            parse_model("correlated", -1.0)
                .unwrap_err()
                .contains("--coherence")
        );
        assert!(parse_model("fancy", 0.5).unwrap_err().contains("fancy"));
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
            model: "correlated".into(),
            coherence: 0.5,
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
