//! The whole simulated rig on both executors: on `Threads` (one OS thread
//! per process, wall clock) it inserts the peg with the same sequence of
//! supervisor states as on `Sim` (virtual clock) for the same seed.
//!
//! Only the order of states is compared: on the wall clock the times move
//! by the machine's load, the states the supervisors go through do not. The
//! one exception is the tracker's lock quality: a brief Locked -> Degraded ->
//! Locked excursion during fast motion depends on which camera frames the
//! tracker gets to (on Threads it may skip one while busy), so such
//! excursions are left out of the comparison; Lost, and every other state,
//! must match.

use machines::run::outcome::{Outcome, StateChange, settled_sequence};
use machines::run::whole_rig::{self as scenario, WholeRig};
use runtime::ExecutorKind;

fn run(executor: ExecutorKind) -> Outcome {
    let rig = WholeRig {
        seed: 7,
        limit_s: 15.0,
        executor,
        ..WholeRig::default()
    };
    scenario::run(&rig, |_| {}).expect("the whole rig runs")
}

fn change(event: &str, from: &str, to: &str) -> StateChange {
    StateChange {
        t: 0.0,
        process: "tracker".into(),
        event: event.into(),
        from: from.into(),
        to: to.into(),
    }
}

#[test]
fn a_degraded_excursion_is_settled_but_a_loss_is_not() {
    let flicker = [
        change("Locked-On", "Acquiring", "Locked"),
        change("Track-Degraded", "Locked", "Degraded"),
        change("Locked-On", "Degraded", "Locked"),
    ];
    assert_eq!(
        settled_sequence(&flicker, "tracker"),
        ["Locked-On Acquiring -> Locked"]
    );
    let lost = [
        change("Track-Degraded", "Locked", "Degraded"),
        change("Track-Lost", "Degraded", "Lost"),
    ];
    assert_eq!(
        settled_sequence(&lost, "tracker"),
        [
            "Track-Degraded Locked -> Degraded",
            "Track-Lost Degraded -> Lost"
        ]
    );
}

#[test]
fn on_threads_the_rig_inserts_the_peg_through_the_same_states_as_on_sim() {
    let sim = run(ExecutorKind::Sim);
    let threads = run(ExecutorKind::Threads);
    assert!(sim.inserted(), "sim: the peg was not inserted");
    assert!(
        threads.inserted(),
        "threads: the peg was not inserted; faults {:?}, state changes:\n{}",
        threads.faults,
        machines::run::summary::state_change_lines(&threads.state_changes).join("\n")
    );
    assert_eq!(threads.executor, "threads");
    assert!(
        threads.realtime.is_some(),
        "threads say what real time they got"
    );
    for process in ["teleop", "tracker", "view"] {
        assert_eq!(
            settled_sequence(&threads.state_changes, process),
            settled_sequence(&sim.state_changes, process),
            "{process}"
        );
    }
    // The wall-clock metrics are measured on Threads: the 1 kHz timer fired.
    let teleop = &threads
        .metrics
        .iter()
        .find(|(p, _)| p == "teleop")
        .expect("teleop metrics")
        .1;
    assert!(teleop.timers[0].fired > 1000, "{:?}", teleop.timers);
    assert!(!teleop.timer_lateness.is_empty());
}
