//! The view controller's generated machine against the `fsm sim --json`
//! traces in `snapshots/view_traces.txt` (switch, both mappings, release, a
//! switch while moving, a missing master sample), and what the camera does.

use machines::view::{
    Event, Machine, ObjectPose, RecordedLink, TeleopMessage, ViewActions, ViewConfig, ViewInput,
};
use nalgebra::{Isometry3, Point3, Vector3};
use runtime::machine::{JsonTrace, StateMachine};
use std::f64::consts::FRAC_PI_2;
use view::viewpoint::{ViewPair, Viewpoint};

const TRACES: &str = include_str!("snapshots/view_traces.txt");

struct Scenario {
    name: String,
    events: Vec<String>,
    expected: Vec<String>,
}

fn scenarios() -> Vec<Scenario> {
    let mut out: Vec<Scenario> = Vec::new();
    for line in TRACES.lines() {
        if let Some(head) = line.strip_prefix("== ") {
            let (name, rest) = head.split_once(':').unwrap_or((head, ""));
            let mut words = rest.split_whitespace();
            let mut events = Vec::new();
            while let Some(w) = words.next() {
                // `--raise A=E` tells the interpreter what fails; here the payload does.
                if w == "--raise" || w == "--next" {
                    words.next();
                } else {
                    events.push(w.to_string());
                }
            }
            out.push(Scenario {
                name: name.to_string(),
                events,
                expected: Vec::new(),
            });
        } else if line.starts_with('{')
            && let Some(s) = out.last_mut()
        {
            s.expected.push(line.to_string());
        }
    }
    out
}

fn views() -> ViewPair {
    ViewPair::new(
        Viewpoint::new(Point3::new(0.5, 0.0, 0.0), 0.0, 1.0),
        Viewpoint::new(Point3::new(0.5, 0.0, 0.0), FRAC_PI_2, 1.5),
    )
}

fn master(x: f64) -> Isometry3<f64> {
    Isometry3::translation(x, 0.0, 0.0)
}

/// Run one scenario: the master starts at 0 and is 1 cm further along its x
/// axis at each Sample-Tick (no pose at all in `missing-sample`).
fn run(s: &Scenario) -> (Vec<String>, Machine<ViewActions<RecordedLink>>) {
    let actions =
        ViewActions::new(RecordedLink::default(), views(), ViewConfig::default()).expect("config");
    let mut m = Machine::new(actions);
    let mut trace = JsonTrace::new();
    m.start(&ViewInput::Nothing, &mut trace);
    let mut ticks = 0;
    for name in &s.events {
        let event = Event::from_name(name).unwrap_or_else(|| panic!("{}: no event {name}", s.name));
        let payload = match event {
            Event::MoveCamera => ViewInput::Master(master(0.0)),
            Event::SampleTick if s.name == "missing-sample" => ViewInput::Nothing,
            Event::SampleTick => {
                ticks += 1;
                ViewInput::Master(master(0.01 * f64::from(ticks)))
            }
            Event::PoseUpdate => ViewInput::Objects(vec![ObjectPose {
                name: "peg".into(),
                pose: Isometry3::translation(0.5, 0.1, 0.0),
            }]),
            _ => ViewInput::Nothing,
        };
        m.dispatch(event, &payload, &mut trace);
    }
    (trace.into_lines(), m)
}

fn scenario(name: &str) -> Scenario {
    scenarios()
        .into_iter()
        .find(|s| s.name == name)
        .unwrap_or_else(|| panic!("no scenario {name}"))
}

#[test]
fn generated_machine_matches_the_sim_traces() {
    let all = scenarios();
    assert_eq!(all.len(), 7, "scenarios in the snapshot file");
    for s in &all {
        let (lines, _) = run(s);
        assert_eq!(lines, s.expected, "scenario {}", s.name);
    }
}

