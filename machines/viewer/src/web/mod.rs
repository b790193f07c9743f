//! The web viewer: an HTTP page and a WebSocket stream on one TCP port.
//!
//! `GET /` is the page (`page/index.html`, `page/viewer.js`, embedded in the
//! binary), `GET /ws` the stream (see [`crate::wire`] for its messages),
//! `GET /scene.json` the scene message for a look by hand.
//!
//! Safe by default (see [`access`]): loopback unless [`ViewerConfig::public`],
//! the stream only for the page's own origin, at most
//! [`ViewerConfig::max_clients`] streams (more are answered `503` with the
//! reason) and at most [`MAX_HTTP`] other requests at a time, so the server
//! runs a bounded number of threads whatever connects. [`WebViewer::publish`]
//! only pushes the message onto each client's queue of at most
//! [`ViewerConfig::queue`] messages, dropping the oldest when full: a page
//! that never reads, or many of them, never holds up the caller.
//!
//! Every published update is also recorded (up to
//! [`ViewerConfig::record_limit`]); after the run, [`WebViewer::start_replay`]
//! or [`WebViewer::serve_replay`] turn the stream into a `replay` message of
//! the whole run, over which the page shows a time slider. The recording
//! leaves out camera images but for the last update that had some, so the
//! replay's camera panel still shows the run's last images.
//!
//! The page takes `?mode=wire` (hidden-line wireframe) or `?mode=solid`
//! (shaded, the default), `?view=rig` (the view controller's camera) or
//! `?view=overview` (the default), `?ghost=off`, with buttons and keys (`w`,
//! `o`, `g`) to toggle them. Test hooks: `?press=KEY` presses a key at load,
//! `?click=MACHINE/STATE` clicks a statechart box, `?seek=N` moves the replay
//! slider to update `N`. Its `#status` element, `document.title` and the
//! body's `data-` attributes (`updates`, `camera`, `mode`, `eye`, `time`,
//! `active`, `overlay`, `replay`, `locks`, `lost`), the plots' (`signals`,
//! `counts`, `log-axes`, `lost-marks`) and each camera canvas's (`overlay`,
//! `source`: `tracker`, `camera` or `scene`) report what it shows, for tests.

pub mod access;
pub mod decode;
mod http;

use crate::scene::{Scene, ViewUpdate};
use crate::wire;
use std::collections::{BTreeMap, VecDeque};
use std::io::{self, Cursor, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError};
use std::thread::JoinHandle;
use std::time::Duration;
use tungstenite::{Message, WebSocket};

const INDEX_HTML: &str = include_str!("page/index.html");
const VIEWER_JS: &str = include_str!("page/viewer.js");

/// How often idle threads look at the stop flag.
const POLL: Duration = Duration::from_millis(20);
/// How long one look for the page's control frames may take.
const READ_POLL: Duration = Duration::from_millis(1);
/// A client that cannot take one message in this long is dropped.
const WRITE_TIMEOUT: Duration = Duration::from_secs(5);
/// How long shutdown waits for connections to close by themselves.
const STOP_GRACE: Duration = Duration::from_millis(200);
/// A client must send its request head within this long.
const HEAD_TIMEOUT: Duration = Duration::from_secs(5);
/// Plain HTTP requests (page, script, scene) served at once; more are
/// answered `503` by the accepting thread.
pub const MAX_HTTP: usize = 8;

/// How the viewer serves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ViewerConfig {
    /// Where to listen; port 0 picks a free one.
    pub addr: SocketAddr,
    /// Allow a non-loopback `addr` (the CLI's `--viewer-public`); print
    /// [`access::public_warning`] when it is used.
    pub public: bool,
    /// Streams served at once; more are refused with `503`.
    pub max_clients: usize,
    /// Messages queued per client; the oldest is dropped when full.
    pub queue: usize,
    /// Updates recorded for the replay (without their camera images);
    /// later ones are not recorded.
    pub record_limit: usize,
}

impl ViewerConfig {
    /// The defaults on `addr`.
    pub fn new(addr: SocketAddr) -> ViewerConfig {
        ViewerConfig {
            addr,
            ..ViewerConfig::default()
        }
    }
}

