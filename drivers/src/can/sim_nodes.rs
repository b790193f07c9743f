//! The simulated rig's devices as nodes on a virtual CAN bus.
//!
//! [`SimCanDevices`] wraps a [`SimRig`]: each cycle it takes the commands the
//! controller sent, steps the physics, and sends the master's, the slave's and
//! the sensor's readings as frames of the map. The controller talks to them
//! through [`super::devices::CanLink`], exactly as it would to the real rig.
//! A device the rig marks silent sends nothing, as an unplugged node would;
//! [`SimCanDevices::faults`] makes the nodes misbehave in other ways (see
//! [`crate::faults::NodeFaults`]).

use super::bus::{CanBus, VirtualNode};
use super::link::{LinkEvent, LinkMonitor};
use super::map::{Buttons, Layout, Message, Segment, encode, segment};
use crate::devices::{ForceTorqueSensor, MasterDevice, SlaveDevice};
use crate::faults::{NodeFaults, PAST_LIMIT_RAD};
use crate::sim::SimRig;
use nalgebra::Vector6;

/// The simulated master, slave and sensor on one or two virtual buses.
pub struct SimCanDevices {
    pub rig: SimRig,
    nodes: Vec<VirtualNode>,
    layout: Layout,
    monitor: LinkMonitor,
    leg_mid: Vector6<f64>,
    seq: u8,
    /// Frames the devices could not encode (a value out of the map's range).
    pub encode_errors: u64,
    /// Buttons the master reports instead of the operator script's (a test
    /// hook: release the deadman, press the trigger).
    pub buttons_override: Option<crate::devices::Buttons>,
    /// Injected misbehaviour of the nodes.
    pub faults: NodeFaults,
    /// The wrench a stuck sensor repeats (force, torque).
    stuck: Option<([f64; 3], [f64; 3])>,
}

impl SimCanDevices {
    /// `nodes`: one node on the single bus, or `[master bus node, slave bus node]`.
    pub fn new(
        rig: SimRig,
        nodes: Vec<VirtualNode>,
        layout: Layout,
        leg_mid: Vector6<f64>,
    ) -> Self {
        SimCanDevices {
            rig,
            nodes,
            layout,
            // The devices do not insist on commands: the controller may hold.
            monitor: LinkMonitor::new(&[]),
            leg_mid,
            seq: 0,
            encode_errors: 0,
            buttons_override: None,
            faults: NodeFaults::default(),
            stuck: None,
        }
    }

    /// Apply the controller's commands, step the physics one cycle, publish.
    pub fn step(&mut self) -> Vec<LinkEvent> {
        let mut events = Vec::new();
        for node in &mut self.nodes {
            let polled = self.monitor.poll(node);
            events.extend(polled.events);
            for m in polled.messages {
                match m {
                    Message::MasterCommand { forces } => {
                        let _ = self
                            .rig
                            .master
                            .command_efforts(&Vector6::from_column_slice(&forces));
                    }
                    Message::SlaveCommand { joints, enable } if enable => {
                        let _ = self
                            .rig
                            .slave
                            .command_joints(&Vector6::from_column_slice(&joints));
                    }
                    _ => {}
                }
            }
        }
        events.extend(self.monitor.end_cycle());
        self.rig.step();
        let t = self.rig.time();
        for node in &self.nodes {
            node.bus().advance_to(t);
        }
        self.publish();
        events
    }

    fn send(&mut self, msg: &Message) {
        let Ok(frames) = encode(msg, self.layout) else {
            self.encode_errors += 1;
            return;
        };
        for frame in frames {
            let i = match (self.nodes.len(), segment(frame.id())) {
                (2, Some(Segment::Slave)) => 1,
                _ => 0,
            };
            // A full queue on a virtual bus cannot happen; a lost frame is the
            // bus's business (loss injection), not an error here.
            let _ = self.nodes[i].send(&frame);
        }
    }

