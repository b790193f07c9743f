//! The bus trait every backend implements, and the in-process virtual bus.
//!
//! The virtual bus connects any number of nodes in one process: a frame sent
//! by one node is delivered to every other node (CAN is a broadcast medium),
//! after an optional delay, and may be lost with a set probability. Time is
//! the bus's own clock, advanced by whoever drives the simulation, so runs are
//! deterministic for a seed. Every transmitted frame can be logged.

use super::candump::LogEntry;
use super::frame::CanFrame;
use crate::faults::Corruption;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::VecDeque;
use std::sync::{Arc, Mutex, MutexGuard};

/// A frame and when it arrived (seconds on the bus's clock).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Received {
    pub frame: CanFrame,
    pub timestamp: f64,
}

/// What can go wrong on a bus. Each is counted by the link monitor.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum BusError {
    /// An error frame or controller error (bus-off, error passive, ...).
    #[error("bus error: {0}")]
    Bus(String),
    /// The transmit queue is full.
    #[error("transmit queue full")]
    Full,
    /// The interface went away.
    #[error("bus closed")]
    Closed,
    /// The operating system refused the operation.
    #[error("CAN I/O: {0}")]
    Io(String),
}

/// A CAN interface: send frames, receive the frames others sent.
pub trait CanBus: Send {
    fn send(&mut self, frame: &CanFrame) -> Result<(), BusError>;
    /// The next received frame, if one is waiting; never blocks.
    fn try_recv(&mut self) -> Result<Option<Received>, BusError>;
}

/// Loss, corruption, delay and error injection on a virtual bus.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Faults {
    /// Probability that a frame is lost for every receiver.
    pub loss: f64,
    /// Probability that a frame reaches every receiver damaged.
    pub corrupt: f64,
    /// How a corrupted frame is damaged.
    pub corruption: Corruption,
    /// Delivery delay, seconds.
    pub delay: f64,
    /// Extra uniformly distributed delay, seconds.
    pub jitter: f64,
}

impl Default for Faults {
    fn default() -> Self {
        Faults {
            loss: 0.0,
            corrupt: 0.0,
            corruption: Corruption::default(),
            delay: 0.0,
            jitter: 0.0,
        }
    }
}

/// What one node put on the bus and what reached it: the per-link
/// accounting that shows nothing is lost but what a fault dropped.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct NodeCounts {
    /// Frames this node transmitted.
    pub sent: u64,
    /// Of those, frames the injected loss dropped.
    pub lost: u64,
    /// Of those, frames the injected corruption damaged.
    pub corrupted: u64,
    /// Frames queued for this node (every other node's, after loss).
    pub delivered: u64,
    /// Frames this node took off the bus.
    pub received: u64,
}

struct Pending {
    at: f64,
    frame: CanFrame,
}

struct Inner {
    now: f64,
    faults: Faults,
    rng: ChaCha8Rng,
    queues: Vec<VecDeque<Pending>>,
    /// Per node: where its frames go instead of its queue (an outlet node).
    outlets: Vec<Option<std::sync::mpsc::Sender<Received>>>,
    /// Error injected for a node's next receive.
    errors: Vec<Option<BusError>>,
    log: Option<(String, Vec<LogEntry>)>,
    sent: u64,
    lost: u64,
    nodes: Vec<NodeCounts>,
}

/// An in-process CAN bus; cheap to clone (all clones are the same bus).
#[derive(Clone)]
pub struct VirtualBus {
    inner: Arc<Mutex<Inner>>,
}

/// One node on a [`VirtualBus`].
pub struct VirtualNode {
    bus: VirtualBus,
    index: usize,
}

impl VirtualBus {
    /// A bus with no faults and a seeded random source for the injected ones.
    pub fn new(seed: u64) -> Self {
        VirtualBus {
            inner: Arc::new(Mutex::new(Inner {
                now: 0.0,
                faults: Faults::default(),
                rng: ChaCha8Rng::seed_from_u64(seed),
                queues: Vec::new(),
                outlets: Vec::new(),
                errors: Vec::new(),
                log: None,
                sent: 0,
                lost: 0,
                nodes: Vec::new(),
            })),
        }
    }

    fn lock(&self) -> MutexGuard<'_, Inner> {
        // A panic in another thread while holding the lock leaves the queues
        // consistent (every update is a single push or pop), so recover.
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Attach a new node.
    pub fn attach(&self) -> VirtualNode {
        let mut inner = self.lock();
        inner.queues.push(VecDeque::new());
        inner.outlets.push(None);
        inner.errors.push(None);
        inner.nodes.push(NodeCounts::default());
        VirtualNode {
            bus: self.clone(),
            index: inner.queues.len() - 1,
        }
    }

