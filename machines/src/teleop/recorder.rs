//! A recorder on the link: every frame the controller sends or receives on
//! a bus, logged with the interface's name and the time since the start
//! (what `rig --can-log FILE` writes, in candump's log format). The virtual
//! bus keeps its own log; this is the same record for real interfaces.

use drivers::can::candump::LogEntry;
use drivers::can::{BusError, CanBus, CanFrame, Received};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// The frames recorded so far, shared by every recorded bus of a link.
#[derive(Clone, Default)]
pub struct CanLog(Arc<Mutex<Vec<LogEntry>>>);

impl CanLog {
    /// Take everything recorded so far, in the order it happened.
    pub fn take(&self) -> Vec<LogEntry> {
        self.0
            .lock()
            .map(|mut l| std::mem::take(&mut *l))
            .unwrap_or_default()
    }

    fn push(&self, entry: LogEntry) {
        if let Ok(mut l) = self.0.lock() {
            l.push(entry);
        }
    }
}

/// `B` with its traffic recorded into a [`CanLog`] (or not, when `log` is none).
pub struct Recorded<B> {
    bus: B,
    iface: String,
    log: Option<CanLog>,
    start: Instant,
}

impl<B: CanBus> Recorded<B> {
    /// `bus`, named `iface` in the log, recorded into `log` from `start`.
    pub fn new(bus: B, iface: &str, log: Option<CanLog>, start: Instant) -> Self {
        Recorded {
            bus,
            iface: iface.to_string(),
            log,
            start,
        }
    }

    fn record(&self, frame: &CanFrame) {
        if let Some(log) = &self.log {
            log.push(LogEntry {
                timestamp: self.start.elapsed().as_secs_f64(),
                iface: self.iface.clone(),
                frame: *frame,
            });
        }
    }
}

impl<B: CanBus> CanBus for Recorded<B> {
    fn send(&mut self, frame: &CanFrame) -> Result<(), BusError> {
        self.bus.send(frame)?;
        self.record(frame);
        Ok(())
    }

    fn try_recv(&mut self) -> Result<Option<Received>, BusError> {
        let received = self.bus.try_recv()?;
        if let Some(r) = &received {
            self.record(&r.frame);
        }
        Ok(received)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use drivers::can::VirtualBus;

    #[test]
    fn what_goes_both_ways_is_recorded_in_order() {
        let bus = VirtualBus::new(3);
        let log = CanLog::default();
        let start = Instant::now();
        let mut ours = Recorded::new(bus.attach(), "can0", Some(log.clone()), start);
        let mut theirs = bus.attach();
        let out = CanFrame::classic(0x10, &[1, 2]).unwrap();
        let back = CanFrame::classic(0x20, &[3]).unwrap();
        ours.send(&out).unwrap();
        assert_eq!(theirs.try_recv().unwrap().map(|r| r.frame), Some(out));
        theirs.send(&back).unwrap();
        assert_eq!(ours.try_recv().unwrap().map(|r| r.frame), Some(back));
        let entries = log.take();
        let frames: Vec<_> = entries
            .iter()
            .map(|e| (e.iface.as_str(), e.frame))
            .collect();
        assert_eq!(frames, [("can0", out), ("can0", back)]);
        assert!(entries[0].timestamp <= entries[1].timestamp);
        assert!(log.take().is_empty());
        // Not recording: the frames still pass.
        let mut quiet = Recorded::new(bus.attach(), "can0", None, start);
        quiet.send(&out).unwrap();
        assert!(log.take().is_empty());
    }
}
