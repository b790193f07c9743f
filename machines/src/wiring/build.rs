//! The simulated rig's processes and links, started on one executor by the
//! names of [`super::NODES`] and [`super::LINKS`].
//!
//! Order matters on `Sim` (ticks due together fire in the order processes
//! were added): teleop first (reads the devices' answers to its last sync,
//! sends this cycle's commands and sync), then the world (steps the
//! physics on those commands, answers, publishes the truth), then the
//! grabber on the camera grid (renders what the truth says and posts a
//! `Frame`; the tracker and the view controller take their mail at the same
//! instant), then the operator a microsecond later (it looks at the display
//! those produced).

use super::crossings::Crossings;
use super::grabber::{self, GrabberActions, Rendered};
use super::operator::{self, OperatorActions, OperatorStatus};
use super::ports::{Late, ToTeleop, ToView};
use super::world::{self, WorldActions};
use super::{CONTACT, DISPLAY, GRABBER, HAND, OPERATOR, TELEOP, TRACKER, TRUTH, VIEW, WORLD};
use crate::run::hooks::{
    ContactGeometry, SharedTimes, TeleopHandback, TimedTeleop, TimedTracker, TrackerLinks,
};
use crate::run::watch::Watched;
use crate::run::whole_rig::WholeRig;
use crate::teleop::io::ContactEstimate;
use crate::teleop::supervisor::{
    Event as TeleopEvent, Machine as TeleopMachine, State as TeleopState, TeleopActions,
    TeleopConfig,
};
use crate::tracker::supervisor::{
    Event as TrackerEvent, LockPolicy, Machine as TrackerMachine, State as TrackerState,
    TrackedPoses, TrackerActions, TrackerInput,
};
use crate::view::{
    Event as ViewEvent, Machine as ViewMachine, State as ViewState, ViewActions, ViewConfig,
    ViewFrame, ViewInput,
};
use crate::world::devices::FaultSchedule;
use crate::world::display::{self, Taps};
use crate::world::io::{HandInput, Truth, WorkcellIo};
use crate::world::layout::Workcell;
use crate::world::operator::{HandMapping, operator_config};
use drivers::can::{SimCanDevices, VirtualBus};
use drivers::sim::{RigConfig, SimRig};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use runtime::board::{BoardReader, board};
use runtime::{Address, Executor, ExecutorKind, Notice, Process, RealTime, Reply, Timer, Tracer};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tracking::tracker::{Tracker, TrackerConfig};
use view::model_operator::ModelOperator;
use view::viewpoint::{ViewPair, Viewpoint};

/// How often the teleop controller samples the master for the view
/// controller while it steers the camera: the thesis's 25 Hz.
const VIEW_SAMPLE_HZ: f64 = 25.0;

/// On `Threads`: cycles without an answer from the simulated world before
/// teleop counts a device silent (50 ms).
const SIMULATED_SILENCE_CYCLES: u32 = 50;

/// The same with the world on another host: the CAN frames then also
/// cross the transport, whose threads are ordinary ones (250 ms).
const HOSTED_SILENCE_CYCLES: u32 = 250;

/// The operator looks this long after the camera grid (see the module docs).
const OPERATOR_PHASE: Duration = Duration::from_micros(1);

/// The rig, running.
pub struct Wired {
    pub executor: Executor,
    pub teleop: Address<TeleopEvent, ()>,
    pub tracker: Address<TrackerEvent, TrackerInput>,
    pub view: Address<ViewEvent, ViewInput>,
    pub grabber: Address<grabber::Event, ()>,
    pub world: Address<world::Event, ()>,
    pub operator: Address<operator::Event, ()>,
    pub notices: crossbeam_channel::Receiver<Notice>,
    pub tracer: Tracer,
    pub times: SharedTimes,
    pub handback: Arc<Mutex<Option<TeleopHandback>>>,
    pub states: States,
    /// The world's truth (for the results only: no process but the grabber reads it).
    pub truth: BoardReader<Truth>,
    pub poses: BoardReader<TrackedPoses>,
    pub display: BoardReader<ViewFrame>,
    pub status: BoardReader<OperatorStatus>,
    pub cell: Workcell,
    /// The tracker's index of the hole and of the peg.
    pub hole_index: usize,
    pub peg_index: usize,
    /// On `Threads`: what real-time scheduling the teleop thread gets here.
    pub realtime: Option<String>,
    /// The links' counters, for the run's accounting.
    pub probes: crate::faults::Probes,
    /// The virtual CAN bus between teleop and the devices (its log records the frames).
    pub bus: drivers::can::VirtualBus,
    /// What the web viewer reads from the running rig.
    pub taps: Taps,
}

