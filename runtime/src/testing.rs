//! A small hand-written machine for tests and benchmarks of the runtime (and
//! of code built on it), until generated machines are at hand.
//!
//! [`Demo`] has one row per behaviour the runtime must handle: ticks, replies
//! (`Reply-Ok` / `Reply-Error`), a transition, a handled event that does not
//! reply, an unhandled event, a panicking action, a failing action,
//! termination, and (with `Demo<true>`) an `Exception` event. A [`Probe`]
//! counts from outside what the machine did.

use std::fmt;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use crate::machine::{Dispatched, Outcome, Reply, StateMachine, Step, Trace};

/// The states of [`Demo`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DemoState {
    Ready,
    Other,
    /// Entered by the `Exception` event.
    Safe,
    /// After `Terminate-The-Program`.
    Ended,
}

impl fmt::Display for DemoState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            DemoState::Ready => "Ready",
            DemoState::Other => "Other",
            DemoState::Safe => "Safe",
            DemoState::Ended => "Ended",
        })
    }
}

/// The events of [`Demo`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DemoEvent {
    /// Counts a tick (internal).
    Tick,
    /// Counts a deadline miss (internal).
    Miss,
    /// Answers `Reply-Ok`.
    Get,
    /// `Reply-Ok` for an even payload, `Reply-Error` for an odd one.
    Check,
    /// Ready <-> Other.
    Toggle,
    /// Handled, no reply.
    Quiet,
    /// Busy for `payload` microseconds, then `Reply-Ok`.
    Work,
    /// No row: unhandled.
    Bogus,
    /// Its action panics.
    Panic,
    /// Its action returns an error.
    Fail,
    /// `Terminate-The-Program`.
    Stop,
    /// The dialog's exception event (handled only by `Demo<true>`).
    Exception,
}

const EVENTS: [DemoEvent; 12] = [
    DemoEvent::Tick,
    DemoEvent::Miss,
    DemoEvent::Get,
    DemoEvent::Check,
    DemoEvent::Toggle,
    DemoEvent::Quiet,
    DemoEvent::Work,
    DemoEvent::Bogus,
    DemoEvent::Panic,
    DemoEvent::Fail,
    DemoEvent::Stop,
    DemoEvent::Exception,
];

impl DemoEvent {
    fn name(self) -> &'static str {
        match self {
            DemoEvent::Tick => "Tick",
            DemoEvent::Miss => "Miss",
            DemoEvent::Get => "Get",
            DemoEvent::Check => "Check",
            DemoEvent::Toggle => "Toggle",
            DemoEvent::Quiet => "Quiet",
            DemoEvent::Work => "Work",
            DemoEvent::Bogus => "Bogus",
            DemoEvent::Panic => "Panic",
            DemoEvent::Fail => "Fail",
            DemoEvent::Stop => "Stop",
            DemoEvent::Exception => "Exception",
        }
    }
}

impl fmt::Display for DemoEvent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Counts, shared with the test, of what a [`Demo`] did.
#[derive(Clone, Debug, Default)]
pub struct Probe {
    ticks: Arc<AtomicU64>,
    misses: Arc<AtomicU64>,
    events: Arc<AtomicU64>,
}

impl Probe {
    pub fn ticks(&self) -> u64 {
        self.ticks.load(Ordering::SeqCst)
    }
    pub fn misses(&self) -> u64 {
        self.misses.load(Ordering::SeqCst)
    }
    /// External events dispatched (ticks included).
    pub fn events(&self) -> u64 {
        self.events.load(Ordering::SeqCst)
    }
}

/// The demo machine; `EXCEPTION` says whether the dialog has an `Exception` event.
#[derive(Debug)]
pub struct Demo<const EXCEPTION: bool = false> {
    state: DemoState,
    started: bool,
    probe: Probe,
}

impl<const EXCEPTION: bool> Default for Demo<EXCEPTION> {
    fn default() -> Self {
        Self::new(Probe::default())
    }
}

impl<const EXCEPTION: bool> Demo<EXCEPTION> {
    pub fn new(probe: Probe) -> Self {
        Demo {
            state: DemoState::Ready,
            started: false,
            probe,
        }
    }

    fn step<T: Trace>(&self, trace: &mut T, event: DemoEvent, from: DemoState, outcome: Outcome) {
        trace.step(&Step {
            event: Some(event.name()),
            from: Some(from.to_string_static()),
            to: self.state.to_string_static(),
            outcome,
        });
    }
}

impl DemoState {
    fn to_string_static(self) -> &'static str {
        match self {
            DemoState::Ready => "Ready",
            DemoState::Other => "Other",
            DemoState::Safe => "Safe",
            DemoState::Ended => "Ended",
        }
    }
}

impl<const EXCEPTION: bool> StateMachine for Demo<EXCEPTION> {
    type State = DemoState;
    type Event = DemoEvent;
    /// A number the actions look at (`Check`, `Work`, `Panic` messages).
    type Payload = u64;

    const NAME: &'static str = "demo";

