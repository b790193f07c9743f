//! The Puma 560 slave arm.
//!
//! Nominal standard DH table (metres, radians), as published by Corke
//! (Robotics Toolbox `mdl_puma560`, after Armstrong, Khatib and Burdick 1986):
//!
//! | link | d | a | alpha |
//! |---|---|---|---|
//! | 1 | 0 | 0 | +pi/2 |
//! | 2 | 0 | 0.4318 | 0 |
//! | 3 | 0.15005 | 0.0203 | -pi/2 |
//! | 4 | 0.4318 | 0 | +pi/2 |
//! | 5 | 0 | 0 | -pi/2 |
//! | 6 | 0 | 0 | 0 |
//!
//! Joint limits (degrees, same source): q1 +/-160, q2 [-45, 225], q3 [-225, 45],
//! q4 [-110, 170], q5 +/-100, q6 +/-266.
//!
//! # Closed-form inverse kinematics
//!
//! With `a1 = 0` and the twists above, frames 4-6 share their origin (the wrist
//! centre `w`), so position and orientation decouple:
//!
//! 1. In the base frame (less `d1`), `w = Rz(q1) (X, -o, Y)` with the shoulder
//!    offset `o = d2 + d3`; so `X = s sqrt(wx^2 + wy^2 - o^2)` and
//!    `q1 = atan2(wy, wx) - atan2(-o, X)`, `s = +1` for [`ArmSide::Right`].
//! 2. In the arm plane, `(X, Y) = a2 (c2, s2) + L (cos(q2 + q3 + b), sin(q2 + q3 + b))`
//!    with `L = hypot(a3, d4)`, `b = atan2(d4, a3)`: a planar two-link problem
//!    in `t = q3 + b`; the elbow is "up" when it lies above the shoulder-wrist
//!    line, i.e. `s sin t < 0`.
//! 3. `R_36 = R_03^T R_06 = Rz(q4) Ry(-q5) Rz(q6)`, a ZYZ Euler decomposition;
//!    [`Wrist::NoFlip`] takes `q5 >= 0`.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use nalgebra::{Isometry3, Matrix3, Matrix6, Vector3};

use crate::{DhLink, DhTable, Joints, KinematicsError};

/// Which side of the shoulder the wrist centre lies on (sign of `X` above).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ArmSide {
    Right,
    Left,
}

/// Whether the elbow lies above or below the shoulder-wrist line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Elbow {
    Up,
    Down,
}

/// Which of the two wrist solutions: `NoFlip` has `q5 >= 0`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Wrist {
    NoFlip,
    Flip,
}

/// One of the eight inverse-kinematics branches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Configuration {
    pub arm: ArmSide,
    pub elbow: Elbow,
    pub wrist: Wrist,
}

impl Configuration {
    /// All eight branches.
    pub fn all() -> [Configuration; 8] {
        let mut out = [Configuration {
            arm: ArmSide::Right,
            elbow: Elbow::Up,
            wrist: Wrist::NoFlip,
        }; 8];
        let mut k = 0;
        for arm in [ArmSide::Right, ArmSide::Left] {
            for elbow in [Elbow::Up, Elbow::Down] {
                for wrist in [Wrist::NoFlip, Wrist::Flip] {
                    out[k] = Configuration { arm, elbow, wrist };
                    k += 1;
                }
            }
        }
        out
    }
}

/// Lower and upper limit of each joint (radians).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    pub min: Joints,
    pub max: Joints,
}

impl JointLimits {
    /// The Puma 560's limits (see the module docs).
    pub fn puma560() -> Self {
        let d = PI / 180.0;
        Self {
            min: Joints::new(
                -160.0 * d,
                -45.0 * d,
                -225.0 * d,
                -110.0 * d,
                -100.0 * d,
                -266.0 * d,
            ),
            max: Joints::new(
                160.0 * d,
                225.0 * d,
                45.0 * d,
                170.0 * d,
                100.0 * d,
                266.0 * d,
            ),
        }
    }

