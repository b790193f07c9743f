// An actions type without one of the dialog's actions: the ordinary
// "not all trait items implemented" error, naming the action.
fsm_macros::machine!("tests/fixtures/door.fsm");

use runtime::machine::{ActionResult, Ctx};

struct Door;

impl door::Actions for Door {
    type Payload = ();
    fn start_motor(&mut self, _: &mut Ctx<'_, door::Event, ()>) -> ActionResult {
        Ok(())
    }
    fn engage_bolt(&mut self, _: &mut Ctx<'_, door::Event, ()>) -> ActionResult {
        Ok(())
    }
    fn light_on(&mut self, _: &mut Ctx<'_, door::Event, ()>) -> ActionResult {
        Ok(())
    }
    fn light_off(&mut self, _: &mut Ctx<'_, door::Event, ()>) -> ActionResult {
        Ok(())
    }
}

fn main() {
    let _ = door::Machine::new(Door);
}
