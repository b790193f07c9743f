//! Timers on the virtual clock (exact counts) and on the system clock.

use std::time::Duration;

use runtime::testing::{Demo, DemoEvent, Probe};
use runtime::{Process, Sim, StopMode, Threads, Timer};

#[test]
fn one_khz_and_25_hz_for_60_virtual_seconds_tick_exactly_60000_and_1500_times() {
    let control = Probe::default();
    let frames = Probe::default();
    let mut sim = Sim::new();
    let c = sim.add(
        Process::<Demo>::new("control", Demo::new(control.clone()), 0).timer(Timer::every(
            Duration::from_millis(1),
            DemoEvent::Tick,
            0,
        )),
    );
    let f = sim.add(
        Process::<Demo>::new("camera", Demo::new(frames.clone()), 0).timer(Timer::every(
            Duration::from_millis(40),
            DemoEvent::Tick,
            0,
        )),
    );
    sim.run_until(Duration::from_secs(60));
    assert_eq!(control.ticks(), 60_000);
    assert_eq!(frames.ticks(), 1_500);
    assert_eq!(sim.now(), Duration::from_secs(60));
    for (address, fired) in [(&c, 60_000), (&f, 1_500)] {
        let m = address.metrics();
        assert_eq!(m.timers[0].fired, fired);
        assert_eq!(m.timers[0].event, "Tick");
        assert_eq!(m.deadline_misses(), 0);
        // Ticks are dispatched exactly on time on the virtual clock.
        assert_eq!(m.timer_lateness.len(), fired);
        assert_eq!(m.timer_lateness.max(), 1);
    }
    sim.shutdown(StopMode::Drain);
}

#[test]
fn both_timers_in_one_process_and_a_one_shot() {
    let probe = Probe::default();
    let mut sim = Sim::new();
    let a = sim.add(
        Process::<Demo>::new("a", Demo::new(probe.clone()), 0)
            .timer(Timer::every(Duration::from_millis(1), DemoEvent::Tick, 0))
            .timer(Timer::every(Duration::from_millis(40), DemoEvent::Tick, 0))
            .timer(Timer::once(
                Duration::from_millis(500),
                DemoEvent::Toggle,
                0,
            )),
    );
    sim.run_for(Duration::from_secs(60));
    let m = a.metrics();
    let fired: Vec<u64> = m.timers.iter().map(|t| t.fired).collect();
    assert_eq!(fired, [60_000, 1_500, 1]);
    assert_eq!(probe.ticks(), 61_500);
}

#[test]
fn ticks_start_one_period_after_the_process() {
    let probe = Probe::default();
    let mut sim = Sim::new();
    sim.run_until(Duration::from_micros(500));
    sim.add(
        Process::<Demo>::new("a", Demo::new(probe.clone()), 0).timer(Timer::every(
            Duration::from_millis(1),
            DemoEvent::Tick,
            0,
        )),
    );
    sim.run_until(Duration::from_micros(1_499));
    assert_eq!(probe.ticks(), 0);
    sim.run_until(Duration::from_micros(1_500));
    assert_eq!(probe.ticks(), 1);
}

#[test]
fn system_clock_timer_ticks_and_misses_become_events() {
    let probe = Probe::default();
    let mut threads = Threads::new();
    let a = threads
        .spawn(
            Process::<Demo>::new("a", Demo::new(probe.clone()), 0).timer(
                Timer::every(Duration::from_millis(2), DemoEvent::Tick, 0).on_miss(DemoEvent::Miss),
            ),
        )
        .expect("spawn");
    std::thread::sleep(Duration::from_millis(60));
    assert!(probe.ticks() >= 5, "{} ticks in 60 ms", probe.ticks());
    // Block the process for 20 ms: the ticks due meanwhile are missed.
    a.send(DemoEvent::Work, 20_000, Duration::from_secs(5))
        .expect("work answered");
    std::thread::sleep(Duration::from_millis(10));
    let m = a.metrics();
    assert!(m.deadline_misses() >= 1, "{:?}", m.timers);
    assert!(m.timers[0].skipped >= 5, "{:?}", m.timers);
    assert!(probe.misses() >= 1);
    threads.shutdown(StopMode::Drain);
}

#[test]
fn timers_armed_at_run_time_fire_from_when_they_were_armed() {
    let probe = Probe::default();
    let mut sim = Sim::new();
    let a = sim.add(Process::<Demo>::new("a", Demo::new(probe.clone()), 0));
    sim.run_until(Duration::from_millis(100));
    let watchdog = a
        .arm(Timer::once(Duration::from_millis(50), DemoEvent::Tick, 0))
        .expect("room");
    let cancelled = a
        .arm(Timer::once(Duration::from_millis(60), DemoEvent::Tick, 0))
        .expect("room");
    assert_ne!(watchdog, cancelled);
    a.arm(Timer::every(Duration::from_millis(10), DemoEvent::Tick, 0))
        .expect("room");
    sim.run_until(Duration::from_millis(149));
    assert_eq!(probe.ticks(), 4, "the periodic timer at 110..140 ms");
    a.cancel(cancelled).expect("room");
    sim.run_until(Duration::from_millis(200));
    // Periodic 150..200 (6) and the watchdog at 150; the cancelled one never.
    assert_eq!(probe.ticks(), 4 + 6 + 1);
    assert_eq!(a.metrics().armed_timers.fired, 11);
    // Control messages are not events: the counts stay about events.
    assert_eq!(a.counters().accepted, 0);
}
