//! Boards: shared latest-value state, one writer and many readers.
//!
//! QNX supervisors shared bulk data (poses, forces, images) through shared
//! memory beside their messages. A board is the safe equivalent: the writer
//! publishes whole values, readers take the latest one. It is built on
//! `arc-swap`: publishing swaps an `Arc` pointer, reading loads it, so readers
//! never take a lock, never block the writer, and can never see a half-written
//! (torn) value, whatever its size: a 6-vector pose or a camera image alike.
//! Each value carries a version (1 for the first publish, 0 for the initial
//! value) so a reader can tell whether something new has arrived.

use std::sync::Arc;

use arc_swap::ArcSwap;

/// A published value and its version.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Stamped<T> {
    /// 0 for the initial value, then 1, 2, ... per publish.
    pub version: u64,
    pub value: T,
}

/// Create a board holding `initial`: its one writer and a first reader.
pub fn board<T>(initial: T) -> (BoardWriter<T>, BoardReader<T>) {
    let cell = Arc::new(ArcSwap::from_pointee(Stamped {
        version: 0,
        value: initial,
    }));
    (
        BoardWriter {
            cell: cell.clone(),
            version: 0,
            mirror: None,
        },
        BoardReader { cell },
    )
}

/// Called with each value a writer publishes, before the local readers see
/// it: how a board reaches another host (`hosts::Host::mirror_board`).
pub type Mirror<T> = Box<dyn FnMut(u64, &T) + Send>;

/// The only writer of a board (not `Clone`: one writer by construction).
pub struct BoardWriter<T> {
    cell: Arc<ArcSwap<Stamped<T>>>,
    version: u64,
    mirror: Option<Mirror<T>>,
}

impl<T> std::fmt::Debug for BoardWriter<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BoardWriter")
            .field("version", &self.version)
            .field("mirrored", &self.mirror.is_some())
            .finish()
    }
}

impl<T> BoardWriter<T> {
    /// The same board, each publish also handed to `mirror` with its
    /// version (a second mirror replaces the first). The process that
    /// writes the board does not change: it still holds a `BoardWriter`.
    pub fn mirrored(mut self, mirror: Mirror<T>) -> Self {
        self.mirror = Some(mirror);
        self
    }

    /// Publish `value` as the latest; returns its version.
    pub fn publish(&mut self, value: T) -> u64 {
        self.version += 1;
        if let Some(mirror) = &mut self.mirror {
            mirror(self.version, &value);
        }
        self.cell.store(Arc::new(Stamped {
            version: self.version,
            value,
        }));
        self.version
    }

    /// Another reader of this board.
    pub fn reader(&self) -> BoardReader<T> {
        BoardReader {
            cell: self.cell.clone(),
        }
    }
}

/// A reader of a board. Clone freely; reading never blocks.
#[derive(Debug)]
pub struct BoardReader<T> {
    cell: Arc<ArcSwap<Stamped<T>>>,
}

impl<T> Clone for BoardReader<T> {
    fn clone(&self) -> Self {
        BoardReader {
            cell: self.cell.clone(),
        }
    }
}

impl<T> BoardReader<T> {
    /// The latest value with its version (shared, not copied).
    pub fn latest(&self) -> Arc<Stamped<T>> {
        self.cell.load_full()
    }

    /// The latest value's version.
    pub fn version(&self) -> u64 {
        self.cell.load().version
    }

    /// The latest value if it is newer than `version`.
    pub fn newer_than(&self, version: u64) -> Option<Arc<Stamped<T>>> {
        let latest = self.cell.load_full();
        (latest.version > version).then_some(latest)
    }

    /// Run `f` on the latest value without cloning it (large values, images).
    pub fn with<R>(&self, f: impl FnOnce(&Stamped<T>) -> R) -> R {
        f(&self.cell.load())
    }
}

impl<T: Clone> BoardReader<T> {
    /// A copy of the latest value (poses, forces).
    pub fn get(&self) -> T {
        self.cell.load().value.clone()
    }
}