    /// Attach an outlet: a node whose frames (every other node's) are
    /// handed out on the channel as they are transmitted, not queued, so
    /// that a bridge can carry them to a bus on another host without
    /// polling. What it sends is delivered to the others as usual.
    pub fn attach_outlet(&self) -> (VirtualNode, std::sync::mpsc::Receiver<Received>) {
        let node = self.attach();
        let (tx, rx) = std::sync::mpsc::channel();
        self.lock().outlets[node.index] = Some(tx);
        (node, rx)
    }

    pub fn set_faults(&self, faults: Faults) {
        self.lock().faults = faults;
    }

    /// Advance the bus clock (seconds); frames due by then become receivable.
    pub fn advance_to(&self, t: f64) {
        let mut inner = self.lock();
        inner.now = inner.now.max(t);
    }

    pub fn now(&self) -> f64 {
        self.lock().now
    }

    /// Make node `node`'s next receive fail with `error` (an error frame).
    pub fn inject_error(&self, node: &VirtualNode, error: BusError) {
        self.lock().errors[node.index] = Some(error);
    }

    /// Start logging every transmitted frame as interface `iface`.
    pub fn start_log(&self, iface: &str) {
        self.lock().log = Some((iface.to_string(), Vec::new()));
    }

    /// The frames logged so far (transmission time, not delivery time).
    pub fn take_log(&self) -> Vec<LogEntry> {
        self.lock()
            .log
            .as_mut()
            .map(|(_, entries)| std::mem::take(entries))
            .unwrap_or_default()
    }

    /// Frames sent and frames lost to injection so far.
    pub fn counts(&self) -> (u64, u64) {
        let inner = self.lock();
        (inner.sent, inner.lost)
    }

    /// What node `index` (in order of attachment, from 0) sent and received.
    pub fn node_counts(&self, index: usize) -> NodeCounts {
        self.lock().nodes.get(index).copied().unwrap_or_default()
    }

    fn transmit(&self, from: usize, frame: &CanFrame) {
        let mut inner = self.lock();
        let Inner {
            now,
            faults,
            rng,
            queues,
            outlets,
            log,
            sent,
            lost,
            nodes,
            ..
        } = &mut *inner;
        *sent += 1;
        nodes[from].sent += 1;
        if let Some((iface, entries)) = log {
            entries.push(LogEntry {
                timestamp: *now,
                iface: iface.clone(),
                frame: *frame,
            });
        }
        if faults.loss > 0.0 && rng.random::<f64>() < faults.loss {
            *lost += 1;
            nodes[from].lost += 1;
            return;
        }
        let frame = if faults.corrupt > 0.0 && rng.random::<f64>() < faults.corrupt {
            nodes[from].corrupted += 1;
            faults.corruption.apply(frame)
        } else {
            *frame
        };
        let jitter = if faults.jitter > 0.0 {
            rng.random::<f64>() * faults.jitter
        } else {
            0.0
        };
        let at = *now + faults.delay + jitter;
        for (i, q) in queues.iter_mut().enumerate() {
            if i != from {
                if let Some(outlet) = &outlets[i] {
                    // A closed outlet (its bridge gone) drops the frame.
                    if outlet
                        .send(Received {
                            frame,
                            timestamp: at,
                        })
                        .is_ok()
                    {
                        nodes[i].delivered += 1;
                        nodes[i].received += 1;
                    }
                    continue;
                }
                // Keep each queue in delivery order (jitter may reorder).
                let pos = q.iter().rposition(|p| p.at <= at).map_or(0, |p| p + 1);
                q.insert(pos, Pending { at, frame });
                nodes[i].delivered += 1;
            }
        }
    }

    fn receive(&self, node: usize) -> Result<Option<Received>, BusError> {
        let mut inner = self.lock();
        if let Some(err) = inner.errors[node].take() {
            return Err(err);
        }
        let now = inner.now;
        let q = &mut inner.queues[node];
        let got = match q.front() {
            Some(p) if p.at <= now + 1e-12 => q.pop_front().map(|p| Received {
                frame: p.frame,
                timestamp: p.at,
            }),
            _ => None,
        };
        if got.is_some() {
            inner.nodes[node].received += 1;
        }
        Ok(got)
    }
}

impl VirtualNode {
    /// The bus this node is on.
    pub fn bus(&self) -> &VirtualBus {
        &self.bus
    }

    /// This node's place on its bus (0 for the first attached).
    pub fn index(&self) -> usize {
        self.index
    }
}

impl CanBus for VirtualNode {
    fn send(&mut self, frame: &CanFrame) -> Result<(), BusError> {
        self.bus.transmit(self.index, frame);
        Ok(())
    }

