//! The boards between the simulated world and the rest of the rig, and the
//! teleop controller's end of the virtual CAN bus ([`WorkcellIo`]).
//!
//! The devices themselves (physics, contact, truth) are the world's
//! (`wiring::world`), on their own timer: teleop only exchanges frames, as
//! on the real rig. The hand ([`HandInput`]) is written by the operator and
//! read by the world; the [`Truth`] is published by the world and read by
//! the cameras and the run's measurements; the distance to contact the
//! impact control brakes on is the tracker's
//! (`crate::teleop::io::ContactEstimate`, from the tracked poses), never the
//! truth.

use crate::teleop::io::RigIo;
use crate::world::devices::DriverPanics;
use drivers::can::{BusError, CanLink, Layout, LinkEvent, VirtualBus, VirtualNode};
use nalgebra::{Isometry3, UnitQuaternion, Vector3, Vector6};

/// Where the operator's hand holds the master, and its buttons.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HandInput {
    /// The handle target as an offset from the master's home, in home's axes.
    pub offset: Vector3<f64>,
    /// The handle target's orientation relative to home's (the hand turns
    /// the handle to correct what it sees of the peg's orientation).
    pub rotation: UnitQuaternion<f64>,
    pub deadman: bool,
    pub trigger: bool,
    pub reindex: bool,
}

impl Default for HandInput {
    /// At home, no button pressed.
    fn default() -> Self {
        HandInput {
            offset: Vector3::zeros(),
            rotation: UnitQuaternion::identity(),
            deadman: false,
            trigger: false,
            reindex: false,
        }
    }
}

/// The simulation's truth after a control cycle.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Truth {
    /// Simulated time (s).
    pub t: f64,
    /// The peg's pose.
    pub peg: Isometry3<f64>,
    /// Contact force on the peg (world axes, N).
    pub contact: Vector3<f64>,
    /// Largest contact force so far (N).
    pub peak_contact: f64,
    /// The slave arm's joint angles (rad), for drawing the arm.
    pub q: kinematics::Joints,
}

/// The controller's end of the CAN link on the virtual bus. Like the real
/// rig's link, each exchange reads what the devices answered to the last
/// cycle's sync, then sends this cycle's commands and sync; the world
/// answers on its own timer.
pub struct WorkcellIo {
    bus: VirtualBus,
    link: CanLink<VirtualNode>,
    panics: DriverPanics,
}

impl WorkcellIo {
    /// A node on `bus` speaking `layout`; `leg_mid` is the master's
    /// mid-stroke leg lengths the frames carry extensions from.
    pub fn new(bus: &VirtualBus, layout: Layout, leg_mid: Vector6<f64>) -> Self {
        WorkcellIo {
            bus: bus.clone(),
            link: CanLink::single(bus.attach(), layout, leg_mid),
            panics: DriverPanics::default(),
        }
    }

    /// Count the link silent after `cycles` without a frame (the
    /// controller's own silence limit, when the world runs elsewhere).
    pub fn with_silence_limit(mut self, cycles: u32) -> Self {
        self.link = self.link.with_silence_limit(cycles);
        self
    }

    /// Panic in the exchange at these times (injected faults).
    pub fn with_panics(mut self, panics: DriverPanics) -> Self {
        self.panics = panics;
        self
    }

    /// The controller's node on the bus (for the link accounting).
    pub fn node(&mut self) -> usize {
        self.link.bus_mut(0).index()
    }
}

impl RigIo for WorkcellIo {
    fn exchange(&mut self) -> Vec<LinkEvent> {
        self.panics.check(self.time());
        let mut events = self.link.receive(self.time());
        if let Err(e) = self.link.begin_cycle() {
            events.push(LinkEvent::Bus(BusError::Io(e.to_string())));
        }
        events
    }

    /// The bus clock: the world's time, advanced as its physics steps.
    fn time(&self) -> f64 {
        self.bus.now()
    }
    crate::rig_devices_on_link!(link);
}
