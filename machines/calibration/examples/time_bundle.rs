//! Quick wall-clock figure for the bundle adjustment (80 points, 3 cameras);
//! the criterion bench `benches/bundle.rs` is the reference measurement.
use calibration::experiment::scene_data;
use calibration::pipeline::calibrate;
use calibration::sim::{SimConfig, SimScene};
use calibration::{LmConfig, WorldPointModel};

fn main() {
    let scene = SimScene::thesis(SimConfig::default());
    let data = scene_data(&scene, &scene.synthetic_observations(0.1, 1));
    for model in [
        WorldPointModel::Fixed,
        WorldPointModel::Uncorrelated,
        WorldPointModel::correlated(),
    ] {
        let reps = 20;
        let t = std::time::Instant::now();
        let mut it = 0;
        for _ in 0..reps {
            it = calibrate(&data, model, &LmConfig::default())
                .expect("calibrates")
                .bundle
                .report
                .iterations;
        }
        println!(
            "{}: {:.2} ms per linear+bundle ({} LM iterations)",
            model.name(),
            t.elapsed().as_secs_f64() * 1e3 / reps as f64,
            it
        );
    }
}
