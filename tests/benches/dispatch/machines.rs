//! The machines the dispatch benchmark times, shared with
//! `examples/dispatch_probe.rs` (instruction counts and quick timings): the
//! same flat ring and three-level hierarchy written with this crate's
//! `machine!`, with statig 0.4 and with smlang 0.8, each behind a
//! `#[inline(never)]` `run` that feeds one batch of events the same way.
//!
//! Each `run` takes a `PAD` parameter, [`pad`]'s count of volatile stores
//! before its loop; the benchmark uses 0 (no padding at all).

use criterion::black_box;
use runtime::machine::{ActionResult, Ctx, StateMachine};

/// `PAD` volatile stores: in front of a `run` loop they move it in memory
/// without touching it. On x86 a loop that dispatches through a jump table
/// runs at one of two speeds (about 3 or 4 cycles per event) depending on
/// whether its hot block straddles a 64-byte boundary, which any change to
/// the binary reshuffles; `examples/dispatch_probe.rs placements` times each
/// `run` at several placements so that comparisons do not rest on one
/// layout.
#[inline(always)]
pub fn pad<const PAD: usize>() {
    for _ in 0..PAD {
        black_box(0u8);
    }
}

/// Events per measured batch.
pub const BATCH: usize = 1024;

/// The event pattern both machines get: mostly transitions, some internal
/// events (`true` = Next, `false` = Ping / Tick).
const PATTERN: [bool; 8] = [true, true, false, true, false, true, true, false];

pub fn events() -> Vec<bool> {
    (0..BATCH).map(|i| PATTERN[i % PATTERN.len()]).collect()
}

#[derive(Default)]
pub struct Counters {
    pub count: u64,
    pub enter: u64,
    pub leave: u64,
}

impl Counters {
    pub fn total(&self) -> u64 {
        self.count + self.enter + self.leave
    }
}

pub mod ours {
    use super::*;

    fsm_macros::machine!("benches/fsm/flat.fsm");
    fsm_macros::machine!("benches/fsm/nested.fsm");

    impl flat::Actions for Counters {
        type Payload = ();
        fn count(&mut self, _: &mut Ctx<'_, flat::Event, ()>) -> ActionResult {
            self.count += 1;
            Ok(())
        }
    }

    impl nested::Actions for Counters {
        type Payload = ();
        fn enter(&mut self, _: &mut Ctx<'_, nested::Event, ()>) -> ActionResult {
            self.enter += 1;
            Ok(())
        }
        fn count(&mut self, _: &mut Ctx<'_, nested::Event, ()>) -> ActionResult {
            self.count += 1;
            Ok(())
        }
        fn leave(&mut self, _: &mut Ctx<'_, nested::Event, ()>) -> ActionResult {
            self.leave += 1;
            Ok(())
        }
    }

    pub fn flat_machine() -> flat::Machine<Counters> {
        let mut m = flat::Machine::new(Counters::default());
        m.start(&(), &mut ());
        m
    }

    #[inline(never)]
    pub fn run_flat<const PAD: usize>(m: &mut flat::Machine<Counters>, events: &[bool]) -> u64 {
        pad::<PAD>();
        for &next in events {
            let e = if next {
                flat::Event::Next
            } else {
                flat::Event::Ping
            };
            m.dispatch(black_box(e), &(), &mut ());
        }
        m.actions().total()
    }

    pub fn nested_machine() -> nested::Machine<Counters> {
        let mut m = nested::Machine::new(Counters::default());
        m.start(&(), &mut ());
        m
    }

    #[inline(never)]
    pub fn run_nested<const PAD: usize>(m: &mut nested::Machine<Counters>, events: &[bool]) -> u64 {
        pad::<PAD>();
        for &next in events {
            let e = if next {
                nested::Event::Next
            } else {
                nested::Event::Tick
            };
            m.dispatch(black_box(e), &(), &mut ());
        }
        m.actions().total()
    }
}

pub mod with_statig {
    pub mod flat {
        use super::super::{black_box, pad};
        use crate::machines::Counters;
        use statig::prelude::*;

        pub enum Event {
            Next,
            Ping,
        }

        pub type Machine = statig::blocking::StateMachine<Counters>;

        pub fn machine() -> Machine {
            let mut m = Counters::default().state_machine();
            m.init();
            m
        }

        #[inline(never)]
        pub fn run<const PAD: usize>(m: &mut Machine, events: &[bool]) -> u64 {
            pad::<PAD>();
            for &n in events {
                m.handle(&black_box(if n { Event::Next } else { Event::Ping }));
            }
            m.inner().total()
        }

        #[state_machine(initial = "State::a()")]
        impl Counters {
            #[state]
            fn a(&mut self, event: &Event) -> Outcome<State> {
                self.count += 1;
                match event {
                    Event::Next => Transition(State::b()),
                    Event::Ping => Handled,
                }
            }
            #[state]
            fn b(&mut self, event: &Event) -> Outcome<State> {
                self.count += 1;
                match event {
                    Event::Next => Transition(State::c()),
                    Event::Ping => Handled,
                }
            }
            #[state]
            fn c(&mut self, event: &Event) -> Outcome<State> {
                self.count += 1;
                match event {
                    Event::Next => Transition(State::d()),
                    Event::Ping => Handled,
                }
            }
            #[state]
            fn d(&mut self, event: &Event) -> Outcome<State> {
                self.count += 1;
                match event {
                    Event::Next => Transition(State::a()),
                    Event::Ping => Handled,
                }
            }
        }
    }

