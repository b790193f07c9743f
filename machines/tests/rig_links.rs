//! The links between the supervisors, traced in the first second of the
//! whole rig (seed 7, on `Sim`): the operator's look around before the task
//! switches the viewpoint and moves the camera.
//!
//! - teleop -> view: Switch-Camera, Move-Camera, Sample-Tick, Release reach
//!   `view.fsm` (posted by teleop's Check-Buttons);
//! - view -> teleop: Camera-Move-Requested when the view controller takes
//!   the master (teleop enters Camera-Move), Camera-Move-Released when it
//!   gives it back (teleop re-indexes and teleoperates again);
//! - tracker -> view: every tracking cycle's poses as Pose-Update.
//!
//! Every dispatch of the camera path is snapshot-tested (time, process,
//! source, event, from -> to, actions).

use machines::run::whole_rig::{self as scenario, WholeRig};
use runtime::TraceRecord;

fn first_second() -> machines::run::outcome::Outcome {
    let rig = WholeRig {
        seed: 7,
        limit_s: 1.0,
        ..WholeRig::default()
    };
    scenario::run(&rig, |_| {}).expect("the whole rig runs")
}

fn line(r: &TraceRecord) -> String {
    format!(
        "{:8.3} s  {:<7} {:<5} {:<22} {} -> {}  [{}]",
        r.t as f64 * 1e-9,
        r.process,
        format!("{:?}", r.source).to_lowercase(),
        r.event.as_deref().unwrap_or("start"),
        r.from.as_deref().unwrap_or("-"),
        r.to,
        r.actions.join(", ")
    )
}

const CAMERA_EVENTS: [&str; 6] = [
    "Switch-Camera",
    "Move-Camera",
    "Sample-Tick",
    "Release",
    "Camera-Move-Requested",
    "Camera-Move-Released",
];

#[test]
fn the_camera_path_runs_between_teleop_and_view() {
    let o = first_second();
    let camera: Vec<String> = o
        .trace
        .iter()
        .filter(|r| {
            r.event
                .as_deref()
                .is_some_and(|e| CAMERA_EVENTS.contains(&e))
        })
        .map(line)
        .collect();
    assert!(o.faults.is_empty(), "{:?}", o.faults);
    insta::assert_snapshot!("camera_path", camera.join("\n"));

    // Camera-Move entered and left by the view controller's messages.
    let teleop_moves: Vec<_> = o
        .state_changes
        .iter()
        .filter(|c| c.process == "teleop" && (c.to == "Camera-Move" || c.from == "Camera-Move"))
        .map(|c| c.event.as_str())
        .collect();
    assert_eq!(
        teleop_moves,
        ["Camera-Move-Requested", "Camera-Move-Released"]
    );
    assert_eq!(o.task.as_ref().map(|t| t.view_messages), Some(2));
}

#[test]
fn every_tracking_cycle_reaches_the_view_as_a_pose_update() {
    let o = first_second();
    let count = |process: &str, event: &str| {
        o.trace
            .iter()
            .filter(|r| &*r.process == process && r.event.as_deref() == Some(event))
            .count()
    };
    let cycles = count("tracker", "Frame");
    assert!(cycles >= 24, "{cycles} frames in a second at 25 Hz");
    assert_eq!(count("view", "Pose-Update"), cycles);
}