    /// The first joint outside its limit, as an error.
    pub fn check(&self, q: &Joints) -> Result<(), KinematicsError> {
        for i in 0..6 {
            if !q[i].is_finite() {
                return Err(KinematicsError::NotFinite {
                    what: "joint vector",
                });
            }
            if q[i] < self.min[i] || q[i] > self.max[i] {
                return Err(KinematicsError::JointLimit {
                    joint: i,
                    value: q[i],
                    min: self.min[i],
                    max: self.max[i],
                });
            }
        }
        Ok(())
    }

    /// `q` moved by whole turns into the limits, joint by joint, as near to
    /// `reference` as possible; `None` if some joint cannot be brought inside.
    pub fn unwrap_near(&self, q: &Joints, reference: &Joints) -> Option<Joints> {
        let mut out = *q;
        for i in 0..6 {
            let mut best: Option<f64> = None;
            let base = q[i] + TAU * ((reference[i] - q[i]) / TAU).round();
            for k in -2..=2 {
                let v = base + TAU * f64::from(k);
                if v >= self.min[i] && v <= self.max[i] {
                    let better =
                        best.is_none_or(|b| (v - reference[i]).abs() < (b - reference[i]).abs());
                    if better {
                        best = Some(v);
                    }
                }
            }
            out[i] = best?;
        }
        Some(out)
    }
}

/// The Puma 560: a DH table with the Puma's structure, and its joint limits.
#[derive(Debug, Clone, PartialEq)]
pub struct Puma560 {
    pub table: DhTable,
    pub limits: JointLimits,
}

impl Default for Puma560 {
    fn default() -> Self {
        Self::nominal()
    }
}

impl Puma560 {
    /// The nominal arm of the module docs, base at the world origin, no tool.
    pub fn nominal() -> Self {
        Self {
            table: nominal_table(),
            limits: JointLimits::puma560(),
        }
    }

    /// Forward kinematics: the tool pose.
    pub fn forward(&self, q: &Joints) -> Isometry3<f64> {
        // Six finite joints always suit a six-link table.
        self.table
            .forward(q.as_slice())
            .unwrap_or_else(|_| Isometry3::identity())
    }

    /// The geometric Jacobian (linear rows first) at the tool point.
    pub fn jacobian(&self, q: &Joints) -> Matrix6<f64> {
        match self.table.jacobian(q.as_slice()) {
            Ok(j) => Matrix6::from_iterator(j.iter().copied()),
            Err(_) => Matrix6::zeros(),
        }
    }

    /// The branch that joint vector `q` lies on.
    pub fn configuration(&self, q: &Joints) -> Configuration {
        let g = Geometry::of(&self.table).unwrap_or(Geometry::NOMINAL);
        let th: Vec<f64> = (0..6).map(|i| q[i] + self.table.links[i].theta).collect();
        let t = th[2] + g.beta;
        let x = g.a2 * th[1].cos() + g.l3 * (th[1] + t).cos();
        let arm = if x >= 0.0 {
            ArmSide::Right
        } else {
            ArmSide::Left
        };
        let s = if x >= 0.0 { 1.0 } else { -1.0 };
        let elbow = if s * t.sin() < 0.0 {
            Elbow::Up
        } else {
            Elbow::Down
        };
        let wrist = if th[4].sin() >= 0.0 {
            Wrist::NoFlip
        } else {
            Wrist::Flip
        };
        Configuration { arm, elbow, wrist }
    }

    /// Closed-form inverse kinematics on one branch. Angles are returned
    /// brought into the joint limits (by whole turns, nearest zero); an error
    /// if the pose is out of reach or some joint cannot be brought inside.
    pub fn inverse(
        &self,
        pose: &Isometry3<f64>,
        config: Configuration,
    ) -> Result<Joints, KinematicsError> {
        let q = self.inverse_unlimited(pose, config)?;
        self.limits
            .unwrap_near(&q, &Joints::zeros())
            .ok_or_else(|| {
                // Report the first joint that does not fit.
                (0..6)
                    .find_map(|i| {
                        let fits = (-2..=2).any(|k| {
                            let v = q[i] + TAU * f64::from(k);
                            v >= self.limits.min[i] && v <= self.limits.max[i]
                        });
                        (!fits).then_some(KinematicsError::JointLimit {
                            joint: i,
                            value: q[i],
                            min: self.limits.min[i],
                            max: self.limits.max[i],
                        })
                    })
                    .unwrap_or(KinematicsError::Unreachable {
                        what: "joint limits",
                        value: 0.0,
                    })
            })
    }

