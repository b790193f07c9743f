//! The calibration crate's error type.

/// Why a calibration step could not produce a result. Every variant names
/// the camera (by index) or the input that was at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CalibrationError {
    #[error("camera {camera}: {found} correspondences, linear calibration needs at least 6")]
    TooFewPoints { camera: usize, found: usize },
    #[error("camera {camera} sees no calibration point")]
    NoObservations { camera: usize },
    #[error(
        "camera {camera}: the world points are coplanar (smallest/largest spread ratio {ratio:.2e}); linear calibration needs a non-planar point set"
    )]
    CoplanarPoints { camera: usize, ratio: f64 },
    #[error(
        "camera {camera}: the correspondences do not determine a projection matrix (DLT null space has dimension > 1)"
    )]
    DegenerateConfiguration { camera: usize },
    #[error("camera {camera}: {count} of the world points lie behind the recovered camera")]
    PointsBehindCamera { camera: usize, count: usize },
    #[error("camera {camera}: the projection matrix has a singular left 3x3 block")]
    SingularProjection { camera: usize },
    #[error("{what}: non-finite value at index {index}")]
    NonFinite { what: &'static str, index: usize },
    #[error("observation {index} refers to {what} {id}, but only {count} exist")]
    BadIndex {
        index: usize,
        what: &'static str,
        id: usize,
        count: usize,
    },
    #[error("the world-point covariance is not positive definite ({0})")]
    CovarianceNotPositiveDefinite(&'static str),
    #[error(
        "the normal equations at the solution are singular; the parameter covariance is undefined"
    )]
    SingularCurvature,
    #[error(
        "image/world lists differ in length for camera {camera}: {images} image points, {worlds} world points"
    )]
    LengthMismatch {
        camera: usize,
        images: usize,
        worlds: usize,
    },
    #[error("tip location failed: {0}")]
    TipLocation(String),
}
