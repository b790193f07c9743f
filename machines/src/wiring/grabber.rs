//! The frame grabber: `fsm/grabber.fsm` on its own camera-rate timer. Each
//! `Grab` takes one synchronised image per camera and posts it to the
//! tracker as a `Frame`.
//!
//! In simulation the images are rendered from the world's truth board (the
//! only place the grabber sees the truth: as a camera sees the scene); on
//! the rig a camera source fills the same slot ([`Sourced`]: a recorded
//! image sequence, or the v4l cameras with the `v4l` feature). A source
//! that fails or ends stops the grabber, and the tracker is told its
//! cameras are gone (`Camera-Lost`).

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
    /// `timestamp` (s); an error when the cameras can give no more.
    fn grab(&mut self, seq: u64, timestamp: f64) -> Result<FrameSet, String>;
}

/// Where the grabber's images come from.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum CameraSlot {
    /// Rendered from the simulated world's truth.
    #[default]
    Rendered,
    /// A recorded image sequence (`DIR/cam0`, `DIR/cam1`, ...: the layout
    /// `rig track --images` reads), one frame set per camera period.
    Images(std::path::PathBuf),
    /// V4L2 cameras, one device per camera (feature `v4l`).
    V4l(Vec<std::path::PathBuf>),
}

impl CameraSlot {
    /// `render`, `images:DIR` or `v4l:DEVICE[,DEVICE...]`.
    pub fn parse(text: &str) -> Result<CameraSlot, String> {
        match text.split_once(':') {
            None if text == "render" => Ok(CameraSlot::Rendered),
            Some(("images", dir)) if !dir.is_empty() => Ok(CameraSlot::Images(dir.into())),
            Some(("v4l", devices)) if !devices.is_empty() => Ok(CameraSlot::V4l(
                devices.split(',').map(std::path::PathBuf::from).collect(),
            )),
            _ => Err(format!(
                "`{text}` is not a camera source: render, images:DIR or v4l:DEVICE[,DEVICE...]"
            )),
        }
    }

    /// The source for a rig of `cameras` cameras of `width` x `height`
    /// (`None`: render them).
    pub fn open(
        &self,
        cameras: usize,
        width: u32,
        height: u32,
        period: Duration,
    ) -> Result<Option<Sourced>, String> {
        let source: Box<dyn vision::source::FrameSource + Send> = match self {
            CameraSlot::Rendered => return Ok(None),
            CameraSlot::Images(dir) => Box::new(
                vision::source::sequence::ImageSequence::open(dir)
                    .map_err(|e| e.to_string())?
                    .with_frame_rate(1.0 / period.as_secs_f64()),
            ),
            #[cfg(feature = "v4l")]
            CameraSlot::V4l(devices) => Box::new(
                vision::source::v4l::V4lSource::open(&vision::source::v4l::V4lConfig {
                    layout: vision::source::v4l::V4lLayout::Devices(devices.clone()),
                    width,
                    height,
                    buffers: 4,
                })
                .map_err(|e| e.to_string())?,
            ),
            #[cfg(not(feature = "v4l"))]
            CameraSlot::V4l(_) => {
                return Err("v4l cameras need the rig built with `--features v4l`".to_string());
            }
        };
        Sourced::new(source, cameras, width, height).map(Some)
    }
}

/// A camera source in the grabber's slot: each grab takes the source's
/// next frame set, checked against the rig's cameras.
pub struct Sourced {
    source: Box<dyn vision::source::FrameSource + Send>,
    size: (u32, u32),
    taken: u64,
}

impl Sourced {
    /// `source`, which must give `cameras` images of `width` x `height`.
    pub fn new(
        source: Box<dyn vision::source::FrameSource + Send>,
        cameras: usize,
        width: u32,
        height: u32,
    ) -> Result<Sourced, String> {
        if source.camera_count() != cameras {
            return Err(format!(
                "the camera source has {} cameras; the rig's camera file has {cameras}",
                source.camera_count()
            ));
        }
        Ok(Sourced {
            source,
            size: (width, height),
            taken: 0,
        })
    }
}

impl Cameras for Sourced {
    fn grab(&mut self, _seq: u64, _timestamp: f64) -> Result<FrameSet, String> {
        let set = self
            .source
            .next_frame()
            .map_err(|e| format!("camera source: {e}"))?
            .ok_or_else(|| format!("the camera source ended after {} frame sets", self.taken))?;
        if let Some((c, image)) = set
            .images
            .iter()
            .enumerate()
            .find(|(_, i)| i.dimensions() != self.size)
        {
            return Err(format!(
                "camera {c}'s image is {}x{}; the rig's camera file says {}x{}",
                image.width(),
                image.height(),
                self.size.0,
                self.size.1
            ));
        }
        self.taken += 1;
        Ok(set)
    }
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

    /// The pose `plan` plants, if any, drawn along the world's x axis
    /// (across the cameras' views).
    pub fn planted_by(self, plan: &crate::faults::FaultPlan) -> Self {
        match plan.planted() {
            Some((from, until, m)) => self.plant(from, until, nalgebra::Vector3::new(m, 0.0, 0.0)),
            None => self,
        }
    }

    /// Draw the peg `offset` off its true place from `from_s` until `until_s`.
    pub fn plant(mut self, from_s: f64, until_s: f64, offset: nalgebra::Vector3<f64>) -> Self {
        self.planted = Some((from_s, until_s, offset));
        self
    }
}

impl Cameras for Rendered {
    fn grab(&mut self, seq: u64, timestamp: f64) -> Result<FrameSet, String> {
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
        Ok(FrameSet {
            seq,
            timestamp,
            images: self.renderer.render_all(&self.cameras, &scene, seq),
        })
    }
}

/// The grabber's actions.
pub struct GrabberActions {
    cameras: Box<dyn Cameras>,
    tracker: Late<TrackerEvent, TrackerInput>,
    period: Duration,
    seq: u64,
    times: SharedTimes,
    /// Why the source stopped, once it has.
    failure: Option<String>,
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
            failure: None,
        }
    }
}

impl grabber::Actions for GrabberActions {
    type Payload = ();

    fn tell_tracker_camera_lost(&mut self, _ctx: &mut Ctx<'_, Event, ()>) -> ActionResult {
        if let Some(e) = &self.failure {
            tracing::warn!("grabber: {e}; the tracker is told its cameras are gone");
        }
        self.tracker
            .post(TrackerEvent::CameraLost, TrackerInput::None);
        Ok(())
    }

    fn grab_frames(&mut self, ctx: &mut Ctx<'_, Event, ()>) -> ActionResult {
        // Frame sets are stamped on the camera grid (the first at zero).
        let timestamp = (self.period * self.seq as u32).as_secs_f64();
        let drawn = Instant::now();
        let set = match self.cameras.grab(self.seq, timestamp) {
            Ok(set) => set,
            Err(e) => {
                self.failure = Some(e);
                ctx.raise(Event::SourceFailed);
                return Ok(());
            }
        };
        if let Ok(mut t) = self.times.lock() {
            t.render_us.push(drawn.elapsed().as_secs_f64() * 1e6);
        }
        self.seq += 1;
        self.tracker
            .post(TrackerEvent::Frame, TrackerInput::Frame(Arc::new(set)));
        Ok(())
    }
}
