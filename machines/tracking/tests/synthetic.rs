//! Synthetic three-camera experiments of section 5.3 (rendered by
//! `vision::render`): static accuracy, Figure 5.4, Figure 5.6, and dynamic
//! tracking through a sinusoid with distractors and occlusion.

use nalgebra::{Isometry3, Vector3};
use tracking::experiments::{
    DynamicSetup, convergence_comparison, dynamic_run, optic_axis_comparison, static_accuracy,
};

#[test]
fn static_accuracy_with_three_cameras() {
    let base = Isometry3::new(Vector3::new(0.005, -0.01, 0.0), Vector3::new(0.1, 0.2, 0.3));
    let results = static_accuracy(&base, &[0.0, 30.0, 60.0], &[0, 1, 2], 6);
    for r in &results {
        eprintln!(
            "static, {:5.1} deg: {:.3} mm, {:.4} deg",
            r.angle_deg, r.translation_mm, r.rotation_deg
        );
    }
    for r in &results {
        assert!(r.translation_mm < 0.5, "{r:?}");
        assert!(r.rotation_deg < 0.1, "{r:?}");
    }
}

#[test]
fn three_cameras_fix_depth_that_one_camera_does_not() {
    let angles: Vec<f64> = (0..6).map(|k| -20.0 + 25.0 * k as f64).collect();
    let fig = optic_axis_comparison(&angles, 5);
    let rms = |name: &str| {
        let s = fig.series.iter().find(|s| s.name == name).expect(name);
        (s.points.iter().map(|p| p.1 * p.1).sum::<f64>() / s.points.len() as f64).sqrt()
    };
    let one = rms("1 camera: along optic axis");
    let three = rms("3 cameras: along optic axis");
    let one_across = rms("1 camera: across optic axis");
    eprintln!(
        "Figure 5.4 data: rms error along camera 0's optic axis: 1 camera {one:.3} mm, 3 cameras {three:.3} mm; \
         1 camera across the axis {one_across:.3} mm"
    );
    for s in &fig.series {
        eprintln!("  {}: {:?}", s.name, s.points);
    }
    assert!(three < 0.5, "three cameras: {three} mm");
    assert!(one > 2.0 * three, "one camera {one} mm vs three {three} mm");
    assert!(
        one > one_across,
        "single-camera error lies along the optic axis"
    );
}

#[test]
fn both_robust_stages_converge_fastest() {
    let (tf, rf) = convergence_comparison(0.012, 4f64.to_radians(), 5, 40);
    for (t, r) in tf.series.iter().zip(&rf.series) {
        eprintln!(
            "Figure 5.6 data, {:16}: mm {:?}\n{:>36} deg {:?}",
            t.name,
            t.points
                .iter()
                .map(|p| (p.1 * 100.0).round() / 100.0)
                .collect::<Vec<_>>(),
            "",
            r.points
                .iter()
                .map(|p| (p.1 * 1000.0).round() / 1000.0)
                .collect::<Vec<_>>()
        );
    }
    let after = |name: &str, k: usize| {
        tf.series
            .iter()
            .find(|s| s.name == name)
            .expect(name)
            .points[k]
            .1
    };
    // Both stages: within a millimetre after the thesis's three iterations.
    assert!(
        after("both", 3) < 1.0,
        "both after 3: {} mm",
        after("both", 3)
    );
    assert!(after("both", 3) <= after("no robust stage", 3) + 0.05);
}

#[test]
fn sinusoid_with_distractors_stays_locked() {
    let frames = dynamic_run(&DynamicSetup {
        frames: 50,
        fps: 25.0,
        amplitude: 0.02,
        frequency: 2.5,
        distractors: 30,
        occlude_camera0: false,
    });
    summarise("sinusoid + distractors", &frames);
    assert!(frames.iter().all(|f| f.tracked));
    // Measured: at most ~0.07 mm and 0.05 deg.
    assert!(
        frames
            .iter()
            .all(|f| f.translation_mm < 1.0 && f.rotation_deg < 0.3)
    );
}

#[test]
fn partial_occlusion_of_one_camera_is_tolerated() {
    let frames = dynamic_run(&DynamicSetup {
        frames: 40,
        fps: 25.0,
        amplitude: 0.02,
        frequency: 2.5,
        distractors: 0,
        occlude_camera0: true,
    });
    summarise("sinusoid + occluded camera 0", &frames);
    assert!(frames.iter().all(|f| f.tracked));
    // Measured: at most ~0.07 mm and 0.05 deg.
    assert!(
        frames
            .iter()
            .all(|f| f.translation_mm < 1.0 && f.rotation_deg < 0.3)
    );
}

