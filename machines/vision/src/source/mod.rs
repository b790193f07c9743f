//! Camera sources: anything that delivers synchronised frame sets.
//!
//! A [`FrameSet`] holds one grayscale image per camera, taken together, with
//! the source's sequence number and a timestamp in seconds. Sequence numbers
//! increase by one per frame the source *produced*; a gap means frames were
//! dropped on the way, which [`SequenceMonitor`] counts.
//!
//! Implementations:
//! * [`synthetic::SyntheticSource`]: the renderer drawing a scene whose poses
//!   come from a closure or a trajectory;
//! * [`sequence::ImageSequence`]: PGM/PNG files on disk (one camera: the
//!   images in a directory, sorted by name; several: `DIR/cam0`, `DIR/cam1`,
//!   ...);
//! * `v4l::V4lSource` (cargo feature `v4l`): Video4Linux devices with
//!   memory-mapped streaming.

pub mod pixels;
pub mod sequence;
pub mod synthetic;
#[cfg(feature = "v4l")]
pub mod v4l;

use image::GrayImage;
use std::path::PathBuf;

/// One synchronised set of images, one per camera.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameSet {
    /// Sequence number assigned by the source (consecutive unless dropped).
    pub seq: u64,
    /// Capture time, seconds (source-defined origin).
    pub timestamp: f64,
    /// One image per camera, in camera order.
    pub images: Vec<GrayImage>,
}

/// Why a source could not deliver a frame.
#[derive(Debug, thiserror::Error)]
pub enum SourceError {
    #[error("cannot read {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot decode image {path}: {message}")]
    Decode { path: PathBuf, message: String },
    #[error("image directory {path}: {message}")]
    Layout { path: PathBuf, message: String },
    #[error("device {device}: {message}")]
    Device { device: String, message: String },
    #[error("scene: {0}")]
    Scene(String),
}

/// A source of synchronised frame sets. `Ok(None)` marks the end of a finite
/// source; live sources block until the next frame.
pub trait FrameSource {
    /// The next frame set.
    fn next_frame(&mut self) -> Result<Option<FrameSet>, SourceError>;

    /// Number of images in each frame set.
    fn camera_count(&self) -> usize;
}

impl<S: FrameSource + ?Sized> FrameSource for Box<S> {
    fn next_frame(&mut self) -> Result<Option<FrameSet>, SourceError> {
        (**self).next_frame()
    }

    fn camera_count(&self) -> usize {
        (**self).camera_count()
    }
}

/// What a sequence number says about the frames before it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Gap {
    /// The first frame, or the one right after the previous.
    InOrder,
    /// This many frames were lost before this one.
    Dropped(u64),
    /// Not newer than the previous frame (a repeat or a reordering).
    Stale,
}

/// Counts frames received and dropped from their sequence numbers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SequenceMonitor {
    last: Option<u64>,
    /// Frames seen.
    pub received: u64,
    /// Frames known to be lost (sum of the gaps).
    pub dropped: u64,
    /// Frames whose sequence number did not increase.
    pub stale: u64,
}

impl SequenceMonitor {
    pub fn new() -> SequenceMonitor {
        SequenceMonitor::default()
    }

    /// Account for a frame with sequence number `seq`.
    pub fn observe(&mut self, seq: u64) -> Gap {
        self.received += 1;
        let gap = match self.last {
            None => Gap::InOrder,
            Some(last) if seq <= last => Gap::Stale,
            Some(last) if seq == last + 1 => Gap::InOrder,
            Some(last) => Gap::Dropped(seq - last - 1),
        };
        match gap {
            Gap::Dropped(n) => self.dropped += n,
            Gap::Stale => self.stale += 1,
            Gap::InOrder => {}
        }
        if gap != Gap::Stale {
            self.last = Some(seq);
        }
        gap
    }

    /// The last in-order sequence number seen.
    pub fn last(&self) -> Option<u64> {
        self.last
    }
}

/// A source wrapped with a [`SequenceMonitor`]; `last_gap` tells the
/// supervisor whether frames were lost before the latest one.
pub struct Monitored<S> {
    pub source: S,
    pub monitor: SequenceMonitor,
    pub last_gap: Gap,
}

impl<S: FrameSource> Monitored<S> {
    pub fn new(source: S) -> Monitored<S> {
        Monitored {
            source,
            monitor: SequenceMonitor::new(),
            last_gap: Gap::InOrder,
        }
    }
}

impl<S: FrameSource> FrameSource for Monitored<S> {
    fn next_frame(&mut self) -> Result<Option<FrameSet>, SourceError> {
        let frame = self.source.next_frame()?;
        if let Some(f) = &frame {
            self.last_gap = self.monitor.observe(f.seq);
        }
        Ok(frame)
    }

    fn camera_count(&self) -> usize {
        self.source.camera_count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn monitor_counts_gaps_and_repeats() {
        let mut m = SequenceMonitor::new();
        assert_eq!(m.observe(10), Gap::InOrder);
        assert_eq!(m.observe(11), Gap::InOrder);
        assert_eq!(m.observe(14), Gap::Dropped(2));
        assert_eq!(m.observe(14), Gap::Stale);
        assert_eq!(m.observe(12), Gap::Stale);
        assert_eq!(m.observe(15), Gap::InOrder);
        assert_eq!((m.received, m.dropped, m.stale), (6, 2, 2));
        assert_eq!(m.last(), Some(15));
    }
}
