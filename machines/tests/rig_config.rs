//! `rig --config rig.toml`: the shipped example, the sim backend against the
//! default run, and the socketcan backend's errors.

use machines::run::config::{self, Backend, RigFile};
use machines::run::outcome::Outcome;
use machines::run::teleop_only::{self as scenario, Scenario};
use std::path::{Path, PathBuf};

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(path)
}

fn behaviour(o: &Outcome) -> Vec<runtime::TraceRecord> {
    o.trace.iter().map(|r| r.behaviour()).collect()
}

#[test]
fn the_shipped_sim_file_runs_what_rig_runs_without_config() {
    let mut file = config::load(&repo("rig.toml")).expect("rig.toml parses");
    assert_eq!(file.backend, Backend::Sim);
    assert_eq!(file, RigFile::default(), "rig.toml states the defaults");
    file.seconds = 1.0;
    let from_file = file.run(|_| {}).expect("runs");
    let plain = scenario::run(
        &Scenario {
            seconds: 1.0,
            ..Scenario::default()
        },
        |_| {},
    )
    .expect("runs");
    assert_eq!(behaviour(&from_file), behaviour(&plain));
    assert_eq!(from_file.teleop.peak_force, plain.teleop.peak_force);
    assert_eq!(from_file.final_state("teleop"), "Position-Force");
}

#[test]
fn the_file_sets_the_rate_and_the_limits_of_a_sim_run() {
    let text = "seconds = 0.5\ncycle_hz = 500\n[safety]\nforce_limit_n = 0.05\n";
    let file = config::parse(text, Path::new("t.toml")).unwrap();
    let o = file.run(|_| {}).unwrap();
    // 500 Hz for 0.5 s.
    assert_eq!(o.teleop.cycles, 250);
    // Sensor noise and bias exceed a 0.05 N limit: the safe hold.
    assert_eq!(
        o.final_state("teleop"),
        "Safe-Hold",
        "{:?}",
        o.state_changes
    );
    assert!(
        o.teleop.faults.iter().any(|f| f.contains("Force-Limit")),
        "{:?}",
        o.teleop.faults
    );
}

#[cfg(not(feature = "socketcan"))]
#[test]
fn without_the_feature_socketcan_says_how_to_rebuild() {
    let file = config::load(&repo("docs/rig-socketcan.toml")).unwrap();
    let e = file.run(|_| {}).unwrap_err();
    assert!(e.contains("--features socketcan"), "{e}");
}

#[cfg(feature = "socketcan")]
#[test]
fn a_missing_interface_is_a_clear_error() {
    let text = "backend = \"socketcan\"\nseconds = 0.1\n[can]\ninterfaces = [\"nosuchcan0\"]\n";
    let file = config::parse(text, Path::new("t.toml")).unwrap();
    let e = file.run(|_| {}).unwrap_err();
    assert!(e.contains("nosuchcan0"), "{e}");
    assert!(e.contains("cannot open"), "{e}");
}

/// Needs a virtual CAN interface (`ip link add dev vcan0 type vcan && ip link
/// set up vcan0`) named in `RIG_VCAN`; skipped otherwise. With no device on
/// the bus the supervisor hears nothing and waits in Initialising.
#[cfg(feature = "socketcan")]
#[test]
fn over_vcan_with_no_devices_the_supervisor_waits() {
    let Ok(iface) = std::env::var("RIG_VCAN") else {
        eprintln!("skipped: set RIG_VCAN to a vcan interface to run");
        return;
    };
    let text =
        format!("backend = \"socketcan\"\nseconds = 0.05\n[can]\ninterfaces = [\"{iface}\"]\n");
    let file = config::parse(&text, Path::new("t.toml")).unwrap();
    let o = file.run(|_| {}).expect("runs over vcan");
    assert_eq!(o.teleop.cycles, 50);
    assert_eq!(o.link.frames, 0, "nobody else on {iface}");
    assert_eq!(o.final_state("teleop"), "Initialising");
}

