//! The supervisors' actions as the whole rig needs them: the teleop and
//! tracker actions with a hook that measures each control or tracking
//! cycle's wall-clock time and hands the teleop log back when the machine
//! shuts down; the tracker's links out (poses to the view controller,
//! the predicted contact to the teleop controller).
//!
//! Only glue: every action is forwarded unchanged to the supervisor's own
//! actions (`rig::teleop::TeleopActions`, `tracker::supervisor::TrackerActions`).

use crate::teleop::io::ContactEstimate;
use crate::teleop::io::RigIo;
use crate::teleop::supervisor::{
    self as teleop_sup, Event as TeleopEvent, TeleopActions, TeleopLog,
};
use crate::tracker::supervisor::TrackedPoses;
use crate::tracker::supervisor::{
    Event as TrackerEvent, TrackerActions, TrackerInput, tracker as tracker_fsm,
};
use crate::view::{Event as ViewEvent, ObjectPose, ViewInput};
use crate::wiring::ports::Late;
use crate::world::display::CameraPanel;
use drivers::can::LinkCounters;
use nalgebra::{Isometry3, Vector3};
use runtime::board::{BoardReader, BoardWriter};
use runtime::machine::{ActionResult, Ctx};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// What the teleop actions hand back when the machine shuts down.
#[derive(Debug, Clone, Default)]
pub struct TeleopHandback {
    pub log: TeleopLog,
    pub link: LinkCounters,
}

impl TeleopHandback {
    /// What the teleop machine left in `slot` when it shut down.
    pub fn take(slot: &Mutex<Option<TeleopHandback>>) -> Result<TeleopHandback, String> {
        slot.lock()
            .map_err(|_| "the teleop log was poisoned".to_string())?
            .take()
            .ok_or_else(|| "the teleop machine did not hand back its log".to_string())
    }
}

/// Wall-clock time of each cycle (microseconds), per supervisor.
#[derive(Debug, Clone, Default)]
pub struct CycleTimes {
    /// Teleop: the actions of one 1 kHz tick (CAN frame exchange, safety
    /// checks, the force-reflection cycle; the physics is the world's).
    pub teleop_us: Vec<f64>,
    /// Tracker: one tracking cycle over the three cameras.
    pub tracker_us: Vec<f64>,
    /// Grabber: one synchronised set of images (rendered in simulation).
    pub render_us: Vec<f64>,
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
    reflected: Option<BoardWriter<Vector3<f64>>>,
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
            reflected: None,
        }
    }

    /// Publish the force reflected to the master after every tick, in the
    /// slave's axes (for the viewer).
    pub fn with_reflected(mut self, out: BoardWriter<Vector3<f64>>) -> Self {
        self.reflected = Some(out);
        self
    }

    /// Record the tick in progress, if any.
    fn end_tick(&mut self) {
        if let Some(spent) = self.tick.take()
            && let Ok(mut t) = self.times.lock()
        {
            t.teleop_us.push(spent.as_secs_f64() * 1e6);
        }
        if let (Some(out), Some(r)) = (self.reflected.as_mut(), self.actions.last_reflected) {
            let alignment = &self.actions.config.forward.alignment;
            out.publish(alignment.to_slave(&r.fixed_rows::<3>(0).into_owned()));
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

/// How the tracked peg's end meets the block below it: the tracker's
/// prediction of the distance to contact for the impact control.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactGeometry {
    /// Index of the peg and of the hole (the block's mouth) among the tracker's objects.
    pub peg: usize,
    pub hole: usize,
    /// The peg end's radius below its frame origin, the bore's radius and depth (m).
    pub tip_radius: f64,
    pub hole_radius: f64,
    pub hole_depth: f64,
    /// The tracker's position accuracy (m, one sigma).
    pub sigma: f64,
}

impl ContactGeometry {
    /// The peg end's height above what it would touch moving straight
    /// down: the hole's floor when it is over the bore, else the block's top.
    pub fn distance(&self, peg: &Isometry3<f64>, hole: &Isometry3<f64>) -> f64 {
        let (tip, mouth) = (peg.translation.vector, hole.translation.vector);
        let above_mouth = (tip.z - self.tip_radius) - mouth.z;
        let over_bore = (tip.xy() - mouth.xy()).norm() + self.tip_radius <= self.hole_radius;
        if over_bore {
            above_mouth + self.hole_depth
        } else {
            above_mouth
        }
    }
}

/// Where the tracker's results go besides its own pose board.
pub struct TrackerLinks {
    /// Its own pose board, read back after each cycle.
    pub poses: BoardReader<TrackedPoses>,
    /// The view controller's mailbox (Pose-Update).
    pub view: Late<ViewEvent, ViewInput>,
    /// The predicted contact, for the teleop controller.
    pub contact: BoardWriter<ContactEstimate>,
    pub geometry: ContactGeometry,
}

/// The tracker actions with each tracking cycle timed and its results sent on.
pub struct TimedTracker {
    pub actions: TrackerActions,
    times: SharedTimes,
    links: Option<TrackerLinks>,
    sent: u64,
    panel: Option<CameraPanel>,
}

impl TimedTracker {
    pub fn new(actions: TrackerActions, times: SharedTimes) -> Self {
        TimedTracker {
            actions,
            times,
            links: None,
            sent: 0,
            panel: None,
        }
    }

    /// Draw the viewer's camera panel after the tracking cycles.
    pub fn with_panel(mut self, panel: CameraPanel) -> Self {
        self.panel = Some(panel);
        self
    }

    /// Post every newly published set of poses to the view controller and
    /// publish the predicted contact.
    pub fn with_links(mut self, links: TrackerLinks) -> Self {
        self.links = Some(links);
        self
    }

    fn send_on(&mut self) {
        let Some(links) = self.links.as_mut() else {
            return;
        };
        let Some(poses) = links.poses.newer_than(self.sent) else {
            return;
        };
        self.sent = poses.version;
        let objects = &poses.value.objects;
        let g = links.geometry;
        if let (Some(peg), Some(hole)) = (objects.get(g.peg), objects.get(g.hole)) {
            links
                .contact
                .publish(Some((g.distance(&peg.pose, &hole.pose), g.sigma)));
        }
        let shown = objects
            .iter()
            .map(|o| ObjectPose {
                name: o.name.clone(),
                pose: o.pose,
            })
            .collect();
        links
            .view
            .post(ViewEvent::PoseUpdate, ViewInput::Objects(shown));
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
        self.send_on();
        if let (Some(panel), TrackerInput::Frame(set)) = (self.panel.as_mut(), ctx.payload()) {
            panel.after_cycle(&self.actions.tracker, set);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_contact_is_the_floor_over_the_bore_and_the_top_beside_it() {
        let g = ContactGeometry {
            peg: 1,
            hole: 0,
            tip_radius: 0.005,
            hole_radius: 0.01,
            hole_depth: 0.04,
            sigma: 0.001,
        };
        let hole = Isometry3::translation(0.5, 0.0, 0.1);
        let over = Isometry3::translation(0.5, 0.002, 0.135);
        assert!((g.distance(&over, &hole) - 0.07).abs() < 1e-12);
        let beside = Isometry3::translation(0.53, 0.0, 0.135);
        assert!((g.distance(&beside, &hole) - 0.03).abs() < 1e-12);
    }
}
