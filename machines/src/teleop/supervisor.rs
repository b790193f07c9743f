//! The teleop controller: `fsm/teleop.fsm` compiled by `machine!`, and its
//! actions, thin glue between the machine, the devices ([`RigIo`]) and the
//! numerical modules (`force_reflection`, `kinematics`).
//!
//! Safety checks raise exception events, so a fault skips the rest of the
//! tick and reaches Safe-Hold in the same dispatch; see the `.fsm` file's
//! header for the states.

use super::io::{ContactEstimate, RigIo};
use drivers::can::LinkEvent;
use drivers::{Buttons, SilenceMonitor, StuckMonitor};
use force_reflection::{
    ApproachBrake, BackwardConfig, CycleInput, ForwardConfig, RateMode, TeleopCycle,
};
use kinematics::{Joints, Puma560, StewartPlatform};
use nalgebra::{Isometry3, Vector6};
use runtime::board::BoardReader;
use runtime::machine::{ActionError, ActionResult, Ctx};

fsm_macros::machine!("fsm/teleop.fsm");

pub use teleop::{Event, Machine, State};

type C<'a> = Ctx<'a, Event, ()>;

/// Limits and settings of the controller.
#[derive(Debug, Clone)]
pub struct TeleopConfig {
    pub forward: ForwardConfig,
    pub backward: BackwardConfig,
    pub rate: RateMode,
    pub brake: ApproachBrake,
    /// Approach speed before braking (m/s).
    pub approach_speed: f64,
    /// Wrist force above which the slave is held (N).
    pub force_limit: f64,
    /// Cycles without a new sample before a device counts as silent.
    pub silence_cycles: u32,
    pub puma: Puma560,
    pub master: StewartPlatform,
    pub period_s: f64,
}

impl Default for TeleopConfig {
    fn default() -> Self {
        TeleopConfig {
            forward: ForwardConfig::default(),
            backward: BackwardConfig::default(),
            rate: RateMode::default(),
            brake: ApproachBrake {
                lead_time_s: 2.0,
                creep_speed: 0.005,
                margin_sigmas: 2.0,
            },
            approach_speed: 0.05,
            force_limit: 120.0,
            silence_cycles: 3,
            puma: Puma560::nominal(),
            master: StewartPlatform::default(),
            period_s: 1e-3,
        }
    }
}

/// What the teleop controller asks of the view controller (thesis 3.4.3):
/// the master's buttons become camera requests while the view controller
/// is connected ([`TeleopActions::with_view`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ViewRequest {
    /// Deadman + trigger + re-index pressed: take the master to steer the
    /// camera, from this master pose (master base frame).
    MoveCamera(Isometry3<f64>),
    /// The master's pose, sampled while the view controller has it.
    SampleTick(Isometry3<f64>),
    /// Deadman + trigger: show the other viewpoint.
    SwitchCamera,
    /// Trigger or re-index let go (or the deadman): give the master back.
    Release,
}

/// The way to the view controller (its mailbox in the rig).
pub trait ViewPort: Send {
    fn request(&mut self, request: ViewRequest);
}

/// One sample of the run, for the report.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Sample {
    pub t: f64,
    /// Slave tool height (m) and commanded height.
    pub z: f64,
    pub z_command: f64,
    /// Wrist force magnitude (N) and reflected force at the master (N).
    pub force: f64,
    pub reflected: f64,
}

/// What the actions record while the machine runs.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct TeleopLog {
    pub faults: Vec<String>,
    pub cycles: u64,
    pub held_cycles: u64,
    pub link_events: u64,
    pub peak_force: f64,
    pub peak_reflected: f64,
    pub samples: Vec<Sample>,
    /// Keep one sample every this many cycles (0: none).
    pub sample_every: u64,
}

