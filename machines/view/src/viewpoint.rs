//! Virtual cameras and how the master steers them (thesis section 3.4.3).
//!
//! A [`Viewpoint`] looks at a target point from azimuth `phi`, elevation `e`
//! (45 degrees down by default) and cyclotorsion `c` (0 by default) at a
//! distance. Its orientation is `force_reflection::alignment::camera_axes`, the
//! same `R(phi, e, c)` the teleop forward path undoes by `R^-1(phi, 0, 0)`.
//!
//! The view controller keeps two viewpoints, one current ([`ViewPair`]). While
//! the master is released from the slave it steers the current viewpoint:
//!
//! - position (fine) mapping: the target moves by `gain` times the master's
//!   displacement since the move started, and `phi` by `yaw_gain` times the
//!   master's rotation about the vertical;
//! - velocity (coarse) mapping: the same displacement, less a dead band and
//!   saturated, sets the target's velocity and `phi`'s rate, integrated at the
//!   25 Hz sample rate.
//!
//! Master displacements are taken into world axes by the proprioceptive
//! alignment of the viewpoint at the start of the move, so pushing the master
//! to the right moves the view's content the way the operator expects. The
//! axes stay fixed during one move (a change of `phi` would otherwise feed
//! back into the mapping); a re-origin (switch, mapping toggle) takes the new
//! ones.

use force_reflection::alignment::{Alignment, camera_axes};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

/// The default elevation: 45 degrees looking down.
pub const DEFAULT_ELEVATION: f64 = std::f64::consts::FRAC_PI_4;
/// The master sample rate while moving the camera (Hz).
pub const SAMPLE_RATE_HZ: f64 = 25.0;

/// A virtual camera looking at `target`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Viewpoint {
    /// The point looked at (world, m).
    pub target: Point3<f64>,
    /// Azimuth about the vertical (rad).
    pub phi: f64,
    /// Looking down by this angle (rad).
    pub elevation: f64,
    /// About the optic axis (rad).
    pub cyclotorsion: f64,
    /// From the camera centre to the target (m).
    pub distance: f64,
    /// The installation yaw of the direct view (rad), as in [`Alignment`].
    pub base_yaw: f64,
}

impl Viewpoint {
    /// A view of `target` from azimuth `phi` at `distance`, elevation 45
    /// degrees, no cyclotorsion, no installation yaw.
    pub fn new(target: Point3<f64>, phi: f64, distance: f64) -> Self {
        Viewpoint {
            target,
            phi,
            elevation: DEFAULT_ELEVATION,
            cyclotorsion: 0.0,
            distance,
            base_yaw: 0.0,
        }
    }

    /// World-from-camera orientation; columns: image right, image down, optic axis.
    pub fn rotation(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_rotation_matrix(&camera_axes(
            self.base_yaw,
            self.phi,
            self.elevation,
            self.cyclotorsion,
        ))
    }

    /// World-from-camera pose: the camera sits `distance` back along its optic
    /// axis from the target, looking at it.
    pub fn pose(&self) -> Isometry3<f64> {
        let r = self.rotation();
        let centre = self.target - self.distance * (r * Vector3::z());
        Isometry3::from_parts(Translation3::from(centre.coords), r)
    }

    /// The master-to-slave alignment for this view: `Rz(base_yaw + phi)`.
    pub fn alignment(&self) -> Alignment {
        Alignment::direct(self.base_yaw).with_camera(self.phi, self.elevation, self.cyclotorsion)
    }
}

/// Two stored viewpoints, one of them current.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewPair {
    pub views: [Viewpoint; 2],
    /// 0 or 1.
    pub current: usize,
}

impl ViewPair {
    pub fn new(first: Viewpoint, second: Viewpoint) -> Self {
        ViewPair {
            views: [first, second],
            current: 0,
        }
    }

    /// Make the stored view current and the current one stored.
    pub fn switch(&mut self) {
        self.current = 1 - self.current.min(1);
    }

    pub fn current(&self) -> &Viewpoint {
        &self.views[self.current.min(1)]
    }

    pub fn current_mut(&mut self) -> &mut Viewpoint {
        &mut self.views[self.current.min(1)]
    }

    /// The view not shown.
    pub fn stored(&self) -> &Viewpoint {
        &self.views[1 - self.current.min(1)]
    }
}

/// How master displacement steers the camera.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MappingKind {
    /// Fine: offset proportional to displacement.
    Position,
    /// Coarse: velocity proportional to displacement.
    Velocity,
}

