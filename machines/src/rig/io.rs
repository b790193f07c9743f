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
    /// The devices' nodes misbehave (see [`drivers::faults::NodeFaults`]).
    Node(drivers::faults::NodeFaults),
}

/// The simulated rig's devices called directly, no bus in between: the
/// reference the CAN path is compared against.
pub struct DirectSimRig {
    pub rig: SimRig,
    /// Standard deviation of the simulated tracker's distance estimate (m).
    pub tracker_sigma: f64,
}

impl DirectSimRig {
    pub fn new(config: RigConfig) -> Self {
        DirectSimRig {
            rig: SimRig::new(config),
            tracker_sigma: 0.002,
        }
    }
}

impl RigIo for DirectSimRig {
    /// Commands were applied when they were given: step the physics.
    fn exchange(&mut self) -> Vec<LinkEvent> {
        self.rig.step();
        Vec::new()
    }

    fn master(&mut self) -> &mut dyn MasterDevice {
        &mut self.rig.master
    }

    fn slave(&mut self) -> &mut dyn SlaveDevice {
        &mut self.rig.slave
    }

    fn sensor(&mut self) -> &mut dyn ForceTorqueSensor {
        &mut self.rig.sensor
    }

    fn time(&self) -> f64 {
        self.rig.time()
    }

    fn distance_to_contact(&self) -> Option<(f64, f64)> {
        let (tip, _) = self.rig.slave.arm.tip();
        self.rig
            .environment
            .gap_below(&tip)
            .map(|gap| (gap, self.tracker_sigma))
    }

    fn link_counters(&self) -> LinkCounters {
        LinkCounters::default()
    }
}

/// How a controller reaches the simulated devices.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Transport {
    /// Calling the device traits of the simulated rig.
    Direct,
    /// Through the virtual CAN bus: frames encoded by the simulated devices'
    /// nodes, decoded by the controller's [`CanLink`], in this layout.
    Can(Layout),
}

/// The simulated rig behind either transport, with its ground truth at hand
/// (contact force, tool position) for the experiments to measure.
pub enum SimIo {
    Direct(Box<DirectSimRig>),
    Can(Box<SimCanRig>),
}

impl SimIo {
    /// A rig whose first readings are already at the controller: over CAN
    /// the devices publish their initial samples once (no physics step), as
    /// the direct devices hold theirs from the start.
    pub fn new(config: RigConfig, transport: Transport) -> Self {
        match transport {
            Transport::Direct => SimIo::Direct(Box::new(DirectSimRig::new(config))),
            Transport::Can(layout) => {
                let mut rig = SimCanRig::new(config, layout);
                rig.prime();
                SimIo::Can(Box::new(rig))
            }
        }
    }

    /// The simulated rig itself.
    pub fn rig(&self) -> &SimRig {
        match self {
            SimIo::Direct(d) => &d.rig,
            SimIo::Can(c) => &c.devices.rig,
        }
    }

    fn io(&mut self) -> &mut dyn RigIo {
        match self {
            SimIo::Direct(d) => d.as_mut(),
            SimIo::Can(c) => c.as_mut(),
        }
    }

    fn io_ref(&self) -> &dyn RigIo {
        match self {
            SimIo::Direct(d) => d.as_ref(),
            SimIo::Can(c) => c.as_ref(),
        }
    }
}

impl RigIo for SimIo {
    fn exchange(&mut self) -> Vec<LinkEvent> {
        self.io().exchange()
    }
    fn master(&mut self) -> &mut dyn MasterDevice {
        self.io().master()
    }
    fn slave(&mut self) -> &mut dyn SlaveDevice {
        self.io().slave()
    }
    fn sensor(&mut self) -> &mut dyn ForceTorqueSensor {
        self.io().sensor()
    }
    fn time(&self) -> f64 {
        self.io_ref().time()
    }
    fn distance_to_contact(&self) -> Option<(f64, f64)> {
        self.io_ref().distance_to_contact()
    }
    fn link_counters(&self) -> LinkCounters {
        self.io_ref().link_counters()
    }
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

    /// Deliver the devices' current samples to the controller without
    /// stepping the physics (the readings a rig has before its first cycle).
    pub fn prime(&mut self) {
        self.devices.publish();
        self.link.receive(self.devices.rig.time());
    }

    /// Apply `injections` (time in s, any order) when the rig reaches them.
    pub fn schedule(&mut self, mut injections: Vec<(f64, Injection)>) {
        injections.sort_by(|a, b| a.0.total_cmp(&b.0));
        self.pending = injections;
    }

    fn apply_due(&mut self) {
        let t = self.time();
        // The rig's clock sums its periods: allow for the rounding.
        let due = self
            .pending
            .iter()
            .take_while(|(at, _)| *at <= t + 1e-9)
            .count();
        for (_, inj) in self.pending.drain(..due).collect::<Vec<_>>() {
            match inj {
                Injection::Devices(f) => self.set_device_faults(f),
                Injection::Bus(f) => self.set_bus_faults(f),
                Injection::Buttons(b) => self.devices.buttons_override = b,
                Injection::Node(f) => self.devices.faults = f,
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

/// The real rig: the controller's end of the CAN link on SocketCAN
/// interfaces, on the wall clock. The 1 kHz timer of the `Threads`
/// executor paces it: each exchange reads what the devices answered to the
/// last cycle's sync, then sends this cycle's commands and sync.
#[cfg(feature = "socketcan")]
pub struct SocketCanRig {
    pub link: CanLink<drivers::can::socket::SocketBus>,
    start: std::time::Instant,
}

#[cfg(feature = "socketcan")]
impl SocketCanRig {
    /// Open one interface (every frame) or two (master side, slave side).
    pub fn open(interfaces: &[String], layout: Layout, cycle_hz: f64) -> Result<Self, String> {
        use drivers::can::socket::SocketBus;
        let open = |name: &String| {
            SocketBus::open(name).map_err(|e| {
                format!(
                    "{e} (does the interface exist and is it up? `ip link show {name}`; \
                     docs/CAN.md, Real interfaces)"
                )
            })
        };
        // The rig's nominal master: the frames carry extensions from mid-stroke.
        let leg_mid = drivers::sim::MasterArm::at_home(RigConfig::default().master).legs();
        let link = match interfaces {
            [one] => CanLink::single(open(one)?, layout, leg_mid),
            [master, slave] => CanLink::split(open(master)?, open(slave)?, layout, leg_mid),
            _ => {
                return Err(format!(
                    "give one or two CAN interfaces, not {}",
                    interfaces.len()
                ));
            }
        };
        if !(cycle_hz.is_finite() && cycle_hz > 0.0) {
            return Err(format!("bad cycle rate {cycle_hz} Hz"));
        }
        Ok(SocketCanRig {
            link,
            start: std::time::Instant::now(),
        })
    }
}

#[cfg(feature = "socketcan")]
impl RigIo for SocketCanRig {
    fn exchange(&mut self) -> Vec<LinkEvent> {
        let mut events = self.link.receive(self.time());
        if let Err(e) = self.link.begin_cycle() {
            events.push(LinkEvent::Bus(BusError::Io(e.to_string())));
        }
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
        self.start.elapsed().as_secs_f64()
    }

    /// No tracker on the real rig yet: no distance estimate, so the impact
    /// approach does not brake on proximity.
    fn distance_to_contact(&self) -> Option<(f64, f64)> {
        None
    }

    fn link_counters(&self) -> LinkCounters {
        self.link.counters()
    }
}
