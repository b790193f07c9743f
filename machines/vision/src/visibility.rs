//! Which faces, edges and control points a camera sees (thesis section 5.4.3).
//!
//! 1. **Facing faces.** A face is front-facing when the angle between its
//!    outward normal and the direction from its centre to the camera is below
//!    [`VisibilityConfig::max_face_angle`]; faces that point forward only just
//!    are deemed not visible.
//! 2. **Edges.** An edge is usable when at least one of its faces is
//!    front-facing (or it has none: a free line). An edge between a front and
//!    a back face is a silhouette ([`EdgeClass::Silhouette`]).
//! 3. **Occlusion.** A control point is kept only if the segment from the
//!    optic centre to it crosses no face other than the faces of its own edge,
//!    of any object in the scene, and the same holds a margin either side of
//!    it along the edge ("well within a visible range").
//! 4. Optionally, the point must project inside the image, away from the
//!    border.

use crate::camera::Camera;
use crate::model::ObjectModel;
use crate::model::control::ControlPoint;
use crate::model::triangulate::planar_coordinates;
use nalgebra::{Isometry3, Point2, Point3, Unit, Vector3};

/// Visibility thresholds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VisibilityConfig {
    /// Largest angle (radians) between a face normal and the direction to the
    /// camera for the face to count as facing it. Default 85 degrees (ViSP's
    /// `angle_appear` in the castle configuration).
    pub max_face_angle: f64,
    /// A point is kept only if the edge is unoccluded this far (model units)
    /// either side of it.
    pub margin: f64,
    /// Image size `(width, height)` in pixels; points must project inside.
    pub image_size: Option<(u32, u32)>,
    /// Distance in pixels a point must keep from the image border.
    pub border: f64,
}

impl Default for VisibilityConfig {
    fn default() -> Self {
        VisibilityConfig {
            max_face_angle: 85f64.to_radians(),
            margin: 0.002,
            image_size: None,
            border: 5.0,
        }
    }
}

/// The role an edge plays in one view.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EdgeClass {
    /// All its faces face the camera.
    Front,
    /// One face faces the camera, another faces away: an outline edge.
    Silhouette,
    /// No face faces the camera.
    Back,
    /// A free line with no face (always a candidate).
    Free,
}

impl EdgeClass {
    /// Whether points on the edge can be seen (before occlusion).
    pub fn is_visible(self) -> bool {
        !matches!(self, EdgeClass::Back)
    }
}

/// Whether each face of `model` at `world_from_object` faces the camera.
pub fn facing_faces(
    model: &ObjectModel,
    world_from_object: &Isometry3<f64>,
    camera: &Camera,
    config: &VisibilityConfig,
) -> Vec<bool> {
    let c = world_from_object.inverse() * camera.center();
    let cos_max = config.max_face_angle.cos();
    (0..model.faces.len())
        .map(|f| {
            let to_camera = c - model.face_center(f);
            let d = to_camera.norm();
            d > 0.0 && model.faces[f].normal.dot(&to_camera) > cos_max * d
        })
        .collect()
}

/// The class of every edge given which faces face the camera.
pub fn classify_edges(model: &ObjectModel, facing: &[bool]) -> Vec<EdgeClass> {
    model
        .edges
        .iter()
        .map(|e| {
            let front = e.faces.iter().filter(|&&f| facing[f]).count();
            match (e.faces.len(), front) {
                (0, _) => EdgeClass::Free,
                (_, 0) => EdgeClass::Back,
                (n, k) if k == n => EdgeClass::Front,
                _ => EdgeClass::Silhouette,
            }
        })
        .collect()
}

/// A face placed in the world, ready for segment intersection tests.
#[derive(Clone, Debug)]
struct WorldFace {
    object: usize,
    face: usize,
    normal: Unit<Vector3<f64>>,
    offset: f64,
    /// The polygon in its plane's 2D coordinates.
    outline: Vec<Point2<f64>>,
    axes: (Vector3<f64>, Vector3<f64>),
}

/// All faces of all objects of a scene in world coordinates: the occluders.
#[derive(Clone, Debug, Default)]
pub struct Occluders {
    faces: Vec<WorldFace>,
}