    /// Send the devices' latest samples as frames (what [`Self::step`] does
    /// after the physics; on its own, the samples a rig has before its
    /// first cycle).
    pub fn publish(&mut self) {
        self.seq = self.seq.wrapping_add(1);
        let faults = self.rig.faults;
        if !faults.master_silent
            && let Ok(r) = self.rig.master.read()
        {
            let ext = r.legs - self.leg_mid;
            let mut b = self.buttons_override.unwrap_or(r.buttons);
            if self.faults.deadman_released {
                b.deadman = false;
            }
            let msg = Message::MasterReading {
                legs: [ext[0], ext[1], ext[2], ext[3], ext[4], ext[5]],
                buttons: Buttons {
                    deadman: b.deadman,
                    trigger: b.trigger,
                    reindex: b.reindex,
                },
                seq: self.seq & 0x3F,
            };
            self.send(&msg);
        }
        if !faults.slave_silent
            && let Ok(r) = self.rig.slave.read()
        {
            let mut q = r.joints;
            if let Some(j) = self.faults.joint_past_limit.filter(|&j| j < 6) {
                let stop = self.rig.slave.arm.puma.limits.max[j] + PAST_LIMIT_RAD;
                q[j] = q[j].max(stop);
            }
            self.send(&Message::SlaveFeedback {
                joints: [q[0], q[1], q[2], q[3], q[4], q[5]],
                fault: false,
            });
        }
        if !faults.sensor_silent
            && let Ok(r) = self.rig.sensor.read()
        {
            let now = (
                [r.force.x, r.force.y, r.force.z],
                [r.torque.x, r.torque.y, r.torque.z],
            );
            let (mut force, torque) = if self.faults.sensor_stuck {
                *self.stuck.get_or_insert(now)
            } else {
                self.stuck = None;
                now
            };
            force[2] += self.faults.sensor_spike_n;
            self.send(&Message::Wrench {
                force,
                torque,
                seq: self.seq,
                saturated: false,
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::bus::{Faults, VirtualBus};
    use super::super::devices::CanLink;
    use super::*;
    use crate::SilenceMonitor;
    use crate::sim::RigConfig;

    fn rig_on(bus: &VirtualBus, layout: Layout) -> (CanLink<VirtualNode>, SimCanDevices) {
        let rig = SimRig::new(RigConfig::default());
        let leg_mid = rig.master.arm.legs();
        let link = CanLink::single(bus.attach(), layout, leg_mid);
        let devices = SimCanDevices::new(rig, vec![bus.attach()], layout, leg_mid);
        (link, devices)
    }

    fn cycle(link: &mut CanLink<VirtualNode>, devices: &mut SimCanDevices) -> Vec<LinkEvent> {
        link.begin_cycle().unwrap();
        devices.step();
        link.receive(devices.rig.time())
    }

    #[test]
    fn readings_over_the_bus_match_the_direct_devices() {
        for layout in [Layout::Classic, Layout::Fd] {
            let bus = VirtualBus::new(5);
            let (mut link, mut devices) = rig_on(&bus, layout);
            for _ in 0..50 {
                assert!(cycle(&mut link, &mut devices).is_empty());
                let direct = devices.rig.slave.read().unwrap();
                let over_can = link.slave.read().unwrap();
                assert!(
                    (direct.joints - over_can.joints).amax() < 5e-6,
                    "{layout:?}"
                );
                let (d, c) = (
                    devices.rig.sensor.read().unwrap(),
                    link.sensor.read().unwrap(),
                );
                assert!((d.force - c.force).amax() < 0.01);
                let (d, c) = (
                    devices.rig.master.read().unwrap(),
                    link.master.read().unwrap(),
                );
                assert!((d.legs - c.legs).amax() < 2e-6);
            }
        }
    }

    #[test]
    fn commands_reach_the_simulated_slave() {
        let bus = VirtualBus::new(5);
        let (mut link, mut devices) = rig_on(&bus, Layout::Classic);
        cycle(&mut link, &mut devices);
        let mut target = link.slave.read().unwrap().joints;
        target[0] += 0.05;
        link.slave.command_joints(&target).unwrap();
        cycle(&mut link, &mut devices);
        assert!((devices.rig.slave.arm.command[0] - target[0]).abs() < 5e-6);
    }

    #[test]
    fn a_silent_device_is_seen_within_three_cycles() {
        let bus = VirtualBus::new(5);
        let (mut link, mut devices) = rig_on(&bus, Layout::Fd);
        cycle(&mut link, &mut devices);
        let mut monitor = SilenceMonitor::default();
        monitor.observe(Some(link.slave.read().unwrap().stamp.seq));
        devices.rig.faults.slave_silent = true;
        let mut missing = 0;
        for _ in 0..3 {
            let events = cycle(&mut link, &mut devices);
            missing += events
                .iter()
                .filter(|e| matches!(e, LinkEvent::Missing(crate::can::Kind::SlaveFeedback)))
                .count();
            monitor.observe(Some(link.slave.read().unwrap().stamp.seq));
        }
        assert_eq!(missing, 3);
        assert_eq!(monitor.silent_cycles, 3);
    }

    #[test]
    fn a_silent_bus_is_reported_on_the_third_cycle() {
        let bus = VirtualBus::new(5);
        let (mut link, mut devices) = rig_on(&bus, Layout::Classic);
        cycle(&mut link, &mut devices);
        devices.rig.faults = crate::sim::SimFaults {
            master_silent: true,
            slave_silent: true,
            sensor_silent: true,
        };
        let silent_at = (1..=5).find(|_| {
            cycle(&mut link, &mut devices)
                .iter()
                .any(|e| matches!(e, LinkEvent::Silent { .. }))
        });
        assert_eq!(silent_at, Some(3));
    }

    #[test]
    fn loss_injection_produces_counted_missing_messages() {
        let bus = VirtualBus::new(9);
        let (mut link, mut devices) = rig_on(&bus, Layout::Classic);
        bus.set_faults(Faults {
            loss: 0.2,
            ..Faults::default()
        });
        for _ in 0..200 {
            cycle(&mut link, &mut devices);
        }
        let c = link.counters();
        assert!(c.missing > 50, "{c:?}");
        let (sent, lost) = bus.counts();
        assert!(lost > 0 && lost < sent);
    }

    #[test]
    fn node_faults_reach_the_controller_as_the_real_faults_would() {
        let bus = VirtualBus::new(5);
        let (mut link, mut devices) = rig_on(&bus, Layout::Fd);
        devices.buttons_override = Some(crate::Buttons {
            deadman: true,
            ..Default::default()
        });
        cycle(&mut link, &mut devices);
        assert!(link.master.read().unwrap().buttons.deadman);
        let before = link.sensor.read().unwrap();

        devices.faults.sensor_stuck = true;
        devices.faults.deadman_released = true;
        cycle(&mut link, &mut devices);
        let stuck = link.sensor.read().unwrap();
        for _ in 0..5 {
            cycle(&mut link, &mut devices);
        }
        let later = link.sensor.read().unwrap();
        assert_ne!(stuck.force, before.force, "the noise moves a live sensor");
        assert_eq!(later.force, stuck.force, "a stuck sensor repeats itself");
        assert!(later.stamp.seq > stuck.stamp.seq, "but is not silent");
        assert!(!link.master.read().unwrap().buttons.deadman);

        devices.faults = NodeFaults {
            sensor_spike_n: 200.0,
            joint_past_limit: Some(2),
            ..NodeFaults::default()
        };
        cycle(&mut link, &mut devices);
        let spiked = link.sensor.read().unwrap();
        assert!(
            (spiked.force.z - later.force.z - 200.0).abs() < 1.0,
            "{spiked:?}"
        );
        let q = link.slave.read().unwrap().joints;
        let limits = devices.rig.slave.arm.puma.limits;
        assert!(q[2] > limits.max[2], "{q:?}");
        assert!(limits.check(&q).is_err());
    }

    #[test]
    fn two_classic_buses_carry_the_split_map() {
        let (master_bus, slave_bus) = (VirtualBus::new(1), VirtualBus::new(2));
        let rig = SimRig::new(RigConfig::default());
        let leg_mid = rig.master.arm.legs();
        let mut link = CanLink::split(
            master_bus.attach(),
            slave_bus.attach(),
            Layout::Classic,
            leg_mid,
        );
        let mut devices = SimCanDevices::new(
            rig,
            vec![master_bus.attach(), slave_bus.attach()],
            Layout::Classic,
            leg_mid,
        );
        master_bus.start_log("can0");
        slave_bus.start_log("can1");
        for _ in 0..10 {
            assert!(cycle(&mut link, &mut devices).is_empty());
        }
        let m = master_bus.take_log();
        let s = slave_bus.take_log();
        assert!(
            m.iter()
                .all(|e| segment(e.frame.id()) != Some(Segment::Slave))
        );
        assert!(
            s.iter()
                .all(|e| segment(e.frame.id()) != Some(Segment::Master))
        );
        assert!(!m.is_empty() && !s.is_empty());
    }
}
