//! The visual tracker: the offline `rig track` command.
//!
//! ```text
//! rig track --model FILE.cao [--model FILE.cao ...] --cameras FILE.toml --images DIR
//!           --init "tx ty tz qx qy qz qw" [--init ...] --out FILE.tum [--report FILE.json]
//!           [--overlay DIR] [--time rate|names] [--quiet]
//! ```
//!
//! Poses, in and out, are **object→world**: `X_world = R X_object + t`,
//! written `tx ty tz qx qy qz qw` (metres, unit quaternion, scalar last).
//!
//! - `--model`: ViSP `.cao` models, one per tracked object (e.g. the peg and
//!   the hole), tracked together; each object's faces hide the others'
//!   control points.
//! - `--cameras`: the camera file of [`vision::camera::file`] (one
//!   `[[camera]]` table per camera; fx, fy, u0, v0, angle-axis world→camera
//!   rotation, world origin in the camera frame).
//! - `--images`: with one camera, the PNG/PGM images in `DIR` sorted by file
//!   name; with several, `DIR/cam0`, `DIR/cam1`, ... (in camera-file order),
//!   each sorted by name, the k-th file of every folder forming frame set k.
//!   All folders must hold the same number of images.
//! - `--init`: the initial object→world pose of each model, in model order,
//!   as `tx ty tz qx qy qz qw` (metres, unit quaternion); negative numbers
//!   are fine (`--init "-0.1 0.2 0.6 0 0 0 1"`). One per model is required.
//! - `--out`: the trajectory in TUM format, one line per frame:
//!   `t tx ty tz qx qy qz qw`, `t` in seconds (`--time rate`: frame `k` at
//!   `k / --fps`; `--time names`: each frame's image file name, read as a
//!   number of seconds, as TUM sequences name them). With several models,
//!   one such 8-column file per object, named after `FILE`'s stem and the
//!   object (`run.tum` → `run.peg.tum`, `run.hole.tum`). The pose written
//!   is the tracker's iterated pose.
//! - `--overlay DIR`: per frame and camera a PNG with every model drawn at
//!   its estimate (coloured by its lock state), the control points and the
//!   edges they found ([`overlay`]).
//! - a progress bar on stderr when it is a terminal, else a plain line every
//!   few seconds (`--quiet`: neither), as every run of the rig shows it
//!   ([`crate::run::terminal::RunProgress`]), with each object's lock state.
//!
//! Refused with a message naming the file: images whose size differs from
//! the camera file's, fewer `--init` poses than models, a `.cao` model with
//! no faces, and a spacing that would put more than
//! [`tracking::tracker::MAX_CONTROL_POINTS`] control points on a model.
//! - `--report`: JSON with one entry per frame ([`tracking::report::FrameReport`]:
//!   stage timings in microseconds, per object and iteration the counts of
//!   visible control points, found edges, line and pose inliers, residuals).
//!
//! - `--camera-states 0,2`: estimate these cameras' parameters (indices in
//!   camera-file order) in the filter as well (thesis section 5.3.4,
//!   [`tracking::camera_states`]): for cameras that were nudged or
//!   calibrated badly; the camera file's values are the starting point.
//!   Name only the suspect cameras: the others fix the common frame.
//!
//! ```text
//! rig track --experiments DIR
//! ```
//!
//! runs the synthetic experiments of thesis section 5.3 on the rendered
//! three-camera rig and writes Figures 5.4 (one camera against three, error
//! along the optic axis) and 5.6 (convergence with and without the robust
//! stages) as `figure_5_4.png` and `figure_5_6.png`, with their data as JSON
//! ([`tracking::figures`]). It needs none of the other arguments; its summary
//! lists the files (`figures`) and headline numbers. It takes a few seconds
//! with an optimised build.
//!
//! [`run`] returns a [`TrackSummary`]; the binary prints it.

use crate::run::terminal::RunProgress;
use clap::Args;
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

