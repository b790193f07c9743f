//! Faults injected into the whole simulated rig's drivers and camera
//! source, one per run: each reaches the reaction its dialog prescribes,
//! within the stated time, and the run loses nothing but what the fault
//! itself dropped (frames, events and frame sets counted per link).
//!
//! The runs are shared: computed once (two at a time), then each test
//! checks its fault, and one snapshots the whole table for the fixed seed.

use drivers::can::Layout;
use machines::faults::account::DEVICES_TO_CONTROLLER;
use machines::faults::table::{self, Row};
use machines::faults::{FaultPlan, FaultSpec, spec};
use machines::run::outcome::Outcome;
use machines::run::whole_rig::{self as scenario, WholeRig};
use std::sync::OnceLock;

/// When the faults start: in the operator's ballistic reach (it aligns from
/// 2.1 s and inserts from 3.4 s to 5.1 s for this seed), the deadman
/// released mid-insertion.
const AT: &str = "@2s";
const MID_INSERTION: &str = "@4s";
/// One 1 kHz cycle (ms): a fault is seen in the cycle whose devices' step
/// it starts in, and the dialogs react in that cycle's dispatch.
const ONE_CYCLE_MS: f64 = 1.0 + 1e-6;
/// Simulated time each run goes on after its fault (s).
const AFTER_S: f64 = 1.0;

/// Every fault of the table, on the layout it runs on.
const FAULTS: &[(&str, Layout)] = &[
    ("can-loss:0.01", Layout::Classic),
    ("can-loss:0.01", Layout::Fd),
    ("can-loss:0.2", Layout::Classic),
    ("can-loss:0.2", Layout::Fd),
    ("can-corrupt:length:0.2", Layout::Classic),
    ("can-corrupt:length:0.2", Layout::Fd),
    ("can-corrupt:values:0.2", Layout::Classic),
    ("can-corrupt:values:0.2", Layout::Fd),
    ("silent:slave:5", Layout::Fd),
    ("silent:sensor:2", Layout::Fd),
    ("sensor-stuck", Layout::Fd),
    ("sensor-spike:200", Layout::Fd),
    ("joint-limit:3", Layout::Fd),
    ("deadman-release", Layout::Fd),
    ("camera-drop:1:0.5", Layout::Fd),
    ("camera-black:2", Layout::Fd),
    ("peg-planted:60", Layout::Fd),
    ("driver-panic", Layout::Fd),
    ("mailbox-flood:3000", Layout::Fd),
];

struct Run {
    spec: FaultSpec,
    layout: Layout,
    outcome: Outcome,
    row: Row,
}

fn at(text: &str) -> String {
    let start = if text == "deadman-release" {
        MID_INSERTION
    } else {
        AT
    };
    format!("{text}{start}")
}

fn one(text: &str, layout: Layout) -> Run {
    let spec = spec::parse(&at(text)).unwrap();
    let rig = WholeRig {
        seed: 3,
        limit_s: spec.start_s + AFTER_S,
        layout,
        faults: FaultPlan::new(vec![spec], 1e-3),
        ..WholeRig::default()
    };
    let outcome = scenario::run(&rig, |_| {}).expect("the whole rig runs");
    let row = Row::of(&spec, &outcome);
    Run {
        spec,
        layout,
        outcome,
        row,
    }
}

fn runs() -> &'static [Run] {
    static RUNS: OnceLock<Vec<Run>> = OnceLock::new();
    RUNS.get_or_init(|| {
        let half = FAULTS.len().div_ceil(2);
        std::thread::scope(|s| {
            let chunks: Vec<_> = FAULTS
                .chunks(half)
                .map(|c| s.spawn(move || c.iter().map(|(f, l)| one(f, *l)).collect::<Vec<_>>()))
                .collect();
            chunks
                .into_iter()
                .flat_map(|h| h.join().expect("a fault run panicked"))
                .collect()
        })
    })
}

fn run_of(text: &str, layout: Layout) -> &'static Run {
    let want = spec::parse(&at(text)).unwrap();
    runs()
        .iter()
        .find(|r| r.spec == want && r.layout == layout)
        .expect("the fault is in FAULTS")
}