    /// The solution, over all eight branches, nearest `reference` (Euclidean in
    /// joint space, after unwrapping by whole turns) and inside the limits.
    pub fn inverse_nearest(
        &self,
        pose: &Isometry3<f64>,
        reference: &Joints,
    ) -> Result<Joints, KinematicsError> {
        let mut best: Option<(f64, Joints)> = None;
        let mut first_err = None;
        for config in Configuration::all() {
            match self.inverse_unlimited(pose, config) {
                Ok(q) => {
                    if let Some(qn) = self.limits.unwrap_near(&q, reference) {
                        let dist = (qn - reference).norm();
                        if best.is_none_or(|(d, _)| dist < d) {
                            best = Some((dist, qn));
                        }
                    }
                }
                Err(e) => {
                    first_err.get_or_insert(e);
                }
            }
        }
        best.map(|(_, q)| q).ok_or_else(|| {
            first_err.unwrap_or(KinematicsError::Unreachable {
                what: "no branch inside the joint limits",
                value: 0.0,
            })
        })
    }

    /// Inverse kinematics on one branch, angles wrapped to (-pi, pi].
    pub fn inverse_unlimited(
        &self,
        pose: &Isometry3<f64>,
        config: Configuration,
    ) -> Result<Joints, KinematicsError> {
        let g = Geometry::of(&self.table)?;
        let m = pose.to_homogeneous();
        if m.iter().any(|v| !v.is_finite()) {
            return Err(KinematicsError::NotFinite {
                what: "target pose",
            });
        }
        // Frame 6 in frame 0.
        let t06 = self.table.base.inverse() * pose * self.table.tool.inverse();
        let r06 = t06.rotation.to_rotation_matrix().into_inner();
        let w = t06.translation.vector - g.d6 * r06.column(2);
        let (wx, wy, wz) = (w.x, w.y, w.z - g.d1);

        // 1. Waist.
        let r2 = wx * wx + wy * wy - g.offset * g.offset;
        if r2 < 0.0 {
            return Err(KinematicsError::Unreachable {
                what: "wrist centre inside the shoulder offset",
                value: r2,
            });
        }
        let s = match config.arm {
            ArmSide::Right => 1.0,
            ArmSide::Left => -1.0,
        };
        let x = s * r2.sqrt();
        let th1 = wy.atan2(wx) - (-g.offset).atan2(x);

        // 2. Shoulder and elbow.
        let y = wz;
        let cos_t = (x * x + y * y - g.a2 * g.a2 - g.l3 * g.l3) / (2.0 * g.a2 * g.l3);
        if cos_t.abs() > 1.0 + 1e-12 {
            return Err(KinematicsError::Unreachable {
                what: "wrist centre beyond the arm's reach",
                value: cos_t,
            });
        }
        let up_sign = match config.elbow {
            Elbow::Up => -s,
            Elbow::Down => s,
        };
        let t = up_sign * cos_t.clamp(-1.0, 1.0).acos();
        let th2 = y.atan2(x) - (g.l3 * t.sin()).atan2(g.a2 + g.l3 * t.cos());
        let th3 = t - g.beta;

        // 3. Wrist.
        let partial = [th1, th2, th3];
        let mut r03 = Matrix3::<f64>::identity();
        for (link, th) in self.table.links.iter().take(3).zip(partial) {
            r03 *= link
                .transform(th - link.theta)
                .rotation
                .to_rotation_matrix()
                .into_inner();
        }
        let r36: Matrix3<f64> = r03.transpose() * r06;
        let sb = r36[(0, 2)].hypot(r36[(1, 2)]);
        let (th4, th5, th6) = if sb < 1e-12 {
            // q5 = 0: only q4 + q6 is determined; put it all on q6.
            (0.0, 0.0, r36[(1, 0)].atan2(r36[(0, 0)]))
        } else {
            match config.wrist {
                Wrist::NoFlip => (
                    (-r36[(1, 2)]).atan2(-r36[(0, 2)]),
                    sb.atan2(r36[(2, 2)]),
                    (-r36[(2, 1)]).atan2(r36[(2, 0)]),
                ),
                Wrist::Flip => (
                    r36[(1, 2)].atan2(r36[(0, 2)]),
                    -sb.atan2(r36[(2, 2)]),
                    r36[(2, 1)].atan2(-r36[(2, 0)]),
                ),
            }
        };
        let th = [th1, th2, th3, th4, th5, th6];
        let mut q = Joints::zeros();
        for i in 0..6 {
            q[i] = wrap(th[i] - self.table.links[i].theta);
        }
        Ok(q)
    }
}

