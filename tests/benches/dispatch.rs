//! ns per event for the same two machines — a flat ring of four states and a
//! three-level hierarchy with entry/exit actions — written with this crate's
//! `machine!`, with statig 0.4 and with smlang 0.8 (which has no hierarchy:
//! its version of the nested machine is the flattened equivalent, the
//! crossing rows running the exit and entry work as one action).
//!
//! Every implementation counts the same action calls, so each does the same
//! work per event; `cargo bench -p integration-tests --bench dispatch`.
//!
//! Each implementation's machine is made once and kept running from batch
//! to batch (a batch of 1024 events brings both machines back to the state
//! it started in), so what is timed is dispatch alone, on a machine that
//! stays where it is. Fresh machines per batch (`iter_batched_ref`) put
//! every batch's machine somewhere new on the heap, and at a nanosecond per
//! event that moved one binary's figures by up to a half from run to run.
//!
//! The machines are in `dispatch/machines.rs`, shared with
//! `examples/dispatch_probe.rs`, which counts instructions per event under
//! callgrind and times each loop at several placements in memory: at these
//! few nanoseconds per event, where a loop happens to land in a given build
//! can move a figure by a third (a jump-table loop between about 1.0 and
//! 1.3 ns per event on the development machine), so one run of this
//! benchmark is one draw of the layout.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};

#[path = "dispatch/machines.rs"]
mod machines;

use machines::{BATCH, events, ours, with_smlang, with_statig};

fn bench(c: &mut Criterion) {
    use with_smlang as ml;
    use with_statig as sg;
    let events = events();

    // Same work everywhere: check the counters agree before timing.
    let flat = ours::run_flat::<0>(&mut ours::flat_machine(), &events);
    assert_eq!(flat, sg::flat::run::<0>(&mut sg::flat::machine(), &events));
    assert_eq!(flat, ml::flat::run::<0>(&mut ml::flat::machine(), &events));
    let nested = ours::run_nested::<0>(&mut ours::nested_machine(), &events);
    assert_eq!(
        nested,
        sg::nested::run::<0>(&mut sg::nested::machine(), &events)
    );
    assert_eq!(
        nested,
        ml::nested::run::<0>(&mut ml::nested::machine(), &events)
    );

    let mut g = c.benchmark_group("flat");
    g.throughput(Throughput::Elements(BATCH as u64));
    g.bench_function("fsm-macros", |b| {
        let mut m = ours::flat_machine();
        b.iter(|| ours::run_flat::<0>(&mut m, &events))
    });
    g.bench_function("statig", |b| {
        let mut m = sg::flat::machine();
        b.iter(|| sg::flat::run::<0>(&mut m, &events))
    });
    g.bench_function("smlang", |b| {
        let mut m = ml::flat::machine();
        b.iter(|| ml::flat::run::<0>(&mut m, &events))
    });
    g.finish();

    let mut g = c.benchmark_group("nested");
    g.throughput(Throughput::Elements(BATCH as u64));
    g.bench_function("fsm-macros", |b| {
        let mut m = ours::nested_machine();
        b.iter(|| ours::run_nested::<0>(&mut m, &events))
    });
    g.bench_function("statig", |b| {
        let mut m = sg::nested::machine();
        b.iter(|| sg::nested::run::<0>(&mut m, &events))
    });
    g.bench_function("smlang", |b| {
        let mut m = ml::nested::machine();
        b.iter(|| ml::nested::run::<0>(&mut m, &events))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
