//! The frame grabber: `fsm/grabber.fsm` on its own camera-rate timer. Each
//! `Grab` takes one synchronised image per camera and posts it to the
//! tracker as a `Frame`.
//!
//! In simulation the images are rendered from the world's truth board (the
//! only place the grabber sees the truth: as a camera sees the scene); on
//! the rig a camera source fills the same slot.

use super::ports::Late;
use crate::run::hooks::SharedTimes;
use crate::tracker::supervisor::{Event as TrackerEvent, TrackerInput};
use crate::world::io::Truth;
use crate::world::layout::Workcell;
use nalgebra::Isometry3;
use runtime::board::BoardReader;
use runtime::machine::{ActionResult, Ctx};
use std::sync::Arc;
use std::time::{Duration, Instant};
use vision::render::{CameraView, Mesh, RenderConfig, Renderer, SceneObject};
use vision::source::FrameSet;

fsm_macros::machine!("fsm/grabber.fsm");

pub use self::grabber::{Event, Machine, State};

/// What the grabber images.
pub trait Cameras: Send {
    /// One image per camera of the scene now, as frame set `seq` taken at
    /// `timestamp` (s).
    fn grab(&mut self, seq: u64, timestamp: f64) -> FrameSet;
}

/// The simulated cameras: the workcell rendered with the peg where the
/// world's truth says it is.
pub struct Rendered {
    renderer: Renderer,
    cameras: Vec<CameraView>,
    block: (Mesh, Isometry3<f64>),
    peg: Mesh,
    truth: BoardReader<Truth>,
    /// A planted pose (a fault, [`crate::faults`]): from, until (s), the
    /// peg drawn this far off its true place (m, world axes).
    planted: Option<(f64, f64, nalgebra::Vector3<f64>)>,
}

impl Rendered {
    pub fn new(cell: &Workcell, seed: u64, truth: BoardReader<Truth>) -> Self {
        Rendered {
            renderer: Renderer::new(RenderConfig {
                seed,
                ..RenderConfig::default()
            }),
            cameras: cell.cameras.clone(),
            block: (cell.block_mesh(), cell.hole),
            peg: cell.peg_mesh(),
            truth,
            planted: None,
        }
    }

    /// Draw the peg `offset` off its true place from `from_s` until `until_s`.
    pub fn plant(mut self, from_s: f64, until_s: f64, offset: nalgebra::Vector3<f64>) -> Self {
        self.planted = Some((from_s, until_s, offset));
        self
    }
}

impl Cameras for Rendered {
    fn grab(&mut self, seq: u64, timestamp: f64) -> FrameSet {
        let mut peg = self.truth.get().peg;
        if let Some((from, until, offset)) = self.planted
            && (from..until).contains(&timestamp)
        {
            peg.translation.vector += offset;
        }
        let scene = [
            SceneObject::new(self.block.0.clone(), self.block.1),
            SceneObject::new(self.peg.clone(), peg),
        ];
        FrameSet {
            seq,
            timestamp,
            images: self.renderer.render_all(&self.cameras, &scene, seq),
        }
    }
}

/// The grabber's actions.
pub struct GrabberActions {
    cameras: Box<dyn Cameras>,
    tracker: Late<TrackerEvent, TrackerInput>,
    period: Duration,
    seq: u64,
    times: SharedTimes,
}

impl GrabberActions {
    pub fn new(
        cameras: Box<dyn Cameras>,
        tracker: Late<TrackerEvent, TrackerInput>,
        period: Duration,
        times: SharedTimes,
    ) -> Self {
        GrabberActions {
            cameras,
            tracker,
            period,
            seq: 0,
            times,
        }
    }
}

impl grabber::Actions for GrabberActions {
    type Payload = ();

    fn grab_frames(&mut self, _ctx: &mut Ctx<'_, Event, ()>) -> ActionResult {
        // Frame sets are stamped on the camera grid (the first at zero).
        let timestamp = (self.period * self.seq as u32).as_secs_f64();
        let drawn = Instant::now();
        let set = self.cameras.grab(self.seq, timestamp);
        if let Ok(mut t) = self.times.lock() {
            t.render_us.push(drawn.elapsed().as_secs_f64() * 1e6);
        }
        self.seq += 1;
        self.tracker
            .post(TrackerEvent::Frame, TrackerInput::Frame(Arc::new(set)));
        Ok(())
    }
}
