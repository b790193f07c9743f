//! Issue 15: the peg and the hole block rendered by three 768 × 576 cameras
//! (fx = 1400 px, about 1.5 m away), the peg moving. Every frame within
//! 5 mm, the mean under 2 mm, and never Locked while more than 5 mm off;
//! the thesis's stages alone lose the same scenes. Each case's row of the
//! README's table must be what the case prints (renew the table with
//! `cargo run -p tracking --profile test --example scene_table -- --update-doc`).

use report::quoted::{Tolerance, block, compare};
use tracking::edge_search::GrayView;
use tracking::lock::LockState;
use tracking::scenes::{
    Scene, SceneFrame, SceneRun, Summary, TABLE_HEADER, case, cases, run, summarise,
};

const README: &str = include_str!("../README.md");

/// The README's figures are printed with three decimals; a change of the
/// code or the platform that moves them further must renew the table.
const TOLERANCE: Tolerance = Tolerance {
    absolute: 0.002,
    relative: 0.02,
};

fn print(label: &str, frames: &[SceneFrame]) -> Summary {
    for (k, f) in frames.iter().enumerate() {
        eprintln!(
            "  {label} {k:2}: peg {:6.3} mm (axis {:+7.3}) {:5.2} deg {:?}, block {:6.3} mm {:?}",
            f.peg_mm, f.peg_axis_mm, f.peg_deg, f.peg_lock, f.block_mm, f.block_lock
        );
    }
    let s = summarise(frames);
    eprintln!(
        "{label}: mean {:.3} mm, max {:.3} mm, {:.0}% within 2 mm, {} false locks",
        s.mean_mm,
        s.max_mm,
        100.0 * s.within_2mm,
        s.false_locks
    );
    s
}

/// Run the case `name`, check its README row, return its summary.
fn run_case(name: &str) -> Summary {
    let c = case(name).expect("a case of that name");
    let s = print(name, &c.run());
    let quoted = block(README, "scenes").expect("README.md marks the `scenes` table");
    let prefix = format!("| {} |", c.label);
    let line = quoted
        .lines()
        .find(|l| l.starts_with(&prefix))
        .unwrap_or_else(|| panic!("README's table has no row `{prefix}`"));
    if let Err(e) = compare(line, &c.row(&s), TOLERANCE) {
        panic!(
            "README's row of `{name}` is stale; run `cargo run -p tracking --profile test \
             --example scene_table -- --update-doc`\n{e}"
        );
    }
    s
}

/// The requirement on a scene.
fn kept(name: &str) {
    let s = run_case(name);
    assert!(s.max_mm < 5.0, "{name}: max {:.2} mm", s.max_mm);
    assert!(s.mean_mm < 2.0, "{name}: mean {:.2} mm", s.mean_mm);
    assert_eq!(s.false_locks, 0, "{name}: Locked while > 5 mm off");
}

/// The failure of issue 15 reproduced: more than 5 mm off (the lock state
/// still never claims Locked there).
fn lost(name: &str) {
    let s = run_case(name);
    assert!(s.max_mm > 5.0, "{name}: the thesis's stages kept it: {s:?}");
    assert_eq!(s.false_locks, 0, "{name}: Locked while > 5 mm off");
}

#[test]
fn the_readme_table_lists_every_case_in_order() {
    let quoted = block(README, "scenes").expect("README.md marks the `scenes` table");
    let labels: Vec<String> = quoted
        .lines()
        .skip(TABLE_HEADER.lines().count())
        .map(|l| {
            l.split(" | ")
                .next()
                .unwrap_or("")
                .trim_start_matches("| ")
                .to_string()
        })
        .collect();
    let expected: Vec<String> = cases().iter().map(|c| c.label.to_string()).collect();
    assert_eq!(labels, expected);
    assert!(quoted.starts_with(TABLE_HEADER));
}

#[test]
fn still_scene_is_locked() {
    let frames = run(&Scene {
        frames: 6,
        ..Scene::default()
    });
    let s = print("still", &frames);
    assert_eq!(frames.last().unwrap().peg_lock, LockState::Locked);
    assert!(s.max_mm < 0.5);
}

#[test]
fn sinusoid_along_the_peg_axis_at_2_5_hz() {
    kept("sinusoid");
}

#[test]
fn reach_across_the_hole_block() {
    kept("reach");
}

#[test]
fn textured_cluttered_background() {
    kept("clutter");
}

#[test]
fn occluder_covers_one_camera_for_a_second() {
    kept("occluder");
}

#[test]
fn thesis_stages_alone_lose_the_peg_in_the_sinusoid() {
    lost("thesis sinusoid");
}

/// Not the failure the issue expected: the thesis's stages keep this
/// reach (its motion is across the peg's axis, which the long edges hold,
/// and the block's edges are told apart by the collinearity stage). The
/// row is kept in the table to say so.
#[test]
fn thesis_stages_alone_keep_the_reach() {
    let s = run_case("thesis reach");
    assert_eq!(s.false_locks, 0);
}

