//! `rig`: the teleoperation rig's supervisor.
//!
//! With no subcommand it runs the whole simulated rig: the teleop, tracker
//! and view supervisors on the runtime, the model operator inserting a peg
//! into a hole through the master while the tracker follows both in three
//! rendered cameras and the view controller shows them (in a web viewer on
//! 127.0.0.1 unless `--headless`); a progress line, a summary and a report
//! directory. `--config rig.toml` takes the run from the file (the whole
//! rig by default; `scenario = "teleop-only"` or `--teleop-only` runs the
//! teleop controller alone: the tapping scenario, or the real arms).
//! `rig track` and `rig calibrate` are the offline tracking and calibration
//! tools.

use clap::{Parser, Subcommand, ValueEnum};
use drivers::can::Layout;
use machines::rig::config::{RigFile, RigScenario};
use machines::rig::{report, scenario};
use machines::workcell;
use std::io::{IsTerminal, Write};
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
}

#[derive(Clone, Copy, ValueEnum)]
enum LayoutArg {
    Classic,
    Fd,
}

#[derive(clap::Args)]
struct RunArgs {
    /// Run the teleop controller alone against the simulated rig (the tapping scenario).
    #[arg(long)]
    teleop_only: bool,
    /// Whole rig: do not start the web viewer.
    #[arg(long)]
    headless: bool,
    /// Whole rig: where the web viewer listens (port 0: any free port).
    #[arg(long, default_value = "127.0.0.1:0")]
    viewer: SocketAddr,
    /// Whole rig: let the web viewer listen on a non-loopback address
    /// (anyone who can reach it sees the stream).
    #[arg(long)]
    viewer_public: bool,
    /// Whole rig: keep simulated time from running ahead of wall-clock time
    /// (the default with the viewer on an interactive terminal).
    #[arg(long)]
    realtime: bool,
    /// Whole rig: give up after this many simulated seconds.
    #[arg(long, default_value_t = 30.0, value_parser = seconds)]
    task_limit: f64,
    /// Simulated seconds to run (teleop only).
    #[arg(long, default_value_t = 6.0, value_parser = seconds)]
    seconds: f64,
    /// Seed of the simulated rig (noise, biases).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// CAN frame layout on the virtual bus.
    #[arg(long, value_enum, default_value = "fd")]
    layout: LayoutArg,
    /// Where the report goes.
    #[arg(long, default_value = "rig-report")]
    report: PathBuf,
    /// Also reproduce the thesis's teleoperation figures (tapping, MEC, impact, Bode) in the report.
    #[arg(long)]
    experiments: bool,
    /// Take the backend (simulated rig or SocketCAN), rate, limits and duration from this rig.toml.
    #[arg(long)]
    config: Option<PathBuf>,
    /// `sim` (virtual clock, deterministic, as fast as it computes)
    /// or `threads` (one thread per process on the wall clock; SCHED_FIFO and
    /// mlockall when permitted).
    #[arg(long, default_value = "sim")]
    executor: runtime::ExecutorKind,
}

/// A duration flag: a number that rig.toml's `seconds` would accept.
fn seconds(text: &str) -> Result<f64, String> {
    let s: f64 = text.parse().map_err(|e| format!("`{text}`: {e}"))?;
    machines::rig::config::check_seconds(s)
}

/// The teleop controller alone: the tapping scenario, or what `file` says.
fn run_teleop_only(args: &RunArgs, file: Option<RigFile>) -> Result<(), String> {
    let scenario = scenario::Scenario {
        seconds: args.seconds,
        seed: args.seed,
        layout: match args.layout {
            LayoutArg::Classic => Layout::Classic,
            LayoutArg::Fd => Layout::Fd,
        },
        executor: args.executor,
        ..scenario::Scenario::default()
    };
    let total = file
        .as_ref()
        .map_or(scenario.seconds, |f| f.seconds)
        .max(1e-9);
    let progress = |t: f64| {
        eprint!(
            "\r  simulating {:5.1} / {:.1} s [{:3.0}%]",
            t,
            total,
            100.0 * t / total
        );
        let _ = std::io::stderr().flush();
    };
    let outcome = match &file {
        Some(file) => {
            eprintln!("rig: {}", file.describe());
            file.run(progress)?
        }
        None => {
            eprintln!(
                "rig: teleop controller against the simulated rig (CAN {:?}, {:.1} s simulated, seed {})",
                scenario.layout, scenario.seconds, scenario.seed
            );
            scenario::run(&scenario, progress)?
        }
    };
    eprintln!();
    print!("{}", report::summary_text(&outcome));
    report::write(&outcome, &args.report)?;
    if args.experiments {
        eprintln!("rig: reproducing the teleoperation figures (this takes a while)");
        machines::teleop::plots::write_all(&args.report)?;
    }
    println!("report written to {}", args.report.display());
    Ok(())
}

