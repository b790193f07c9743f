//! What a run looks like while it goes: the whole rig's [`Progress`], given
//! to the caller's observer after every operator sample (the progress bar
//! and the web viewer are drawn from it).

use crate::view::ViewFrame;
use crate::world::io::Truth;
use view::model_operator::Phase;

/// What the run looks like now (given to the caller's observer every
/// operator sample).
#[derive(Debug, Clone, Copy)]
pub struct Progress<'a> {
    /// Simulated time (s).
    pub t: f64,
    pub limit_s: f64,
    pub phase: Phase,
    /// Each supervisor's state, in the order teleop, tracker, view.
    pub states: &'a [(&'static str, String); 3],
    /// What the view controller shows.
    pub view: &'a ViewFrame,
    /// The view frame's version: changes when the view controller publishes.
    pub view_version: u64,
    /// Latest tracking error of the peg (mm), once tracked.
    pub peg_error_mm: Option<f64>,
    /// The simulation's truth (drawn as the arm, the ghost and the force).
    pub truth: &'a Truth,
    /// What the web viewer reads from the rig's processes.
    pub taps: &'a crate::world::display::Taps,
}