impl Default for ViewerConfig {
    fn default() -> Self {
        ViewerConfig {
            addr: SocketAddr::from(([127, 0, 0, 1], 0)),
            public: false,
            max_clients: 8,
            queue: 64,
            record_limit: 20_000,
        }
    }
}

/// Counters for tests and the rig's summary.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct WebStats {
    /// Updates given to [`WebViewer::publish`].
    pub published: u64,
    /// WebSocket clients connected now.
    pub clients: usize,
    /// Messages dropped from a full client queue.
    pub dropped: u64,
    /// Connections refused (bad origin, too many clients or requests).
    pub refused: u64,
    /// The longest client queue now.
    pub longest_queue: usize,
    /// Updates recorded for the replay.
    pub recorded: usize,
}

/// One client's queue of messages, and whether it is still there.
struct Slot {
    queue: Mutex<VecDeque<Arc<str>>>,
    wake: Condvar,
    alive: AtomicBool,
}

impl Slot {
    /// Queue `msg`, dropping the oldest beyond `cap`; the number dropped.
    fn push(&self, msg: Arc<str>, cap: usize) -> u64 {
        let mut q = lock(&self.queue);
        q.push_back(msg);
        let mut dropped = 0;
        while q.len() > cap.max(1) {
            q.pop_front();
            dropped += 1;
        }
        drop(q);
        self.wake.notify_one();
        dropped
    }

    fn replace(&self, msg: Arc<str>) {
        let mut q = lock(&self.queue);
        q.clear();
        q.push_back(msg);
        drop(q);
        self.wake.notify_one();
    }
}

struct Shared {
    config: ViewerConfig,
    bound: SocketAddr,
    scene: Arc<str>,
    latest: Mutex<Option<Arc<str>>>,
    clients: Mutex<Vec<Arc<Slot>>>,
    threads: Mutex<Vec<JoinHandle<()>>>,
    /// A handle on every open connection, to cut them at shutdown.
    conns: Mutex<BTreeMap<u64, TcpStream>>,
    next_conn: AtomicU64,
    /// Connections with a serving thread now.
    serving: AtomicUsize,
    stop: AtomicBool,
    published: AtomicU64,
    dropped: AtomicU64,
    refused: AtomicU64,
    recorded: Mutex<Vec<Arc<str>>>,
    /// The last recorded update with camera images, whole: its index in
    /// `recorded` and its message.
    last_images: Mutex<Option<(usize, Arc<str>)>>,
    /// The `replay` message, once the run is over.
    replay: Mutex<Option<Arc<str>>>,
}

/// A lock that shrugs off poisoning: every critical section here leaves the
/// data consistent, so a panicked client thread must not take the rig down.
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// The web viewer server. Stops (and joins its threads) on [`shutdown`] or
/// drop.
///
/// [`shutdown`]: WebViewer::shutdown
pub struct WebViewer {
    addr: SocketAddr,
    shared: Arc<Shared>,
    accept: Option<JoinHandle<()>>,
}

impl WebViewer {
    /// [`WebViewer::start_with`] the default configuration on `addr` (which
    /// must be loopback).
    pub fn start(addr: SocketAddr, scene: Scene) -> io::Result<WebViewer> {
        WebViewer::start_with(ViewerConfig::new(addr), scene)
    }

    /// Check the scene and the address, bind and start serving. An invalid
    /// scene is an `InvalidInput` error naming the object; a non-loopback
    /// address without [`ViewerConfig::public`] a `PermissionDenied` one
    /// saying how to opt in.
    pub fn start_with(config: ViewerConfig, scene: Scene) -> io::Result<WebViewer> {
        scene
            .validate()
            .map_err(|e| io::Error::new(io::ErrorKind::InvalidInput, e))?;
        access::check_bind(config.addr, config.public)
            .map_err(|e| io::Error::new(io::ErrorKind::PermissionDenied, e))?;
        let listener = TcpListener::bind(config.addr)?;
        // Polled, so shutdown needs no wake-up connection.
        listener.set_nonblocking(true)?;
        let addr = listener.local_addr()?;
        let shared = Arc::new(Shared {
            config,
            bound: addr,
            scene: wire::scene_message(&scene).into(),
            latest: Mutex::new(None),
            clients: Mutex::new(Vec::new()),
            threads: Mutex::new(Vec::new()),
            conns: Mutex::new(BTreeMap::new()),
            next_conn: AtomicU64::new(0),
            serving: AtomicUsize::new(0),
            stop: AtomicBool::new(false),
            published: AtomicU64::new(0),
            dropped: AtomicU64::new(0),
            refused: AtomicU64::new(0),
            recorded: Mutex::new(Vec::new()),
            last_images: Mutex::new(None),
            replay: Mutex::new(None),
        });
        let accept = {
            let shared = shared.clone();
            std::thread::Builder::new()
                .name("viewer-accept".into())
                .spawn(move || accept_loop(listener, shared))?
        };
        Ok(WebViewer {
            addr,
            shared,
            accept: Some(accept),
        })
    }

