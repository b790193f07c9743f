//! A quick look at the dispatch benchmark's machines without criterion: the
//! same `run` functions as `benches/dispatch.rs`, for counting instructions
//! per event under callgrind and for timings that a loaded machine disturbs
//! little (the fastest of many batches, the crates interleaved).
//!
//! ```text
//! cargo build --profile bench -p integration-tests --example dispatch_probe
//! dispatch_probe time [BATCHES]          # ns per event, fastest and median batch
//! valgrind --tool=callgrind dispatch_probe run BATCHES
//! ```
//!
//! Under callgrind, the inclusive cost of each `run` function divided by
//! `BATCHES * 1024` is the instructions per event (`callgrind_annotate
//! --inclusive=yes`).

#[path = "../benches/dispatch/machines.rs"]
mod machines;

use machines::{BATCH, events, ours, with_smlang as ml, with_statig as sg};
use std::time::Instant;

/// One (machine, crate) pair: its name and a closure running `batches` batches.
type Runner = (&'static str, Box<dyn FnMut(&[bool]) -> u64>);

fn runners() -> Vec<Runner> {
    let mut of = ours::flat_machine();
    let mut sf = sg::flat::machine();
    let mut mf = ml::flat::machine();
    let mut on = ours::nested_machine();
    let mut sn = sg::nested::machine();
    let mut mn = ml::nested::machine();
    vec![
        (
            "flat/fsm-macros",
            Box::new(move |e| ours::run_flat(&mut of, e)),
        ),
        ("flat/statig", Box::new(move |e| sg::flat::run(&mut sf, e))),
        ("flat/smlang", Box::new(move |e| ml::flat::run(&mut mf, e))),
        (
            "nested/fsm-macros",
            Box::new(move |e| ours::run_nested(&mut on, e)),
        ),
        (
            "nested/statig",
            Box::new(move |e| sg::nested::run(&mut sn, e)),
        ),
        (
            "nested/smlang",
            Box::new(move |e| ml::nested::run(&mut mn, e)),
        ),
    ]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mode = args.get(1).map(String::as_str).unwrap_or("time");
    let batches: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(20_000);
    let only = args.get(3).cloned();
    let events = events();
    let mut runners = runners();
    runners.retain(|(name, _)| only.as_deref().is_none_or(|o| name.contains(o)));
    match mode {
        "run" => {
            for (name, run) in &mut runners {
                let mut total = 0;
                for _ in 0..batches {
                    total += run(&events);
                }
                println!("{name}: {total}");
            }
        }
        _ => {
            let mut times: Vec<Vec<f64>> = vec![Vec::with_capacity(batches); runners.len()];
            for _ in 0..batches {
                for ((_, run), t) in runners.iter_mut().zip(&mut times) {
                    let start = Instant::now();
                    std::hint::black_box(run(&events));
                    t.push(start.elapsed().as_nanos() as f64 / BATCH as f64);
                }
            }
            for ((name, _), t) in runners.iter().zip(&mut times) {
                t.sort_by(f64::total_cmp);
                println!(
                    "{name:18} min {:.3} ns/event  median {:.3}",
                    t[0],
                    t[t.len() / 2]
                );
            }
        }
    }
}
