//! What the teleop supervisor's actions talk to ([`RigIo`]): the three
//! devices, the exchange of frames that carries them, and the time. The
//! tracker's distance-to-contact estimate reaches the controller on a board
//! ([`ContactEstimate`]), never through the devices.
//!
//! The simulated devices are the world's (`crate::world::devices`); here
//! is the real rig's end, [`SocketCanRig`].

#[cfg(feature = "socketcan")]
use super::recorder::{CanLog, Recorded};
#[cfg(feature = "socketcan")]
use drivers::can::{BusError, CanLink, Layout};
use drivers::can::{LinkCounters, LinkEvent};
#[cfg(feature = "socketcan")]
use drivers::sim::RigConfig;
use drivers::{ForceTorqueSensor, MasterDevice, SlaveDevice};

/// The tracker's prediction of the tool's distance to contact below it and
/// its standard deviation (m): the board impact control brakes on.
pub type ContactEstimate = Option<(f64, f64)>;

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
    /// The link's running fault counts.
    fn link_counters(&self) -> LinkCounters;
}

/// The device half of [`RigIo`] for a rig whose devices are the far ends of
/// its `CanLink` field `$link`: `master`, `slave`, `sensor` and
/// `link_counters` (how `exchange` paces the link differs from rig to rig).
#[macro_export]
macro_rules! rig_devices_on_link {
    ($link:ident) => {
        fn master(&mut self) -> &mut dyn ::drivers::MasterDevice {
            &mut self.$link.master
        }
        fn slave(&mut self) -> &mut dyn ::drivers::SlaveDevice {
            &mut self.$link.slave
        }
        fn sensor(&mut self) -> &mut dyn ::drivers::ForceTorqueSensor {
            &mut self.$link.sensor
        }
        fn link_counters(&self) -> ::drivers::can::LinkCounters {
            self.$link.counters()
        }
    };
}

/// The real rig: the controller's end of the CAN link on SocketCAN
/// interfaces, on the wall clock. The 1 kHz timer of the `Threads`
/// executor paces it: each exchange reads what the devices answered to the
/// last cycle's sync, then sends this cycle's commands and sync.
#[cfg(feature = "socketcan")]
pub struct SocketCanRig {
    pub link: CanLink<Recorded<drivers::can::socket::SocketBus>>,
    /// Every frame on the interfaces, when opened with a log.
    pub log: Option<CanLog>,
    start: std::time::Instant,
}

#[cfg(feature = "socketcan")]
impl SocketCanRig {
    /// Open one interface (every frame) or two (master side, slave side);
    /// with `record`, every frame sent and received goes into [`Self::log`].
    pub fn open(
        interfaces: &[String],
        layout: Layout,
        cycle_hz: f64,
        record: bool,
    ) -> Result<Self, String> {
        use drivers::can::socket::SocketBus;
        let start = std::time::Instant::now();
        let log = record.then(CanLog::default);
        let open = |name: &String| {
            SocketBus::open(name)
                .map(|bus| Recorded::new(bus, name, log.clone(), start))
                .map_err(|e| {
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
        Ok(SocketCanRig { link, log, start })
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

    fn time(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }
    crate::rig_devices_on_link!(link);
}
