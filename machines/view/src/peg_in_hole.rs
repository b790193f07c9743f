//! The peg-in-hole task of thesis section 6.3: the geometry and the contact
//! that decides whether a peg goes in.
//!
//! Frames: the hole frame has its origin at the centre of the hole's mouth,
//! `z` up out of the plate; the peg frame has its origin at the peg's tip,
//! `z` up along the peg. The peg is keyed: it fits only with its frame
//! aligned to the hole's (within [`HoleGeometry::angle_tol_rad`]).
//!
//! Contact is kinematic, the way a stiff plate and a chamfered hole act on a
//! compliant slave: a peg outside the hole cannot go below the plate (its tip
//! rests on the surface); it enters only with its tip within the chamfer's
//! capture radius of the axis and its orientation within tolerance, and once
//! inside the walls hold it within the clearance of the axis and the
//! tolerance of the hole's orientation, down to the bottom.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// The dimensions of the hole.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HoleGeometry {
    /// Depth from the mouth to the bottom, m.
    pub depth_m: f64,
    /// Radius about the axis within which the chamfer guides the tip in, m.
    pub capture_m: f64,
    /// Radial play of the peg inside the hole, m.
    pub clearance_m: f64,
    /// Largest misorientation with which the keyed peg still enters, rad.
    pub angle_tol_rad: f64,
    /// The peg counts as seated within this of the bottom, m.
    pub seat_tol_m: f64,
}

impl Default for HoleGeometry {
    fn default() -> Self {
        HoleGeometry {
            depth_m: 0.03,
            capture_m: 2.5e-3,
            clearance_m: 0.5e-3,
            angle_tol_rad: 3f64.to_radians(),
            seat_tol_m: 1e-3,
        }
    }
}

/// The peg's tip in the hole frame, split the way the contact needs it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Relative {
    /// Tip offset from the axis in the hole's `xy` plane, m.
    pub lateral: Vector3<f64>,
    /// Tip height above the mouth (negative inside), m.
    pub height: f64,
    /// Peg orientation relative to the hole's.
    pub rotation: UnitQuaternion<f64>,
}

impl Relative {
    /// The peg pose `peg` (world) seen from the hole at `hole` (world).
    pub fn of(hole: &Isometry3<f64>, peg: &Isometry3<f64>) -> Self {
        let rel = hole.inverse() * peg;
        let t = rel.translation.vector;
        Relative {
            lateral: Vector3::new(t.x, t.y, 0.0),
            height: t.z,
            rotation: rel.rotation,
        }
    }

    fn to_pose(self, hole: &Isometry3<f64>) -> Isometry3<f64> {
        let t = self.lateral + Vector3::z() * self.height;
        hole * Isometry3::from_parts(Translation3::from(t), self.rotation)
    }
}

/// Whether the peg is in the hole, and how the plate and walls move it.
#[derive(Clone, Debug, PartialEq)]
pub struct PegInHole {
    pub hole: Isometry3<f64>,
    pub geometry: HoleGeometry,
    inside: bool,
}

/// `r` turned back towards the identity so that its angle is at most `max`.
fn limit_angle(r: UnitQuaternion<f64>, max: f64) -> UnitQuaternion<f64> {
    match r.axis_angle() {
        Some((axis, angle)) if angle > max => UnitQuaternion::from_axis_angle(&axis, max),
        _ => r,
    }
}

impl PegInHole {
    pub fn new(hole: Isometry3<f64>, geometry: HoleGeometry) -> Self {
        PegInHole {
            hole,
            geometry,
            inside: false,
        }
    }

    /// Whether the peg's tip is in the hole.
    pub fn inside(&self) -> bool {
        self.inside
    }

    /// Whether the peg sits at the bottom of the hole.
    pub fn seated(&self, peg: &Isometry3<f64>) -> bool {
        self.inside
            && Relative::of(&self.hole, peg).height
                <= -self.geometry.depth_m + self.geometry.seat_tol_m
    }

    /// Whether a peg in relative pose `rel` may pass the mouth.
    fn admits(&self, rel: &Relative) -> bool {
        rel.lateral.norm() <= self.geometry.capture_m
            && rel.rotation.angle() <= self.geometry.angle_tol_rad
    }