impl Occluders {
    /// The faces of each `(model, world_from_object)`; object `i` of the slice
    /// is object `i` in [`Occluders::segment_blocked`].
    pub fn new(objects: &[(&ObjectModel, Isometry3<f64>)]) -> Occluders {
        let mut faces = Vec::new();
        for (object, (model, pose)) in objects.iter().enumerate() {
            for (face, f) in model.faces.iter().enumerate() {
                let pts: Vec<Point3<f64>> =
                    model.face_points(face).iter().map(|p| pose * p).collect();
                let normal = Unit::new_unchecked(pose.rotation * f.normal.into_inner());
                let outline = planar_coordinates(&pts, &normal);
                let n = normal.into_inner();
                let helper = if n.x.abs() < 0.9 {
                    Vector3::x()
                } else {
                    Vector3::y()
                };
                let e1 = n.cross(&helper).normalize();
                let e2 = n.cross(&e1);
                faces.push(WorldFace {
                    object,
                    face,
                    offset: n.dot(&pts[0].coords),
                    normal,
                    outline,
                    axes: (e1, e2),
                });
            }
        }
        Occluders { faces }
    }

    /// Whether the open segment `from -> to` passes through a face, other
    /// than the faces `skip` of object `object`. Crossings within `tolerance`
    /// (world units) of `to` do not count.
    pub fn segment_blocked(
        &self,
        from: &Point3<f64>,
        to: &Point3<f64>,
        object: usize,
        skip: &[usize],
        tolerance: f64,
    ) -> bool {
        let d = to - from;
        let length = d.norm();
        if length == 0.0 {
            return false;
        }
        let s_max = 1.0 - tolerance / length;
        self.faces.iter().any(|f| {
            if f.object == object && skip.contains(&f.face) {
                return false;
            }
            let n = f.normal.into_inner();
            let denom = n.dot(&d);
            if denom.abs() < 1e-15 {
                return false;
            }
            let s = (f.offset - n.dot(&from.coords)) / denom;
            if s <= 1e-9 || s >= s_max {
                return false;
            }
            let x = from + d * s;
            let q = Point2::new(x.coords.dot(&f.axes.0), x.coords.dot(&f.axes.1));
            point_in_polygon(&q, &f.outline)
        })
    }
}

/// Crossing-number test (boundary points may go either way).
fn point_in_polygon(p: &Point2<f64>, poly: &[Point2<f64>]) -> bool {
    if poly.len() < 3 {
        return false;
    }
    let mut inside = false;
    let mut j = poly.len() - 1;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[j]);
        if (a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x {
            inside = !inside;
        }
        j = i;
    }
    inside
}

/// One object's visibility in one camera.
#[derive(Clone, Debug, PartialEq)]
pub struct View {
    /// Per face: faces the camera.
    pub facing: Vec<bool>,
    /// Per edge: its class.
    pub edges: Vec<EdgeClass>,
    /// Per control point given: visible.
    pub visible: Vec<bool>,
}

impl View {
    /// Indices of the visible control points.
    pub fn visible_indices(&self) -> Vec<usize> {
        (0..self.visible.len())
            .filter(|&i| self.visible[i])
            .collect()
    }
}

/// The visibility of object `object` of `occluders` (its model and pose given
/// again here) in `camera`, for its control points.
pub fn view(
    camera: &Camera,
    model: &ObjectModel,
    world_from_object: &Isometry3<f64>,
    object: usize,
    occluders: &Occluders,
    points: &[ControlPoint],
    config: &VisibilityConfig,
) -> View {
    let facing = facing_faces(model, world_from_object, camera, config);
    let edges = classify_edges(model, &facing);
    let centre = camera.center();
    let visible = points
        .iter()
        .map(|cp| {
            if !edges[cp.edge].is_visible() {
                return false;
            }
            let p = world_from_object * cp.position;
            if let Some((w, h)) = config.image_size {
                match camera.project(&p) {
                    Some(px)
                        if px.x >= config.border - 0.5
                            && px.y >= config.border - 0.5
                            && px.x <= w as f64 - 0.5 - config.border
                            && px.y <= h as f64 - 0.5 - config.border => {}
                    _ => return false,
                }
            } else if camera.project(&p).is_none() {
                return false;
            }
            let skip = &model.edges[cp.edge].faces;
            let dir = model.edge_vector(cp.edge);
            let len = dir.norm();
            let step = if len > 0.0 {
                (config.margin / len).min(cp.zeta).min(1.0 - cp.zeta)
            } else {
                0.0
            };
            // Crossings this close to the point itself are its own surface.
            let tol = 1e-6 + 1e-9 * (p - centre).norm();
            [0.0, -step, step].iter().all(|&dz| {
                let q = world_from_object * (cp.position + dir * dz);
                !occluders.segment_blocked(&centre, &q, object, skip, tol)
            })
        })
        .collect();
    View {
        facing,
        edges,
        visible,
    }
}

