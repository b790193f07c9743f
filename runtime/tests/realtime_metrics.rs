//! Real-time mode degrades cleanly; metrics count what happened.

use std::time::Duration;

use runtime::testing::{Demo, DemoEvent};
use runtime::{Process, RealTime, StopMode, Threads, realtime};

#[test]
fn realtime_is_granted_or_refused_with_a_reason() {
    // A short-lived thread so a granted SCHED_FIFO affects nothing else;
    // memory locking is left out (it would lock the whole test binary).
    let report = std::thread::spawn(|| {
        realtime::apply(&RealTime {
            priority: 10,
            lock_memory: false,
        })
    })
    .join()
    .expect("thread");
    assert!(report.memory_locked.is_ok());
    if let Err(reason) = &report.fifo {
        assert!(reason.contains("SCHED_FIFO"), "{reason}");
    }
}

#[test]
fn a_process_asking_for_realtime_runs_either_way() {
    let mut threads = Threads::new();
    let a = threads
        .spawn(
            Process::<Demo>::new("rt", Demo::default(), 0).realtime(RealTime {
                priority: 10,
                lock_memory: false,
            }),
        )
        .expect("spawn");
    assert_eq!(
        a.send(DemoEvent::Get, 0, Duration::from_secs(5)),
        Ok(runtime::Reply::Ok)
    );
    threads.shutdown(StopMode::Drain);
}

#[test]
fn metrics_count_queueing_dispatch_and_depth() {
    let mut threads = Threads::new();
    let a = threads
        .spawn(Process::<Demo>::new("a", Demo::default(), 0))
        .expect("spawn");
    // Queue 20 events behind a 50 ms busy event so depths and waits are seen.
    let busy = a.request(DemoEvent::Work, 50_000).expect("room");
    for _ in 0..20 {
        a.post(DemoEvent::Tick, 0).expect("room");
    }
    busy.wait(Duration::from_secs(5)).expect("answered");
    assert_eq!(
        a.send(DemoEvent::Get, 0, Duration::from_secs(5)),
        Ok(runtime::Reply::Ok)
    );
    let m = a.metrics();
    assert_eq!(m.dispatch_latency.len(), 23, "start + 22 events");
    assert_eq!(m.queue_latency.len(), 22);
    assert_eq!(m.queue_depth.len(), 22);
    assert!(m.queue_depth.max() >= 10, "depth {}", m.queue_depth.max());
    assert!(
        m.dispatch_latency.max() >= 4_000_000,
        "the busy event took 5 ms"
    );
    assert!(m.queue_latency.max() >= 1_000_000, "ticks waited behind it");
    threads.shutdown(StopMode::Drain);
}