    /// A viewer serving the replay of `updates` from the start (a recorded
    /// run, a test).
    pub fn replay_of(
        config: ViewerConfig,
        scene: Scene,
        updates: &[ViewUpdate],
    ) -> io::Result<WebViewer> {
        let web = WebViewer::start_with(config, scene)?;
        for u in updates {
            web.publish(u);
        }
        web.start_replay();
        Ok(web)
    }

    /// The bound address.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The page's address, e.g. `http://127.0.0.1:40123/`.
    pub fn url(&self) -> String {
        format!("http://{}/", self.addr)
    }

    /// Send `update` to every connected page, and to pages connecting later
    /// (until the next one), and record it for the replay. Never blocks on a
    /// client. Ignored once the replay has started.
    pub fn publish(&self, update: &ViewUpdate) {
        if lock(&self.shared.replay).is_some() {
            return;
        }
        let msg: Arc<str> = wire::update_message(update).into();
        *lock(&self.shared.latest) = Some(msg.clone());
        {
            let mut rec = lock(&self.shared.recorded);
            if rec.len() < self.shared.config.record_limit {
                if update.images.is_empty() {
                    rec.push(msg.clone());
                } else {
                    *lock(&self.shared.last_images) = Some((rec.len(), msg.clone()));
                    rec.push(wire::update_message_without_images(update).into());
                }
            }
        }
        self.shared.published.fetch_add(1, Ordering::Relaxed);
        let mut clients = lock(&self.shared.clients);
        clients.retain(|c| c.alive.load(Ordering::Relaxed));
        let cap = self.shared.config.queue;
        let dropped: u64 = clients.iter().map(|c| c.push(msg.clone(), cap)).sum();
        self.shared.dropped.fetch_add(dropped, Ordering::Relaxed);
    }

    /// End the live stream: every page, connected or to come, gets the
    /// recorded run as one `replay` message and shows a time slider over it.
    /// Later [`publish`](WebViewer::publish) calls are ignored.
    pub fn start_replay(&self) {
        let mut replay = lock(&self.shared.replay);
        if replay.is_some() {
            return;
        }
        let mut updates = lock(&self.shared.recorded).clone();
        if let Some((i, whole)) = lock(&self.shared.last_images).take()
            && let Some(u) = updates.get_mut(i)
        {
            *u = whole;
        }
        let msg: Arc<str> = wire::replay_message(&updates).into();
        *replay = Some(msg.clone());
        drop(replay);
        for c in lock(&self.shared.clients).iter() {
            c.replace(msg.clone());
        }
    }

    /// [`start_replay`](WebViewer::start_replay), then serve it until `stop`
    /// is set (the binary's Ctrl-C handler sets it), then shut down.
    pub fn serve_replay(self, stop: &AtomicBool) {
        self.start_replay();
        while !stop.load(Ordering::Relaxed) {
            std::thread::sleep(POLL);
        }
        self.shutdown();
    }

    pub fn stats(&self) -> WebStats {
        let clients = lock(&self.shared.clients);
        let alive = clients.iter().filter(|c| c.alive.load(Ordering::Relaxed));
        WebStats {
            published: self.shared.published.load(Ordering::Relaxed),
            clients: alive.clone().count(),
            dropped: self.shared.dropped.load(Ordering::Relaxed),
            refused: self.shared.refused.load(Ordering::Relaxed),
            longest_queue: alive.map(|c| lock(&c.queue).len()).max().unwrap_or(0),
            recorded: lock(&self.shared.recorded).len(),
        }
    }

    /// Connections with a serving thread now (at most
    /// `max_clients + MAX_HTTP`).
    pub fn threads(&self) -> usize {
        self.shared.serving.load(Ordering::Relaxed)
    }

