//! Runs the Figure 4.9 procedure on the simulated workcell.
use calibration::procedure::{ProcedureConfig, run_simulated};
use calibration::sim::{SimConfig, SimScene};

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(30);
    let scene = SimScene::thesis(SimConfig {
        points: n,
        cube_points: n.min(27) / 2,
        ..SimConfig::default()
    });
    let t = std::time::Instant::now();
    let r = run_simulated(&scene, &ProcedureConfig::default(), |r| println!("{r:?}")).unwrap();
    println!("stable {} in {:?}", r.stable, t.elapsed());
    for (c, t) in r
        .calibration
        .bundle
        .cameras
        .iter()
        .zip(scene.true_cameras())
    {
        println!(
            "fx {:.1} (true {:.1}) fy {:.1} ({:.1})",
            c[0], t[0], c[1], t[1]
        );
    }
}
