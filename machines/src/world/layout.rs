//! The workcell's geometry: where the hole block stands, the peg on the
//! slave's tool, the three cameras that watch them, and the contact
//! environment the simulated slave meets. Pure data and geometry.
//!
//! Frames (all in the slave's base frame, "world", metres):
//!
//! - the hole's frame has its origin at the centre of the hole's mouth on
//!   the block's top face, z up (the hole's axis, out of it), turned about
//!   the vertical by the block's yaw; the block lies below it;
//! - the peg's frame is fixed to the slave's tool: origin at the tool point
//!   (the centre of the contact sphere of [`drivers::sim::Environment`]),
//!   oriented so that at the start it is parallel to the hole's frame. A peg
//!   lined up with the hole therefore has the hole's orientation, and its
//!   depth is minus its z in the hole's frame. The peg's box reaches from
//!   the sphere's lowest point back up along the tool's axis.

use drivers::sim::{Contact, Environment, Obstacle, RigConfig};
use kinematics::Joints;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use vision::ObjectModel;
use vision::render::{CameraView, Mesh};

/// The sizes of the peg, the block and its hole, and of the cameras' images.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkcellSpec {
    /// Half the peg's square cross-section (m).
    pub peg_half_width: f64,
    /// Length of the peg (m).
    pub peg_length: f64,
    /// Half the block's square top (m).
    pub block_half_size: f64,
    /// Height of the block (m).
    pub block_height: f64,
    /// Radius and depth of the round hole (m).
    pub hole_radius: f64,
    pub hole_depth: f64,
    /// Where the hole's mouth is relative to the tool point at the start,
    /// world axes (m): the task's offset.
    pub hole_from_start: Vector3<f64>,
    /// Yaw of the block about the vertical (rad).
    pub block_yaw: f64,
    /// Stiffness (N/m) and damping (N s/m) of the block and table surfaces.
    pub contact: Contact,
    /// Image size of the three cameras (pixels) and their focal length (pixels).
    pub image_width: u32,
    pub image_height: u32,
    pub focal_px: f64,
    /// Distance of each camera from the point it looks at (m).
    pub camera_distance: f64,
}

impl Default for WorkcellSpec {
    /// A 20 mm square peg 100 mm long over a 100 mm block with a 30 mm
    /// hole 40 mm deep, 60 mm across and 100 mm below the tool's start;
    /// 320 x 240 cameras 0.7 m away.
    fn default() -> Self {
        WorkcellSpec {
            peg_half_width: 0.01,
            peg_length: 0.1,
            block_half_size: 0.05,
            block_height: 0.06,
            hole_radius: 0.015,
            hole_depth: 0.04,
            hole_from_start: Vector3::new(0.05, -0.035, -0.1),
            block_yaw: 0.3,
            contact: Contact {
                stiffness: 2e4,
                damping: 20.0,
            },
            image_width: 320,
            image_height: 240,
            focal_px: 520.0,
            camera_distance: 0.7,
        }
    }
}

/// The workcell laid out around the slave's starting pose.
#[derive(Debug, Clone, PartialEq)]
pub struct Workcell {
    pub spec: WorkcellSpec,
    /// The peg's frame at the start.
    pub peg_start: Isometry3<f64>,
    /// The tool frame at the start, pointing straight down.
    pub tool_start: Isometry3<f64>,
    /// The slave's joints at the start (the rig's starting joints, with
    /// the wrist turned so that the tool points straight down).
    pub slave_start: Joints,
    /// World from the hole's frame.
    pub hole: Isometry3<f64>,
    /// The three cameras.
    pub cameras: Vec<CameraView>,
    /// Radius of the peg's contact sphere (m), from the environment.
    pub tip_radius: f64,
}