/// The reaction's time (ms) and its row, after checking what was lost.
fn reacted(text: &str, layout: Layout) -> (f64, &'static Row) {
    let r = run_of(text, layout);
    assert!(r.row.as_expected(&r.spec), "{text} {layout:?}: {:?}", r.row);
    assert_eq!(r.row.unexplained, 0, "{text}: {:#?}", r.outcome.accounting);
    (r.row.time_ms.unwrap_or(f64::NAN), &r.row)
}

fn no_reaction(text: &str, layout: Layout) -> &'static Run {
    let r = run_of(text, layout);
    assert_eq!(r.row.reaction, "none", "{text} {layout:?}: {:?}", r.row);
    assert_eq!(r.row.unexplained, 0, "{text}: {:#?}", r.outcome.accounting);
    r
}

#[test]
fn one_percent_frame_loss_is_ridden_out_and_only_the_dropped_frames_are_missing() {
    for layout in [Layout::Classic, Layout::Fd] {
        let r = no_reaction("can-loss:0.01", layout);
        let a = &r.outcome.accounting;
        assert!(a.can.iter().all(|c| c.lost_by_fault > 0), "{a:?}");
        assert!(r.outcome.link.missing > 0);
        assert!(r.outcome.seconds >= 2.0 + AFTER_S);
    }
}

#[test]
fn twenty_percent_frame_loss_reaches_the_safe_hold() {
    for layout in [Layout::Classic, Layout::Fd] {
        let (ms, row) = reacted("can-loss:0.2", layout);
        assert!(row.reaction.contains("Device-Silent"), "{row:?}");
        assert!(ms < 250.0, "{layout:?}: {ms} ms");
    }
}

#[test]
fn corrupted_frames_are_refused_and_reach_the_safe_hold() {
    for how in ["length", "values"] {
        for layout in [Layout::Classic, Layout::Fd] {
            let text = format!("can-corrupt:{how}:0.2");
            let (ms, row) = reacted(&text, layout);
            assert!(ms < 250.0, "{text} {layout:?}: {ms} ms ({row:?})");
            let a = &run_of(&text, layout).outcome.accounting;
            let to_controller = a
                .can
                .iter()
                .find(|c| c.link == DEVICES_TO_CONTROLLER)
                .unwrap();
            let damaged = to_controller.corrupted_by_fault;
            assert!(damaged > 0);
            // Every damaged frame the controller read, it refused; the last
            // cycle's answers may still be on the bus when the run ends.
            assert!(a.controller_rejected <= damaged, "{text} {layout:?}");
            assert!(
                damaged - a.controller_rejected <= to_controller.in_flight,
                "{text} {layout:?}: {a:?}"
            );
        }
    }
}

#[test]
fn a_device_silent_for_five_cycles_reaches_the_safe_hold_on_the_third() {
    let (ms, row) = reacted("silent:slave:5", Layout::Fd);
    assert!(row.reaction.contains("Device-Silent"), "{row:?}");
    assert!(ms <= 3.0 * ONE_CYCLE_MS, "{ms} ms");
    // Two silent cycles are within the limit of three.
    no_reaction("silent:sensor:2", Layout::Fd);
}

#[test]
fn a_stuck_force_sensor_is_a_device_fault() {
    let (ms, row) = reacted("sensor-stuck", Layout::Fd);
    assert!(row.reaction.contains("Device-Fault"), "{row:?}");
    let bound = (f64::from(drivers::devices::STUCK_REPEATS) + 1.0) * ONE_CYCLE_MS;
    assert!(ms <= bound, "{ms} ms");
}

#[test]
fn a_force_spike_reaches_the_safe_hold_within_one_cycle() {
    let (ms, row) = reacted("sensor-spike:200", Layout::Fd);
    assert!(row.reaction.contains("Force-Limit"), "{row:?}");
    assert!(ms <= ONE_CYCLE_MS, "{ms} ms");
}

#[test]
fn a_joint_at_its_limit_reaches_the_safe_hold_within_one_cycle() {
    let (ms, row) = reacted("joint-limit:3", Layout::Fd);
    assert!(row.reaction.contains("Joint-Limit"), "{row:?}");
    assert!(ms <= ONE_CYCLE_MS, "{ms} ms");
}

#[test]
fn the_deadman_released_mid_task_holds_the_slave_within_one_cycle() {
    let (ms, row) = reacted("deadman-release", Layout::Fd);
    assert!(row.reaction.contains("Deadman-Released"), "{row:?}");
    assert!(ms <= ONE_CYCLE_MS, "{ms} ms");
}

