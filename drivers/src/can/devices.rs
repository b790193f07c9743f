//! The device traits over CAN, on the controller's side of the bus.
//!
//! A [`CanLink`] owns the controller's bus interface(s) and runs the cycle of
//! `docs/CAN.md`: [`CanLink::begin_cycle`] sends the sync and the commands
//! buffered during the previous cycle; the devices answer; [`CanLink::receive`]
//! decodes their frames, keeps the latest reading of each device, and reports
//! every fault as a counted [`LinkEvent`] (missing messages, rejected frames,
//! bus errors, a silent link). Its fields [`CanLink::master`],
//! [`CanLink::slave`] and [`CanLink::sensor`] implement the device traits, so
//! the teleop code is the same over CAN as over the direct simulated devices.
//!
//! Readings are stamped with a per-device sequence number that advances only
//! when a new message arrives: a device that goes quiet keeps returning its
//! last reading with the same number, which [`crate::SilenceMonitor`] counts.

use super::bus::CanBus;
use super::link::{LinkCounters, LinkEvent, LinkMonitor};
use super::map::{self, Kind, Layout, Message, Segment, encode, segment};
use crate::devices::{
    Buttons, DeviceError, DeviceKind, ForceTorqueSensor, MasterDevice, MasterReading, SlaveDevice,
    SlaveFeedback, Stamp, WrenchReading,
};
use nalgebra::{Vector3, Vector6};

fn six(v: &Vector6<f64>) -> [f64; 6] {
    [v[0], v[1], v[2], v[3], v[4], v[5]]
}

fn transport(device: DeviceKind, e: impl std::fmt::Display) -> DeviceError {
    DeviceError::Transport {
        device,
        message: e.to_string(),
    }
}

/// The master, as the controller sees it over CAN.
#[derive(Debug, Clone, PartialEq)]
pub struct CanMaster {
    /// Leg lengths at mid-stroke (m): the frames carry extensions from these.
    pub leg_mid: Vector6<f64>,
    latest: Option<MasterReading>,
    pending: Option<[f64; 6]>,
}

/// The slave, as the controller sees it over CAN.
#[derive(Debug, Clone, PartialEq)]
pub struct CanSlave {
    latest: Option<SlaveFeedback>,
    pending: Option<[f64; 6]>,
    /// Servo enable sent with the joint command.
    pub enable: bool,
}

/// The wrist sensor, as the controller sees it over CAN.
#[derive(Debug, Clone, PartialEq)]
pub struct CanSensor {
    latest: Option<WrenchReading>,
}

impl MasterDevice for CanMaster {
    fn read(&mut self) -> Result<MasterReading, DeviceError> {
        self.latest.ok_or(DeviceError::NoData {
            device: DeviceKind::Master,
        })
    }

    fn command_efforts(&mut self, efforts: &Vector6<f64>) -> Result<(), DeviceError> {
        let forces = six(efforts);
        // Check the range now so the caller learns of it in this cycle.
        for (i, &f) in forces.iter().enumerate() {
            map::quantise(&map::ACTUATOR_FORCE, Layout::Classic, i, f).map_err(|_| {
                DeviceError::OutOfRange {
                    device: DeviceKind::Master,
                    what: "actuator effort",
                    value: f,
                }
            })?;
        }
        self.pending = Some(forces);
        Ok(())
    }
}

impl SlaveDevice for CanSlave {
    fn read(&mut self) -> Result<SlaveFeedback, DeviceError> {
        self.latest.ok_or(DeviceError::NoData {
            device: DeviceKind::Slave,
        })
    }

    fn command_joints(&mut self, joints: &Vector6<f64>) -> Result<(), DeviceError> {
        let q = six(joints);
        for (i, &v) in q.iter().enumerate() {
            map::quantise(&map::JOINT, Layout::Classic, i, v).map_err(|_| {
                DeviceError::OutOfRange {
                    device: DeviceKind::Slave,
                    what: "joint command",
                    value: v,
                }
            })?;
        }
        self.pending = Some(q);
        Ok(())
    }
}

impl ForceTorqueSensor for CanSensor {
    fn read(&mut self) -> Result<WrenchReading, DeviceError> {
        self.latest.ok_or(DeviceError::NoData {
            device: DeviceKind::ForceSensor,
        })
    }
}

/// The controller's end of the rig's CAN bus (or buses).
pub struct CanLink<B: CanBus> {
    /// One bus for everything, or `[master bus, slave bus]`.
    buses: Vec<B>,
    layout: Layout,
    monitor: LinkMonitor,
    cycle: u16,
    seq: [u64; 3],
    pub master: CanMaster,
    pub slave: CanSlave,
    pub sensor: CanSensor,
}

impl<B: CanBus> CanLink<B> {
    /// Count the link silent after `cycles` without a frame
    /// ([`LinkMonitor::with_silence_limit`]).
    pub fn with_silence_limit(mut self, cycles: u32) -> Self {
        self.monitor = self.monitor.with_silence_limit(cycles);
        self
    }

