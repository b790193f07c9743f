//! The `rig` binary as a user runs it: flags that do not apply to the
//! chosen scenario are usage errors (exit 2, with a message naming them),
//! `--config` runs what the file says, and `--can-log` writes a candump log
//! that can-utils' `log2asc` reads.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn rig(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rig"))
        .args(args)
        .output()
        .expect("the rig binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rig-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(path)
}

/// Exit code 2 and a message that names every one of `names`.
fn usage_error(args: &[&str], names: &[&str]) {
    let o = rig(args);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
    for n in names {
        assert!(e.contains(n), "{args:?}: {n} not named in: {e}");
    }
}

#[test]
fn flags_of_the_other_scenario_are_usage_errors() {
    // --seconds is the teleop controller's alone.
    usage_error(&["--seconds", "2"], &["--seconds", "--teleop-only"]);
    for flag in [
        &["--headless"][..],
        &["--realtime"],
        &["--viewer", "127.0.0.1:0"],
        &["--task-limit", "5"],
    ] {
        let mut args = vec!["--teleop-only"];
        args.extend_from_slice(flag);
        usage_error(&args, &[flag[0], "--teleop-only"]);
    }
    usage_error(&["--headless", "--viewer", "127.0.0.1:0"], &["--viewer"]);
}

#[test]
fn the_file_says_what_runs_so_the_flags_that_would_are_usage_errors() {
    let file = repo("rig.toml");
    let file = file.to_str().unwrap();
    for flag in [
        &["--seed", "3"][..],
        &["--layout", "classic"],
        &["--task-limit", "5"],
        &["--executor", "threads"],
        &["--teleop-only"],
    ] {
        let mut args = vec!["--config", file];
        args.extend_from_slice(flag);
        usage_error(&args, &[flag[0], "--config"]);
    }
    // A file that chose the teleop controller alone refuses the whole rig's flags.
    let dir = scratch("teleop-file");
    let teleop = dir.join("teleop.toml");
    std::fs::write(&teleop, "scenario = \"teleop-only\"\nseconds = 0.2\n").unwrap();
    usage_error(
        &["--config", teleop.to_str().unwrap(), "--headless"],
        &["--headless", "teleop-only", "teleop.toml"],
    );
}

#[test]
fn durations_that_would_overflow_the_clock_are_usage_errors() {
    for bad in ["inf", "1e20", "nan", "-1", "0"] {
        let seconds = format!("--seconds={bad}");
        usage_error(&["--teleop-only", &seconds], &["--seconds"]);
        let limit = format!("--task-limit={bad}");
        usage_error(&[&limit], &["--task-limit"]);
    }
}