    /// Close every connection and join the threads.
    pub fn shutdown(mut self) {
        self.stop();
    }

    fn stop(&mut self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        for c in lock(&self.shared.clients).iter() {
            c.wake.notify_one();
        }
        if let Some(t) = self.accept.take() {
            let _ = t.join();
        }
        // Streams close themselves within a poll; a connection stuck in a
        // read or write is cut after a grace period.
        let threads = std::mem::take(&mut *lock(&self.shared.threads));
        let start = std::time::Instant::now();
        while start.elapsed() < STOP_GRACE && !threads.iter().all(JoinHandle::is_finished) {
            std::thread::sleep(Duration::from_millis(5));
        }
        for conn in lock(&self.shared.conns).values() {
            let _ = conn.shutdown(Shutdown::Both);
        }
        for t in threads {
            let _ = t.join();
        }
    }
}

impl Drop for WebViewer {
    fn drop(&mut self) {
        self.stop();
    }
}

/// Answer a refused connection and count it. A short answer into a fresh
/// socket's buffer; the timeout bounds the rare case where it does not fit.
fn refuse(stream: &mut TcpStream, shared: &Shared, status: &str, why: &str) {
    shared.refused.fetch_add(1, Ordering::Relaxed);
    let _ = stream.set_write_timeout(Some(Duration::from_millis(100)));
    let _ = http::respond(stream, status, "text/plain; charset=utf-8", why.as_bytes());
    let _ = stream.shutdown(Shutdown::Both);
}

/// Decrements the count of served connections when a serving thread ends.
struct Serving<'a>(&'a AtomicUsize);

impl Drop for Serving<'_> {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::Relaxed);
    }
}

fn accept_loop(listener: TcpListener, shared: Arc<Shared>) {
    let limit = shared.config.max_clients + MAX_HTTP;
    while !shared.stop.load(Ordering::Relaxed) {
        match listener.accept() {
            Ok((mut stream, _)) => {
                if shared.serving.load(Ordering::Relaxed) >= limit {
                    let _ = stream.set_nonblocking(false);
                    refuse(
                        &mut stream,
                        &shared,
                        "503 Service Unavailable",
                        &format!("viewer busy: {limit} connections already open"),
                    );
                    continue;
                }
                shared.serving.fetch_add(1, Ordering::Relaxed);
                let id = shared.next_conn.fetch_add(1, Ordering::Relaxed);
                if let Ok(handle) = stream.try_clone() {
                    lock(&shared.conns).insert(id, handle);
                }
                let s = shared.clone();
                let spawned = std::thread::Builder::new()
                    .name("viewer-client".into())
                    .spawn(move || {
                        let _serving = Serving(&s.serving);
                        serve(stream, &s);
                        lock(&s.conns).remove(&id);
                    });
                let mut threads = lock(&shared.threads);
                threads.retain(|t| !t.is_finished());
                match spawned {
                    Ok(t) => threads.push(t),
                    Err(_) => {
                        shared.serving.fetch_sub(1, Ordering::Relaxed);
                        lock(&shared.conns).remove(&id);
                    }
                }
            }
            Err(e) if e.kind() == io::ErrorKind::WouldBlock => std::thread::sleep(POLL),
            // A connection that failed before we took it: nothing to serve.
            Err(_) => std::thread::sleep(POLL),
        }
    }
}

/// A stream that first replays bytes already read (the request head).
struct Replay {
    head: Cursor<Vec<u8>>,
    stream: TcpStream,
}

impl Read for Replay {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = self.head.read(buf)?;
        if n > 0 {
            return Ok(n);
        }
        self.stream.read(buf)
    }
}

impl Write for Replay {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.stream.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.stream.flush()
    }
}

