//! What each link of a run carried: frames on the CAN bus per direction,
//! events between the processes (the mailboxes' refusals), frame sets from
//! the grabber to the tracker. A run loses nothing but what a fault
//! dropped: [`Accounting::unexplained`] must be zero.

use drivers::can::{LinkCounters, VirtualBus};
use runtime::TraceRecord;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

/// Handles on the run's links, taken when the rig is wired.
#[derive(Clone)]
pub struct Probes {
    pub bus: VirtualBus,
    /// The controller's node and the simulated devices' node on the bus.
    pub controller_node: usize,
    pub devices_node: usize,
    /// Mail refused on each link between processes (sender -> receiver).
    pub mail: Vec<(&'static str, Arc<AtomicU64>)>,
    /// Notices a mailbox flood posted.
    pub flooded: Arc<AtomicU64>,
}

/// One direction of the CAN bus.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct CanCount {
    pub link: &'static str,
    pub sent: u64,
    /// Dropped by injected loss.
    pub lost_by_fault: u64,
    /// Damaged by injected corruption (delivered, to be refused).
    pub corrupted_by_fault: u64,
    pub received: u64,
    /// Delivered but not yet taken off the bus when the run stopped.
    pub in_flight: u64,
}

impl CanCount {
    /// Frames neither received, nor in flight, nor dropped by a fault.
    pub fn unexplained(&self) -> u64 {
        self.sent
            .saturating_sub(self.lost_by_fault + self.received + self.in_flight)
    }
}

/// One mailbox link.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct MailCount {
    pub link: &'static str,
    /// Posts the receiver's mailbox refused (full) or that found no receiver.
    pub refused: u64,
}

/// Frame sets from the grabber to the tracker.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct FrameCount {
    pub grabbed: u64,
    pub tracked: u64,
    /// Refused by the tracker's full mailbox.
    pub refused: u64,
}

/// Everything the links carried in a run.
#[derive(Debug, Clone, PartialEq, Eq, Default, serde::Serialize)]
pub struct Accounting {
    pub can: Vec<CanCount>,
    /// Frames the controller refused (malformed or out of range).
    pub controller_rejected: u64,
    pub mail: Vec<MailCount>,
    pub frames: FrameCount,
    /// Flood notices posted, and how many the tracker's mailbox took.
    pub flood_posted: u64,
    pub flood_accepted: u64,
}

impl Accounting {
    /// What was lost that no fault explains: CAN frames neither received
    /// nor dropped by a fault, corrupted frames the controller accepted,
    /// mail refused beyond what a flood caused, frame sets that vanished.
    pub fn unexplained(&self) -> u64 {
        let can: u64 = self.can.iter().map(CanCount::unexplained).sum();
        let to_controller = self.can.iter().find(|c| c.link == DEVICES_TO_CONTROLLER);
        let corrupted_to_controller = to_controller.map_or(0, |c| c.corrupted_by_fault);
        // Corrupted frames still on the bus at the end were never read.
        let unread = to_controller.map_or(0, |c| c.in_flight);
        let accepted_corrupt =
            corrupted_to_controller.saturating_sub(self.controller_rejected + unread);
        let flood_refused = self.flood_posted - self.flood_accepted.min(self.flood_posted);
        let mail: u64 = self.mail.iter().map(|m| m.refused).sum();
        let mail = mail.saturating_sub(flood_refused + self.frames.refused);
        let frames = self
            .frames
            .grabbed
            .saturating_sub(self.frames.tracked + self.frames.refused);
        // Without a flood the tracker's mailbox has no cause to refuse.
        let refused_frames = if self.flood_posted == 0 {
            self.frames.refused
        } else {
            0
        };
        can + accepted_corrupt + mail + frames + refused_frames
    }

