//! The simulated rig's devices as the teleop controller reaches them: the
//! devices called directly ([`DirectSimRig`], the reference) or as nodes on
//! a virtual CAN bus ([`SimCanRig`], exactly as the real rig is reached),
//! with faults injected at set times.
//!
//! The simulation's truth stays here. A rig with no tracker (the teleop
//! controller alone) gets its distance-to-contact estimate from
//! [`ContactStandIn`], which publishes the true gap on the same board type
//! the tracker publishes on in the whole rig.

use crate::teleop::io::{ContactEstimate, RigIo};
use drivers::can::{
    BusError, CanLink, Faults, Layout, LinkCounters, LinkEvent, SimCanDevices, VirtualBus,
    VirtualNode,
};
use drivers::sim::{RigConfig, SimFaults, SimRig};
use drivers::{ForceTorqueSensor, MasterDevice, SlaveDevice};
use runtime::board::{BoardReader, BoardWriter, board};

/// The tracker's place for rigs without one: the true gap below the tool,
/// published with the standard deviation a tracker would claim.
pub struct ContactStandIn {
    out: BoardWriter<ContactEstimate>,
    sigma: f64,
}

impl ContactStandIn {
    /// The stand-in and the board the controller reads (empty until the
    /// first publish).
    pub fn new(sigma: f64) -> (Self, BoardReader<ContactEstimate>) {
        let (out, reader) = board(None);
        (ContactStandIn { out, sigma }, reader)
    }

    /// The gap below the tool of `rig` now, if anything is below it.
    pub fn publish(&mut self, rig: &SimRig) {
        let (tip, _) = rig.slave.arm.tip();
        let gap = rig.environment.gap_below(&tip);
        self.out.publish(gap.map(|g| (g, self.sigma)));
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
    /// The controller's CAN driver panics, once, in its exchange: a panic
    /// in the teleop supervisor's action, which the runtime must catch.
    DriverPanic,
}

impl Injection {
    /// Apply to the devices' nodes and their bus (the caller is the
    /// controller's driver: [`Injection::DriverPanic`] panics here).
    pub fn apply(self, bus: &VirtualBus, devices: &mut SimCanDevices) {
        match self {
            Injection::DriverPanic => panic!("{DRIVER_PANIC}"),
            Injection::Devices(f) => devices.rig.faults = f,
            Injection::Bus(f) => bus.set_faults(f),
            Injection::Buttons(b) => devices.buttons_override = b,
            Injection::Node(f) => devices.faults = f,
        }
    }
}

/// What an injected driver panic says.
pub const DRIVER_PANIC: &str = "injected fault: the controller's CAN driver panicked";

/// Injections still to come, in time order: what the devices' side of a
/// simulated rig applies as its clock reaches them.
#[derive(Debug, Clone, Default)]
pub struct FaultSchedule {
    pending: Vec<(f64, Injection)>,
}

impl FaultSchedule {
    /// `injections` (time in s, any order).
    pub fn new(mut injections: Vec<(f64, Injection)>) -> Self {
        injections.sort_by(|a, b| a.0.total_cmp(&b.0));
        FaultSchedule {
            pending: injections,
        }
    }

    /// The controller's driver panics, taken out of the schedule: where the
    /// devices run in a process of their own, the controller's end applies
    /// these ([`DriverPanics`]).
    pub fn take_driver_panics(&mut self) -> DriverPanics {
        let (panics, rest) = std::mem::take(&mut self.pending)
            .into_iter()
            .partition(|(_, i)| *i == Injection::DriverPanic);
        self.pending = rest;
        DriverPanics {
            at: panics.into_iter().map(|(t, _)| t).collect(),
        }
    }

    /// Apply every injection due at `t` (s).
    pub fn apply_due(&mut self, t: f64, bus: &VirtualBus, devices: &mut SimCanDevices) {
        // The rig's clock sums its periods: allow for the rounding.
        let due = self
            .pending
            .iter()
            .take_while(|(at, _)| *at <= t + 1e-9)
            .count();
        for (_, inj) in self.pending.drain(..due) {
            inj.apply(bus, devices);
        }
    }
}

/// When the controller's CAN driver panics (s, in time order).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DriverPanics {
    at: Vec<f64>,
}