/// The teleop controller's actions over any [`RigIo`].
pub struct TeleopActions<IO: RigIo> {
    pub io: IO,
    pub config: TeleopConfig,
    pub log: TeleopLog,
    /// The wrench displayed at the master by the last teleop cycle (master
    /// axes), for experiments that trace it.
    pub last_reflected: Option<Vector6<f64>>,
    cycle: Option<TeleopCycle>,
    hold: Option<Joints>,
    buttons: Buttons,
    silence: [SilenceMonitor; 3],
    /// The wrist sensor repeating itself (stuck, its counter still running).
    stuck: StuckMonitor,
    link_silent: bool,
    rate_origin: Option<Isometry3<f64>>,
    rate_pose: Option<Isometry3<f64>>,
    last_command_z: Option<f64>,
    view: Option<Box<dyn ViewPort>>,
    /// The tracker's distance-to-contact estimate (impact control brakes on it).
    contact: Option<BoardReader<ContactEstimate>>,
    /// Cycles between two master samples to the view controller.
    view_sample_every: u64,
    /// The view controller has the master (between Release-Master and the next Reindex).
    camera_moving: bool,
}

impl<IO: RigIo> TeleopActions<IO> {
    pub fn new(io: IO, config: TeleopConfig) -> Self {
        TeleopActions {
            io,
            config,
            log: TeleopLog {
                sample_every: 10,
                ..TeleopLog::default()
            },
            last_reflected: None,
            cycle: None,
            hold: None,
            buttons: Buttons::default(),
            silence: [SilenceMonitor::default(); 3],
            stuck: StuckMonitor::default(),
            link_silent: false,
            rate_origin: None,
            rate_pose: None,
            last_command_z: None,
            view: None,
            contact: None,
            view_sample_every: 40,
            camera_moving: false,
        }
    }

    /// Hand camera requests to the view controller through `view`, the
    /// master sampled every `sample_every` cycles while it steers the
    /// camera. The view controller's answer (Camera-Move-Requested,
    /// Camera-Move-Released, posted back) moves this machine in and out of
    /// Camera-Move; without a view the buttons raise those events here.
    pub fn with_view(mut self, view: Box<dyn ViewPort>, sample_every: u64) -> Self {
        self.view = Some(view);
        self.view_sample_every = sample_every.max(1);
        self
    }

    /// Brake the impact approach on the distance to contact published on
    /// `contact` (by the tracker, or the world's stand-in for one); without
    /// it the approach does not brake on proximity.
    pub fn with_contact(mut self, contact: BoardReader<ContactEstimate>) -> Self {
        self.contact = Some(contact);
        self
    }

    /// The master handle's pose (master base frame) from its legs now.
    fn master_pose(&mut self, legs: &nalgebra::Vector6<f64>) -> Isometry3<f64> {
        let guess = self
            .cycle
            .as_ref()
            .map_or_else(|| self.config.master.home(), |c| c.master_pose());
        match self.config.master.forward(legs, &guess) {
            Ok(fk) if fk.converged => fk.pose,
            _ => guess,
        }
    }

    fn ask_view(&mut self, request: ViewRequest) {
        if let Some(v) = self.view.as_mut() {
            v.request(request);
        }
    }

    /// An action failure: the detail goes to the log, the machine gets the
    /// static message (and raises its Exception event).
    fn err(&mut self, what: &'static str, e: impl std::fmt::Display) -> ActionError {
        self.log
            .faults
            .push(format!("{:.3} s: {what}: {e}", self.io.time()));
        ActionError::new(what)
    }

    fn input(&mut self) -> Result<CycleInput, drivers::DeviceError> {
        let m = self.io.master().read()?;
        let s = self.io.slave().read()?;
        let w = self.io.sensor().read()?;
        Ok(CycleInput {
            legs: m.legs,
            joints: s.joints,
            wrench: w.wrench(),
        })
    }

    fn sample(&mut self, z_command: f64, reflected: f64) {
        let every = self.log.sample_every;
        if every == 0 || !self.log.cycles.is_multiple_of(every) {
            return;
        }
        let Ok(s) = self.io.slave().read() else {
            return;
        };
        let Ok(w) = self.io.sensor().read() else {
            return;
        };
        let z = self.config.puma.forward(&s.joints).translation.z;
        self.log.samples.push(Sample {
            t: self.io.time(),
            z,
            z_command,
            force: w.force.norm(),
            reflected,
        });
    }

