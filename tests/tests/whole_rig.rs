//! The whole simulated rig in virtual time for a fixed seed: the teleop,
//! tracker and view supervisors on the runtime's deterministic scheduler,
//! the model operator inserting the peg through the master while the
//! tracker follows the peg and the hole in three rendered cameras.
//!
//! Bounds checked (the simulation's truth against the tracker's estimates):
//!
//! - the peg ends in the hole, its end at least 20 mm below the mouth, within
//!   `TASK_LIMIT_S` of simulated time;
//! - after the first 0.5 s (the tracker converging from initial poses 2 mm
//!   and 0.6 degrees off, as picked by hand) the peg's tracking error stays
//!   below `PEG_MAX_MM` (rms below `PEG_RMS_MM`) and the hole's below
//!   `HOLE_MAX_MM`; over the whole run the peg's stays below
//!   `PEG_MAX_ALL_MM`;
//! - no fault: no runtime notice, no teleop fault, no tracker failure, no
//!   dispatch ending in an exception or error, never in Safe-Hold or Lost;
//! - the contact force stays below the teleop controller's force limit.
//!
//! The supervisors' state changes (time, process, event, from, to) are
//! snapshot-tested.

use machines::run::summary::{self, Figures};
use machines::run::whole_rig::{self as scenario, WholeRig};

const TASK_LIMIT_S: f64 = 15.0;
const PEG_MAX_MM: f64 = 3.0;
const PEG_RMS_MM: f64 = 1.0;
const HOLE_MAX_MM: f64 = 1.0;
const PEG_MAX_ALL_MM: f64 = 5.0;

#[test]
fn the_whole_rig_inserts_the_peg_without_a_fault() {
    let rig = WholeRig {
        seed: 7,
        limit_s: TASK_LIMIT_S,
        ..WholeRig::default()
    };
    let mut last_t = 0.0;
    let outcome = scenario::run(&rig, |p| last_t = p.t).expect("the whole rig runs");
    let summary_figures = Figures::of(&outcome);
    eprintln!(
        "{}",
        summary::text(&summary_figures, &outcome.state_changes)
    );
    let figures = summary_figures.task.expect("the whole rig's task");

    assert!(outcome.inserted(), "the peg was not inserted");
    let task = figures.task_time_s.expect("a task time");
    assert!(task < TASK_LIMIT_S && last_t <= TASK_LIMIT_S + 1e-9);
    assert!(outcome.faults.is_empty(), "faults: {:?}", outcome.faults);
    for c in &outcome.state_changes {
        assert!(
            c.to != "Safe-Hold" && c.to != "Lost",
            "{} entered {} at {:.3} s",
            c.process,
            c.to,
            c.t
        );
    }
    assert!(figures.peg_error_settled.frames > 50);
    assert!(
        figures.peg_error_settled.max_mm < PEG_MAX_MM,
        "{:?}",
        figures.peg_error_settled
    );
    assert!(
        figures.peg_error_settled.rms_mm < PEG_RMS_MM,
        "{:?}",
        figures.peg_error_settled
    );
    assert!(
        figures.hole_error_settled.max_mm < HOLE_MAX_MM,
        "{:?}",
        figures.hole_error_settled
    );
    assert!(
        figures.peg_error.max_mm < PEG_MAX_ALL_MM,
        "{:?}",
        figures.peg_error
    );
    assert!(figures.peak_contact_n < 120.0, "{}", figures.peak_contact_n);

    insta::assert_snapshot!(
        "whole_rig_state_changes",
        summary::state_change_lines(&outcome.state_changes).join("\n")
    );
}
