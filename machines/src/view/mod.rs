//! The virtual view controller: `fsm/view.fsm` compiled by `machine!`, and its
//! actions, thin glue over `view::viewpoint` (the two viewpoints and the
//! master-to-camera mappings), `view::display_filter::PoseFilter` (per-object
//! display filtering, 2.5 Hz by default) and the teleop controller (through
//! [`TeleopLink`]). See the `.fsm` file's header for the states and for what a
//! switch requested while moving does.
//!
//! Events carry a typed payload, [`ViewInput`]: the master pose with
//! `Move-Camera` and `Sample-Tick`, the tracker's object poses with
//! `Pose-Update`. Renderers read [`ViewActions::camera_pose`] and
//! [`ViewActions::displayed`], or a [`ViewFrame`] board published on every
//! change ([`ViewActions::with_board`]).

use ::view::display_filter::{DEFAULT_BANDWIDTH_HZ, FilterError, PoseFilter};
use ::view::viewpoint::{CameraMove, MappingConfig, ViewPair};
use nalgebra::Isometry3;
use runtime::board::BoardWriter;
use runtime::machine::{ActionError, ActionResult, Ctx};
use std::collections::BTreeMap;

fsm_macros::machine!("fsm/view.fsm");

pub use self::view::{Event, Machine, State};

type C<'a> = Ctx<'a, Event, ViewInput>;

/// What an event brings to the view controller.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub enum ViewInput {
    /// Nothing (button events, toggles, releases).
    #[default]
    Nothing,
    /// The master's pose (master base frame), with `Move-Camera` and `Sample-Tick`.
    Master(Isometry3<f64>),
    /// Object poses just published by the tracker, with `Pose-Update`.
    Objects(Vec<ObjectPose>),
}

/// One object's measured (or displayed) pose in world coordinates.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ObjectPose {
    pub name: String,
    pub pose: Isometry3<f64>,
}

/// What the view controller tells the teleop controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TeleopMessage {
    /// Stop master-slave interaction: the master steers the camera.
    ReleaseMaster,
    /// Return the master to teleoperation (re-index on the teleop side).
    ReturnMaster,
}

/// The way to the teleop controller (a mailbox in the rig, a log in tests).
pub trait TeleopLink {
    fn send(&mut self, message: TeleopMessage);
}

/// A [`TeleopLink`] that keeps what was sent.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RecordedLink {
    pub sent: Vec<TeleopMessage>,
}

impl TeleopLink for RecordedLink {
    fn send(&mut self, message: TeleopMessage) {
        self.sent.push(message);
    }
}

/// What renderers draw: the current camera and the displayed object poses.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct ViewFrame {
    /// World-from-camera.
    pub camera: Isometry3<f64>,
    pub objects: Vec<ObjectPose>,
    /// The tracker's host is gone: the poses shown are the last ones it
    /// sent, not live (until the next Pose-Update).
    #[serde(default)]
    pub tracker_lost: bool,
}

/// Settings of the view controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewConfig {
    pub mapping: MappingConfig,
    /// Display bandwidth per object (Hz).
    pub display_bandwidth: f64,
    /// The tracker's publication period (s).
    pub tracker_period: f64,
}

impl Default for ViewConfig {
    fn default() -> Self {
        ViewConfig {
            mapping: MappingConfig::default(),
            display_bandwidth: DEFAULT_BANDWIDTH_HZ,
            tracker_period: 1.0 / 25.0,
        }
    }
}

/// The view controller's actions.
pub struct ViewActions<L: TeleopLink> {
    pub link: L,
    pub config: ViewConfig,
    pub views: ViewPair,
    /// Faults recorded by Record-Fault, newest last.
    pub faults: Vec<&'static str>,
    /// How many times the view was sent to the renderers.
    pub views_sent: u64,
    filters: BTreeMap<String, PoseFilter>,
    displayed: BTreeMap<String, Isometry3<f64>>,
    master: Isometry3<f64>,
    moving: Option<CameraMove>,
    last_error: Option<&'static str>,
    board: Option<BoardWriter<ViewFrame>>,
    tracker_lost: bool,
}