impl DriverPanics {
    /// Panic if one is due at `t` (s).
    pub fn check(&mut self, t: f64) {
        if self.at.first().is_some_and(|&at| at <= t + 1e-9) {
            self.at.remove(0);
            panic!("{DRIVER_PANIC}");
        }
    }
}

/// The simulated rig's devices called directly, no bus in between: the
/// reference the CAN path is compared against.
pub struct DirectSimRig {
    pub rig: SimRig,
    contact: Option<ContactStandIn>,
}

impl DirectSimRig {
    pub fn new(config: RigConfig) -> Self {
        DirectSimRig {
            rig: SimRig::new(config),
            contact: None,
        }
    }
}

impl RigIo for DirectSimRig {
    /// Commands were applied when they were given: step the physics.
    fn exchange(&mut self) -> Vec<LinkEvent> {
        self.rig.step();
        if let Some(c) = self.contact.as_mut() {
            c.publish(&self.rig);
        }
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

    /// Publish the tool's true distance to contact after every step (see
    /// [`ContactStandIn`]).
    pub fn stand_in_for_the_tracker(&mut self, sigma: f64) -> BoardReader<ContactEstimate> {
        match self {
            SimIo::Direct(d) => {
                let (mut stand_in, reader) = ContactStandIn::new(sigma);
                stand_in.publish(&d.rig);
                d.contact = Some(stand_in);
                reader
            }
            SimIo::Can(c) => c.stand_in_for_the_tracker(sigma),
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
    fn link_counters(&self) -> LinkCounters {
        self.io_ref().link_counters()
    }
}

/// The simulated rig on a virtual CAN bus.
pub struct SimCanRig {
    pub bus: VirtualBus,
    pub link: CanLink<VirtualNode>,
    pub devices: SimCanDevices,
    contact: Option<ContactStandIn>,
    faults: FaultSchedule,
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
            contact: None,
            faults: FaultSchedule::default(),
        }
    }

    /// Deliver the devices' current samples to the controller without
    /// stepping the physics (the readings a rig has before its first cycle).
    pub fn prime(&mut self) {
        self.devices.publish();
        self.link.receive(self.devices.rig.time());
    }

    /// Publish the tool's true distance to contact after every step, as
    /// the tracker of a rig that has one would (see [`ContactStandIn`]).
    pub fn stand_in_for_the_tracker(&mut self, sigma: f64) -> BoardReader<ContactEstimate> {
        let (mut stand_in, reader) = ContactStandIn::new(sigma);
        stand_in.publish(&self.devices.rig);
        self.contact = Some(stand_in);
        reader
    }

    /// Apply `injections` (time in s, any order) when the rig reaches them.
    pub fn schedule(&mut self, injections: Vec<(f64, Injection)>) {
        self.faults = FaultSchedule::new(injections);
    }

    /// The controller's node on the bus (for the link accounting).
    pub fn controller_node(&mut self) -> usize {
        self.link.bus_mut(0).index()
    }
}

impl RigIo for SimCanRig {
    fn exchange(&mut self) -> Vec<LinkEvent> {
        let t = self.devices.rig.time();
        self.faults.apply_due(t, &self.bus, &mut self.devices);
        let mut events = Vec::new();
        if let Err(e) = self.link.begin_cycle() {
            events.push(LinkEvent::Bus(BusError::Io(e.to_string())));
        }
        self.devices.step();
        if let Some(c) = self.contact.as_mut() {
            c.publish(&self.devices.rig);
        }
        events.extend(self.link.receive(self.devices.rig.time()));
        events
    }

    fn time(&self) -> f64 {
        self.devices.rig.time()
    }
    crate::rig_devices_on_link!(link);
}