impl Workcell {
    /// Lay `spec` out for the slave of `rig` near its starting joints.
    pub fn new(spec: WorkcellSpec, rig: &RigConfig) -> Workcell {
        let slave_start = upright(rig);
        let tool_start = rig.puma.forward(&slave_start);
        let tip_radius = Environment::free().tip_radius;
        // The mouth is measured from the sphere's lowest point at the start.
        let mouth = tool_start.translation.vector - Vector3::new(0.0, 0.0, tip_radius)
            + spec.hole_from_start;
        let upright = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), spec.block_yaw);
        let hole = Isometry3::from_parts(Translation3::from(mouth), upright);
        let peg_start = Isometry3::from_parts(tool_start.translation, upright);
        // Look at the middle of the task: between the mouth and the start.
        let target = Point3::from((mouth + peg_start.translation.vector) * 0.5);
        let cameras = camera_ring(&spec, &target);
        Workcell {
            spec,
            peg_start,
            tool_start,
            slave_start,
            hole,
            cameras,
            tip_radius,
        }
    }

    /// The contact environment: the block with its hole, standing on a table.
    ///
    /// The simulated contact is round (a sphere tip in a round bore) and
    /// axis-aligned, so the block's yaw only turns what the cameras see.
    pub fn environment(&self) -> Environment {
        let s = &self.spec;
        let mouth = self.hole.translation.vector;
        Environment {
            obstacles: vec![
                Obstacle::HoleBlock {
                    centre: Point3::new(mouth.x, mouth.y, mouth.z - s.block_height),
                    top: mouth.z,
                    half_size: s.block_half_size,
                    radius: s.hole_radius,
                    depth: s.hole_depth,
                    contact: s.contact,
                },
                Obstacle::Plane {
                    point: Point3::new(0.0, 0.0, mouth.z - s.block_height),
                    normal: Vector3::z(),
                    contact: s.contact,
                },
            ],
            tip_radius: self.tip_radius,
        }
    }

    /// Tool frame to peg frame: `peg = tool * tool_to_peg()`.
    pub fn tool_to_peg(&self) -> Isometry3<f64> {
        self.tool_start.inverse() * self.peg_start
    }

    /// The peg's model in its own frame.
    pub fn peg_model(&self) -> ObjectModel {
        let s = &self.spec;
        let half = Vector3::new(s.peg_half_width, s.peg_half_width, 0.5 * s.peg_length);
        // Tool z points out of the peg: in tool axes the box ends at the
        // sphere's far side and runs back up the arm.
        let in_tool = Isometry3::translation(0.0, 0.0, self.tip_radius - 0.5 * s.peg_length);
        ObjectModel::cuboid(half).transformed(&(self.tool_to_peg().inverse() * in_tool))
    }

    /// The block's model in the hole's frame.
    pub fn block_model(&self) -> ObjectModel {
        let s = &self.spec;
        let half = Vector3::new(s.block_half_size, s.block_half_size, 0.5 * s.block_height);
        ObjectModel::cuboid(half).transformed(&Isometry3::translation(
            0.0,
            0.0,
            -0.5 * s.block_height,
        ))
    }

    /// The peg's rendered mesh: each face its own shade so every crease shows.
    pub fn peg_mesh(&self) -> Mesh {
        Mesh::from_model_with_face_albedo(&self.peg_model(), &[0.95, 0.35, 0.45, 0.3, 0.4, 0.5])
    }

    /// The block's rendered mesh.
    pub fn block_mesh(&self) -> Mesh {
        Mesh::from_model_with_face_albedo(&self.block_model(), &[0.5, 0.7, 0.6, 0.8, 0.9, 0.55])
    }

    /// How far the peg's lowest point is below the hole's mouth (m, positive
    /// inside) and its distance from the hole's axis (m), for a peg pose.
    pub fn insertion(&self, peg: &Isometry3<f64>) -> (f64, f64) {
        let tip = peg.translation.vector;
        let mouth = self.hole.translation.vector;
        let depth = mouth.z - (tip.z - self.tip_radius);
        let off_axis = (tip.xy() - mouth.xy()).norm();
        (depth, off_axis)
    }

    /// Whether the peg is in the hole at least `depth` deep (and inside its bore).
    pub fn inserted(&self, peg: &Isometry3<f64>, depth: f64) -> bool {
        let (d, off) = self.insertion(peg);
        d >= depth && off + self.tip_radius <= self.spec.hole_radius
    }
}