#[test]
fn a_duration_that_would_overflow_the_clock_is_refused_with_its_line() {
    for bad in ["1e20", "inf", "-inf", "nan", "0.0", "86400.5"] {
        let text = format!("seed = 2\nseconds = {bad}\n");
        let e = config::parse(&text, Path::new("t.toml")).unwrap_err();
        assert_eq!(
            (e.line, e.key.as_deref()),
            (Some(2), Some("seconds")),
            "{bad}: {e}"
        );
        assert!(e.message.contains("at most 86400"), "{bad}: {e}");
        assert!(e.to_string().starts_with("t.toml:2:"), "{bad}: {e}");
    }
    let longest = format!("seconds = {}\n", config::MAX_SECONDS);
    assert_eq!(
        config::parse(&longest, Path::new("t.toml"))
            .unwrap()
            .seconds,
        config::MAX_SECONDS
    );
    assert_eq!(config::check_seconds(1.5), Ok(1.5));
}

#[test]
fn the_seconds_flag_refuses_what_the_file_refuses() {
    for bad in ["inf", "1e20", "NaN", "-1", "ten"] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_rig"))
            .args(["--teleop-only", "--headless", &format!("--seconds={bad}")])
            .output()
            .expect("rig runs");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{bad}: {stderr}");
        assert!(stderr.contains("--seconds"), "{bad}: {stderr}");
        assert!(stderr.contains(bad), "{bad}: {stderr}");
        if bad != "ten" {
            assert!(stderr.contains("at most 86400"), "{bad}: {stderr}");
        }
    }
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_rig"))
        .args(["--task-limit", "inf"])
        .output()
        .expect("rig runs");
    assert_eq!(out.status.code(), Some(2));
}

proptest::proptest! {
    /// No mutation of the shipped files makes the check panic, and what it
    /// accepts has a duration the clock can hold.
    #[test]
    fn mutated_files_never_panic(
        which in 0usize..2,
        edits in proptest::collection::vec((0usize..4096, "[ -~\n]{0,6}", 0usize..4), 0..6)
    ) {
        let shipped = ["rig.toml", "docs/rig-socketcan.toml"][which];
        let mut text = std::fs::read_to_string(repo(shipped)).unwrap();
        for (at, insert, remove) in edits {
            let mut at = at % (text.len() + 1);
            while !text.is_char_boundary(at) {
                at -= 1;
            }
            let mut end = (at + remove).min(text.len());
            while !text.is_char_boundary(end) {
                end += 1;
            }
            text.replace_range(at..end, &insert);
        }
        match config::parse(&text, Path::new("m.toml")) {
            Ok(file) => proptest::prop_assert!(config::check_seconds(file.seconds).is_ok()),
            Err(e) => proptest::prop_assert!(e.to_string().starts_with("m.toml")),
        }
    }
}

#[test]
fn the_hosts_table_gives_each_role_its_endpoint_and_whom_to_connect_to() {
    use machines::wiring::Role;
    let text = "[hosts]\nteleop = \"tcp/10.0.0.1:7447\"\nvision = \"tcp/10.0.0.2:7447\"\n\
                view = \"tcp/10.0.0.3:7447\"\nworld = \"tcp/10.0.0.4:7447\"\nprefix = \"cell2\"\n";
    let file = config::parse(text, Path::new("t.toml")).unwrap();
    assert_eq!(file.hosts.prefix.as_deref(), Some("cell2"));
    let (listen, connect) = file.hosts.links_of(Role::View);
    assert_eq!(listen, ["tcp/10.0.0.3:7447"]);
    assert_eq!(connect, ["tcp/10.0.0.1:7447", "tcp/10.0.0.2:7447"]);
    let (listen, connect) = file.hosts.links_of(Role::Teleop);
    assert_eq!(listen, ["tcp/10.0.0.1:7447"]);
    assert!(connect.is_empty());

    let e = config::parse(
        "[hosts]\ncamera = \"tcp/10.0.0.9:7447\"\n",
        Path::new("t.toml"),
    )
    .unwrap_err();
    assert!(e.to_string().contains("camera"), "{e}");
    let e = config::parse("[hosts]\nview = \"10.0.0.3\"\n", Path::new("t.toml")).unwrap_err();
    assert_eq!(e.line, Some(2), "{e}");
    assert_eq!(e.key.as_deref(), Some("hosts.view"), "{e}");
    assert!(e.message.contains("tcp/HOST:PORT"), "{e}");
}