    /// Where the peg is when the slave drives it towards `free` (world): the
    /// pose the plate and walls allow. Non-finite input leaves the peg state
    /// alone and returns the pose unchanged.
    pub fn constrain(&mut self, free: &Isometry3<f64>) -> Isometry3<f64> {
        let mut rel = Relative::of(&self.hole, free);
        if !(rel.lateral.iter().all(|x| x.is_finite()) && rel.height.is_finite()) {
            return *free;
        }
        let g = self.geometry;
        if self.inside && rel.height > 0.0 {
            self.inside = false;
        } else if !self.inside && rel.height <= 0.0 {
            self.inside = self.admits(&rel);
        }
        if self.inside {
            // The walls: within the clearance of the axis, within the
            // tolerance of the key, no deeper than the bottom.
            let r = rel.lateral.norm();
            if r > g.clearance_m {
                rel.lateral *= g.clearance_m / r;
            }
            rel.rotation = limit_angle(rel.rotation, g.angle_tol_rad);
            rel.height = rel.height.max(-g.depth_m);
        } else {
            // The plate: the tip rests on the surface.
            rel.height = rel.height.max(0.0);
        }
        rel.to_pose(&self.hole)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn hole() -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(0.5, 0.1, 0.02),
            UnitQuaternion::from_euler_angles(0.0, 0.0, 0.3),
        )
    }

    fn peg_at(x: f64, y: f64, z: f64, tilt: f64) -> Isometry3<f64> {
        hole()
            * Isometry3::from_parts(
                Translation3::new(x, y, z),
                UnitQuaternion::from_euler_angles(tilt, 0.0, 0.0),
            )
    }

    #[test]
    fn an_aligned_peg_goes_in_and_is_seated() {
        let mut task = PegInHole::new(hole(), HoleGeometry::default());
        task.constrain(&peg_at(0.001, 0.0, 0.01, 0.0));
        assert!(!task.inside());
        let p = task.constrain(&peg_at(0.001, 0.0, -0.01, 0.0));
        assert!(task.inside());
        // The walls centre the tip within the clearance.
        let rel = Relative::of(&task.hole, &p);
        assert_relative_eq!(rel.lateral.norm(), 0.5e-3, epsilon = 1e-12);
        assert!(!task.seated(&p));
        let p = task.constrain(&peg_at(0.0, 0.0, -0.05, 0.0));
        assert!(task.seated(&p));
        assert_relative_eq!(Relative::of(&task.hole, &p).height, -0.03, epsilon = 1e-12);
    }

    #[test]
    fn a_misplaced_or_tilted_peg_rests_on_the_plate() {
        for (x, tilt) in [(0.004, 0.0), (0.0, 0.1)] {
            let mut task = PegInHole::new(hole(), HoleGeometry::default());
            let p = task.constrain(&peg_at(x, 0.0, -0.02, tilt));
            assert!(!task.inside());
            let rel = Relative::of(&task.hole, &p);
            assert_relative_eq!(rel.height, 0.0, epsilon = 1e-12);
            assert_relative_eq!(rel.lateral.x, x, epsilon = 1e-12);
            assert!(!task.seated(&p));
        }
    }

    #[test]
    fn a_peg_pulled_out_leaves_the_hole() {
        let mut task = PegInHole::new(hole(), HoleGeometry::default());
        task.constrain(&peg_at(0.0, 0.0, -0.01, 0.0));
        assert!(task.inside());
        task.constrain(&peg_at(0.01, 0.0, 0.005, 0.0));
        assert!(!task.inside());
    }

    proptest::proptest! {
        /// Whatever the slave tries, the peg never passes through the plate
        /// and, once in, stays within the walls and above the bottom.
        #[test]
        fn the_plate_and_walls_always_hold(
            path in proptest::collection::vec(
                (-0.01..0.01f64, -0.01..0.01f64, -0.05..0.02f64, -0.2..0.2f64),
                1..40,
            )
        ) {
            let g = HoleGeometry::default();
            let mut task = PegInHole::new(hole(), g);
            for (x, y, z, tilt) in path {
                let was_inside = task.inside();
                let p = task.constrain(&peg_at(x, y, z, tilt));
                let rel = Relative::of(&task.hole, &p);
                if task.inside() {
                    proptest::prop_assert!(rel.lateral.norm() <= g.clearance_m + 1e-12);
                    proptest::prop_assert!(rel.rotation.angle() <= g.angle_tol_rad + 1e-9);
                    proptest::prop_assert!(rel.height >= -g.depth_m - 1e-12);
                    // Entering needs the tip within the capture radius.
                    if !was_inside {
                        proptest::prop_assert!((x * x + y * y).sqrt() <= g.capture_m);
                    }
                } else {
                    proptest::prop_assert!(rel.height >= -1e-12);
                    proptest::prop_assert!(!task.seated(&p));
                }
            }
        }
    }

    #[test]
    fn non_finite_input_is_passed_through_without_changing_state() {
        let mut task = PegInHole::new(hole(), HoleGeometry::default());
        let bad = Isometry3::translation(f64::NAN, 0.0, 0.0);
        let out = task.constrain(&bad);
        assert!(out.translation.x.is_nan());
        assert!(!task.inside());
    }
}
