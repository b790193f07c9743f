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
    /// The handle target (master base frame) for `hand`. The forward path
    /// turns the slave by `Ra dR_m Ra^-1` for a master turn `dR_m`, so the
    /// hand's turn since the index, `dR_h`, asks the master for
    /// `Ra^-1 dR_h Ra` (positions are scaled, rotations are not).
    pub fn master_target(&self, hand: &Isometry3<f64>) -> Isometry3<f64> {
        let d = hand.translation.vector - self.start_hand.translation.vector;
        let dm = self.alignment.to_master(&d) / self.scale.max(1e-9);
        let ra = self.alignment.rotation();
        let turn = hand.rotation * self.start_hand.rotation.inverse();
        Isometry3::from_parts(
            Translation3::from(self.home.translation.vector + dm),
            ra.inverse() * turn * ra * self.home.rotation,
        )
    }

    /// The same target relative to home, in home's own axes (what the
    /// simulated hand aims for: `home * relative`).
    pub fn from_home(&self, hand: &Isometry3<f64>) -> Isometry3<f64> {
        self.home.inverse() * self.master_target(hand)
    }

    /// Its position part alone.
    pub fn offset_from_home(&self, hand: &Isometry3<f64>) -> Vector3<f64> {
        self.from_home(hand).translation.vector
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

    #[test]
    fn a_turn_of_the_hand_turns_the_slave_by_as_much_through_the_forward_path() {
        use nalgebra::UnitQuaternion;
        let start = UnitQuaternion::from_euler_angles(3.0, 0.1, -0.4);
        let m = HandMapping {
            start_hand: Isometry3::from_parts(Translation3::new(0.5, 0.1, 0.2), start),
            home: Isometry3::from_parts(
                Translation3::new(0.0, 0.0, 0.2),
                UnitQuaternion::from_euler_angles(0.0, 0.2, 0.0),
            ),
            alignment: Alignment::direct(0.4),
            scale: 2.0,
        };
        // A 2 degree tilt of the hand, about a horizontal axis.
        let tilt = UnitQuaternion::from_scaled_axis(Vector3::new(0.03, -0.02, 0.0));
        let hand = Isometry3::from_parts(m.start_hand.translation, tilt * start);
        let target = m.master_target(&hand);
        // Forward: slave = Ra (R_m R_M0^-1) Ra^-1 R_S0.
        let ra = m.alignment.rotation();
        let slave = ra * (target.rotation * m.home.rotation.inverse()) * ra.inverse() * start;
        assert!(slave.angle_to(&hand.rotation) < 1e-12);
        let still = m.from_home(&m.start_hand);
        assert!(still.rotation.angle() < 1e-12 && still.translation.vector.norm() < 1e-12);
    }
}