/// Visibility of a single object with nothing else in the scene.
pub fn view_alone(
    camera: &Camera,
    model: &ObjectModel,
    world_from_object: &Isometry3<f64>,
    points: &[ControlPoint],
    config: &VisibilityConfig,
) -> View {
    let occluders = Occluders::new(&[(model, *world_from_object)]);
    view(
        camera,
        model,
        world_from_object,
        0,
        &occluders,
        points,
        config,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::control::{Placement, Spacing};

    fn cube() -> ObjectModel {
        ObjectModel::cuboid(Vector3::new(0.05, 0.05, 0.05))
    }

    fn camera_at(eye: Point3<f64>) -> Camera {
        Camera::look_at(
            &eye,
            &Point3::origin(),
            &Vector3::z(),
            800.0,
            800.0,
            320.0,
            240.0,
        )
        .unwrap()
    }

    #[test]
    fn camera_on_an_axis_sees_one_face_and_its_outline() {
        let m = cube();
        let cam = camera_at(Point3::new(1.0, 0.0, 0.0));
        let facing = facing_faces(
            &m,
            &Isometry3::identity(),
            &cam,
            &VisibilityConfig::default(),
        );
        // faces: -z, +z, -y, +y, +x, -x
        assert_eq!(facing, vec![false, false, false, false, true, false]);
        let classes = classify_edges(&m, &facing);
        assert_eq!(
            classes
                .iter()
                .filter(|c| **c == EdgeClass::Silhouette)
                .count(),
            4
        );
        assert_eq!(classes.iter().filter(|c| **c == EdgeClass::Back).count(), 8);
    }

    #[test]
    fn grazing_faces_are_not_visible() {
        let m = cube();
        // Far away, 3 degrees above the +x face's plane: the +z face is at 87
        // degrees, beyond the default 85.
        let a = 3f64.to_radians();
        let cam = camera_at(Point3::new(100.0 * a.cos(), 0.0, 100.0 * a.sin()));
        let facing = facing_faces(
            &m,
            &Isometry3::identity(),
            &cam,
            &VisibilityConfig::default(),
        );
        assert!(facing[4] && !facing[1]);
        let wide = VisibilityConfig {
            max_face_angle: 89.5f64.to_radians(),
            ..Default::default()
        };
        assert!(facing_faces(&m, &Isometry3::identity(), &cam, &wide)[1]);
    }

    #[test]
    fn corner_view_sees_three_faces_and_nine_edges() {
        let m = cube();
        let cam = camera_at(Point3::new(1.0, 0.8, 0.6));
        let cps = m.control_points(&Spacing::Model(0.01), &Placement::default());
        let v = view_alone(
            &cam,
            &m,
            &Isometry3::identity(),
            &cps,
            &VisibilityConfig::default(),
        );
        assert_eq!(v.facing.iter().filter(|f| **f).count(), 3);
        let visible_edges: std::collections::BTreeSet<_> =
            v.visible_indices().iter().map(|&i| cps[i].edge).collect();
        assert_eq!(visible_edges.len(), 9);
        assert_eq!(
            v.edges
                .iter()
                .filter(|c| **c == EdgeClass::Silhouette)
                .count(),
            6
        );
        // Every point on the 9 edges is seen (nothing occludes a convex body
        // from outside), none on the 3 hidden ones.
        for (i, cp) in cps.iter().enumerate() {
            assert_eq!(v.visible[i], v.edges[cp.edge].is_visible(), "point {i}");
        }
    }

    #[test]
    fn a_second_object_hides_points_behind_it() {
        let m = cube();
        let cam = camera_at(Point3::new(1.0, 0.0, 0.0));
        let cps = m.control_points(&Spacing::Model(0.005), &Placement::default());
        let occluder = ObjectModel::cuboid(Vector3::new(0.01, 0.2, 0.2));
        // A wall between the camera and the lower half of the cube.
        let wall = Isometry3::translation(0.5, 0.0, -0.2);
        let objects = [(&m, Isometry3::identity()), (&occluder, wall)];
        let occ = Occluders::new(&objects);
        let cfg = VisibilityConfig::default();
        let v = view(&cam, &m, &Isometry3::identity(), 0, &occ, &cps, &cfg);
        let alone = view_alone(&cam, &m, &Isometry3::identity(), &cps, &cfg);
        let n = v.visible.iter().filter(|x| **x).count();
        let n_alone = alone.visible.iter().filter(|x| **x).count();
        assert!(n > 0 && n < n_alone, "{n} of {n_alone}");
        for (i, cp) in cps.iter().enumerate() {
            let p = cp.position;
            // The wall covers z < 0 as seen from the camera (within the margin).
            if v.visible[i] {
                assert!(p.z > -0.001, "point {i} at {p} should be hidden");
            }
            if alone.visible[i] && p.z > 0.003 {
                assert!(v.visible[i], "point {i} at {p} should be seen");
            }
        }
    }

    #[test]
    fn points_outside_the_image_are_dropped() {
        let m = cube();
        let cam = Camera::look_at(
            &Point3::new(1.0, 0.0, 0.0),
            &Point3::new(0.0, 0.45, 0.0),
            &Vector3::z(),
            800.0,
            800.0,
            320.0,
            240.0,
        )
        .unwrap();
        let cps = m.control_points(&Spacing::Model(0.01), &Placement::default());
        let cfg = VisibilityConfig {
            image_size: Some((640, 480)),
            ..Default::default()
        };
        let v = view_alone(&cam, &m, &Isometry3::identity(), &cps, &cfg);
        for (i, cp) in cps.iter().enumerate() {
            if v.visible[i] {
                let px = cam.project(&cp.position).unwrap();
                assert!(px.x >= 4.5 && px.x <= 634.5 && px.y >= 4.5 && px.y <= 474.5);
            }
        }
        let unbounded = view_alone(
            &cam,
            &m,
            &Isometry3::identity(),
            &cps,
            &VisibilityConfig::default(),
        );
        assert!(v.visible_indices().len() < unbounded.visible_indices().len());
    }

    #[test]
    fn inside_a_concave_shape_faces_hide_each_other() {
        // Two walls of an open box seen from outside: the far wall's inner
        // points are hidden by the near wall.
        let pts = vec![
            Point3::new(0.0, -0.1, -0.1),
            Point3::new(0.0, 0.1, -0.1),
            Point3::new(0.0, 0.1, 0.1),
            Point3::new(0.0, -0.1, 0.1),
            Point3::new(-0.2, -0.05, -0.05),
            Point3::new(-0.2, 0.05, -0.05),
            Point3::new(-0.2, 0.05, 0.05),
            Point3::new(-0.2, -0.05, 0.05),
        ];
        let m = ObjectModel::new(
            pts,
            vec![(vec![0, 1, 2, 3], None), (vec![4, 5, 6, 7], None)],
            &[],
        )
        .unwrap();
        let cam = camera_at(Point3::new(1.0, 0.0, 0.0));
        let cps = m.control_points(&Spacing::Model(0.01), &Placement::default());
        let v = view_alone(
            &cam,
            &m,
            &Isometry3::identity(),
            &cps,
            &VisibilityConfig::default(),
        );
        for (i, cp) in cps.iter().enumerate() {
            let on_far_face = cp.position.x < -0.1;
            assert_eq!(v.visible[i], !on_far_face, "point {i}");
        }
    }
}
