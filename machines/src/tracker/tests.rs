use super::*;
use nalgebra::Vector3;
use std::path::Path;
use tracking::experiments::{HEIGHT, WIDTH, test_mesh, test_object, three_camera_rig};
use vision::camera::{CameraEntry, CameraFile};
use vision::render::{RenderConfig, Renderer, SceneObject};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rig-track-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const BOX_CAO: &str = "V1\n8\n-0.1 -0.06 -0.04\n0.1 -0.06 -0.04\n0.1 0.06 -0.04\n-0.1 0.06 -0.04\n\
-0.1 -0.06 0.04\n0.1 -0.06 0.04\n0.1 0.06 0.04\n-0.1 0.06 0.04\n0\n0\n6\n\
4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 2 3 7 6\n4 1 2 6 5\n4 0 4 7 3\n0\n0\n";

#[test]
fn poses_parse_and_errors_say_why() {
    let p = parse_pose("0.1 0.2 0.3 0 0 0 2").unwrap();
    assert_eq!(p.translation.vector, Vector3::new(0.1, 0.2, 0.3));
    assert!((p.rotation.angle()).abs() < 1e-12);
    assert!(
        parse_pose("1 2 3")
            .unwrap_err()
            .contains("expected 7 numbers")
    );
    assert!(parse_pose("1 2 3 0 0 x 1").unwrap_err().contains("\"x\""));
    assert!(
        parse_pose("0 0 0 0 0 0 0")
            .unwrap_err()
            .contains("non-zero")
    );
}

/// A three-camera sequence of the box at `poses` written into `dir`
/// (`DIR/camC/NAME.png`, frame `f` named `name(f)`), with its camera file
/// and model, and the arguments that track it from the first pose.
fn write_sequence(
    dir: &Path,
    poses: &[Isometry3<f64>],
    name: impl Fn(usize) -> String,
) -> TrackArgs {
    let rig = three_camera_rig();
    let model = test_object();
    let mut renderer = Renderer::new(RenderConfig::default());
    for c in 0..3 {
        std::fs::create_dir_all(dir.join(format!("cam{c}"))).unwrap();
    }
    for (f, pose) in poses.iter().enumerate() {
        let images = renderer.render_all(
            &rig,
            &[SceneObject::new(test_mesh(&model), *pose)],
            f as u64,
        );
        for (c, img) in images.iter().enumerate() {
            img.save(dir.join(format!("cam{c}/{}.png", name(f))))
                .unwrap();
        }
    }
    CameraFile {
        camera: rig
            .iter()
            .enumerate()
            .map(|(i, v)| CameraEntry::new(format!("cam{i}"), WIDTH, HEIGHT, &v.camera))
            .collect(),
    }
    .save(dir.join("cameras.toml"))
    .unwrap();
    std::fs::write(dir.join("box.cao"), BOX_CAO).unwrap();
    TrackArgs {
        models: vec![dir.join("box.cao")],
        cameras: Some(dir.join("cameras.toml")),
        images: Some(dir.to_path_buf()),
        init: vec![
            tracking::report::pose_array(&poses[0])
                .map(|v| v.to_string())
                .join(" "),
        ],
        out: Some(dir.join("out.tum")),
        report: None,
        spacing: 0.01,
        fps: 25.0,
        camera_states: vec![],
        experiments: None,
        overlay: None,
        time: TimeSource::Rate,
        quiet: true,
    }
}

/// Where the box sits in the sequences.
fn box_truth() -> Isometry3<f64> {
    Isometry3::new(Vector3::new(0.01, 0.0, -0.005), Vector3::new(0.1, 0.2, 0.3))
}

/// Four frames of the box at rest, named by time (100, 102, ...).
fn box_sequence(dir: &Path) -> TrackArgs {
    write_sequence(dir, &[box_truth(); 4], |f| format!("{}", 100 + 2 * f))
}

