//! `rig.toml`: which devices the rig binary drives, and its limits.
//!
//! ```toml
//! backend = "socketcan"      # "sim" (the simulated rig, the default) or "socketcan"
//! seconds = 10.0             # how long to run
//! cycle_hz = 1000.0          # control loop rate
//! seed = 1                   # the simulated rig's seed (sim only)
//!
//! [can]
//! layout = "fd"              # "classic" or "fd" (docs/CAN.md)
//! interfaces = ["can0"]      # one bus, or ["master side", "slave side"]
//!
//! [safety]
//! force_limit_n = 120.0      # wrist force that enters the safe hold
//! silence_cycles = 3         # cycles without a new sample that enter it
//! max_reflected_force_n = 20.0   # largest force displayed at the master
//! max_reflected_torque_nm = 2.0
//!
//! [hosts]                    # several hosts: `rig --role ROLE --config rig.toml`
//! teleop = "tcp/10.0.0.1:7447"   # where each role's host listens; a host
//! vision = "tcp/10.0.0.2:7447"   # connects to the roles listed before its
//! view = "tcp/10.0.0.3:7447"     # own in this order (teleop, vision, view,
//! world = "tcp/10.0.0.4:7447"    # world), so start them in that order
//! prefix = "rig"             # key prefix: several rigs on one network
//! ```
//!
//! Every key is optional; unknown keys are errors. The frame map's
//! identifiers are fixed (docs/CAN.md), so there are no node ids to set.
//! Errors name the file, the line and column, and the key
//! ([`ConfigError`]). A `sim` file runs exactly what `rig` runs without
//! `--config`; a `socketcan` file needs a build with `--features socketcan`.

use super::outcome::Outcome;
use super::teleop_only::{self as scenario, Scenario};
use crate::wiring::Role;
use drivers::can::Layout;
use drivers::can::load::{BitRates, max_rate, segment_cycle_time};
use drivers::can::map::Segment;
use serde::Deserialize;
use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// Which devices the controller talks to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// The simulated rig on an in-process virtual CAN bus.
    Sim,
    /// The real rig on SocketCAN interfaces.
    Socketcan,
}

/// What to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum RigScenario {
    /// The whole rig: teleop, tracker and view supervisors with the model
    /// operator inserting the peg (simulated world only).
    WholeRig,
    /// The teleop controller alone: the scripted operator tapping on a
    /// table (simulated), or the real arms (SocketCAN).
    TeleopOnly,
}

/// The supervisor's limits.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SafetyLimits {
    /// Wrist force magnitude above which the slave is held (N).
    pub force_limit_n: f64,
    /// Cycles without a new sample from a device before the safe hold.
    pub silence_cycles: u32,
    /// Largest force displayed at the master (N).
    pub max_reflected_force_n: f64,
    /// Largest torque displayed at the master (N m).
    pub max_reflected_torque_nm: f64,
}

impl Default for SafetyLimits {
    /// The limits the default scenario runs with.
    fn default() -> Self {
        let teleop = crate::teleop::supervisor::TeleopConfig::default();
        SafetyLimits {
            force_limit_n: teleop.force_limit,
            silence_cycles: teleop.silence_cycles,
            max_reflected_force_n: teleop.backward.max_force,
            max_reflected_torque_nm: teleop.backward.max_torque,
        }
    }
}

/// A checked `rig.toml`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RigFile {
    pub backend: Backend,
    pub scenario: RigScenario,
    /// `sim` or `threads`; SocketCAN always runs on `threads`.
    pub executor: runtime::ExecutorKind,
    /// Whole rig: give up after this many simulated seconds.
    pub task_limit_s: f64,
    pub seconds: f64,
    pub cycle_hz: f64,
    pub seed: u64,
    pub layout: Layout,
    /// One interface (every frame) or two (master side, slave side).
    pub interfaces: Vec<String>,
    pub safety: SafetyLimits,
    /// Faults injected into the simulated rig (`[faults] inject = [...]`).
    pub faults: Vec<crate::faults::FaultSpec>,
    /// Several hosts: where each role listens (`[hosts]`).
    pub hosts: Hosts,
}

