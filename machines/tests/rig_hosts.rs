//! The whole simulated rig as four OS processes, one host role each
//! (`rig --role teleop|vision|view|world`), every host in a network
//! namespace of its own that the test makes (veth pairs on a bridge;
//! 127.0.0.1 ports where namespaces cannot be made, and under `CI=true`
//! the namespaces must work).
//!
//! - The four hosts insert the peg through the same supervisor states as
//!   the one-process rig on `Sim` for the same seed (compared as
//!   `rig_executors` compares the executors; a brief tracker loss recovered
//!   from during the reach is set aside and printed, see
//!   `without_recovered_losses`).
//! - Killing the vision host: the view marks its poses lost and teleop
//!   holds the slave (Safe-Hold); every host ends, none hangs.
//! - Killing the teleop host is reported by every other host within 100 ms.
//! - Bad deployments are refused with a clear message within 2 s: an
//!   unreachable endpoint, two hosts for one role, different dialogs.
//!
//! Every wait has a deadline: a test fails, it never hangs.

use std::path::Path;
use std::time::{Duration, Instant};

use hosts::harness::{Checkout, Cluster, HostProcess, NetKind};
use machines::run::outcome::{StateChange, settled_sequence};
use machines::run::whole_rig::{self, WholeRig};
use machines::wiring::Role;
use serde_json::Value;

const RIG: &str = env!("CARGO_BIN_EXE_rig");
/// Joining, and the processes' start-up on a loaded machine.
const STARTUP: Duration = Duration::from_secs(30);
/// The whole task on the wall clock (the one-process run takes about 6 s).
const TASK: Duration = Duration::from_secs(120);
const SOON: Duration = Duration::from_secs(5);
const SEED: u64 = 1;

/// One cluster at a time: four hosts each already share the machine's cores.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn cluster() -> Cluster {
    let cluster = Cluster::new(Role::ALL.len()).unwrap_or_else(|e| panic!("{e}"));
    if cluster.kind() == NetKind::Loopback {
        eprintln!("network namespaces unavailable: hosts on 127.0.0.1 ports");
    }
    cluster
}

/// The command for host `i` of `cluster` in `role`, connecting to the
/// hosts started before it.
fn command(cluster: &Cluster, i: usize, role: Role, extra: &[&str]) -> std::process::Command {
    let mut c = cluster.command(i, Path::new(RIG));
    c.args(["--headless", "--seed", &SEED.to_string()])
        .args(["--role", role.name(), "--listen", cluster.endpoint(i)])
        .args(["--prefix", cluster.prefix()])
        .args([
            "--report",
            &std::env::temp_dir()
                .join("rig-hosts-report")
                .to_string_lossy(),
        ])
        .args(extra);
    for j in 0..i {
        c.args(["--connect", cluster.endpoint(j)]);
    }
    c
}

/// The four hosts, in the order of `Role::ALL`, each ready before the next starts.
fn start(cluster: &Cluster) -> Vec<HostProcess> {
    let mut hosts: Vec<HostProcess> = Vec::new();
    for (i, role) in Role::ALL.into_iter().enumerate() {
        let mut host = HostProcess::spawn(role.name(), command(cluster, i, role, &[])).unwrap();
        expect(&mut host, "ready", STARTUP);
        hosts.push(host);
    }
    for host in &mut hosts {
        expect(host, "started", STARTUP);
    }
    hosts
}

