//! Locating the cone tool's tip in an image (section 4.5.1) and gating the
//! measurement (section 4.5.2).
//!
//! From the predicted tool pose and the current calibration we compute the
//! cone's two profile (extremal) lines ([`profile`]), place 21 control points
//! on each, search the image for the edge along each control point's normal
//! ([`edge`]), fit a line to each profile's edgels robustly ([`line_fit`]) and
//! intersect the two lines. The result is accepted only inside the innovation
//! covariance ellipse around the predicted tip ([`gate`]).

pub mod edge;
pub mod gate;
pub mod line_fit;
pub mod locate;
pub mod profile;

pub use gate::{GateDecision, chi_square_2dof, gate};
pub use locate::{TipLocation, TipLocator, TipPrediction};
pub use profile::{ConeTool, ProfileLine};
