//! One host of several: `rig --role ROLE --connect ENDPOINT...`.
//!
//! Each host runs its role's share of [`crate::wiring`] (built by the same
//! [`wiring::build_with`] as the one-process rig, its crossing links joined
//! over the `hosts` crate) on `Threads`, the wall clock:
//!
//! 1. it joins the others (its manifest: the dialogs and CAN frame map
//!    compiled in; a host whose files differ is refused, naming the file);
//! 2. it waits until every role is present, so that the processes of all
//!    hosts start together;
//! 3. it runs until the world host says the run is over (the operator is
//!    done, or the time limit): the world host decides, as its truth and
//!    operator live there, and publishes it on the `world/end` board;
//! 4. it ends its processes and prints its outcome.
//!
//! Losing a host: every other host reports it at once (a JSON line `lost`).
//! When the tracker's host goes, the view marks its poses as lost and
//! teleop holds the slave (`Tracker-Host-Lost` in both dialogs). When any
//! host goes, the world host ends the run after [`LOSS_GRACE`]; when the
//! world host goes, the others end at once. Nothing waits without a
//! deadline.
//!
//! What a host prints on stdout is one JSON object per line (`ready`,
//! `joined`, `started`, `state`, `display`, `lost`, `outcome`), for tests
//! and scripts; the summary for people goes to stderr.

use super::outcome::{self, StateChange};
use super::whole_rig::WholeRig;
use crate::teleop::supervisor::Event as TeleopEvent;
use crate::view::{Event as ViewEvent, ViewInput};
use crate::wiring::{self, Crossings, Role};
use hosts::{Host, HostConfig, Manifest, PeerEvent};
use runtime::board::board;
use runtime::{ExecutorKind, StopMode};
use serde_json::{Value, json};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The board on which the world host ends the run.
const END: &str = "world/end";

/// How long the world host keeps the run going after losing a host, so
/// that the others' reactions show.
pub const LOSS_GRACE: Duration = Duration::from_secs(1);

/// How often a host looks at its peers, states and the end board.
const POLL: Duration = Duration::from_millis(2);

/// How long the world host waits for the others to leave after the end.
const PARTING: Duration = Duration::from_secs(2);

/// How long a host stays joined after it has ended its processes, so that
/// the end reaches every host before any sees another leave: a host that
/// leaves after the end is parting, not lost.
const LINGER: Duration = Duration::from_millis(200);

/// One host's run.
#[derive(Debug, Clone)]
pub struct HostedRun {
    pub role: Role,
    /// The rig (seed, limits, operator); its executor is `Threads`.
    pub rig: WholeRig,
    /// Endpoints to listen on and to connect to (`tcp/10.0.0.2:7447`).
    pub listen: Vec<String>,
    pub connect: Vec<String>,
    /// The deployment's key prefix (several rigs on one network).
    pub prefix: String,
    /// Announce the dialogs under this workspace folder instead of those
    /// compiled in (to check a checkout against a running rig).
    pub announce: Option<PathBuf>,
    /// How long to wait for the other roles to join.
    pub join_timeout: Duration,
}

impl HostedRun {
    pub fn new(role: Role, rig: WholeRig) -> Self {
        HostedRun {
            role,
            rig,
            listen: Vec::new(),
            connect: Vec::new(),
            prefix: "rig".into(),
            announce: None,
            join_timeout: Duration::from_secs(30),
        }
    }
}

/// What one host saw of the run.
#[derive(Debug, Clone, serde::Serialize)]
pub struct HostedOutcome {
    pub role: &'static str,
    /// The state changes of the supervisors that ran here, in order.
    pub state_changes: Vec<StateChange>,
    pub final_states: Vec<(String, String)>,
    /// Hosts lost during the run, with the wall time since the start (s).
    pub lost: Vec<(String, f64)>,
    /// On the world host: whether the peg went in, and when (s).
    pub inserted: Option<bool>,
    pub task_time_s: Option<f64>,
    /// The faults teleop recorded (on the teleop host).
    pub faults: Vec<String>,
    pub wall_s: f64,
}

/// The manifest of the dialogs and frame map compiled into this binary.
pub fn compiled_manifest() -> Manifest {
    let mut m = Manifest::new();
    for (_, path, text) in crate::dialogs::DIALOGS {
        m.add(*path, text);
    }
    m.add(crate::dialogs::CAN_MAP.0, crate::dialogs::CAN_MAP.1);
    m
}