impl<L: TeleopLink> ViewActions<L> {
    /// Checks the display filter settings once, here, so no action fails on them.
    pub fn new(link: L, views: ViewPair, config: ViewConfig) -> Result<Self, FilterError> {
        PoseFilter::from_bandwidth(config.display_bandwidth, config.tracker_period)?;
        Ok(ViewActions {
            link,
            config,
            views,
            faults: Vec::new(),
            views_sent: 0,
            filters: BTreeMap::new(),
            displayed: BTreeMap::new(),
            master: Isometry3::identity(),
            moving: None,
            last_error: None,
            board: None,
            tracker_lost: false,
        })
    }

    /// Also publish every change to `board`.
    pub fn with_board(mut self, board: BoardWriter<ViewFrame>) -> Self {
        self.board = Some(board);
        self
    }

    /// World-from-camera pose of the current viewpoint.
    pub fn camera_pose(&self) -> Isometry3<f64> {
        self.views.current().pose()
    }

    /// The filtered object poses, by name.
    pub fn displayed(&self) -> &BTreeMap<String, Isometry3<f64>> {
        &self.displayed
    }

    /// The frame renderers draw now.
    pub fn frame(&self) -> ViewFrame {
        ViewFrame {
            camera: self.camera_pose(),
            objects: self
                .displayed
                .iter()
                .map(|(name, pose)| ObjectPose {
                    name: name.clone(),
                    pose: *pose,
                })
                .collect(),
            tracker_lost: self.tracker_lost,
        }
    }

    fn publish(&mut self) {
        if self.board.is_some() {
            let frame = self.frame();
            if let Some(b) = self.board.as_mut() {
                b.publish(frame);
            }
        }
    }

    fn fail(&mut self, what: &'static str) -> ActionError {
        self.last_error = Some(what);
        ActionError::new(what)
    }

    /// The master pose the event carries, remembered as the latest.
    fn take_master(&mut self, ctx: &C<'_>) -> Option<Isometry3<f64>> {
        match ctx.payload() {
            ViewInput::Master(m) => {
                self.master = *m;
                Some(*m)
            }
            _ => None,
        }
    }
}

impl<L: TeleopLink> self::view::Actions for ViewActions<L> {
    type Payload = ViewInput;

    fn update_object_poses(&mut self, ctx: &mut C<'_>) -> ActionResult {
        let ViewInput::Objects(objects) = ctx.payload() else {
            return Err(self.fail("Pose-Update without object poses"));
        };
        let (b, period) = (self.config.display_bandwidth, self.config.tracker_period);
        for o in objects {
            let filter = self.filters.entry(o.name.clone()).or_insert_with(|| {
                PoseFilter::from_bandwidth(b, period)
                    .unwrap_or_else(|_| PoseFilter::from_tau(0.0, period))
            });
            let shown = filter.step(&o.pose);
            self.displayed.insert(o.name.clone(), shown);
        }
        self.tracker_lost = false;
        self.publish();
        Ok(())
    }

    fn show_tracker_lost(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        self.tracker_lost = true;
        self.publish();
        Ok(())
    }

    fn swap_viewpoints(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        self.views.switch();
        Ok(())
    }

    fn send_view(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        self.views_sent += 1;
        self.publish();
        Ok(())
    }

    fn release_master_from_slave(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        self.link.send(TeleopMessage::ReleaseMaster);
        Ok(())
    }

    fn reset_master_origin(&mut self, ctx: &mut C<'_>) -> ActionResult {
        // Move-Camera carries the master pose; a switch or toggle re-uses the last sample.
        let master = self.take_master(ctx).unwrap_or(self.master);
        self.moving = Some(CameraMove::start(&master, self.views.current()));
        Ok(())
    }

    fn return_master_to_slave(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        self.moving = None;
        self.link.send(TeleopMessage::ReturnMaster);
        Ok(())
    }

    fn sample_master(&mut self, ctx: &mut C<'_>) -> ActionResult {
        match self.take_master(ctx) {
            Some(_) => Ok(()),
            None => Err(self.fail("Sample-Tick without a master pose")),
        }
    }

    fn move_camera_by_position(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        let Some(mv) = self.moving else {
            return Err(self.fail("camera move without an origin"));
        };
        *self.views.current_mut() = mv.position(&self.master, &self.config.mapping);
        Ok(())
    }

    fn move_camera_by_velocity(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        let Some(mv) = self.moving else {
            return Err(self.fail("camera move without an origin"));
        };
        let now = *self.views.current();
        *self.views.current_mut() = mv.velocity(&now, &self.master, &self.config.mapping);
        Ok(())
    }

    fn record_fault(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        let what = self.last_error.take().unwrap_or("exception");
        self.faults.push(what);
        Ok(())
    }
}
