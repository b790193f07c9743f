//! Link health: turning received frames into messages cycle by cycle, and
//! everything that goes wrong into counted events for the supervisor.
//!
//! Each control cycle a receiver expects a set of messages (the controller
//! expects the master's readings, the slave's feedback and the wrench; a device
//! expects its command). Frames that do not decode (unknown identifier, wrong
//! length, out-of-range value), halves that do not pair, bus errors and
//! messages missing at the cycle's deadline become [`LinkEvent`]s and are
//! counted. A link that delivers nothing for [`SILENCE_LIMIT`] cycles in a row
//! reports [`LinkEvent::Silent`]: the teleop supervisor's cue for the safe hold.

use super::bus::{BusError, CanBus};
use super::frame::CanFrame;
use super::map::{DecodeError, Decoded, Half, Kind, Message, decode, join};
use std::collections::BTreeMap;

/// Cycles without a single frame before the link counts as silent.
pub const SILENCE_LIMIT: u32 = 3;

/// Something wrong on the link, as the supervisor sees it.
#[derive(Clone, Debug, PartialEq)]
pub enum LinkEvent {
    /// An expected message did not arrive by the end of the cycle.
    Missing(Kind),
    /// The two halves of a classic message did not belong together.
    Mismatched(Kind),
    /// A frame did not decode.
    Rejected(DecodeError),
    /// The bus reported an error.
    Bus(BusError),
    /// Nothing arrived for this many cycles in a row (>= [`SILENCE_LIMIT`]).
    Silent { cycles: u32 },
}

/// Running counts of everything the link saw.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct LinkCounters {
    pub frames: u64,
    pub messages: u64,
    pub syncs: u64,
    pub missing: u64,
    pub mismatched: u64,
    pub unknown_ids: u64,
    pub malformed: u64,
    pub out_of_range: u64,
    pub bus_errors: u64,
    pub silent_cycles: u64,
}

/// One receiver's view of the link.
#[derive(Clone, Debug)]
pub struct LinkMonitor {
    expected: Vec<Kind>,
    halves: BTreeMap<Kind, Half>,
    got: Vec<Kind>,
    frames_this_cycle: u32,
    silent: u32,
    silence_limit: u32,
    counters: LinkCounters,
}

/// What one call of [`LinkMonitor::poll`] produced.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Polled {
    pub messages: Vec<Message>,
    pub events: Vec<LinkEvent>,
}

impl LinkMonitor {
    /// A monitor expecting `expected` every cycle.
    pub fn new(expected: &[Kind]) -> Self {
        LinkMonitor {
            expected: expected.to_vec(),
            halves: BTreeMap::new(),
            got: Vec::new(),
            frames_this_cycle: 0,
            silent: 0,
            silence_limit: SILENCE_LIMIT,
            counters: LinkCounters::default(),
        }
    }

    /// Count the link silent after `cycles` without a frame (at least 1)
    /// instead of [`SILENCE_LIMIT`]: devices whose frames cross a network
    /// arrive with the network's jitter.
    pub fn with_silence_limit(mut self, cycles: u32) -> Self {
        self.silence_limit = cycles.max(1);
        self
    }

    pub fn counters(&self) -> LinkCounters {
        self.counters
    }

    /// Consecutive cycles with no frame at all.
    pub fn silent_cycles(&self) -> u32 {
        self.silent
    }

    /// Feed one received frame: a complete message, nothing yet (a first half),
    /// or an event.
    pub fn on_frame(&mut self, frame: &CanFrame) -> Result<Option<Message>, LinkEvent> {
        self.counters.frames += 1;
        self.frames_this_cycle += 1;
        let decoded = decode(frame).map_err(|e| {
            match e {
                DecodeError::UnknownId(_) => self.counters.unknown_ids += 1,
                DecodeError::OutOfRange { .. } => self.counters.out_of_range += 1,
                DecodeError::WrongLength { .. } | DecodeError::WrongLayout { .. } => {
                    self.counters.malformed += 1
                }
            }
            LinkEvent::Rejected(e)
        })?;
        let msg = match decoded {
            Decoded::Whole(m) => m,
            Decoded::Half(h) if h.half == 0 => {
                self.halves.insert(h.kind, h);
                return Ok(None);
            }
            Decoded::Half(b) => {
                let Some(a) = self.halves.remove(&b.kind) else {
                    self.counters.mismatched += 1;
                    return Err(LinkEvent::Mismatched(b.kind));
                };
                join(&a, &b).ok_or_else(|| {
                    self.counters.mismatched += 1;
                    LinkEvent::Mismatched(b.kind)
                })?
            }
        };
        match Kind::of(&msg) {
            Some(kind) => {
                self.counters.messages += 1;
                self.got.push(kind);
            }
            None => self.counters.syncs += 1,
        }
        Ok(Some(msg))
    }

    /// Count a bus error.
    pub fn on_bus_error(&mut self, error: BusError) -> LinkEvent {
        self.counters.bus_errors += 1;
        LinkEvent::Bus(error)
    }

