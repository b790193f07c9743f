//! Control points along model edges (thesis section 5.4.3: each control line
//! carries points at parameters `zeta` in (0, 1) along it).
//!
//! Points sit at the centres of equal sub-intervals, `zeta = (i + 1/2) / n`,
//! so none lies on a vertex where two edges meet. The spacing is given either
//! in model units ([`Spacing::Model`]) or in image pixels after projection
//! ([`Spacing::Pixels`], which keeps the density constant as the object
//! moves nearer or further).

use super::ObjectModel;
use crate::camera::Camera;
use nalgebra::{Isometry3, Point3, Vector3};

/// A point on a model edge, in the object frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlPoint {
    /// Position in the object frame.
    pub position: Point3<f64>,
    /// The edge it lies on (index into [`ObjectModel::edges`]).
    pub edge: usize,
    /// Parameter along the edge, from point `a` (0) to point `b` (1).
    pub zeta: f64,
}

/// How densely control points are placed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Spacing {
    /// Distance between points in model units (metres).
    Model(f64),
    /// Distance between points in pixels, after projecting the edge through
    /// `camera` with the object at `world_from_object`.
    Pixels {
        pixels: f64,
        camera: Camera,
        world_from_object: Isometry3<f64>,
    },
}

/// Limits shared by both spacings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// At least this many points on each edge that gets any.
    pub min_per_edge: usize,
    /// At most this many points on one edge.
    pub max_per_edge: usize,
}

impl Default for Placement {
    fn default() -> Self {
        Placement {
            min_per_edge: 1,
            max_per_edge: 64,
        }
    }
}

impl ObjectModel {
    /// The direction of an edge (from `a` to `b`), object frame, not normalised.
    pub fn edge_vector(&self, edge: usize) -> Vector3<f64> {
        let (a, b) = self.edge_points(edge);
        b - a
    }

    /// Control points on every edge at the given spacing (see the module docs).
    /// An edge behind the camera (pixel spacing) gets `min_per_edge` points.
    pub fn control_points(&self, spacing: &Spacing, placement: &Placement) -> Vec<ControlPoint> {
        let mut out = Vec::new();
        for edge in 0..self.edges.len() {
            let (a, b) = self.edge_points(edge);
            let length = match spacing {
                Spacing::Model(step) => (b - a).norm() / step.max(f64::MIN_POSITIVE),
                Spacing::Pixels {
                    pixels,
                    camera,
                    world_from_object,
                } => match (
                    camera.project(&(world_from_object * a)),
                    camera.project(&(world_from_object * b)),
                ) {
                    (Some(pa), Some(pb)) => (pb - pa).norm() / pixels.max(f64::MIN_POSITIVE),
                    _ => 0.0,
                },
            };
            let n = if length.is_finite() {
                (length.floor() as usize).clamp(
                    placement.min_per_edge,
                    placement.max_per_edge.max(placement.min_per_edge),
                )
            } else {
                placement.min_per_edge
            };
            for i in 0..n {
                let zeta = (i as f64 + 0.5) / n as f64;
                out.push(ControlPoint {
                    position: a + (b - a) * zeta,
                    edge,
                    zeta,
                });
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn model_spacing_places_points_at_interval_centres() {
        let m = ObjectModel::cuboid(Vector3::new(0.05, 0.05, 0.05));
        let cps = m.control_points(&Spacing::Model(0.02), &Placement::default());
        // 0.1 m edges at 2 cm: 5 points each on 12 edges.
        assert_eq!(cps.len(), 60);
        let first: Vec<_> = cps.iter().filter(|c| c.edge == 0).collect();
        assert_relative_eq!(first[0].zeta, 0.1);
        assert_relative_eq!(first[4].zeta, 0.9);
        let (a, b) = m.edge_points(0);
        assert_relative_eq!(first[2].position, a + (b - a) * 0.5);
    }

    #[test]
    fn pixel_spacing_follows_projected_length() {
        let m = ObjectModel::cuboid(Vector3::new(0.05, 0.05, 0.05));
        let camera = Camera::look_at(
            &Point3::new(0.0, -1.0, 0.3),
            &Point3::origin(),
            &Vector3::z(),
            800.0,
            800.0,
            320.0,
            240.0,
        )
        .unwrap();
        let near = Spacing::Pixels {
            pixels: 10.0,
            camera,
            world_from_object: Isometry3::identity(),
        };
        let far = Spacing::Pixels {
            pixels: 10.0,
            camera,
            world_from_object: Isometry3::translation(0.0, 1.0, 0.0),
        };
        let n_near = m.control_points(&near, &Placement::default()).len();
        let n_far = m.control_points(&far, &Placement::default()).len();
        assert!(n_near > 60 && n_far < n_near, "{n_near} {n_far}");
        assert!(n_far >= 12, "at least one point per edge");
    }

    #[test]
    fn limits_are_respected() {
        let m = ObjectModel::cuboid(Vector3::new(1.0, 1.0, 1.0));
        let p = Placement {
            min_per_edge: 2,
            max_per_edge: 3,
        };
        assert_eq!(m.control_points(&Spacing::Model(10.0), &p).len(), 24);
        assert_eq!(m.control_points(&Spacing::Model(1e-6), &p).len(), 36);
        assert_eq!(m.control_points(&Spacing::Model(0.0), &p).len(), 36);
    }
}
