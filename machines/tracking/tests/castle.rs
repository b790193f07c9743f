//! ViSP's simulated castle sequence, tracked from the first ground-truth pose
//! through all 40 frames with one camera.
//!
//! ViSP 3.5's own edge tracker on this machine: mean translation error 1.7 mm
//! (max 7.9 mm), mean rotation error 0.6° (max 2.4°), about 1.5 ms per frame.

use std::path::PathBuf;
use tracking::edge_search::GrayView;
use tracking::tracker::{Tracker, TrackerConfig};
use vision::visp::{CastleSequence, camera_at_origin};

/// `shared/data/visp-castle-simu` in the nearest folder above the crate
/// that has it (the team's checkout and its worktrees sit at different
/// depths), or `$CASTLE_DATA`.
fn data_root() -> PathBuf {
    if let Some(p) = std::env::var_os("CASTLE_DATA") {
        return PathBuf::from(p);
    }
    let here = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    here.ancestors()
        .map(|a| a.join("shared/data/visp-castle-simu"))
        .find(|p| p.join("CameraPose").is_dir())
        .unwrap_or_else(|| here.join("../../../shared/data/visp-castle-simu"))
}

#[test]
fn castle_sequence_is_tracked_more_accurately_than_visp() {
    let root = data_root();
    if !root.join("CameraPose").is_dir() {
        // Under CI a missing data set is a failure, never a skip.
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "castle data not found at {}",
            root.display()
        );
        eprintln!("skipped: castle data not found at {}", root.display());
        return;
    }
    let seq = CastleSequence::open(&root).expect("castle sequence");
    let model = seq.castle_with_cube().expect("castle model");
    let camera = camera_at_origin(seq.intrinsics);
    let mut tracker = Tracker::new(vec![camera], TrackerConfig::default());
    tracker.add_object("castle", model, seq.poses[0]);
    let images: Vec<image::GrayImage> = seq
        .images
        .iter()
        .map(|p| image::open(p).expect("castle image").to_luma8())
        .collect();
    let mut t_err = Vec::new();
    let mut r_err = Vec::new();
    let mut times = Vec::new();
    for (i, img) in images.iter().enumerate() {
        let view =
            GrayView::new(img.width() as usize, img.height() as usize, img.as_raw()).unwrap();
        let report = tracker.track(&[view]).expect("cycle");
        times.push(report.times.total_us / 1000.0);
        let est = tracker.objects()[0].pose();
        let gt = seq.poses[i];
        let dt = (est.translation.vector - gt.translation.vector).norm() * 1000.0;
        let dr = (est.rotation * gt.rotation.inverse()).angle().to_degrees();
        let o = &report.objects[0];
        let last = o.iterations.last().cloned().unwrap_or_default();
        eprintln!(
            "frame {i:2}: {dt:6.3} mm {dr:6.3} deg  visible {:3} found {:3} inliers {:3} rms {:.2}px  {:.3} ms",
            last.control_points, last.found, last.pose_inliers, last.rms_after_px, times[i]
        );
        t_err.push(dt);
        r_err.push(dr);
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let max = |v: &[f64]| v.iter().cloned().fold(0.0, f64::max);
    let mut sorted = times.clone();
    sorted.sort_by(f64::total_cmp);
    eprintln!(
        "castle: translation mean {:.3} mm max {:.3} mm, rotation mean {:.3} deg max {:.3} deg, \
         median {:.3} ms/frame (ViSP: 1.7 / 7.9 mm, 0.6 / 2.4 deg, ~1.5 ms)",
        mean(&t_err),
        max(&t_err),
        mean(&r_err),
        max(&r_err),
        sorted[sorted.len() / 2]
    );
    assert_eq!(t_err.len(), 40);
    // Issue 15: no regression from 0.5 mm / 0.12 deg mean (measured
    // 0.465 / 0.107 on 18 December 2026).
    assert!(
        mean(&t_err) < 0.5,
        "mean translation error {:.3} mm",
        mean(&t_err)
    );
    assert!(
        max(&t_err) < 3.0,
        "max translation error {:.3} mm",
        max(&t_err)
    );
    assert!(
        mean(&r_err) < 0.12,
        "mean rotation error {:.3} deg",
        mean(&r_err)
    );
    assert!(
        max(&r_err) < 1.0,
        "max rotation error {:.3} deg",
        max(&r_err)
    );
}
