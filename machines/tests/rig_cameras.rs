//! A camera source in the grabber's slot (`--cameras images:DIR`): the
//! whole rig tracks from a recorded image sequence instead of rendering,
//! and when the sequence ends the grabber stops and the tracker is told its
//! cameras are gone. A source that does not match the rig's cameras is
//! refused before anything runs.

use machines::run::whole_rig::{self, WholeRig};
use machines::wiring::grabber::{CameraSlot, Cameras, Rendered};
use machines::world::io::Truth;
use nalgebra::Vector3;
use std::path::{Path, PathBuf};

/// Frame sets recorded.
const RECORDED: usize = 10;

/// The workcell's cameras' images of the scene at rest, as a sequence
/// laid out as `rig track --images` reads it (`cam0`, `cam1`, ...), keeping
/// `cameras` of them.
fn record(dir: &Path, rig: &WholeRig, cameras: usize) {
    let cell = rig.workcell();
    let (_, truth) = runtime::board(Truth {
        t: 0.0,
        peg: cell.peg_start,
        contact: Vector3::zeros(),
        peak_contact: 0.0,
        q: cell.slave_start,
    });
    let mut rendered = Rendered::new(&cell, rig.seed, truth);
    for k in 0..RECORDED {
        let set = rendered.grab(k as u64, k as f64 / 25.0).unwrap();
        for (c, image) in set.images.iter().take(cameras).enumerate() {
            let cam = dir.join(format!("cam{c}"));
            std::fs::create_dir_all(&cam).unwrap();
            image.save(cam.join(format!("{k:04}.png"))).unwrap();
        }
    }
}

/// A second of the whole rig with `cameras` recorded cameras in its slot.
fn recorded(dir: &Path, cameras: usize) -> WholeRig {
    let mut rig = WholeRig {
        limit_s: 1.0,
        ..WholeRig::default()
    };
    record(dir, &rig, cameras);
    rig.cameras = CameraSlot::Images(dir.to_path_buf());
    rig
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rig-cameras-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn changes(o: &machines::run::outcome::Outcome, process: &str) -> Vec<String> {
    o.state_changes
        .iter()
        .filter(|c| c.process == process)
        .map(|c| format!("{} {} -> {}", c.event, c.from, c.to))
        .collect()
}

#[test]
fn the_rig_tracks_from_a_recorded_sequence_and_loses_its_cameras_when_it_ends() {
    let dir = scratch("sequence");
    let rig = recorded(&dir, 3);
    let outcome = whole_rig::run(&rig, |_| {}).expect("the rig runs from the sequence");
    let tracker = changes(&outcome, "tracker");
    assert!(
        tracker.contains(&"Locked-On Acquiring -> Locked".to_string()),
        "the recorded frames are tracked: {tracker:?}"
    );
    let last = tracker.last().cloned().unwrap_or_default();
    assert!(
        last.starts_with("Camera-Lost ") && last.ends_with(" -> Camera-Not-Present"),
        "{tracker:?}"
    );
    // The grabber stops when the sequence ends, once.
    let stopped: Vec<_> = outcome
        .state_changes
        .iter()
        .filter(|c| c.process == "grabber")
        .map(|c| format!("{} {} -> {}", c.event, c.from, c.to))
        .collect();
    assert_eq!(stopped, ["Source-Failed Grabbing -> Stopped"]);
    let frames = outcome
        .trace
        .iter()
        .filter(|r| &*r.process == "tracker" && r.event.as_deref() == Some("Frame"))
        .count();
    assert_eq!(
        frames, RECORDED,
        "every recorded frame set reached the tracker"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_source_with_the_wrong_number_of_cameras_is_refused_before_the_run() {
    let dir = scratch("two");
    let mut rig = recorded(&dir, 2);
    let err = whole_rig::run(&rig, |_| {})
        .map(|_| ())
        .expect_err("two cameras for three are refused");
    assert_eq!(
        err,
        "the camera source has 2 cameras; the rig's camera file has 3"
    );
    let missing = CameraSlot::Images(dir.join("nowhere"));
    rig.cameras = missing;
    let err = whole_rig::run(&rig, |_| {})
        .map(|_| ())
        .expect_err("a missing folder is refused");
    assert!(err.contains("nowhere"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn camera_sources_are_named_as_the_flag_takes_them() {
    assert_eq!(CameraSlot::parse("render"), Ok(CameraSlot::Rendered));
    assert_eq!(
        CameraSlot::parse("images:rec"),
        Ok(CameraSlot::Images("rec".into()))
    );
    assert_eq!(
        CameraSlot::parse("v4l:/dev/video0,/dev/video1"),
        Ok(CameraSlot::V4l(vec![
            "/dev/video0".into(),
            "/dev/video1".into()
        ]))
    );
    let err = CameraSlot::parse("usb:0").unwrap_err();
    assert!(err.contains("render, images:DIR or v4l:DEVICE"), "{err}");
}
