//! The operator's side of the whole-rig run.
//!
//! The model operator (`view::model_operator`, chapter 6) watches the
//! displayed peg and hole (the view controller's filtered poses of the
//! tracker's estimates) and moves its hand. The hand pose is absolute, in
//! world (slave) axes. [`HandMapping`] turns it into the master handle's
//! target, the inverse of the teleop forward path's alignment and scaling,
//! so the hand holds the master and teleoperation moves the peg.
//! [`operator_config`] tells the operator the workcell's hole.

use super::layout::Workcell;
use force_reflection::alignment::Alignment;
use nalgebra::{Isometry3, Translation3, Vector3};
use view::model_operator::OperatorConfig;

/// The operator's settings for `cell`: it knows how deep the hole is.
///
/// The operator's depth is that of the peg's frame origin (the centre of the
/// contact sphere): 5 mm short of the floor, so that its push past the
/// "bottom" just reaches the floor.
pub fn operator_config(base: &OperatorConfig, cell: &Workcell) -> OperatorConfig {
    OperatorConfig {
        depth_m: (cell.spec.hole_depth - cell.tip_radius - base.push_m).max(0.0),
        ..base.clone()
    }
}

/// From the operator's hand (world axes) to the master handle's target
/// (master base frame): the inverse of the forward path's mapping
/// `p_s = p_S0 + k R_a (p_m - p_M0)` for the index taken when the deadman
/// was pressed with the hand at `start_hand` and the master at `home`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandMapping {
    pub start_hand: Isometry3<f64>,
    pub home: Isometry3<f64>,
    pub alignment: Alignment,
    pub scale: f64,
}

impl HandMapping {
    /// The handle target (master base frame) for `hand`; orientation stays home's.
    pub fn master_target(&self, hand: &Isometry3<f64>) -> Isometry3<f64> {
        let d = hand.translation.vector - self.start_hand.translation.vector;
        let dm = self.alignment.to_master(&d) / self.scale.max(1e-9);
        Isometry3::from_parts(
            Translation3::from(self.home.translation.vector + dm),
            self.home.rotation,
        )
    }

    /// The same target as an offset from home in home's own axes (what the
    /// simulated hand aims for: `home * offset`).
    pub fn offset_from_home(&self, hand: &Isometry3<f64>) -> Vector3<f64> {
        let target = self.master_target(hand);
        (self.home.inverse() * target).translation.vector
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hand_mapping_undoes_the_forward_path() {
        let m = HandMapping {
            start_hand: Isometry3::translation(0.5, 0.1, 0.2),
            home: Isometry3::translation(0.0, 0.0, 0.2),
            alignment: Alignment::direct(0.4),
            scale: 2.0,
        };
        let hand = Isometry3::translation(0.53, 0.08, 0.15);
        let target = m.master_target(&hand);
        // Forward: slave = S0 + k Ra (m - M0).
        let slave = m.start_hand.translation.vector
            + m.scale
                * m.alignment
                    .to_slave(&(target.translation.vector - m.home.translation.vector));
        assert!((slave - hand.translation.vector).norm() < 1e-12);
        assert!(m.offset_from_home(&m.start_hand).norm() < 1e-12);
    }
}
