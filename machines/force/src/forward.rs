//! The forward (position) path: master pose -> first-order low-pass ->
//! alignment -> scaling -> re-indexing offset -> slave Cartesian command.
//!
//! The filter runs on the master pose relative to the master's home: the three
//! translation components and the three components of the rotation vector
//! (`log R`). The master's +/-30 degree range keeps the rotation vector far
//! from its pi ambiguity, so filtering it component by component is sound.
//!
//! Re-indexing (thesis section 3.2, the re-index button; also engaging the
//! deadman) records the master pose `M0` and slave pose `S0`; afterwards
//! `p_s = p_S0 + k R_a (p_m - p_M0)` and
//! `R_s = R_a (R_m R_M0^-1) R_a^-1 R_S0`, so the slave never jumps.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::alignment::Alignment;
use crate::filters::{Biquad, DesignError, Filter, first_order_low_pass};

/// The master pose filter: one first-order low-pass per pose component.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseFilter {
    channels: [Biquad; 6],
    pub bandwidth_hz: f64,
}

impl PoseFilter {
    /// Bandwidth 2.5 Hz is the thesis's normal setting, 1 Hz for tracked tasks.
    pub fn new(bandwidth_hz: f64, sample_rate_hz: f64) -> Result<Self, DesignError> {
        let lp = first_order_low_pass(bandwidth_hz, sample_rate_hz)?;
        Ok(Self {
            channels: std::array::from_fn(|_| lp.clone()),
            bandwidth_hz,
        })
    }

    fn split(pose: &Isometry3<f64>) -> [f64; 6] {
        let t = pose.translation.vector;
        let r = pose.rotation.scaled_axis();
        [t.x, t.y, t.z, r.x, r.y, r.z]
    }

    /// Hold the output at `pose` (no transient from it).
    pub fn reset(&mut self, pose: &Isometry3<f64>) {
        for (c, v) in self.channels.iter_mut().zip(Self::split(pose)) {
            c.reset(v);
        }
    }

    /// Filter one sample.
    pub fn step(&mut self, pose: &Isometry3<f64>) -> Isometry3<f64> {
        let x = Self::split(pose);
        let y: [f64; 6] = std::array::from_fn(|i| self.channels[i].step(x[i]));
        Isometry3::from_parts(
            Translation3::new(y[0], y[1], y[2]),
            UnitQuaternion::from_scaled_axis(Vector3::new(y[3], y[4], y[5])),
        )
    }
}

/// Where master and slave were when last indexed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IndexOffset {
    pub master: Isometry3<f64>,
    pub slave: Isometry3<f64>,
}

/// The mapping from an (already filtered) master pose to the slave command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseMap {
    pub alignment: Alignment,
    /// Slave displacement per master displacement.
    pub scale: f64,
    pub index: IndexOffset,
}

impl PoseMap {
    /// The slave command for master pose `m`.
    pub fn slave_command(&self, m: &Isometry3<f64>) -> Isometry3<f64> {
        let ra = self.alignment.rotation();
        let dp = m.translation.vector - self.index.master.translation.vector;
        let p = self.index.slave.translation.vector + self.scale * (ra * dp);
        let dr = m.rotation * self.index.master.rotation.inverse();
        let r = ra * dr * ra.inverse() * self.index.slave.rotation;
        Isometry3::from_parts(Translation3::from(p), r)
    }
}

/// Settings of the forward path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForwardConfig {
    pub sample_rate_hz: f64,
    pub bandwidth_hz: f64,
    pub scale: f64,
    pub alignment: Alignment,
}

impl Default for ForwardConfig {
    fn default() -> Self {
        Self {
            sample_rate_hz: 1000.0,
            bandwidth_hz: 2.5,
            scale: 1.0,
            alignment: Alignment::default(),
        }
    }
}

/// Filter plus mapping, stepped once per cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct ForwardPath {
    pub filter: PoseFilter,
    pub map: PoseMap,
    last_filtered: Isometry3<f64>,
}

impl ForwardPath {
    /// Engaged with master at `master` and slave at `slave`.
    pub fn new(
        config: ForwardConfig,
        master: &Isometry3<f64>,
        slave: &Isometry3<f64>,
    ) -> Result<Self, DesignError> {
        if !(config.scale.is_finite() && config.scale > 0.0) {
            return Err(DesignError::BadParameter {
                what: "position scale",
                value: config.scale,
            });
        }
        let mut filter = PoseFilter::new(config.bandwidth_hz, config.sample_rate_hz)?;
        filter.reset(master);
        let map = PoseMap {
            alignment: config.alignment,
            scale: config.scale,
            index: IndexOffset {
                master: *master,
                slave: *slave,
            },
        };
        Ok(Self {
            filter,
            map,
            last_filtered: *master,
        })
    }

    /// Re-index: the master now at `master` commands the slave at `slave`.
    pub fn reindex(&mut self, master: &Isometry3<f64>, slave: &Isometry3<f64>) {
        self.filter.reset(master);
        self.last_filtered = *master;
        self.map.index = IndexOffset {
            master: *master,
            slave: *slave,
        };
    }

    /// Change the camera's yaw without moving the slave: re-indexes at the
    /// current filtered master pose and the slave command it gave.
    pub fn set_camera_yaw(&mut self, phi: f64) {
        let slave = self.map.slave_command(&self.last_filtered);
        self.map.alignment.camera_yaw = phi;
        self.map.index = IndexOffset {
            master: self.last_filtered,
            slave,
        };
    }

    /// One cycle: the slave Cartesian command for the raw master pose.
    pub fn step(&mut self, master: &Isometry3<f64>) -> Isometry3<f64> {
        self.last_filtered = self.filter.step(master);
        self.map.slave_command(&self.last_filtered)
    }
}