#[test]
fn switch_swaps_the_camera_and_back() {
    let (_, m) = run(&scenario("switch"));
    let a = m.actions();
    // Two switches: the first view again, sent twice.
    assert_eq!(a.views.current, 0);
    assert_eq!(a.views_sent, 2);
    assert_eq!(a.camera_pose(), views().views[0].pose());
    assert!(
        a.link.sent.is_empty(),
        "a switch leaves teleoperation alone"
    );
    // The first pose of an object is shown as it is.
    let peg = a.displayed()["peg"];
    assert!((peg.translation.vector - Vector3::new(0.5, 0.1, 0.0)).norm() < 1e-12);
}

#[test]
fn position_move_offsets_the_camera_and_returns_the_master() {
    let (_, m) = run(&scenario("move-position"));
    let a = m.actions();
    assert_eq!(
        a.link.sent,
        [TeleopMessage::ReleaseMaster, TeleopMessage::ReturnMaster]
    );
    // Master 2 cm to the right (phi = 0: world +x), gain 2: 4 cm.
    let mut expect = views().views[0];
    expect.target.x += 2.0 * 0.02;
    let got = a.camera_pose();
    assert!((got.translation.vector - expect.pose().translation.vector).norm() < 1e-12);
    assert!(got.rotation.angle_to(&expect.pose().rotation) < 1e-12);
}

#[test]
fn velocity_move_integrates() {
    let (_, m) = run(&scenario("move-velocity"));
    let a = m.actions();
    // Displacements 1 and 2 cm, dead band 5 mm, gain 5/s, 1/25 s each:
    // (0.025 + 0.075) m/s * 0.04 s = 4 mm.
    let moved = a.views.current().target.x - views().views[0].target.x;
    assert!((moved - 0.004).abs() < 1e-12, "moved {moved}");
    assert_eq!(
        a.link.sent,
        [TeleopMessage::ReleaseMaster, TeleopMessage::ReturnMaster]
    );
}

#[test]
fn switch_while_moving_keeps_moving_the_new_view() {
    let (_, m) = run(&scenario("switch-while-moving"));
    let a = m.actions();
    assert_eq!(a.views.current, 1);
    // View 0 keeps where the first tick put it (1 cm x gain 2 along x).
    assert!((a.views.views[0].target.x - (0.5 + 0.02)).abs() < 1e-12);
    // View 1 moved from the re-set origin (1 cm more), in its own axes
    // (phi = 90 degrees: master-right is world +y).
    let t = a.views.views[1].target;
    assert!((t - Point3::new(0.5, 0.02, 0.0)).norm() < 1e-12, "{t}");
    assert_eq!(
        a.link.sent,
        [TeleopMessage::ReleaseMaster, TeleopMessage::ReturnMaster]
    );
}

#[test]
fn missing_sample_is_a_fault_that_returns_the_master() {
    let (_, m) = run(&scenario("missing-sample"));
    let a = m.actions();
    assert_eq!(a.faults, ["Sample-Tick without a master pose"]);
    assert_eq!(
        a.link.sent,
        [TeleopMessage::ReleaseMaster, TeleopMessage::ReturnMaster]
    );
}

#[test]
fn pose_updates_are_display_filtered_and_published() {
    let (w, r) = runtime::board::board(machines::view::ViewFrame::default());
    let actions = ViewActions::new(RecordedLink::default(), views(), ViewConfig::default())
        .expect("config")
        .with_board(w);
    let mut m = Machine::new(actions);
    m.start(&ViewInput::Nothing, &mut ());
    let at = |x: f64| {
        ViewInput::Objects(vec![ObjectPose {
            name: "peg".into(),
            pose: Isometry3::translation(x, 0.0, 0.0),
        }])
    };
    m.dispatch(Event::PoseUpdate, &at(0.0), &mut ());
    m.dispatch(Event::PoseUpdate, &at(0.1), &mut ());
    // A 10 cm step is smoothed: the 2.5 Hz filter moves part of the way.
    let shown = m.actions().displayed()["peg"].translation.x;
    assert!(shown > 0.0 && shown < 0.1, "shown {shown}");
    let frame = r.get();
    assert_eq!(frame.objects.len(), 1);
    assert_eq!(frame.objects[0].pose.translation.x, shown);
    assert_eq!(frame.camera, views().views[0].pose());
}