/// The thesis's stages lose the peg in the occluder scene, but in its
/// first frames, before the panel arrives, as in the sinusoid: the loss is
/// the motion's, not the panel's.
#[test]
fn thesis_stages_alone_lose_the_peg_in_the_occluder_scene() {
    lost("thesis occluder");
}

/// A pose planted 20 mm along the peg's axis (the direction only the end
/// edges hold) is reported Lost within two frames, then re-acquired and
/// Locked again within a few more.
#[test]
fn planted_error_along_the_weak_axis_is_lost_then_reacquired() {
    let scene = Scene {
        frames: 14,
        ..Scene::default()
    };
    let mut r = SceneRun::new(&scene);
    for k in 0..5 {
        r.step(k);
    }
    assert_eq!(r.errors(4).peg_lock, LockState::Locked);
    let pose = r.tracker.objects()[0].pose();
    let axis = pose.rotation * nalgebra::Vector3::z();
    let wrong = nalgebra::Isometry3::from_parts(
        (pose.translation.vector + axis * 0.02).into(),
        pose.rotation,
    );
    r.tracker.plant_pose(0, wrong);
    let mut lost_at = None;
    let mut relocked_at = None;
    for k in 5..scene.frames {
        let (report, f) = r.step(k);
        let o = &report.expect("cycle").objects[0];
        eprintln!(
            "frame {k}: peg {:.3} mm (axis {:+.3}) {:?} reacquired {} support {:.3} nis {:.1}",
            f.peg_mm, f.peg_axis_mm, f.peg_lock, o.reacquired, o.evidence.support, o.evidence.nis
        );
        assert!(
            !f.claims_locked_while_off(5.0),
            "frame {k}: Locked while off"
        );
        if lost_at.is_none() && f.peg_lock == LockState::Lost {
            lost_at = Some(k);
        }
        if lost_at.is_some() && relocked_at.is_none() && f.peg_lock == LockState::Locked {
            relocked_at = Some(k);
        }
    }
    let lost_at = lost_at.expect("never reported Lost");
    assert!(lost_at <= 6, "Lost only at frame {lost_at}");
    let relocked_at = relocked_at.expect("never re-acquired");
    assert!(relocked_at <= lost_at + 4, "relocked at {relocked_at}");
    assert!(r.errors(scene.frames - 1).peg_mm < 1.0);
}

/// `image` moved by `dx` (0 to 1) pixels to the right, linearly
/// interpolated (the first column stays).
fn shifted(image: &image::GrayImage, dx: f64) -> image::GrayImage {
    image::GrayImage::from_fn(image.width(), image.height(), |x, y| {
        let at = |x: u32| image.get_pixel(x, y)[0] as f64;
        let v = (1.0 - dx) * at(x) + dx * at(x.saturating_sub(1));
        image::Luma([v.round() as u8])
    })
}

/// Camera 1 fed an image shifted by a few pixels (as if it had been
/// nudged): its edges no longer agree with the pose the other two hold, and
/// the lock state says Degraded, never Locked, naming camera 1. Without the
/// agreement check the same frames are called Locked.
#[test]
fn a_camera_fed_a_shifted_image_degrades_the_lock() {
    let states = |check: bool| {
        let scene = Scene {
            frames: 10,
            ..Scene::default()
        };
        let mut config = tracking::scenes::tracker_config(&scene);
        if !check {
            config.lock.camera_disagrees_px = f64::INFINITY;
        }
        let mut r = SceneRun::with_config(&scene, config);
        let mut out = Vec::new();
        for k in 0..scene.frames {
            let mut images = r.render(k);
            if k >= 4 {
                images[1] = shifted(&images[1], SHIFT_PX);
            }
            let report = r.tracker.track(&GrayView::all(&images)).expect("cycle");
            let o = &report.objects[0];
            eprintln!(
                "check {check} frame {k}: {:?} residuals {:?} fractions {:?} dropped {:?}",
                o.lock,
                o.evidence.camera_residual_px,
                o.evidence.camera_fraction,
                o.evidence.dropped_cameras
            );
            out.push((o.lock, o.evidence.camera_residual_px.clone()));
        }
        out
    };
    let with = states(true);
    assert!(with[..4].iter().all(|(s, _)| *s == LockState::Locked));
    for (s, residuals) in &with[4..] {
        assert_ne!(*s, LockState::Locked);
        let worst = residuals
            .iter()
            .enumerate()
            .filter_map(|(c, r)| r.map(|r| (c, r)))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(c, _)| c);
        assert_eq!(worst, Some(1), "{residuals:?}");
    }
    let without = states(false);
    assert!(
        without[4..].iter().any(|(s, _)| *s == LockState::Locked),
        "the other checks alone already catch the shift: pick a smaller one"
    );
}

/// Pixels camera 1's image is shifted by: small enough that the pose
/// stage keeps most of its edges (at 2 px it drops them, and the inlier
/// fraction alone degrades the lock).
const SHIFT_PX: f64 = 0.8;
