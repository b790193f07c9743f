//! Soak: 1,000,000 events across 4 processes, posts and sends mixed. Every
//! event is dispatched or answered with an error value; none is lost.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use runtime::testing::{Demo, DemoEvent, Probe};
use runtime::{Process, SendError, StopMode, Threads};

const EVENTS: u64 = 1_000_000;
const PRODUCERS: u64 = 2;
const PROCESSES: usize = 4;

#[derive(Default)]
struct Tally {
    posted: AtomicU64,
    post_errors: AtomicU64,
    sends: AtomicU64,
    replies: AtomicU64,
    send_errors: AtomicU64,
    /// Sends that failed at the door (never queued).
    send_rejected: AtomicU64,
}

#[test]
fn a_million_events_across_four_processes_are_all_accounted_for() {
    let started = Instant::now();
    let mut threads = Threads::new();
    let probes: Vec<Probe> = (0..PROCESSES).map(|_| Probe::default()).collect();
    let addresses: Vec<_> = probes
        .iter()
        .enumerate()
        .map(|(i, probe)| {
            threads
                .spawn(
                    Process::<Demo>::new(format!("p{i}"), Demo::new(probe.clone()), 0)
                        .capacity(256),
                )
                .expect("spawn")
        })
        .collect();
    let tally = Arc::new(Tally::default());
    std::thread::scope(|scope| {
        for producer in 0..PRODUCERS {
            let addresses = addresses.clone();
            let tally = tally.clone();
            scope.spawn(move || {
                for n in 0..EVENTS / PRODUCERS {
                    let to = &addresses[((n + producer) % PROCESSES as u64) as usize];
                    if n % 50 == 0 {
                        // A send, sometimes of an unhandled event.
                        let event = if n % 500 == 0 {
                            DemoEvent::Bogus
                        } else {
                            DemoEvent::Check
                        };
                        tally.sends.fetch_add(1, Ordering::Relaxed);
                        match to.send(event, n, Duration::from_secs(10)) {
                            Ok(_) => tally.replies.fetch_add(1, Ordering::Relaxed),
                            Err(SendError::Full { .. }) => {
                                tally.send_rejected.fetch_add(1, Ordering::Relaxed);
                                tally.send_errors.fetch_add(1, Ordering::Relaxed)
                            }
                            Err(_) => tally.send_errors.fetch_add(1, Ordering::Relaxed),
                        };
                    } else {
                        match to.post(DemoEvent::Tick, n) {
                            Ok(()) => tally.posted.fetch_add(1, Ordering::Relaxed),
                            Err(SendError::Full { .. }) => {
                                std::thread::yield_now();
                                tally.post_errors.fetch_add(1, Ordering::Relaxed)
                            }
                            Err(e) => panic!("unexpected {e}"),
                        };
                    }
                }
            });
        }
    });
    // Stop while events may still be queued: those are refused and reported.
    let reports = threads.shutdown(StopMode::Refuse);
    let t = |a: &AtomicU64| a.load(Ordering::SeqCst);
    let (posted, post_errors) = (t(&tally.posted), t(&tally.post_errors));
    let (sends, replies, send_errors) = (t(&tally.sends), t(&tally.replies), t(&tally.send_errors));
    // Every event was attempted once and got exactly one outcome at the door.
    assert_eq!(posted + post_errors + sends, EVENTS);
    assert_eq!(replies + send_errors, sends, "every send is answered");
    let accepted: u64 = reports.iter().map(|r| r.counters.accepted).sum();
    let dispatched: u64 = reports.iter().map(|r| r.counters.dispatched).sum();
    let refused: u64 = reports.iter().map(|r| r.counters.refused).sum();
    let rejected: u64 = reports.iter().map(|r| r.counters.rejected).sum();
    assert_eq!(accepted, posted + sends - t(&tally.send_rejected));
    assert_eq!(rejected, post_errors + t(&tally.send_rejected));
    // Nothing queued was lost: dispatched or refused (and reported).
    assert_eq!(accepted, dispatched + refused);
    let refused_listed: usize = reports.iter().map(|r| r.refused.len()).sum();
    assert_eq!(refused_listed as u64, refused);
    // The machines saw exactly the dispatched events.
    let seen: u64 = probes.iter().map(Probe::events).sum();
    assert_eq!(seen, dispatched);
    assert!(
        dispatched > EVENTS / 2,
        "only {dispatched} of {EVENTS} dispatched"
    );
    eprintln!(
        "soak: {EVENTS} events in {:?}: {dispatched} dispatched, {refused} refused at shutdown, \
         {post_errors} posts and {send_errors} sends answered with errors",
        started.elapsed()
    );
}