    /// A link over one bus carrying every frame.
    pub fn single(bus: B, layout: Layout, leg_mid: Vector6<f64>) -> Self {
        Self::new(vec![bus], layout, leg_mid)
    }

    /// A link over two buses: the master's side and the slave's side.
    pub fn split(master_bus: B, slave_bus: B, layout: Layout, leg_mid: Vector6<f64>) -> Self {
        Self::new(vec![master_bus, slave_bus], layout, leg_mid)
    }

    fn new(buses: Vec<B>, layout: Layout, leg_mid: Vector6<f64>) -> Self {
        CanLink {
            buses,
            layout,
            monitor: LinkMonitor::new(&[Kind::MasterReading, Kind::SlaveFeedback, Kind::Wrench]),
            cycle: 0,
            seq: [0; 3],
            master: CanMaster {
                leg_mid,
                latest: None,
                pending: None,
            },
            slave: CanSlave {
                latest: None,
                pending: None,
                enable: true,
            },
            sensor: CanSensor { latest: None },
        }
    }

    pub fn counters(&self) -> LinkCounters {
        self.monitor.counters()
    }

    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// Bus `i` (0 for a single bus; 0 master side, 1 slave side when split).
    pub fn bus_mut(&mut self, i: usize) -> &mut B {
        &mut self.buses[i]
    }

    fn bus_for(&mut self, frame_id: u32) -> &mut B {
        let i = match (self.buses.len(), segment(frame_id)) {
            (2, Some(Segment::Slave)) => 1,
            _ => 0,
        };
        &mut self.buses[i]
    }

    fn send(&mut self, msg: &Message) -> Result<(), DeviceError> {
        let device = match msg {
            Message::MasterCommand { .. } => DeviceKind::Master,
            _ => DeviceKind::Slave,
        };
        for frame in encode(msg, self.layout).map_err(|e| transport(device, e))? {
            if frame.id() == map::id::SYNC {
                for bus in &mut self.buses {
                    bus.send(&frame).map_err(|e| transport(device, e))?;
                }
            } else {
                self.bus_for(frame.id())
                    .send(&frame)
                    .map_err(|e| transport(device, e))?;
            }
        }
        Ok(())
    }

    /// Start a cycle: the sync, then the commands set since the last cycle.
    pub fn begin_cycle(&mut self) -> Result<(), DeviceError> {
        self.cycle = self.cycle.wrapping_add(1);
        self.send(&Message::Sync { cycle: self.cycle })?;
        if let Some(forces) = self.master.pending.take() {
            self.send(&Message::MasterCommand { forces })?;
        }
        if let Some(joints) = self.slave.pending.take() {
            self.send(&Message::SlaveCommand {
                joints,
                enable: self.slave.enable,
            })?;
        }
        Ok(())
    }

    /// Receive what the devices sent this cycle and close the cycle: the
    /// devices' latest readings are updated, and every fault is returned.
    /// `now` is the controller's time (s), used when a frame has no stamp.
    pub fn receive(&mut self, now: f64) -> Vec<LinkEvent> {
        let mut events = Vec::new();
        let mut buses = std::mem::take(&mut self.buses);
        for bus in &mut buses {
            let polled = self.monitor.poll(bus);
            events.extend(polled.events);
            for m in polled.messages {
                self.accept(&m, now);
            }
        }
        self.buses = buses;
        events.extend(self.monitor.end_cycle());
        events
    }

    fn stamp(&mut self, device: usize, now: f64) -> Stamp {
        self.seq[device] += 1;
        Stamp {
            seq: self.seq[device],
            time_s: now,
        }
    }

    fn accept(&mut self, msg: &Message, now: f64) {
        match *msg {
            Message::MasterReading { legs, buttons, .. } => {
                let stamp = self.stamp(0, now);
                self.master.latest = Some(MasterReading {
                    stamp,
                    legs: self.master.leg_mid + Vector6::from_column_slice(&legs),
                    buttons: Buttons {
                        deadman: buttons.deadman,
                        trigger: buttons.trigger,
                        reindex: buttons.reindex,
                    },
                });
            }
            Message::SlaveFeedback { joints, .. } => {
                let q = Vector6::from_column_slice(&joints);
                // The frames carry angles only: rates by differencing.
                let rates = match self.slave.latest {
                    Some(prev) if now > prev.stamp.time_s => {
                        (q - prev.joints) / (now - prev.stamp.time_s)
                    }
                    Some(prev) => prev.rates,
                    None => Vector6::zeros(),
                };
                let stamp = self.stamp(1, now);
                self.slave.latest = Some(SlaveFeedback {
                    stamp,
                    joints: q,
                    rates,
                });
            }
            Message::Wrench { force, torque, .. } => {
                let stamp = self.stamp(2, now);
                self.sensor.latest = Some(WrenchReading {
                    stamp,
                    force: Vector3::from_column_slice(&force),
                    torque: Vector3::from_column_slice(&torque),
                });
            }
            // The controller's own frames, echoed by nobody on a real bus;
            // other controllers' commands are not ours to act on.
            Message::Sync { .. } | Message::MasterCommand { .. } | Message::SlaveCommand { .. } => {
            }
        }
    }
}
