//! Boards across hosts: a [`runtime::board()`] written on one host appears on
//! the others under a key.
//!
//! [`Host::export_board`] wraps the board's one writer: each publish goes to
//! the local readers and, as `{version, value}` JSON, to `P/board/KEY`
//! (congestion control *drop*: a board is a latest value, a slow reader
//! skips, the writer never blocks). It also answers queries on that key with
//! the latest value, so a host that imports later starts from it.
//!
//! [`Host::import_board`] gives a local board fed by those updates: readers
//! use it like any board (lock-free, never torn), versions count the updates
//! received here, and stale ones (older than the last applied) are dropped.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use crossbeam_channel::{Receiver, Sender};
use runtime::{BoardReader, BoardWriter, Stamped, board};
use serde::Serialize;
use serde::de::DeserializeOwned;
use zenoh::Wait;
use zenoh::pubsub::Subscriber;
use zenoh::qos::CongestionControl;

use crate::error::HostError;
use crate::host::{Host, lock};
use crate::keys::check_board_key;
use crate::wire::BoardUpdate;

fn transport(e: zenoh::Error) -> HostError {
    HostError::Transport(e.to_string())
}

/// The writer of a board that other hosts can import: a mirrored
/// [`BoardWriter`] (see [`Host::mirror_board`]).
pub struct BoardExport<T> {
    writer: BoardWriter<T>,
}

impl<T> BoardExport<T> {
    /// Publish `value` here and to every importing host; its version.
    pub fn publish(&mut self, value: T) -> Result<u64, HostError> {
        Ok(self.writer.publish(value))
    }

    /// A local reader of the board.
    pub fn reader(&self) -> BoardReader<T> {
        self.writer.reader()
    }
}

/// A board fed by another host's [`BoardExport`].
pub struct BoardImport<T> {
    reader: BoardReader<T>,
    state: Arc<ImportState<T>>,
    changed: Receiver<()>,
    _subscriber: Subscriber<()>,
}

struct ImportState<T> {
    /// The local writer and the exporter's version last applied.
    writer: Mutex<(BoardWriter<T>, u64)>,
    changed: Sender<()>,
    malformed: AtomicU64,
}

impl<T: DeserializeOwned> ImportState<T> {
    fn apply(&self, bytes: &[u8]) {
        let Ok(update) = serde_json::from_slice::<BoardUpdate<T>>(bytes) else {
            self.malformed.fetch_add(1, Ordering::Relaxed);
            return;
        };
        let mut guard = lock(&self.writer);
        let (writer, last) = &mut *guard;
        if update.version > *last {
            *last = update.version;
            writer.publish(update.value);
            drop(guard);
            let _ = self.changed.try_send(());
        }
    }
}

impl<T> BoardImport<T> {
    /// A reader of the imported board.
    pub fn reader(&self) -> BoardReader<T> {
        self.reader.clone()
    }

    /// Wait until the board holds a value newer than `version`, at most `timeout`.
    pub fn wait_newer(&self, version: u64, timeout: Duration) -> Option<Arc<Stamped<T>>> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(latest) = self.reader.newer_than(version) {
                return Some(latest);
            }
            self.changed.recv_deadline(deadline).ok()?;
        }
    }

    /// Updates that could not be decoded as `T` (a type mismatch between hosts).
    pub fn malformed(&self) -> u64 {
        self.state.malformed.load(Ordering::Relaxed)
    }
}

impl Host {
    /// Export the board written by `writer` under `key`.
    pub fn export_board<T>(
        &self,
        key: &str,
        writer: BoardWriter<T>,
    ) -> Result<BoardExport<T>, HostError>
    where
        T: Serialize + 'static,
    {
        Ok(BoardExport {
            writer: self.mirror_board(key, writer)?,
        })
    }

    /// `writer` with every publish also sent to the hosts that import
    /// `key`: the process that writes the board keeps an ordinary
    /// [`BoardWriter`]. A value that cannot be sent is logged and counted
    /// by the importers as missing versions; the writer never blocks.
    pub fn mirror_board<T>(
        &self,
        key: &str,
        writer: BoardWriter<T>,
    ) -> Result<BoardWriter<T>, HostError>
    where
        T: Serialize + 'static,
    {
        check_board_key(key)?;
        let key = self.inner.keys.board(key);
        let session = &self.inner.session;
        let publisher = session
            .declare_publisher(key.clone())
            .congestion_control(CongestionControl::Drop)
            .express(true)
            .wait()
            .map_err(transport)?;
        let latest: Arc<Mutex<Option<Vec<u8>>>> = Arc::default();
        let answer = latest.clone();
        let queryable = session
            .declare_queryable(key.clone())
            .callback(move |query| {
                if let Some(bytes) = lock(&answer).clone() {
                    let _ = query.reply(query.key_expr().clone(), bytes).wait();
                }
            })
            .wait()
            .map_err(transport)?;
        Ok(writer.mirrored(Box::new(move |version, value: &T| {
            // Declared for as long as the writer lives.
            let _answers = &queryable;
            let bytes = match serde_json::to_vec(&BoardUpdate { version, value }) {
                Ok(bytes) => bytes,
                Err(e) => return tracing::warn!(%key, "cannot encode board value: {e}"),
            };
            *lock(&latest) = Some(bytes.clone());
            if let Err(e) = publisher.put(bytes).wait() {
                tracing::warn!(%key, "board update not sent: {e}");
            }
        })))
    }

    /// Import the board exported under `key`, starting from `initial` until
    /// the first value arrives (the latest one is asked for at once).
    pub fn import_board<T>(&self, key: &str, initial: T) -> Result<BoardImport<T>, HostError>
    where
        T: DeserializeOwned + Send + Sync + 'static,
    {
        check_board_key(key)?;
        let key = self.inner.keys.board(key);
        let (writer, reader) = board(initial);
        let (changed_tx, changed) = crossbeam_channel::bounded(1);
        let state = Arc::new(ImportState {
            writer: Mutex::new((writer, 0)),
            changed: changed_tx,
            malformed: AtomicU64::new(0),
        });
        let fed = state.clone();
        let subscriber = self
            .inner
            .session
            .declare_subscriber(key.clone())
            .callback(move |sample| fed.apply(&sample.payload().to_bytes()))
            .wait()
            .map_err(transport)?;
        // The latest value, in case it was published before we subscribed.
        let session = self.inner.session.clone();
        let fed = state.clone();
        let timeout = self.inner.config.discovery_timeout;
        // The exporter's queryable may not have reached this host yet: ask
        // again until a value has come (by either path) or the time is up.
        std::thread::spawn(move || {
            let deadline = Instant::now() + timeout * 4;
            while lock(&fed.writer).1 == 0 && Instant::now() < deadline {
                let Ok(replies) = session.get(&key).timeout(timeout / 3).wait() else {
                    return;
                };
                while let Ok(reply) = replies.recv() {
                    if let Ok(sample) = reply.result() {
                        fed.apply(&sample.payload().to_bytes());
                    }
                }
                std::thread::sleep(Duration::from_millis(20));
            }
        });
        Ok(BoardImport {
            reader,
            state,
            changed,
            _subscriber: subscriber,
        })
    }
}
