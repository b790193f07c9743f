//! Section 5.3.4: with one camera's calibration wrong (nudged by 0.3° about
//! its optic centre and its principal point 3 px off), the filter extended
//! by the cameras' parameters tracks more accurately than the plain one.

use tracking::camera_states::CameraStateConfig;
use tracking::experiments::{RecalibrationFrame, recalibration_run};
use tracking::tracker::TrackerConfig;

fn mean(frames: &[RecalibrationFrame], f: impl Fn(&RecalibrationFrame) -> f64) -> f64 {
    frames.iter().map(f).sum::<f64>() / frames.len() as f64
}

/// Mean (translation mm, rotation deg, camera px) over the second half of a run.
type Means = (f64, f64, f64);

/// Plain against extended with `states`, camera `camera` nudged: the means
/// over the second half of each run.
fn compare(camera: usize, states: CameraStateConfig) -> (Means, Means) {
    let frames = 30;
    let (nudge, u0) = (0.3f64.to_radians(), 3.0);
    let plain = recalibration_run(camera, nudge, u0, frames, TrackerConfig::default());
    let extended = recalibration_run(
        camera,
        nudge,
        u0,
        frames,
        TrackerConfig {
            camera_states: Some(states.clone()),
            ..TrackerConfig::default()
        },
    );
    let tail = frames / 2;
    let means = |r: &[RecalibrationFrame]| {
        (
            mean(r, |f| f.translation_mm),
            mean(r, |f| f.rotation_deg),
            mean(r, |f| f.camera_px),
        )
    };
    let (p, e) = (means(&plain[tail..]), means(&extended[tail..]));
    for (name, m) in [("plain", p), ("extended", e)] {
        eprintln!(
            "camera {camera} nudged, estimated {:?}, {name:>8}: last {} frames {:.3} mm, {:.4} deg mean; \
             camera {camera} off by {:.2} px (calibration: {:.2} px)",
            states.estimated,
            frames - tail,
            m.0,
            m.1,
            m.2,
            plain[0].camera_px,
        );
    }
    (p, e)
}

#[test]
fn camera_states_reduce_pose_error_under_a_wrong_calibration() {
    // Camera 0's edges outvote the others often enough that the plain
    // tracker's pose jumps by millimetres; with camera 0's parameters in the
    // filter it is recalibrated and the pose is right.
    let (p, e) = compare(
        0,
        CameraStateConfig {
            estimated: Some(vec![0]),
            ..CameraStateConfig::default()
        },
    );
    assert!(
        e.0 < 0.5 * p.0,
        "translation: extended {} mm vs plain {} mm",
        e.0,
        p.0
    );
    assert!(
        e.1 < p.1,
        "rotation: extended {} deg vs plain {} deg",
        e.1,
        p.1
    );
    assert!(
        e.2 < 0.25 * p.2,
        "camera: extended {} px vs plain {} px",
        e.2,
        p.2
    );
}

#[test]
fn a_nudged_camera_1_is_recalibrated_and_the_pose_stays_accurate() {
    // Here the robust pose stage drops camera 1 wholesale, so the plain
    // tracker is already accurate on the other two; the extended filter
    // recalibrates camera 1 (and can use it again) at a similar pose error.
    let (p, e) = compare(
        1,
        CameraStateConfig {
            estimated: Some(vec![1]),
            ..CameraStateConfig::default()
        },
    );
    assert!(e.0 < 0.2 && e.1 < 0.15, "extended: {e:?}, plain {p:?}");
    assert!(
        e.2 < 0.25 * p.2,
        "camera: extended {} px vs plain {} px",
        e.2,
        p.2
    );
}