impl Wired {
    /// End the run: ask every process to end, take each supervisor's state
    /// as the run left it, and let the executor settle (then shut it down).
    pub fn end(&mut self) -> Vec<(String, String)> {
        self.ask_to_end();
        let states = self
            .states
            .now()
            .into_iter()
            .map(|(p, s)| (p.to_string(), s))
            .collect();
        self.executor.settle();
        states
    }

    /// Ask each process to end through its own mailbox: the operator and
    /// the cameras first, then the controller, and the world (the devices)
    /// last, so that no controller cycle finds its devices gone.
    fn ask_to_end(&self) {
        end_in_order(
            Some(&self.operator),
            Some(&self.grabber),
            Some(&self.teleop),
            Some(&self.tracker),
            Some(&self.view),
            Some(&self.world),
        );
    }
}

/// Ask each process given to end through its own mailbox: the operator and
/// the cameras first, then the controller, and the world (the devices)
/// last, so that no controller cycle finds its devices gone.
fn end_in_order(
    operator: Option<&Address<operator::Event, ()>>,
    grabber: Option<&Address<grabber::Event, ()>>,
    teleop: Option<&Address<TeleopEvent, ()>>,
    tracker: Option<&Address<TrackerEvent, TrackerInput>>,
    view: Option<&Address<ViewEvent, ViewInput>>,
    world: Option<&Address<world::Event, ()>>,
) {
    if let Some(a) = operator {
        let _ = a.post(operator::Event::Shutdown, ());
    }
    if let Some(a) = grabber {
        let _ = a.post(grabber::Event::Shutdown, ());
    }
    if let Some(a) = teleop {
        let _ = a.post(TeleopEvent::Shutdown, ());
    }
    if let Some(a) = tracker {
        let _ = a.post(TrackerEvent::Shutdown, TrackerInput::None);
    }
    if let Some(a) = view {
        let _ = a.post(ViewEvent::Shutdown, ViewInput::Nothing);
    }
    if let Some(a) = world {
        let _ = a.post(world::Event::Shutdown, ());
    }
}

/// Each supervisor's state, as it runs.
pub struct States {
    pub teleop: BoardReader<TeleopState>,
    pub tracker: BoardReader<TrackerState>,
    pub view: BoardReader<ViewState>,
}