    /// Run the position-force cycle with the slave command shaped by `shape`.
    fn teleop_cycle(
        &mut self,
        shape: impl FnOnce(&mut Self, Isometry3<f64>) -> Isometry3<f64>,
    ) -> ActionResult {
        let input = self
            .input()
            .map_err(|e| self.err("device read failed", e))?;
        let cycle = self
            .cycle
            .as_mut()
            .ok_or(ActionError::new("no teleop cycle engaged"))?;
        let stepped = cycle.step(&input);
        let out = stepped.map_err(|e| self.err("teleop cycle failed", e))?;
        let command = shape(self, out.slave_command);
        let joints = if command == out.slave_command {
            Ok(out.joint_command)
        } else {
            self.config.puma.inverse_nearest(&command, &input.joints)
        };
        let joints = joints.map_err(|e| self.err("no inverse kinematics for the command", e))?;
        let sent = self.io.slave().command_joints(&joints);
        sent.map_err(|e| self.err("slave command refused", e))?;
        let sent = self.io.master().command_efforts(&out.efforts);
        sent.map_err(|e| self.err("master command refused", e))?;
        self.last_reflected = Some(out.reflected);
        let reflected = out.reflected.fixed_rows::<3>(0).norm();
        self.log.peak_reflected = self.log.peak_reflected.max(reflected);
        self.last_command_z = Some(command.translation.z);
        self.sample(command.translation.z, reflected);
        Ok(())
    }
}

impl<IO: RigIo> teleop::Actions for TeleopActions<IO> {
    type Payload = ();

    fn zero_efforts(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        // Before the devices answer the command is simply not yet sent.
        let _ = self.io.master().command_efforts(&Vector6::zeros());
        Ok(())
    }

    fn exchange_frames(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        self.log.cycles += 1;
        let events = self.io.exchange();
        self.log.link_events += events.len() as u64;
        self.link_silent = events.iter().any(|e| matches!(e, LinkEvent::Silent { .. }));
        let seqs = [
            self.io.master().read().ok().map(|r| r.stamp.seq),
            self.io.slave().read().ok().map(|r| r.stamp.seq),
            self.io.sensor().read().ok().map(|r| r.stamp.seq),
        ];
        for (m, s) in self.silence.iter_mut().zip(seqs) {
            m.observe(s);
        }
        let wrench = self.io.sensor().read().ok();
        self.stuck.observe(wrench.as_ref());
        Ok(())
    }

    fn wait_for_devices(&mut self, ctx: &mut C<'_>) -> ActionResult {
        if self.input().is_ok() {
            ctx.raise(Event::DevicesReady);
        }
        Ok(())
    }

    fn engage_cycle(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        let input = self
            .input()
            .map_err(|e| self.err("device read failed", e))?;
        let c = &self.config;
        let cycle = TeleopCycle::new(
            c.forward,
            c.backward,
            c.master.clone(),
            c.puma.clone(),
            &input.legs,
            &input.joints,
        )
        .map_err(|e| self.err("cannot engage the teleop cycle", e))?;
        self.cycle = Some(cycle);
        self.hold = Some(input.joints);
        Ok(())
    }

    fn check_safety(&mut self, ctx: &mut C<'_>) -> ActionResult {
        let limit = self.config.silence_cycles;
        if self.link_silent || self.silence.iter().any(|m| m.silent_cycles >= limit) {
            ctx.raise(Event::DeviceSilent);
            return Ok(());
        }
        if self.stuck.stuck() {
            ctx.raise(Event::DeviceFault);
            return Ok(());
        }
        if let Ok(w) = self.io.sensor().read() {
            let f = w.force.norm();
            self.log.peak_force = self.log.peak_force.max(f);
            if f > self.config.force_limit {
                ctx.raise(Event::ForceLimit);
                return Ok(());
            }
        }
        if let Ok(s) = self.io.slave().read()
            && self.config.puma.limits.check(&s.joints).is_err()
        {
            ctx.raise(Event::JointLimit);
        }
        Ok(())
    }

