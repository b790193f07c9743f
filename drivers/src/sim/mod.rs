//! The simulated rig behind the device traits: the Puma slave with servo
//! dynamics, the Stewart master with an operator's hand, a contact
//! environment, a wrist force/torque sensor with bias and noise, and scripted
//! operator motions. Deterministic for a seed; stepped at 1 kHz (with
//! physics sub-steps for the stiff contacts).
//!
//! [`SimRig::step`] advances the physics one cycle and publishes new samples;
//! the devices [`SimMaster`], [`SimSlave`] and [`SimSensor`] (fields of the
//! rig, so all three can be borrowed at once) implement the traits. Faults can
//! be injected through [`SimFaults`]: a silent device keeps returning its last
//! sample, as a bus with no new frame would.

pub mod arms;
pub mod contact;
pub mod operator;
pub mod proximity;

use kinematics::{Joints, Puma560, StewartPlatform};
use nalgebra::{Isometry3, Vector3, Vector6};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::devices::{
    Buttons, DeviceError, DeviceKind, ForceTorqueSensor, MasterDevice, MasterReading, SlaveDevice,
    SlaveFeedback, Stamp, WrenchReading,
};
pub use arms::{MasterArm, MasterParams, SlaveArm, SlaveParams};
pub use contact::{Contact, Environment, Obstacle};
pub use operator::{OperatorIntent, OperatorScript};
pub use proximity::SimProximity;

/// Injected faults.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SimFaults {
    pub master_silent: bool,
    pub slave_silent: bool,
    pub sensor_silent: bool,
}

/// Sensor imperfections.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorParams {
    /// Per-axis white noise (N, N m).
    pub force_noise: f64,
    pub torque_noise: f64,
    /// Spread of the constant per-run bias (N, N m).
    pub force_bias: f64,
    pub torque_bias: f64,
}

impl Default for SensorParams {
    fn default() -> Self {
        Self {
            force_noise: 0.05,
            torque_noise: 0.003,
            force_bias: 0.3,
            torque_bias: 0.02,
        }
    }
}

/// Everything the rig is built from.
#[derive(Debug, Clone, PartialEq)]
pub struct RigConfig {
    pub seed: u64,
    pub sample_rate_hz: f64,
    pub substeps: usize,
    pub puma: Puma560,
    pub slave_start: Joints,
    pub master: StewartPlatform,
    pub environment: Environment,
    pub operator: OperatorScript,
    pub sensor: SensorParams,
}

impl Default for RigConfig {
    /// The Puma with a 0.1 m peg, wrist down above a table 0.1 m below the
    /// tool; the operator holds still.
    fn default() -> Self {
        let mut puma = Puma560::nominal();
        puma.table.tool = Isometry3::translation(0.0, 0.0, 0.1);
        let slave_start = default_slave_start();
        let tip_z = puma.forward(&slave_start).translation.z;
        Self {
            seed: 1,
            sample_rate_hz: 1000.0,
            substeps: 5,
            puma,
            slave_start,
            master: StewartPlatform::default(),
            environment: Environment::table(tip_z - 0.1, 2e4, 20.0),
            operator: OperatorScript::Hold,
            sensor: SensorParams::default(),
        }
    }
}

/// A wrist-down working pose in front of the arm.
pub fn default_slave_start() -> Joints {
    Joints::new(0.0, 0.6, -2.6, 0.0, -0.55, 0.0)
}

/// The master device.
#[derive(Debug, Clone, PartialEq)]
pub struct SimMaster {
    pub arm: MasterArm,
    latest: MasterReading,
}

/// The slave device.
#[derive(Debug, Clone, PartialEq)]
pub struct SimSlave {
    pub arm: SlaveArm,
    latest: SlaveFeedback,
}

/// The wrist force/torque sensor (sensor axes = the tool frame's, torque
/// about the wrist centre).
#[derive(Debug, Clone, PartialEq)]
pub struct SimSensor {
    pub params: SensorParams,
    bias: Vector6<f64>,
    latest: WrenchReading,
    /// The noise-free wrench last published (for reports and tests).
    pub truth: Vector6<f64>,
}

/// The whole simulated rig.
#[derive(Debug, Clone)]
pub struct SimRig {
    pub master: SimMaster,
    pub slave: SimSlave,
    pub sensor: SimSensor,
    pub environment: Environment,
    pub operator: OperatorScript,
    pub faults: SimFaults,
    pub sample_rate_hz: f64,
    pub substeps: usize,
    /// Contact force on the tip last step (world axes).
    pub contact_force: Vector3<f64>,
    time_s: f64,
    seq: u64,
    rng: ChaCha8Rng,
}