pub mod overlay;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::PathBuf;
use tracking::edge_search::GrayView;
use tracking::report::FrameReport;
use tracking::tracker::{Tracker, TrackerConfig};
use vision::camera::CameraFile;
use vision::source::FrameSource;
use vision::source::sequence::ImageSequence;

/// Arguments of `rig track`.
#[derive(Args, Clone, Debug, PartialEq)]
pub struct TrackArgs {
    /// A ViSP `.cao` model to track (repeat for several objects).
    #[arg(
        long = "model",
        value_name = "FILE.cao",
        required_unless_present = "experiments"
    )]
    pub models: Vec<PathBuf>,
    /// The calibrated cameras (TOML camera file).
    #[arg(
        long,
        value_name = "FILE.toml",
        required_unless_present = "experiments"
    )]
    pub cameras: Option<PathBuf>,
    /// The images: files in DIR (one camera) or DIR/cam0, DIR/cam1, ...
    #[arg(long, value_name = "DIR", required_unless_present = "experiments")]
    pub images: Option<PathBuf>,
    /// Initial object→world pose "tx ty tz qx qy qz qw" of each model, in
    /// model order (X_world = R X_object + t; metres, unit quaternion,
    /// scalar last; negative numbers are fine). One per model.
    #[arg(long = "init", value_name = "POSE", allow_hyphen_values = true)]
    pub init: Vec<String>,
    /// Output trajectory, TUM format: "t tx ty tz qx qy qz qw" per frame, the
    /// object→world pose, t in seconds. With several models one file per
    /// object: FILE's stem, a dot and the object's name.
    #[arg(long, value_name = "FILE.tum", required_unless_present = "experiments")]
    pub out: Option<PathBuf>,
    /// Write PNGs into DIR: each model drawn at its estimate, its control
    /// points and the edges they found.
    #[arg(long, value_name = "DIR")]
    pub overlay: Option<PathBuf>,
    /// Time of each TUM line: `rate` (frame k at k / --fps s) or `names`
    /// (the image file name is the time in seconds).
    #[arg(long, value_enum, default_value_t = TimeSource::Rate)]
    pub time: TimeSource,
    /// No progress bar or progress lines.
    #[arg(long)]
    pub quiet: bool,
    /// Optional per-frame report (JSON).
    #[arg(long, value_name = "FILE.json")]
    pub report: Option<PathBuf>,
    /// Control-point spacing along model edges, metres.
    #[arg(long, default_value_t = 0.01)]
    pub spacing: f64,
    /// Frame rate of the sequence, frames per second (sets the filter's time step).
    #[arg(long, default_value_t = 25.0)]
    pub fps: f64,
    /// Estimate these cameras' parameters in the filter too (section 5.3.4),
    /// e.g. `--camera-states 0` or `0,2`.
    #[arg(long, value_name = "CAMERAS", value_delimiter = ',')]
    pub camera_states: Vec<usize>,
    /// Instead of tracking: write the thesis's Figures 5.4 and 5.6 from the
    /// synthetic experiments into DIR.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["models", "images", "out"])]
    pub experiments: Option<PathBuf>,
}

/// Where the TUM times come from.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TimeSource {
    /// Frame `k` at `k / fps` seconds.
    #[default]
    Rate,
    /// The first camera's image file name (its stem) read as seconds.
    Names,
}

/// What a `rig track` run did.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrackSummary {
    /// Frame sets processed.
    pub frames: usize,
    /// Cameras used.
    pub cameras: usize,
    /// Per object: its model file and the number of frames it was tracked in.
    pub objects: Vec<ObjectSummary>,
    /// Mean cycle time, milliseconds.
    pub mean_ms: f64,
    /// Median cycle time, milliseconds.
    pub median_ms: f64,
    /// Longest cycle, milliseconds.
    pub max_ms: f64,
    /// With `--experiments`: the figure files written and their headline
    /// numbers.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub figures: Option<tracking::figures::FiguresWritten>,
}

