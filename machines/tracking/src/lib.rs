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
//! - [`report`]: per-frame reports (timings, counts, residuals).
//! - [`experiments`]: the synthetic experiments of section 5.3 as data.
//! - [`figures`]: those experiments drawn as Figures 5.4 and 5.6 (PNG).
//!
//! Cameras, models, visibility and the renderer come from [`vision`].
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
pub mod pose_solve;
pub mod report;
pub mod robust;
pub mod tracker;
