//! The teleop controller's devices in the workcell: the simulated rig on its
//! virtual CAN bus ([`SimCanRig`]), with the operator's hand put on the
//! master and the simulation's truth published for the cameras and the
//! report.
//!
//! Boards connect it to the rest of the rig: it reads the hand
//! ([`HandInput`], written by the operator) at the start of each control
//! cycle and publishes the [`Truth`] after the physics has stepped; the
//! distance to contact the impact control brakes on is the tracker's
//! (`crate::teleop::io::ContactEstimate`, from the tracked poses), never
//! the truth.

use crate::teleop::io::RigIo;
use crate::world::devices::SimCanRig;
use drivers::Buttons;
use drivers::can::{LinkCounters, LinkEvent};
use drivers::sim::OperatorScript;
use nalgebra::{Isometry3, Vector3};
use runtime::board::{BoardReader, BoardWriter};

/// Where the operator's hand holds the master, and its buttons.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HandInput {
    /// The handle target as an offset from the master's home, in home's axes.
    pub offset: Vector3<f64>,
    pub deadman: bool,
    pub trigger: bool,
    pub reindex: bool,
}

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

/// [`SimCanRig`] with the hand and truth boards.
pub struct WorkcellIo {
    pub rig: SimCanRig,
    hand: BoardReader<HandInput>,
    hand_version: u64,
    truth: BoardWriter<Truth>,
    tool_to_peg: Isometry3<f64>,
    peak_contact: f64,
}

impl WorkcellIo {
    /// The master starts at home with the deadman released; the peg's
    /// frame is the tool's times `tool_to_peg`.
    pub fn new(
        rig: SimCanRig,
        hand: BoardReader<HandInput>,
        truth: BoardWriter<Truth>,
        tool_to_peg: Isometry3<f64>,
    ) -> Self {
        let mut io = WorkcellIo {
            rig,
            hand,
            hand_version: 0,
            truth,
            tool_to_peg,
            peak_contact: 0.0,
        };
        io.put_hand(&HandInput::default());
        io.publish_truth();
        io
    }

    /// The hand aims for home + `offset` from now on: a reach that has
    /// already ended at `offset`.
    fn put_hand(&mut self, hand: &HandInput) {
        let devices = &mut self.rig.devices;
        devices.rig.operator = OperatorScript::ReachAndStop {
            to: hand.offset,
            start_s: -1.0,
            duration_s: 1e-3,
        };
        devices.buttons_override = Some(Buttons {
            deadman: hand.deadman,
            trigger: hand.trigger,
            reindex: hand.reindex,
        });
    }

    fn publish_truth(&mut self) {
        let sim = &self.rig.devices.rig;
        let peg = sim.slave.arm.puma.forward(&sim.slave.arm.q) * self.tool_to_peg;
        let contact = sim.contact_force;
        self.peak_contact = self.peak_contact.max(contact.norm());
        let truth = Truth {
            t: sim.time(),
            peg,
            contact,
            peak_contact: self.peak_contact,
            q: sim.slave.arm.q,
        };
        self.truth.publish(truth);
    }
}

impl RigIo for WorkcellIo {
    fn exchange(&mut self) -> Vec<LinkEvent> {
        if let Some(hand) = self.hand.newer_than(self.hand_version) {
            self.hand_version = hand.version;
            self.put_hand(&hand.value);
        }
        let events = self.rig.exchange();
        self.publish_truth();
        events
    }

    fn master(&mut self) -> &mut dyn drivers::MasterDevice {
        self.rig.master()
    }

    fn slave(&mut self) -> &mut dyn drivers::SlaveDevice {
        self.rig.slave()
    }

    fn sensor(&mut self) -> &mut dyn drivers::ForceTorqueSensor {
        self.rig.sensor()
    }

    fn time(&self) -> f64 {
        self.rig.time()
    }

    fn link_counters(&self) -> LinkCounters {
        self.rig.link_counters()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use drivers::can::Layout;
    use drivers::sim::RigConfig;

    #[test]
    fn the_hand_moves_the_master_and_the_truth_follows_the_physics() {
        let config = RigConfig::default();
        let home = config.master.home();
        let (mut hand_out, hand_in) = runtime::board(HandInput::default());
        let (truth_out, truth_in) = runtime::board(Truth {
            t: 0.0,
            peg: Isometry3::identity(),
            contact: Vector3::zeros(),
            peak_contact: 0.0,
            q: kinematics::Joints::zeros(),
        });
        let mut io = WorkcellIo::new(
            SimCanRig::new(config, Layout::Fd),
            hand_in,
            truth_out,
            Isometry3::identity(),
        );
        assert_eq!(truth_in.get().t, 0.0);
        hand_out.publish(HandInput {
            offset: Vector3::new(0.01, 0.0, 0.0),
            deadman: true,
            ..HandInput::default()
        });
        for _ in 0..500 {
            io.exchange();
        }
        let sim = &io.rig.devices.rig;
        let moved = sim.master.arm.pose.translation.vector - home.translation.vector;
        assert!((moved.x - 0.01).abs() < 1e-3, "{moved:?}");
        assert!((truth_in.get().t - 0.5).abs() < 1e-9);
        assert!(io.master().read().unwrap().buttons.deadman);
    }
}