/// One object of a [`TrackSummary`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ObjectSummary {
    /// The model file.
    pub model: String,
    /// Frames in which the object was tracked (not coasting on the prediction).
    pub tracked_frames: usize,
    /// Final pose `[tx ty tz qx qy qz qw]`.
    pub final_pose: [f64; 7],
}

impl std::fmt::Display for TrackSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "tracked {} frames from {} camera(s): {:.3} ms mean, {:.3} ms median, {:.3} ms max per frame",
            self.frames, self.cameras, self.mean_ms, self.median_ms, self.max_ms
        )?;
        if let Some(fig) = &self.figures {
            for file in &fig.files {
                writeln!(f, "  wrote {}", file.display())?;
            }
        }
        for o in &self.objects {
            writeln!(
                f,
                "  {}: tracked in {}/{} frames",
                o.model, o.tracked_frames, self.frames
            )?;
        }
        Ok(())
    }
}

/// Parse `"tx ty tz qx qy qz qw"` into a pose; the quaternion is normalised.
pub fn parse_pose(text: &str) -> Result<Isometry3<f64>, String> {
    let values: Vec<f64> = text
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<f64>()
                .map_err(|_| format!("pose {text:?}: {s:?} is not a number"))
        })
        .collect::<Result<_, _>>()?;
    if values.len() != 7 {
        return Err(format!(
            "pose {text:?}: expected 7 numbers \"tx ty tz qx qy qz qw\", got {}",
            values.len()
        ));
    }
    let q = Quaternion::new(values[6], values[3], values[4], values[5]);
    if values.iter().any(|v| !v.is_finite()) || q.norm() <= 1e-9 {
        return Err(format!(
            "pose {text:?}: the quaternion must be finite and non-zero"
        ));
    }
    Ok(Isometry3::from_parts(
        Translation3::new(values[0], values[1], values[2]),
        UnitQuaternion::from_quaternion(q),
    ))
}

/// The TUM text of object `index` over a run: a `#` header, then one
/// 8-column line `t tx ty tz qx qy qz qw` per frame, `times[k]` the time of
/// frame `k` in seconds.
pub fn tum_text(
    model: &std::path::Path,
    index: usize,
    frames: &[FrameReport],
    times: &[f64],
) -> String {
    let mut s = format!(
        "# {}: object->world pose (X_world = R X_object + t), t in seconds\n\
         # timestamp tx ty tz qx qy qz qw\n",
        model.display()
    );
    for (f, t) in frames.iter().zip(times) {
        let Some(o) = f.objects.get(index) else {
            continue;
        };
        let _ = write!(s, "{t:.6}");
        for v in o.pose {
            let _ = write!(s, " {v:.9}");
        }
        s.push('\n');
    }
    s
}

/// The TUM file of each object: `out` itself for one object, else `out`'s
/// stem, a dot and the object's name (made unique by its index).
pub fn tum_paths(out: &std::path::Path, names: &[String]) -> Vec<PathBuf> {
    if names.len() <= 1 {
        return vec![out.to_path_buf()];
    }
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "track".into());
    let ext = out
        .extension()
        .map(|e| e.to_string_lossy().into_owned())
        .unwrap_or_else(|| "tum".into());
    names
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let unique = names.iter().filter(|m| *m == n).count() == 1;
            let name = if unique { n.clone() } else { format!("{n}{i}") };
            out.with_file_name(format!("{stem}.{name}.{ext}"))
        })
        .collect()
}

/// The time of a frame from its first image's file name, in seconds.
fn time_from_name(path: &std::path::Path) -> Result<f64, String> {
    path.file_stem()
        .and_then(|s| s.to_str())
        .and_then(|s| s.parse::<f64>().ok())
        .filter(|t| t.is_finite())
        .ok_or_else(|| {
            format!(
                "--time names: image file {} is not named by its time in seconds",
                path.display()
            )
        })
}

