//! The contact environment: stiff surfaces, a block with a hole (for the peg),
//! all as spring-damper contacts on a spherical tool tip.
//!
//! A contact pushes along its surface normal with `k * depth + c * depth_rate`,
//! never pulling (the sum is clipped at zero), so the tip can bounce off.

use nalgebra::{Point3, Vector3};

/// Spring-damper properties of a surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// N/m.
    pub stiffness: f64,
    /// N s/m.
    pub damping: f64,
}

impl Contact {
    /// Force magnitude for penetration `depth` (>0 inside) growing at `rate`.
    pub fn push(&self, depth: f64, rate: f64) -> f64 {
        if depth <= 0.0 {
            0.0
        } else {
            (self.stiffness * depth + self.damping * rate).max(0.0)
        }
    }
}

/// One obstacle.
#[derive(Debug, Clone, PartialEq)]
pub enum Obstacle {
    /// The half-space behind a plane through `point` with outward `normal`.
    Plane {
        point: Point3<f64>,
        normal: Vector3<f64>,
        contact: Contact,
    },
    /// A block whose top face is at height `top`, spanning `half_size` about
    /// `centre` in x and y, with a vertical round hole of `radius` and `depth`
    /// at `centre`.
    HoleBlock {
        centre: Point3<f64>,
        top: f64,
        half_size: f64,
        radius: f64,
        depth: f64,
        contact: Contact,
    },
}

/// The tool tip: a sphere (the peg's end).
#[derive(Debug, Clone, PartialEq)]
pub struct Environment {
    pub obstacles: Vec<Obstacle>,
    /// Radius of the tip sphere (m).
    pub tip_radius: f64,
}

impl Environment {
    /// A horizontal table top at height `z` (stiffness in N/m).
    pub fn table(z: f64, stiffness: f64, damping: f64) -> Self {
        Self {
            obstacles: vec![Obstacle::Plane {
                point: Point3::new(0.0, 0.0, z),
                normal: Vector3::z(),
                contact: Contact { stiffness, damping },
            }],
            tip_radius: 0.005,
        }
    }

    /// Nothing to touch.
    pub fn free() -> Self {
        Self {
            obstacles: vec![],
            tip_radius: 0.005,
        }
    }

    /// Force on the tip at `p` moving at `v` (world axes).
    pub fn force(&self, p: &Point3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
        let r = self.tip_radius;
        let mut f = Vector3::zeros();
        for o in &self.obstacles {
            match o {
                Obstacle::Plane {
                    point,
                    normal,
                    contact,
                } => {
                    let n = normal.normalize();
                    let depth = r - (p - point).dot(&n);
                    f += n * contact.push(depth, -v.dot(&n));
                }
                Obstacle::HoleBlock {
                    centre,
                    top,
                    half_size,
                    radius,
                    depth,
                    contact,
                } => {
                    let dx = p.x - centre.x;
                    let dy = p.y - centre.y;
                    if dx.abs() > half_size + r || dy.abs() > half_size + r {
                        continue;
                    }
                    let rho = dx.hypot(dy);
                    let below_top = top - (p.z - r);
                    if rho + r <= *radius {
                        // Inside the hole's bore: only its floor can be touched.
                        let pen = (top - depth) - (p.z - r);
                        f += Vector3::z() * contact.push(pen, -v.z);
                    } else if rho < *radius && p.z < *top {
                        // Against the bore's wall.
                        let n = -Vector3::new(dx, dy, 0.0) / rho.max(1e-9);
                        let pen = rho + r - radius;
                        f += n * contact.push(pen, -v.dot(&n));
                    } else {
                        // On the top face.
                        f += Vector3::z() * contact.push(below_top, -v.z);
                    }
                }
            }
        }
        f
    }

    /// Height of the nearest surface below `p` straight down (for the tracker's
    /// distance-to-contact in simulation): the gap from the tip's lowest point.
    pub fn gap_below(&self, p: &Point3<f64>) -> Option<f64> {
        let mut best: Option<f64> = None;
        for o in &self.obstacles {
            let surface = match o {
                Obstacle::Plane { point, normal, .. } if normal.z > 0.99 => Some(point.z),
                Obstacle::HoleBlock {
                    centre,
                    top,
                    half_size,
                    radius,
                    depth,
                    ..
                } => {
                    let (dx, dy) = (p.x - centre.x, p.y - centre.y);
                    if dx.abs() > *half_size || dy.abs() > *half_size {
                        None
                    } else if dx.hypot(dy) + self.tip_radius <= *radius {
                        Some(top - depth)
                    } else {
                        Some(*top)
                    }
                }
                _ => None,
            };
            if let Some(z) = surface {
                let gap = p.z - self.tip_radius - z;
                if gap > -0.05 && best.is_none_or(|b| gap < b) {
                    best = Some(gap);
                }
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_pushes_out_never_pulls() {
        let env = Environment::table(0.0, 1e4, 10.0);
        assert_eq!(
            env.force(&Point3::new(0.0, 0.0, 0.01), &Vector3::zeros()),
            Vector3::zeros()
        );
        let f = env.force(&Point3::new(0.0, 0.0, 0.004), &Vector3::zeros());
        assert!((f.z - 10.0).abs() < 1e-9);
        // Leaving fast: damping would pull, clipped to zero.
        let f = env.force(&Point3::new(0.0, 0.0, 0.0049), &Vector3::new(0.0, 0.0, 1.0));
        assert_eq!(f.z, 0.0);
    }

    #[test]
    fn peg_enters_the_hole_and_meets_its_wall_and_floor() {
        let c = Contact {
            stiffness: 1e4,
            damping: 0.0,
        };
        let env = Environment {
            obstacles: vec![Obstacle::HoleBlock {
                centre: Point3::origin(),
                top: 0.0,
                half_size: 0.1,
                radius: 0.008,
                depth: 0.03,
                contact: c,
            }],
            tip_radius: 0.005,
        };
        // Centred and below the top face: free.
        assert_eq!(
            env.force(&Point3::new(0.0, 0.0, -0.01), &Vector3::zeros()),
            Vector3::zeros()
        );
        // On the face away from the hole: pushed up.
        assert!(
            env.force(&Point3::new(0.05, 0.0, 0.004), &Vector3::zeros())
                .z
                > 0.0
        );
        // Off-centre in the bore: pushed towards the axis.
        let f = env.force(&Point3::new(0.0045, 0.0, -0.01), &Vector3::zeros());
        assert!(f.x < 0.0 && f.z == 0.0);
        // At the floor: pushed up.
        assert!(
            env.force(&Point3::new(0.0, 0.0, -0.026), &Vector3::zeros())
                .z
                > 0.0
        );
        assert!((env.gap_below(&Point3::new(0.0, 0.0, 0.0)).unwrap() - 0.025).abs() < 1e-12);
    }
}
