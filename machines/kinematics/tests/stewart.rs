//! Stewart master: forward kinematics tracking at 1 kHz over the thesis's workspace.

use std::f64::consts::PI;

use kinematics::StewartPlatform;
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A smooth random motion inside the workspace: a cylinder of radius 50 mm and
/// length 120 mm about home, roll/pitch/yaw within +/-30 degrees. Each degree of
/// freedom is a sum of three sinusoids up to 3 Hz (above the operator's 2.5 Hz).
struct Motion {
    terms: [[(f64, f64, f64); 3]; 6],
}

impl Motion {
    fn random(rng: &mut ChaCha8Rng) -> Self {
        let terms = std::array::from_fn(|_| {
            std::array::from_fn(|_| {
                (
                    rng.random_range(0.2..3.0),
                    rng.random_range(0.0..2.0 * PI),
                    rng.random_range(0.3..1.0),
                )
            })
        });
        Self { terms }
    }

    /// Each coordinate in [-1, 1].
    fn unit(&self, dof: usize, t: f64) -> f64 {
        let sum: f64 = self.terms[dof]
            .iter()
            .map(|(f, ph, a)| a * (2.0 * PI * f * t + ph).sin())
            .sum();
        let norm: f64 = self.terms[dof].iter().map(|(_, _, a)| a).sum();
        sum / norm
    }

    fn pose(&self, home: &Isometry3<f64>, t: f64) -> Isometry3<f64> {
        let (u, v) = (self.unit(0, t), self.unit(1, t));
        // Square [-1,1]^2 onto the disc of radius 50 mm.
        let r = 0.05 * u.abs().max(v.abs());
        let ang = v.atan2(u);
        let x = r * ang.cos();
        let y = r * ang.sin();
        let z = 0.06 * self.unit(2, t);
        let lim = 30.0 * PI / 180.0;
        let rot = UnitQuaternion::from_euler_angles(
            lim * self.unit(3, t),
            lim * self.unit(4, t),
            lim * self.unit(5, t),
        );
        home * Isometry3::from_parts(Translation3::new(x, y, z), rot)
    }
}

#[test]
fn forward_kinematics_converges_in_five_iterations_at_1khz() {
    let s = StewartPlatform::default();
    let home = s.home();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut worst = 0;
    for _ in 0..6 {
        let m = Motion::random(&mut rng);
        let mut estimate = m.pose(&home, 0.0);
        for k in 1..=3000 {
            let truth = m.pose(&home, k as f64 * 1e-3);
            let legs = s.leg_lengths(&truth);
            let rep = s.forward(&legs, &estimate).expect("regular pose");
            assert!(rep.converged, "step {k}: residual {}", rep.residual);
            assert!(
                rep.iterations <= 5,
                "step {k}: {} iterations",
                rep.iterations
            );
            assert!((rep.pose.translation.vector - truth.translation.vector).norm() < 1e-8);
            assert!(rep.pose.rotation.angle_to(&truth.rotation) < 1e-8);
            worst = worst.max(rep.iterations);
            estimate = rep.pose;
        }
    }
    assert!(worst >= 1);
}

#[test]
fn workspace_corners_are_well_conditioned() {
    let s = StewartPlatform::default();
    let lim = 30.0 * PI / 180.0;
    let mut worst: f64 = 0.0;
    for &(x, y) in &[(0.05, 0.0), (0.0, 0.05), (-0.035, -0.035)] {
        for &z in &[-0.06, 0.06] {
            for &r in &[-lim, lim] {
                for &p in &[-lim, lim] {
                    for &yaw in &[-lim, lim] {
                        let pose = s.home()
                            * Isometry3::from_parts(
                                Translation3::new(x, y, z),
                                UnitQuaternion::from_euler_angles(r, p, yaw),
                            );
                        // Rotation columns scaled by the platform radius so units agree.
                        let mut j = s.jacobian(&pose);
                        for c in 3..6 {
                            for r in 0..6 {
                                j[(r, c)] /= 0.08;
                            }
                        }
                        let sv = j.singular_values();
                        let cond = sv.max() / sv.min();
                        worst = worst.max(cond);
                        assert!(cond < 100.0, "condition {cond} at {pose:?}");
                    }
                }
            }
        }
    }
    println!("worst scaled condition number {worst:.1}");
}
