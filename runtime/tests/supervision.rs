//! Failing and panicking actions: exception events, fault states, supervisors,
//! and other processes carrying on.

use std::time::Duration;

use runtime::testing::{Demo, DemoEvent, Probe};
use runtime::{
    FaultReason, Notice, Process, Reply, SendError, Sim, Status, StopMode, Threads, Timer,
};

const T: Duration = Duration::from_secs(5);

#[test]
fn a_panicking_process_faults_while_the_others_continue() {
    let mut threads = Threads::new();
    let notices = threads.notices();
    let calm_probe = Probe::default();
    let calm = threads
        .spawn(
            Process::<Demo>::new("calm", Demo::new(calm_probe.clone()), 0).timer(Timer::every(
                Duration::from_millis(1),
                DemoEvent::Tick,
                0,
            )),
        )
        .expect("spawn");
    let bad = threads
        .spawn(Process::<Demo>::new("bad", Demo::default(), 0))
        .expect("spawn");
    assert_eq!(bad.send(DemoEvent::Get, 0, T), Ok(Reply::Ok));

    let answer = bad.send(DemoEvent::Panic, 7, T);
    assert!(
        matches!(answer, Err(SendError::Faulted { .. })),
        "{answer:?}"
    );
    match notices.recv_timeout(T).expect("the supervisor is told") {
        Notice::Faulted(fault) => {
            assert_eq!(&*fault.process, "bad");
            assert_eq!(fault.event.as_deref(), Some("Panic"));
            assert_eq!(fault.state, "Ready");
            assert!(
                matches!(&fault.reason, FaultReason::Panic(m) if m.contains("payload 7")),
                "{:?}",
                fault.reason
            );
        }
        other => panic!("expected a fault, got {other:?}"),
    }
    assert_eq!(bad.status(), Status::Faulted);
    assert!(matches!(
        bad.post(DemoEvent::Get, 0),
        Err(SendError::Faulted { .. })
    ));

    // The other process never noticed: it answers and its timer keeps ticking.
    let ticks_then = calm_probe.ticks();
    assert_eq!(calm.send(DemoEvent::Get, 0, T), Ok(Reply::Ok));
    std::thread::sleep(Duration::from_millis(30));
    assert!(calm_probe.ticks() > ticks_then);
    assert_eq!(calm.status(), Status::Running);

    let reports = threads.shutdown(StopMode::Drain);
    assert_eq!(reports[0].status, Status::Stopped);
    assert_eq!(reports[1].status, Status::Faulted);
    assert_eq!(bad.metrics().panics, 1);
}

#[test]
fn a_panic_becomes_the_exception_event_when_the_dialog_has_one() {
    let mut sim = Sim::new();
    let notices = sim.notices();
    let a = sim.add(Process::<Demo<true>>::new("a", Demo::default(), 0));
    // The exception row answers Reply-Error and moves to Safe.
    assert_eq!(sim.send(&a, DemoEvent::Panic, 1, T), Ok(Reply::Error));
    assert!(matches!(
        notices.try_recv(),
        Ok(Notice::Recovered { ref process, ref event, ref panic })
            if &**process == "a" && event.as_deref() == Some("Panic") && panic.contains("explode")
    ));
    assert_eq!(a.status(), Status::Running);
    assert_eq!(sim.send(&a, DemoEvent::Get, 0, T), Ok(Reply::Ok));
}

#[test]
fn a_failed_action_faults_without_an_exception_event_and_is_taken_with_one() {
    let mut sim = Sim::new();
    let notices = sim.notices();
    let plain = sim.add(Process::<Demo>::new("plain", Demo::default(), 0));
    let guarded = sim.add(Process::<Demo<true>>::new("guarded", Demo::default(), 0));
    plain.post(DemoEvent::Tick, 0).expect("room");
    plain.post(DemoEvent::Fail, 0).expect("room");
    plain.post(DemoEvent::Toggle, 0).expect("room");
    plain.post(DemoEvent::Get, 0).expect("room");
    assert_eq!(sim.send(&guarded, DemoEvent::Fail, 0, T), Ok(Reply::Error));
    sim.settle();
    assert_eq!(plain.status(), Status::Faulted);
    assert_eq!(guarded.status(), Status::Running);
    match notices.try_recv() {
        Ok(Notice::Faulted(fault)) => {
            assert_eq!(fault.reason, FaultReason::Failed("action `fail` failed"));
        }
        other => panic!("expected a fault, got {other:?}"),
    }
    let reports = sim.shutdown(StopMode::Drain);
    // Queued behind the failure: refused and reported.
    assert_eq!(reports[0].refused, ["Toggle", "Get"]);
    let c = reports[0].counters;
    assert_eq!((c.accepted, c.dispatched, c.refused), (4, 2, 2));
}

#[test]
fn a_terminated_machine_stops_its_process() {
    let mut sim = Sim::new();
    let notices = sim.notices();
    let a = sim.add(Process::<Demo>::new("a", Demo::default(), 0));
    a.post(DemoEvent::Stop, 0).expect("room");
    a.post(DemoEvent::Get, 0).expect("room");
    sim.settle();
    assert_eq!(a.status(), Status::Stopped);
    assert!(matches!(notices.try_recv(), Ok(Notice::Terminated { .. })));
    let reports = sim.shutdown(StopMode::Drain);
    assert_eq!(reports[0].refused, ["Get"]);
}
