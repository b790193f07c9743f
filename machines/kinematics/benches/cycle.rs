//! The kinematics of one 1 kHz cycle: Puma inverse kinematics (nearest
//! branch) plus its Jacobian, and the Stewart forward kinematics warm-started
//! from the pose 1 ms earlier.

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use kinematics::{Joints, Puma560, StewartPlatform};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};

fn bench(c: &mut Criterion) {
    let puma = Puma560::nominal();
    let q = Joints::new(0.1, 0.7, -2.6, 0.3, -0.6, 0.2);
    let target = puma.forward(&q);
    c.bench_function("puma_ik_nearest_plus_jacobian", |b| {
        b.iter(|| {
            let s = puma
                .inverse_nearest(black_box(&target), black_box(&q))
                .expect("reachable");
            black_box(puma.jacobian(&s))
        })
    });
    let s = StewartPlatform::default();
    let pose = s.home()
        * Isometry3::from_parts(
            Translation3::new(0.02, -0.01, 0.03),
            UnitQuaternion::from_euler_angles(0.2, -0.1, 0.3),
        );
    let before = s.home()
        * Isometry3::from_parts(
            Translation3::new(0.0195, -0.0102, 0.0303),
            UnitQuaternion::from_euler_angles(0.199, -0.101, 0.302),
        );
    let legs = s.leg_lengths(&pose);
    c.bench_function("stewart_fk_warm_1ms", |b| {
        b.iter(|| {
            black_box(
                s.forward(black_box(&legs), black_box(&before))
                    .expect("regular"),
            )
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
