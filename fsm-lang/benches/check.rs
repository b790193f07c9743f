//! The front end (parse, lower, check) on a generated 100,000-state dialog:
//! groups of a parent with a block of children, each state inheriting a
//! common superstate, two rows per state.

use criterion::{Criterion, criterion_group, criterion_main};

fn big_dialog(states: usize) -> String {
    let mut s = String::with_capacity(states * 120);
    s.push_str("-schema=smtschm.c\n\nStart:\n    (--) Go -> S0\n\n");
    let mut i = 0;
    while i + 1 < states - 2 {
        // A parent and up to nine children.
        s.push_str(&format!(
            "S{i}: <Common>\n    (--) Next -> S{next}\n          + Step\n    {{\n",
            next = (i + 10) % (states - 2)
        ));
        let end = (i + 10).min(states - 2);
        for c in i + 1..end {
            s.push_str(&format!(
                "    S{c}:\n        (--) Tick -> S{n}\n              + Count\n        (--) Stop -> Start\n",
                n = if c + 1 < end { c + 1 } else { i + 1 }
            ));
        }
        s.push_str("    }\n\n");
        i = end;
    }
    s.push_str("Common:\n    (--) Error -> Common\n          + Recover\n    (--) $other ->\n");
    s
}

fn bench(c: &mut Criterion) {
    let src = big_dialog(100_000);
    let compiled = fsm_lang::compile("big.fsm", src.as_bytes());
    assert!(
        compiled.machine.is_some(),
        "{}",
        compiled.diagnostics.render()
    );
    assert!(compiled.machine.as_ref().unwrap().states.len() >= 99_000);
    let mut g = c.benchmark_group("front end, 100k states");
    g.sample_size(10);
    g.bench_function("compile (parse + lower + check)", |b| {
        b.iter(|| fsm_lang::compile("big.fsm", src.as_bytes()))
    });
    g.bench_function("parse (syntax tree only)", |b| {
        b.iter(|| fsm_lang::parse("big.fsm", src.as_bytes()))
    });
    g.bench_function("fmt", |b| {
        b.iter(|| fsm_lang::format::format_source("big.fsm", src.as_bytes()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