/// Join the other hosts, run this host's share, and say what happens on
/// `say` (one JSON object per call).
pub fn run(h: &HostedRun, say: &mut dyn FnMut(Value)) -> Result<HostedOutcome, String> {
    let role = h.role;
    let name = role.name();
    let manifest = match &h.announce {
        Some(root) => Manifest::rig(root).map_err(|e| e.to_string())?,
        None => compiled_manifest(),
    };
    let mut config = HostConfig::new(name, manifest).prefix(h.prefix.clone());
    for e in &h.listen {
        config = config.listen(e.clone());
    }
    for e in &h.connect {
        config = config.connect(e.clone());
    }
    let host = Arc::new(Host::join(config).map_err(|e| format!("{name} host: {e}"))?);
    say(json!({"kind": "ready", "role": name}));

    // Everyone present before any process starts: the run starts together.
    let started = Instant::now();
    for other in Role::ALL.into_iter().filter(|r| *r != role) {
        let left = h.join_timeout.saturating_sub(started.elapsed());
        host.wait_for(other.name(), left)
            .map_err(|e| format!("{name} host: {e}"))?;
    }
    let rig = &h.rig;
    let mut built = wiring::build_with(
        rig,
        ExecutorKind::Threads,
        Crossings::on_host(role, host.clone()),
    )?;
    let (end_out, end_in) = board(false);
    let (mut end_out, end_in, _end_import) = if role == Role::World {
        let out = host
            .mirror_board(END, end_out)
            .map_err(|e| format!("{END}: {e}"))?;
        (Some(out), end_in, None)
    } else {
        let import = host
            .import_board(END, false)
            .map_err(|e| format!("{END}: {e}"))?;
        (None, import.reader(), Some(import))
    };
    let t0 = Instant::now();
    say(json!({"kind": "started", "role": name}));

    let mut lost: Vec<(String, f64)> = Vec::new();
    let mut end_at: Option<Instant> = None;
    let mut last_states = built.states.now();
    let mut shown_lost = false;
    let mut task_time = None;
    let ended = |end_at: Option<Instant>| {
        (role != Role::World && end_in.get()) || end_at.is_some_and(|e| Instant::now() >= e)
    };
    loop {
        if ended(end_at) {
            break;
        }
        let mut parting = false;
        for event in host.events().try_iter() {
            match event {
                // After the end, hosts leave: they part, they are not lost.
                PeerEvent::Left { .. } if ended(end_at) => parting = true,
                PeerEvent::Left { role: gone, at } => {
                    let after_ms = at.elapsed().as_secs_f64() * 1e3;
                    say(json!({"kind": "lost", "role": gone, "seen_ms_ago": after_ms}));
                    lost.push((gone.clone(), t0.elapsed().as_secs_f64()));
                    react(&built, &gone);
                    if gone == Role::World.name() {
                        end_at = Some(Instant::now());
                    } else if role == Role::World && end_at.is_none() {
                        end_at = Some(Instant::now() + LOSS_GRACE);
                    }
                }
                PeerEvent::Joined { role: r, .. } => say(json!({"kind": "joined", "role": r})),
                PeerEvent::Refused {
                    role: r, reason, ..
                } => say(json!({"kind": "refused", "role": r, "reason": reason})),
            }
        }
        if parting {
            break;
        }
        let states = built.states.now();
        for (now, before) in states.iter().zip(&last_states) {
            if now.1 != before.1 {
                say(json!({"kind": "state", "process": now.0, "from": before.1, "to": now.1}));
            }
        }
        last_states = states;
        if built.view.is_some() {
            let lost_now = built.display.get().tracker_lost;
            if lost_now != shown_lost {
                shown_lost = lost_now;
                say(json!({"kind": "display", "tracker_lost": lost_now}));
            }
        }
        if role == Role::World {
            let truth = built.truth.get();
            if task_time.is_none() && built.cell.inserted(&truth.peg, rig.inserted_depth) {
                task_time = Some(truth.t);
            }
            let status = built.status.get();
            let done = status.done_at.is_some_and(|d| status.t >= d + rig.linger_s);
            if (done || truth.t >= rig.limit_s) && end_at.is_none() {
                end_at = Some(Instant::now());
            }
        }
        std::thread::sleep(POLL);
    }
    if let Some(out) = end_out.as_mut() {
        out.publish(true);
    }

    if role == Role::World {
        // The devices answer until the controller has ended: it must not
        // see them fall silent first.
        let deadline = Instant::now() + PARTING;
        while !host.peers().is_empty() && Instant::now() < deadline {
            std::thread::sleep(POLL);
        }
    }
    built.ask_to_end();
    built.executor.settle();
    let _ = built.executor.shutdown(StopMode::Drain);
    let trace = built.tracer.records();
    let faults = if built.teleop.is_some() {
        crate::run::hooks::TeleopHandback::take(&built.handback)?
            .log
            .faults
    } else {
        Vec::new()
    };
    let inserted = (role == Role::World).then(|| {
        let truth = built.truth.get();
        task_time.is_some() && built.cell.inserted(&truth.peg, rig.inserted_depth)
    });
    if role != Role::World {
        std::thread::sleep(LINGER);
    }
    let outcome = HostedOutcome {
        role: name,
        state_changes: outcome::state_changes(&trace),
        final_states: outcome::final_states(&trace),
        lost,
        inserted,
        task_time_s: task_time,
        faults,
        wall_s: started.elapsed().as_secs_f64(),
    };
    let mut line = serde_json::to_value(&outcome).map_err(|e| e.to_string())?;
    line["kind"] = json!("outcome");
    say(line);
    Ok(outcome)
}

/// What this host's processes do when `gone`'s host is lost.
fn react(built: &wiring::Built, gone: &str) {
    if gone == Role::Vision.name() {
        if let Some(view) = &built.view {
            let _ = view.post(ViewEvent::TrackerHostLost, ViewInput::Nothing);
        }
        if let Some(teleop) = &built.teleop {
            let _ = teleop.post(TeleopEvent::TrackerHostLost, ());
        }
    }
}

/// The summary for people: one line per state change and what was lost.
pub fn summary(o: &HostedOutcome) -> String {
    let mut s = format!("{} host: {:.1} s\n", o.role, o.wall_s);
    if let Some(inserted) = o.inserted {
        s += &match (inserted, o.task_time_s) {
            (true, Some(t)) => format!("  peg inserted at {t:.2} s\n"),
            _ => "  peg NOT inserted\n".to_string(),
        };
    }
    for line in super::summary::state_change_lines(&o.state_changes) {
        s += &format!("  {line}\n");
    }
    for (role, t) in &o.lost {
        s += &format!("  lost the {role} host at {t:.2} s\n");
    }
    for f in &o.faults {
        s += &format!("  fault: {f}\n");
    }
    s
}