    fn start<T: Trace>(&mut self, _payload: &u64, trace: &mut T) -> Dispatched {
        self.started = true;
        trace.action("init");
        trace.step(&Step {
            event: None,
            from: None,
            to: self.state.to_string_static(),
            outcome: Outcome::Init,
        });
        Dispatched {
            outcome: Outcome::Init,
            reply: None,
            steps: 1,
            error: None,
        }
    }

    fn dispatch<T: Trace>(&mut self, event: DemoEvent, payload: &u64, trace: &mut T) -> Dispatched {
        if !self.started {
            self.start(payload, trace);
        }
        self.probe.events.fetch_add(1, Ordering::Relaxed);
        let from = self.state;
        let done = |this: &Self, trace: &mut T, outcome, reply| {
            this.step(trace, event, from, outcome);
            Dispatched {
                outcome,
                reply,
                steps: 1,
                error: None,
            }
        };
        if from == DemoState::Ended {
            return done(self, trace, Outcome::Unhandled, None);
        }
        match event {
            DemoEvent::Tick => {
                trace.action("count-tick");
                self.probe.ticks.fetch_add(1, Ordering::Relaxed);
                done(self, trace, Outcome::Internal, None)
            }
            DemoEvent::Miss => {
                trace.action("count-miss");
                self.probe.misses.fetch_add(1, Ordering::Relaxed);
                done(self, trace, Outcome::Internal, None)
            }
            DemoEvent::Get => {
                trace.action("Reply-Ok");
                done(self, trace, Outcome::Internal, Some(Reply::Ok))
            }
            DemoEvent::Check => {
                if payload.is_multiple_of(2) {
                    trace.action("Reply-Ok");
                    done(self, trace, Outcome::Internal, Some(Reply::Ok))
                } else {
                    trace.action("Reply-Error");
                    done(self, trace, Outcome::Internal, Some(Reply::Error))
                }
            }
            DemoEvent::Toggle => {
                trace.action("toggle");
                self.state = match from {
                    DemoState::Other => DemoState::Ready,
                    _ => DemoState::Other,
                };
                self.step(trace, event, from, Outcome::Transition);
                Dispatched {
                    outcome: Outcome::Transition,
                    reply: None,
                    steps: 1,
                    error: None,
                }
            }
            DemoEvent::Quiet => {
                trace.action("noop");
                done(self, trace, Outcome::Internal, None)
            }
            DemoEvent::Work => {
                trace.action("work");
                let until = Instant::now() + Duration::from_micros(*payload);
                while Instant::now() < until {
                    std::hint::spin_loop();
                }
                trace.action("Reply-Ok");
                done(self, trace, Outcome::Internal, Some(Reply::Ok))
            }
            DemoEvent::Panic => {
                trace.action("explode");
                panic!("demo action `explode` panicked (payload {payload})");
            }
            DemoEvent::Fail => {
                trace.action("fail");
                if EXCEPTION {
                    // The generated code raises the Exception event for a failed action.
                    let raised = Outcome::Exception {
                        raised: "Exception",
                    };
                    self.step(trace, event, from, raised);
                    let second = self.dispatch(DemoEvent::Exception, payload, trace);
                    Dispatched {
                        outcome: raised,
                        reply: second.reply,
                        steps: 1 + second.steps,
                        error: second.error,
                    }
                } else {
                    let outcome = Outcome::Error {
                        message: "action `fail` failed",
                    };
                    self.step(trace, event, from, outcome);
                    Dispatched {
                        outcome,
                        reply: None,
                        steps: 1,
                        error: Some("action `fail` failed"),
                    }
                }
            }
            DemoEvent::Stop => {
                trace.action("Terminate-The-Program");
                self.state = DemoState::Ended;
                self.step(trace, event, from, Outcome::Terminated);
                Dispatched {
                    outcome: Outcome::Terminated,
                    reply: None,
                    steps: 1,
                    error: None,
                }
            }
            DemoEvent::Exception if EXCEPTION => {
                trace.action("log-exception");
                trace.action("Reply-Error");
                self.state = DemoState::Safe;
                self.step(trace, event, from, Outcome::Transition);
                Dispatched {
                    outcome: Outcome::Transition,
                    reply: Some(Reply::Error),
                    steps: 1,
                    error: None,
                }
            }
            DemoEvent::Bogus | DemoEvent::Exception => done(self, trace, Outcome::Unhandled, None),
        }
    }

    fn state(&self) -> DemoState {
        self.state
    }

    fn is_terminated(&self) -> bool {
        self.state == DemoState::Ended
    }

    fn exception_event() -> Option<DemoEvent> {
        EXCEPTION.then_some(DemoEvent::Exception)
    }

    fn event_by_name(name: &str) -> Option<DemoEvent> {
        let fold = |s: &str| s.to_ascii_lowercase().replace('-', "_");
        let wanted = fold(name);
        EVENTS.into_iter().find(|e| fold(e.name()) == wanted)
    }
}