impl States {
    /// In the order teleop, tracker, view.
    pub fn now(&self) -> [(&'static str, String); 3] {
        [
            (TELEOP, self.teleop.get().to_string()),
            (TRACKER, self.tracker.get().to_string()),
            (VIEW, self.view.get().to_string()),
        ]
    }
}

/// Start every process of the simulated rig on `kind`, linked as
/// [`super::LINKS`] says, and turn the tracker on.
pub fn build(rig: &WholeRig, kind: ExecutorKind) -> Result<Wired, String> {
    build_with(rig, kind, Crossings::one_process())?.complete()
}

/// The processes one [`Crossings`] runs here, started on `kind`: the whole
/// rig in one process, or one host's share. Each process is made the same
/// way either way; only the ends of the links that leave this host differ.
pub fn build_with(rig: &WholeRig, kind: ExecutorKind, mut c: Crossings) -> Result<Built, String> {
    if c.here(GRABBER) != c.here(TRACKER) {
        // Three cameras' images at 25 Hz stay beside the tracker.
        return Err("the frame grabber and the tracker must run on one host".into());
    }
    let mut rig_config = RigConfig {
        seed: rig.seed,
        ..RigConfig::default()
    };
    let cell = Workcell::new(rig.spec, &rig_config);
    rig_config.environment = cell.environment();
    rig_config.slave_start = cell.slave_start;
    let mut teleop_config = TeleopConfig {
        puma: rig_config.puma.clone(),
        master: rig_config.master.clone(),
        ..TeleopConfig::default()
    };
    teleop_config.backward.force_ratio = rig.force_ratio;
    teleop_config.forward.scale = rig.motion_scale;
    if kind == ExecutorKind::Threads {
        // The simulated world is a thread of an ordinary machine, which
        // can stall for milliseconds under load; real devices cannot. The
        // SocketCAN rig and `Sim` keep the controller's 3 cycles.
        teleop_config.silence_cycles = if c.here(WORLD) {
            SIMULATED_SILENCE_CYCLES
        } else {
            HOSTED_SILENCE_CYCLES
        };
    }
    let mapping = HandMapping {
        start_hand: cell.peg_start,
        home: rig_config.master.home(),
        alignment: teleop_config.forward.alignment,
        scale: teleop_config.forward.scale,
    };
    let camera_period = Duration::from_secs_f64(1.0 / rig.camera_hz);
    let threads = kind == ExecutorKind::Threads;

    let tracer = Tracer::ring(rig.trace_capacity);
    let mut ex = Executor::new(kind);
    let notices = ex.notices();
    let times = SharedTimes::default();
    let spawn = |name: &str, e: std::io::Error| format!("cannot start {name}: {e}");

    // Boards (one writer each; an end whose other side runs on another
    // host is joined to it) and late addresses for links that point at
    // processes started later or elsewhere.
    let (hand_out, hand_in) = board(HandInput::default());
    let hand_out = c.board_out(OPERATOR, HAND, hand_out)?;
    let hand_in = c.board_in(OPERATOR, HAND, hand_in, HandInput::default())?;
    let truth0 = Truth {
        t: 0.0,
        peg: cell.peg_start,
        contact: Vector3::zeros(),
        peak_contact: 0.0,
        q: cell.slave_start,
    };
    let (truth_out, truth_in) = board(truth0);
    let truth_out = c.board_out(WORLD, TRUTH, truth_out)?;
    let truth_in = c.board_in(WORLD, TRUTH, truth_in, truth0)?;
    let (contact_out, contact_in) = board::<ContactEstimate>(None);
    let contact_out = c.board_out(TRACKER, CONTACT, contact_out)?;
    let contact_in = c.board_in(TRACKER, CONTACT, contact_in, None)?;
    let (poses_out, poses_in) = board(TrackedPoses::default());
    let (display_out, display_in) = board(ViewFrame::default());
    let display_out = c.board_out(VIEW, DISPLAY, display_out)?;
    let display_in = c.board_in(VIEW, DISPLAY, display_in, ViewFrame::default())?;
    let (status_out, status_in) = board(OperatorStatus::default());
    let (taps, tap_out) = display::taps(&tracer, &times, &poses_in);
    let to_view = Late::<ViewEvent, ViewInput>::default();
    let to_teleop = Late::<TeleopEvent, ()>::default();
    let to_tracker = Late::<TrackerEvent, TrackerInput>::default();
    c.mail_to::<ViewCodec>(&to_view, VIEW)?;
    c.mail_to::<TeleopCodec>(&to_teleop, TELEOP)?;

    // The virtual CAN bus: the controller's end (teleop), the devices' end
    // (the world), bridged when they run on two hosts.
    let bus = VirtualBus::new(rig_config.seed ^ 0xCA4);
    let sim = SimRig::new(rig_config.clone());
    let leg_mid = sim.master.arm.legs();
    let mut faults = FaultSchedule::new(rig.faults.injections());
    let flooded = Default::default();
    let mut probes = None;
    let mut realtime = None;
    let handback = Arc::new(Mutex::new(None::<TeleopHandback>));

    // teleop: the controller's end of the bus, the tracker's contact.
    let (mut teleop, mut teleop_state) = (None, None);
    if c.here(TELEOP) {
        let mut io = WorkcellIo::new(&bus, rig.layout, leg_mid)
            .with_panics(faults.take_driver_panics())
            .with_silence_limit(teleop_config.silence_cycles);
        probes = Some(crate::faults::Probes::of(&bus, io.node(), &flooded));
        let sample_every = (1.0 / (VIEW_SAMPLE_HZ * teleop_config.period_s)).round() as u64;
        let actions = TeleopActions::new(io, teleop_config)
            .with_contact(contact_in)
            .with_view(Box::new(ToView(to_view.clone())), sample_every);
        let (machine, state) = Watched::new(TeleopMachine::new(
            TimedTeleop::new(actions, times.clone(), handback.clone())
                .with_reflected(tap_out.reflected),
        ));
        let mut process = Process::new(TELEOP, machine, ())
            .timer(Timer::every(
                Duration::from_millis(1),
                TeleopEvent::Tick,
                (),
            ))
            .tracer(&tracer);
        if threads {
            // Refused without privileges: the rig then runs with normal
            // scheduling, and the summary says why.
            let rt = RealTime::default();
            realtime = Some(runtime::realtime::probe(&rt).describe(&rt));
            process = process.realtime(rt);
        }
        let address = ex.add(process).map_err(|e| spawn(TELEOP, e))?;
        to_teleop.set(address.clone());
        c.serve::<TeleopCodec>(TELEOP, &address)?;
        (teleop, teleop_state) = (Some(address), Some(state));
    }

    // world: the devices on their end of the bus, stepped on their own
    // 1 kHz timer; the hand on the master; the truth out.
    let mut world = None;
    if c.here(WORLD) {
        let devices = SimCanDevices::new(sim, vec![bus.attach()], rig.layout, leg_mid);
        let world_actions =
            WorldActions::new(devices, &bus, hand_in, truth_out, cell.tool_to_peg())
                .with_faults(faults);
        // Untraced: the world is the simulation, not a supervisor (one state,
        // one event, a thousand records a second), and on `Threads` its
        // real-time thread must not wait on the trace's lock, which the
        // ordinary threads hold too (a preempted holder would stall the
        // devices and teleop would see them silent).
        let mut process =
            Process::new(WORLD, world::Machine::new(world_actions), ()).timer(Timer::every(
                Duration::from_secs_f64(1.0 / rig_config.sample_rate_hz),
                world::Event::Step,
                (),
            ));
        if threads {
            // The devices answer every cycle, as real ones do: the world is as
            // real-time as the controller it serves (or neither is).
            process = process.realtime(RealTime::default());
        }
        world = Some(ex.add(process).map_err(|e| spawn(WORLD, e))?);
    }
    if c.here(TELEOP) || c.here(WORLD) {
        c.can(&bus, TELEOP, WORLD)?;
    }

    // tracker: the three cameras' frames in, poses out to the view and
    // the predicted contact to teleop.
    let (mut tracker, mut tracker_state, mut indices) = (None, None, None);
    if c.here(TRACKER) {
        let mut t = Tracker::new(
            cell.cameras.iter().map(|v| v.camera).collect(),
            TrackerConfig {
                frame_interval: camera_period.as_secs_f64(),
                // The operator's ballistic reach accelerates the peg at several
                // m/s^2: the filter must allow for it or the gate loses the peg.
                process_noise: tracking::kalman::ProcessNoise {
                    translation: 3.0,
                    ..tracking::kalman::ProcessNoise::default()
                },
                seed: rig.seed,
                ..TrackerConfig::default()
            },
        );
        let hole_index = t.add_object("hole", cell.block_model(), cell.hole);
        let peg_index = t.add_object("peg", cell.peg_model(), cell.peg_start);
        let links = TrackerLinks {
            poses: poses_in.clone(),
            view: to_view.clone(),
            contact: contact_out,
            geometry: ContactGeometry {
                peg: peg_index,
                hole: hole_index,
                tip_radius: cell.tip_radius,
                hole_radius: cell.spec.hole_radius,
                hole_depth: cell.spec.hole_depth,
                sigma: rig.tracker_sigma,
            },
        };
        let (machine, state) = Watched::new(TrackerMachine::new(
            TimedTracker::new(
                TrackerActions::new(t, LockPolicy::default(), poses_out),
                times.clone(),
            )
            .with_links(links)
            .with_panel(tap_out.panel),
        ));
        let address = ex
            .add(Process::new(TRACKER, machine, TrackerInput::None).tracer(&tracer))
            .map_err(|e| spawn(TRACKER, e))?;
        to_tracker.set(address.clone());
        (tracker, tracker_state, indices) =
            (Some(address), Some(state), Some((hole_index, peg_index)));
    }

    // view: two viewpoints on the task; the master handed over by teleop.
    let (mut view, mut view_state) = (None, None);
    if c.here(VIEW) {
        let target =
            Point3::from((cell.hole.translation.vector + cell.peg_start.translation.vector) * 0.5);
        let views = ViewPair::new(
            Viewpoint::new(target, 0.0, 0.6),
            Viewpoint::new(target, std::f64::consts::FRAC_PI_2, 0.8),
        );
        let view_actions = ViewActions::new(
            ToTeleop(to_teleop.clone()),
            views,
            ViewConfig {
                tracker_period: camera_period.as_secs_f64(),
                ..ViewConfig::default()
            },
        )
        .map_err(|e| format!("view controller: {e}"))?
        .with_board(display_out);
        let (machine, state) = Watched::new(ViewMachine::new(view_actions));
        let address = ex
            .add(Process::new(VIEW, machine, ViewInput::Nothing).tracer(&tracer))
            .map_err(|e| spawn(VIEW, e))?;
        to_view.set(address.clone());
        c.serve::<ViewCodec>(VIEW, &address)?;
        (view, view_state) = (Some(address), Some(state));
    }

    if let Some(tracker) = &tracker {
        // The tracker is told its cameras are there, given its first poses
        // (off by `init_error`, as picked by hand) and turned on.
        let timeout = Duration::from_millis(100);
        tracker
            .post(TrackerEvent::CameraFound, TrackerInput::None)
            .map_err(|e| format!("{TRACKER}: {e}"))?;
        let init = vec![
            perturbed(&cell.hole, rig.init_error),
            perturbed(&cell.peg_start, rig.init_error),
        ];
        for (event, input) in [
            (TrackerEvent::InitPose, TrackerInput::Poses(init)),
            (TrackerEvent::TurnTrackerOn, TrackerInput::None),
        ] {
            match ex.send(tracker, event, input, timeout) {
                Ok(Reply::Ok) => {}
                Ok(Reply::Error) => return Err(format!("{TRACKER} refused {event}")),
                Err(e) => return Err(format!("{TRACKER}: {e}")),
            }
        }
    }

    // grabber: the cameras on their own grid, the first frame now.
    let mut grabber = None;
    if c.here(GRABBER) {
        let size = cell.cameras.first().map_or((0, 0), |v| (v.width, v.height));
        let cameras: Box<dyn grabber::Cameras> =
            match rig
                .cameras
                .open(cell.cameras.len(), size.0, size.1, camera_period)?
            {
                Some(source) => Box::new(source),
                None => Box::new(
                    Rendered::new(&cell, rig.seed, truth_in.clone()).planted_by(&rig.faults),
                ),
            };
        let cameras = crate::faults::cameras(cameras, &rig.faults, &to_tracker, &flooded);
        if let Some(probes) = probes.as_mut() {
            probes.mail_links(&to_tracker, &to_view, &to_teleop);
        }
        let grabber_actions =
            GrabberActions::new(cameras, to_tracker, camera_period, times.clone());
        grabber = Some(
            ex.add(
                Process::new(GRABBER, grabber::Machine::new(grabber_actions), ())
                    .timer(
                        Timer::every(camera_period, grabber::Event::Grab, ())
                            .first_after(Duration::ZERO),
                    )
                    .tracer(&tracer),
            )
            .map_err(|e| spawn(GRABBER, e))?,
        );
    }

    // operator: looks at the display, moves the hand on the master.
    let mut operator = None;
    if c.here(OPERATOR) {
        let model = ModelOperator::new(
            operator_config(&rig.operator, &cell),
            rig.seed,
            cell.peg_start,
        );
        let operator_actions = OperatorActions::new(
            model,
            mapping,
            rig.glance,
            rig.operator.sample_hz,
            display_in.clone(),
            hand_out,
            status_out,
        );
        let look = Duration::from_secs_f64(1.0 / rig.operator.sample_hz);
        operator = Some(
            ex.add(
                Process::new(OPERATOR, operator::Machine::new(operator_actions), ())
                    .timer(
                        Timer::every(look, operator::Event::Look, ()).first_after(OPERATOR_PHASE),
                    )
                    .tracer(&tracer),
            )
            .map_err(|e| spawn(OPERATOR, e))?,
        );
    }

    Ok(Built {
        executor: ex,
        teleop,
        tracker,
        view,
        grabber,
        world,
        operator,
        notices,
        tracer,
        times,
        handback,
        states: PartialStates {
            teleop: teleop_state,
            tracker: tracker_state,
            view: view_state,
        },
        truth: truth_in,
        poses: poses_in,
        display: display_in,
        status: status_in,
        cell,
        indices,
        realtime,
        bus,
        probes,
        taps,
        crossings: c,
    })
}

/// What [`build_with`] started: the processes that run here (the others
/// are `None`), and the boards as this host sees them.
pub struct Built {
    pub executor: Executor,
    pub teleop: Option<Address<TeleopEvent, ()>>,
    pub tracker: Option<Address<TrackerEvent, TrackerInput>>,
    pub view: Option<Address<ViewEvent, ViewInput>>,
    pub grabber: Option<Address<grabber::Event, ()>>,
    pub world: Option<Address<world::Event, ()>>,
    pub operator: Option<Address<operator::Event, ()>>,
    pub notices: crossbeam_channel::Receiver<Notice>,
    pub tracer: Tracer,
    pub times: SharedTimes,
    pub handback: Arc<Mutex<Option<TeleopHandback>>>,
    pub states: PartialStates,
    pub truth: BoardReader<Truth>,
    pub poses: BoardReader<TrackedPoses>,
    pub display: BoardReader<ViewFrame>,
    pub status: BoardReader<OperatorStatus>,
    pub cell: Workcell,
    /// The tracker's index of the hole and of the peg, where it runs.
    pub indices: Option<(usize, usize)>,
    pub realtime: Option<String>,
    /// Where the controller runs: the links' counters.
    pub probes: Option<crate::faults::Probes>,
    pub bus: VirtualBus,
    pub taps: Taps,
    /// The ends of the links that leave this host (kept open while it runs).
    pub crossings: Crossings,
}

/// The supervisors' states, of those that run here.
pub struct PartialStates {
    pub teleop: Option<BoardReader<TeleopState>>,
    pub tracker: Option<BoardReader<TrackerState>>,
    pub view: Option<BoardReader<ViewState>>,
}

impl PartialStates {
    /// In the order teleop, tracker, view, of those here.
    pub fn now(&self) -> Vec<(&'static str, String)> {
        let mut out = Vec::new();
        if let Some(s) = &self.teleop {
            out.push((TELEOP, s.get().to_string()));
        }
        if let Some(s) = &self.tracker {
            out.push((TRACKER, s.get().to_string()));
        }
        if let Some(s) = &self.view {
            out.push((VIEW, s.get().to_string()));
        }
        out
    }
}

impl Built {
    /// The whole rig, every process here.
    fn complete(self) -> Result<Wired, String> {
        let missing = |what: &str| format!("the whole rig was built without {what}");
        let (hole_index, peg_index) = self.indices.ok_or_else(|| missing(TRACKER))?;
        Ok(Wired {
            executor: self.executor,
            teleop: self.teleop.ok_or_else(|| missing(TELEOP))?,
            tracker: self.tracker.ok_or_else(|| missing(TRACKER))?,
            view: self.view.ok_or_else(|| missing(VIEW))?,
            grabber: self.grabber.ok_or_else(|| missing(GRABBER))?,
            world: self.world.ok_or_else(|| missing(WORLD))?,
            operator: self.operator.ok_or_else(|| missing(OPERATOR))?,
            notices: self.notices,
            tracer: self.tracer,
            times: self.times,
            handback: self.handback,
            states: States {
                teleop: self.states.teleop.ok_or_else(|| missing(TELEOP))?,
                tracker: self.states.tracker.ok_or_else(|| missing(TRACKER))?,
                view: self.states.view.ok_or_else(|| missing(VIEW))?,
            },
            truth: self.truth,
            poses: self.poses,
            display: self.display,
            status: self.status,
            cell: self.cell,
            hole_index,
            peg_index,
            realtime: self.realtime,
            probes: self.probes.ok_or_else(|| missing(TELEOP))?,
            bus: self.bus,
            taps: self.taps,
        })
    }

