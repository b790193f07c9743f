//! The default scenario end to end: the teleop supervisor on the runtime,
//! the simulated rig on a virtual CAN bus, and the fault paths.

use drivers::Buttons;
use drivers::can::{Faults, Layout};
use drivers::sim::SimFaults;
use machines::run::outcome::Outcome;
use machines::run::teleop_only::{Injection, Scenario, run};

fn short(injections: Vec<(f64, Injection)>) -> Outcome {
    let scenario = Scenario {
        seconds: 2.5,
        injections,
        ..Scenario::default()
    };
    run(&scenario, |_| {}).expect("scenario runs")
}

fn first_entry(o: &Outcome, state: &str) -> Option<f64> {
    o.state_changes.iter().find(|c| c.to == state).map(|c| c.t)
}

#[test]
fn the_default_scenario_teleoperates_and_taps_without_faults() {
    let o = short(vec![]);
    assert_eq!(o.final_state("teleop"), "Position-Force");
    assert!(o.teleop.faults.is_empty(), "{:?}", o.teleop.faults);
    let path: Vec<&str> = o.state_changes.iter().map(|c| c.to.as_str()).collect();
    assert_eq!(&path[..2], &["Idle", "Position-Force"], "{path:?}");
    assert_eq!(o.teleop.cycles, 2500);
    // The taps reach the table: a contact force, reflected to the master.
    assert!(
        o.teleop.peak_force > 1.0,
        "peak force {}",
        o.teleop.peak_force
    );
    assert!(
        o.teleop.peak_reflected > 0.1,
        "peak reflected {}",
        o.teleop.peak_reflected
    );
    assert_eq!(o.link.missing, 0);
}

#[test]
fn both_frame_layouts_give_the_same_supervision() {
    let classic = run(
        &Scenario {
            seconds: 1.0,
            layout: Layout::Classic,
            ..Scenario::default()
        },
        |_| {},
    )
    .unwrap();
    let fd = run(
        &Scenario {
            seconds: 1.0,
            layout: Layout::Fd,
            ..Scenario::default()
        },
        |_| {},
    )
    .unwrap();
    let states = |o: &Outcome| {
        o.state_changes
            .iter()
            .map(|c| (c.to.clone(), (c.t * 1e3).round() as i64))
            .collect::<Vec<_>>()
    };
    assert_eq!(states(&classic), states(&fd));
}

#[test]
fn releasing_the_deadman_holds_the_slave_in_the_same_cycle() {
    let released = Buttons {
        deadman: false,
        ..Buttons::default()
    };
    let o = short(vec![(1.5, Injection::Buttons(Some(released)))]);
    let idle_at = o
        .state_changes
        .iter()
        .filter(|c| c.to == "Idle" && c.t > 1.0)
        .map(|c| c.t)
        .next()
        .expect("back to Idle");
    assert!(idle_at <= 1.5 + 0.0025, "Idle at {idle_at}");
    // The step that left Teleoperating ran Hold-Slave (its $exit), so the
    // hold command goes out with the next frames: within one cycle.
    let leaving = o
        .trace
        .iter()
        .find(|r| r.event.as_deref() == Some("Deadman-Released") && r.to == "Idle")
        .expect("the release step is traced");
    assert!(
        leaving.actions.iter().any(|a| a == "Hold-Slave"),
        "{:?}",
        leaving.actions
    );
    assert_eq!(o.final_state("teleop"), "Idle");
}

#[test]
fn a_silent_device_reaches_the_safe_hold_within_three_cycles() {
    let silent = SimFaults {
        slave_silent: true,
        ..SimFaults::default()
    };
    let o = short(vec![(1.0, Injection::Devices(silent))]);
    let hold = first_entry(&o, "Safe-Hold").expect("safe hold");
    assert!(hold > 1.0 && hold <= 1.0 + 0.0045, "safe hold at {hold}");
    assert_eq!(o.final_state("teleop"), "Safe-Hold");
    assert!(
        o.teleop.faults.iter().any(|f| f.contains("Device-Silent")),
        "{:?}",
        o.teleop.faults
    );
}

#[test]
fn a_silent_bus_reaches_the_safe_hold() {
    let all = SimFaults {
        master_silent: true,
        slave_silent: true,
        sensor_silent: true,
    };
    let o = short(vec![(1.0, Injection::Devices(all))]);
    let hold = first_entry(&o, "Safe-Hold").expect("safe hold");
    assert!(hold <= 1.0 + 0.0045, "safe hold at {hold}");
}

#[test]
fn frame_loss_on_the_bus_exercises_the_fault_path() {
    let lossy = Faults {
        loss: 0.6,
        ..Faults::default()
    };
    let o = short(vec![(1.0, Injection::Bus(lossy))]);
    assert!(o.link.missing > 0);
    assert!(
        first_entry(&o, "Safe-Hold").is_some(),
        "{:?}",
        o.state_changes
    );
    assert!(o.teleop.faults.iter().any(|f| f.contains("Device-Silent")));
}

#[test]
fn runs_are_deterministic() {
    let a = short(vec![]);
    let b = short(vec![]);
    let behaviour = |o: &Outcome| o.trace.iter().map(|r| r.behaviour()).collect::<Vec<_>>();
    assert_eq!(behaviour(&a), behaviour(&b));
    assert_eq!(a.teleop.peak_force, b.teleop.peak_force);
}

#[test]
fn a_replayed_candump_log_reproduces_the_recorded_run() {
    let recorded = run(
        &Scenario {
            seconds: 1.5,
            record_can: true,
            ..Scenario::default()
        },
        |_| {},
    )
    .unwrap();
    assert!(!recorded.can_log.is_empty());
    // Through the text format and back, as a log file would be.
    let text = drivers::can::candump::format_log(&recorded.can_log);
    let log = drivers::can::candump::parse_log(&text).unwrap();
    let replayed = machines::run::teleop_only::replay(log, Layout::Fd, 1.5).unwrap();
    let behaviour = |o: &Outcome| o.trace.iter().map(|r| r.behaviour()).collect::<Vec<_>>();
    assert_eq!(behaviour(&recorded).len(), behaviour(&replayed).len());
    assert_eq!(behaviour(&recorded), behaviour(&replayed));
}