/// rig.toml's `[hosts]`: each role's endpoint, in the order of [`Role::ALL`].
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct Hosts {
    pub endpoints: Vec<(Role, String)>,
    pub prefix: Option<String>,
}

impl Hosts {
    /// What `role`'s host listens on and connects to: its own endpoint, and
    /// those of the roles before it (the others connect to it in turn).
    pub fn links_of(&self, role: Role) -> (Vec<String>, Vec<String>) {
        let mut listen = Vec::new();
        let mut connect = Vec::new();
        for (r, e) in &self.endpoints {
            match r.cmp(&role) {
                std::cmp::Ordering::Less => connect.push(e.clone()),
                std::cmp::Ordering::Equal => listen.push(e.clone()),
                std::cmp::Ordering::Greater => {}
            }
        }
        (listen, connect)
    }
}

/// `tcp/HOST:PORT`, the one transport the hosts speak.
pub fn check_endpoint(endpoint: &str) -> Result<(), String> {
    let port = endpoint
        .strip_prefix("tcp/")
        .and_then(|rest| rest.rsplit_once(':'))
        .filter(|(host, _)| !host.is_empty())
        .map(|(_, port)| port.parse::<u16>());
    match port {
        Some(Ok(p)) if p > 0 => Ok(()),
        _ => Err(format!(
            "`{endpoint}` is not an endpoint: write tcp/HOST:PORT (tcp/10.0.0.2:7447)"
        )),
    }
}

impl Default for RigFile {
    /// What `rig` runs without `--config`.
    fn default() -> Self {
        let s = Scenario::default();
        RigFile {
            backend: Backend::Sim,
            scenario: RigScenario::WholeRig,
            executor: runtime::ExecutorKind::Sim,
            task_limit_s: crate::run::whole_rig::WholeRig::default().limit_s,
            seconds: s.seconds,
            cycle_hz: s.cycle_hz,
            seed: s.seed,
            layout: s.layout,
            interfaces: vec!["can0".to_string()],
            safety: s.safety,
            faults: Vec::new(),
            hosts: Hosts::default(),
        }
    }
}

/// A `rig.toml` that could not be used: where and why.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigError {
    pub path: PathBuf,
    /// 1-based line and column of the offending text, when known.
    pub line: Option<usize>,
    pub column: Option<usize>,
    /// The key at fault (`safety.force_limit_n`), when known.
    pub key: Option<String>,
    pub message: String,
    /// The offending line of the file.
    pub source_line: Option<String>,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path.display())?;
        if let (Some(l), Some(c)) = (self.line, self.column) {
            write!(f, ":{l}:{c}")?;
        }
        write!(f, ": ")?;
        if let Some(k) = &self.key {
            write!(f, "`{k}`: ")?;
        }
        write!(f, "{}", self.message)?;
        if let (Some(l), Some(text)) = (self.line, &self.source_line) {
            write!(f, "\n  {l:>4} | {text}")?;
        }
        Ok(())
    }
}

