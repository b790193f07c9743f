//! The three supervisors' actions as the whole-rig run needs them: the
//! teleop and tracker actions with a hook that measures each control or
//! tracking cycle's wall-clock time and hands the teleop log back when the
//! machine shuts down; the view controller's link to the teleop controller.
//!
//! Only glue: every action is forwarded unchanged to the supervisor's own
//! actions (`rig::teleop::TeleopActions`, `tracker::supervisor::TrackerActions`).

use crate::rig::io::RigIo;
use crate::rig::teleop::{self as teleop_sup, Event as TeleopEvent, TeleopActions, TeleopLog};
use crate::tracker::supervisor::{
    Event as TrackerEvent, TrackerActions, TrackerInput, tracker as tracker_fsm,
};
use crate::view::{TeleopLink, TeleopMessage};
use drivers::can::LinkCounters;
use runtime::machine::{ActionResult, Ctx};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// What the teleop actions hand back when the machine shuts down.
#[derive(Debug, Clone, Default)]
pub struct TeleopHandback {
    pub log: TeleopLog,
    pub link: LinkCounters,
}

/// Wall-clock time of each cycle (microseconds), per supervisor.
#[derive(Debug, Clone, Default)]
pub struct CycleTimes {
    /// Teleop: the actions of one 1 kHz tick (CAN exchange with the simulated
    /// devices and their physics, safety checks, the force-reflection cycle).
    pub teleop_us: Vec<f64>,
    /// Tracker: one tracking cycle over the three cameras.
    pub tracker_us: Vec<f64>,
    /// Tracker failures recorded by the machine.
    pub tracker_failures: Vec<String>,
}

/// Shared between the actions (inside their processes) and the run.
pub type SharedTimes = Arc<Mutex<CycleTimes>>;

/// The teleop actions, timed per tick, handing their log back on `Shutdown`.
///
/// Each forwarded action adds its own wall-clock time to the tick's; a
/// tick's total is recorded when the next one starts (every tick begins with
/// Exchange-Frames), so other processes' work in between is not counted.
pub struct TimedTeleop<IO: RigIo> {
    pub actions: TeleopActions<IO>,
    times: SharedTimes,
    handback: Arc<Mutex<Option<TeleopHandback>>>,
    tick: Option<Duration>,
}

impl<IO: RigIo> TimedTeleop<IO> {
    pub fn new(
        actions: TeleopActions<IO>,
        times: SharedTimes,
        handback: Arc<Mutex<Option<TeleopHandback>>>,
    ) -> Self {
        TimedTeleop {
            actions,
            times,
            handback,
            tick: None,
        }
    }

    /// Record the tick in progress, if any.
    fn end_tick(&mut self) {
        if let Some(spent) = self.tick.take()
            && let Ok(mut t) = self.times.lock()
        {
            t.teleop_us.push(spent.as_secs_f64() * 1e6);
        }
    }

    fn timed(
        &mut self,
        ctx: &mut TC<'_>,
        action: impl FnOnce(&mut TeleopActions<IO>, &mut TC<'_>) -> ActionResult,
    ) -> ActionResult {
        let start = Instant::now();
        let r = action(&mut self.actions, ctx);
        if let Some(t) = self.tick.as_mut() {
            *t += start.elapsed();
        }
        r
    }
}

type TC<'a> = Ctx<'a, TeleopEvent, ()>;

macro_rules! forward_teleop {
    ($($name:ident),* $(,)?) => {
        $(
            fn $name(&mut self, ctx: &mut TC<'_>) -> ActionResult {
                self.timed(ctx, |a, ctx| teleop_sup::teleop::Actions::$name(a, ctx))
            }
        )*
    };
}

impl<IO: RigIo> teleop_sup::teleop::Actions for TimedTeleop<IO> {
    type Payload = ();

    fn exchange_frames(&mut self, ctx: &mut TC<'_>) -> ActionResult {
        self.end_tick();
        self.tick = Some(Duration::ZERO);
        self.timed(ctx, |a, ctx| {
            teleop_sup::teleop::Actions::exchange_frames(a, ctx)
        })
    }

    forward_teleop!(
        wait_for_devices,
        engage_cycle,
        check_safety,
        check_buttons,
        hold_slave,
        reindex,
        position_force_cycle,
        rate_force_cycle,
        impact_cycle,
        release_master,
        record_fault,
        clear_faults,
    );

    fn zero_efforts(&mut self, ctx: &mut TC<'_>) -> ActionResult {
        if ctx.event() == Some(TeleopEvent::Shutdown) {
            self.end_tick();
            if let Ok(mut out) = self.handback.lock() {
                *out = Some(TeleopHandback {
                    log: self.actions.log.clone(),
                    link: self.actions.io.link_counters(),
                });
            }
        }
        self.timed(ctx, |a, ctx| {
            teleop_sup::teleop::Actions::zero_efforts(a, ctx)
        })
    }
}

type KC<'a> = Ctx<'a, TrackerEvent, TrackerInput>;

/// The tracker actions with each tracking cycle timed.
pub struct TimedTracker {
    pub actions: TrackerActions,
    times: SharedTimes,
}

impl TimedTracker {
    pub fn new(actions: TrackerActions, times: SharedTimes) -> Self {
        TimedTracker { actions, times }
    }
}

impl tracker_fsm::Actions for TimedTracker {
    type Payload = TrackerInput;

    fn start_tracking(&mut self, ctx: &mut KC<'_>) -> ActionResult {
        tracker_fsm::Actions::start_tracking(&mut self.actions, ctx)
    }

    fn initialise_pose(&mut self, ctx: &mut KC<'_>) -> ActionResult {
        tracker_fsm::Actions::initialise_pose(&mut self.actions, ctx)
    }

    fn execute_tracking_cycle(&mut self, ctx: &mut KC<'_>) -> ActionResult {
        let start = Instant::now();
        let r = tracker_fsm::Actions::execute_tracking_cycle(&mut self.actions, ctx);
        if let Ok(mut t) = self.times.lock() {
            t.tracker_us.push(start.elapsed().as_secs_f64() * 1e6);
        }
        r
    }

    fn record_failure(&mut self, ctx: &mut KC<'_>) -> ActionResult {
        let r = tracker_fsm::Actions::record_failure(&mut self.actions, ctx);
        if let (Some(last), Ok(mut t)) = (self.actions.log.failures.last(), self.times.lock()) {
            t.tracker_failures.push(last.clone());
        }
        r
    }
}

/// The view controller's way to the teleop controller in this run: the
/// messages are kept (the teleop controller takes its camera-move mode from
/// the master's buttons itself).
#[derive(Debug, Clone, Default)]
pub struct SharedLink {
    pub sent: Arc<Mutex<Vec<TeleopMessage>>>,
}

impl TeleopLink for SharedLink {
    fn send(&mut self, message: TeleopMessage) {
        if let Ok(mut s) = self.sent.lock() {
            s.push(message);
        }
    }
}