/// Wait until teleop teleoperates: the operator has the deadman pressed.
fn teleoperating(teleop: &mut HostProcess) {
    teleop
        .expect("teleoperation", STARTUP, |l| {
            l.contains(r#""kind":"state""#) && l.contains(r#""to":"Position-Force""#)
        })
        .unwrap_or_else(|e| panic!("{e}"));
}

fn json(line: &str) -> Value {
    serde_json::from_str(line).unwrap_or_else(|e| panic!("{line}: {e}"))
}

/// The next line of `kind` (or an error line, which fails the test).
fn expect(host: &mut HostProcess, kind: &str, timeout: Duration) -> (Instant, Value) {
    let wanted = format!(r#""kind":"{kind}""#);
    let (at, line) = host
        .expect(kind, timeout, |l| {
            l.contains(&wanted) || l.contains(r#""kind":"error""#)
        })
        .unwrap_or_else(|e| panic!("{e}"));
    let value = json(&line);
    assert_eq!(value["kind"], kind, "host `{}`: {line}", host.name);
    (at, value)
}

/// `settled` without the tracker's losses it recovered from (Lost, then
/// Reacquired and Locked again): on the wall clock, with the truth
/// reaching the renderer over the network, which frames a busy tracker
/// gets to, and how fresh the scene in them is, decides such a loss during
/// the fast reach. They are counted and printed; a loss it does not
/// recover from stays and fails the comparison, as every other change does.
fn without_recovered_losses(settled: Vec<String>) -> (Vec<String>, usize) {
    const RECOVERY: [&str; 3] = [
        "Track-Lost Degraded -> Lost",
        "Reacquired Lost -> Degraded",
        "Locked-On Degraded -> Locked",
    ];
    let mut out: Vec<String> = Vec::new();
    let mut recovered = 0;
    let mut i = 0;
    while i < settled.len() {
        if settled[i..].starts_with(&RECOVERY.map(String::from))
            && out
                .last()
                .is_some_and(|l| l == "Track-Degraded Locked -> Degraded")
        {
            out.pop();
            recovered += 1;
            i += RECOVERY.len();
        } else {
            out.push(settled[i].clone());
            i += 1;
        }
    }
    (out, recovered)
}

#[test]
fn a_recovered_loss_is_set_aside_but_one_that_stays_is_not() {
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    let recovered = s(&[
        "Locked-On Acquiring -> Locked",
        "Track-Degraded Locked -> Degraded",
        "Track-Lost Degraded -> Lost",
        "Reacquired Lost -> Degraded",
        "Locked-On Degraded -> Locked",
    ]);
    assert_eq!(
        without_recovered_losses(recovered),
        (s(&["Locked-On Acquiring -> Locked"]), 1)
    );
    let stays = s(&[
        "Locked-On Acquiring -> Locked",
        "Track-Degraded Locked -> Degraded",
        "Track-Lost Degraded -> Lost",
    ]);
    assert_eq!(without_recovered_losses(stays.clone()), (stays, 0));
}

fn changes(outcome: &Value) -> Vec<StateChange> {
    outcome["state_changes"]
        .as_array()
        .expect("state changes")
        .iter()
        .map(|c| StateChange {
            t: c["t"].as_f64().unwrap_or(0.0),
            process: c["process"].as_str().unwrap_or("").into(),
            event: c["event"].as_str().unwrap_or("").into(),
            from: c["from"].as_str().unwrap_or("").into(),
            to: c["to"].as_str().unwrap_or("").into(),
        })
        .collect()
}

#[test]
fn four_hosts_insert_the_peg_through_the_same_states_as_one_process() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    let one = whole_rig::run(
        &WholeRig {
            seed: SEED,
            ..WholeRig::default()
        },
        |_| {},
    )
    .expect("the one-process rig runs");
    assert!(one.inserted(), "one process: the peg was not inserted");

    let cluster = cluster();
    let mut hosts = start(&cluster);
    let mut outcomes = Vec::new();
    for host in &mut hosts {
        outcomes.push(expect(host, "outcome", TASK).1);
    }
    for host in &mut hosts {
        assert_eq!(host.wait_exit(SOON), Some(0), "host `{}` exit", host.name);
    }
    let world = &outcomes[3];
    assert_eq!(world["inserted"], true, "world: {world}");
    for (outcome, process) in [
        (&outcomes[0], "teleop"),
        (&outcomes[1], "tracker"),
        (&outcomes[2], "view"),
    ] {
        assert_eq!(
            outcome["lost"],
            Value::Array(vec![]),
            "{process}: {outcome}"
        );
        let (hosted, recovered) =
            without_recovered_losses(settled_sequence(&changes(outcome), process));
        if recovered > 0 {
            eprintln!("{process}: {recovered} brief loss(es) recovered from on the wall clock");
        }
        assert_eq!(
            hosted,
            settled_sequence(&one.state_changes, process),
            "{process}"
        );
    }
}

#[test]
fn a_lost_vision_host_shows_on_the_view_and_holds_the_slave() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    let cluster = cluster();
    let mut hosts = start(&cluster);
    teleoperating(&mut hosts[0]);
    let killed = hosts[1].kill();
    let (shown, display) = expect(&mut hosts[2], "display", SOON);
    assert_eq!(display["tracker_lost"], true, "{display}");
    let (held, _) = hosts[0]
        .expect("Safe-Hold", SOON, |l| l.contains(r#""to":"Safe-Hold""#))
        .unwrap_or_else(|e| panic!("{e}"));
    eprintln!(
        "vision killed: view shows it after {:?}, teleop holds after {:?}",
        shown - killed,
        held - killed
    );
    // The world ends the run; no host hangs.
    for i in [0, 2, 3] {
        let (_, outcome) = expect(&mut hosts[i], "outcome", SOON);
        assert_eq!(outcome["lost"][0][0], "vision", "{outcome}");
        if i == 0 {
            let faults = outcome["faults"].to_string();
            assert!(faults.contains("Tracker-Host-Lost"), "{faults}");
        }
        let code = hosts[i].wait_exit(SOON);
        assert!(code.is_some(), "host `{}` did not end", hosts[i].name);
    }
}

#[test]
fn a_killed_teleop_host_is_reported_by_every_other_host_within_100_ms() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    let cluster = cluster();
    let mut hosts = start(&cluster);
    teleoperating(&mut hosts[0]);
    let killed = hosts[0].kill();
    for host in &mut hosts[1..] {
        let (seen, lost) = expect(host, "lost", SOON);
        assert_eq!(lost["role"], "teleop", "{lost}");
        let after = seen - killed;
        eprintln!("host `{}` reported teleop lost after {after:?}", host.name);
        assert!(
            after < Duration::from_millis(100),
            "{}: {after:?}",
            host.name
        );
    }
    for host in &mut hosts[1..] {
        expect(host, "outcome", SOON);
        assert!(
            host.wait_exit(SOON).is_some(),
            "host `{}` did not end",
            host.name
        );
    }
}

/// Starts `role` as host `i`, expecting an error line within 2 s.
fn refused(cluster: &Cluster, i: usize, role: Role, extra: &[&str]) -> String {
    let started = Instant::now();
    let mut host = HostProcess::spawn(role.name(), command(cluster, i, role, extra)).unwrap();
    let (_, line) = host
        .expect("an error", SOON, |l| l.contains(r#""kind":"error""#))
        .unwrap_or_else(|e| panic!("{e}"));
    let elapsed = started.elapsed();
    assert!(elapsed < Duration::from_secs(2), "{elapsed:?}: {line}");
    assert!(host.wait_exit(SOON).is_some_and(|c| c != 0));
    json(&line)["message"].as_str().unwrap_or("").to_string()
}

#[test]
fn bad_deployments_are_refused_with_a_clear_message_within_two_seconds() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    let cluster = cluster();
    // Nobody listens at host 0's endpoint yet.
    let message = refused(&cluster, 1, Role::Vision, &[]);
    assert!(message.contains("vision host"), "{message}");
    assert!(message.contains(cluster.endpoint(0)), "{message}");

    let mut teleop = HostProcess::spawn("teleop", command(&cluster, 0, Role::Teleop, &[])).unwrap();
    expect(&mut teleop, "ready", STARTUP);
    // A second teleop host.
    let message = refused(&cluster, 1, Role::Teleop, &[]);
    assert!(message.contains("teleop"), "{message}");
    assert!(message.contains("already"), "{message}");
    // Dialogs that differ.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let checkout = Checkout::with_change(&root, "machines/fsm/view.fsm").unwrap();
    let dir = checkout.path().to_string_lossy().to_string();
    let message = refused(&cluster, 1, Role::View, &["--announce", &dir]);
    assert!(
        message.contains("`machines/fsm/view.fsm` differs"),
        "{message}"
    );
}
