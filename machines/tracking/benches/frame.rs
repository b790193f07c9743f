//! One full tracking cycle: three cameras, about 90 visible control points
//! each, both robust stages, three iterations (thesis: 40 ms on a 400 MHz
//! processor; target here: under 1 ms median on one core).

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use tracking::experiments::BenchmarkFrame;

fn frame(c: &mut Criterion) {
    let frame = BenchmarkFrame::new();
    let views = frame.views();
    let tracker = &frame.tracker;
    let report = tracker.clone().track(&views).expect("cycle");
    let o = &report.objects[0];
    eprintln!(
        "control points per camera: {:?}, iterations {}",
        o.cameras.iter().map(|c| c.visible).collect::<Vec<_>>(),
        o.iterations.len()
    );
    c.bench_function(
        "track one frame, 3 cameras, both robust stages, 3 iterations",
        |b| {
            b.iter_batched(
                || tracker.clone(),
                |mut t| black_box(t.track(&views).map(|r| r.times.total_us)),
                BatchSize::SmallInput,
            )
        },
    );
}

criterion_group!(benches, frame);
criterion_main!(benches);