impl SimRig {
    pub fn new(config: RigConfig) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        let bias = {
            let nf = Normal::new(0.0, config.sensor.force_bias.max(0.0))
                .unwrap_or(Normal::new(0.0, 0.0).expect("zero spread"));
            let nt = Normal::new(0.0, config.sensor.torque_bias.max(0.0))
                .unwrap_or(Normal::new(0.0, 0.0).expect("zero spread"));
            Vector6::from_fn(|i, _| {
                if i < 3 {
                    nf.sample(&mut rng)
                } else {
                    nt.sample(&mut rng)
                }
            })
        };
        let arm = MasterArm::at_home(config.master);
        let slave = SlaveArm::at_rest(config.puma, config.slave_start);
        let stamp = Stamp {
            seq: 0,
            time_s: 0.0,
        };
        let mut rig = Self {
            master: SimMaster {
                latest: MasterReading {
                    stamp,
                    legs: arm.legs(),
                    buttons: Buttons::default(),
                },
                arm,
            },
            slave: SimSlave {
                latest: SlaveFeedback {
                    stamp,
                    joints: slave.q,
                    rates: slave.qd,
                },
                arm: slave,
            },
            sensor: SimSensor {
                params: config.sensor,
                bias,
                latest: WrenchReading {
                    stamp,
                    force: Vector3::zeros(),
                    torque: Vector3::zeros(),
                },
                truth: Vector6::zeros(),
            },
            environment: config.environment,
            operator: config.operator,
            faults: SimFaults::default(),
            sample_rate_hz: config.sample_rate_hz,
            substeps: config.substeps.max(1),
            contact_force: Vector3::zeros(),
            time_s: 0.0,
            seq: 0,
            rng,
        };
        rig.publish(Buttons::default());
        rig
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time_s
    }

    /// Advance one cycle and publish new samples.
    pub fn step(&mut self) {
        let dt = 1.0 / self.sample_rate_hz / self.substeps as f64;
        let intent = self.operator.intent(self.time_s);
        let target = self.master.arm.platform.home() * intent.pose;
        for _ in 0..self.substeps {
            let (p, v) = self.slave.arm.tip();
            let f = self.environment.force(&p, &v);
            self.contact_force = f;
            self.slave.arm.advance(&f, dt);
            self.master.arm.advance(&target, dt);
        }
        self.time_s += 1.0 / self.sample_rate_hz;
        self.seq += 1;
        self.publish(intent.buttons);
    }

    fn publish(&mut self, buttons: Buttons) {
        let stamp = Stamp {
            seq: self.seq,
            time_s: self.time_s,
        };
        if !self.faults.master_silent {
            self.master.latest = MasterReading {
                stamp,
                legs: self.master.arm.legs(),
                buttons,
            };
        }
        if !self.faults.slave_silent {
            self.slave.latest = SlaveFeedback {
                stamp,
                joints: self.slave.arm.q,
                rates: self.slave.arm.qd,
            };
        }
        // The wrench in sensor axes about the wrist centre.
        let (tip, _) = self.slave.arm.tip();
        let frames = self
            .slave
            .arm
            .puma
            .table
            .frames(self.slave.arm.q.as_slice());
        let wrist = frames
            .ok()
            .and_then(|f| f.last().copied())
            .unwrap_or_else(Isometry3::identity);
        let r_inv = wrist.rotation.inverse();
        let f = self.contact_force;
        let t = (tip - Vector3::from(wrist.translation.vector))
            .coords
            .cross(&f);
        let (fs, ts) = (r_inv * f, r_inv * t);
        let truth = Vector6::new(fs.x, fs.y, fs.z, ts.x, ts.y, ts.z);
        self.sensor.truth = truth;
        let nf = Normal::new(0.0, self.sensor.params.force_noise.max(0.0))
            .unwrap_or(Normal::new(0.0, 0.0).expect("zero spread"));
        let nt = Normal::new(0.0, self.sensor.params.torque_noise.max(0.0))
            .unwrap_or(Normal::new(0.0, 0.0).expect("zero spread"));
        let noisy = Vector6::from_fn(|i, _| {
            truth[i]
                + self.sensor.bias[i]
                + if i < 3 {
                    nf.sample(&mut self.rng)
                } else {
                    nt.sample(&mut self.rng)
                }
        });
        if !self.faults.sensor_silent {
            self.sensor.latest = WrenchReading {
                stamp,
                force: Vector3::new(noisy[0], noisy[1], noisy[2]),
                torque: Vector3::new(noisy[3], noisy[4], noisy[5]),
            };
        }
    }
}

