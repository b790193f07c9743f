//! Puma 560: forward/inverse round trips and Jacobians against finite differences.

use approx::assert_relative_eq;
use kinematics::dh::DhParam;
use kinematics::puma::wrap;
use kinematics::{Configuration, Joints, Puma560};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;

/// Joint vectors inside the limits and away from the three singularities
/// (wrist: q5 = 0; elbow: arm straight; shoulder: wrist centre on axis 1).
fn regular_joints() -> impl Strategy<Value = Joints> {
    let lim = kinematics::JointLimits::puma560();
    let ranges: Vec<_> = (0..6).map(|i| lim.min[i]..lim.max[i]).collect();
    ranges
        .prop_map(Joints::from_iterator)
        .prop_filter("regular pose", |q| {
            let puma = Puma560::nominal();
            let t = q[2] + 0.4318f64.atan2(0.0203);
            let x = 0.4318 * q[1].cos() + 0.4323 * (q[1] + t).cos();
            q[4].sin().abs() > 0.05
                && t.sin().abs() > 0.05
                && x.abs() > 0.05
                && puma.limits.check(q).is_ok()
        })
}

fn angle_gap(a: &Joints, b: &Joints) -> f64 {
    (0..6).map(|i| wrap(a[i] - b[i]).abs()).fold(0.0, f64::max)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn inverse_of_forward_returns_the_joints(q in regular_joints()) {
        let puma = Puma560::nominal();
        let pose = puma.forward(&q);
        let config = puma.configuration(&q);
        let back = puma.inverse(&pose, config).expect("reachable");
        prop_assert!(angle_gap(&back, &q) < 1e-9, "joints {q:?} came back {back:?}");
        let again = puma.forward(&back);
        prop_assert!((again.translation.vector - pose.translation.vector).norm() < 1e-9);
        prop_assert!(again.rotation.angle_to(&pose.rotation) < 1e-9);
    }

    #[test]
    fn every_branch_reaches_the_pose(q in regular_joints()) {
        let puma = Puma560::nominal();
        let pose = puma.forward(&q);
        for config in Configuration::all() {
            if let Ok(sol) = puma.inverse_unlimited(&pose, config) {
                let p = puma.forward(&sol);
                prop_assert!((p.translation.vector - pose.translation.vector).norm() < 1e-9);
                prop_assert!(p.rotation.angle_to(&pose.rotation) < 1e-9);
                prop_assert_eq!(puma.configuration(&sol).arm, config.arm);
            }
        }
    }

    #[test]
    fn nearest_solution_is_the_current_joints(q in regular_joints()) {
        let puma = Puma560::nominal();
        let back = puma.inverse_nearest(&puma.forward(&q), &q).expect("reachable");
        prop_assert!((back - q).amax() < 1e-9);
    }
}

#[test]
fn out_of_reach_is_an_error_not_a_panic() {
    let puma = Puma560::nominal();
    let far = Isometry3::from_parts(Translation3::new(2.0, 0.0, 0.0), UnitQuaternion::identity());
    assert!(puma.inverse(&far, Configuration::all()[0]).is_err());
    let inside = Isometry3::from_parts(
        Translation3::new(0.0, 0.01, 0.0),
        UnitQuaternion::identity(),
    );
    assert!(puma.inverse(&inside, Configuration::all()[0]).is_err());
    let nan = Isometry3::from_parts(
        Translation3::new(f64::NAN, 0.0, 0.0),
        UnitQuaternion::identity(),
    );
    assert!(puma.inverse_nearest(&nan, &Joints::zeros()).is_err());
}

fn sample_joints() -> Vec<Joints> {
    vec![
        Joints::new(0.1, 0.7, -2.9, 0.3, 0.8, -0.4),
        Joints::new(-1.2, 1.9, -0.3, -1.0, -0.6, 2.0),
        Joints::new(2.0, 0.2, 0.5, 2.5, 1.2, -3.0),
    ]
}

#[test]
fn geometric_jacobian_matches_finite_differences() {
    let puma = Puma560::nominal();
    let h = 1e-6;
    for q in sample_joints() {
        let j = puma.jacobian(&q);
        for k in 0..6 {
            let mut qp = q;
            let mut qm = q;
            qp[k] += h;
            qm[k] -= h;
            let (tp, tm) = (puma.forward(&qp), puma.forward(&qm));
            let dp = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
            let dw = (tp.rotation * tm.rotation.inverse()).scaled_axis() / (2.0 * h);
            assert_relative_eq!(
                Vector3::from(j.fixed_view::<3, 1>(0, k)),
                dp,
                epsilon = 1e-7
            );
            assert_relative_eq!(
                Vector3::from(j.fixed_view::<3, 1>(3, k)),
                dw,
                epsilon = 1e-7
            );
        }
    }
}

#[test]
fn dh_jacobian_matches_finite_differences() {
    let mut puma = Puma560::nominal();
    // Non-trivial base and tool so their effect on the derivatives is covered.
    puma.table.base = Isometry3::from_parts(
        Translation3::new(0.1, -0.2, 0.67),
        UnitQuaternion::from_euler_angles(0.0, 0.0, 0.4),
    );
    puma.table.tool = Isometry3::translation(0.0, 0.02, 0.15);
    let h = 1e-6;
    for q in sample_joints() {
        let j = puma.table.pose_jacobian_wrt_dh(q.as_slice()).unwrap();
        let jp = puma.table.position_jacobian_wrt_dh(q.as_slice()).unwrap();
        assert_eq!(j.ncols(), 24);
        for link in 0..6 {
            for which in DhParam::ALL {
                let mut up = puma.table.clone();
                let mut down = puma.table.clone();
                *up.param_mut(link, which) += h;
                *down.param_mut(link, which) -= h;
                let tp = up.forward(q.as_slice()).unwrap();
                let tm = down.forward(q.as_slice()).unwrap();
                let dp = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
                let dw = (tp.rotation * tm.rotation.inverse()).scaled_axis() / (2.0 * h);
                let c = which.column(link);
                assert_relative_eq!(Vector3::from(jp.column(c)), dp, epsilon = 1e-7);
                assert_relative_eq!(
                    Vector3::from(j.fixed_view::<3, 1>(3, c)),
                    dw,
                    epsilon = 1e-7
                );
            }
        }
    }
}

#[test]
fn joint_limits_are_checked() {
    let puma = Puma560::nominal();
    let mut q = Joints::zeros();
    assert!(puma.limits.check(&q).is_ok());
    q[4] = 2.0;
    assert!(matches!(
        puma.limits.check(&q),
        Err(kinematics::KinematicsError::JointLimit { joint: 4, .. })
    ));
}