/// Run `rig track` (module docs).
pub fn run(args: &TrackArgs) -> Result<TrackSummary, String> {
    if let Some(dir) = &args.experiments {
        return run_experiments(dir);
    }
    let missing = |what: &str| format!("rig track needs {what} (or --experiments DIR)");
    let cameras_path = args.cameras.as_ref().ok_or_else(|| missing("--cameras"))?;
    let images_path = args.images.as_ref().ok_or_else(|| missing("--images"))?;
    let out_path = args.out.as_ref().ok_or_else(|| missing("--out"))?;
    if args.models.is_empty() {
        return Err(missing("--model"));
    }
    let camera_file = CameraFile::load(cameras_path)
        .map_err(|e| format!("camera file {}: {e}", cameras_path.display()))?;
    let cameras = camera_file.cameras();
    if cameras.is_empty() {
        return Err(format!(
            "camera file {} lists no camera",
            cameras_path.display()
        ));
    }
    if let Some(c) = args.camera_states.iter().find(|&&c| c >= cameras.len()) {
        return Err(format!(
            "--camera-states names camera {c} but {} lists {}",
            cameras_path.display(),
            cameras.len()
        ));
    }
    if args.init.len() != args.models.len() {
        return Err(format!(
            "{} --init pose(s) given for {} model(s): give one object->world pose \
             \"tx ty tz qx qy qz qw\" per --model, in the same order",
            args.init.len(),
            args.models.len()
        ));
    }
    let positive = |v: f64| v.is_finite() && v > 0.0;
    if !positive(args.fps) || !positive(args.spacing) {
        return Err("--fps and --spacing must be positive".into());
    }
    let config = TrackerConfig {
        spacing: args.spacing,
        frame_interval: 1.0 / args.fps,
        camera_states: (!args.camera_states.is_empty()).then(|| {
            tracking::camera_states::CameraStateConfig {
                estimated: Some(args.camera_states.clone()),
                ..Default::default()
            }
        }),
        ..TrackerConfig::default()
    };
    let mut tracker = Tracker::new(cameras.clone(), config);
    let mut names = Vec::with_capacity(args.models.len());
    for (i, path) in args.models.iter().enumerate() {
        let model = vision::cao::load(path).map_err(|e| e.to_string())?;
        if model.faces.is_empty() {
            return Err(format!(
                "model {} has no faces: the tracker needs faces to tell which \
                 edges are visible",
                path.display()
            ));
        }
        let demand = tracking::tracker::control_point_demand(&model, args.spacing);
        if demand > tracking::tracker::MAX_CONTROL_POINTS as f64 {
            return Err(format!(
                "--spacing {} m would place about {demand:.3e} control points on {} \
                 (limit {}): use a larger spacing",
                args.spacing,
                path.display(),
                tracking::tracker::MAX_CONTROL_POINTS
            ));
        }
        let pose = parse_pose(&args.init[i])?;
        let name = path.file_stem().map(|s| s.to_string_lossy().into_owned());
        let name = name.unwrap_or_else(|| format!("object{i}"));
        names.push(name.clone());
        tracker.add_object(name, model, pose);
    }
    if let Some(dir) = &args.overlay {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    let mut sequence = ImageSequence::open(images_path)
        .map_err(|e| e.to_string())?
        .with_frame_rate(args.fps);
    if sequence.camera_count() != cameras.len() {
        return Err(format!(
            "{} holds images for {} camera(s) but {} lists {}",
            images_path.display(),
            sequence.camera_count(),
            cameras_path.display(),
            cameras.len()
        ));
    }
    let mut reports = Vec::with_capacity(sequence.len());
    let mut times = Vec::with_capacity(sequence.len());
    let mut progress = if args.quiet {
        RunProgress::Quiet
    } else {
        RunProgress::new(sequence.len() as u64, "frames")
    };
    loop {
        let k = reports.len();
        let time = match args.time {
            TimeSource::Rate => k as f64 / args.fps,
            TimeSource::Names => match sequence.frame_files(k) {
                Some(files) => time_from_name(files[0])?,
                None => 0.0,
            },
        };
        let Some(set) = sequence.next_frame().map_err(|e| e.to_string())? else {
            break;
        };
        for (c, (img, entry)) in set.images.iter().zip(&camera_file.camera).enumerate() {
            if (img.width(), img.height()) != (entry.width, entry.height) {
                let file = sequence
                    .frame_files(k)
                    .and_then(|f| f.get(c).map(|p| p.display().to_string()))
                    .unwrap_or_default();
                return Err(format!(
                    "image {file} is {}x{} but camera {c} ({}) in {} is {}x{}",
                    img.width(),
                    img.height(),
                    entry.name,
                    cameras_path.display(),
                    entry.width,
                    entry.height
                ));
            }
        }
        let views = GrayView::all(&set.images);
        let report = tracker
            .track(&views)
            .map_err(|e| format!("frame {}: {e}", set.seq))?;
        if let Some(dir) = &args.overlay {
            overlay::write_frame(dir, k, &tracker, &views)?;
        }
        progress.set(k as u64 + 1, || lock_states(&report));
        reports.push(report);
        times.push(time);
    }
    progress.finish();
    for (i, path) in tum_paths(out_path, &names).iter().enumerate() {
        std::fs::write(path, tum_text(&args.models[i], i, &reports, &times))
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    if let Some(path) = &args.report {
        let json = serde_json::to_string_pretty(&reports)
            .map_err(|e| format!("cannot encode the report: {e}"))?;
        std::fs::write(path, json).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    Ok(summarise(&args.models, cameras.len(), &reports))
}

/// `rig track --experiments DIR`: the thesis's Figures 5.4 and 5.6.
pub fn run_experiments(dir: &std::path::Path) -> Result<TrackSummary, String> {
    let figures =
        tracking::figures::write_thesis_figures(dir, &tracking::figures::FigureSettings::default())
            .map_err(|e| format!("experiments into {}: {e}", dir.display()))?;
    Ok(TrackSummary {
        frames: 0,
        cameras: 3,
        objects: Vec::new(),
        mean_ms: 0.0,
        median_ms: 0.0,
        max_ms: 0.0,
        figures: Some(figures),
    })
}

fn summarise(models: &[PathBuf], cameras: usize, reports: &[FrameReport]) -> TrackSummary {
    let mut ms: Vec<f64> = reports.iter().map(|r| r.times.total_us / 1000.0).collect();
    let mean_ms = if ms.is_empty() {
        0.0
    } else {
        ms.iter().sum::<f64>() / ms.len() as f64
    };
    ms.sort_by(f64::total_cmp);
    let objects = models
        .iter()
        .enumerate()
        .map(|(i, m)| ObjectSummary {
            model: m.display().to_string(),
            tracked_frames: reports
                .iter()
                .filter(|r| r.objects.get(i).is_some_and(|o| o.tracked))
                .count(),
            final_pose: reports
                .last()
                .and_then(|r| r.objects.get(i))
                .map_or([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0], |o| o.pose),
        })
        .collect();
    TrackSummary {
        frames: reports.len(),
        cameras,
        objects,
        mean_ms,
        median_ms: ms.get(ms.len() / 2).copied().unwrap_or(0.0),
        max_ms: ms.last().copied().unwrap_or(0.0),
        figures: None,
    }
}

#[cfg(test)]
mod tests;

pub mod supervisor;

/// `peg Locked, hole Degraded`.
fn lock_states(report: &FrameReport) -> String {
    report
        .objects
        .iter()
        .map(|o| {
            let s = match o.lock {
                tracking::lock::LockState::Locked => "Locked",
                tracking::lock::LockState::Degraded => "Degraded",
                tracking::lock::LockState::Lost => "Lost",
            };
            format!("{} {s}", o.name)
        })
        .collect::<Vec<_>>()
        .join(", ")
}