    /// Receive every frame waiting on `bus`.
    pub fn poll(&mut self, bus: &mut dyn CanBus) -> Polled {
        let mut out = Polled::default();
        // Bounded: a babbling bus cannot keep the control loop here forever.
        for _ in 0..4096 {
            match bus.try_recv() {
                Ok(Some(r)) => match self.on_frame(&r.frame) {
                    Ok(Some(m)) => out.messages.push(m),
                    Ok(None) => {}
                    Err(e) => out.events.push(e),
                },
                Ok(None) => break,
                Err(BusError::Closed) => {
                    out.events.push(self.on_bus_error(BusError::Closed));
                    break;
                }
                Err(e) => out.events.push(self.on_bus_error(e)),
            }
        }
        out
    }

    /// The cycle's deadline: report what is missing and whether the link is
    /// silent, then start the next cycle.
    pub fn end_cycle(&mut self) -> Vec<LinkEvent> {
        let mut events = Vec::new();
        for &kind in &self.expected {
            if !self.got.contains(&kind) {
                self.counters.missing += 1;
                events.push(LinkEvent::Missing(kind));
            }
        }
        if self.frames_this_cycle == 0 {
            self.silent += 1;
            self.counters.silent_cycles += 1;
            if self.silent >= self.silence_limit {
                events.push(LinkEvent::Silent {
                    cycles: self.silent,
                });
            }
        } else {
            self.silent = 0;
        }
        // A half left over belongs to a cycle that is over.
        for (kind, _) in std::mem::take(&mut self.halves) {
            self.counters.mismatched += 1;
            events.push(LinkEvent::Mismatched(kind));
        }
        self.got.clear();
        self.frames_this_cycle = 0;
        events
    }
}

#[cfg(test)]
mod tests {
    use super::super::bus::VirtualBus;
    use super::super::map::{Layout, encode};
    use super::*;

    fn feedback(layout: Layout) -> Vec<CanFrame> {
        encode(
            &Message::SlaveFeedback {
                joints: [0.1; 6],
                fault: false,
            },
            layout,
        )
        .unwrap()
    }

    #[test]
    fn complete_cycles_raise_no_events() {
        for layout in [Layout::Classic, Layout::Fd] {
            let mut m = LinkMonitor::new(&[Kind::SlaveFeedback]);
            let got: Vec<_> = feedback(layout)
                .iter()
                .filter_map(|f| m.on_frame(f).unwrap())
                .collect();
            assert_eq!(got.len(), 1);
            assert!(m.end_cycle().is_empty());
        }
    }

    #[test]
    fn missing_halves_and_messages_are_counted() {
        let mut m = LinkMonitor::new(&[Kind::SlaveFeedback, Kind::Wrench]);
        let frames = feedback(Layout::Classic);
        assert_eq!(m.on_frame(&frames[0]), Ok(None));
        let events = m.end_cycle();
        assert!(events.contains(&LinkEvent::Missing(Kind::SlaveFeedback)));
        assert!(events.contains(&LinkEvent::Missing(Kind::Wrench)));
        assert!(events.contains(&LinkEvent::Mismatched(Kind::SlaveFeedback)));
        // A lone second half.
        assert_eq!(
            m.on_frame(&frames[1]),
            Err(LinkEvent::Mismatched(Kind::SlaveFeedback))
        );
        let c = m.counters();
        assert_eq!((c.missing, c.mismatched), (2, 2));
    }

    #[test]
    fn bad_frames_are_counted_and_ignored() {
        let mut m = LinkMonitor::new(&[]);
        let unknown = CanFrame::classic(0x7AB, &[]).unwrap();
        let short = CanFrame::classic(super::super::map::id::WRENCH_A, &[0; 3]).unwrap();
        assert!(m.on_frame(&unknown).is_err());
        assert!(m.on_frame(&short).is_err());
        let c = m.counters();
        assert_eq!((c.unknown_ids, c.malformed, c.frames), (1, 1, 2));
    }

    #[test]
    fn a_longer_silence_limit_reports_later() {
        let mut m = LinkMonitor::new(&[]).with_silence_limit(5);
        let silent_at = (1..=10).find(|_| {
            m.end_cycle()
                .iter()
                .any(|e| matches!(e, LinkEvent::Silent { .. }))
        });
        assert_eq!(silent_at, Some(5));
    }

    #[test]
    fn a_silent_bus_is_reported_on_the_third_cycle() {
        let bus = VirtualBus::new(3);
        let mut node = bus.attach();
        let mut m = LinkMonitor::new(&[Kind::SlaveFeedback]);
        let mut silent_at = None;
        for cycle in 1..=5 {
            m.poll(&mut node);
            if m.end_cycle()
                .iter()
                .any(|e| matches!(e, LinkEvent::Silent { .. }))
            {
                silent_at.get_or_insert(cycle);
            }
        }
        assert_eq!(silent_at, Some(SILENCE_LIMIT));
    }

    #[test]
    fn bus_errors_become_events() {
        let bus = VirtualBus::new(3);
        let node = bus.attach();
        bus.inject_error(&node, BusError::Bus("bus-off".into()));
        let mut node = node;
        let mut m = LinkMonitor::new(&[]);
        let polled = m.poll(&mut node);
        assert_eq!(
            polled.events,
            vec![LinkEvent::Bus(BusError::Bus("bus-off".into()))]
        );
        assert_eq!(m.counters().bus_errors, 1);
    }
}
