//! Hosts as OS processes, one network namespace each (127.0.0.1 ports where
//! namespaces cannot be made; under `CI=true` the namespaces must work).
//! Every wait has a deadline: a test fails, it never hangs.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use hosts::harness::{Checkout, Cluster, HostProcess, NetKind};

const HOST: &str = env!("CARGO_BIN_EXE_host");
const STARTUP: Duration = Duration::from_secs(10);
const SOON: Duration = Duration::from_secs(3);

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn cluster(n: usize) -> Cluster {
    let cluster = Cluster::new(n).unwrap_or_else(|e| panic!("{e}"));
    if cluster.kind() == NetKind::Loopback {
        eprintln!("network namespaces unavailable: hosts on 127.0.0.1 ports");
    }
    cluster
}

/// Start host `i` of `cluster` in `role`, connecting to the hosts `to`.
fn spawn(cluster: &Cluster, i: usize, role: &str, to: &[usize], root: &Path) -> HostProcess {
    let mut command = cluster.command(i, Path::new(HOST));
    command
        .args(["--role", role, "--listen", cluster.endpoint(i)])
        .args(["--prefix", cluster.prefix()])
        .arg("--root")
        .arg(root);
    for &j in to {
        command.args(["--connect", cluster.endpoint(j)]);
    }
    HostProcess::spawn(role, command).unwrap()
}

