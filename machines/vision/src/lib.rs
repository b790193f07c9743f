//! Vision for the rig: the 10-parameter pinhole camera (chapter 4,
//! appendix A), object models from ViSP `.cao` files with control points and
//! visibility (section 5.4.3), a synthetic renderer of the workcell, and the
//! camera sources (synthetic, image sequences, Video4Linux).

pub mod camera;
pub mod model;
pub mod render;
pub mod so3;
pub mod source;
pub mod visibility;
pub mod visp;

pub use camera::{Camera, Intrinsics, Projection, Ray};
pub use model::{ObjectModel, cao};
