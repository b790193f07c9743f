//! `rig`: the teleoperation rig's supervisor.
//!
//! With no subcommand it runs the whole simulated rig: the teleop, tracker
//! and view supervisors on the runtime, the model operator inserting a peg
//! into a hole through the master while the tracker follows both in three
//! rendered cameras and the view controller shows them (in a web viewer on
//! 127.0.0.1 unless `--headless`); a progress bar (a line every few seconds
//! when stderr is not a terminal), a summary and a report directory.
//! `--teleop-only` runs the teleop controller alone (the tapping scenario).
//!
//! `--config rig.toml` takes the run from the file: the whole rig by
//! default, `scenario = "teleop-only"` for the controller alone (simulated,
//! or the real arms on SocketCAN). The file then says what runs, so the
//! flags that would say it too (`--teleop-only`, `--seconds`, `--task-limit`,
//! `--seed`, `--layout`, `--executor`) are usage errors beside it, as are
//! flags that do not apply to the chosen scenario (`--seconds` for the whole
//! rig; `--headless`, `--viewer`, `--viewer-public`, `--realtime`,
//! `--task-limit` for the teleop controller alone). Usage errors exit with 2.
//!
//! `rig track` and `rig calibrate` are the offline tracking and calibration
//! tools. `RUST_LOG` sets what the runtime's log shows (warnings by default:
//! a refused SCHED_FIFO, say).

use clap::{CommandFactory, Parser, Subcommand, ValueEnum};
use drivers::can::Layout;
use machines::run::config::{RigFile, RigScenario};
use machines::run::outcome::Outcome;
use machines::run::terminal::RunProgress;
use machines::run::{report, summary, teleop_only, whole_rig};
use machines::world;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "rig",
    version,
    about = "The teleoperation rig's supervisor (simulated rig by default)"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    run: RunArgs,
}

#[derive(Subcommand)]
enum Command {
    /// Track objects through an image sequence and write their poses (TUM).
    Track(machines::tracker::TrackArgs),
    /// Calibrate the cameras with the slave arm (simulated or from recordings).
    Calibrate(machines::calibrate::CalibrateArgs),
    /// Soak the whole simulated rig: hours of simulated time, checking that no
    /// frame or event is lost, memory stays bounded and every trace replays.
    Soak(SoakArgs),
}