fn summarise(label: &str, frames: &[tracking::experiments::DynamicFrame]) {
    let n = frames.len() as f64;
    let mean_t = frames.iter().map(|f| f.translation_mm).sum::<f64>() / n;
    let max_t = frames.iter().map(|f| f.translation_mm).fold(0.0, f64::max);
    let max_r = frames.iter().map(|f| f.rotation_deg).fold(0.0, f64::max);
    let rej = frames.iter().map(|f| f.rejected).sum::<f64>() / n;
    let c0 = frames.iter().map(|f| f.camera0_inliers as f64).sum::<f64>() / n;
    for f in frames {
        eprintln!(
            "  t {:.2}: {:.3} mm {:.3} deg rejected {:.2} cam0 inliers {} {:.0} us",
            f.t, f.translation_mm, f.rotation_deg, f.rejected, f.camera0_inliers, f.cycle_us
        );
        if f.translation_mm > 1.0 {
            for it in &f.iterations {
                eprintln!("     {it:?}");
            }
        }
    }
    eprintln!(
        "{label}: mean {mean_t:.3} mm, max {max_t:.3} mm, max {max_r:.3} deg, \
         {:.0}% of found edges rejected, camera 0 inliers {c0:.0}",
        rej * 100.0
    );
}

/// The peg and the hole: two objects tracked at once, the peg descending
/// above the block and hiding part of it from some cameras.
#[test]
fn peg_and_hole_are_tracked_together() {
    use tracking::edge_search::GrayView;
    use tracking::experiments::{pose_error, three_camera_rig};
    use tracking::tracker::{Tracker, TrackerConfig};
    use vision::ObjectModel;
    use vision::render::{Mesh, RenderConfig, Renderer, SceneObject};

    let rig = three_camera_rig();
    let hole = ObjectModel::cuboid(Vector3::new(0.1, 0.1, 0.04));
    let peg = ObjectModel::cuboid(Vector3::new(0.02, 0.02, 0.08));
    let hole_mesh = Mesh::from_model_with_face_albedo(&hole, &[0.5, 0.7, 0.6, 0.8, 0.9, 0.55]);
    let peg_mesh = Mesh::from_model_with_face_albedo(&peg, &[0.95, 0.35, 0.45, 0.3, 0.4, 0.5]);
    let hole_pose = Isometry3::new(Vector3::new(0.0, 0.0, -0.04), Vector3::new(0.0, 0.0, 0.3));
    let peg_at = |k: usize| {
        Isometry3::new(
            Vector3::new(0.01, -0.01, 0.16 - 0.002 * k as f64),
            Vector3::new(0.0, 0.0, -0.2),
        )
    };
    let mut tracker = Tracker::new(
        rig.iter().map(|v| v.camera).collect(),
        TrackerConfig::default(),
    );
    tracker.add_object("hole", hole, hole_pose);
    tracker.add_object("peg", peg, peg_at(0));
    let mut renderer = Renderer::new(RenderConfig::default());
    let mut worst = [(0.0f64, 0.0f64); 2];
    for k in 0..15 {
        let scene = [
            SceneObject::new(hole_mesh.clone(), hole_pose),
            SceneObject::new(peg_mesh.clone(), peg_at(k)),
        ];
        let images = renderer.render_all(&rig, &scene, k as u64);
        let views: Vec<GrayView<'_>> = images
            .iter()
            .map(|i| GrayView::new(i.width() as usize, i.height() as usize, i.as_raw()).unwrap())
            .collect();
        let report = tracker.track(&views).unwrap();
        assert!(report.objects.iter().all(|o| o.tracked), "frame {k}");
        for (i, truth) in [hole_pose, peg_at(k)].iter().enumerate() {
            let (t, r) = pose_error(&tracker.objects()[i].pose(), truth);
            worst[i] = (worst[i].0.max(t), worst[i].1.max(r));
        }
    }
    eprintln!(
        "peg and hole: worst hole error {:.3} mm {:.3} deg, worst peg error {:.3} mm {:.3} deg",
        worst[0].0, worst[0].1, worst[1].0, worst[1].1
    );
    assert!(worst[0].0 < 0.5 && worst[0].1 < 0.2);
    assert!(worst[1].0 < 1.0 && worst[1].1 < 0.5);
}
