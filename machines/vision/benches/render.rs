//! Renderer frame time: a 640x480 workcell frame (a few boxes, the cone tool,
//! clutter, distractor edges and noise), without and with 2x2 supersampling.

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Isometry3, Point3, Vector3};
use std::hint::black_box;
use vision::Camera;
use vision::render::{
    CameraView, ConeTool, Distractors, Mesh, RenderConfig, Renderer, SceneObject,
};

fn scene() -> (CameraView, Vec<SceneObject>) {
    let camera = Camera::look_at(
        &Point3::new(1.2, -0.6, 0.8),
        &Point3::origin(),
        &Vector3::z(),
        800.0,
        800.0,
        320.0,
        240.0,
    )
    .expect("valid camera");
    let view = CameraView {
        camera,
        width: 640,
        height: 480,
    };
    let objects = vec![
        SceneObject::new(
            Mesh::cuboid(Vector3::new(0.4, 0.4, 0.01), 0.6),
            Isometry3::translation(0.0, 0.0, -0.01),
        ),
        SceneObject::new(
            Mesh::cuboid(Vector3::new(0.05, 0.05, 0.1), 0.9),
            Isometry3::translation(0.0, 0.0, 0.1),
        ),
        SceneObject::new(
            Mesh::cuboid(Vector3::new(0.08, 0.03, 0.03), 0.7),
            Isometry3::translation(0.15, 0.1, 0.03),
        ),
        SceneObject::new(
            ConeTool::default().mesh(),
            ConeTool::pose(&Point3::new(0.1, -0.1, 0.15), &Vector3::new(0.0, 0.3, 1.0)),
        ),
    ];
    (view, objects)
}

fn bench(c: &mut Criterion) {
    let (view, objects) = scene();
    for supersample in [1, 2] {
        let config = RenderConfig {
            clutter: 40,
            distractors: Distractors {
                count: 30,
                ..Distractors::default()
            },
            noise_sigma: 2.0,
            supersample,
            ..RenderConfig::default()
        };
        let mut renderer = Renderer::new(config);
        let mut frame = 0;
        c.bench_function(&format!("render_640x480_ss{supersample}"), |b| {
            b.iter(|| {
                frame += 1;
                black_box(renderer.render(&view, 0, &objects, frame))
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