impl MasterDevice for SimMaster {
    fn read(&mut self) -> Result<MasterReading, DeviceError> {
        Ok(self.latest)
    }

    fn command_efforts(&mut self, efforts: &Vector6<f64>) -> Result<(), DeviceError> {
        if let Some(i) = efforts.iter().position(|e| !e.is_finite()) {
            return Err(DeviceError::OutOfRange {
                device: DeviceKind::Master,
                what: "actuator effort",
                value: efforts[i],
            });
        }
        self.arm.efforts = *efforts;
        Ok(())
    }
}

impl SlaveDevice for SimSlave {
    fn read(&mut self) -> Result<SlaveFeedback, DeviceError> {
        Ok(self.latest)
    }

    fn command_joints(&mut self, joints: &Vector6<f64>) -> Result<(), DeviceError> {
        if let Some(i) = joints.iter().position(|e| !e.is_finite()) {
            return Err(DeviceError::OutOfRange {
                device: DeviceKind::Slave,
                what: "joint command",
                value: joints[i],
            });
        }
        self.arm.command = *joints;
        Ok(())
    }
}

impl ForceTorqueSensor for SimSensor {
    fn read(&mut self) -> Result<WrenchReading, DeviceError> {
        Ok(self.latest)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_run_and_silence_repeats_samples() {
        let run = |seed| {
            let mut rig = SimRig::new(RigConfig {
                seed,
                ..RigConfig::default()
            });
            for _ in 0..50 {
                rig.step();
            }
            rig.sensor.read().unwrap()
        };
        assert_eq!(run(3), run(3));
        assert_ne!(run(3).force, run(4).force);

        let mut rig = SimRig::new(RigConfig::default());
        rig.step();
        let a = rig.master.read().unwrap().stamp.seq;
        rig.faults.master_silent = true;
        rig.step();
        assert_eq!(rig.master.read().unwrap().stamp.seq, a);
        assert_eq!(rig.slave.read().unwrap().stamp.seq, a + 1);
    }

    #[test]
    fn servo_follows_a_step_with_about_12_hz_bandwidth() {
        let mut rig = SimRig::new(RigConfig {
            environment: Environment::free(),
            ..RigConfig::default()
        });
        let mut cmd = rig.slave.arm.q;
        cmd[0] += 0.01;
        rig.slave.command_joints(&cmd).unwrap();
        // Second order, wn = 2 pi 12.5, zeta 1/sqrt 2: compare with the
        // analytic step response after 27 ms.
        for _ in 0..27 {
            rig.step();
        }
        let frac = (rig.slave.arm.q[0] - (cmd[0] - 0.01)) / 0.01;
        let (wn, z, t) = (
            2.0 * std::f64::consts::PI * 12.5,
            std::f64::consts::FRAC_1_SQRT_2,
            0.027,
        );
        let wd = wn * (1.0 - z * z).sqrt();
        let expected = 1.0
            - (-z * wn * t).exp() * ((wd * t).cos() + z / (1.0 - z * z).sqrt() * (wd * t).sin());
        assert!((frac - expected).abs() < 0.03, "{frac} vs {expected}");
        for _ in 0..300 {
            rig.step();
        }
        assert!((rig.slave.arm.q[0] - cmd[0]).abs() < 1e-5);
        assert!(
            rig.slave
                .command_joints(&Vector6::repeat(f64::NAN))
                .is_err()
        );
    }

    #[test]
    fn pressing_on_the_table_is_felt_by_the_sensor() {
        let mut rig = SimRig::new(RigConfig {
            sensor: SensorParams {
                force_bias: 0.0,
                force_noise: 0.0,
                torque_bias: 0.0,
                torque_noise: 0.0,
            },
            ..RigConfig::default()
        });
        // Command the tool 2 cm below the table top.
        let puma = rig.slave.arm.puma.clone();
        let q0 = rig.slave.arm.q;
        let mut target = puma.forward(&q0);
        target.translation.z -= 0.1 + 0.02 - 0.005;
        let q = puma.inverse_nearest(&target, &q0).unwrap();
        rig.slave.command_joints(&q).unwrap();
        for _ in 0..1500 {
            rig.step();
        }
        assert!(rig.contact_force.z > 50.0, "{}", rig.contact_force.z);
        // Wrist down: the tool's z axis points down, so the push reads negative z.
        assert!(rig.sensor.read().unwrap().force.norm() > 50.0);
    }
}
