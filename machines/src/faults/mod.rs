//! Fault injection on the simulated rig: `--fault KIND[:ARGS][@START][+DURATION]`
//! and rig.toml's `[faults]` table, applied in the drivers (the virtual
//! bus, the devices' nodes) and the camera source, never in the supervisors,
//! which must react as their dialogs say.
//!
//! - [`spec`]: the grammar and its parser;
//! - [`plan`]: specs turned into what the drivers and cameras apply, when;
//! - [`camera`]: the camera source's faults (dropped frames, black, flood);
//! - [`account`]: what every link carried, and what the faults dropped;
//! - [`table`]: each fault's reaction, the time to it, and the losses.

pub mod account;
pub mod camera;
pub mod plan;
pub mod spec;
pub mod table;

pub use account::{Accounting, Probes};
pub use plan::FaultPlan;
pub use spec::{FaultKind, FaultSpec, SpecError};

use crate::teleop::supervisor::Event as TeleopEvent;
use crate::tracker::supervisor::{Event as TrackerEvent, TrackerInput};
use crate::view::{Event as ViewEvent, ViewInput};
use crate::wiring::grabber::Cameras;
use crate::wiring::ports::Late;
use drivers::can::VirtualBus;
use std::sync::Arc;
use std::sync::atomic::AtomicU64;

impl Probes {
    /// The virtual `bus` between the controller (its node `controller_node`)
    /// and the devices.
    pub fn of(bus: &VirtualBus, controller_node: usize, flooded: &Arc<AtomicU64>) -> Self {
        Probes {
            bus: bus.clone(),
            controller_node,
            // The bus has two nodes: the controller's and the devices'.
            devices_node: usize::from(controller_node == 0),
            mail: Vec::new(),
            flooded: flooded.clone(),
        }
    }

    /// Count the mail refused on the links between the processes.
    pub fn mail_links(
        &mut self,
        to_tracker: &Late<TrackerEvent, TrackerInput>,
        to_view: &Late<ViewEvent, ViewInput>,
        to_teleop: &Late<TeleopEvent, ()>,
    ) {
        self.mail = vec![
            (account::GRABBER_TO_TRACKER, to_tracker.lost.clone()),
            (account::TRACKER_TO_VIEW, to_view.lost.clone()),
            (account::VIEW_TO_TELEOP, to_teleop.lost.clone()),
        ];
    }
}

/// The grabber's camera source with `plan`'s camera faults (floods posted
/// to `tracker`, counted in `flooded`). A planted pose is drawn by the
/// renderer ([`Rendered::planted_by`]).
pub fn cameras(
    inner: Box<dyn Cameras>,
    plan: &FaultPlan,
    tracker: &Late<TrackerEvent, TrackerInput>,
    flooded: &Arc<AtomicU64>,
) -> Box<dyn Cameras> {
    if plan.touches_cameras() {
        Box::new(camera::FaultyCameras::new(
            inner,
            plan.clone(),
            tracker.clone(),
            flooded.clone(),
        ))
    } else {
        inner
    }
}
