//! Renderers fed by the view controller (thesis sections 3.4.3-3.4.4): a web
//! viewer served on 127.0.0.1 and the thesis's Geomview.
//!
//! Both take the same plain input, defined in [`scene`] so this crate knows
//! nothing of the rig: a [`Scene`] once (named, coloured meshes; the rig's
//! cameras; the supervisors' statecharts, [`Chart`], from fsm-lang's model),
//! then a [`ViewUpdate`] per change of the view controller's frame (time,
//! [`Camera`], object poses, supervisor states, and for the web viewer the
//! true poses of tracked objects, [`Force`]s, plotted signals, fired
//! [`Transition`]s, [`CameraImage`]s and the tracker's lock states).
//!
//! # The page
//!
//! The web page is two files compiled into the binary (`web/page/`), drawn
//! with the 2D canvas by a small software z-buffer, no library. Why not a
//! WebGL library: the scene is a few hundred polygons, so a software
//! rasteriser is fast enough, and it draws the same pixels in every browser,
//! headless Chromium without a GPU included, which is what the tests compare;
//! the rig's binary stays self-contained (no vendored files, no network);
//! and the hidden-line wireframe needs the per-pixel face ids that a
//! hand-written z-buffer keeps anyway.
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
//!     ..Default::default()
//! };
//! let web = WebViewer::start("127.0.0.1:0".parse().unwrap(), scene)?;
//! println!("viewer at {}", web.url());
//! web.publish(&ViewUpdate {
//!     time_s: 0.0,
//!     camera: Camera::new(0, Isometry3::translation(0.0, 0.0, -0.5)),
//!     poses: vec![("peg".into(), Isometry3::identity())],
//!     states: vec![("teleop".into(), "Teleoperating".into())],
//!     ..Default::default()
//! });
//! # Ok::<(), std::io::Error>(())
//! ```
//!
//! - [`WebViewer`]: `start(addr, scene)` or `start_with(ViewerConfig, scene)`,
//!   `url()`, `publish(&update)` (never blocks: a slow page drops its oldest
//!   queued updates), `stats()`, `shutdown()` or drop. After the run,
//!   `start_replay()` or `serve_replay(&stop)` serve the recorded updates with
//!   a time slider; `replay_of(config, scene, &updates)` serves a recording.
//!   Loopback only unless [`ViewerConfig::public`] (print
//!   [`public_warning`] then); the stream only for the page's own origin; at
//!   most [`ViewerConfig::max_clients`] pages (see [`web`]).
//! - [`Geomview`]: `spawn(Geomview::command(), &scene)` starts
//!   `geomview -nopanels -c -` and feeds it GCL on its standard input;
//!   `publish(&update)` (never blocks either), `send(gcl)` for raw commands,
//!   `shutdown()` or drop. [`gcl`] makes the text (OOGL geometry once,
//!   `xform-set` per update).
//! - [`ViewSink`]: what both have in common, for a rig that drives either or
//!   both (`Vec<Box<dyn ViewSink>>`).
//!
//! From the view controller (`machines::view`), an update is its
//! `ViewFrame` plus the current viewpoint's index and the supervisors'
//! states:
//!
//! ```text
//! ViewUpdate {
//!     time_s,
//!     camera: Camera::new(actions.views.current, frame.camera),
//!     poses: frame.objects.iter().map(|o| (o.name.clone(), o.pose)).collect(),
//!     states: vec![("teleop".into(), teleop_state), ...],
//!     ..Default::default()
//! }
//! ```
//!
//! Scene meshes come from the workcell's `.cao` models with
//! [`Mesh::from_cao`] or [`Mesh::from_model`] (a `vision::ObjectModel`), or
//! [`Mesh::cuboid`].

pub mod chart;
pub mod gcl;
pub mod geomview;
pub mod scene;
pub mod web;
pub mod wire;

pub use geomview::Geomview;

/// Something the view controller's frames are published to: the web viewer,
/// geomview, or a list of them. `publish` never blocks on the renderer.
pub trait ViewSink: Send + Sync {
    fn publish(&self, update: &ViewUpdate);
}

impl ViewSink for WebViewer {
    fn publish(&self, update: &ViewUpdate) {
        WebViewer::publish(self, update);
    }
}

impl ViewSink for Geomview {
    fn publish(&self, update: &ViewUpdate) {
        Geomview::publish(self, update);
    }
}

impl<S: ViewSink> ViewSink for Vec<S> {
    fn publish(&self, update: &ViewUpdate) {
        for s in self {
            s.publish(update);
        }
    }
}

impl<S: ViewSink + ?Sized> ViewSink for Box<S> {
    fn publish(&self, update: &ViewUpdate) {
        (**self).publish(update);
    }
}
pub use chart::{Chart, ChartError};
pub use scene::{
    Camera, CameraImage, Force, Mesh, MeshError, Pixels, Scene, SceneCamera, SceneError,
    SceneObject, Transition, ViewUpdate,
};
pub use web::access::public_warning;
pub use web::{ViewerConfig, WebStats, WebViewer};
