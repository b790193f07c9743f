//! Linear calibration: exact recovery, graceful degradation with noise,
//! and clear errors for degenerate input.

use approx::assert_relative_eq;
use calibration::{CalibrationError, CameraVector, calibrate_linear, pinhole};
use nalgebra::{Vector2, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

fn true_camera() -> CameraVector {
    // About 2.5 m from the origin, looking back at it.
    CameraVector::from_column_slice(&[
        3100.0, 3050.0, 400.0, 300.0, 0.4, -2.6, 0.3, 0.05, -0.02, 2.5,
    ])
}

fn cloud(n: usize, seed: u64) -> Vec<Vector3<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            Vector3::new(
                rng.random_range(-0.3..0.3),
                rng.random_range(-0.3..0.3),
                rng.random_range(-0.3..0.3),
            )
        })
        .collect()
}

fn images(c: &CameraVector, world: &[Vector3<f64>]) -> Vec<Vector2<f64>> {
    world
        .iter()
        .map(|x| pinhole::project(c, x).unwrap())
        .collect()
}

#[test]
fn recovers_a_known_camera_exactly_from_noise_free_points() {
    let c = true_camera();
    for n in [6, 7, 20, 100] {
        let world = cloud(n, n as u64);
        let lin = calibrate_linear(0, &images(&c, &world), &world).unwrap();
        assert_relative_eq!(lin.params, c, epsilon = 1e-6, max_relative = 1e-7);
        assert!(lin.skew.abs() < 1e-6, "skew {}", lin.skew);
        assert!(lin.rms_residual < 1e-7);
    }
}

#[test]
fn degrades_gracefully_with_noise() {
    let c = true_camera();
    let world = cloud(80, 7);
    let clean = images(&c, &world);
    let mut last_err = 0.0;
    for sigma in [0.01, 0.1, 1.0] {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let noise = Normal::new(0.0, sigma).unwrap();
        let noisy: Vec<_> = clean
            .iter()
            .map(|u| u + Vector2::new(noise.sample(&mut rng), noise.sample(&mut rng)))
            .collect();
        let lin = calibrate_linear(0, &noisy, &world).unwrap();
        let rel_f = ((lin.params[0] - c[0]) / c[0]).abs();
        // Focal length error grows with noise, roughly in proportion; at
        // 1 px noise (ten times the thesis's) it stays within 5 %.
        assert!(
            rel_f < 0.05 * sigma.max(0.1),
            "sigma {sigma}: rel f error {rel_f}"
        );
        assert!(
            lin.rms_residual < 2.0 * sigma,
            "rms {} at sigma {sigma}",
            lin.rms_residual
        );
        assert!(lin.rms_residual > 0.3 * sigma);
        last_err = rel_f.max(last_err);
    }
    assert!(last_err > 0.0);
}

#[test]
fn fewer_than_six_points_is_an_error() {
    let c = true_camera();
    let world = cloud(5, 1);
    let err = calibrate_linear(2, &images(&c, &world), &world).unwrap_err();
    assert_eq!(
        err,
        CalibrationError::TooFewPoints {
            camera: 2,
            found: 5
        }
    );
    assert!(err.to_string().contains("camera 2"));
}

#[test]
fn a_camera_seeing_nothing_is_an_error() {
    let err = calibrate_linear(1, &[], &[]).unwrap_err();
    assert_eq!(err, CalibrationError::NoObservations { camera: 1 });
    assert_eq!(err.to_string(), "camera 1 sees no calibration point");
}

#[test]
fn coplanar_points_are_an_error() {
    let c = true_camera();
    let world: Vec<_> = cloud(30, 2)
        .into_iter()
        .map(|p| Vector3::new(p.x, p.y, 0.1))
        .collect();
    let err = calibrate_linear(0, &images(&c, &world), &world).unwrap_err();
    assert!(
        matches!(err, CalibrationError::CoplanarPoints { camera: 0, .. }),
        "{err:?}"
    );
    assert!(err.to_string().contains("coplanar"));
}

#[test]
fn non_finite_and_mismatched_input_are_errors() {
    let c = true_camera();
    let world = cloud(10, 4);
    let mut img = images(&c, &world);
    img[3].x = f64::NAN;
    let err = calibrate_linear(0, &img, &world).unwrap_err();
    assert_eq!(
        err,
        CalibrationError::NonFinite {
            what: "image point",
            index: 3
        }
    );
    let err = calibrate_linear(0, &img[..9], &world).unwrap_err();
    assert!(matches!(
        err,
        CalibrationError::LengthMismatch {
            images: 9,
            worlds: 10,
            ..
        }
    ));
}

#[test]
fn a_mirrored_image_is_refused_rather_than_given_a_negative_focal_length() {
    // x -> -x in the image cannot be produced by positive focal lengths with a
    // proper rotation: the decomposition must put the points behind it.
    let c = true_camera();
    let world = cloud(20, 5);
    let img: Vec<_> = images(&c, &world)
        .into_iter()
        .map(|u| Vector2::new(800.0 - u.x, u.y))
        .collect();
    let err = calibrate_linear(0, &img, &world).unwrap_err();
    assert!(
        matches!(err, CalibrationError::PointsBehindCamera { camera: 0, .. }),
        "{err:?}"
    );
}