/// The tracker's largest peg error after `from_s` (mm).
fn worst_peg_error(o: &Outcome, from_s: f64) -> f64 {
    o.task
        .as_ref()
        .expect("the whole rig has a task")
        .tracking
        .iter()
        .filter(|s| s.t >= from_s)
        .map(|s| s.peg_mm)
        .fold(0.0, f64::max)
}

#[test]
fn a_camera_dropping_frames_is_outvoted_and_one_going_black_degrades_the_tracker() {
    let dropping = no_reaction("camera-drop:1:0.5", Layout::Fd);
    let worst = worst_peg_error(&dropping.outcome, 2.0);
    eprintln!("camera-drop: worst peg error {worst:.2} mm");
    assert!(worst < 10.0, "{worst} mm");
    let (ms, row) = reacted("camera-black:2", Layout::Fd);
    // Within the first frame set it darkens (25 Hz).
    assert!(ms <= 40.0, "{ms} ms ({row:?})");
    for text in ["camera-drop:1:0.5", "camera-black:2"] {
        let o = &run_of(text, Layout::Fd).outcome;
        assert!(
            !o.state_changes
                .iter()
                .any(|c| c.process == "tracker" && c.to == "Initialised" && c.t >= 2.0),
            "{text}: the tracker was turned off"
        );
    }
}

#[test]
fn a_planted_peg_pose_loses_the_track() {
    let (ms, row) = reacted("peg-planted:60", Layout::Fd);
    assert!(ms <= 200.0, "{ms} ms ({row:?})");
}

#[test]
fn a_panicking_driver_is_caught_and_reaches_the_safe_hold_within_one_cycle() {
    let (ms, row) = reacted("driver-panic", Layout::Fd);
    assert!(row.reaction.contains("Exception"), "{row:?}");
    assert!(ms <= ONE_CYCLE_MS, "{ms} ms");
    let o = &run_of("driver-panic", Layout::Fd).outcome;
    assert!(
        o.faults.iter().any(|f| f.contains("panic")),
        "{:?}",
        o.faults
    );
    assert!(o.dispatches > 0 && o.seconds >= 2.0 + AFTER_S);
}

#[test]
fn a_flooded_mailbox_refuses_the_overflow_and_nothing_else_is_lost() {
    let r = no_reaction("mailbox-flood:3000", Layout::Fd);
    let a = &r.outcome.accounting;
    assert_eq!(a.flood_posted, 3000);
    let capacity = runtime::process::DEFAULT_CAPACITY as u64;
    assert!(a.flood_accepted <= capacity, "{a:?}");
    assert!(a.flood_posted - a.flood_accepted >= 3000 - capacity);
    // The frame set grabbed with the flood found the mailbox full.
    assert!(a.frames.refused <= 1, "{a:?}");
}

#[test]
fn the_fault_table_for_seed_3() {
    let rows: Vec<String> = runs()
        .iter()
        .map(|r| {
            let mut row = r.row.clone();
            row.fault = format!("{} ({:?})", row.fault, r.layout);
            table::markdown(std::slice::from_ref(&row))
                .lines()
                .nth(2)
                .unwrap_or_default()
                .to_string()
        })
        .collect();
    let header: String = table::markdown(&[]);
    let text = format!("{header}{}\n", rows.join("\n"));
    eprintln!("{text}");
    insta::assert_snapshot!(text);
}

#[test]
fn rig_toml_takes_faults_and_refuses_a_bad_one_where_it_is() {
    use machines::run::config;
    let path = std::path::Path::new("rig.toml");
    let ok = config::parse(
        "[faults]\ninject = [\"can-loss:0.2@1.5s\", \"driver-panic@2s\"]\n",
        path,
    )
    .expect("good faults parse");
    assert_eq!(ok.faults.len(), 2);
    assert_eq!(ok.faults[0], spec::parse("can-loss:0.2@1.5s").unwrap());
    let e = config::parse(
        "[faults]\ninject = [\"sensor-stuck\", \"can-loss:2\"]\n",
        path,
    )
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("rig.toml:2:"), "{e}");
    assert!(
        e.contains("`faults.inject`: fault `can-loss:2`: a rate"),
        "{e}"
    );
    let e = config::parse("[faults]\nfaults = []\n", path)
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown field"), "{e}");
}
