//! `rig`: the teleoperation rig's supervisor.
//!
//! With no subcommand it runs the default scenario: the teleop controller
//! against the simulated rig over a virtual CAN bus, with a progress line, a
//! summary, and a report directory. `rig track` and `rig calibrate` are the
//! offline tracking and calibration tools.

use clap::{Parser, Subcommand, ValueEnum};
use drivers::can::Layout;
use machines::rig::{report, scenario};
use std::io::Write;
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
    /// Simulated seconds to run.
    #[arg(long, default_value_t = 6.0)]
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
}

fn run_default(args: &RunArgs) -> Result<(), String> {
    // rig.toml picks the backend, the rate, the limits and the duration.
    let file = match &args.config {
        Some(path) => Some(machines::rig::config::load(path).map_err(|e| e.to_string())?),
        None => None,
    };
    let scenario = scenario::Scenario {
        seconds: args.seconds,
        seed: args.seed,
        layout: match args.layout {
            LayoutArg::Classic => Layout::Classic,
            LayoutArg::Fd => Layout::Fd,
        },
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

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        None => run_default(&cli.run),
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
