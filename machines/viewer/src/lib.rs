//! Renderers fed by the view controller (thesis sections 3.4.3-3.4.4): a web
//! viewer served on 127.0.0.1 and the thesis's Geomview.
//!
//! Both take the same plain input, defined in [`scene`] so this crate knows
//! nothing of the rig: a [`Scene`] of named, coloured meshes once, then a
//! [`ViewUpdate`] (time, [`Camera`], object poses, supervisor states) per
//! change of the view controller's frame.
//!
//! ```no_run
//! use viewer::{Camera, Mesh, Scene, SceneObject, ViewUpdate, WebViewer};
//! use nalgebra::Isometry3;
//!
//! let scene = Scene {
//!     objects: vec![SceneObject {
//!         name: "peg".into(),
//!         mesh: Mesh::cuboid([0.01, 0.01, 0.05]),
//!         colour: [220, 120, 40],
//!     }],
//! };
//! let web = WebViewer::start("127.0.0.1:0".parse().unwrap(), scene)?;
//! println!("viewer at {}", web.url());
//! web.publish(&ViewUpdate {
//!     time_s: 0.0,
//!     camera: Camera::new(0, Isometry3::translation(0.0, 0.0, -0.5)),
//!     poses: vec![("peg".into(), Isometry3::identity())],
//!     states: vec![("teleop".into(), "Teleoperating".into())],
//! });
//! # Ok::<(), std::io::Error>(())
//! ```
//!
//! - [`WebViewer`]: `start(addr, scene)`, `url()`, `publish(&update)` (never
//!   blocks: a slow page drops old updates), `shutdown()` or drop.
//! - [`Geomview`]: a geomview process fed GCL on its standard input;
//!   [`gcl`] makes the text (OOGL geometry once, `xform-set` per update).

pub mod gcl;
pub mod geomview;
pub mod scene;
pub mod web;
pub mod wire;

pub use geomview::Geomview;
pub use scene::{Camera, Mesh, MeshError, Scene, SceneError, SceneObject, ViewUpdate};
pub use web::{WebStats, WebViewer};
