//! A test harness for several hosts on one machine: one network namespace per
//! host, or 127.0.0.1 ports where namespaces cannot be made.
//!
//! [`Cluster::new`] makes a hub namespace holding a bridge and, per host, a
//! namespace whose `eth0` is one end of a veth pair (the other end is a port
//! of the hub's bridge), addressed `10.77.0.(i+1)/24`. Addresses exist only
//! inside the namespaces; the machine's own network is not touched. Each host
//! is an OS process started with `ip netns exec`. Without root or without
//! `ip netns` the cluster falls back to loopback ports, unless `CI=true`:
//! then the namespaces must be made, and not making them is an error.
//!
//! Dropping the [`Cluster`] deletes its namespaces (their veths go with
//! them), also when a test fails; namespaces left by a harness that was
//! killed are swept by the next one. Dropping a [`HostProcess`] kills it.

use std::collections::BTreeSet;
use std::io::{BufRead, BufReader, Write};
use std::net::TcpListener;
use std::path::Path;
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use crossbeam_channel::{Receiver, RecvTimeoutError};

/// The first chunk of the harness's namespace names (`hz<pid>n<seq>-...`).
const NS_TAG: &str = "hz";

/// How the hosts of a cluster are separated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NetKind {
    /// One network namespace per host, joined by veth pairs and a bridge.
    Netns,
    /// All in this namespace, one 127.0.0.1 port per host.
    Loopback,
}

/// The cluster could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum HarnessError {
    #[error("cannot make network namespaces ({why}); under CI=true they are required")]
    NetnsRequired { why: String },
    #[error("`{command}` failed: {stderr}")]
    Command { command: String, stderr: String },
    #[error("cannot run `{command}`: {source}")]
    Spawn {
        command: String,
        source: std::io::Error,
    },
    #[error("{0}")]
    Io(#[from] std::io::Error),
}

/// N hosts' places on the network.
#[derive(Debug)]
pub struct Cluster {
    kind: NetKind,
    /// The hub namespace (netns only).
    hub: Option<String>,
    /// Per host: its namespace (netns only).
    namespaces: Vec<String>,
    /// Per host: the endpoint it listens on.
    endpoints: Vec<String>,
    prefix: String,
}

static NEXT: AtomicUsize = AtomicUsize::new(0);

impl Cluster {
    /// `n` hosts in network namespaces when this process may make them,
    /// otherwise on loopback ports (an error instead under `CI=true`).
    /// `HOSTS_NET=loopback` asks for the loopback form (ignored under `CI=true`).
    pub fn new(n: usize) -> Result<Cluster, HarnessError> {
        let ci = std::env::var("CI").as_deref() == Ok("true");
        if !ci && std::env::var("HOSTS_NET").as_deref() == Ok("loopback") {
            return Cluster::loopback(n);
        }
        match Cluster::netns(n) {
            Ok(cluster) => Ok(cluster),
            Err(err) if ci => Err(HarnessError::NetnsRequired {
                why: err.to_string(),
            }),
            Err(_) => Cluster::loopback(n),
        }
    }

    /// `n` hosts, each in its own network namespace.
    pub fn netns(n: usize) -> Result<Cluster, HarnessError> {
        assert!(n < 250, "at most 249 hosts on one /24");
        sweep_stale();
        let tag = unique_tag();
        let hub = format!("{tag}-hub");
        // From here on Drop cleans up whatever was made, even half a cluster.
        let mut cluster = Cluster {
            kind: NetKind::Netns,
            hub: None,
            namespaces: Vec::new(),
            endpoints: Vec::new(),
            prefix: tag.clone(),
        };
        ip(&["netns", "add", &hub])?;
        cluster.hub = Some(hub.clone());
        ip(&["-n", &hub, "link", "add", "br0", "type", "bridge"])?;
        ip(&["-n", &hub, "link", "set", "br0", "up"])?;
        for i in 0..n {
            let ns = format!("{tag}-h{i}");
            ip(&["netns", "add", &ns])?;
            cluster.namespaces.push(ns.clone());
            let port = format!("v{i}");
            let address = format!("10.77.0.{}", i + 1);
            ip(&[
                "-n", &hub, "link", "add", &port, "type", "veth", "peer", "name", "eth0", "netns",
                &ns,
            ])?;
            ip(&["-n", &hub, "link", "set", &port, "master", "br0", "up"])?;
            ip(&[
                "-n",
                &ns,
                "addr",
                "add",
                &format!("{address}/24"),
                "dev",
                "eth0",
            ])?;
            ip(&["-n", &ns, "link", "set", "eth0", "up"])?;
            ip(&["-n", &ns, "link", "set", "lo", "up"])?;
            cluster
                .endpoints
                .push(format!("tcp/{address}:{}", crate::config::DEFAULT_PORT));
        }
        Ok(cluster)
    }

