//! Multi-camera model-based pose tracking: chapter 5 of the thesis (RAPiD
//! extended to several calibrated cameras, with robust collinearity, a robust
//! pose stage and a constant-velocity Kalman filter).
//!
//! # The measurement model (sections 5.2.2-5.2.3)
//!
//! An object's pose is `X_w = R X_o + t` (object to world). A pose change
//! `δs = [v; ω]` moves a model point to `X_w + G δs` with
//! `G = [I | −[X_a]×]`, `X_a = R X_o` (rotation about the object origin in
//! world axes). Each visible control point `i` in camera `c` projects to
//! `x_ic`; the image edge is searched along the cardinal direction nearest to
//! the projected edge's unit normal `n̂_ic`, and the perpendicular distance
//! `m_ic = n̂_icᵀ(x'_ic − x_ic)` gives one scalar equation
//! `a_ic δs = m_ic`, `a_ic = n̂_icᵀ ∂x_ic/∂δs`. The equations of all cameras
//! are stacked and solved for `δs` (no correspondence between cameras is
//! needed: each camera only adds rows).
//!
//! # Modules
//!
//! - [`kalman`]: the 12-state constant-velocity filter (section 5.3.3).
//! - [`camera_states`]: the filter extended by the cameras' parameters
//!   (section 5.3.4), switched on by [`tracker::TrackerConfig::camera_states`].
//! - [`edge_search`]: the 1D search along a cardinal direction, sub-pixel.
//! - [`robust`]: LMedS scale estimate, inlier split, trial counts (5.3.2).
//! - [`collinearity`]: robust collinearity of the edge points of one line.
//! - [`pose_solve`]: least squares and the LMedS robust pose stage.
//! - [`tracker`]: the full cycle over cameras and objects.
//! - [`init`]: pose initialisation from picked points (section 5.4.2).
//! - [`lock`]: the lock state (Locked, Degraded, Lost) and its evidence.
//! - [`report`]: per-frame reports (timings, counts, residuals).
//! - [`experiments`]: the synthetic experiments of section 5.3 as data.
//! - [`figures`]: those experiments drawn as Figures 5.4 and 5.6 (PNG).
//! - [`scenes`]: the peg-and-hole scenes (motion, reach, clutter, occluder).
//!
//! Cameras, models, visibility and the renderer come from [`vision`].
//!
//! # What the tests show
//!
//! - `tests/castle.rs`: ViSP's castle sequence, 40 frames from the first
//!   ground-truth pose (skipped when `../shared/data` is missing).
//! - `tests/synthetic.rs`, on the rendered three-camera rig of
//!   [`experiments`]: static accuracy below 0.5 mm / 0.1°; one camera against
//!   three (Figure 5.4 data); convergence of the four robust configurations
//!   (Figure 5.6 data); tracking kept (every frame tracked, error below
//!   1 mm / 0.3°) through a 2.5 Hz, 20 mm sinusoid with 30 distractor
//!   segments per camera redrawn every frame
//!   (`sinusoid_with_distractors_stays_locked`), and through the same motion
//!   with about half the object hidden from camera 0 by an occluder
//!   (`partial_occlusion_of_one_camera_is_tolerated`); the peg and the hole
//!   tracked together.
//! - `tests/scenes.rs`, on the peg-and-hole scenes of [`scenes`] (three
//!   768 × 576 cameras, [`scenes::cases`]): a 2.5 Hz, 20 mm sinusoid along
//!   the peg's axis, a reach carrying the peg across the block, textured
//!   clutter and an occluder covering the peg in one camera for a second,
//!   each within 5 mm every frame, under 2 mm on average and never Locked
//!   while more than 5 mm off; the thesis's stages alone losing the
//!   sinusoid; a camera fed a shifted image degrading the lock; each case's
//!   row of the README's table checked against what it prints; a pose planted 20 mm along the peg's axis reported Lost on
//!   the next frame and re-acquired.
//! - `tests/figures.rs`: Figures 5.4 and 5.6 written as PNG ([`figures`]).
//! - `tests/camera_states.rs`: a nudged camera recalibrated by the filter
//!   ([`camera_states`]).
//! - `tests/initialise.rs`: picked points start the tracker.
//! - `benches/frame.rs`: one full three-camera cycle.
//!
//! ```no_run
//! use tracking::edge_search::GrayView;
//! use tracking::tracker::{Tracker, TrackerConfig};
//! # fn demo(cameras: Vec<vision::Camera>, model: vision::ObjectModel,
//! #         start: nalgebra::Isometry3<f64>, frames: Vec<Vec<Vec<u8>>>) {
//! let mut tracker = Tracker::new(cameras, TrackerConfig::default());
//! let peg = tracker.add_object("peg", model, start);
//! for set in &frames {
//!     let views: Vec<GrayView> = set
//!         .iter()
//!         .map(|pixels| GrayView::new(640, 480, pixels).unwrap())
//!         .collect();
//!     let report = tracker.track(&views).unwrap();
//!     println!("{:?} in {:.0} us", tracker.objects()[peg].pose(), report.times.total_us);
//! }
//! # }
//! ```

pub mod camera_states;
pub mod collinearity;
pub mod edge_search;
pub mod experiments;
pub mod figures;
pub mod init;
pub mod kalman;
pub mod lock;
pub mod pose_solve;
pub mod report;
pub mod robust;
pub mod scenes;
pub mod tracker;
