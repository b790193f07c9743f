//! Bundle adjustment of the thesis's problem size: 80 points, 3 cameras
//! (270 unknowns with the points adjusted), from the linear seed.

use calibration::experiment::scene_data;
use calibration::pipeline::calibrate;
use calibration::sim::{SimConfig, SimScene};
use calibration::{BundleInput, LmConfig, WorldPointModel, bundle_adjust, calibrate_linear};
use criterion::{Criterion, criterion_group, criterion_main};

fn bench(c: &mut Criterion) {
    let scene = SimScene::thesis(SimConfig::default());
    let obs = scene.synthetic_observations(0.1, 1);
    let data = scene_data(&scene, &obs);
    let seeds: Vec<_> = (0..3)
        .map(|j| {
            let (img, world) = data.correspondences(j);
            calibrate_linear(j, &img, &world)
                .expect("linear seed")
                .params
        })
        .collect();
    for model in [
        WorldPointModel::Fixed,
        WorldPointModel::Uncorrelated,
        WorldPointModel::correlated(),
    ] {
        let input = BundleInput {
            cameras: seeds.clone(),
            world: data.world.clone(),
            world_blocks: data.world_blocks.clone(),
            observations: data.observations.clone(),
            image_sigma: 0.1,
            model,
        };
        c.bench_function(
            &format!("bundle_adjust_80pts_3cams_{}", model.name()),
            |b| b.iter(|| bundle_adjust(&input, &LmConfig::default()).expect("converges")),
        );
    }
    c.bench_function("linear_plus_bundle_80pts_3cams_correlated", |b| {
        b.iter(|| {
            calibrate(&data, WorldPointModel::correlated(), &LmConfig::default())
                .expect("calibrates")
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