/// The whole rig, with the seed, layout, executor and task limit from
/// `file` when given (else from the command line).
fn run_whole_rig(args: &RunArgs, file: Option<RigFile>) -> Result<(), String> {
    let mut rig = workcell::scenario::WholeRig {
        seed: args.seed,
        limit_s: args.task_limit,
        layout: match args.layout {
            LayoutArg::Classic => Layout::Classic,
            LayoutArg::Fd => Layout::Fd,
        },
        executor: args.executor,
        ..workcell::scenario::WholeRig::default()
    };
    if let Some(f) = &file {
        rig.seed = f.seed;
        rig.layout = f.layout;
        rig.executor = f.executor;
        rig.limit_s = f.task_limit_s;
    }
    eprintln!(
        "rig: the whole simulated rig (teleop, tracker and view supervisors; \
         the model operator inserts the peg; seed {}, CAN {:?}, executor {})",
        rig.seed,
        rig.layout,
        rig.executor.name()
    );
    let cell = rig.workcell();
    let web = if args.headless {
        None
    } else {
        let scene = workcell::display::scene(&cell);
        let config = viewer::ViewerConfig {
            addr: args.viewer,
            public: args.viewer_public,
            ..viewer::ViewerConfig::default()
        };
        let web = viewer::WebViewer::start_with(config, scene)
            .map_err(|e| format!("cannot start the web viewer on {}: {e}", args.viewer))?;
        if let Some(warning) = viewer::public_warning(web.addr())
            && args.viewer_public
        {
            eprintln!("rig: warning: {warning}");
        }
        eprintln!("rig: web viewer at {} (open it in a browser)", web.url());
        Some(web)
    };
    // Watched runs go at wall-clock speed; logs and pipes as fast as they can.
    let interactive = std::io::stderr().is_terminal();
    let pace = args.realtime || (web.is_some() && interactive);
    let started = std::time::Instant::now();
    let (mut shown, mut printed) = (0, f64::NEG_INFINITY);
    let mut feed = workcell::display::Feed::new(&cell);
    let outcome = workcell::scenario::run(&rig, |p| {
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
        if p.t - printed >= 0.1 {
            printed = p.t;
            let error = p.peg_error_mm.map_or("-".into(), |e| format!("{e:.2} mm"));
            eprint!(
                "\r  {:5.1} s  operator {:<10} teleop {:<15} tracker {:<10} view {:<14} peg error {:<9}",
                p.t,
                workcell::summary::phase_name(p.phase),
                p.states[0].1,
                p.states[1].1,
                p.states[2].1,
                error
            );
            let _ = std::io::stderr().flush();
        }
    })?;
    eprintln!();
    let figures = workcell::summary::Figures::of(&outcome, rig.camera_hz);
    print!(
        "{}",
        workcell::summary::text(&figures, &outcome.state_changes)
    );
    workcell::report::write(&outcome, &figures, &args.report)?;
    println!("report written to {}", args.report.display());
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
    Ok(())
}

/// rig.toml (when given) picks the scenario, the backend, the executor, the
/// rate, the limits and the duration.
fn run(args: &RunArgs) -> Result<(), String> {
    let file = match &args.config {
        Some(path) => Some(machines::rig::config::load(path).map_err(|e| e.to_string())?),
        None => None,
    };
    let teleop_only = args.teleop_only
        || file
            .as_ref()
            .is_some_and(|f| f.scenario == RigScenario::TeleopOnly);
    if teleop_only {
        run_teleop_only(args, file)
    } else {
        run_whole_rig(args, file)
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        None => run(&cli.run),
        Some(Command::Track(a)) => machines::tracker::run(a).map(|s| {
            println!("{}", serde_json::to_string_pretty(&s).unwrap_or_default());
        }),
        Some(Command::Calibrate(a)) => machines::calibrate::run(a).map(|s| {
            println!("{}", serde_json::to_string_pretty(&s).unwrap_or_default());
        }),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("rig: error: {e}");
            ExitCode::FAILURE
        }
    }
}
