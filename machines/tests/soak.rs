//! The soak's short form: a few simulated minutes of the whole rig (cameras
//! at 25 Hz) lose no CAN frame, event or frame
//! set, keep memory bounded after the warm-up, and every supervisor's trace
//! replays to the same states through fsm-lang's interpreter, while the
//! model operator does the task again and again. `rig soak --hours 1` runs
//! the hour.

use machines::soak::{self, Soak};

#[test]
fn a_few_simulated_minutes_lose_nothing_and_replay_to_the_same_states() {
    let s = Soak {
        seconds: 120.0,
        warmup_s: 30.0,
        ..Soak::default()
    };
    let r = soak::run(&s, |_| {}).expect("the soak runs");
    eprintln!("{}", soak::text(&r));
    assert_eq!(r.teleop_cycles, 120_000);
    assert_eq!(r.accounting.unexplained(), 0, "{:#?}", r.accounting);
    assert_eq!(r.accounting.lost_by_faults(), "none");
    for c in &r.accounting.can {
        assert!(
            c.sent > 100_000 && c.received + c.in_flight == c.sent,
            "{c:?}"
        );
    }
    assert!(r.accounting.frames.grabbed >= 3000);
    assert_eq!(r.accounting.frames.tracked, r.accounting.frames.grabbed);
    for p in &r.replays {
        assert!(p.records > 0, "{}", p.process);
        assert_eq!(p.divergence, None, "{}", p.process);
    }
    // About a task every 8.5 s. An operator whose hand cannot turn the
    // handle did 10 and then stayed in Align: each extraction left the peg
    // a little more tilted, and nothing could turn it back.
    assert!(
        r.tasks_done >= 12,
        "the operator repeats the task: {} done",
        r.tasks_done
    );
    assert_eq!(r.safe_holds, 0, "no fault is injected");
    assert!(
        r.rss_growth_kb < r.rss_bound_kb,
        "grew {} kB, bound {} kB",
        r.rss_growth_kb,
        r.rss_bound_kb
    );
    assert!(!r.rss_kb.is_empty(), "/proc/self/statm was read");
}