/// The nominal Puma 560 table of the module docs.
pub fn nominal_table() -> DhTable {
    DhTable::new(vec![
        DhLink::new(0.0, 0.0, FRAC_PI_2),
        DhLink::new(0.0, 0.4318, 0.0),
        DhLink::new(0.15005, 0.0203, -FRAC_PI_2),
        DhLink::new(0.4318, 0.0, FRAC_PI_2),
        DhLink::new(0.0, 0.0, -FRAC_PI_2),
        DhLink::new(0.0, 0.0, 0.0),
    ])
}

/// Angle wrapped into (-pi, pi].
pub fn wrap(a: f64) -> f64 {
    let w = a.rem_euclid(TAU);
    if w > PI { w - TAU } else { w }
}

/// The lengths the closed-form solution uses.
#[derive(Debug, Clone, Copy)]
struct Geometry {
    d1: f64,
    offset: f64,
    a2: f64,
    l3: f64,
    beta: f64,
    d6: f64,
}

impl Geometry {
    /// Used only to classify joint vectors of tables without the exact structure.
    const NOMINAL: Geometry = Geometry {
        d1: 0.0,
        offset: 0.15005,
        a2: 0.4318,
        l3: 0.432_276_9,
        beta: 1.523_817,
        d6: 0.0,
    };

    fn of(t: &DhTable) -> Result<Self, KinematicsError> {
        if t.dof() != 6 {
            return Err(KinematicsError::JointCount {
                expected: 6,
                got: t.dof(),
            });
        }
        let l = &t.links;
        let near = |v: f64, target: f64| (v - target).abs() < 1e-12;
        let checks: [(usize, bool, &'static str); 9] = [
            (0, near(l[0].a, 0.0), "a1 must be 0"),
            (0, near(l[0].alpha, FRAC_PI_2), "alpha1 must be pi/2"),
            (1, near(l[1].alpha, 0.0), "alpha2 must be 0"),
            (2, near(l[2].alpha, -FRAC_PI_2), "alpha3 must be -pi/2"),
            (3, near(l[3].a, 0.0), "a4 must be 0"),
            (3, near(l[3].alpha, FRAC_PI_2), "alpha4 must be pi/2"),
            (
                4,
                near(l[4].a, 0.0) && near(l[4].d, 0.0),
                "a5 and d5 must be 0",
            ),
            (4, near(l[4].alpha, -FRAC_PI_2), "alpha5 must be -pi/2"),
            (
                5,
                near(l[5].a, 0.0) && near(l[5].alpha, 0.0),
                "a6 and alpha6 must be 0",
            ),
        ];
        if let Some((link, _, what)) = checks.iter().find(|c| !c.1) {
            return Err(KinematicsError::NotPumaStructure { link: *link, what });
        }
        if l[1].a <= 0.0 {
            return Err(KinematicsError::NotPumaStructure {
                link: 1,
                what: "a2 must be positive",
            });
        }
        Ok(Self {
            d1: l[0].d,
            offset: l[1].d + l[2].d,
            a2: l[1].a,
            l3: l[2].a.hypot(l[3].d),
            beta: l[3].d.atan2(l[2].a),
            d6: l[5].d,
        })
    }
}

/// The tool point's linear velocity `J_v q_dot`.
pub fn tool_velocity(puma: &Puma560, q: &Joints, qd: &Joints) -> Vector3<f64> {
    (puma.jacobian(q) * qd).fixed_rows::<3>(0).into_owned()
}
