//! The teleop controller's devices in the workcell: its end of the CAN
//! link on the virtual bus ([`WorkcellIo`]), and the boards that join the
//! rest of the rig.
//!
//! The devices themselves (physics, contact, truth) are the world's
//! (`wiring::world`), on their own timer: teleop only exchanges frames, as
//! on the real rig. The hand ([`HandInput`]) is written by the operator and
//! read by the world; the [`Truth`] is published by the world; the distance
//! to contact the impact control brakes on is the tracker's
//! ([`ContactEstimate`], from the tracked poses), never the truth.

use crate::rig::io::RigIo;
use drivers::can::{BusError, CanLink, Layout, LinkCounters, LinkEvent, VirtualBus, VirtualNode};
use nalgebra::{Isometry3, Vector3, Vector6};
use runtime::board::BoardReader;

/// Where the operator's hand holds the master, and its buttons.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HandInput {
    /// The handle target as an offset from the master's home, in home's axes.
    pub offset: Vector3<f64>,
    pub deadman: bool,
    pub trigger: bool,
    pub reindex: bool,
}

/// The tracker's prediction of the tool's distance to contact below it and
/// its standard deviation (m), from the tracked poses.
pub type ContactEstimate = Option<(f64, f64)>;

/// The simulation's truth after a control cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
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

/// The controller's end of the CAN link on the virtual bus, with the
/// tracker's contact estimate. Like the real rig's link, each exchange reads
/// what the devices answered to the last cycle's sync, then sends this
/// cycle's commands and sync; the world answers on its own timer.
pub struct WorkcellIo {
    bus: VirtualBus,
    link: CanLink<VirtualNode>,
    contact: Option<BoardReader<ContactEstimate>>,
}

impl WorkcellIo {
    /// A node on `bus` speaking `layout`; `leg_mid` is the master's
    /// mid-stroke leg lengths the frames carry extensions from.
    pub fn new(bus: &VirtualBus, layout: Layout, leg_mid: Vector6<f64>) -> Self {
        WorkcellIo {
            bus: bus.clone(),
            link: CanLink::single(bus.attach(), layout, leg_mid),
            contact: None,
        }
    }

    /// Take the distance to contact from the tracker's `contact` board.
    pub fn with_contact(mut self, contact: BoardReader<ContactEstimate>) -> Self {
        self.contact = Some(contact);
        self
    }
}

impl RigIo for WorkcellIo {
    fn exchange(&mut self) -> Vec<LinkEvent> {
        let mut events = self.link.receive(self.time());
        if let Err(e) = self.link.begin_cycle() {
            events.push(LinkEvent::Bus(BusError::Io(e.to_string())));
        }
        events
    }

    fn master(&mut self) -> &mut dyn drivers::MasterDevice {
        &mut self.link.master
    }

    fn slave(&mut self) -> &mut dyn drivers::SlaveDevice {
        &mut self.link.slave
    }

    fn sensor(&mut self) -> &mut dyn drivers::ForceTorqueSensor {
        &mut self.link.sensor
    }

    /// The bus clock: the world's time, advanced as its physics steps.
    fn time(&self) -> f64 {
        self.bus.now()
    }

    fn distance_to_contact(&self) -> Option<(f64, f64)> {
        self.contact.as_ref().and_then(|c| c.get())
    }

    fn link_counters(&self) -> LinkCounters {
        self.link.counters()
    }

    fn take_can_log(&mut self) -> Vec<drivers::can::candump::LogEntry> {
        self.bus.take_log()
    }
}
