//! 1 kHz loop lateness: a `Threads` process on a 1 ms timer beside a bare
//! `clock_nanosleep(TIMER_ABSTIME)` loop, in the same run, each with normal
//! scheduling and with SCHED_FIFO (when permitted).
//!
//! ```sh
//! cargo run --release -p runtime --example loop_lateness -- [SECONDS]
//! ```
//!
//! Prints p50 / p99 / max lateness (microseconds) per loop, with ticks the
//! runtime skipped counted one period late, and the ratio of
//! the runtime's p99 to the bare loop's (goal: within 1.2x).

use hdrhistogram::Histogram;
use runtime::testing::{Demo, DemoEvent};
use runtime::{Process, RealTime, StopMode, Threads, Timer};
use std::time::Duration;

const PERIOD: Duration = Duration::from_millis(1);

fn histogram() -> Histogram<u64> {
    Histogram::new_with_bounds(1, 10_000_000_000, 3).expect("valid bounds")
}

/// The runtime's timer: one process ticked every millisecond for `seconds`.
/// Returns the lateness, skipped ticks counted a period late, and how many
/// ticks were skipped.
fn runtime_loop(seconds: f64, fifo: Option<RealTime>) -> (Histogram<u64>, u64) {
    let mut threads = Threads::new();
    let mut process = Process::<Demo>::new("loop", Demo::default(), 0).timer(Timer::every(
        PERIOD,
        DemoEvent::Tick,
        0,
    ));
    if let Some(rt) = fifo {
        process = process.realtime(rt);
    }
    let address = threads.spawn(process).expect("spawn");
    std::thread::sleep(Duration::from_secs_f64(seconds));
    let metrics = address.metrics();
    threads.shutdown(StopMode::Refuse);
    // A tick the timer dropped because its whole period had passed was at
    // least one period late: count it so, or the runtime's histogram would
    // look better than the bare loop's, which records every tick.
    let mut lateness = metrics.timer_lateness;
    let skipped: u64 = metrics.timers.iter().map(|t| t.skipped).sum();
    lateness
        .record_n(PERIOD.as_nanos() as u64, skipped)
        .expect("a period is within the histogram's bounds");
    (lateness, skipped)
}

/// The reference: a thread sleeping to absolute deadlines 1 ms apart.
fn bare_loop(seconds: f64, fifo: Option<RealTime>) -> Histogram<u64> {
    std::thread::spawn(move || {
        if let Some(rt) = fifo {
            let _ = runtime::realtime::apply(&rt);
        }
        let mut h = histogram();
        let now = || {
            let mut ts = libc::timespec {
                tv_sec: 0,
                tv_nsec: 0,
            };
            // SAFETY: clock_gettime writes the timespec it is given.
            unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
            ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
        };
        let period = PERIOD.as_nanos() as u64;
        let ticks = (seconds * 1e3) as u64;
        let mut due = now() + period;
        for _ in 0..ticks {
            let ts = libc::timespec {
                tv_sec: (due / 1_000_000_000) as libc::time_t,
                tv_nsec: (due % 1_000_000_000) as libc::c_long,
            };
            // SAFETY: an absolute sleep on the monotonic clock; no out-pointer.
            unsafe {
                libc::clock_nanosleep(
                    libc::CLOCK_MONOTONIC,
                    libc::TIMER_ABSTIME,
                    &ts,
                    std::ptr::null_mut(),
                )
            };
            h.saturating_record(now().saturating_sub(due).max(1));
            due += period;
        }
        h
    })
    .join()
    .expect("the bare loop ran")
}

fn us(h: &Histogram<u64>, q: f64) -> f64 {
    h.value_at_quantile(q) as f64 * 1e-3
}

fn main() {
    let seconds: f64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(5.0);
    let rt = RealTime {
        priority: 80,
        lock_memory: false,
    };
    let granted = runtime::realtime::probe(&rt);
    println!(
        "1 kHz loop lateness over {seconds} s per loop, us (p50 / p99 / max); SCHED_FIFO here: {}",
        granted.describe(&rt)
    );
    for (label, fifo) in [("normal", None), ("SCHED_FIFO", Some(rt))] {
        let bare = bare_loop(seconds, fifo);
        let (threads, skipped) = runtime_loop(seconds, fifo);
        for (name, h, skipped) in [
            ("bare clock_nanosleep", &bare, 0),
            ("runtime Threads", &threads, skipped),
        ] {
            println!(
                "  {label:<10} {name:<21} {:8.1} / {:8.1} / {:8.1}  ({} ticks, {skipped} skipped)",
                us(h, 0.5),
                us(h, 0.99),
                h.max() as f64 * 1e-3,
                h.len()
            );
        }
        println!(
            "  {label:<10} p99 ratio runtime / bare: {:.2}",
            us(&threads, 0.99) / us(&bare, 0.99).max(1e-3)
        );
    }
}
