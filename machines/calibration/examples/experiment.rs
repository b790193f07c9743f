//! Prints the simulated Table 4.1 (synthetic 0.1 px observations).
use calibration::{
    experiment,
    lm::LmConfig,
    sim::{SimConfig, SimScene},
};

fn main() {
    let scene = SimScene::thesis(SimConfig::default());
    println!("points: {}", scene.points.len());
    let obs = scene.synthetic_observations(0.1, 7);
    let counts: Vec<usize> = (10..=80).step_by(10).collect();
    let rep = experiment::run(&scene, &obs, &counts, 0, &LmConfig::default()).unwrap();
    println!("{}", rep.table_markdown());
    println!(
        "measured world rms error {:.3} mm",
        rep.measured_world_rms_error * 1e3
    );
    for s in &rep.summaries {
        println!("{:?}", s);
    }
    for c in &rep.focal_curves {
        println!(
            "{} {:?}",
            c.model,
            c.samples
                .iter()
                .map(|s| (s.0, s.1.round()))
                .collect::<Vec<_>>()
        );
    }
}
