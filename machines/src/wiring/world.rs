//! The simulated world: `fsm/world.fsm` on its own 1 kHz timer. Each
//! `Step` takes the commands the teleop controller sent over CAN, steps the
//! physics (arms, contact), answers with the devices' readings as frames and
//! publishes the [`Truth`] on its board.
//!
//! The operator's hand reaches the world through the hand board: the hand
//! holds the master, so it is physics too. Truth leaves the world only on
//! the truth board (the grabber renders it, the run measures against it);
//! the teleop controller only exchanges frames with the devices.

use crate::world::devices::FaultSchedule;
use crate::world::io::{HandInput, Truth};
use drivers::Buttons;
use drivers::can::{SimCanDevices, VirtualBus};
use drivers::sim::OperatorScript;
use nalgebra::Isometry3;
use runtime::board::{BoardReader, BoardWriter};
use runtime::machine::{ActionResult, Ctx};

fsm_macros::machine!("fsm/world.fsm");

pub use self::world::{Event, Machine, State};

/// The world's actions: the simulated devices on their CAN nodes, the
/// hand in, the truth out.
pub struct WorldActions {
    devices: SimCanDevices,
    /// The bus the devices' nodes are on (the faults injected into it).
    bus: VirtualBus,
    faults: FaultSchedule,
    hand: BoardReader<HandInput>,
    hand_version: u64,
    truth: BoardWriter<Truth>,
    tool_to_peg: Isometry3<f64>,
    peak_contact: f64,
}

impl WorldActions {
    /// The master starts at home with the deadman released; the peg's frame
    /// is the tool's times `tool_to_peg`. The truth board holds the start.
    /// The devices' nodes are on `bus`.
    pub fn new(
        devices: SimCanDevices,
        bus: &VirtualBus,
        hand: BoardReader<HandInput>,
        truth: BoardWriter<Truth>,
        tool_to_peg: Isometry3<f64>,
    ) -> Self {
        let mut world = WorldActions {
            devices,
            bus: bus.clone(),
            faults: FaultSchedule::default(),
            hand,
            hand_version: 0,
            truth,
            tool_to_peg,
            peak_contact: 0.0,
        };
        world.put_hand(&HandInput::default());
        world.publish_truth();
        world
    }

    /// Inject `faults` into the devices and their bus as the world's clock
    /// reaches them.
    pub fn with_faults(mut self, faults: FaultSchedule) -> Self {
        self.faults = faults;
        self
    }

    /// The simulated devices (their physics included).
    pub fn devices(&self) -> &SimCanDevices {
        &self.devices
    }

    /// One cycle: the latest hand, the controller's commands, the physics,
    /// the readings back on the bus, the truth on its board.
    pub fn step(&mut self) {
        if let Some(hand) = self.hand.newer_than(self.hand_version) {
            self.hand_version = hand.version;
            self.put_hand(&hand.value);
        }
        // The faults starting by the end of this step shape its readings.
        let end = self.devices.rig.time() + 1.0 / self.devices.rig.sample_rate_hz;
        self.faults.apply_due(end, &self.bus, &mut self.devices);
        // The devices accept whatever arrives; the controller counts faults.
        let _ = self.devices.step();
        self.publish_truth();
    }

    /// The hand holds the handle at home * (`offset`, `rotation`) from now on.
    fn put_hand(&mut self, hand: &HandInput) {
        self.devices.rig.operator = OperatorScript::HoldAt {
            pose: Isometry3::from_parts(hand.offset.into(), hand.rotation),
        };
        self.devices.buttons_override = Some(Buttons {
            deadman: hand.deadman,
            trigger: hand.trigger,
            reindex: hand.reindex,
        });
    }

    fn publish_truth(&mut self) {
        let sim = &self.devices.rig;
        let peg = sim.slave.arm.puma.forward(&sim.slave.arm.q) * self.tool_to_peg;
        let contact = sim.contact_force;
        self.peak_contact = self.peak_contact.max(contact.norm());
        self.truth.publish(Truth {
            t: sim.time(),
            peg,
            contact,
            peak_contact: self.peak_contact,
            q: sim.slave.arm.q,
        });
    }
}

impl world::Actions for WorldActions {
    type Payload = ();

    fn step_world(&mut self, _ctx: &mut Ctx<'_, Event, ()>) -> ActionResult {
        self.step();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::io::WorkcellIo;
    use drivers::can::{Layout, VirtualBus};
    use drivers::sim::{RigConfig, SimRig};
    use nalgebra::Vector3;

    fn truth0() -> Truth {
        Truth {
            t: 0.0,
            peg: Isometry3::identity(),
            contact: Vector3::zeros(),
            peak_contact: 0.0,
            q: kinematics::Joints::zeros(),
        }
    }

    #[test]
    fn the_hand_moves_the_master_the_truth_follows_and_the_readings_reach_teleop() {
        use crate::teleop::io::RigIo;
        let config = RigConfig::default();
        let home = config.master.home();
        let bus = VirtualBus::new(1);
        let rig = SimRig::new(config);
        let leg_mid = rig.master.arm.legs();
        let devices = SimCanDevices::new(rig, vec![bus.attach()], Layout::Fd, leg_mid);
        let mut teleop = WorkcellIo::new(&bus, Layout::Fd, leg_mid);
        let (mut hand_out, hand_in) = runtime::board(HandInput::default());
        let (truth_out, truth_in) = runtime::board(truth0());
        let mut world = WorldActions::new(devices, &bus, hand_in, truth_out, Isometry3::identity());
        assert_eq!(truth_in.get().t, 0.0);
        hand_out.publish(HandInput {
            offset: Vector3::new(0.01, 0.0, 0.0),
            deadman: true,
            ..HandInput::default()
        });
        // Teleop first, then the world, as the wiring orders them.
        for _ in 0..500 {
            teleop.exchange();
            world.step();
        }
        let sim = &world.devices().rig;
        let moved = sim.master.arm.pose.translation.vector - home.translation.vector;
        assert!((moved.x - 0.01).abs() < 1e-3, "{moved:?}");
        assert!((truth_in.get().t - 0.5).abs() < 1e-9);
        teleop.exchange();
        assert!(teleop.master().read().unwrap().buttons.deadman);
        assert!(
            (teleop.time() - 0.5).abs() < 1e-9,
            "the bus clock is the world's"
        );
    }
}