    fn try_recv(&mut self) -> Result<Option<Received>, BusError> {
        self.bus.receive(self.index)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(id: u32) -> CanFrame {
        CanFrame::classic(id, &[id as u8]).unwrap()
    }

    fn drain(node: &mut VirtualNode) -> Vec<u32> {
        std::iter::from_fn(|| node.try_recv().unwrap().map(|r| r.frame.id())).collect()
    }

    #[test]
    fn frames_are_broadcast_to_every_other_node() {
        let bus = VirtualBus::new(1);
        let (mut a, mut b, mut c) = (bus.attach(), bus.attach(), bus.attach());
        a.send(&frame(1)).unwrap();
        b.send(&frame(2)).unwrap();
        assert_eq!(drain(&mut a), vec![2]);
        assert_eq!(drain(&mut b), vec![1]);
        assert_eq!(drain(&mut c), vec![1, 2]);
    }

    #[test]
    fn an_outlet_hands_out_the_others_frames_as_they_are_sent() {
        let bus = VirtualBus::new(1);
        let (mut a, mut b) = (bus.attach(), bus.attach());
        let (mut outlet, frames) = bus.attach_outlet();
        a.send(&frame(1)).unwrap();
        outlet.send(&frame(3)).unwrap();
        b.send(&frame(2)).unwrap();
        let got: Vec<u32> = frames.try_iter().map(|r| r.frame.id()).collect();
        assert_eq!(got, vec![1, 2], "the outlet's own frame is not handed back");
        assert!(
            outlet.try_recv().unwrap().is_none(),
            "nothing is queued for it"
        );
        assert_eq!(drain(&mut a), vec![3, 2]);
        assert_eq!(drain(&mut b), vec![1, 3]);
        assert_eq!(bus.node_counts(2).received, 2);
    }

    #[test]
    fn delay_holds_frames_until_the_clock_reaches_them() {
        let bus = VirtualBus::new(1);
        bus.set_faults(Faults {
            delay: 0.002,
            ..Faults::default()
        });
        let (mut a, mut b) = (bus.attach(), bus.attach());
        a.send(&frame(1)).unwrap();
        bus.advance_to(0.001);
        assert!(drain(&mut b).is_empty());
        bus.advance_to(0.002);
        let r: Vec<_> = std::iter::from_fn(|| b.try_recv().unwrap()).collect();
        assert_eq!(r.len(), 1);
        assert!((r[0].timestamp - 0.002).abs() < 1e-12);
    }

    #[test]
    fn loss_is_seeded_and_about_the_set_rate() {
        let run = |seed| {
            let bus = VirtualBus::new(seed);
            bus.set_faults(Faults {
                loss: 0.25,
                ..Faults::default()
            });
            let (mut a, mut b) = (bus.attach(), bus.attach());
            for i in 0..4000 {
                a.send(&frame(i % 0x7FF)).unwrap();
            }
            (drain(&mut b).len(), bus.counts())
        };
        let (got, (sent, lost)) = run(7);
        assert_eq!(sent, 4000);
        assert_eq!(got as u64 + lost, 4000);
        assert!((800..1200).contains(&lost), "{lost}");
        assert_eq!(run(7).0, got, "same seed, same losses");
    }

    #[test]
    fn corruption_and_loss_are_counted_per_node() {
        let bus = VirtualBus::new(3);
        bus.set_faults(Faults {
            loss: 0.1,
            corrupt: 0.2,
            corruption: Corruption::BadLength,
            ..Faults::default()
        });
        let (mut a, mut b) = (bus.attach(), bus.attach());
        let mut damaged = 0;
        for i in 0..2000 {
            a.send(&frame(i % 0x7FF)).unwrap();
            while let Some(r) = b.try_recv().unwrap() {
                damaged += usize::from(r.frame.is_empty());
            }
        }
        let (ca, cb) = (bus.node_counts(a.index()), bus.node_counts(b.index()));
        assert_eq!(ca.sent, 2000);
        assert!((120..280).contains(&ca.lost), "{ca:?}");
        assert!((280..440).contains(&ca.corrupted), "{ca:?}");
        assert_eq!(damaged as u64, ca.corrupted);
        assert_eq!(cb.delivered, ca.sent - ca.lost);
        assert_eq!(cb.received, cb.delivered);
        assert_eq!(ca.received, 0);
    }

    #[test]
    fn injected_errors_reach_the_node_once() {
        let bus = VirtualBus::new(1);
        let (mut a, mut b) = (bus.attach(), bus.attach());
        bus.inject_error(&b, BusError::Bus("error passive".into()));
        a.send(&frame(3)).unwrap();
        assert!(b.try_recv().is_err());
        assert_eq!(drain(&mut b), vec![3]);
    }

    #[test]
    fn the_log_records_every_transmission() {
        let bus = VirtualBus::new(1);
        bus.start_log("vcan0");
        let mut a = bus.attach();
        bus.advance_to(1.5);
        a.send(&frame(0x10)).unwrap();
        let log = bus.take_log();
        assert_eq!(log.len(), 1);
        assert_eq!(log[0].iface, "vcan0");
        assert!((log[0].timestamp - 1.5).abs() < 1e-12);
    }
}
