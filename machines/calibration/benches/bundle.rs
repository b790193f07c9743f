//! Bundle adjustment of the thesis's problem size: 80 points, 3 cameras
//! (270 unknowns with the points adjusted), from the linear seed; the
//! structured solver beside the dense reference in the same run, one
//! evaluation of the hyperparameter search (prior given, warm start), then
//! the search itself.

use calibration::bundle::{LinearSolver, bundle_adjust_with, bundle_adjust_with_prior};
use calibration::experiment::scene_data;
use calibration::hyper::{self, HyperConfig, ModelChoice};
use calibration::sim::{SimConfig, SimScene};
use calibration::world_model::WorldPrior;
use calibration::{BundleInput, LmConfig, WorldPointModel, calibrate_linear};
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
        let mut group = c.benchmark_group(format!("bundle_80pts_3cams_{}", model.name()));
        for (name, solver) in [
            ("dense", LinearSolver::Dense),
            ("structured", LinearSolver::Structured),
        ] {
            group.bench_function(name, |b| {
                b.iter(|| {
                    bundle_adjust_with(&input, &LmConfig::default(), solver).expect("converges")
                })
            });
        }
        group.finish();
    }
    // One evaluation of the hyperparameter search: the correlated prior
    // factored once for its coherence length and rescaled, the cameras
    // warm from the neighbouring scale's optimum.
    let model = WorldPointModel::correlated();
    let unit = WorldPrior::new(&data.world, &data.world_blocks, model)
        .expect("prior")
        .expect("correlated");
    let input = BundleInput {
        cameras: seeds.clone(),
        world: data.world.clone(),
        world_blocks: Vec::new(),
        observations: data.observations.clone(),
        image_sigma: 0.1,
        model,
    };
    let warm = bundle_adjust_with_prior(&input, unit.scaled(4.0), &LmConfig::default())
        .expect("converges")
        .cameras;
    let input = BundleInput {
        cameras: warm,
        ..input
    };
    let mut group = c.benchmark_group("bundle_80pts_3cams_correlated_in_search");
    group.bench_function("structured", |b| {
        b.iter(|| {
            bundle_adjust_with_prior(&input, unit.scaled(6.25), &LmConfig::default())
                .expect("converges")
        })
    });
    group.finish();
    let mut group = c.benchmark_group("hyperparameters_80pts_3cams");
    group.sample_size(10);
    group.bench_function("learn_correlated", |b| {
        b.iter(|| {
            hyper::fit(
                &data,
                ModelChoice::Correlated,
                &seeds,
                &HyperConfig::default(),
            )
            .expect("fits")
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