    /// `n` hosts in this namespace, each on a free 127.0.0.1 port.
    pub fn loopback(n: usize) -> Result<Cluster, HarnessError> {
        // Ports this process has handed out: clusters of parallel tests must
        // not get a port another released a moment ago.
        static TAKEN: Mutex<BTreeSet<u16>> = Mutex::new(BTreeSet::new());
        let mut taken = TAKEN.lock().unwrap_or_else(|p| p.into_inner());
        let mut endpoints = Vec::new();
        let mut held = Vec::new();
        while endpoints.len() < n {
            let listener = TcpListener::bind("127.0.0.1:0")?;
            let address = listener.local_addr()?;
            if taken.insert(address.port()) {
                endpoints.push(format!("tcp/{address}"));
            }
            held.push(listener);
        }
        Ok(Cluster {
            kind: NetKind::Loopback,
            hub: None,
            namespaces: Vec::new(),
            endpoints,
            prefix: unique_tag(),
        })
    }

    /// A key prefix of this cluster's own, so that clusters sharing one
    /// network (loopback) never hear each other.
    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    pub fn kind(&self) -> NetKind {
        self.kind
    }

    pub fn len(&self) -> usize {
        self.endpoints.len()
    }

    pub fn is_empty(&self) -> bool {
        self.endpoints.is_empty()
    }

    /// Where host `i` listens (`tcp/10.77.0.1:7447`, `tcp/127.0.0.1:40123`).
    pub fn endpoint(&self, i: usize) -> &str {
        &self.endpoints[i]
    }

    /// The namespace of host `i` (netns only).
    pub fn namespace(&self, i: usize) -> Option<&str> {
        self.namespaces.get(i).map(String::as_str)
    }

    /// A command that runs `program` as host `i` (inside its namespace).
    pub fn command(&self, i: usize, program: &Path) -> Command {
        match self.namespace(i) {
            Some(ns) => {
                let mut command = Command::new("ip");
                command.args(["netns", "exec", ns]).arg(program);
                command
            }
            None => Command::new(program),
        }
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        for ns in self.namespaces.iter().chain(&self.hub) {
            let _ = ip(&["netns", "delete", ns]);
        }
    }
}

/// `hz<pid>n<seq>`: unique on this machine while this process lives.
fn unique_tag() -> String {
    format!(
        "{NS_TAG}{}n{}",
        std::process::id(),
        NEXT.fetch_add(1, Ordering::SeqCst)
    )
}

/// Run `ip ARGS`, its stderr in the error.
fn ip(args: &[&str]) -> Result<(), HarnessError> {
    let command = format!("ip {}", args.join(" "));
    let out = Command::new("ip")
        .args(args)
        .stdin(Stdio::null())
        .output()
        .map_err(|source| HarnessError::Spawn {
            command: command.clone(),
            source,
        })?;
    if out.status.success() {
        Ok(())
    } else {
        Err(HarnessError::Command {
            command,
            stderr: String::from_utf8_lossy(&out.stderr).trim().to_string(),
        })
    }
}

/// Delete namespaces of harnesses whose process no longer exists.
fn sweep_stale() {
    let Ok(out) = Command::new("ip").args(["netns", "list"]).output() else {
        return;
    };
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let name = line.split_whitespace().next().unwrap_or("");
        let Some(pid) = name
            .strip_prefix(NS_TAG)
            .and_then(|rest| rest.split('n').next())
            .and_then(|pid| pid.parse::<u32>().ok())
        else {
            continue;
        };
        if !Path::new(&format!("/proc/{pid}")).exists() {
            let _ = ip(&["netns", "delete", name]);
        }
    }
}

/// A copy of the files a host announces ([`crate::RIG_FILES`]) under
/// `root`, with one of them edited: what a host built from other dialogs
/// would announce. Dropping it deletes the copy.
#[derive(Debug)]
pub struct Checkout(std::path::PathBuf);

impl Checkout {
    /// Copy the files from the workspace `root` and append a comment line
    /// to `changed`.
    pub fn with_change(root: &Path, changed: &str) -> std::io::Result<Checkout> {
        let dir = std::env::temp_dir().join(format!(
            "hosts-checkout-{}-{}",
            std::process::id(),
            NEXT.fetch_add(1, Ordering::SeqCst)
        ));
        let checkout = Checkout(dir);
        for file in crate::RIG_FILES {
            let to = checkout.0.join(file);
            if let Some(parent) = to.parent() {
                std::fs::create_dir_all(parent)?;
            }
            std::fs::copy(root.join(file), &to)?;
        }
        let path = checkout.0.join(changed);
        let mut text = std::fs::read_to_string(&path)?;
        text.push_str("\n! edited on this host only\n");
        std::fs::write(&path, text)?;
        Ok(checkout)
    }

