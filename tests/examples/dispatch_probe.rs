//! A quick look at the dispatch benchmark's machines without criterion: the
//! same `run` functions as `benches/dispatch.rs`, for counting instructions
//! per event under callgrind and for timings that a loaded machine disturbs
//! little (the fastest of many batches, the crates interleaved).
//!
//! ```text
//! cargo build --profile bench -p integration-tests --example dispatch_probe
//! dispatch_probe time [BATCHES]        # ns per event, fastest and median batch
//! dispatch_probe placements [BATCHES]  # the same at 8 placements of each loop
//! valgrind --tool=callgrind dispatch_probe run BATCHES
//! ```
//!
//! Under callgrind, the inclusive cost of each `run` function divided by
//! `BATCHES * 1024` is the instructions per event (`callgrind_annotate
//! --inclusive=yes`). `placements` runs every `run` with `PAD` from 0 to 7
//! (see `machines::pad`): where a loop lands in memory moves its speed
//! between two levels, so one binary's figures are one draw of a lottery
//! that every crate takes part in.

#[path = "../benches/dispatch/machines.rs"]
mod machines;

use machines::{BATCH, events, ours, with_smlang as ml, with_statig as sg};
use std::time::Instant;

/// One batch of events through one machine.
type Run = Box<dyn FnMut(&[bool]) -> u64>;

/// The six (machine, crate) pairs, each with its `run` instantiated at the
/// given `PAD`s.
macro_rules! runners {
    ($($pad:literal)*) => {
        vec![
            ("flat/fsm-macros", vec![$({
                let mut m = ours::flat_machine();
                Box::new(move |e: &[bool]| ours::run_flat::<$pad>(&mut m, e)) as Run
            }),*]),
            ("flat/statig", vec![$({
                let mut m = sg::flat::machine();
                Box::new(move |e: &[bool]| sg::flat::run::<$pad>(&mut m, e)) as Run
            }),*]),
            ("flat/smlang", vec![$({
                let mut m = ml::flat::machine();
                Box::new(move |e: &[bool]| ml::flat::run::<$pad>(&mut m, e)) as Run
            }),*]),
            ("nested/fsm-macros", vec![$({
                let mut m = ours::nested_machine();
                Box::new(move |e: &[bool]| ours::run_nested::<$pad>(&mut m, e)) as Run
            }),*]),
            ("nested/statig", vec![$({
                let mut m = sg::nested::machine();
                Box::new(move |e: &[bool]| sg::nested::run::<$pad>(&mut m, e)) as Run
            }),*]),
            ("nested/smlang", vec![$({
                let mut m = ml::nested::machine();
                Box::new(move |e: &[bool]| ml::nested::run::<$pad>(&mut m, e)) as Run
            }),*]),
        ]
    };
}

/// The fastest batch of `batches`, in ns per event.
fn fastest(run: &mut Run, events: &[bool], batches: usize) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..batches {
        let start = Instant::now();
        std::hint::black_box(run(events));
        best = best.min(start.elapsed().as_nanos() as f64 / BATCH as f64);
    }
    best
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mode = args.get(1).map(String::as_str).unwrap_or("time");
    let batches: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(20_000);
    let events = events();
    match mode {
        "run" => {
            for (name, mut runs) in runners!(0) {
                let total: u64 = (0..batches).map(|_| runs[0](&events)).sum();
                println!("{name}: {total}");
            }
        }
        "placements" => {
            let mut all = runners!(0 1 2 3 4 5 6 7);
            println!("ns per event, fastest batch at PAD = 0..7");
            for (name, runs) in &mut all {
                let t: Vec<f64> = runs
                    .iter_mut()
                    .map(|r| fastest(r, &events, batches / 8))
                    .collect();
                let mean = t.iter().sum::<f64>() / t.len() as f64;
                let list: Vec<String> = t.iter().map(|x| format!("{x:.2}")).collect();
                println!("{name:18} mean {mean:.3}  [{}]", list.join(" "));
            }
        }
        _ => {
            let mut all = runners!(0);
            let mut times: Vec<Vec<f64>> = vec![Vec::with_capacity(batches); all.len()];
            for _ in 0..batches {
                for ((_, runs), t) in all.iter_mut().zip(&mut times) {
                    let start = Instant::now();
                    std::hint::black_box(runs[0](&events));
                    t.push(start.elapsed().as_nanos() as f64 / BATCH as f64);
                }
            }
            for ((name, _), t) in all.iter().zip(&mut times) {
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
