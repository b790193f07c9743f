//! Virtual view control (thesis section 3.4.3 and chapter 6): the numerical
//! parts, free of state machines.
//!
//! - [`display_filter`]: the single-pole Tustin display filter set from a
//!   brick-wall bandwidth, for positions and (on SO(3)) orientations;
//! - [`operator_models`]: the channel-capacity and minimum-variance operator
//!   models behind Figures 6.4(b) and 6.5(b);
//! - [`viewpoint`]: the virtual cameras, the two stored views and the
//!   position/velocity mappings from master to camera.
//!
//! Proprioceptive alignment (`R^-1(phi, 0, 0)`) is shared with the teleop
//! forward path: `force_reflection::alignment`.

pub mod display_filter;
pub mod operator_models;
pub mod viewpoint;
