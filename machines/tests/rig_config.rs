//! `rig --config rig.toml`: the shipped example, the sim backend against the
//! default run, and the socketcan backend's errors.

use machines::rig::config::{self, Backend, RigFile};
use machines::rig::scenario::{self, Outcome, Scenario};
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
    assert_eq!(from_file.log.peak_force, plain.log.peak_force);
    assert_eq!(from_file.final_state, "Position-Force");
}

#[test]
fn the_file_sets_the_rate_and_the_limits_of_a_sim_run() {
    let text = "seconds = 0.5\ncycle_hz = 500\n[safety]\nforce_limit_n = 0.05\n";
    let file = config::parse(text, Path::new("t.toml")).unwrap();
    let o = file.run(|_| {}).unwrap();
    // 500 Hz for 0.5 s.
    assert_eq!(o.log.cycles, 250);
    // Sensor noise and bias exceed a 0.05 N limit: the safe hold.
    assert_eq!(o.final_state, "Safe-Hold", "{:?}", o.state_changes);
    assert!(
        o.log.faults.iter().any(|f| f.contains("Force-Limit")),
        "{:?}",
        o.log.faults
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
    assert_eq!(o.log.cycles, 50);
    assert_eq!(o.link.frames, 0, "nobody else on {iface}");
    assert_eq!(o.final_state, "Initialising");
}