    pub mod nested {
        use super::super::{black_box, pad};
        use statig::prelude::*;

        pub type Machine = statig::blocking::StateMachine<Hsm>;

        pub fn machine() -> Machine {
            let mut m = Hsm::default().state_machine();
            m.init();
            m
        }

        #[inline(never)]
        pub fn run<const PAD: usize>(m: &mut Machine, events: &[bool]) -> u64 {
            pad::<PAD>();
            for &n in events {
                m.handle(&black_box(if n { Event::Next } else { Event::Tick }));
            }
            m.inner().0.total()
        }

        /// statig implements its machine on the shared-storage type; a second
        /// machine needs a second type.
        #[derive(Default)]
        pub struct Hsm(pub crate::machines::Counters);

        pub enum Event {
            Next,
            Tick,
        }

        #[state_machine(initial = "State::l1()")]
        impl Hsm {
            #[state(superstate = "left")]
            fn l1(&mut self, event: &Event) -> Outcome<State> {
                match event {
                    Event::Next => {
                        self.0.count += 1;
                        Transition(State::l2())
                    }
                    _ => Super,
                }
            }
            #[state(superstate = "left")]
            fn l2(&mut self, event: &Event) -> Outcome<State> {
                match event {
                    Event::Next => {
                        self.0.count += 1;
                        Transition(State::r1())
                    }
                    _ => Super,
                }
            }
            #[state(superstate = "right")]
            fn r1(&mut self, event: &Event) -> Outcome<State> {
                match event {
                    Event::Next => {
                        self.0.count += 1;
                        Transition(State::r2())
                    }
                    _ => Super,
                }
            }
            #[state(superstate = "right")]
            fn r2(&mut self, event: &Event) -> Outcome<State> {
                match event {
                    Event::Next => {
                        self.0.count += 1;
                        Transition(State::l1())
                    }
                    _ => Super,
                }
            }
            #[superstate(superstate = "top", entry_action = "enter", exit_action = "leave")]
            fn left(event: &Event) -> Outcome<State> {
                let _ = event;
                Super
            }
            #[superstate(superstate = "top", entry_action = "enter", exit_action = "leave")]
            fn right(event: &Event) -> Outcome<State> {
                let _ = event;
                Super
            }
            #[superstate(entry_action = "enter")]
            fn top(&mut self, event: &Event) -> Outcome<State> {
                match event {
                    Event::Tick => {
                        self.0.count += 1;
                        Handled
                    }
                    Event::Next => Handled,
                }
            }
            #[action]
            fn enter(&mut self) {
                self.0.enter += 1;
            }
            #[action]
            fn leave(&mut self) {
                self.0.leave += 1;
            }
        }
    }
}

pub mod with_smlang {
    pub mod flat {
        use super::super::{black_box, pad};
        use smlang::statemachine;

        statemachine! {
            transitions: {
                *A + Next / count = B,
                B + Next / count = C,
                C + Next / count = D,
                D + Next / count = A,
                _ + Ping / count,
            }
        }

        #[derive(Default)]
        pub struct Context(pub crate::machines::Counters);

        pub fn machine() -> StateMachine<Context> {
            StateMachine::new(Context::default())
        }

        #[inline(never)]
        pub fn run<const PAD: usize>(m: &mut StateMachine<Context>, events: &[bool]) -> u64 {
            pad::<PAD>();
            for &n in events {
                let _ = m.process_event(black_box(if n { Events::Next } else { Events::Ping }));
            }
            m.context().0.total()
        }

        impl StateMachineContext for Context {
            fn count(&mut self) -> Result<(), ()> {
                self.0.count += 1;
                Ok(())
            }
        }
    }

    pub mod nested {
        use super::super::{black_box, pad};
        use smlang::statemachine;

        statemachine! {
            transitions: {
                *L1 + Next / count = L2,
                L2 + Next / cross = R1,
                R1 + Next / count = R2,
                R2 + Next / cross = L1,
                _ + Tick / count,
            }
        }

        pub fn machine() -> StateMachine<Context> {
            StateMachine::new(Context::default())
        }

        #[inline(never)]
        pub fn run<const PAD: usize>(m: &mut StateMachine<Context>, events: &[bool]) -> u64 {
            pad::<PAD>();
            for &n in events {
                let _ = m.process_event(black_box(if n { Events::Next } else { Events::Tick }));
            }
            m.context().0.total()
        }

        /// Starts as the others do after entering Top, Left and L1.
        pub struct Context(pub crate::machines::Counters);

        impl Default for Context {
            fn default() -> Self {
                Context(crate::machines::Counters {
                    enter: 2,
                    ..Default::default()
                })
            }
        }

        impl StateMachineContext for Context {
            fn count(&mut self) -> Result<(), ()> {
                self.0.count += 1;
                Ok(())
            }
            /// The row action, the exit of one composite, the entry of the other.
            fn cross(&mut self) -> Result<(), ()> {
                self.0.count += 1;
                self.0.leave += 1;
                self.0.enter += 1;
                Ok(())
            }
        }
    }
}
