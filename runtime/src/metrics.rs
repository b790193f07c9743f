//! Metrics of one process: queue depth, queueing and dispatch latency, timer
//! lateness (HdrHistogram, nanoseconds, 3 significant figures), and per-timer
//! tick and miss counts.

use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use hdrhistogram::Histogram;

use crate::clock::to_nanos;
use crate::timer::TimerStats;

/// The largest value the latency histograms keep exactly (longer ones are
/// recorded as this): 100 s.
const MAX_NANOS: u64 = 100_000_000_000;

fn histogram(max: u64) -> Histogram<u64> {
    Histogram::new_with_bounds(1, max, 3).expect("constant histogram bounds are valid")
}

/// A snapshot of one process's metrics.
#[derive(Clone, Debug)]
pub struct ProcessMetrics {
    /// Mailbox length seen each time an event was taken (after taking it).
    pub queue_depth: Histogram<u64>,
    /// Time from queueing to the start of dispatch, ns (post-to-dispatch).
    pub queue_latency: Histogram<u64>,
    /// Time the machine took per dispatched event (whole chain), ns.
    pub dispatch_latency: Histogram<u64>,
    /// How late timer ticks were dispatched, ns (timer jitter).
    pub timer_lateness: Histogram<u64>,
    /// One entry per timer given to the process, in the order given.
    pub timers: Vec<TimerStats>,
    /// All timers armed at run time ([`crate::Address::arm`]) together.
    pub armed_timers: TimerStats,
    /// Actions that panicked.
    pub panics: u64,
}

impl ProcessMetrics {
    pub(crate) fn new(timers: Vec<TimerStats>) -> Self {
        ProcessMetrics {
            queue_depth: histogram(1 << 24),
            queue_latency: histogram(MAX_NANOS),
            dispatch_latency: histogram(MAX_NANOS),
            timer_lateness: histogram(MAX_NANOS),
            timers,
            armed_timers: TimerStats {
                event: "(armed at run time)".to_string(),
                ..TimerStats::default()
            },
            panics: 0,
        }
    }

    /// Deadline misses over all timers.
    pub fn deadline_misses(&self) -> u64 {
        self.timers.iter().map(|t| t.misses).sum::<u64>() + self.armed_timers.misses
    }
}

/// The process's metrics, written by the process, read by anyone.
#[derive(Clone, Debug)]
pub(crate) struct MetricsCell {
    inner: Arc<Mutex<ProcessMetrics>>,
}

impl MetricsCell {
    pub fn new(metrics: ProcessMetrics) -> Self {
        MetricsCell {
            inner: Arc::new(Mutex::new(metrics)),
        }
    }

    pub fn lock(&self) -> MutexGuard<'_, ProcessMetrics> {
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    pub fn snapshot(&self) -> ProcessMetrics {
        self.lock().clone()
    }
}

pub(crate) fn record(h: &mut Histogram<u64>, d: Duration) {
    h.saturating_record(to_nanos(d).max(1));
}