    /// Ask each process here to end, in the order of [`Wired::end`].
    pub fn ask_to_end(&self) {
        end_in_order(
            self.operator.as_ref(),
            self.grabber.as_ref(),
            self.teleop.as_ref(),
            self.tracker.as_ref(),
            self.view.as_ref(),
            self.world.as_ref(),
        );
    }
}

/// The machines whose event names carry mail to teleop and the view across
/// hosts (only the dialog's names and the payload type matter).
type TeleopCodec = TeleopMachine<TeleopActions<crate::world::devices::DirectSimRig>>;
type ViewCodec = ViewMachine<ViewActions<crate::view::RecordedLink>>;

/// When the operator's `k`-th look happens (the results are read just after).
pub fn look_time(rig: &WholeRig, k: u64) -> Duration {
    let look = Duration::from_secs_f64(1.0 / rig.operator.sample_hz);
    OPERATOR_PHASE + look * u32::try_from(k).unwrap_or(u32::MAX)
}

/// `pose` off by `error.0` m along (1, -1, 1)/sqrt 3 and `error.1` rad about (1, 1, 0)/sqrt 2.
fn perturbed(pose: &Isometry3<f64>, error: (f64, f64)) -> Isometry3<f64> {
    let dt = Vector3::new(1.0, -1.0, 1.0).normalize() * error.0;
    let dr = UnitQuaternion::from_scaled_axis(Vector3::new(1.0, 1.0, 0.0).normalize() * error.1);
    Isometry3::from_parts(
        Translation3::from(pose.translation.vector + dt),
        dr * pose.rotation,
    )
}
