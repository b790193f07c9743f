//! `rig calibrate --sim` end to end: the supervisor runs the procedure and
//! writes the camera file; bad arguments are explained.

use machines::calibrate::{CalibrateArgs, run};
use vision::camera::CameraFile;

fn args(dir: &std::path::Path, points: usize) -> CalibrateArgs {
    CalibrateArgs {
        sim: true,
        points,
        seed: 5,
        observations: None,
        model: "correlated".into(),
        coherence: 0.5,
        out: dir.join("sub/cameras.toml"),
        report: None,
    }
}

#[test]
fn sim_calibration_runs_through_the_supervisor_and_writes_the_camera_file() {
    let dir = std::env::temp_dir().join(format!("rig-calibrate-cli-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let summary = run(&args(&dir, 9)).unwrap();
    assert_eq!(summary.cameras.len(), 3);
    assert_eq!(summary.rounds[0].round, 0);
    assert!(
        summary.rounds.len() >= 3,
        "bootstrap and at least two rounds"
    );
    assert!(summary.stable.is_some());
    let file = CameraFile::load(dir.join("sub/cameras.toml")).unwrap();
    assert_eq!(file.camera.len(), 3);
    assert!(file.camera.iter().all(|c| c.covariance_matrix().is_some()));
    let too_few = run(&args(&dir, 5)).unwrap_err();
    assert!(too_few.contains("--points"), "{too_few}");
    let bad_model = run(&CalibrateArgs {
        model: "rigid".into(),
        ..args(&dir, 9)
    })
    .unwrap_err();
    assert!(bad_model.contains("rigid"), "{bad_model}");
    let _ = std::fs::remove_dir_all(&dir);
}
