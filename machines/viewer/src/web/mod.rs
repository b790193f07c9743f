//! The web viewer: an HTTP page and a WebSocket stream on one TCP port.
//!
//! `GET /` is the page (`page/index.html`, `page/viewer.js`, embedded in the
//! binary), `GET /ws` the stream (see [`crate::wire`] for its messages),
//! `GET /scene.json` the scene message for a look by hand. One thread accepts
//! connections and one thread serves each of them; [`WebViewer::publish`]
//! only swaps the newest message into each client's slot, so a slow or stuck
//! page drops old updates and never holds up the caller.
//!
//! The page takes `?mode=wire` (hidden-line wireframe) or `?mode=solid`
//! (shaded, the default) and a button (or the `w` key) to toggle them;
//! `?press=w` presses the key at load (a test hook). Its
//! `#status` element and `document.title` read
//! `updates=N camera=ID mode=MODE time=T` for tests.

mod http;

use crate::scene::{Scene, ViewUpdate};
use crate::wire;
use std::collections::BTreeMap;
use std::io::{self, Cursor, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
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

/// Counters for tests and the rig's summary.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct WebStats {
    /// Updates given to [`WebViewer::publish`].
    pub published: u64,
    /// WebSocket clients connected now.
    pub clients: usize,
    /// Updates replaced by a newer one before a client took them.
    pub dropped: u64,
}

/// The newest message for one client, and whether it is still there.
struct Slot {
    pending: Mutex<Option<Arc<str>>>,
    wake: Condvar,
    alive: AtomicBool,
}

struct Shared {
    scene: Arc<str>,
    latest: Mutex<Option<Arc<str>>>,
    clients: Mutex<Vec<Arc<Slot>>>,
    threads: Mutex<Vec<JoinHandle<()>>>,
    /// A handle on every open connection, to cut them at shutdown.
    conns: Mutex<BTreeMap<u64, TcpStream>>,
    next_conn: AtomicU64,
    stop: AtomicBool,
    published: AtomicU64,
    dropped: AtomicU64,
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
    /// Check the scene, bind `addr` (`127.0.0.1:0` picks a free port) and
    /// start serving. An invalid scene is an `InvalidInput` error naming the
    /// object.
    pub fn start(addr: SocketAddr, scene: Scene) -> io::Result<WebViewer> {
        scene
            .validate()
            .map_err(|e| io::Error::new(io::ErrorKind::InvalidInput, e))?;
        let listener = TcpListener::bind(addr)?;
        // Polled, so shutdown needs no wake-up connection.
        listener.set_nonblocking(true)?;
        let addr = listener.local_addr()?;
        let shared = Arc::new(Shared {
            scene: wire::scene_message(&scene).into(),
            latest: Mutex::new(None),
            clients: Mutex::new(Vec::new()),
            threads: Mutex::new(Vec::new()),
            conns: Mutex::new(BTreeMap::new()),
            next_conn: AtomicU64::new(0),
            stop: AtomicBool::new(false),
            published: AtomicU64::new(0),
            dropped: AtomicU64::new(0),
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

    /// The bound address.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The page's address, e.g. `http://127.0.0.1:40123/`.
    pub fn url(&self) -> String {
        format!("http://{}/", self.addr)
    }

    /// Send `update` to every connected page, and to pages connecting later
    /// (until the next one). Never blocks on a client.
    pub fn publish(&self, update: &ViewUpdate) {
        let msg: Arc<str> = wire::update_message(update).into();
        *lock(&self.shared.latest) = Some(msg.clone());
        self.shared.published.fetch_add(1, Ordering::Relaxed);
        let mut clients = lock(&self.shared.clients);
        clients.retain(|c| c.alive.load(Ordering::Relaxed));
        for c in clients.iter() {
            if lock(&c.pending).replace(msg.clone()).is_some() {
                self.shared.dropped.fetch_add(1, Ordering::Relaxed);
            }
            c.wake.notify_one();
        }
    }

    pub fn stats(&self) -> WebStats {
        WebStats {
            published: self.shared.published.load(Ordering::Relaxed),
            clients: lock(&self.shared.clients)
                .iter()
                .filter(|c| c.alive.load(Ordering::Relaxed))
                .count(),
            dropped: self.shared.dropped.load(Ordering::Relaxed),
        }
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

fn accept_loop(listener: TcpListener, shared: Arc<Shared>) {
    while !shared.stop.load(Ordering::Relaxed) {
        match listener.accept() {
            Ok((stream, _)) => {
                let id = shared.next_conn.fetch_add(1, Ordering::Relaxed);
                if let Ok(handle) = stream.try_clone() {
                    lock(&shared.conns).insert(id, handle);
                }
                let s = shared.clone();
                let spawned = std::thread::Builder::new()
                    .name("viewer-client".into())
                    .spawn(move || {
                        serve(stream, &s);
                        lock(&s.conns).remove(&id);
                    });
                let mut threads = lock(&shared.threads);
                threads.retain(|t| !t.is_finished());
                match spawned {
                    Ok(t) => threads.push(t),
                    Err(_) => {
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
            stream_updates(
                Replay {
                    head: Cursor::new(bytes),
                    stream,
                },
                shared,
            );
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

/// The WebSocket part: the scene, the latest update, then each newest one.
fn stream_updates(replay: Replay, shared: &Shared) {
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
    let slot = Arc::new(Slot {
        pending: Mutex::new(lock(&shared.latest).clone()),
        wake: Condvar::new(),
        alive: AtomicBool::new(true),
    });
    lock(&shared.clients).push(slot.clone());
    if send(&mut ws, &shared.scene).is_ok() {
        run_client(&mut ws, &slot, shared);
    }
    slot.alive.store(false, Ordering::Relaxed);
}

fn run_client(ws: &mut WebSocket<Replay>, slot: &Slot, shared: &Shared) {
    loop {
        if shared.stop.load(Ordering::Relaxed) {
            let _ = ws.close(None);
            let _ = ws.flush();
            return;
        }
        let next = {
            let pending = lock(&slot.pending);
            let (mut pending, _) = slot
                .wake
                .wait_timeout_while(pending, POLL, |p| {
                    p.is_none() && !shared.stop.load(Ordering::Relaxed)
                })
                .unwrap_or_else(PoisonError::into_inner);
            pending.take()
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
