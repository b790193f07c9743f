//! Initialisation from operator-picked vertices in two cameras of the rig,
//! then tracking from the recovered pose.

use nalgebra::{Isometry3, Vector2, Vector3};
use tracking::edge_search::GrayView;
use tracking::experiments::{pose_error, test_mesh, test_object, three_camera_rig};
use tracking::init::{PickedPoint, initialise_pose};
use tracking::tracker::{Tracker, TrackerConfig};
use vision::render::{RenderConfig, Renderer, SceneObject};

#[test]
fn picked_points_start_the_tracker_which_then_converges() {
    let rig = three_camera_rig();
    let model = test_object();
    let truth = Isometry3::new(
        Vector3::new(0.02, 0.01, -0.01),
        Vector3::new(0.2, -0.1, 0.6),
    );
    // The operator clicks four vertices in cameras 0 and 1, off by up to a pixel.
    let clicks = [
        Vector2::new(0.6, -0.4),
        Vector2::new(-0.5, 0.8),
        Vector2::new(0.3, 0.3),
        Vector2::new(-0.7, -0.2),
    ];
    let picks: Vec<PickedPoint> = [0usize, 1, 2, 6]
        .iter()
        .zip(clicks)
        .map(|(&v, err)| {
            let world = truth * model.points[v];
            PickedPoint {
                object: model.points[v],
                views: [0usize, 1]
                    .iter()
                    .map(|&c| {
                        let cam = &rig[c].camera;
                        (cam.projection_matrix(), cam.project(&world).unwrap() + err)
                    })
                    .collect(),
            }
        })
        .collect();
    let start = initialise_pose(&picks).unwrap();
    let (t0, r0) = pose_error(&start, &truth);
    eprintln!("initial pose from picks: {t0:.2} mm, {r0:.2} deg");
    assert!(t0 < 5.0 && r0 < 2.0, "{t0} mm {r0} deg");

    let mut tracker = Tracker::new(
        rig.iter().map(|v| v.camera).collect(),
        TrackerConfig::default(),
    );
    tracker.add_object("box", model.clone(), start);
    let mut renderer = Renderer::new(RenderConfig::default());
    let scene = [SceneObject::new(test_mesh(&model), truth)];
    for f in 0..4 {
        let images = renderer.render_all(&rig, &scene, f);
        let views: Vec<GrayView<'_>> = images
            .iter()
            .map(|i| GrayView::new(i.width() as usize, i.height() as usize, i.as_raw()).unwrap())
            .collect();
        tracker.track(&views).unwrap();
    }
    let (t, r) = pose_error(&tracker.objects()[0].pose(), &truth);
    eprintln!("after 4 frames: {t:.3} mm, {r:.3} deg");
    assert!(t < 0.2 && r < 0.1, "{t} mm {r} deg");
}