/// One connection: a page, a script, the stream, or an error answer.
fn serve(mut stream: TcpStream, shared: &Shared) {
    if stream.set_nonblocking(false).is_err()
        || stream.set_read_timeout(Some(HEAD_TIMEOUT)).is_err()
        || stream.set_write_timeout(Some(WRITE_TIMEOUT)).is_err()
    {
        return;
    }
    let _ = stream.set_nodelay(true);
    let (bytes, head) = match http::read_head(&mut stream) {
        Ok(x) => x,
        Err(http::HeadError::Malformed(why)) => {
            let _ = http::respond(&mut stream, "400 Bad Request", "text/plain", why.as_bytes());
            return;
        }
        Err(_) => return,
    };
    // Errors writing an answer only mean the client went away.
    let _ = match (head.method.as_str(), head.path.as_str()) {
        ("GET", "/ws") if head.websocket => {
            if let Err(why) = access::check_origin(
                head.origin.as_deref(),
                head.host.as_deref(),
                shared.bound,
                shared.config.public,
            ) {
                refuse(&mut stream, shared, "403 Forbidden", &why);
                return;
            }
            let Some(slot) = reserve_client(shared) else {
                let n = shared.config.max_clients;
                refuse(
                    &mut stream,
                    shared,
                    "503 Service Unavailable",
                    &format!("viewer full: at most {n} pages may watch at once; close one"),
                );
                return;
            };
            stream_updates(
                Replay {
                    head: Cursor::new(bytes),
                    stream,
                },
                &slot,
                shared,
            );
            slot.alive.store(false, Ordering::Relaxed);
            Ok(())
        }
        ("GET", "/" | "/index.html") => http::respond(
            &mut stream,
            "200 OK",
            "text/html; charset=utf-8",
            INDEX_HTML.as_bytes(),
        ),
        ("GET", "/viewer.js") => http::respond(
            &mut stream,
            "200 OK",
            "text/javascript; charset=utf-8",
            VIEWER_JS.as_bytes(),
        ),
        ("GET", "/scene.json") => http::respond(
            &mut stream,
            "200 OK",
            "application/json",
            shared.scene.as_bytes(),
        ),
        ("GET", _) => http::respond(&mut stream, "404 Not Found", "text/plain", b"not found"),
        _ => http::respond(
            &mut stream,
            "405 Method Not Allowed",
            "text/plain",
            b"only GET",
        ),
    };
}

/// A queue for one more stream, if there is room; it starts with the replay,
/// or the latest update.
fn reserve_client(shared: &Shared) -> Option<Arc<Slot>> {
    let mut clients = lock(&shared.clients);
    clients.retain(|c| c.alive.load(Ordering::Relaxed));
    if clients.len() >= shared.config.max_clients {
        return None;
    }
    let first = lock(&shared.replay)
        .clone()
        .or_else(|| lock(&shared.latest).clone());
    let slot = Arc::new(Slot {
        queue: Mutex::new(first.into_iter().collect()),
        wake: Condvar::new(),
        alive: AtomicBool::new(true),
    });
    clients.push(slot.clone());
    Some(slot)
}

/// The WebSocket part: the scene, then the queued messages.
fn stream_updates(replay: Replay, slot: &Slot, shared: &Shared) {
    let Ok(mut ws) = tungstenite::accept(replay) else {
        return;
    };
    // Short reads from now on: the loop alternates between sending and
    // answering the page's control frames.
    if ws
        .get_ref()
        .stream
        .set_read_timeout(Some(READ_POLL))
        .is_err()
    {
        return;
    }
    if send(&mut ws, &shared.scene).is_ok() {
        run_client(&mut ws, slot, shared);
    }
}

fn run_client(ws: &mut WebSocket<Replay>, slot: &Slot, shared: &Shared) {
    loop {
        if shared.stop.load(Ordering::Relaxed) {
            let _ = ws.close(None);
            let _ = ws.flush();
            return;
        }
        let next = {
            let queue = lock(&slot.queue);
            let (mut queue, _) = slot
                .wake
                .wait_timeout_while(queue, POLL, |q| {
                    q.is_empty() && !shared.stop.load(Ordering::Relaxed)
                })
                .unwrap_or_else(PoisonError::into_inner);
            queue.pop_front()
        };
        if let Some(msg) = next
            && send(ws, &msg).is_err()
        {
            return;
        }
        match ws.read() {
            Ok(Message::Close(_)) => {
                let _ = ws.flush();
                return;
            }
            Ok(_) => {}
            Err(tungstenite::Error::Io(e))
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) => {}
            Err(_) => return,
        }
    }
}

fn send(ws: &mut WebSocket<Replay>, text: &str) -> Result<(), tungstenite::Error> {
    ws.send(Message::text(text.to_owned()))
}
