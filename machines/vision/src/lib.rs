//! Vision for the rig: the 10-parameter pinhole camera (chapter 4,
//! appendix A), object models from ViSP `.cao` files with control points and
//! visibility (section 5.4.3), a synthetic renderer of the workcell, and the
//! camera sources (synthetic, image sequences, Video4Linux).
//!
//! * [`camera`]: `x_cam = R(a) X + t`, `u = fx x/z + u0`, `v = fy y/z + v0`
//!   (z forward, v down, positive focal lengths), analytic Jacobians, the
//!   TOML camera file ([`camera::file`](mod@camera::file)).
//! * [`model`]: [`ObjectModel`] (points, unique edges, faces with outward
//!   normals), the `.cao` reader ([`cao`]) and control points
//!   ([`model::control`]).
//! * [`visibility`]: facing faces, silhouettes, occlusion of control points.
//! * [`render`]: the synthetic camera (z-buffer, Lambertian shading, clutter,
//!   distractors, noise, the cone tool).
//! * [`source`]: the [`source::FrameSource`] trait and its implementations.
//! * [`visp`]: ViSP's castle sequence (poses, intrinsics, models).
//! * [`so3`]: angle-axis rotations and their derivative.

pub mod camera;
pub mod model;
pub mod render;
pub mod so3;
pub mod source;
pub mod visibility;
pub mod visp;

pub use camera::{Camera, Intrinsics, Projection, Ray};
pub use model::{ObjectModel, cao};