    /// Everything a fault dropped or damaged, in words ("none" for nothing).
    pub fn lost_by_faults(&self) -> String {
        let mut parts = Vec::new();
        for c in &self.can {
            if c.lost_by_fault > 0 {
                parts.push(format!("{} CAN frames lost {}", c.lost_by_fault, c.link));
            }
            if c.corrupted_by_fault > 0 {
                parts.push(format!(
                    "{} CAN frames corrupted {}",
                    c.corrupted_by_fault, c.link
                ));
            }
        }
        if self.frames.refused > 0 {
            parts.push(format!("{} frame sets refused", self.frames.refused));
        }
        if self.flood_posted > self.flood_accepted {
            parts.push(format!(
                "{} flood notices refused",
                self.flood_posted - self.flood_accepted
            ));
        }
        if parts.is_empty() {
            "none".to_string()
        } else {
            parts.join(", ")
        }
    }
}

pub const CONTROLLER_TO_DEVICES: &str = "controller -> devices";
pub const DEVICES_TO_CONTROLLER: &str = "devices -> controller";

/// The dispatches the accounting counts, gathered from a trace (whole, or
/// as it streams).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Dispatches {
    pub grabs: u64,
    pub frames: u64,
    pub camera_found: u64,
}

impl Dispatches {
    pub fn of(trace: &[TraceRecord]) -> Self {
        let mut d = Dispatches::default();
        trace.iter().for_each(|r| d.count(r));
        d
    }

    pub fn count(&mut self, r: &TraceRecord) {
        if r.chain != 0 {
            return;
        }
        let (p, e) = (&*r.process, r.event.as_deref());
        match (p, e) {
            (crate::wiring::GRABBER, Some("Grab")) => self.grabs += 1,
            (crate::wiring::TRACKER, Some("Frame")) => self.frames += 1,
            (crate::wiring::TRACKER, Some("Camera-Found")) => self.camera_found += 1,
            _ => {}
        }
    }
}

/// Count a run's links from its probes, its trace (complete from the start)
/// and the controller's link counters.
pub fn of(probes: &Probes, trace: &[TraceRecord], controller: &LinkCounters) -> Accounting {
    counted(probes, &Dispatches::of(trace), controller)
}

/// [`of`] from dispatches already counted.
pub fn counted(probes: &Probes, dispatched: &Dispatches, controller: &LinkCounters) -> Accounting {
    let count = |from: usize, to: usize, link| {
        let (s, r) = (probes.bus.node_counts(from), probes.bus.node_counts(to));
        CanCount {
            link,
            sent: s.sent,
            lost_by_fault: s.lost,
            corrupted_by_fault: s.corrupted,
            received: r.received,
            in_flight: r.delivered - r.received.min(r.delivered),
        }
    };
    let (c, d) = (probes.controller_node, probes.devices_node);
    let mail: Vec<MailCount> = probes
        .mail
        .iter()
        .map(|(link, n)| MailCount {
            link,
            refused: n.load(Ordering::Relaxed),
        })
        .collect();
    let flood_posted = probes.flooded.load(Ordering::Relaxed);
    // The wiring tells the tracker once that its cameras are there.
    let flood_accepted = dispatched.camera_found.saturating_sub(1);
    let to_tracker = mail
        .iter()
        .find(|m| m.link == GRABBER_TO_TRACKER)
        .map_or(0, |m| m.refused);
    let flood_refused = flood_posted.saturating_sub(flood_accepted);
    Accounting {
        can: vec![
            count(c, d, CONTROLLER_TO_DEVICES),
            count(d, c, DEVICES_TO_CONTROLLER),
        ],
        controller_rejected: controller.malformed + controller.out_of_range,
        mail,
        frames: FrameCount {
            grabbed: dispatched.grabs,
            tracked: dispatched.frames,
            refused: to_tracker.saturating_sub(flood_refused),
        },
        flood_posted,
        flood_accepted,
    }
}

pub const GRABBER_TO_TRACKER: &str = "grabber -> tracker";
pub const TRACKER_TO_VIEW: &str = "tracker, teleop -> view";
pub const VIEW_TO_TELEOP: &str = "view -> teleop";
