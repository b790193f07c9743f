//! The whole simulated rig: the teleop, tracker and view supervisors on the
//! runtime, the operator inserting a peg into a hole through the master while
//! three rendered cameras feed the tracker and the view controller shows what
//! it tracks.
//!
//! - [`layout`]: the workcell's geometry (peg, block and hole, cameras, contact);
//! - [`io`]: the teleop controller's devices, with the hand and truth boards;
//! - [`operator`]: the model operator's settings and the hand-to-master mapping;
//! - [`scenario`]: the run itself, returning an [`scenario::Outcome`];
//! - [`display`]: what the web viewer is given;
//! - [`summary`]: the run's figures and its text summary;
//! - [`report`]: the report directory (JSON, trace, PNG plots);
//! - [`supervisors`]: timing and hand-back hooks around the supervisors' actions;
//! - [`watch`]: a supervisor's current state on a board.

pub mod display;
pub mod io;
pub mod layout;
pub mod operator;
pub mod report;
pub mod scenario;
pub mod summary;
pub mod supervisors;
pub mod watch;