fn ready(cluster: &Cluster, i: usize, role: &str, to: &[usize]) -> HostProcess {
    let mut host = spawn(cluster, i, role, to, &workspace());
    host.expect("ready", STARTUP, |l| l.contains(r#""kind":"ready""#))
        .unwrap_or_else(|e| panic!("{e}"));
    host
}

fn sees(host: &mut HostProcess, kind: &str, role: &str) -> Instant {
    let wanted = format!(r#""kind":"{kind}","role":"{role}""#);
    host.expect(&wanted, SOON, |l| l.contains(&wanted))
        .unwrap_or_else(|e| panic!("{e}"))
        .0
}

fn json(line: &str) -> serde_json::Value {
    serde_json::from_str(line).unwrap_or_else(|e| panic!("{line}: {e}"))
}

/// Say `command` and return the first answer of `kind` (or an error line).
fn ask(host: &mut HostProcess, command: &str, kinds: &[&str]) -> serde_json::Value {
    host.say(command).unwrap();
    let (_, line) = host
        .expect(command, SOON, |l| {
            kinds
                .iter()
                .chain(&["error"])
                .any(|k| l.contains(&format!(r#""kind":"{k}""#)))
        })
        .unwrap_or_else(|e| panic!("{e}"));
    json(&line)
}

#[test]
fn a_board_written_on_one_host_is_read_on_another() {
    let cluster = cluster(2);
    let mut vision = ready(&cluster, 0, "vision", &[]);
    let mut view = ready(&cluster, 1, "view", &[0]);
    sees(&mut vision, "joined", "view");

    // Published before the import: the importer starts from the latest value.
    let published = ask(&mut vision, "publish tracker/pose 1.5", &["published"]);
    assert_eq!(published["version"], 1, "{published}");
    view.say("import tracker/pose").unwrap();
    let first = view
        .expect("the latest value", SOON, |l| l.contains(r#""value":1.5"#))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(json(&first.1)["version"], 1);

    ask(&mut vision, "publish tracker/pose 2.5", &["published"]);
    let second = view
        .expect("the next value", SOON, |l| l.contains(r#""value":2.5"#))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(json(&second.1)["version"], 2);
}

#[test]
fn mail_and_request_reply_cross_hosts() {
    let cluster = cluster(2);
    let mut teleop = ready(&cluster, 0, "teleop", &[]);
    let mut view = ready(&cluster, 1, "view", &[0]);
    sees(&mut view, "joined", "teleop");

    // Post: fire and forget; the far process dispatches all three.
    let before = ask(&mut teleop, "events", &["events"])["count"]
        .as_u64()
        .unwrap();
    for _ in 0..3 {
        let posted = ask(&mut view, "post teleop demo Quiet 0", &["posted"]);
        assert_eq!(posted["kind"], "posted", "{posted}");
    }
    let deadline = Instant::now() + SOON;
    loop {
        let count = ask(&mut teleop, "events", &["events"])["count"]
            .as_u64()
            .unwrap();
        if count == before + 3 {
            break;
        }
        assert!(
            Instant::now() < deadline,
            "{count} events, wanted {}",
            before + 3
        );
        std::thread::sleep(Duration::from_millis(20));
    }

    // Request/reply: Reply-Ok for an even payload, Reply-Error for an odd one.
    let ok = ask(&mut view, "send teleop demo Check 2 500", &["reply"]);
    assert_eq!(ok["ok"], true, "{ok}");
    let refused = ask(&mut view, "send teleop demo Check 3 500", &["reply"]);
    assert_eq!(refused["ok"], false, "{refused}");

    // Errors name what and where, within the timeout.
    let slow = ask(&mut view, "send teleop demo Work 400000 100", &["reply"]);
    assert_eq!(
        slow["message"], "process `demo` on host `teleop` did not reply within 100ms",
        "{slow}"
    );
    assert!(slow["ms"].as_f64().unwrap() < 400.0, "{slow}");
    let unhandled = ask(&mut view, "send teleop demo Bogus 0 500", &["reply"]);
    assert!(
        unhandled["message"]
            .as_str()
            .unwrap()
            .contains("cannot handle event `Bogus`"),
        "{unhandled}"
    );
    let nobody = ask(&mut view, "send teleop nobody Get 0 500", &["reply"]);
    assert_eq!(
        nobody["message"], "host `teleop` has no process `nobody`",
        "{nobody}"
    );
    let absent = ask(&mut view, "send world demo Get 0 500", &["reply"]);
    assert_eq!(
        absent["message"], "no host holds role `world` now",
        "{absent}"
    );
    assert!(absent["ms"].as_f64().unwrap() < 50.0, "{absent}");
    let unknown = ask(&mut view, "send pilot demo Get 0 500", &["reply"]);
    assert!(
        unknown["message"]
            .as_str()
            .unwrap()
            .starts_with("unknown role `pilot`"),
        "{unknown}"
    );
}

#[test]
fn a_host_with_another_dialog_is_refused_naming_the_file() {
    let cluster = cluster(2);
    let _teleop = ready(&cluster, 0, "teleop", &[]);
    let root = Checkout::with_change(&workspace(), "machines/fsm/view.fsm").unwrap();
    let started = Instant::now();
    let mut view = spawn(&cluster, 1, "view", &[0], root.path());
    let (_, line) = view
        .expect("the refusal", STARTUP, |l| l.contains(r#""kind":"error""#))
        .unwrap_or_else(|e| panic!("{e}"));
    let message = json(&line)["message"].as_str().unwrap().to_string();
    assert!(
        message.starts_with("refused by host `teleop`: `machines/fsm/view.fsm` differs"),
        "{message}"
    );
    assert!(
        started.elapsed() < Duration::from_secs(2),
        "{:?}",
        started.elapsed()
    );
    assert_eq!(view.wait_exit(SOON), Some(2));
}

#[test]
fn two_hosts_claiming_one_role_are_refused() {
    let cluster = cluster(2);
    let _first = ready(&cluster, 0, "vision", &[]);
    let started = Instant::now();
    let mut second = spawn(&cluster, 1, "vision", &[0], &workspace());
    let (_, line) = second
        .expect("the refusal", STARTUP, |l| l.contains(r#""kind":"error""#))
        .unwrap_or_else(|e| panic!("{e}"));
    let message = json(&line)["message"].as_str().unwrap().to_string();
    assert!(
        message.starts_with("role `vision` is already claimed by another host"),
        "{message}"
    );
    assert!(
        started.elapsed() < Duration::from_secs(2),
        "{:?}",
        started.elapsed()
    );
    assert_eq!(second.wait_exit(SOON), Some(2));
}

#[test]
fn an_unreachable_endpoint_and_an_unknown_role_fail_within_two_seconds() {
    let cluster = cluster(2);
    // Nothing listens at host 1's endpoint.
    let started = Instant::now();
    let mut lonely = spawn(&cluster, 0, "teleop", &[1], &workspace());
    let (_, line) = lonely
        .expect("the error", STARTUP, |l| l.contains(r#""kind":"error""#))
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(
        started.elapsed() < Duration::from_secs(2),
        "{:?}",
        started.elapsed()
    );
    let message = json(&line)["message"].as_str().unwrap().to_string();
    assert!(
        message.starts_with(&format!("cannot reach connect {}", cluster.endpoint(1))),
        "{message}"
    );
    assert_eq!(lonely.wait_exit(SOON), Some(2));

    let started = Instant::now();
    let mut pilot = spawn(&cluster, 1, "pilot", &[], &workspace());
    let (_, line) = pilot
        .expect("the error", STARTUP, |l| l.contains(r#""kind":"error""#))
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(
        started.elapsed() < Duration::from_secs(2),
        "{:?}",
        started.elapsed()
    );
    assert_eq!(
        json(&line)["message"],
        "unknown role `pilot` (the roles are: teleop, vision, view, world)"
    );
}

#[test]
fn a_killed_host_is_reported_by_the_others_within_100_ms() {
    let cluster = cluster(3);
    let mut teleop = ready(&cluster, 0, "teleop", &[]);
    let mut vision = ready(&cluster, 1, "vision", &[0]);
    let mut view = ready(&cluster, 2, "view", &[0, 1]);
    for (host, role) in [(&mut vision, "view"), (&mut view, "vision")] {
        sees(host, "joined", role);
    }
    sees(&mut teleop, "joined", "view");

    let killed = teleop.kill();
    for host in [&mut vision, &mut view] {
        let seen = sees(host, "left", "teleop");
        let after = seen.saturating_duration_since(killed);
        eprintln!("{} saw teleop leave after {after:?}", host.name);
        assert!(
            after < Duration::from_millis(100),
            "{}: {after:?}",
            host.name
        );
    }
    // The survivors still talk.
    let ok = ask(&mut view, "send vision demo Get 0 500", &["reply"]);
    assert_eq!(ok["ok"], true, "{ok}");
}