impl std::error::Error for ConfigError {}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    backend: Option<Spanned<Backend>>,
    scenario: Option<Spanned<RigScenario>>,
    executor: Option<Spanned<runtime::ExecutorKind>>,
    task_limit_s: Option<Spanned<f64>>,
    seconds: Option<Spanned<f64>>,
    cycle_hz: Option<Spanned<f64>>,
    seed: Option<u64>,
    can: Option<RawCan>,
    safety: Option<RawSafety>,
    faults: Option<RawFaults>,
    hosts: Option<RawHosts>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawHosts {
    teleop: Option<Spanned<String>>,
    vision: Option<Spanned<String>>,
    view: Option<Spanned<String>>,
    world: Option<Spanned<String>>,
    prefix: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFaults {
    inject: Option<Vec<Spanned<String>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCan {
    layout: Option<Layout>,
    interfaces: Option<Spanned<Vec<String>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSafety {
    force_limit_n: Option<Spanned<f64>>,
    silence_cycles: Option<Spanned<u32>>,
    max_reflected_force_n: Option<Spanned<f64>>,
    max_reflected_torque_nm: Option<Spanned<f64>>,
}

/// Read and check `path`.
pub fn load(path: &Path) -> Result<RigFile, Box<ConfigError>> {
    let text = std::fs::read_to_string(path).map_err(|e| ConfigError {
        path: path.to_path_buf(),
        line: None,
        column: None,
        key: None,
        message: format!("cannot read: {e}"),
        source_line: None,
    })?;
    parse(&text, path)
}

/// Check `text`, read from `path` (used in the messages).
pub fn parse(text: &str, path: &Path) -> Result<RigFile, Box<ConfigError>> {
    let at = |span: Option<Range<usize>>, key: Option<String>, message: String| {
        let (line, column, source_line) = match span {
            Some(s) => {
                let (l, c) = line_column(text, s.start);
                (
                    Some(l),
                    Some(c),
                    text.lines().nth(l - 1).map(str::to_string),
                )
            }
            None => (None, None, None),
        };
        ConfigError {
            path: path.to_path_buf(),
            line,
            column,
            key,
            message,
            source_line,
        }
    };
    let raw: RawFile = toml::from_str(text).map_err(|e| {
        let span = e.span();
        let key = span.clone().and_then(|s| key_at(text, s.start));
        at(span, key, e.message().trim().to_string())
    })?;

    let mut file = RigFile::default();
    let mut problem: Option<ConfigError> = None;
    let mut check = |ok: bool, span: Range<usize>, key: &str, message: String| {
        if !ok && problem.is_none() {
            problem = Some(at(Some(span), Some(key.to_string()), message));
        }
    };
    if let Some(b) = &raw.backend {
        file.backend = *b.get_ref();
    }
    // The real arms have no simulated world: teleop only, on the wall clock.
    let real = file.backend == Backend::Socketcan;
    if real {
        file.scenario = RigScenario::TeleopOnly;
        file.executor = runtime::ExecutorKind::Threads;
    }
    if let Some(v) = raw.scenario {
        let wanted = *v.get_ref();
        check(
            !(real && wanted == RigScenario::WholeRig),
            v.span(),
            "scenario",
            "the whole rig needs the simulated world; backend \"socketcan\" runs \
             scenario = \"teleop-only\""
                .to_string(),
        );
        file.scenario = wanted;
    }
    if let Some(v) = raw.executor {
        let wanted = *v.get_ref();
        check(
            !(real && wanted == runtime::ExecutorKind::Sim),
            v.span(),
            "executor",
            "backend \"socketcan\" runs on the wall clock: executor = \"threads\"".to_string(),
        );
        file.executor = wanted;
    }
    if let Some(v) = raw.task_limit_s {
        let s = *v.get_ref();
        check(
            s.is_finite() && s > 0.0,
            v.span(),
            "task_limit_s",
            format!("must be a positive number of seconds (got {s})"),
        );
        file.task_limit_s = s;
    }
    if let Some(s) = raw.seed {
        file.seed = s;
    }
    if let Some(v) = raw.seconds {
        let s = *v.get_ref();
        let checked = check_seconds(s);
        check(
            checked.is_ok(),
            v.span(),
            "seconds",
            checked.err().unwrap_or_default(),
        );
        file.seconds = s;
    }
    let mut rate_span = None;
    if let Some(v) = raw.cycle_hz {
        let hz = *v.get_ref();
        check(
            hz.is_finite() && (10.0..=10_000.0).contains(&hz),
            v.span(),
            "cycle_hz",
            format!("must be between 10 and 10000 Hz (got {hz})"),
        );
        file.cycle_hz = hz;
        rate_span = Some(v.span());
    }
    let mut interfaces_span = None;
    if let Some(can) = raw.can {
        if let Some(l) = can.layout {
            file.layout = l;
        }
        if let Some(v) = can.interfaces {
            let span = v.span();
            let list = v.into_inner();
            check(
                (1..=2).contains(&list.len()),
                span.clone(),
                "can.interfaces",
                format!(
                    "give one interface (every frame) or two (master side, slave side), not {}",
                    list.len()
                ),
            );
            let bad = list.iter().find(|i| !valid_iface(i)).cloned();
            check(
                bad.is_none(),
                span.clone(),
                "can.interfaces",
                format!(
                    "{:?} is not an interface name (1-15 letters, digits, '-', '_', '.')",
                    bad.unwrap_or_default()
                ),
            );
            file.interfaces = list;
            interfaces_span = Some(span);
        }
    }
    if let Some(s) = raw.safety {
        let positive = |v: &Spanned<f64>| v.get_ref().is_finite() && *v.get_ref() > 0.0;
        if let Some(v) = s.force_limit_n {
            check(
                positive(&v),
                v.span(),
                "safety.force_limit_n",
                format!("must be a positive force in N (got {})", v.get_ref()),
            );
            file.safety.force_limit_n = *v.get_ref();
        }
        if let Some(v) = s.silence_cycles {
            check(
                (1..=100).contains(v.get_ref()),
                v.span(),
                "safety.silence_cycles",
                format!("must be 1 to 100 cycles (got {})", v.get_ref()),
            );
            file.safety.silence_cycles = *v.get_ref();
        }
        if let Some(v) = s.max_reflected_force_n {
            check(
                positive(&v),
                v.span(),
                "safety.max_reflected_force_n",
                format!("must be a positive force in N (got {})", v.get_ref()),
            );
            file.safety.max_reflected_force_n = *v.get_ref();
        }
        if let Some(v) = s.max_reflected_torque_nm {
            check(
                positive(&v),
                v.span(),
                "safety.max_reflected_torque_nm",
                format!("must be a positive torque in N m (got {})", v.get_ref()),
            );
            file.safety.max_reflected_torque_nm = *v.get_ref();
        }
    }
    for v in raw.faults.and_then(|f| f.inject).unwrap_or_default() {
        let parsed = crate::faults::spec::parse(v.get_ref());
        if let Ok(spec) = &parsed {
            file.faults.push(*spec);
        }
        let message = parsed.err().map(|e| e.to_string()).unwrap_or_default();
        check(message.is_empty(), v.span(), "faults.inject", message);
    }
    if let Some(h) = raw.hosts {
        let roles = [h.teleop, h.vision, h.view, h.world];
        for (role, endpoint) in Role::ALL.into_iter().zip(roles) {
            let Some(v) = endpoint else { continue };
            let checked = check_endpoint(v.get_ref());
            let key = format!("hosts.{}", role.name());
            check(
                checked.is_ok(),
                v.span(),
                &key,
                checked.err().unwrap_or_default(),
            );
            file.hosts.endpoints.push((role, v.into_inner()));
        }
        file.hosts.prefix = h.prefix;
    }
    // A real bus has a bandwidth: the map's frames must fit in one cycle.
    if file.backend == Backend::Socketcan {
        let fastest = fastest_rate(file.layout, file.interfaces.len());
        let span = rate_span.or(interfaces_span).unwrap_or(0..0);
        check(
            file.cycle_hz <= fastest,
            span,
            "cycle_hz",
            format!(
                "{} Hz does not fit the {:?} frame map on {} bus(es): at most {:.0} Hz \
                 (docs/CAN.md, bus load); lower the rate, use layout \"fd\" or two interfaces",
                file.cycle_hz,
                file.layout,
                file.interfaces.len(),
                fastest.floor()
            ),
        );
    }
    match problem {
        Some(e) => Err(Box::new(e)),
        None => Ok(file),
    }
}

/// The longest run a file or `--seconds` may ask for: one day.
pub const MAX_SECONDS: f64 = 86_400.0;

/// A run's duration in seconds: positive, finite and at most [`MAX_SECONDS`]
/// (`1e20`, `inf` or `NaN` would overflow the run's clock).
pub fn check_seconds(s: f64) -> Result<f64, String> {
    if s > 0.0 && s <= MAX_SECONDS {
        Ok(s)
    } else {
        Err(format!(
            "must be a positive number of seconds, at most {MAX_SECONDS} (got {s})"
        ))
    }
}

/// The fastest loop the frame map allows on `buses` nominal-rate buses
/// (1 Mbit/s classic; 1 Mbit/s arbitration and 5 Mbit/s data for FD).
pub fn fastest_rate(layout: Layout, buses: usize) -> f64 {
    let rates = match layout {
        Layout::Classic => BitRates::CLASSIC_1M,
        Layout::Fd => BitRates::FD_1M_5M,
    };
    if buses >= 2 {
        let worst = segment_cycle_time(layout, rates, Segment::Master).max(segment_cycle_time(
            layout,
            rates,
            Segment::Slave,
        ));
        1.0 / worst
    } else {
        max_rate(layout, rates)
    }
}

/// Linux interface names: at most 15 bytes, no '/', whitespace or ':'.
fn valid_iface(name: &str) -> bool {
    (1..=15).contains(&name.len())
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
}

/// 1-based line and column of byte `offset`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before
        .rfind('\n')
        .map_or(before.len(), |i| before.len() - i - 1)
        + 1;
    (line, column)
}

/// The dotted key whose line holds byte `offset` (`[safety]` then
/// `force_limit_n = ...` gives `safety.force_limit_n`).
fn key_at(text: &str, offset: usize) -> Option<String> {
    let (line, _) = line_column(text, offset);
    let mut table = String::new();
    for l in text.lines().take(line - 1) {
        let t = l.trim();
        if let Some(name) = t.strip_prefix('[').and_then(|r| r.strip_suffix(']')) {
            table = name.trim().to_string();
        }
    }
    let this = text.lines().nth(line - 1)?.trim();
    if this.starts_with('[') {
        return Some(this.trim_matches(['[', ']']).trim().to_string());
    }
    let (key, _) = this.split_once('=')?;
    let key = key.trim();
    Some(if table.is_empty() {
        key.to_string()
    } else {
        format!("{table}.{key}")
    })
}

impl RigFile {
    /// The simulated run this file describes (for the `sim` backend).
    pub fn scenario(&self) -> Scenario {
        Scenario {
            seconds: self.seconds,
            seed: self.seed,
            layout: self.layout,
            cycle_hz: self.cycle_hz,
            safety: self.safety,
            executor: self.executor,
            injections: crate::faults::FaultPlan::new(self.faults.clone(), 1.0 / self.cycle_hz)
                .injections(),
            ..Scenario::default()
        }
    }

    /// One line saying what will run.
    pub fn describe(&self) -> String {
        match self.backend {
            Backend::Sim => format!(
                "teleop controller against the simulated rig (CAN {:?}, {:.1} s simulated, \
                 {} Hz, seed {})",
                self.layout, self.seconds, self.cycle_hz, self.seed
            ),
            Backend::Socketcan => format!(
                "teleop controller against the real rig on {} (CAN {:?}, {:.1} s, {} Hz)",
                self.interfaces.join(" + "),
                self.layout,
                self.seconds,
                self.cycle_hz
            ),
        }
    }

    /// Run the teleop-only scenario on the file's backend (`rig` runs the
    /// whole rig itself when the file asks for it). `progress` as for
    /// [`scenario::run`].
    pub fn run(&self, progress: impl FnMut(f64)) -> Result<Outcome, String> {
        self.run_recording(false, progress)
    }

    /// [`RigFile::run`], logging every frame on the bus into
    /// [`Outcome::can_log`] when `record_can`.
    pub fn run_recording(
        &self,
        record_can: bool,
        progress: impl FnMut(f64),
    ) -> Result<Outcome, String> {
        let scenario = Scenario {
            record_can,
            ..self.scenario()
        };
        match self.backend {
            Backend::Sim => scenario::run(&scenario, progress),
            Backend::Socketcan => self.run_socketcan(&scenario, progress),
        }
    }

    #[cfg(feature = "socketcan")]
    fn run_socketcan(
        &self,
        scenario: &Scenario,
        progress: impl FnMut(f64),
    ) -> Result<Outcome, String> {
        let io = crate::teleop::io::SocketCanRig::open(
            &self.interfaces,
            self.layout,
            self.cycle_hz,
            scenario.record_can,
        )
        .map_err(|e| format!("socketcan backend: {e}"))?;
        let log = io.log.clone();
        let mut outcome = scenario::drive_real(io, scenario, progress)?;
        if let Some(log) = log {
            outcome.can_log = log.take();
        }
        Ok(outcome)
    }

    #[cfg(not(feature = "socketcan"))]
    fn run_socketcan(
        &self,
        _scenario: &Scenario,
        _progress: impl FnMut(f64),
    ) -> Result<Outcome, String> {
        Err(format!(
            "backend \"socketcan\" ({}) is not in this build: rebuild with \
             `cargo run --release --features socketcan -- --config <file>`",
            self.interfaces.join(", ")
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(text: &str) -> Result<RigFile, Box<ConfigError>> {
        parse(text, Path::new("rig.toml"))
    }

    #[test]
    fn the_file_picks_the_scenario_and_the_executor() {
        let d = p("").unwrap();
        assert_eq!(
            (d.scenario, d.executor),
            (RigScenario::WholeRig, runtime::ExecutorKind::Sim)
        );
        let f =
            p("scenario = \"teleop-only\"\nexecutor = \"threads\"\ntask_limit_s = 9\n").unwrap();
        assert_eq!(f.scenario, RigScenario::TeleopOnly);
        assert_eq!(f.executor, runtime::ExecutorKind::Threads);
        assert_eq!(f.task_limit_s, 9.0);
        // The real arms: teleop only, on the wall clock.
        let real = p("backend = \"socketcan\"\n").unwrap();
        assert_eq!(
            (real.scenario, real.executor),
            (RigScenario::TeleopOnly, runtime::ExecutorKind::Threads)
        );
        let e = p("backend = \"socketcan\"\nscenario = \"whole-rig\"\n").unwrap_err();
        assert_eq!(
            (e.line, e.key.as_deref()),
            (Some(2), Some("scenario")),
            "{e}"
        );
        let e = p("backend = \"socketcan\"\nexecutor = \"sim\"\n").unwrap_err();
        assert_eq!(e.key.as_deref(), Some("executor"), "{e}");
        let e = p("executor = \"qnx\"\n").unwrap_err();
        assert_eq!(e.key.as_deref(), Some("executor"), "{e}");
        let e = p("task_limit_s = -1\n").unwrap_err();
        assert_eq!(e.key.as_deref(), Some("task_limit_s"), "{e}");
    }

    #[test]
    fn an_empty_file_is_the_default_run() {
        assert_eq!(p("").unwrap(), RigFile::default());
        assert_eq!(
            p("").unwrap().scenario().seconds,
            Scenario::default().seconds
        );
    }

    #[test]
    fn every_key_is_read() {
        let f = p(r#"
backend = "socketcan"
seconds = 2.5
cycle_hz = 500
seed = 9
[can]
layout = "classic"
interfaces = ["can0", "can1"]
[safety]
force_limit_n = 80.0
silence_cycles = 5
max_reflected_force_n = 15.0
max_reflected_torque_nm = 1.5
"#)
        .unwrap();
        assert_eq!(f.backend, Backend::Socketcan);
        assert_eq!((f.seconds, f.cycle_hz, f.seed), (2.5, 500.0, 9));
        assert_eq!(f.layout, Layout::Classic);
        assert_eq!(f.interfaces, ["can0", "can1"]);
        assert_eq!(
            f.safety,
            SafetyLimits {
                force_limit_n: 80.0,
                silence_cycles: 5,
                max_reflected_force_n: 15.0,
                max_reflected_torque_nm: 1.5
            }
        );
    }

    #[test]
    fn an_unknown_key_is_named_with_its_line() {
        let e = p("backend = \"sim\"\n[safety]\nforce_limit = 3\n").unwrap_err();
        assert_eq!((e.line, e.column), (Some(3), Some(1)));
        assert_eq!(e.key.as_deref(), Some("safety.force_limit"));
        assert!(e.message.contains("unknown field"), "{e}");
        let shown = e.to_string();
        assert!(
            shown.starts_with("rig.toml:3:1: `safety.force_limit`:"),
            "{shown}"
        );
        assert!(shown.contains("force_limit = 3"), "{shown}");
    }

    #[test]
    fn a_bad_backend_or_layout_is_named() {
        let e = p("backend = \"can\"\n").unwrap_err();
        assert_eq!((e.line, e.key.as_deref()), (Some(1), Some("backend")));
        assert!(
            e.message.contains("sim") && e.message.contains("socketcan"),
            "{e}"
        );
        let e = p("[can]\nlayout = \"fdx\"\n").unwrap_err();
        assert_eq!((e.line, e.key.as_deref()), (Some(2), Some("can.layout")));
        let e = p("seconds = \"ten\"\n").unwrap_err();
        assert_eq!(e.key.as_deref(), Some("seconds"));
    }

    #[test]
    fn values_out_of_range_are_named_with_their_line() {
        let cases = [
            ("seconds = -1.0\n", "seconds", 1),
            ("cycle_hz = 5\n", "cycle_hz", 1),
            ("\n[safety]\nforce_limit_n = 0\n", "safety.force_limit_n", 3),
            ("[safety]\nsilence_cycles = 0\n", "safety.silence_cycles", 2),
            ("[can]\ninterfaces = []\n", "can.interfaces", 2),
            (
                "[can]\ninterfaces = [\"a\", \"b\", \"c\"]\n",
                "can.interfaces",
                2,
            ),
            ("[can]\ninterfaces = [\"can/0\"]\n", "can.interfaces", 2),
        ];
        for (text, key, line) in cases {
            let e = p(text).unwrap_err();
            assert_eq!(e.key.as_deref(), Some(key), "{text}: {e}");
            assert_eq!(e.line, Some(line), "{text}: {e}");
        }
    }

    #[test]
    fn a_rate_the_bus_cannot_carry_is_refused_for_real_buses_only() {
        // Classic CAN on one 1 Mbit/s bus carries at most 722 cycles/s.
        let text = "backend = \"socketcan\"\ncycle_hz = 1000\n[can]\nlayout = \"classic\"\n";
        let e = p(text).unwrap_err();
        assert_eq!((e.key.as_deref(), e.line), (Some("cycle_hz"), Some(2)));
        assert!(e.message.contains("722"), "{e}");
        // Two classic buses, or FD, carry 1 kHz; the virtual bus any rate.
        assert!(p(&format!("{text}interfaces = [\"can0\", \"can1\"]\n")).is_ok());
        assert!(p("backend = \"socketcan\"\ncycle_hz = 1000\n").is_ok());
        assert!(p("cycle_hz = 1000\n[can]\nlayout = \"classic\"\n").is_ok());
        assert_eq!(fastest_rate(Layout::Fd, 1).floor(), 1703.0);
        assert_eq!(fastest_rate(Layout::Classic, 1).floor(), 722.0);
        assert_eq!(fastest_rate(Layout::Classic, 2).floor(), 1129.0);
    }

    #[test]
    fn a_missing_file_names_its_path() {
        let e = load(Path::new("/nonexistent/rig.toml")).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("/nonexistent/rig.toml: cannot read"),
            "{e}"
        );
    }

    #[test]
    fn the_shipped_example_parses() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../rig.toml");
        let f = load(&path).unwrap();
        assert_eq!(f.backend, Backend::Sim);
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/rig-socketcan.toml");
        assert_eq!(load(&path).unwrap().backend, Backend::Socketcan);
    }
}
