//! One 1 kHz cycle of position-force teleoperation, as pure numerical work:
//! master legs -> Stewart forward kinematics (warm-started) -> forward path ->
//! Puma inverse kinematics (nearest the current joints) -> joint command; and
//! the wrist wrench -> slave base axes -> backward path -> master actuator
//! efforts. The supervisor calls this from its tick; devices stay outside.

use kinematics::{ForwardReport, Joints, KinematicsError, Puma560, StewartPlatform};
use nalgebra::{Isometry3, Vector3, Vector6};

use crate::backward::{BackwardConfig, BackwardPath};
use crate::filters::DesignError;
use crate::forward::{ForwardConfig, ForwardPath};

/// Why a cycle could not complete.
#[derive(Debug, Clone, PartialEq)]
pub enum CycleError {
    Kinematics(KinematicsError),
    Design(DesignError),
    /// The master's forward kinematics did not converge.
    MasterNotConverged {
        residual: f64,
    },
}

impl std::fmt::Display for CycleError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Kinematics(e) => write!(f, "kinematics: {e}"),
            Self::Design(e) => write!(f, "filter design: {e}"),
            Self::MasterNotConverged { residual } => write!(
                f,
                "master forward kinematics did not converge (residual {residual} m)"
            ),
        }
    }
}

impl std::error::Error for CycleError {}

impl From<KinematicsError> for CycleError {
    fn from(e: KinematicsError) -> Self {
        Self::Kinematics(e)
    }
}

impl From<DesignError> for CycleError {
    fn from(e: DesignError) -> Self {
        Self::Design(e)
    }
}

/// This cycle's measurements.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleInput {
    pub legs: Vector6<f64>,
    pub joints: Joints,
    /// Wrist wrench in the sensor's (tool) axes, torque about the wrist.
    pub wrench: Vector6<f64>,
}

/// This cycle's commands and what led to them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleOutput {
    pub joint_command: Joints,
    pub efforts: Vector6<f64>,
    pub master_pose: Isometry3<f64>,
    pub slave_command: Isometry3<f64>,
    /// The wrench displayed at the master (master axes).
    pub reflected: Vector6<f64>,
    pub master_fk: ForwardReport,
}

/// The state carried from cycle to cycle.
#[derive(Debug, Clone)]
pub struct TeleopCycle {
    pub master: StewartPlatform,
    pub puma: Puma560,
    pub forward: ForwardPath,
    pub backward: BackwardPath,
    master_pose: Isometry3<f64>,
}

impl TeleopCycle {
    /// Engage with the arms where `legs` and `joints` put them.
    pub fn new(
        forward: ForwardConfig,
        backward: BackwardConfig,
        master: StewartPlatform,
        puma: Puma560,
        legs: &Vector6<f64>,
        joints: &Joints,
    ) -> Result<Self, CycleError> {
        let fk = master.forward(legs, &master.home())?;
        if !fk.converged {
            return Err(CycleError::MasterNotConverged {
                residual: fk.residual,
            });
        }
        let slave = puma.forward(joints);
        let forward = ForwardPath::new(forward, &fk.pose, &slave)?;
        let backward = BackwardPath::new(backward)?;
        Ok(Self {
            master,
            puma,
            forward,
            backward,
            master_pose: fk.pose,
        })
    }

    /// The master pose found last cycle.
    pub fn master_pose(&self) -> Isometry3<f64> {
        self.master_pose
    }

    /// Re-index at the current poses (after the re-index button or deadman).
    pub fn reindex(&mut self, joints: &Joints) {
        let slave = self.puma.forward(joints);
        self.forward.reindex(&self.master_pose, &slave);
        self.backward.reset();
    }

    /// One cycle.
    pub fn step(&mut self, input: &CycleInput) -> Result<CycleOutput, CycleError> {
        let fk = self.master.forward(&input.legs, &self.master_pose)?;
        if !fk.converged {
            return Err(CycleError::MasterNotConverged {
                residual: fk.residual,
            });
        }
        self.master_pose = fk.pose;
        let slave_command = self.forward.step(&fk.pose);
        let joint_command = self.puma.inverse_nearest(&slave_command, &input.joints)?;

        let r = self.puma.forward(&input.joints).rotation;
        let f = r * Vector3::new(input.wrench[0], input.wrench[1], input.wrench[2]);
        let t = r * Vector3::new(input.wrench[3], input.wrench[4], input.wrench[5]);
        let reflected = self
            .backward
            .step(&Vector6::new(f.x, f.y, f.z, t.x, t.y, t.z));
        let efforts = self.master.actuator_forces(&fk.pose, &reflected)?;
        Ok(CycleOutput {
            joint_command,
            efforts,
            master_pose: fk.pose,
            slave_command,
            reflected,
            master_fk: fk,
        })
    }
}
