//! Request/reply round trips, timeouts and every error value, on both executors.

use std::time::Duration;

use runtime::testing::{Demo, DemoEvent};
use runtime::{Process, Reply, SendError, Sim, StopMode, Threads};

const T: Duration = Duration::from_secs(5);

fn demo(name: &str) -> Process<Demo> {
    Process::new(name, Demo::default(), 0)
}

#[test]
fn threads_round_trips_answer_reply_ok_and_reply_error() {
    let mut threads = Threads::new();
    let a = threads.spawn(demo("a")).expect("spawn");
    for i in 0..200u64 {
        let expected = if i.is_multiple_of(2) {
            Reply::Ok
        } else {
            Reply::Error
        };
        assert_eq!(a.send(DemoEvent::Check, i, T), Ok(expected));
    }
    assert_eq!(a.send(DemoEvent::Get, 0, T), Ok(Reply::Ok));
    let reports = threads.shutdown(StopMode::Drain);
    assert_eq!(reports[0].counters.dispatched, 201);
}

#[test]
fn unhandled_and_unanswered_events_are_error_values() {
    let mut threads = Threads::new();
    let a = threads.spawn(demo("a")).expect("spawn");
    match a.send(DemoEvent::Bogus, 0, T) {
        Err(SendError::Unhandled {
            process,
            event,
            state,
        }) => {
            assert_eq!(&*process, "a");
            assert_eq!(event, "Bogus");
            assert_eq!(state, "Ready");
        }
        other => panic!("expected Unhandled, got {other:?}"),
    }
    assert!(matches!(
        a.send(DemoEvent::Quiet, 0, T),
        Err(SendError::NoReply { ref event, .. }) if event == "Quiet"
    ));
    // The process is still fine.
    assert_eq!(a.send(DemoEvent::Get, 0, T), Ok(Reply::Ok));
}

#[test]
fn a_slow_reply_times_out_and_the_process_carries_on() {
    let mut threads = Threads::new();
    let a = threads.spawn(demo("a")).expect("spawn");
    // Work for 300 ms, wait 10 ms.
    let started = std::time::Instant::now();
    let answer = a.send(DemoEvent::Work, 300_000, Duration::from_millis(10));
    assert!(
        matches!(answer, Err(SendError::Timeout { after, .. }) if after == Duration::from_millis(10)),
        "{answer:?}"
    );
    assert!(started.elapsed() < Duration::from_millis(250));
    // The late reply is dropped; the next request is answered normally.
    assert_eq!(a.send(DemoEvent::Get, 0, T), Ok(Reply::Ok));
}

#[test]
fn pending_requests_can_be_polled_and_waited() {
    let mut threads = Threads::new();
    let a = threads.spawn(demo("a")).expect("spawn");
    let mut pending = a.request(DemoEvent::Check, 4).expect("queued");
    assert_eq!(pending.process(), "a");
    let start = std::time::Instant::now();
    while !pending.is_answered() {
        assert!(start.elapsed() < T, "no answer");
        std::thread::yield_now();
    }
    assert_eq!(pending.try_answer(), Some(Ok(Reply::Ok)));
    assert_eq!(pending.wait(T), Ok(Reply::Ok));
}

#[test]
fn sim_round_trips_without_blocking() {
    let mut sim = Sim::new();
    let a = sim.add(demo("a"));
    let b = sim.add(demo("b"));
    for i in 0..50u64 {
        assert_eq!(
            sim.send(&a, DemoEvent::Check, i, T),
            Ok(if i.is_multiple_of(2) {
                Reply::Ok
            } else {
                Reply::Error
            })
        );
        assert_eq!(sim.send(&b, DemoEvent::Get, i, T), Ok(Reply::Ok));
    }
    assert!(matches!(
        sim.send(&a, DemoEvent::Bogus, 0, T),
        Err(SendError::Unhandled { .. })
    ));
    // No virtual time passes: dispatching is instantaneous on the virtual clock.
    assert_eq!(sim.now(), Duration::ZERO);
    // A blocking send on a simulated process would hang: it is refused.
    assert!(matches!(
        a.send(DemoEvent::Get, 0, T),
        Err(SendError::WouldBlock { .. })
    ));
    // A request is a handle the scheduler answers when it runs.
    let mut pending = a.request(DemoEvent::Get, 0).expect("queued");
    assert!(!pending.is_answered());
    sim.settle();
    assert_eq!(pending.try_answer(), Some(Ok(Reply::Ok)));
}

#[test]
fn sim_send_to_a_process_that_faults_first_is_answered_faulted() {
    let mut sim = Sim::new();
    let a = sim.add(demo("a"));
    // The process faults on the event queued before the request, so the
    // request is refused with the fault, never left hanging...
    a.post(DemoEvent::Panic, 0).expect("queued");
    assert!(matches!(
        sim.send(&a, DemoEvent::Get, 0, T),
        Err(SendError::Faulted { .. })
    ));
    // ... and a stopped process refuses at the door.
    let reports = sim.shutdown(StopMode::Drain);
    assert_eq!(reports[0].status, runtime::Status::Faulted);
    assert!(matches!(
        a.post(DemoEvent::Get, 0),
        Err(SendError::Faulted { .. })
    ));
}

#[test]
fn sends_to_a_stopped_process_fail_at_once() {
    let mut threads = Threads::new();
    let a = threads.spawn(demo("a")).expect("spawn");
    let reports = threads.shutdown(StopMode::Drain);
    assert_eq!(reports[0].status, runtime::Status::Stopped);
    assert!(matches!(
        a.send(DemoEvent::Get, 0, T),
        Err(SendError::Stopped { .. })
    ));
    assert!(matches!(
        a.post(DemoEvent::Get, 0),
        Err(SendError::Stopped { .. })
    ));
}
