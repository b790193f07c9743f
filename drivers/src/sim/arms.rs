//! The simulated arms.
//!
//! Slave: the Puma 560 with each joint a second-order servo (bandwidth about
//! 12.5 Hz, damping 1/sqrt 2) towards its commanded angle, plus the contact
//! force mapped to joint torques through the Jacobian transpose and an
//! effective joint inertia: `I q'' = I (wn^2 (q_cmd - q) - 2 z wn q') + J^T F`.
//! This is the "Puma dynamics simplified as the servo response".
//!
//! Master: the Stewart platform's handle as a rigid body of small mass and
//! inertia, moved by the actuator wrench `J^T f` and the operator's hand, an
//! impedance (stiffness and damping) about the hand's intended pose.

use std::f64::consts::PI;

use kinematics::{Joints, Puma560, StewartPlatform};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3, Vector6};

/// Servo and inertia settings of the slave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlaveParams {
    pub bandwidth_hz: f64,
    pub damping_ratio: f64,
    /// Effective inertia of each joint (kg m^2).
    pub inertia: [f64; 6],
}

impl Default for SlaveParams {
    fn default() -> Self {
        Self {
            bandwidth_hz: 12.5,
            damping_ratio: std::f64::consts::FRAC_1_SQRT_2,
            inertia: [3.5, 5.0, 1.2, 0.15, 0.15, 0.05],
        }
    }
}

/// The slave's physical state.
#[derive(Debug, Clone, PartialEq)]
pub struct SlaveArm {
    pub puma: Puma560,
    pub params: SlaveParams,
    pub q: Joints,
    pub qd: Joints,
    pub command: Joints,
}

impl SlaveArm {
    /// At rest at `q`, commanded to stay there.
    pub fn at_rest(puma: Puma560, q: Joints) -> Self {
        Self {
            puma,
            params: SlaveParams::default(),
            q,
            qd: Joints::zeros(),
            command: q,
        }
    }

    /// Tool point and its linear velocity.
    pub fn tip(&self) -> (Point3<f64>, Vector3<f64>) {
        let p = Point3::from(self.puma.forward(&self.q).translation.vector);
        let v = (self.puma.jacobian(&self.q) * self.qd)
            .fixed_rows::<3>(0)
            .into_owned();
        (p, v)
    }

    /// Advance `dt` under tip force `force` (world axes).
    pub fn advance(&mut self, force: &Vector3<f64>, dt: f64) {
        let wn = 2.0 * PI * self.params.bandwidth_hz;
        let z = self.params.damping_ratio;
        let j = self.puma.jacobian(&self.q);
        let tau = j.transpose() * Vector6::new(force.x, force.y, force.z, 0.0, 0.0, 0.0);
        for i in 0..6 {
            let acc = wn * wn * (self.command[i] - self.q[i]) - 2.0 * z * wn * self.qd[i]
                + tau[i] / self.params.inertia[i];
            self.qd[i] += acc * dt;
            self.q[i] += self.qd[i] * dt;
        }
    }
}

/// Hand and handle settings of the master.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MasterParams {
    /// Handle plus hand mass (kg).
    pub mass: f64,
    /// Rotational inertia about each axis (kg m^2).
    pub inertia: f64,
    /// Hand stiffness about the intended position (N/m) and damping (N s/m).
    pub hand_stiffness: f64,
    pub hand_damping: f64,
    /// Hand rotational stiffness (N m/rad) and damping (N m s/rad).
    pub hand_rot_stiffness: f64,
    pub hand_rot_damping: f64,
    /// Largest actuator effort (N per leg).
    pub max_effort: f64,
    /// Leg encoder resolution (m).
    pub encoder_step: f64,
}

impl Default for MasterParams {
    fn default() -> Self {
        Self {
            mass: 0.5,
            inertia: 2e-3,
            hand_stiffness: 1000.0,
            hand_damping: 8.0,
            hand_rot_stiffness: 5.0,
            hand_rot_damping: 0.1,
            max_effort: 40.0,
            encoder_step: 1e-6,
        }
    }
}

/// The master's physical state.
#[derive(Debug, Clone, PartialEq)]
pub struct MasterArm {
    pub platform: StewartPlatform,
    pub params: MasterParams,
    /// Handle pose in the master base frame.
    pub pose: Isometry3<f64>,
    pub velocity: Vector3<f64>,
    pub angular_velocity: Vector3<f64>,
    /// Commanded leg efforts.
    pub efforts: Vector6<f64>,
}

impl MasterArm {
    /// At rest at home.
    pub fn at_home(platform: StewartPlatform) -> Self {
        let pose = platform.home();
        Self {
            platform,
            params: MasterParams::default(),
            pose,
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
            efforts: Vector6::zeros(),
        }
    }

    /// Encoder readings of the legs.
    pub fn legs(&self) -> Vector6<f64> {
        let q = self.params.encoder_step;
        self.platform
            .leg_lengths(&self.pose)
            .map(|l| (l / q).round() * q)
    }

    /// Advance `dt` with the hand aiming for `intent` (pose in the base frame).
    pub fn advance(&mut self, intent: &Isometry3<f64>, dt: f64) {
        let p = &self.params;
        let w = self.platform.wrench_from_forces(
            &self.pose,
            &self.efforts.map(|e| e.clamp(-p.max_effort, p.max_effort)),
        );
        let hand_f = p.hand_stiffness * (intent.translation.vector - self.pose.translation.vector)
            - p.hand_damping * self.velocity;
        let rot_err = (intent.rotation * self.pose.rotation.inverse()).scaled_axis();
        let hand_t = p.hand_rot_stiffness * rot_err - p.hand_rot_damping * self.angular_velocity;
        let acc = (hand_f + Vector3::new(w[0], w[1], w[2])) / p.mass;
        let ang = (hand_t + Vector3::new(w[3], w[4], w[5])) / p.inertia;
        self.velocity += acc * dt;
        self.angular_velocity += ang * dt;
        self.pose = Isometry3::from_parts(
            Translation3::from(self.pose.translation.vector + self.velocity * dt),
            UnitQuaternion::from_scaled_axis(self.angular_velocity * dt) * self.pose.rotation,
        );
    }
}
