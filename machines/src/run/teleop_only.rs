//! The default scenario: the teleop controller on the runtime's deterministic
//! scheduler, driving the simulated rig over a virtual CAN bus at 1 kHz.
//!
//! The scripted operator presses the deadman and taps on the table; faults
//! can be injected at set times (a device going silent, bus loss). The run
//! returns data: the summary, the supervisor's log and its dispatch trace.

use super::config::SafetyLimits;
use crate::run::hooks::{SharedTimes, TeleopHandback, TimedTeleop};
use crate::teleop::io::{RigIo, SimCanRig};
use crate::teleop::supervisor::{Event, Machine, TeleopActions, TeleopConfig, TeleopLog};
use drivers::can::candump::{LogEntry, Replay};
use drivers::can::{CanLink, Layout};
use drivers::sim::{OperatorScript, RigConfig};
use runtime::{Executor, ExecutorKind, Process, StopMode, Timer, TraceRecord, Tracer};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// How far below the tool's starting point the table is (m).
pub const TABLE_BELOW_START: f64 = 0.003;

pub use crate::teleop::io::Injection;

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

/// A state change of the supervisor.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StateChange {
    pub t: f64,
    pub event: String,
    pub from: String,
    pub to: String,
}

/// What a run produced.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Outcome {
    pub seconds: f64,
    pub final_state: String,
    pub dispatches: u64,
    pub state_changes: Vec<StateChange>,
    pub log: TeleopLog,
    pub link: drivers::can::LinkCounters,
    /// Wall-clock time per control cycle on this machine, microseconds: the
    /// whole loop (supervisor dispatch, numerics, CAN encode/decode and the
    /// simulated physics). The scheduler's own latency histogram is in
    /// virtual time, where a dispatch takes none.
    pub wall_us_per_cycle: f64,
    /// The executor the controller ran on (`sim` or `threads`).
    pub executor: &'static str,
    /// The runtime's metrics of the teleop process (wall clock on `threads`).
    #[serde(skip)]
    pub metrics: runtime::ProcessMetrics,
    #[serde(skip)]
    pub trace: Vec<TraceRecord>,
    /// Every frame on the bus, when the scenario recorded them.
    #[serde(skip)]
    pub can_log: Vec<LogEntry>,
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
    if scenario.record_can {
        io.bus.start_log("vcan0");
    }
    drive(
        io,
        teleop,
        scenario.seconds,
        scenario.cycle_hz,
        scenario.executor,
        progress,
    )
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
        scenario.seconds,
        scenario.cycle_hz,
        ExecutorKind::Threads,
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
    drive(io, teleop, seconds, 1000.0, ExecutorKind::Sim, |_| {})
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
    fn master(&mut self) -> &mut dyn drivers::MasterDevice {
        &mut self.link.master
    }
    fn slave(&mut self) -> &mut dyn drivers::SlaveDevice {
        &mut self.link.slave
    }
    fn sensor(&mut self) -> &mut dyn drivers::ForceTorqueSensor {
        &mut self.link.sensor
    }
    fn time(&self) -> f64 {
        self.time
    }
    fn distance_to_contact(&self) -> Option<(f64, f64)> {
        None
    }
    fn link_counters(&self) -> drivers::can::LinkCounters {
        self.link.counters()
    }
}

/// Run the teleop supervisor over `io` for `seconds` on `executor`: the
/// simulated rig and replays on the virtual clock of `Sim`, real devices
/// on `Threads` with a real timer at `cycle_hz` (SCHED_FIFO when permitted).
fn drive<IO: RigIo + 'static>(
    io: IO,
    teleop: TeleopConfig,
    seconds: f64,
    cycle_hz: f64,
    executor: ExecutorKind,
    mut progress: impl FnMut(f64),
) -> Result<Outcome, String> {
    let handback = Arc::new(Mutex::new(None::<TeleopHandback>));
    let actions = TimedTeleop::new(
        TeleopActions::new(io, teleop),
        SharedTimes::default(),
        handback.clone(),
    );
    let tracer = Tracer::ring(1 << 20);
    let mut ex = Executor::new(executor);
    let period = Duration::from_secs_f64(1.0 / cycle_hz.clamp(1.0, 1e5));
    let mut process = Process::new(crate::wiring::TELEOP, Machine::new(actions), ())
        .timer(Timer::every(period, Event::Tick, ()))
        .tracer(&tracer);
    if executor == ExecutorKind::Threads {
        process = process.realtime(runtime::RealTime::default());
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
    let wall = started.elapsed().as_secs_f64();
    // Ask the machine for its log through its own mailbox, then stop.
    let _ = address.post(Event::Shutdown, ());
    ex.settle();
    let _ = ex.shutdown(StopMode::Drain);
    let metrics = address.metrics();
    let trace = tracer.records_of(crate::wiring::TELEOP);
    let handed = handback
        .lock()
        .map_err(|_| "the teleop log was poisoned".to_string())?
        .take()
        .ok_or("the teleop machine did not report its log")?;
    let state_changes: Vec<StateChange> = trace
        .iter()
        .filter(|r| r.from.is_some() && r.from.as_deref() != Some(&*r.to))
        .map(|r| StateChange {
            t: r.t as f64 * 1e-9,
            event: r.event.as_deref().unwrap_or("").to_string(),
            from: r.from.as_deref().unwrap_or("").to_string(),
            to: r.to.to_string(),
        })
        .collect();
    let cycles = handed.log.cycles;
    let final_state = trace.last().map(|r| r.to.to_string()).unwrap_or_default();
    Ok(Outcome {
        seconds,
        final_state,
        dispatches: trace.len() as u64,
        state_changes,
        log: handed.log,
        link: handed.link,
        wall_us_per_cycle: wall * 1e6 / (cycles.max(1) as f64),
        executor: executor.name(),
        metrics,
        trace,
        can_log: handed.can_log,
    })
}
