//! One full tracking cycle: three cameras, about 90 visible control points
//! each, both robust stages, three iterations (thesis: 40 ms on a 400 MHz
//! processor; target here: under 1 ms median on one core).

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use nalgebra::{Isometry3, Vector3};
use std::hint::black_box;
use tracking::edge_search::GrayView;
use tracking::experiments::{perturbed, test_mesh, test_object, three_camera_rig};
use tracking::tracker::{Tracker, TrackerConfig};
use vision::render::{Distractors, RenderConfig, Renderer, SceneObject};

fn frame(c: &mut Criterion) {
    let rig = three_camera_rig();
    let model = test_object();
    let truth = Isometry3::new(
        Vector3::new(0.01, -0.005, 0.0),
        Vector3::new(0.3, -0.2, 0.4),
    );
    let mut renderer = Renderer::new(RenderConfig {
        distractors: Distractors {
            count: 30,
            in_front: true,
            ..Distractors::default()
        },
        ..RenderConfig::default()
    });
    let images = renderer.render_all(&rig, &[SceneObject::new(test_mesh(&model), truth)], 0);
    let views: Vec<GrayView<'_>> = images
        .iter()
        .map(|i| GrayView {
            width: i.width() as usize,
            height: i.height() as usize,
            data: i.as_raw(),
        })
        .collect();
    let mut tracker = Tracker::new(
        rig.iter().map(|v| v.camera).collect(),
        TrackerConfig::default(),
    );
    tracker.add_object("box", model, perturbed(&truth, 2e-3, 0.01));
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
