//! A user's snapshot test of a dialog, as docs/TESTING.md shows it: the rig's
//! `view.fsm` compiled by `machine!`, driven with a few events by
//! `runtime::machine::simulate`, its trace (the lines `fsm sim` prints)
//! snapshotted with insta.

use runtime::machine::{ActionResult, Ctx, simulate};

fsm_macros::machine!("../machines/fsm/view.fsm");

type C<'a> = Ctx<'a, view::Event, ()>;

/// Actions that do nothing but succeed: the trace shows which ran.
struct Quiet;

impl view::Actions for Quiet {
    type Payload = ();
    fn update_object_poses(&mut self, _: &mut C<'_>) -> ActionResult {
        Ok(())
    }
    fn swap_viewpoints(&mut self, _: &mut C<'_>) -> ActionResult {
        Ok(())
    }
    fn send_view(&mut self, _: &mut C<'_>) -> ActionResult {
        Ok(())
    }
    fn release_master_from_slave(&mut self, _: &mut C<'_>) -> ActionResult {
        Ok(())
    }
    fn reset_master_origin(&mut self, _: &mut C<'_>) -> ActionResult {
        Ok(())
    }
    fn return_master_to_slave(&mut self, _: &mut C<'_>) -> ActionResult {
        Ok(())
    }
    fn sample_master(&mut self, _: &mut C<'_>) -> ActionResult {
        Ok(())
    }
    fn move_camera_by_position(&mut self, _: &mut C<'_>) -> ActionResult {
        Ok(())
    }
    fn move_camera_by_velocity(&mut self, _: &mut C<'_>) -> ActionResult {
        Ok(())
    }
    fn record_fault(&mut self, _: &mut C<'_>) -> ActionResult {
        Ok(())
    }
    fn show_tracker_lost(&mut self, _: &mut C<'_>) -> ActionResult {
        Ok(())
    }
}

#[test]
fn view_move_and_switch() {
    use view::Event::*;
    let mut machine = view::Machine::new(Quiet);
    let trace = simulate(
        &mut machine,
        &(),
        [MoveCamera, SampleTick, SwitchCamera, ToggleMapping, Release],
    );
    insta::assert_snapshot!(trace.text());
}

/// The same lines as the interpreter gives for the same events: what
/// `fsm sim machines/fsm/view.fsm Move-Camera ...` prints.
#[test]
fn the_trace_is_what_fsm_sim_prints() {
    use view::Event::*;
    let events = [MoveCamera, SampleTick, SwitchCamera, ToggleMapping, Release];
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../machines/fsm/view.fsm");
    let dialog = fsm_lang::compile_file(std::path::Path::new(path))
        .machine
        .expect("view.fsm compiles");
    let ids: Vec<_> = events
        .iter()
        .map(|e| dialog.find_event(&e.to_string()).expect("the event"))
        .collect();
    let records =
        fsm_lang::interp::simulate(&dialog, &fsm_lang::interp::Behaviour::default(), &ids);
    let mut machine = view::Machine::new(Quiet);
    assert_eq!(
        simulate(&mut machine, &(), events).text(),
        fsm_lang::interp::to_json_lines(&records)
    );
}
