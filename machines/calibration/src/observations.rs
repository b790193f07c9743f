//! The offline observations file: calibrate from your own recordings.
//!
//! JSON, one object:
//!
//! ```json
//! {
//!   "cameras": [ { "name": "cam0", "width": 768, "height": 576 }, ... ],
//!   "image_sigma": 0.1,
//!   "tool_offset": 0.15,
//!   "points": [
//!     { "joints": [0.1, -0.5, 0.3, 0.0, 0.8, 0.0],
//!       "images": [[412.3, 300.1], null, [201.0, 188.5]] },
//!     { "world": [0.45, 0.15, -0.25], "world_sigma": 0.0003,
//!       "images": [[...], [...], [...]] }
//!   ]
//! }
//! ```
//!
//! - `cameras`: one entry per camera, in image order; sizes are copied to the
//!   camera file.
//! - `image_sigma` (optional, default 0.1 px): tip measurement noise.
//! - `tool_offset` (optional, default 0.15 m): flange to tip along the flange z
//!   axis, for points given by `joints`.
//! - every point has either `joints` (six Puma 560 joint angles, radians; the
//!   world point is the nominal forward kinematics and its covariance comes
//!   from the kinematic tolerances of section 4.3.2) or `world` (metres, in
//!   the robot base frame) with an optional isotropic `world_sigma` (metres,
//!   default 0.3 mm) or a full 3x3 `covariance` (m^2);
//! - `images`: per camera the tip's pixel `[u, v]`, or `null` where that
//!   camera did not see it.

use crate::bundle::{Observation, THESIS_IMAGE_SIGMA};
use crate::error::{check_image_sigma, check_pixel, check_point_covariances, check_world};
use crate::pipeline::CalibrationData;
use crate::robot::{KinematicSigmas, tip_covariance};
use crate::sim::tool_transform;
use kinematics::Puma560;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// A camera's name and image size.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraInfo {
    pub name: String,
    pub width: u32,
    pub height: u32,
}

/// One calibration point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointRecord {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joints: Option<[f64; 6]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub world: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub world_sigma: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub covariance: Option<[[f64; 3]; 3]>,
    pub images: Vec<Option<[f64; 2]>>,
}

/// The whole file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObservationsFile {
    pub cameras: Vec<CameraInfo>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub image_sigma: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tool_offset: Option<f64>,
    pub points: Vec<PointRecord>,
}

/// The longest flange-to-tip offset accepted, metres (a tool, not a crane).
pub const MAX_TOOL_OFFSET: f64 = 10.0;

/// Default isotropic world-point uncertainty, metres.
pub const DEFAULT_WORLD_SIGMA: f64 = 0.3e-3;

impl ObservationsFile {
    pub fn parse(text: &str) -> Result<ObservationsFile, String> {
        serde_json::from_str(text).map_err(|e| format!("observations file: {e}"))
    }

    /// The correspondences, with every point's world position and covariance.
    pub fn to_data(&self) -> Result<CalibrationData, String> {
        let nc = self.cameras.len();
        if nc == 0 {
            return Err("observations file: no cameras".into());
        }
        let tool_offset = self.tool_offset.unwrap_or(0.15);
        if tool_offset.abs() > MAX_TOOL_OFFSET {
            return Err(format!(
                "observations file: tool_offset must be at most {MAX_TOOL_OFFSET} m (got {tool_offset})"
            ));
        }
        let mut puma = Puma560::nominal();
        puma.table.tool = tool_transform(tool_offset);
        let sigmas = KinematicSigmas::default();
        let image_sigma = self.image_sigma.unwrap_or(THESIS_IMAGE_SIGMA);
        check_image_sigma(image_sigma)
            .map_err(|e| format!("observations file: `image_sigma`: {e}"))?;
        let mut data = CalibrationData {
            camera_count: nc,
            image_sigma,
            ..CalibrationData::default()
        };
        for (i, p) in self.points.iter().enumerate() {
            let (x, cov) = match (&p.joints, &p.world) {
                (Some(q), None) => {
                    let x = puma
                        .table
                        .tool_position(q)
                        .map_err(|e| format!("point {i}: joints: {e}"))?
                        .coords;
                    let cov = tip_covariance(&puma.table, q, &sigmas)
                        .ok_or(format!("point {i}: joints unusable"))?;
                    (x, cov)
                }
                (None, Some(w)) => {
                    let cov = match (&p.covariance, p.world_sigma) {
                        (Some(_), Some(_)) => {
                            return Err(format!(
                                "point {i}: give `world_sigma` or `covariance`, not both"
                            ));
                        }
                        (Some(c), None) => Matrix3::from_fn(|r, k| c[r][k]),
                        (None, Some(s)) if !(s > 0.0 && s.is_finite()) => {
                            return Err(format!(
                                "point {i}: world_sigma must be a positive length in metres, got {s}"
                            ));
                        }
                        (None, s) => Matrix3::identity() * s.unwrap_or(DEFAULT_WORLD_SIGMA).powi(2),
                    };
                    let x = Vector3::from(*w);
                    check_world(&[x]).map_err(|e| format!("point {i}: {e}"))?;
                    check_point_covariances(&[cov]).map_err(|_| {
                        format!("point {i}: the covariance is not positive definite")
                    })?;
                    (x, cov)
                }
                _ => {
                    return Err(format!(
                        "point {i}: give exactly one of `joints` and `world`"
                    ));
                }
            };
            if p.images.len() != nc {
                return Err(format!(
                    "point {i}: {} image entries for {nc} cameras",
                    p.images.len()
                ));
            }
            for (j, u) in p.images.iter().enumerate() {
                if let Some(u) = u {
                    check_pixel(u, data.observations.len())
                        .map_err(|e| format!("point {i}, camera {j}: {e}"))?;
                    data.observations.push(Observation {
                        camera: j,
                        point: i,
                        pixel: *u,
                    });
                }
            }
            data.world.push(x);
            data.world_blocks.push(cov);
        }
        Ok(data)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_both_point_forms_and_reports_errors() {
        let text = r#"{
            "cameras": [{"name": "cam0", "width": 768, "height": 576}, {"name": "cam1", "width": 768, "height": 576}],
            "points": [
                {"joints": [0.1, -0.5, 0.3, 0.0, 0.8, 0.0], "images": [[400.0, 300.0], null]},
                {"world": [0.4, 0.1, -0.2], "world_sigma": 0.001, "images": [[1.0, 2.0], [3.0, 4.0]]}
            ]
        }"#;
        let f = ObservationsFile::parse(text).unwrap();
        let d = f.to_data().unwrap();
        assert_eq!(d.world.len(), 2);
        assert_eq!(d.observations.len(), 3);
        assert!((d.world_blocks[1][(0, 0)] - 1e-6).abs() < 1e-18);
        assert!(d.world_blocks[0].trace() > 0.0);
        let bad = r#"{"cameras": [{"name": "c", "width": 1, "height": 1}], "points": [{"images": [null]}]}"#;
        let err = ObservationsFile::parse(bad).unwrap().to_data().unwrap_err();
        assert!(err.contains("point 0"), "{err}");
        assert!(ObservationsFile::parse("{\"cameras\": [], \"pointz\": []}").is_err());
    }

