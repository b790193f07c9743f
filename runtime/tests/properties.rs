//! Properties over varied inputs: exact tick counts on the virtual clock, and
//! no event lost whatever the mix of posts, sends, faults and shutdowns.

use std::time::Duration;

use proptest::prelude::*;
use runtime::testing::{Demo, DemoEvent, Probe};
use runtime::{Process, Sim, StopMode, Timer};

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn periodic_ticks_are_exact_on_the_virtual_clock(
        period_us in 50u64..50_000,
        run_ms in 0u64..5_000,
        start_us in 0u64..10_000,
    ) {
        let probe = Probe::default();
        let mut sim = Sim::new();
        sim.run_until(Duration::from_micros(start_us));
        sim.add(
            Process::<Demo>::new("p", Demo::new(probe.clone()), 0)
                .timer(Timer::every(Duration::from_micros(period_us), DemoEvent::Tick, 0)),
        );
        sim.run_for(Duration::from_millis(run_ms));
        prop_assert_eq!(probe.ticks(), run_ms * 1000 / period_us);
    }

    #[test]
    fn every_queued_event_is_dispatched_or_refused(
        script in proptest::collection::vec((0u8..8, any::<u64>()), 0..200),
        capacity in 1usize..16,
        drain in any::<bool>(),
    ) {
        let probe = Probe::default();
        let mut sim = Sim::new();
        let a = sim.add(Process::<Demo>::new("a", Demo::new(probe.clone()), 0).capacity(capacity));
        let mut answered = 0u64;
        let mut pendings = Vec::new();
        for (op, payload) in script {
            let event = match op {
                0 => DemoEvent::Tick,
                1 => DemoEvent::Check,
                2 => DemoEvent::Toggle,
                3 => DemoEvent::Bogus,
                4 => DemoEvent::Quiet,
                5 if payload % 17 == 0 => DemoEvent::Panic,
                5 => DemoEvent::Get,
                6 => {
                    sim.settle();
                    continue;
                }
                _ => {
                    if let Ok(p) = a.request(DemoEvent::Check, payload) {
                        pendings.push(p);
                    }
                    continue;
                }
            };
            if payload % 3 == 0 {
                let _ = sim.send(&a, event, payload, Duration::from_millis(1));
                answered += 1;
            } else {
                let _ = a.post(event, payload);
            }
        }
        let reports = sim.shutdown(if drain { StopMode::Drain } else { StopMode::Refuse });
        let c = reports[0].counters;
        prop_assert_eq!(c.accepted, c.dispatched + c.refused);
        prop_assert_eq!(reports[0].refused.len() as u64, c.refused);
        prop_assert_eq!(probe.events(), c.dispatched);
        prop_assert!(answered <= c.accepted + c.rejected);
        // Every request handle has its answer: a reply or an error value.
        for mut p in pendings {
            prop_assert!(p.try_answer().is_some());
        }
    }
}
