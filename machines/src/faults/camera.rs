//! The camera source's faults: a camera that drops frames (its driver hands
//! out the last buffer again), a camera gone black, and a source that floods
//! the tracker's mailbox with hot-plug notices. Wraps the grabber's
//! [`Cameras`]; the peg planted off its place is drawn by the renderer
//! ([`crate::wiring::grabber::Rendered::plant`]).

use super::plan::FaultPlan;
use crate::tracker::supervisor::{Event as TrackerEvent, TrackerInput};
use crate::wiring::grabber::Cameras;
use crate::wiring::ports::Late;
use image::GrayImage;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use vision::source::FrameSet;

/// A camera source with the plan's camera faults.
pub struct FaultyCameras {
    inner: Box<dyn Cameras>,
    plan: FaultPlan,
    /// Each camera's last delivered image (what a dropped frame repeats).
    last: Vec<Option<GrayImage>>,
    /// Frames each camera has delivered or dropped while dropping.
    counted: Vec<u64>,
    tracker: Late<TrackerEvent, TrackerInput>,
    floods: Vec<(f64, u32)>,
    /// Notices the floods posted so far.
    flooded: Arc<AtomicU64>,
}

impl FaultyCameras {
    /// `inner` with `plan`'s camera faults; floods go to `tracker`.
    pub fn new(
        inner: Box<dyn Cameras>,
        plan: FaultPlan,
        tracker: Late<TrackerEvent, TrackerInput>,
        flooded: Arc<AtomicU64>,
    ) -> Self {
        let floods = plan.floods();
        FaultyCameras {
            inner,
            plan,
            last: Vec::new(),
            counted: Vec::new(),
            tracker,
            floods,
            flooded,
        }
    }
}

/// Whether the `k`-th frame of a camera dropping `rate` of its frames is
/// dropped: evenly spread, so the count is exact for any window.
fn dropped(k: u64, rate: f64) -> bool {
    rate > 0.0 && ((k + 1) as f64 * rate).floor() > (k as f64 * rate).floor()
}

impl Cameras for FaultyCameras {
    fn grab(&mut self, seq: u64, timestamp: f64) -> Result<FrameSet, String> {
        let due = self
            .floods
            .iter()
            .take_while(|(at, _)| *at <= timestamp)
            .count();
        for (_, n) in self.floods.drain(..due).collect::<Vec<_>>() {
            for _ in 0..n {
                // Camera-Found while tracking is a no-op in tracker.fsm: only
                // the mailbox feels it.
                self.tracker
                    .post(TrackerEvent::CameraFound, TrackerInput::None);
                self.flooded.fetch_add(1, Ordering::Relaxed);
            }
        }
        let mut set = self.inner.grab(seq, timestamp)?;
        let faults = self.plan.cameras_at(timestamp);
        let n = set.images.len();
        self.last.resize(n, None);
        self.counted.resize(n, 0);
        for (c, image) in set.images.iter_mut().enumerate() {
            let rate = faults.drop.get(c).copied().unwrap_or(0.0);
            if rate > 0.0 {
                let k = self.counted[c];
                self.counted[c] += 1;
                if dropped(k, rate)
                    && let Some(previous) = &self.last[c]
                {
                    *image = previous.clone();
                }
            }
            if faults.black.get(c).copied().unwrap_or(false) {
                image.pixels_mut().for_each(|p| p.0 = [0]);
            }
            self.last[c] = Some(image.clone());
        }
        Ok(set)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drops_are_spread_evenly_and_counted_exactly() {
        for (rate, n) in [(0.5, 100u64), (0.2, 1000), (0.01, 1000), (1.0, 10)] {
            let d = (0..n).filter(|&k| dropped(k, rate)).count() as f64;
            assert!((d - rate * n as f64).abs() <= 1.0, "{rate}: {d}");
        }
        assert!(!(0..100).any(|k| dropped(k, 0.0)));
    }
}
