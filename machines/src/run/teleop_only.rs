//! The teleop controller alone (`--teleop-only`, `scenario = "teleop-only"`):
//! the supervisor on the runtime driving the simulated rig over a virtual
//! CAN bus at 1 kHz (the tapping scenario), the real arms on SocketCAN
//! ([`drive_real`]), or a recorded candump log ([`replay`]).
//!
//! The scripted operator presses the deadman and taps on the table; faults
//! can be injected at set times (a device going silent, bus loss). The run
//! returns the same [`Outcome`] as the whole rig, without its task.

use super::config::{RigScenario, SafetyLimits};
use super::hooks::{SharedTimes, TeleopHandback, TimedTeleop};
use super::outcome::{self, Outcome};
use crate::teleop::io::{ContactEstimate, RigIo};
use crate::teleop::supervisor::{Event, Machine, TeleopActions, TeleopConfig};
use crate::wiring::TELEOP;
use crate::world::devices::SimCanRig;
use drivers::can::candump::{LogEntry, Replay};
use drivers::can::{CanLink, Layout};
use drivers::sim::{OperatorScript, RigConfig};
use runtime::board::BoardReader;
use runtime::{Executor, ExecutorKind, Process, StopMode, Timer, Tracer};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// The accuracy the world's stand-in for a tracker claims (m, one sigma).
pub const TRACKER_SIGMA: f64 = 0.002;

/// How far below the tool's starting point the table is (m).
pub const TABLE_BELOW_START: f64 = 0.003;

pub use crate::world::devices::Injection;

/// What to run.
#[derive(Debug, Clone)]
pub struct Scenario {
    pub seconds: f64,
    pub seed: u64,
    pub layout: Layout,
    pub operator: OperatorScript,
    pub injections: Vec<(f64, Injection)>,
    /// Log every CAN frame (candump format) into the outcome.
    pub record_can: bool,
    /// Control loop rate (Hz); the simulated rig samples at the same rate.
    pub cycle_hz: f64,
    /// The supervisor's limits.
    pub safety: SafetyLimits,
    /// `Sim` (virtual clock) or `Threads` (wall clock, the timer paces the rig).
    pub executor: ExecutorKind,
}

impl Default for Scenario {
    /// Five taps on the table at 1 Hz under position-force control.
    fn default() -> Self {
        Scenario {
            seconds: 6.0,
            seed: 1,
            layout: Layout::Fd,
            operator: OperatorScript::Tapping {
                height: 0.005,
                depth: 0.006,
                period_s: 1.0,
                dip_s: 0.5,
                taps: 5,
            },
            injections: Vec::new(),
            record_can: false,
            cycle_hz: 1000.0,
            safety: SafetyLimits::default(),
            executor: ExecutorKind::Sim,
        }
    }
}

/// Run `scenario`. `progress` is called about ten times per simulated second
/// with the simulated time.
pub fn run(scenario: &Scenario, progress: impl FnMut(f64)) -> Result<Outcome, String> {
    let mut config = RigConfig {
        seed: scenario.seed,
        operator: scenario.operator.clone(),
        sample_rate_hz: scenario.cycle_hz,
        ..RigConfig::default()
    };
    // The table 3 mm below the tool's starting point: the taps reach it.
    let tip_z = config.puma.forward(&config.slave_start).translation.z;
    config.environment = drivers::sim::Environment::table(tip_z - TABLE_BELOW_START, 2e4, 20.0);
    let teleop = teleop_config(scenario, &config);
    let mut io = SimCanRig::new(config, scenario.layout);
    io.schedule(scenario.injections.clone());
    let contact = io.stand_in_for_the_tracker(TRACKER_SIGMA);
    // The recorder is the bus's own log, taken after the run.
    let recorder = scenario.record_can.then(|| {
        io.bus.start_log("vcan0");
        io.bus.clone()
    });
    let mut outcome = drive(
        io,
        teleop,
        Drive {
            seconds: scenario.seconds,
            cycle_hz: scenario.cycle_hz,
            executor: scenario.executor,
            seed: Some(scenario.seed),
            contact: Some(contact),
        },
        progress,
    )?;
    if let Some(bus) = recorder {
        outcome.can_log = bus.take_log();
    }
    Ok(outcome)
}

/// How [`drive`] runs the controller.
struct Drive {
    seconds: f64,
    cycle_hz: f64,
    executor: ExecutorKind,
    /// The simulated rig's seed (none for real devices and replays).
    seed: Option<u64>,
    /// Where the distance-to-contact estimate comes from, if anywhere.
    contact: Option<BoardReader<ContactEstimate>>,
}

/// The controller's settings for `scenario` on a rig built from `rig`.
fn teleop_config(scenario: &Scenario, rig: &RigConfig) -> TeleopConfig {
    let mut teleop = TeleopConfig {
        puma: rig.puma.clone(),
        master: rig.master.clone(),
        period_s: 1.0 / scenario.cycle_hz,
        force_limit: scenario.safety.force_limit_n,
        silence_cycles: scenario.safety.silence_cycles,
        ..TeleopConfig::default()
    };
    teleop.forward.sample_rate_hz = scenario.cycle_hz;
    teleop.backward.sample_rate_hz = scenario.cycle_hz;
    teleop.backward.force_ratio = 0.5;
    teleop.backward.max_force = scenario.safety.max_reflected_force_n;
    teleop.backward.max_torque = scenario.safety.max_reflected_torque_nm;
    teleop
}

