//! What a run looks like while it goes.

pub use super::whole_rig::Progress;
