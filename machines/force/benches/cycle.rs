//! One whole 1 kHz cycle of the numerical work ([`TeleopCycle::step`]: Stewart
//! forward kinematics, pose filter, alignment, Puma inverse kinematics, wrench
//! rotation, six notch channels, master actuator efforts), and the filters alone.

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use force_reflection::{BackwardConfig, BackwardPath, CycleInput, ForwardConfig, TeleopCycle};
use kinematics::{Joints, Puma560, StewartPlatform};
use nalgebra::{Isometry3, Vector6};

fn bench(c: &mut Criterion) {
    let master = StewartPlatform::default();
    let puma = Puma560::nominal();
    let joints = Joints::new(0.0, 0.6, -2.6, 0.0, -0.55, 0.0);
    let legs0 = master.leg_lengths(&master.home());
    let mut cycle = TeleopCycle::new(
        ForwardConfig::default(),
        BackwardConfig::default(),
        master.clone(),
        puma,
        &legs0,
        &joints,
    )
    .expect("engaged");
    let mut k = 0u64;
    c.bench_function("teleop_cycle_step", |b| {
        b.iter(|| {
            k += 1;
            let t = k as f64 * 1e-3;
            let pose = master.home()
                * Isometry3::translation(0.01 * (t * 3.0).sin(), 0.0, 0.01 * (t * 2.0).sin());
            let input = CycleInput {
                legs: master.leg_lengths(&pose),
                joints,
                wrench: Vector6::new(0.0, 0.0, -5.0 * (t * 40.0).sin(), 0.0, 0.0, 0.0),
            };
            black_box(cycle.step(black_box(&input)).expect("cycle"))
        })
    });
    let mut back = BackwardPath::new(BackwardConfig::default()).expect("design");
    let w = Vector6::new(1.0, -2.0, 3.0, 0.1, 0.2, 0.3);
    c.bench_function("backward_path_six_notch_channels", |b| {
        b.iter(|| black_box(back.step(black_box(&w))))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