    /// Found by the `observations` fuzz target: a coordinate with many
    /// digits read one unit in the last place off (serde_json's fast float
    /// parsing), so the file written back read as another file.
    #[test]
    fn a_long_coordinate_is_read_exactly_and_writes_back_to_itself() {
        let long = "407777777777777777777777774444444444444444444444444444444444444444444444444444444444444444444444777777777777777777777777777777777777777770.0";
        let text = format!(
            r#"{{"cameras": [{{"name": "cam0", "width": 768, "height": 576}}],
                "points": [{{"world": [0.4, 0.1, -0.2], "images": [[{long}, 300.1]]}}]}}"#
        );
        let f = ObservationsFile::parse(&text).unwrap();
        let u = f.points[0].images[0].unwrap()[0];
        assert_eq!(u, long.parse::<f64>().unwrap(), "correctly rounded");
        let written = serde_json::to_string(&f).unwrap();
        assert_eq!(ObservationsFile::parse(&written).unwrap(), f);
    }

    fn one_point(extra: &str, point: &str) -> Result<CalibrationData, String> {
        let text = format!(
            r#"{{"cameras": [{{"name": "c", "width": 768, "height": 576}}]{extra},
                "points": [{{"world": [0.1, 0.2, 0.3], "images": [[1.0, 2.0]]}}, {point}]}}"#
        );
        ObservationsFile::parse(&text)?.to_data()
    }

    #[test]
    fn bad_numbers_are_refused_by_name() {
        let ok = r#"{"world": [0.4, 0.1, -0.2], "images": [[1.0, 2.0]]}"#;
        assert!(one_point("", ok).is_ok());
        let e = one_point(
            "",
            r#"{"world": [0.4, 0.1, -0.2], "world_sigma": -0.001, "images": [[1.0, 2.0]]}"#,
        )
        .unwrap_err();
        assert!(
            e.contains("point 1") && e.contains("world_sigma") && e.contains("-0.001"),
            "{e}"
        );
        let e = one_point(r#", "image_sigma": 0"#, ok).unwrap_err();
        assert!(e.contains("zero"), "{e}");
        let e = one_point(
            "",
            r#"{"world": [1e30, 0.1, -0.2], "images": [[1.0, 2.0]]}"#,
        )
        .unwrap_err();
        assert!(e.contains("point 1") && e.contains("plausible"), "{e}");
        assert!(!e.contains("coplanar"), "{e}");
        let e = one_point(
            "",
            r#"{"world": [0.4, 0.1, -0.2], "images": [[1e30, 2.0]]}"#,
        )
        .unwrap_err();
        assert!(
            e.contains("point 1, camera 0") && e.contains("plausible"),
            "{e}"
        );
        let e = one_point(
            "",
            r#"{"world": [0.4, 0.1, -0.2], "covariance": [[1e-6, 0, 0], [0, -1e-6, 0], [0, 0, 1e-6]], "images": [[1.0, 2.0]]}"#,
        )
        .unwrap_err();
        assert!(
            e.contains("point 1") && e.contains("positive definite"),
            "{e}"
        );
    }
}