    /// Where the copy is.
    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for Checkout {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A host started by a test: its stdout read line by line, its stdin open.
/// Dropping it kills the process.
pub struct HostProcess {
    pub name: String,
    child: Child,
    stdin: Option<ChildStdin>,
    lines: Receiver<(Instant, String)>,
}

impl HostProcess {
    /// Start `command` with piped stdin and stdout (stderr inherited).
    pub fn spawn(name: impl Into<String>, mut command: Command) -> Result<Self, HarnessError> {
        let name = name.into();
        let mut child = command
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .map_err(|source| HarnessError::Spawn {
                command: format!("{command:?}"),
                source,
            })?;
        let stdout = child.stdout.take().expect("stdout is piped");
        let (tx, lines) = crossbeam_channel::unbounded();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let Ok(line) = line else { break };
                if tx.send((Instant::now(), line)).is_err() {
                    break;
                }
            }
        });
        Ok(HostProcess {
            name,
            stdin: child.stdin.take(),
            child,
            lines,
        })
    }

    /// Write one command line to its stdin.
    pub fn say(&mut self, line: &str) -> std::io::Result<()> {
        let stdin = self
            .stdin
            .as_mut()
            .ok_or_else(|| std::io::Error::other("stdin closed"))?;
        writeln!(stdin, "{line}")?;
        stdin.flush()
    }

    /// The next output line that satisfies `wanted`, with when it was read;
    /// other lines are skipped. An error names what was awaited and the
    /// lines seen, when `timeout` passes or the process ends first.
    pub fn expect(
        &mut self,
        what: &str,
        timeout: Duration,
        wanted: impl Fn(&str) -> bool,
    ) -> Result<(Instant, String), String> {
        let deadline = Instant::now() + timeout;
        let mut seen = Vec::new();
        loop {
            match self.lines.recv_deadline(deadline) {
                Ok((at, line)) if wanted(&line) => return Ok((at, line)),
                Ok((_, line)) => seen.push(line),
                Err(RecvTimeoutError::Timeout) => {
                    return Err(format!(
                        "host `{}`: no {what} within {timeout:?}; it printed {seen:?}",
                        self.name
                    ));
                }
                Err(RecvTimeoutError::Disconnected) => {
                    let status = self.child.wait().ok();
                    return Err(format!(
                        "host `{}` ended ({status:?}) before {what}; it printed {seen:?}",
                        self.name
                    ));
                }
            }
        }
    }

    /// Kill it now (SIGKILL), returning when it was killed.
    pub fn kill(&mut self) -> Instant {
        let _ = self.child.kill();
        let at = Instant::now();
        let _ = self.child.wait();
        at
    }

    /// Wait up to `timeout` for it to exit by itself; its exit code.
    pub fn wait_exit(&mut self, timeout: Duration) -> Option<i32> {
        let deadline = Instant::now() + timeout;
        while Instant::now() < deadline {
            if let Ok(Some(status)) = self.child.try_wait() {
                return status.code();
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        None
    }
}

impl Drop for HostProcess {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loopback_ports_differ() {
        let cluster = Cluster::loopback(3).unwrap();
        assert_eq!(cluster.kind(), NetKind::Loopback);
        let mut endpoints: Vec<&str> = (0..3).map(|i| cluster.endpoint(i)).collect();
        endpoints.dedup();
        assert_eq!(endpoints.len(), 3);
        assert!(endpoints[0].starts_with("tcp/127.0.0.1:"));
    }

    #[test]
    fn namespaces_are_made_and_removed() {
        let cluster = match Cluster::new(2) {
            Ok(cluster) => cluster,
            Err(err) => panic!("{err}"),
        };
        if cluster.kind() == NetKind::Loopback {
            eprintln!("no network namespaces here: loopback fallback checked only");
            return;
        }
        let ns = cluster.namespace(1).unwrap().to_string();
        assert_eq!(cluster.endpoint(1), "tcp/10.77.0.2:7447");
        let out = cluster
            .command(1, Path::new("ip"))
            .args(["-br", "addr", "show", "eth0"])
            .output()
            .unwrap();
        assert!(
            String::from_utf8_lossy(&out.stdout).contains("10.77.0.2/24"),
            "{out:?}"
        );
        drop(cluster);
        let list = Command::new("ip").args(["netns", "list"]).output().unwrap();
        assert!(!String::from_utf8_lossy(&list.stdout).contains(&ns));
    }
}