    fn check_buttons(&mut self, ctx: &mut C<'_>) -> ActionResult {
        let Ok(m) = self.io.master().read() else {
            return Ok(());
        };
        let (was, now) = (self.buttons, m.buttons);
        self.buttons = now;
        let camera = |b: drivers::Buttons| b.trigger && b.reindex;
        let connected = self.view.is_some();
        if self.camera_moving && self.log.cycles.is_multiple_of(self.view_sample_every) {
            let pose = self.master_pose(&m.legs);
            self.ask_view(ViewRequest::SampleTick(pose));
        }
        if was.deadman && !now.deadman {
            if self.camera_moving {
                self.ask_view(ViewRequest::Release);
            }
            ctx.raise(Event::DeadmanReleased);
        } else if !was.deadman && now.deadman {
            ctx.raise(Event::DeadmanPressed);
        } else if now.deadman && camera(now) && !camera(was) {
            if connected {
                let pose = self.master_pose(&m.legs);
                self.ask_view(ViewRequest::MoveCamera(pose));
            } else {
                ctx.raise(Event::CameraMoveRequested);
            }
        } else if camera(was) && !camera(now) {
            if connected {
                self.ask_view(ViewRequest::Release);
            } else {
                ctx.raise(Event::CameraMoveReleased);
            }
        } else if now.deadman && now.trigger && !now.reindex && !was.trigger {
            self.ask_view(ViewRequest::SwitchCamera);
        }
        Ok(())
    }

    fn hold_slave(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        let hold = match self.hold {
            Some(q) => q,
            None => {
                let Ok(s) = self.io.slave().read() else {
                    return Ok(());
                };
                self.hold = Some(s.joints);
                s.joints
            }
        };
        self.log.held_cycles += 1;
        let _ = self.io.slave().command_joints(&hold);
        let _ = self.io.master().command_efforts(&Vector6::zeros());
        Ok(())
    }

    fn reindex(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        let input = self
            .input()
            .map_err(|e| self.err("device read failed", e))?;
        if let Some(c) = self.cycle.as_mut() {
            // The master's forward kinematics at its current legs first.
            let _ = c.step(&input);
            c.reindex(&input.joints);
        }
        self.hold = None;
        self.rate_origin = None;
        self.rate_pose = None;
        self.camera_moving = false;
        Ok(())
    }

    fn position_force_cycle(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        self.teleop_cycle(|_, command| command)
    }

    fn rate_force_cycle(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        let period = self.config.period_s;
        self.teleop_cycle(|me, _position_command| {
            let master = me
                .cycle
                .as_ref()
                .map_or_else(Isometry3::identity, |c| c.master_pose());
            let origin = *me.rate_origin.get_or_insert(master);
            let pose = match me.rate_pose {
                Some(p) => p,
                None => me
                    .io
                    .slave()
                    .read()
                    .map(|s| me.config.puma.forward(&s.joints))
                    .unwrap_or_else(|_| Isometry3::identity()),
            };
            let (v, w) = me.config.rate.velocity(&master, &origin);
            let next = RateMode::integrate(&pose, &v, &w, period);
            me.rate_pose = Some(next);
            next
        })
    }

    fn impact_cycle(&mut self, ctx: &mut C<'_>) -> ActionResult {
        let period = self.config.period_s;
        let estimate = self.contact.as_ref().and_then(|c| c.get());
        let mut reached = false;
        let result = self.teleop_cycle(|me, mut command| {
            if let (Some((distance, sigma)), Some(prev_z)) = (estimate, me.last_command_z) {
                let limit = me
                    .config
                    .brake
                    .speed_limit(me.config.approach_speed, distance, sigma);
                let lowest = prev_z - limit * period;
                if command.translation.z < lowest {
                    command.translation.z = lowest;
                }
                reached = distance <= me.config.brake.margin_sigmas * sigma;
            }
            command
        });
        if reached {
            ctx.raise(Event::ContactReached);
        }
        result
    }

    fn release_master(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        // The master steers the view: no forces, the slave holds where it is.
        self.hold = None;
        self.camera_moving = true;
        let _ = self.io.master().command_efforts(&Vector6::zeros());
        Ok(())
    }

    fn record_fault(&mut self, ctx: &mut C<'_>) -> ActionResult {
        let what = ctx.event().map_or("unknown", |e| e.name());
        self.log
            .faults
            .push(format!("{:.3} s: {what}", self.io.time()));
        Ok(())
    }

    fn clear_faults(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        self.silence = [SilenceMonitor::default(); 3];
        self.stuck = StuckMonitor::default();
        self.link_silent = false;
        self.cycle = None;
        Ok(())
    }
}
