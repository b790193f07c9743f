//! Multi-camera model-based pose tracking: chapter 5 of the thesis.
//!
//! (Crate docs are completed with the tracker module.)

pub mod collinearity;
pub mod edge_search;
pub mod experiments;
pub mod init;
pub mod kalman;
pub mod pose_solve;
pub mod report;
pub mod robust;
pub mod tracker;