/// The rig's starting joints with the tool turned to point straight down
/// (the bore is vertical), keeping its position; the rig's own joints when
/// no inverse kinematics solution exists.
fn upright(rig: &RigConfig) -> Joints {
    let start = rig.puma.forward(&rig.slave_start);
    let axis = start.rotation * Vector3::z();
    let turn = UnitQuaternion::rotation_between(&axis, &-Vector3::z())
        .unwrap_or_else(UnitQuaternion::identity);
    let target = Isometry3::from_parts(start.translation, turn * start.rotation);
    rig.puma
        .inverse_nearest(&target, &rig.slave_start)
        .unwrap_or(rig.slave_start)
}

/// Three cameras with near-orthogonal views of `target` (as in the thesis's
/// section 5.3.1 rig): one from the side, one from the front, one from
/// nearly above.
fn camera_ring(spec: &WorkcellSpec, target: &Point3<f64>) -> Vec<CameraView> {
    let (w, h) = (spec.image_width, spec.image_height);
    let (u0, v0) = ((f64::from(w) - 1.0) * 0.5, (f64::from(h) - 1.0) * 0.5);
    let placements = [
        (Vector3::new(1.0, 0.15, 0.55), Vector3::z()),
        (Vector3::new(-0.2, 1.0, 0.6), Vector3::z()),
        (Vector3::new(0.25, -0.2, 1.0), Vector3::x()),
    ];
    placements
        .iter()
        .filter_map(|(dir, up)| {
            let eye = target + dir.normalize() * spec.camera_distance;
            vision::Camera::look_at(&eye, target, up, spec.focal_px, spec.focal_px, u0, v0).ok()
        })
        .map(|camera| CameraView {
            camera,
            width: w,
            height: h,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell() -> Workcell {
        Workcell::new(WorkcellSpec::default(), &RigConfig::default())
    }

    #[test]
    fn the_hole_is_where_the_spec_puts_it_and_the_peg_starts_above_it() {
        let c = cell();
        assert_eq!(c.cameras.len(), 3);
        let (depth, off) = c.insertion(&c.peg_start);
        assert!((depth + 0.1).abs() < 1e-12, "{depth}");
        assert!((off - 0.05f64.hypot(0.035)).abs() < 1e-12, "{off}");
        assert!(!c.inserted(&c.peg_start, 0.0));
        let mut inside = c.hole;
        inside.translation.z -= 0.02;
        assert!(c.inserted(&inside, 0.01));
        // The peg's frame starts parallel to the hole's, on the tool point.
        assert!(c.peg_start.rotation.angle_to(&c.hole.rotation) < 1e-12);
        let tool = c.tool_start * c.tool_to_peg();
        assert!((tool.translation.vector - c.peg_start.translation.vector).norm() < 1e-12);
        // The peg's box ends about at the sphere's lowest point.
        let lowest = c
            .peg_model()
            .points
            .iter()
            .map(|p| (c.peg_start * p).z)
            .fold(f64::INFINITY, f64::min);
        let bottom = c.tool_start.translation.z - c.tip_radius;
        assert!((lowest - bottom).abs() < 1e-9, "{lowest} vs {bottom}");
        let axis = c.tool_start.rotation * Vector3::z();
        assert!((axis + Vector3::z()).norm() < 1e-9, "{axis:?}");
        assert!(
            RigConfig::default()
                .puma
                .limits
                .check(&c.slave_start)
                .is_ok()
        );
    }

    #[test]
    fn every_camera_sees_the_peg_and_the_hole() {
        let c = cell();
        for view in &c.cameras {
            for p in [c.peg_start.translation.vector, c.hole.translation.vector] {
                let uv = view.camera.project(&Point3::from(p)).expect("in front");
                assert!(
                    uv.x > 20.0
                        && uv.x < f64::from(view.width) - 20.0
                        && uv.y > 20.0
                        && uv.y < f64::from(view.height) - 20.0,
                    "{uv:?}"
                );
            }
        }
    }

    #[test]
    fn the_block_pushes_the_peg_off_its_top_but_not_inside_the_bore() {
        let c = cell();
        let env = c.environment();
        let mouth = c.hole.translation.vector;
        let on_top = Point3::new(mouth.x + 0.03, mouth.y, mouth.z + c.tip_radius - 0.002);
        assert!(env.force(&on_top, &Vector3::zeros()).z > 0.0);
        let inside = Point3::new(mouth.x, mouth.y, mouth.z - 0.02);
        assert_eq!(env.force(&inside, &Vector3::zeros()), Vector3::zeros());
    }
}
