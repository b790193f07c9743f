//! Geomview, the thesis's renderer (section 3.4.4), as a child process fed
//! GCL on its standard input (`geomview -nopanels -c -`).
//!
//! [`Geomview::spawn`] sends the scene ([`crate::gcl::scene_commands`]);
//! [`Geomview::publish`] queues an update ([`crate::gcl::update_commands`])
//! and returns at once: a writer thread feeds the pipe, and an update still
//! waiting when a newer one comes is replaced by it, so a slow geomview drops
//! old poses and never holds up the rig. [`Geomview::send`] queues a raw GCL
//! command in order (never dropped), e.g. a `snapshot`. Dropping the sink (or
//! [`Geomview::shutdown`]) closes the pipe, asks geomview to quit and kills it
//! if it has not gone within a second.

use crate::gcl;
use crate::scene::{Scene, ViewUpdate};
use std::collections::VecDeque;
use std::ffi::OsStr;
use std::io::{self, Write};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long geomview gets to quit by itself before it is killed.
const QUIT_GRACE: Duration = Duration::from_secs(1);

enum Item {
    /// The newest update; replaced by a later one while still queued.
    Update(String),
    /// A command to deliver as it is.
    Command(String),
}

#[derive(Default)]
struct Queue {
    items: VecDeque<Item>,
    closed: bool,
    /// The pipe failed (geomview gone): later items are discarded.
    broken: bool,
    /// The front item is being written (so it must not be replaced).
    in_flight: bool,
    dropped: u64,
}

struct Shared {
    queue: Mutex<Queue>,
    wake: Condvar,
}

fn lock(m: &Mutex<Queue>) -> MutexGuard<'_, Queue> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// A running geomview fed by the view controller.
pub struct Geomview {
    child: Option<Child>,
    shared: Arc<Shared>,
    writer: Option<JoinHandle<()>>,
}

impl Geomview {
    /// `geomview -nopanels -c -`: camera window only, GCL from standard input.
    pub fn command() -> Command {
        Geomview::command_for("geomview")
    }

    /// The same with another program (a full path, a wrapper script).
    pub fn command_for(program: impl AsRef<OsStr>) -> Command {
        let mut c = Command::new(program);
        c.args(["-nopanels", "-c", "-"]);
        c
    }

    /// Start `command` (its standard input is made a pipe, its standard output
    /// discarded) and send it the scene. An invalid scene is an
    /// `InvalidInput` error naming the object.
    pub fn spawn(mut command: Command, scene: &Scene) -> io::Result<Geomview> {
        scene
            .validate()
            .map_err(|e| io::Error::new(io::ErrorKind::InvalidInput, e))?;
        let mut child = command
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .spawn()?;
        let Some(stdin) = child.stdin.take() else {
            let _ = child.kill();
            let _ = child.wait();
            return Err(io::Error::other("geomview's standard input is not a pipe"));
        };
        let shared = Arc::new(Shared {
            queue: Mutex::new(Queue::default()),
            wake: Condvar::new(),
        });
        lock(&shared.queue)
            .items
            .push_back(Item::Command(gcl::scene_commands(scene)));
        let writer = {
            let shared = shared.clone();
            std::thread::Builder::new()
                .name("geomview-writer".into())
                .spawn(move || write_loop(stdin, &shared))
        };
        let writer = match writer {
            Ok(w) => w,
            Err(e) => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(e);
            }
        };
        Ok(Geomview {
            child: Some(child),
            shared,
            writer: Some(writer),
        })
    }

    /// Queue `update`; replaces an update not yet written. Never blocks.
    pub fn publish(&self, update: &ViewUpdate) {
        let text = gcl::update_commands(update);
        let mut q = lock(&self.shared.queue);
        if q.broken {
            return;
        }
        let waiting = q.items.len() > usize::from(q.in_flight);
        if let (true, Some(Item::Update(old))) = (waiting, q.items.back_mut()) {
            *old = text;
            q.dropped += 1;
        } else {
            q.items.push_back(Item::Update(text));
        }
        drop(q);
        self.shared.wake.notify_one();
    }

    /// Queue a GCL command (or several), delivered in order after what was
    /// queued before.
    pub fn send(&self, gcl: &str) {
        let mut q = lock(&self.shared.queue);
        if q.broken {
            return;
        }
        q.items.push_back(Item::Command(gcl.to_owned()));
        drop(q);
        self.shared.wake.notify_one();
    }

    /// Wait until everything queued has been written to the pipe (not that
    /// geomview has acted on it), at most `limit`. False if the time ran out
    /// or the pipe broke.
    pub fn flush(&self, limit: Duration) -> bool {
        let start = Instant::now();
        loop {
            {
                let q = lock(&self.shared.queue);
                if q.broken {
                    return false;
                }
                if q.items.is_empty() {
                    return true;
                }
            }
            if start.elapsed() > limit {
                return false;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// Updates replaced by a newer one before they were written.
    pub fn dropped(&self) -> u64 {
        lock(&self.shared.queue).dropped
    }

    /// Whether geomview is still running.
    pub fn is_running(&mut self) -> bool {
        matches!(self.child.as_mut().map(|c| c.try_wait()), Some(Ok(None)))
    }

    /// The process id, for a look by hand.
    pub fn id(&self) -> Option<u32> {
        self.child.as_ref().map(Child::id)
    }

    /// Ask geomview to quit, and end it.
    pub fn shutdown(mut self) {
        self.stop();
    }

    fn stop(&mut self) {
        self.send("(quit)\n");
        {
            lock(&self.shared.queue).closed = true;
        }
        self.shared.wake.notify_one();
        // Geomview gets QUIT_GRACE to take the rest of the pipe and exit;
        // killing it also frees a writer stuck on a full pipe.
        let start = Instant::now();
        let mut exited = false;
        while start.elapsed() < QUIT_GRACE {
            let writer_done = self.writer.as_ref().is_none_or(JoinHandle::is_finished);
            exited = matches!(
                self.child.as_mut().map(Child::try_wait),
                Some(Ok(Some(_))) | None
            );
            if writer_done && exited {
                break;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        if let Some(mut child) = self.child.take() {
            if !exited {
                let _ = child.kill();
            }
            let _ = child.wait();
        }
        if let Some(w) = self.writer.take() {
            let _ = w.join();
        }
    }
}

impl Drop for Geomview {
    fn drop(&mut self) {
        self.stop();
    }
}

/// Write queued items until the queue is closed and empty, or the pipe
/// breaks; the pipe closes when this returns.
fn write_loop(mut stdin: ChildStdin, shared: &Shared) {
    loop {
        let item = {
            let q = lock(&shared.queue);
            let mut q = shared
                .wake
                .wait_while(q, |q| q.items.is_empty() && !q.closed)
                .unwrap_or_else(PoisonError::into_inner);
            // Peek: `flush` waits until the item is written, not just taken.
            let text = match q.items.front() {
                Some(Item::Update(t) | Item::Command(t)) => t.clone(),
                None => return,
            };
            q.in_flight = true;
            text
        };
        let ok = stdin
            .write_all(item.as_bytes())
            .and_then(|()| stdin.flush())
            .is_ok();
        let mut q = lock(&shared.queue);
        if !ok {
            q.broken = true;
            q.items.clear();
            return;
        }
        q.items.pop_front();
        q.in_flight = false;
    }
}
