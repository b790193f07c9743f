//! Full mailboxes, shutdown draining and refusing.

use std::time::Duration;

use runtime::testing::{Demo, DemoEvent, Probe};
use runtime::{Process, Reply, SendError, Sim, Status, StopMode, Threads};

#[test]
fn a_full_mailbox_rejects_without_blocking() {
    let mut sim = Sim::new();
    let a = sim.add(Process::<Demo>::new("a", Demo::default(), 0).capacity(4));
    assert_eq!(a.capacity(), 4);
    for _ in 0..4 {
        a.post(DemoEvent::Tick, 0).expect("room");
    }
    assert_eq!(a.queue_len(), 4);
    assert!(
        matches!(a.post(DemoEvent::Tick, 0), Err(SendError::Full { ref process }) if &**process == "a")
    );
    assert!(matches!(
        a.request(DemoEvent::Get, 0),
        Err(SendError::Full { .. })
    ));
    sim.settle();
    assert_eq!(a.queue_len(), 0);
    a.post(DemoEvent::Tick, 0).expect("room again");
    let counters = a.counters();
    assert_eq!((counters.accepted, counters.rejected), (5, 2));
}

#[test]
fn a_busy_thread_fills_its_mailbox_and_senders_get_full() {
    let mut threads = Threads::new();
    let a = threads
        .spawn(Process::<Demo>::new("a", Demo::default(), 0).capacity(2))
        .expect("spawn");
    // Keep the process busy for 300 ms, then fill the mailbox.
    let mut busy = a.request(DemoEvent::Work, 300_000).expect("queued");
    let start = std::time::Instant::now();
    while a.queue_len() > 0 && start.elapsed() < Duration::from_secs(5) {
        std::thread::yield_now();
    }
    let mut full = 0;
    for _ in 0..10 {
        if let Err(SendError::Full { .. }) = a.post(DemoEvent::Tick, 0) {
            full += 1;
        }
    }
    assert!(full >= 8, "only {full} posts saw a full mailbox");
    assert!(matches!(
        a.send(DemoEvent::Get, 0, Duration::from_secs(1)),
        Err(SendError::Full { .. })
    ));
    assert_eq!(
        busy.try_answer().map_or(Ok(Reply::Ok), |a| a),
        Ok(Reply::Ok)
    );
    threads.shutdown(StopMode::Drain);
}

#[test]
fn shutdown_drains_every_queued_event() {
    let probe = Probe::default();
    let mut sim = Sim::new();
    let a = sim.add(Process::<Demo>::new("a", Demo::new(probe.clone()), 0));
    for _ in 0..10 {
        a.post(DemoEvent::Tick, 0).expect("room");
    }
    let mut pending = a.request(DemoEvent::Get, 0).expect("room");
    let reports = sim.shutdown(StopMode::Drain);
    assert_eq!(reports[0].drained, 11);
    assert!(reports[0].refused.is_empty());
    assert_eq!(probe.ticks(), 10);
    assert_eq!(pending.try_answer(), Some(Ok(Reply::Ok)));
    assert_eq!(reports[0].status, Status::Stopped);
}

#[test]
fn shutdown_refusing_reports_every_queued_event() {
    let probe = Probe::default();
    let mut sim = Sim::new();
    let a = sim.add(Process::<Demo>::new("a", Demo::new(probe.clone()), 0));
    a.post(DemoEvent::Tick, 0).expect("room");
    let mut pending = a.request(DemoEvent::Get, 0).expect("room");
    a.post(DemoEvent::Toggle, 0).expect("room");
    let reports = sim.shutdown(StopMode::Refuse);
    assert_eq!(reports[0].refused, ["Tick", "Get", "Toggle"]);
    assert_eq!(reports[0].drained, 0);
    assert_eq!(probe.events(), 0);
    assert!(matches!(
        pending.try_answer(),
        Some(Err(SendError::Stopped { .. }))
    ));
    let c = reports[0].counters;
    assert_eq!(c.accepted, c.dispatched + c.refused);
}

#[test]
fn threads_shutdown_refuses_what_a_busy_process_has_queued() {
    let mut threads = Threads::new();
    let a = threads
        .spawn(Process::<Demo>::new("a", Demo::default(), 0))
        .expect("spawn");
    let _busy = a.request(DemoEvent::Work, 300_000).expect("queued");
    while a.queue_len() > 0 {
        std::thread::yield_now();
    }
    let queued: Vec<_> = (0..5)
        .map(|_| a.request(DemoEvent::Get, 0).expect("room"))
        .collect();
    let reports = threads.shutdown(StopMode::Refuse);
    assert_eq!(reports[0].refused.len(), 5);
    for p in queued {
        assert!(matches!(
            p.wait(Duration::from_secs(1)),
            Err(SendError::Stopped { .. })
        ));
    }
    let c = reports[0].counters;
    assert_eq!(c.accepted, c.dispatched + c.refused);
}