#[derive(clap::Args)]
struct SoakArgs {
    /// Simulated hours (1 h = 3.6 million teleop cycles).
    #[arg(long, default_value_t = 1.0)]
    hours: f64,
    /// The cameras' frame rate (Hz): rendering is the soak's cost.
    #[arg(long, default_value_t = 25.0)]
    camera_hz: f64,
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

fn run_soak(a: &SoakArgs) -> Result<(), String> {
    let soak = machines::soak::Soak {
        seconds: a.hours * 3600.0,
        seed: a.seed,
        camera_hz: a.camera_hz,
        ..machines::soak::Soak::default()
    };
    let mut progress = RunProgress::new(soak.seconds.round() as u64, "s simulated");
    let report = machines::soak::run(&soak, |t| {
        progress.set(t.round() as u64, String::new);
    });
    progress.finish();
    print!("{}", machines::soak::text(&report?));
    Ok(())
}

#[derive(Clone, Copy, ValueEnum)]
enum LayoutArg {
    Classic,
    Fd,
}

impl From<LayoutArg> for Layout {
    fn from(l: LayoutArg) -> Layout {
        match l {
            LayoutArg::Classic => Layout::Classic,
            LayoutArg::Fd => Layout::Fd,
        }
    }
}

/// The flags that only the whole rig takes.
const WHOLE_RIG_ONLY: [&str; 6] = [
    "headless",
    "viewer",
    "viewer_public",
    "realtime",
    "task_limit",
    "cameras",
];

#[derive(clap::Args)]
struct RunArgs {
    /// Run the teleop controller alone against the simulated rig (the tapping scenario).
    #[arg(long, conflicts_with_all = WHOLE_RIG_ONLY)]
    teleop_only: bool,
    /// Whole rig: do not start the web viewer.
    #[arg(long)]
    headless: bool,
    /// Whole rig: where the web viewer listens [default: 127.0.0.1:0, any free port].
    #[arg(long, conflicts_with = "headless")]
    viewer: Option<SocketAddr>,
    /// Whole rig: let the web viewer listen on a non-loopback address
    /// (anyone who can reach it sees the stream).
    #[arg(long, conflicts_with = "headless")]
    viewer_public: bool,
    /// Whole rig: keep simulated time from running ahead of wall-clock time
    /// (the default with the viewer on an interactive terminal).
    #[arg(long)]
    realtime: bool,
    /// Whole rig: give up after this many simulated seconds [default: 30].
    #[arg(long, value_parser = seconds, conflicts_with = "config")]
    task_limit: Option<f64>,
    /// Teleop only: simulated seconds to run [default: 6].
    #[arg(long, value_parser = seconds, requires = "teleop_only", conflicts_with = "config")]
    seconds: Option<f64>,
    /// Seed of the simulated rig (noise, biases) [default: 1].
    #[arg(long, conflicts_with = "config")]
    seed: Option<u64>,
    /// CAN frame layout on the virtual bus [default: fd].
    #[arg(long, value_enum, conflicts_with = "config")]
    layout: Option<LayoutArg>,
    /// Where the report goes.
    #[arg(long, default_value = "rig-report")]
    report: PathBuf,
    /// Also reproduce the thesis's teleoperation figures (tapping, MEC, impact, Bode) in the report.
    #[arg(long)]
    experiments: bool,
    /// Write every frame on the CAN bus (virtual or real) to this file, in
    /// candump's log format (`log2asc`, `canplayer` read it).
    #[arg(long, value_name = "FILE")]
    can_log: Option<PathBuf>,
    /// Take the run from this rig.toml: the scenario, the backend (simulated
    /// rig or SocketCAN), the executor, rate, limits, duration and seed.
    #[arg(long, conflicts_with = "teleop_only")]
    config: Option<PathBuf>,
    /// Inject a fault into the simulated rig's drivers or cameras
    /// (repeatable): KIND[:ARG...][@START][+DURATION], e.g.
    /// `can-loss:0.2@1.5s`, `silent:slave:5@2s`, `sensor-spike:200@2s+10ms`.
    /// Kinds: can-loss:RATE, can-corrupt:length|values:RATE,
    /// silent:master|slave|sensor:N (cycles), sensor-stuck, sensor-spike:NEWTONS,
    /// joint-limit:J (1-6), deadman-release, camera-drop:CAM:RATE,
    /// camera-black:CAM (1-3), peg-planted:MM, driver-panic, mailbox-flood:N.
    /// The whole rig's summary then prints the fault table.
    #[arg(long = "fault", value_name = "SPEC", value_parser = fault_spec)]
    faults: Vec<machines::faults::FaultSpec>,
    /// `sim` (virtual clock, deterministic, as fast as it computes)
    /// or `threads` (one thread per process on the wall clock; SCHED_FIFO and
    /// mlockall when permitted) [default: sim].
    #[arg(long, conflicts_with = "config")]
    executor: Option<runtime::ExecutorKind>,
    /// Whole rig: where the grabber's images come from: `render` (the
    /// simulated cameras), `images:DIR` (a recorded sequence, `DIR/cam0`,
    /// `DIR/cam1`, ... as `rig track --images` reads), or
    /// `v4l:DEVICE[,DEVICE...]` (one V4L2 device per camera; `--features v4l`)
    /// [default: render].
    #[arg(long, value_name = "SOURCE", value_parser = camera_slot)]
    cameras: Option<machines::wiring::grabber::CameraSlot>,
    /// Several hosts: run this host's share of the whole rig, one of
    /// teleop, vision, view or world (needs a build with `--features zenoh`).
    /// The hosts find each other by `--connect` or rig.toml's `[hosts]`.
    #[arg(long, value_parser = role_arg, conflicts_with_all = ["teleop_only", "realtime"])]
    role: Option<machines::wiring::Role>,
    /// Several hosts: the endpoint of a host started before this one
    /// (repeatable), `tcp/HOST:PORT`.
    #[arg(long, value_name = "ENDPOINT", requires = "role", value_parser = endpoint_arg)]
    connect: Vec<String>,
    /// Several hosts: where this host listens (repeatable), `tcp/HOST:PORT`.
    #[arg(long, value_name = "ENDPOINT", requires = "role", value_parser = endpoint_arg)]
    listen: Vec<String>,
    /// Several hosts: the deployment's key prefix [default: rig].
    #[arg(long, requires = "role")]
    prefix: Option<String>,
    /// Several hosts: announce the dialogs and frame map of this checkout
    /// instead of those compiled in (hosts whose files differ refuse each other).
    #[arg(long, value_name = "DIR", requires = "role")]
    announce: Option<PathBuf>,
}

/// A `--cameras` flag.
fn camera_slot(text: &str) -> Result<machines::wiring::grabber::CameraSlot, String> {
    machines::wiring::grabber::CameraSlot::parse(text)
}

/// A `--role` flag.
fn role_arg(text: &str) -> Result<machines::wiring::Role, String> {
    machines::wiring::Role::parse(text)
}

/// A `--connect` or `--listen` flag.
fn endpoint_arg(text: &str) -> Result<String, String> {
    machines::run::config::check_endpoint(text).map(|()| text.to_string())
}

/// A duration flag: a number that rig.toml's `seconds` would accept.
fn seconds(text: &str) -> Result<f64, String> {
    let s: f64 = text.parse().map_err(|e| format!("`{text}`: {e}"))?;
    machines::run::config::check_seconds(s)
}

/// A `--fault` flag.
fn fault_spec(text: &str) -> Result<machines::faults::FaultSpec, String> {
    machines::faults::spec::parse(text).map_err(|e| e.to_string())
}

/// The faults of rig.toml's `[faults]` table and of the command line.
fn fault_plan(
    args: &RunArgs,
    file: Option<&RigFile>,
    period_s: f64,
) -> machines::faults::FaultPlan {
    let mut specs = file.map(|f| f.faults.clone()).unwrap_or_default();
    specs.extend(args.faults.iter().copied());
    machines::faults::FaultPlan::new(specs, period_s)
}

/// What the command line (and rig.toml) asks to run.
// One is made per run: the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
enum Job {
    /// The whole rig, and rig.toml's `[hosts]` for `--role`.
    WholeRig(whole_rig::WholeRig, machines::run::config::Hosts),
    /// The teleop controller alone, as the file says, or the tapping scenario.
    TeleopOnly(Option<RigFile>, teleop_only::Scenario),
}

/// The job `args` describe; a flag that does not apply to the scenario the
/// file chose is a usage error (exit 2).
fn job(args: &RunArgs) -> Result<Job, String> {
    let record_can = args.can_log.is_some();
    let file = match &args.config {
        Some(path) => Some(machines::run::config::load(path).map_err(|e| e.to_string())?),
        None => None,
    };
    let teleop = args.teleop_only
        || file
            .as_ref()
            .is_some_and(|f| f.scenario == RigScenario::TeleopOnly);
    if teleop {
        if let Some(path) = &args.config {
            refuse_whole_rig_flags(args, path)?;
        }
        let scenario = match &file {
            Some(f) => f.scenario(),
            None => teleop_only::Scenario {
                seconds: args
                    .seconds
                    .unwrap_or(teleop_only::Scenario::default().seconds),
                seed: args.seed.unwrap_or(1),
                layout: args.layout.map_or(Layout::Fd, Layout::from),
                executor: args.executor.unwrap_or_default(),
                ..teleop_only::Scenario::default()
            },
        };
        let injections = fault_plan(args, file.as_ref(), 1.0 / scenario.cycle_hz).injections();
        return Ok(Job::TeleopOnly(
            file,
            teleop_only::Scenario {
                record_can,
                injections,
                ..scenario
            },
        ));
    }
    let mut rig = whole_rig::WholeRig {
        record_can,
        ..whole_rig::WholeRig::default()
    };
    match &file {
        Some(f) => {
            rig.seed = f.seed;
            rig.layout = f.layout;
            rig.executor = f.executor;
            rig.limit_s = f.task_limit_s;
        }
        None => {
            rig.seed = args.seed.unwrap_or(rig.seed);
            rig.layout = args.layout.map_or(rig.layout, Layout::from);
            rig.executor = args.executor.unwrap_or(rig.executor);
            rig.limit_s = args.task_limit.unwrap_or(rig.limit_s);
        }
    }
    rig.faults = fault_plan(args, file.as_ref(), 1e-3);
    if let Some(slot) = &args.cameras {
        rig.cameras = slot.clone();
    }
    let hosts = file.map(|f| f.hosts).unwrap_or_default();
    Ok(Job::WholeRig(rig, hosts))
}

/// The file at `path` chose the teleop controller alone: the whole rig's
/// flags are usage errors, as they are beside `--teleop-only`.
fn refuse_whole_rig_flags(args: &RunArgs, path: &std::path::Path) -> Result<(), String> {
    let given = [
        ("--headless", args.headless),
        ("--viewer", args.viewer.is_some()),
        ("--viewer-public", args.viewer_public),
        ("--realtime", args.realtime),
    ];
    if let Some((flag, _)) = given.iter().find(|(_, on)| *on) {
        Cli::command()
            .error(
                clap::error::ErrorKind::ArgumentConflict,
                format!(
                    "the argument '{flag}' does not apply to scenario \"teleop-only\", \
                     which {} selects",
                    path.display()
                ),
            )
            .exit();
    }
    Ok(())
}

/// The teleop controller alone.
fn run_teleop_only(
    file: Option<RigFile>,
    scenario: teleop_only::Scenario,
) -> Result<Outcome, String> {
    let seconds = file.as_ref().map_or(scenario.seconds, |f| f.seconds);
    match &file {
        Some(f) => eprintln!("rig: {}", f.describe()),
        None => eprintln!(
            "rig: teleop controller against the simulated rig (CAN {:?}, {:.1} s simulated, seed {})",
            scenario.layout, scenario.seconds, scenario.seed
        ),
    }
    let mut progress = RunProgress::new((seconds * 1e3).round() as u64, "ms");
    let mut at = |t: f64| progress.set((t * 1e3).round() as u64, String::new);
    let outcome = match &file {
        Some(file) => file.run_recording(scenario.record_can, &mut at),
        None => teleop_only::run(&scenario, &mut at),
    };
    progress.finish();
    outcome
}

/// The whole rig, with the web viewer unless `--headless`.
fn run_whole_rig(args: &RunArgs, rig: whole_rig::WholeRig) -> Result<Outcome, String> {
    eprintln!(
        "rig: the whole simulated rig (teleop, tracker and view supervisors; \
         the model operator inserts the peg; seed {}, CAN {:?}, executor {})",
        rig.seed,
        rig.layout,
        rig.executor.name()
    );
    let cell = rig.workcell();
    let addr = args.viewer.unwrap_or(SocketAddr::from(([127, 0, 0, 1], 0)));
    let web = if args.headless {
        None
    } else {
        let scene = world::display::scene(&cell);
        let config = viewer::ViewerConfig {
            addr,
            public: args.viewer_public,
            ..viewer::ViewerConfig::default()
        };
        let web = viewer::WebViewer::start_with(config, scene)
            .map_err(|e| format!("cannot start the web viewer on {addr}: {e}"))?;
        if let Some(warning) = viewer::public_warning(web.addr())
            && args.viewer_public
        {
            eprintln!("rig: warning: {warning}");
        }
        eprintln!("rig: web viewer at {} (open it in a browser)", web.url());
        Some(web)
    };
    // Watched runs go at wall-clock speed; logs and pipes as fast as they can.
    let interactive = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let pace = args.realtime || (web.is_some() && interactive);
    let started = std::time::Instant::now();
    let mut shown = 0;
    let mut progress = RunProgress::new((rig.limit_s * 1e3).round() as u64, "ms (limit)");
    let outcome = whole_rig::run(&rig, |p| {
        let mut feed = world::display::Feed::new(&cell);
        if let Some(web) = &web
            && p.view_version != shown
        {
            shown = p.view_version;
            web.publish(&feed.update(p));
        }
        if pace && rig.executor == runtime::ExecutorKind::Sim {
            let ahead = p.t - started.elapsed().as_secs_f64();
            if ahead > 0.0 {
                std::thread::sleep(std::time::Duration::from_secs_f64(ahead));
            }
        }
        progress.set((p.t * 1e3).round() as u64, || {
            let error = p.peg_error_mm.map_or("-".into(), |e| format!("{e:.2} mm"));
            format!(
                "operator {} teleop {} tracker {} view {} peg error {error}",
                summary::phase_name(p.phase),
                p.states[0].1,
                p.states[1].1,
                p.states[2].1,
            )
        });
    });
    progress.finish();
    let outcome = outcome?;
    finish(args, &outcome, Some(&rig.faults))?;
    if let Some(web) = web {
        if interactive {
            // The recorded run stays up with a time slider; Ctrl-C ends the
            // process, and the viewer with it.
            eprintln!(
                "rig: replay of the run at {} (time slider; Ctrl-C to quit)",
                web.url()
            );
            web.serve_replay(&std::sync::atomic::AtomicBool::new(false));
        } else {
            web.shutdown();
        }
    }
    Ok(outcome)
}

/// Whatever ran: the summary, the report, the CAN log and the experiments.
/// `faults`: the whole rig's, whose table follows the summary.
fn finish(
    args: &RunArgs,
    outcome: &Outcome,
    faults: Option<&machines::faults::FaultPlan>,
) -> Result<(), String> {
    let figures = summary::Figures::of(outcome);
    print!("{}", summary::text(&figures, &outcome.state_changes));
    let fault_table = faults
        .filter(|p| !p.is_empty())
        .map(|plan| machines::faults::table::summary(plan, outcome));
    if let Some(table) = &fault_table {
        print!("{table}");
    }
    report::write(outcome, &figures, &args.report)?;
    if let Some(table) = &fault_table {
        let path = args.report.join("faults.md");
        std::fs::write(&path, table.trim_start())
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    if let Some(path) = &args.can_log {
        let text = drivers::can::candump::format_log(&outcome.can_log);
        std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        println!(
            "CAN log ({} frames) written to {}",
            outcome.can_log.len(),
            path.display()
        );
    }
    if args.experiments {
        let steps = machines::experiments::plots::EXPERIMENTS;
        eprintln!("rig: reproducing the teleoperation figures (this takes a while)");
        let mut progress = RunProgress::new(steps.len() as u64, "experiments");
        machines::experiments::plots::write_all(&args.report, |k| {
            progress.set(k as u64, || steps[k].to_string());
        })?;
        progress.set(steps.len() as u64, || "done".to_string());
        progress.finish();
    }
    println!("report written to {}", args.report.display());
    Ok(())
}

/// One host of several (`--role`): its share of the whole rig.
#[cfg(feature = "zenoh")]
fn run_host(
    args: &RunArgs,
    role: machines::wiring::Role,
    rig: whole_rig::WholeRig,
    hosts: machines::run::config::Hosts,
) -> Result<(), String> {
    use machines::run::hosted::{self, HostedRun};
    let (mut listen, mut connect) = hosts.links_of(role);
    listen.extend(args.listen.iter().cloned());
    connect.extend(args.connect.iter().cloned());
    if listen.is_empty() && connect.is_empty() {
        return Err(format!(
            "the {} host needs endpoints: --listen and --connect, or a [hosts] table in \
             rig.toml (--config)",
            role.name()
        ));
    }
    let mut h = HostedRun::new(role, rig);
    h.listen = listen;
    h.connect = connect;
    if let Some(p) = args.prefix.clone().or(hosts.prefix) {
        h.prefix = p;
    }
    h.announce = args.announce.clone();
    eprintln!(
        "rig: the {} host of the whole rig (listens on {:?}, connects to {:?})",
        role.name(),
        h.listen,
        h.connect
    );
    eprint!("{}", machines::wiring::share::share(role).describe());
    let say = |line: serde_json::Value| {
        use std::io::Write;
        let mut out = std::io::stdout().lock();
        let _ = writeln!(out, "{line}");
        let _ = out.flush();
    };
    let outcome = hosted::run(&h, &mut |line| say(line)).inspect_err(|e| {
        say(serde_json::json!({"kind": "error", "message": e}));
    })?;
    eprint!("{}", hosted::summary(&outcome));
    match outcome.inserted {
        Some(false) => Err("the peg was not inserted".into()),
        _ => Ok(()),
    }
}

#[cfg(not(feature = "zenoh"))]
fn run_host(
    _: &RunArgs,
    role: machines::wiring::Role,
    _: whole_rig::WholeRig,
    _: machines::run::config::Hosts,
) -> Result<(), String> {
    Err(format!(
        "--role {} needs the rig built with several-hosts support: \
         cargo run --release --features zenoh -- --role {} ...",
        role.name(),
        role.name()
    ))
}

fn run(args: &RunArgs) -> Result<(), String> {
    if let Some(role) = args.role {
        return match job(args)? {
            Job::WholeRig(rig, hosts) => run_host(args, role, rig, hosts),
            Job::TeleopOnly(..) => {
                Err("--role runs a share of the whole rig, not the teleop-only scenario".into())
            }
        };
    }
    match job(args)? {
        Job::WholeRig(rig, _) => run_whole_rig(args, rig).map(|_| ()),
        Job::TeleopOnly(file, scenario) => {
            let outcome = run_teleop_only(file, scenario)?;
            finish(args, &outcome, None)
        }
    }
}

/// The runtime's `tracing` events on stderr: warnings and errors unless
/// `RUST_LOG` says otherwise.
fn install_log() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .try_init();
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    install_log();
    let result = match &cli.command {
        None => run(&cli.run),
        Some(Command::Track(a)) => machines::tracker::run(a).map(|s| {
            println!("{}", serde_json::to_string_pretty(&s).unwrap_or_default());
        }),
        Some(Command::Calibrate(a)) => machines::calibrate::run(a).map(|s| {
            println!("{}", serde_json::to_string_pretty(&s).unwrap_or_default());
        }),
        Some(Command::Soak(a)) => run_soak(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("rig: error: {e}");
            ExitCode::FAILURE
        }
    }
}