#[test]
fn the_config_file_runs_the_whole_rig_or_the_teleop_controller() {
    let dir = scratch("config");
    let report = dir.join("report");
    let o = rig(&[
        "--config",
        repo("rig.toml").to_str().unwrap(),
        "--headless",
        "--report",
        report.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.starts_with("the whole rig:"), "{out}");
    assert!(out.contains("peg inserted"), "{out}");
    assert!(report.join("workcell_insertion.png").is_file());

    let teleop = dir.join("teleop.toml");
    std::fs::write(&teleop, "scenario = \"teleop-only\"\nseconds = 0.3\n").unwrap();
    let o = rig(&[
        "--config",
        teleop.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.starts_with("the teleop controller:"), "{out}");
    assert!(out.contains("300 control cycles"), "{out}");
    assert!(report.join("teleop_cycles.png").is_file());
}

#[test]
fn with_faults_the_summary_and_the_report_carry_the_fault_table() {
    let dir = scratch("faults");
    let report = dir.join("report");
    let o = rig(&[
        "--headless",
        "--task-limit",
        "1.5",
        "--fault",
        "sensor-spike:200@1s",
        "--report",
        report.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let row = "| `sensor-spike:200@1s` | teleop: Safe-Hold | teleop: Position-Force -> Safe-Hold (Force-Limit) |";
    assert!(stdout(&o).contains(row), "{}", stdout(&o));
    let table = std::fs::read_to_string(report.join("faults.md")).expect("faults.md written");
    assert!(table.contains(row), "{table}");
    assert!(table.contains("unexplained losses: 0"), "{table}");

    let bad = rig(&["--headless", "--fault", "can-loss:2"]);
    assert_eq!(bad.status.code(), Some(2), "{}", stderr(&bad));
    assert!(stderr(&bad).contains("can-loss:2"), "{}", stderr(&bad));
}

#[test]
fn progress_in_a_log_is_plain_lines() {
    let dir = scratch("progress");
    let o = rig(&[
        "--teleop-only",
        "--seconds",
        "0.5",
        "--report",
        dir.join("report").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    // stderr is a pipe here: no carriage returns, a last line at the end.
    assert!(!e.contains('\r'), "{e:?}");
    assert!(e.contains("500/500 ms [100%]"), "{e}");
}

#[test]
fn the_can_log_is_a_candump_log_that_log2asc_reads() {
    let dir = scratch("can-log");
    let log = dir.join("bus.log");
    let o = rig(&[
        "--teleop-only",
        "--seconds",
        "0.2",
        "--can-log",
        log.to_str().unwrap(),
        "--report",
        dir.join("report").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&log).expect("the log is written");
    let entries = drivers::can::candump::parse_log(&text).expect("candump format");
    // The FD layout: sync and two commands out, three readings back, per cycle.
    assert!(entries.len() >= 6 * 190, "{} frames", entries.len());
    assert!(stdout(&o).contains(&format!("CAN log ({} frames)", entries.len())));

    let asc = match Command::new("log2asc")
        .arg("-I")
        .arg(&log)
        .arg("vcan0")
        .output()
    {
        Ok(out) => out,
        Err(e) => {
            // Under CI the check must run: a missing can-utils is a failure.
            assert!(
                std::env::var("CI").as_deref() != Ok("true"),
                "log2asc is missing under CI=true (.ci/install-deps installs can-utils): {e}"
            );
            eprintln!("note: log2asc not installed ({e}); the can-utils check did not run");
            return;
        }
    };
    assert!(asc.status.success(), "log2asc: {}", stderr(&asc));
    let asc = stdout(&asc);
    let frames = asc.lines().filter(|l| l.contains(" Rx ")).count();
    assert_eq!(frames, entries.len(), "{asc}");
    assert!(asc.contains("CANFD"), "{asc}");
}

/// `rig` on `threads` with the right to real-time scheduling taken away
/// (`setpriv` drops CAP_SYS_NICE, `prlimit` sets RLIMIT_RTPRIO to 0), with
/// `RUST_LOG` set to `rust_log`.
fn without_realtime(rust_log: &str, dir: &Path) -> Option<Output> {
    let out = Command::new("setpriv")
        .args(["--inh-caps=-sys_nice", "--bounding-set=-sys_nice", "--"])
        .args(["prlimit", "--rtprio=0", "--"])
        .arg(env!("CARGO_BIN_EXE_rig"))
        .args(["--teleop-only", "--seconds", "0.1", "--executor", "threads"])
        .arg("--report")
        .arg(dir.join("report"))
        .env("RUST_LOG", rust_log)
        .output();
    match out {
        Ok(o) => Some(o),
        Err(e) => {
            assert!(
                std::env::var("CI").as_deref() != Ok("true"),
                "setpriv (util-linux) is missing under CI=true: {e}"
            );
            eprintln!("note: setpriv not available ({e}); the log check did not run");
            None
        }
    }
}

#[test]
fn the_runtimes_warning_about_refused_realtime_reaches_the_user() {
    let dir = scratch("log");
    let Some(o) = without_realtime("warn", &dir) else {
        return;
    };
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(e.contains("WARN"), "{e}");
    assert!(e.contains("real-time scheduling refused"), "{e}");
    // RUST_LOG=off silences the runtime's log (the summary still says it).
    let Some(o) = without_realtime("off", &dir) else {
        return;
    };
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(!e.contains("real-time scheduling refused"), "{e}");
}

#[test]
fn bad_host_flags_are_refused_at_once_naming_what_is_wrong() {
    let started = std::time::Instant::now();
    usage_error(
        &["--role", "camera"],
        &["unknown role `camera`", "teleop, vision, view, world"],
    );
    usage_error(
        &["--role", "view", "--connect", "10.0.0.2:7447"],
        &["tcp/HOST:PORT", "10.0.0.2:7447"],
    );
    usage_error(&["--connect", "tcp/127.0.0.1:7447"], &["--role"]);
    usage_error(&["--teleop-only", "--role", "teleop"], &["--role"]);
    usage_error(
        &["--cameras", "usb:0"],
        &["render, images:DIR or v4l:DEVICE"],
    );
    // A role with nowhere to listen or connect.
    let o = rig(&["--headless", "--role", "vision"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("--listen and --connect") || e.contains("--features zenoh"),
        "{e}"
    );
    assert!(started.elapsed() < std::time::Duration::from_secs(10));
}