/// The gains of both mappings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MappingConfig {
    /// Position mapping: target metres per master metre.
    pub position_gain: f64,
    /// Position mapping: `phi` radians per master radian about the vertical.
    pub position_yaw_gain: f64,
    /// Velocity mapping: target m/s per master metre beyond the dead band.
    pub velocity_gain: f64,
    /// Velocity mapping: `phi` rad/s per master radian beyond the dead band.
    pub velocity_yaw_gain: f64,
    /// Master displacement ignored by velocity mapping (m).
    pub dead_band: f64,
    /// Master rotation ignored by velocity mapping (rad).
    pub yaw_dead_band: f64,
    /// Fastest target speed (m/s).
    pub max_speed: f64,
    /// Fastest `phi` rate (rad/s).
    pub max_yaw_rate: f64,
    /// Sample period (s).
    pub period: f64,
}

impl Default for MappingConfig {
    fn default() -> Self {
        MappingConfig {
            position_gain: 2.0,
            position_yaw_gain: 1.0,
            velocity_gain: 5.0,
            velocity_yaw_gain: 1.0,
            dead_band: 0.005,
            yaw_dead_band: 0.05,
            max_speed: 0.5,
            max_yaw_rate: 1.0,
            period: 1.0 / SAMPLE_RATE_HZ,
        }
    }
}

/// `x` less a dead band `db` towards zero, then scaled by `gain` and limited
/// to `max` in magnitude (vector form: along `x`'s direction).
fn shape(x: &Vector3<f64>, db: f64, gain: f64, max: f64) -> Vector3<f64> {
    let n = x.norm();
    // Also no motion from a non-finite displacement.
    if !n.is_finite() || n <= db {
        return Vector3::zeros();
    }
    let speed = (gain * (n - db)).min(max);
    x * (speed / n)
}

fn shape_scalar(x: f64, db: f64, gain: f64, max: f64) -> f64 {
    shape(&Vector3::new(x, 0.0, 0.0), db, gain, max).x
}

/// The master's rotation about the vertical from `a` to `b` (rad).
fn yaw_between(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    let d = b * a.inverse();
    let x = d * Vector3::x();
    x.y.atan2(x.x)
}

/// One camera move: from [`CameraMove::start`] (master released, origin reset)
/// until the master returns to the slave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraMove {
    origin: Isometry3<f64>,
    start_view: Viewpoint,
    axes: Alignment,
}

impl CameraMove {
    /// Reset the master origin to `master` with `view` as the starting view.
    pub fn start(master: &Isometry3<f64>, view: &Viewpoint) -> Self {
        CameraMove {
            origin: *master,
            start_view: *view,
            axes: view.alignment(),
        }
    }

    /// The master's displacement since the origin, in world axes, and its yaw.
    fn displacement(&self, master: &Isometry3<f64>) -> (Vector3<f64>, f64) {
        let d = master.translation.vector - self.origin.translation.vector;
        (
            self.axes.to_slave(&d),
            yaw_between(&self.origin.rotation, &master.rotation),
        )
    }

    /// Position mapping: the view for master pose `master`.
    pub fn position(&self, master: &Isometry3<f64>, cfg: &MappingConfig) -> Viewpoint {
        let (d, yaw) = self.displacement(master);
        Viewpoint {
            target: self.start_view.target + cfg.position_gain * d,
            phi: self.start_view.phi + cfg.position_yaw_gain * yaw,
            ..self.start_view
        }
    }

