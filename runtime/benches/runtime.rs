//! Runtime benchmarks: post-to-dispatch latency between threads, events per
//! second through one process, send/reply round trip, and 1 kHz timer
//! lateness with and without a load thread. Percentiles are measured with
//! HdrHistogram (the processes' own metrics, or a histogram here) and printed
//! after criterion's own figures.
//!
//! `cargo bench -p runtime -- --warm-up-time 1 --measurement-time 3`

use std::hint::black_box;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use criterion::{Criterion, Throughput, criterion_group};
use hdrhistogram::Histogram;
use runtime::testing::{Demo, DemoEvent, Probe};
use runtime::{Process, RealTime, SendError, StopMode, Threads, Timer};

static FIGURES: Mutex<Vec<String>> = Mutex::new(Vec::new());

fn figure(line: String) {
    FIGURES.lock().unwrap_or_else(|e| e.into_inner()).push(line);
}

fn us(ns: u64) -> f64 {
    ns as f64 / 1000.0
}

fn percentiles(name: &str, h: &Histogram<u64>) {
    if h.is_empty() {
        return; // filtered out of this run
    }
    figure(format!(
        "{name:<40} n={:>8}  p50={:>8.1} us  p99={:>8.1} us  max={:>9.1} us",
        h.len(),
        us(h.value_at_quantile(0.5)),
        us(h.value_at_quantile(0.99)),
        us(h.max())
    ));
}

fn wait_until(f: impl Fn() -> bool) {
    let start = Instant::now();
    while !f() {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "benchmark stalled"
        );
        std::hint::spin_loop();
    }
}

/// One event at a time to a receive-blocked process: the wake-up latency,
/// with normal scheduling and with the receiver at SCHED_FIFO (if permitted).
fn post_to_dispatch(c: &mut Criterion) {
    for (label, rt) in [
        ("post_to_dispatch (paced, receiver blocked)", false),
        ("post_to_dispatch (paced, receiver SCHED_FIFO)", true),
    ] {
        let probe = Probe::default();
        let mut threads = Threads::new();
        let mut process = Process::<Demo>::new("latency", Demo::new(probe.clone()), 0);
        if rt {
            process = process.realtime(RealTime {
                priority: 50,
                lock_memory: false,
            });
        }
        let a = threads.spawn(process).expect("spawn");
        let mut group = c.benchmark_group("latency");
        group.sample_size(20);
        group.bench_function(label, |b| {
            b.iter_custom(|iters| {
                let start = Instant::now();
                for _ in 0..iters {
                    let before = probe.events();
                    a.post(DemoEvent::Tick, 0).expect("room");
                    wait_until(|| probe.events() > before);
                    // Let the receiver block again before the next post.
                    std::thread::sleep(Duration::from_micros(50));
                }
                start.elapsed()
            })
        });
        group.finish();
        percentiles(label, &a.metrics().queue_latency);
        threads.shutdown(StopMode::Drain);
    }
}

/// Back-to-back posts through one process.
fn throughput(c: &mut Criterion) {
    let probe = Probe::default();
    let mut threads = Threads::new();
    let a = threads
        .spawn(Process::<Demo>::new("throughput", Demo::new(probe.clone()), 0).capacity(4096))
        .expect("spawn");
    let mut group = c.benchmark_group("throughput");
    group.throughput(Throughput::Elements(1));
    let mut best = 0.0f64;
    group.bench_function("events through one process", |b| {
        b.iter_custom(|iters| {
            let target = probe.events() + iters;
            let start = Instant::now();
            for _ in 0..iters {
                while let Err(SendError::Full { .. }) = a.post(DemoEvent::Tick, 0) {
                    std::hint::spin_loop();
                }
            }
            wait_until(|| probe.events() >= target);
            let elapsed = start.elapsed();
            if iters >= 10_000 {
                best = best.max(iters as f64 / elapsed.as_secs_f64());
            }
            elapsed
        })
    });
    group.finish();
    figure(format!(
        "{:<40} {:.2} M events/s (best batch)",
        "events through one process",
        best / 1e6
    ));
    percentiles("  queueing under that load", &a.metrics().queue_latency);
    threads.shutdown(StopMode::Drain);
}

/// QNX-style Send/Receive/Reply round trip.
fn round_trip(c: &mut Criterion) {
    let mut threads = Threads::new();
    let a = threads
        .spawn(Process::<Demo>::new("reply", Demo::default(), 0))
        .expect("spawn");
    let mut h = Histogram::<u64>::new_with_bounds(1, 10_000_000_000, 3).expect("bounds");
    c.bench_function("send/reply round trip", |b| {
        b.iter(|| {
            let start = Instant::now();
            let answer = a.send(DemoEvent::Get, 0, Duration::from_secs(1));
            h.saturating_record(start.elapsed().as_nanos() as u64);
            black_box(answer)
        })
    });
    percentiles("send/reply round trip", &h);
    threads.shutdown(StopMode::Drain);
}

/// A 1 kHz timer's lateness, optionally with a busy thread and real-time mode.
fn timer_lateness(c: &mut Criterion) {
    for (label, load, rt) in [
        ("1 kHz timer lateness, idle", false, false),
        ("1 kHz timer lateness, load thread", true, false),
        ("1 kHz timer lateness, load + SCHED_FIFO", true, true),
    ] {
        let probe = Probe::default();
        let mut threads = Threads::new();
        let mut process = Process::<Demo>::new("timer", Demo::new(probe.clone()), 0)
            .timer(Timer::every(Duration::from_millis(1), DemoEvent::Tick, 0));
        if rt {
            process = process.realtime(RealTime {
                priority: 50,
                lock_memory: false,
            });
        }
        let a = threads.spawn(process).expect("spawn");
        let stop = AtomicBool::new(false);
        std::thread::scope(|scope| {
            if load {
                scope.spawn(|| {
                    let mut x = 0u64;
                    while !stop.load(Ordering::Relaxed) {
                        x = black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
                    }
                });
            }
            let mut group = c.benchmark_group("timer");
            group.sample_size(10);
            group.bench_function(label, |b| {
                b.iter_custom(|iters| {
                    let target = probe.ticks() + iters;
                    let start = Instant::now();
                    while probe.ticks() < target {
                        std::thread::sleep(Duration::from_micros(200));
                    }
                    start.elapsed()
                })
            });
            group.finish();
            stop.store(true, Ordering::Relaxed);
        });
        let m = a.metrics();
        percentiles(label, &m.timer_lateness);
        if m.timers[0].fired > 10 {
            figure(format!(
                "{:<40} misses={} skipped={} of {} ticks",
                "", m.timers[0].misses, m.timers[0].skipped, m.timers[0].fired
            ));
        }
        threads.shutdown(StopMode::Drain);
    }
}

criterion_group!(
    benches,
    post_to_dispatch,
    throughput,
    round_trip,
    timer_lateness
);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    eprintln!("\nruntime figures (HdrHistogram):");
    for line in FIGURES.lock().unwrap_or_else(|e| e.into_inner()).iter() {
        eprintln!("  {line}");
    }
}