/// Run the supervisor over real devices (`io` keeps wall-clock time) with
/// `scenario`'s rate, limits and duration. The arms are the nominal ones of
/// the simulated rig (the same Puma and Stewart platform).
pub fn drive_real<IO: RigIo + 'static>(
    io: IO,
    scenario: &Scenario,
    progress: impl FnMut(f64),
) -> Result<Outcome, String> {
    let teleop = teleop_config(scenario, &RigConfig::default());
    drive(
        io,
        teleop,
        Drive {
            seconds: scenario.seconds,
            cycle_hz: scenario.cycle_hz,
            executor: ExecutorKind::Threads,
            seed: None,
            contact: None,
        },
        progress,
    )
}

/// Replay a recorded run's device frames (`log`, as [`Outcome::can_log`]
/// holds it) into the same supervisor, with no simulated devices: the frames
/// the controller receives are the recorded ones.
pub fn replay(log: Vec<LogEntry>, layout: Layout, seconds: f64) -> Result<Outcome, String> {
    let config = RigConfig::default();
    let teleop = TeleopConfig {
        puma: config.puma.clone(),
        master: config.master.clone(),
        ..TeleopConfig::default()
    };
    let leg_mid = drivers::sim::MasterArm::at_home(config.master).legs();
    let devices_only = |id: u32| drivers::can::map::segment(id).is_some() && !is_command(id);
    let io = ReplayRig {
        link: CanLink::single(Replay::filtered(log, devices_only), layout, leg_mid),
        time: 0.0,
    };
    let run = Drive {
        seconds,
        cycle_hz: 1000.0,
        executor: ExecutorKind::Sim,
        seed: None,
        contact: None,
    };
    drive(io, teleop, run, |_| {})
}

fn is_command(id: u32) -> bool {
    use drivers::can::map::id;
    matches!(
        id,
        id::MASTER_CMD_A
            | id::MASTER_CMD_B
            | id::SLAVE_CMD_A
            | id::SLAVE_CMD_B
            | id::MASTER_CMD_FD
            | id::SLAVE_CMD_FD
    )
}

/// The controller's link over a recorded log.
struct ReplayRig {
    link: CanLink<Replay>,
    time: f64,
}

impl RigIo for ReplayRig {
    fn exchange(&mut self) -> Vec<drivers::can::LinkEvent> {
        let _ = self.link.begin_cycle();
        self.time += 1e-3;
        self.link.bus_mut(0).advance_to(self.time);
        self.link.receive(self.time)
    }
    fn time(&self) -> f64 {
        self.time
    }
    crate::rig_devices_on_link!(link);
}

/// Run the teleop supervisor over `io` as `run` says: the simulated rig
/// and replays on the virtual clock of `Sim`, real devices on `Threads`
/// with a real timer at the cycle rate (SCHED_FIFO when permitted).
fn drive<IO: RigIo + 'static>(
    io: IO,
    teleop: TeleopConfig,
    run: Drive,
    mut progress: impl FnMut(f64),
) -> Result<Outcome, String> {
    let Drive {
        seconds,
        cycle_hz,
        executor,
        seed,
        contact,
    } = run;
    let handback = Arc::new(Mutex::new(None::<TeleopHandback>));
    let times = SharedTimes::default();
    let mut actions = TeleopActions::new(io, teleop);
    if let Some(contact) = contact {
        actions = actions.with_contact(contact);
    }
    let actions = TimedTeleop::new(actions, times.clone(), handback.clone());
    let tracer = Tracer::ring(1 << 20);
    let mut ex = Executor::new(executor);
    let notices = ex.notices();
    let period = Duration::from_secs_f64(1.0 / cycle_hz.clamp(1.0, 1e5));
    let mut process = Process::new(TELEOP, Machine::new(actions), ())
        .timer(Timer::every(period, Event::Tick, ()))
        .tracer(&tracer);
    let mut realtime = None;
    if executor == ExecutorKind::Threads {
        let rt = runtime::RealTime::default();
        realtime = Some(runtime::realtime::probe(&rt).describe(&rt));
        process = process.realtime(rt);
    }
    let address = ex
        .add(process)
        .map_err(|e| format!("cannot start the teleop controller: {e}"))?;
    let total = Duration::from_secs_f64(seconds.max(0.0));
    let chunk = Duration::from_millis(100);
    let mut t = Duration::ZERO;
    let started = std::time::Instant::now();
    while t < total {
        t = (t + chunk).min(total);
        ex.run_until(t);
        progress(t.as_secs_f64());
    }
    // Ask the machine for its log through its own mailbox, then stop.
    let _ = address.post(Event::Shutdown, ());
    ex.settle();
    let _ = ex.shutdown(StopMode::Drain);
    let wall_s = started.elapsed().as_secs_f64();
    let metrics = address.metrics();
    let trace = tracer.records_of(TELEOP);
    let handed = TeleopHandback::take(&handback)?;
    let teleop_cycle_us = times
        .lock()
        .map_err(|_| "the cycle times were poisoned".to_string())?
        .teleop_us
        .clone();
    let faults = outcome::faults(notices.try_iter(), &handed.log, [], &trace);
    Ok(Outcome {
        scenario: RigScenario::TeleopOnly,
        seed,
        seconds,
        wall_s,
        executor: executor.name(),
        realtime,
        teleop: handed.log,
        teleop_cycle_us,
        link: handed.link,
        dispatches: trace.len() as u64,
        state_changes: outcome::state_changes(&trace),
        final_states: outcome::final_states(&trace),
        faults,
        task: None,
        accounting: crate::faults::Accounting::default(),
        metrics: vec![(TELEOP.to_string(), metrics)],
        trace,
        can_log: Vec::new(),
    })
}
