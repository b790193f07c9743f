//! A generated machine used as a user would: typed payloads, replies,
//! failed actions raising `Exception`, nesting with entry and exit lists.

use runtime::machine::{ActionError, ActionResult, Ctx, Outcome, Reply, StateMachine};

fsm_macros::machine!("tests/fixtures/door.fsm");

#[derive(Default)]
struct Door {
    motor_runs: u32,
    light: bool,
    log: Vec<&'static str>,
}

type C<'a> = Ctx<'a, door::Event, u32>;

impl door::Actions for Door {
    type Payload = u32;
    fn start_motor(&mut self, ctx: &mut C<'_>) -> ActionResult {
        self.motor_runs += *ctx.payload();
        self.log.push("start");
        if *ctx.payload() > 100 {
            return Err(ActionError::new("motor overload"));
        }
        Ok(())
    }
    fn engage_bolt(&mut self, _: &mut C<'_>) -> ActionResult {
        self.log.push("bolt");
        Ok(())
    }
    fn light_on(&mut self, _: &mut C<'_>) -> ActionResult {
        self.light = true;
        Ok(())
    }
    fn light_off(&mut self, _: &mut C<'_>) -> ActionResult {
        self.light = false;
        Ok(())
    }
    fn stop_motor(&mut self, _: &mut C<'_>) -> ActionResult {
        self.log.push("stop");
        Ok(())
    }
}

#[test]
fn a_generated_machine_runs() {
    let mut m = door::Machine::new(Door::default());
    assert_eq!(m.start(&0, &mut ()).outcome, Outcome::Init);
    assert_eq!(m.state(), door::State::Shut);

    let d = m.dispatch(door::Event::Lock, &0, &mut ());
    assert_eq!(d.outcome, Outcome::Transition);
    assert_eq!(m.state(), door::State::Locked);
    assert!(m.actions().light);

    let d = m.dispatch(door::Event::Open, &0, &mut ());
    assert_eq!(
        (d.outcome, d.reply),
        (Outcome::Internal, Some(Reply::Error))
    );

    m.dispatch(door::Event::Unlock, &0, &mut ());
    assert!(!m.actions().light, "Locked's $exit ran");
    let d = m.dispatch(door::Event::Open, &7, &mut ());
    assert_eq!((d.outcome, d.reply), (Outcome::Transition, Some(Reply::Ok)));
    assert_eq!(m.state(), door::State::Opening);
    assert_eq!(m.actions().motor_runs, 7);
}

#[test]
fn a_failed_action_raises_exception() {
    let mut m = door::Machine::new(Door::default());
    let d = m.dispatch(door::Event::Open, &500, &mut ());
    assert_eq!(
        d.outcome,
        Outcome::Exception {
            raised: "Exception"
        }
    );
    assert_eq!(d.steps, 2, "the Exception event was dispatched next");
    assert_eq!(m.state(), door::State::Shut);
    assert_eq!(m.into_actions().log, ["start", "stop"]);
}

#[test]
fn names_display_and_parse() {
    assert_eq!(door::State::Locked.to_string(), "Locked");
    assert_eq!("OPENING".parse::<door::State>(), Ok(door::State::Opening));
    assert_eq!(door::Event::from_name("jammed"), Some(door::Event::Jammed));
    assert!("nope".parse::<door::Event>().is_err());
    assert_eq!(door::State::Locked.parent(), Some(door::State::Closed));
    assert_eq!(
        door::Machine::<Door>::event_by_name("UNLOCK"),
        Some(door::Event::Unlock)
    );
    assert_eq!(
        door::Machine::<Door>::exception_event(),
        Some(door::Event::Exception)
    );
    assert!(door::TABLE.contains("\"initial\""));
    assert_eq!(door::NAME, "door");
}
