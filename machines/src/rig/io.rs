//! What the teleop supervisor's actions talk to: the three devices, the link
//! that carries them, and the tracker's distance-to-contact estimate.
//!
//! [`SimCanRig`] is the default: the simulated rig's devices as nodes on a
//! virtual CAN bus, reached through [`CanLink`] exactly as the real rig is.

use drivers::can::{
    BusError, CanLink, Faults, Layout, LinkCounters, LinkEvent, SimCanDevices, VirtualBus,
    VirtualNode,
};
use drivers::sim::{RigConfig, SimFaults, SimRig};
use drivers::{ForceTorqueSensor, MasterDevice, SlaveDevice};

/// The devices as the supervisor sees them.
pub trait RigIo: Send {
    /// Send this cycle's commands and the sync, let the devices answer, and
    /// receive their readings. Returns the link's fault events.
    fn exchange(&mut self) -> Vec<LinkEvent>;
    fn master(&mut self) -> &mut dyn MasterDevice;
    fn slave(&mut self) -> &mut dyn SlaveDevice;
    fn sensor(&mut self) -> &mut dyn ForceTorqueSensor;
    /// Seconds since the rig started.
    fn time(&self) -> f64;
    /// The tracker's estimate of the tool's distance to contact below it and
    /// its standard deviation (m), when it has one.
    fn distance_to_contact(&self) -> Option<(f64, f64)>;
    /// The link's running fault counts.
    fn link_counters(&self) -> LinkCounters;
    /// The CAN frames logged so far, when the link logs them.
    fn take_can_log(&mut self) -> Vec<drivers::can::candump::LogEntry> {
        Vec::new()
    }
}

/// A fault injected at a time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Injection {
    /// Devices go silent (or come back).
    Devices(SimFaults),
    /// Loss, delay and jitter on the bus.
    Bus(Faults),
    /// The master reports these buttons instead of the operator's (`None`: the operator's again).
    Buttons(Option<drivers::Buttons>),
}

/// The simulated rig on a virtual CAN bus.
pub struct SimCanRig {
    pub bus: VirtualBus,
    pub link: CanLink<VirtualNode>,
    pub devices: SimCanDevices,
    /// Standard deviation of the simulated tracker's distance estimate (m).
    pub tracker_sigma: f64,
    /// Injections still to come, in time order.
    pending: Vec<(f64, Injection)>,
}

impl SimCanRig {
    pub fn new(config: RigConfig, layout: Layout) -> Self {
        let bus = VirtualBus::new(config.seed ^ 0xCA4);
        let rig = SimRig::new(config);
        let leg_mid = rig.master.arm.legs();
        let link = CanLink::single(bus.attach(), layout, leg_mid);
        let devices = SimCanDevices::new(rig, vec![bus.attach()], layout, leg_mid);
        SimCanRig {
            bus,
            link,
            devices,
            tracker_sigma: 0.002,
            pending: Vec::new(),
        }
    }

    /// Apply `injections` (time in s, any order) when the rig reaches them.
    pub fn schedule(&mut self, mut injections: Vec<(f64, Injection)>) {
        injections.sort_by(|a, b| a.0.total_cmp(&b.0));
        self.pending = injections;
    }

    fn apply_due(&mut self) {
        let t = self.time();
        let due = self.pending.iter().take_while(|(at, _)| *at <= t).count();
        for (_, inj) in self.pending.drain(..due).collect::<Vec<_>>() {
            match inj {
                Injection::Devices(f) => self.set_device_faults(f),
                Injection::Bus(f) => self.set_bus_faults(f),
                Injection::Buttons(b) => self.devices.buttons_override = b,
            }
        }
    }

    /// Inject device silence (as an unplugged node).
    pub fn set_device_faults(&mut self, faults: SimFaults) {
        self.devices.rig.faults = faults;
    }

    /// Inject loss, delay and jitter on the bus.
    pub fn set_bus_faults(&self, faults: Faults) {
        self.bus.set_faults(faults);
    }
}

impl RigIo for SimCanRig {
    fn exchange(&mut self) -> Vec<LinkEvent> {
        self.apply_due();
        let mut events = Vec::new();
        if let Err(e) = self.link.begin_cycle() {
            events.push(LinkEvent::Bus(BusError::Io(e.to_string())));
        }
        self.devices.step();
        events.extend(self.link.receive(self.devices.rig.time()));
        events
    }

    fn master(&mut self) -> &mut dyn MasterDevice {
        &mut self.link.master
    }

    fn slave(&mut self) -> &mut dyn SlaveDevice {
        &mut self.link.slave
    }

    fn sensor(&mut self) -> &mut dyn ForceTorqueSensor {
        &mut self.link.sensor
    }

    fn time(&self) -> f64 {
        self.devices.rig.time()
    }

    fn distance_to_contact(&self) -> Option<(f64, f64)> {
        let (tip, _) = self.devices.rig.slave.arm.tip();
        self.devices
            .rig
            .environment
            .gap_below(&tip)
            .map(|gap| (gap, self.tracker_sigma))
    }

    fn link_counters(&self) -> LinkCounters {
        self.link.counters()
    }

    fn take_can_log(&mut self) -> Vec<drivers::can::candump::LogEntry> {
        self.bus.take_log()
    }
}