    /// Velocity mapping: `view` advanced by one sample period.
    pub fn velocity(
        &self,
        view: &Viewpoint,
        master: &Isometry3<f64>,
        cfg: &MappingConfig,
    ) -> Viewpoint {
        let (d, yaw) = self.displacement(master);
        let v = shape(&d, cfg.dead_band, cfg.velocity_gain, cfg.max_speed);
        let w = shape_scalar(
            yaw,
            cfg.yaw_dead_band,
            cfg.velocity_yaw_gain,
            cfg.max_yaw_rate,
        );
        Viewpoint {
            target: view.target + cfg.period * v,
            phi: view.phi + cfg.period * w,
            ..*view
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::FRAC_PI_2;

    fn master_at(x: f64, y: f64, z: f64) -> Isometry3<f64> {
        Isometry3::translation(x, y, z)
    }

    #[test]
    fn camera_looks_at_target_from_45_degrees_up() {
        let v = Viewpoint::new(Point3::new(0.5, 0.2, 0.1), 0.3, 1.2);
        let pose = v.pose();
        let optic = pose.rotation * Vector3::z();
        let to_target = v.target - Point3::from(pose.translation.vector);
        assert_relative_eq!(to_target.norm(), 1.2, epsilon = 1e-12);
        assert_relative_eq!(to_target.normalize(), optic, epsilon = 1e-12);
        // Looking down by 45 degrees: the camera is above the target.
        assert_relative_eq!(optic.z, -DEFAULT_ELEVATION.sin(), epsilon = 1e-12);
        // The target maps onto the optic axis in camera coordinates.
        let in_cam = pose.inverse() * v.target;
        assert_relative_eq!(in_cam, Point3::new(0.0, 0.0, 1.2), epsilon = 1e-12);
    }

    #[test]
    fn switch_swaps_current_and_stored() {
        let a = Viewpoint::new(Point3::origin(), 0.0, 1.0);
        let b = Viewpoint::new(Point3::new(1.0, 0.0, 0.0), FRAC_PI_2, 2.0);
        let mut pair = ViewPair::new(a, b);
        assert_eq!(*pair.current(), a);
        pair.switch();
        assert_eq!(*pair.current(), b);
        assert_eq!(*pair.stored(), a);
        pair.switch();
        assert_eq!(*pair.current(), a);
    }

    #[test]
    fn position_mapping_offsets_in_aligned_axes() {
        let cfg = MappingConfig::default();
        // Viewed from phi = 90 degrees, master-right is world +y.
        let view = Viewpoint::new(Point3::new(0.1, 0.2, 0.3), FRAC_PI_2, 1.0);
        let m0 = master_at(0.3, -0.1, 0.05);
        let mv = CameraMove::start(&m0, &view);
        let moved = mv.position(&master_at(0.32, -0.1, 0.06), &cfg);
        let expect = Point3::new(0.1, 0.2 + 2.0 * 0.02, 0.3 + 2.0 * 0.01);
        assert_relative_eq!(moved.target, expect, epsilon = 1e-12);
        assert_relative_eq!(moved.phi, FRAC_PI_2, epsilon = 1e-12);
        // The camera moves rigidly with the target.
        let shift = moved.pose().translation.vector - view.pose().translation.vector;
        assert_relative_eq!(shift, expect - view.target, epsilon = 1e-12);
        // Back at the origin, back at the start.
        assert_relative_eq!(mv.position(&m0, &cfg).target, view.target, epsilon = 1e-12);
    }

    #[test]
    fn position_mapping_turns_phi_with_master_yaw() {
        let cfg = MappingConfig::default();
        let view = Viewpoint::new(Point3::origin(), 0.2, 1.0);
        let mv = CameraMove::start(&Isometry3::identity(), &view);
        let turned = Isometry3::rotation(Vector3::z() * 0.3);
        assert_relative_eq!(mv.position(&turned, &cfg).phi, 0.5, epsilon = 1e-12);
    }

    #[test]
    fn velocity_mapping_integrates_beyond_the_dead_band() {
        let cfg = MappingConfig::default();
        let view = Viewpoint::new(Point3::origin(), 0.0, 1.0);
        let mv = CameraMove::start(&Isometry3::identity(), &view);
        // Inside the dead band nothing moves.
        let still = mv.velocity(&view, &master_at(0.004, 0.0, 0.0), &cfg);
        assert_eq!(still.target, view.target);
        // 2 cm along x: speed 5 * (0.02 - 0.005) = 0.075 m/s, 25 samples = 1 s.
        let m = master_at(0.02, 0.0, 0.0);
        let mut v = view;
        for _ in 0..25 {
            v = mv.velocity(&v, &m, &cfg);
        }
        assert_relative_eq!(v.target, Point3::new(0.075, 0.0, 0.0), epsilon = 1e-12);
        // Far out, the speed saturates.
        let far = mv.velocity(&view, &master_at(0.0, 1.0, 0.0), &cfg);
        assert_relative_eq!(
            far.target,
            Point3::new(0.0, cfg.max_speed * cfg.period, 0.0),
            epsilon = 1e-12
        );
    }

    #[test]
    fn non_finite_master_input_does_not_panic() {
        let cfg = MappingConfig::default();
        let view = Viewpoint::new(Point3::origin(), 0.0, 1.0);
        let mv = CameraMove::start(&Isometry3::identity(), &view);
        let bad = master_at(f64::NAN, 0.0, 0.0);
        let v = mv.velocity(&view, &bad, &cfg);
        assert_eq!(v.target, view.target);
    }
}