#[test]
fn overlay_pngs_one_tum_file_per_object_and_times_from_names() {
    let dir = scratch("overlay");
    let mut args = box_sequence(&dir);
    // The same box twice: two objects, two 8-column files.
    std::fs::copy(dir.join("box.cao"), dir.join("lid.cao")).unwrap();
    args.models.push(dir.join("lid.cao"));
    args.init.push(args.init[0].clone());
    args.overlay = Some(dir.join("overlay"));
    args.time = TimeSource::Names;
    run(&args).unwrap();
    for name in ["out.box.tum", "out.lid.tum"] {
        let tum = std::fs::read_to_string(dir.join(name)).unwrap();
        assert!(tum.contains("object->world"), "{tum}");
        let rows: Vec<Vec<f64>> = tum
            .lines()
            .filter(|l| !l.starts_with('#'))
            .map(|l| l.split(' ').map(|v| v.parse().unwrap()).collect())
            .collect();
        assert_eq!(rows.len(), 4);
        assert!(rows.iter().all(|r| r.len() == 8));
        assert_eq!(rows[3][0], 106.0, "time from the file name");
    }
    for c in 0..3 {
        let png = image::open(dir.join(format!("overlay/frame_00003_cam{c}.png"))).unwrap();
        assert_eq!((png.width(), png.height()), (WIDTH, HEIGHT));
        // Something coloured was drawn (the model, the control points).
        let rgb = png.to_rgb8();
        assert!(rgb.pixels().any(|p| p[0] != p[1] || p[1] != p[2]));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn refusals_say_what_and_where() {
    let dir = scratch("refuse");
    let good = box_sequence(&dir);
    // Fewer --init poses than models.
    let mut args = good.clone();
    args.init.clear();
    let err = run(&args).unwrap_err();
    assert!(
        err.contains("0 --init pose(s) given for 1 model(s)"),
        "{err}"
    );
    // A model without faces.
    std::fs::write(
        dir.join("wire.cao"),
        "V1\n2\n0 0 0\n0.1 0 0\n1\n0 1\n0\n0\n0\n0\n",
    )
    .unwrap();
    let mut args = good.clone();
    args.models = vec![dir.join("wire.cao")];
    let err = run(&args).unwrap_err();
    assert!(
        err.contains("wire.cao") && err.contains("no faces"),
        "{err}"
    );
    // A spacing that would place millions of control points.
    let mut args = good.clone();
    args.spacing = 1e-7;
    let err = run(&args).unwrap_err();
    assert!(
        err.contains("--spacing") && err.contains("box.cao"),
        "{err}"
    );
    // Images of another size than the camera file says.
    let mut file = CameraFile::load(dir.join("cameras.toml")).unwrap();
    file.camera[1].width = 800;
    file.save(dir.join("wrong.toml")).unwrap();
    let mut args = good;
    args.cameras = Some(dir.join("wrong.toml"));
    let err = run(&args).unwrap_err();
    assert!(
        err.contains("is 640x480 but camera 1") && err.contains("wrong.toml"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn init_takes_negative_numbers_and_help_states_the_convention() {
    use clap::{CommandFactory, Parser};
    let cli = Cli::try_parse_from([
        "track",
        "--model",
        "a.cao",
        "--cameras",
        "c.toml",
        "--images",
        "imgs",
        "--out",
        "o.tum",
        "--init",
        "-0.1 -0.2 0.6 0 0 -0.7071 0.7071",
    ])
    .unwrap();
    let pose = parse_pose(&cli.args.init[0]).unwrap();
    assert!((pose.translation.vector.x + 0.1).abs() < 1e-12);
    let help = Cli::command().render_long_help().to_string();
    assert!(help.contains("object→world"), "{help}");
    assert!(help.contains("X_world = R X_object + t"), "{help}");
}

#[test]
fn three_camera_sequence_is_tracked_to_a_tum_file() {
    let dir = scratch("three");
    let truth = box_truth();
    let poses: Vec<Isometry3<f64>> = (0..4)
        .map(|f| {
            Isometry3::from_parts(
                (truth.translation.vector + Vector3::new(0.002 * f as f64, 0.0, 0.0)).into(),
                truth.rotation,
            )
        })
        .collect();
    let mut args = write_sequence(&dir, &poses, |f| format!("frame_{f:03}"));
    args.report = Some(dir.join("report.json"));
    let summary = run(&args).unwrap();
    assert_eq!(summary.frames, 4);
    assert_eq!(summary.cameras, 3);
    assert_eq!(summary.objects[0].tracked_frames, 4);
    let tum = std::fs::read_to_string(dir.join("out.tum")).unwrap();
    let lines: Vec<&str> = tum.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(lines.len(), 4);
    let last: Vec<f64> = lines[3].split(' ').map(|v| v.parse().unwrap()).collect();
    assert_eq!(last.len(), 8);
    assert!((last[0] - 3.0 / 25.0).abs() < 1e-9, "t = {}", last[0]);
    assert!((last[1] - (0.01 + 0.006)).abs() < 5e-4, "x = {}", last[1]);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    assert_eq!(json.as_array().map(Vec::len), Some(4));
    assert!(json[0]["times"]["total_us"].as_f64().is_some());
    assert!(
        json[0]["objects"][0]["iterations"][0]["pose_inliers"]
            .as_u64()
            .unwrap()
            > 50
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_inputs_give_errors_naming_the_file() {
    let dir = scratch("bad");
    let args = TrackArgs {
        models: vec![dir.join("missing.cao")],
        cameras: Some(dir.join("missing.toml")),
        images: Some(dir.clone()),
        init: vec![],
        out: Some(dir.join("out.tum")),
        report: None,
        spacing: 0.01,
        fps: 25.0,
        camera_states: vec![],
        experiments: None,
        overlay: None,
        time: TimeSource::Rate,
        quiet: true,
    };
    let err = run(&args).unwrap_err();
    assert!(err.contains("missing.toml"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `rig track` on ViSP's castle: the castle and the cube composed by a `.cao`
/// file with `load()`, the camera at the world origin, started from the
/// first ground-truth pose.
#[test]
fn castle_through_rig_track() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/visp-castle-simu");
    let Ok(seq) = vision::visp::CastleSequence::open(&root) else {
        eprintln!("skipped: castle data not found at {}", root.display());
        return;
    };
    let dir = scratch("castle");
    let models = root.join("Models");
    // Rotation rows (-1 0 0), (0 0 1), (0 1 0): a half turn about (0, 1, 1)/√2.
    let tu = std::f64::consts::PI / 2f64.sqrt();
    let cao = format!(
        "V1\nload(\"{}\")\nload(\"{}\", t=[-0.2, 0.12, -0.15], tu=[0, {tu}, {tu}])\n0\n0\n0\n0\n0\n0\n",
        models.join("chateau.cao").display(),
        models.join("cube.cao").display()
    );
    std::fs::write(dir.join("scene.cao"), cao).unwrap();
    let camera = vision::visp::camera_at_origin(seq.intrinsics);
    CameraFile {
        camera: vec![CameraEntry::new("visp", 640, 480, &camera)],
    }
    .save(dir.join("camera.toml"))
    .unwrap();
    let init = tracking::report::pose_array(&seq.poses[0]);
    let args = TrackArgs {
        models: vec![dir.join("scene.cao")],
        cameras: Some(dir.join("camera.toml")),
        images: Some(root.join("Images")),
        init: vec![init.map(|v| v.to_string()).join(" ")],
        out: Some(dir.join("castle.tum")),
        report: None,
        spacing: 0.01,
        fps: 25.0,
        camera_states: vec![],
        experiments: None,
        overlay: None,
        time: TimeSource::Rate,
        quiet: true,
    };
    let summary = run(&args).unwrap();
    assert_eq!(summary.frames, 40);
    let tum = std::fs::read_to_string(dir.join("castle.tum")).unwrap();
    let mut worst: f64 = 0.0;
    for (k, line) in tum.lines().filter(|l| !l.starts_with('#')).enumerate() {
        let v: Vec<f64> = line.split(' ').map(|x| x.parse().unwrap()).collect();
        let t = Vector3::new(v[1], v[2], v[3]);
        worst = worst.max((t - seq.poses[k].translation.vector).norm());
    }
    eprintln!(
        "rig track on the castle: {summary}worst translation error {:.3} mm",
        worst * 1e3
    );
    assert!(worst < 3e-3, "worst translation error {worst} m");
    let _ = std::fs::remove_dir_all(&dir);
}

#[derive(clap::Parser, Debug)]
struct Cli {
    #[command(flatten)]
    args: TrackArgs,
}

#[test]
fn experiments_need_no_other_argument_and_tracking_needs_its_files() {
    use clap::Parser;
    let cli = Cli::try_parse_from(["track", "--experiments", "figs"]).unwrap();
    assert_eq!(cli.args.experiments, Some(PathBuf::from("figs")));
    assert!(cli.args.models.is_empty() && cli.args.cameras.is_none());
    let err = Cli::try_parse_from(["track", "--model", "a.cao"]).unwrap_err();
    assert!(err.to_string().contains("--cameras"), "{err}");
    let cli = Cli::try_parse_from([
        "track",
        "--model",
        "a.cao",
        "--cameras",
        "c.toml",
        "--images",
        "imgs",
        "--out",
        "o.tum",
        "--camera-states",
        "0,2",
    ])
    .unwrap();
    assert_eq!(cli.args.camera_states, vec![0, 2]);
    assert!(cli.args.experiments.is_none());
    // Run without the files it needs: an error naming the argument.
    let mut args = cli.args;
    args.out = None;
    assert!(run(&args).unwrap_err().contains("--out"));
}
