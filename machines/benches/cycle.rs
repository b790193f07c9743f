//! One full 1 kHz control cycle of the teleop supervisor: one `Tick`
//! dispatched to the `teleop.fsm` machine in Position-Force, which runs
//! Exchange-Frames (sync and commands encoded, the devices' frames decoded
//! and checked by the link), Check-Safety, Check-Buttons and
//! Position-Force-Cycle (Stewart forward kinematics warm-started, pose filter,
//! alignment, Puma inverse kinematics, wrench rotation, six notch channels,
//! master efforts through the Jacobian transpose).
//!
//! - `teleop_tick/{fd,classic}`: the controller's share alone. The devices
//!   are a node that answers every sync with frames precomputed from a moving
//!   master (1 Hz, 10 mm and 0.1 rad) and a varying wrench, so the kinematics
//!   and filters do real work each cycle and no physics is timed.
//! - `teleop_tick_with_sim_rig/fd`: the same tick over the simulated rig on
//!   the virtual bus, physics included (what one cycle of `rig` costs).

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use drivers::can::map::{self, Buttons, Layout, Message};
use drivers::can::{CanBus, CanFrame, CanLink, LinkEvent, VirtualBus, VirtualNode};
use drivers::sim::{MasterArm, OperatorScript, RigConfig};
use machines::teleop::io::RigIo;
use machines::teleop::supervisor::{Event, Machine, State, TeleopActions, TeleopConfig};
use machines::world::devices::SimCanRig;
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use runtime::machine::StateMachine;

/// Cycles of precomputed device frames (one period of the master's motion).
const CYCLES: usize = 1000;

/// The controller's link and a node that plays the devices' frames back.
struct FrameDevices {
    link: CanLink<VirtualNode>,
    bus: VirtualBus,
    devices: VirtualNode,
    frames: Vec<Vec<CanFrame>>,
    k: usize,
    time: f64,
}

impl FrameDevices {
    fn new(layout: Layout) -> Self {
        let rig = RigConfig::default();
        let platform = rig.master.clone();
        let leg_mid = MasterArm::at_home(rig.master.clone()).legs();
        let joints = rig.slave_start;
        let frames = (0..CYCLES)
            .map(|k| {
                let phase = 2.0 * std::f64::consts::PI * k as f64 / CYCLES as f64;
                let pose = platform.home()
                    * Isometry3::from_parts(
                        Vector3::new(0.01 * phase.sin(), 0.005 * phase.cos(), 0.01 * phase.sin())
                            .into(),
                        UnitQuaternion::from_euler_angles(
                            0.1 * phase.sin(),
                            0.0,
                            0.05 * phase.cos(),
                        ),
                    );
                let ext = platform.leg_lengths(&pose) - leg_mid;
                let msgs = [
                    Message::MasterReading {
                        legs: [ext[0], ext[1], ext[2], ext[3], ext[4], ext[5]],
                        buttons: Buttons {
                            deadman: true,
                            trigger: false,
                            reindex: false,
                        },
                        seq: (k & 0x3F) as u8,
                    },
                    Message::SlaveFeedback {
                        joints: [
                            joints[0], joints[1], joints[2], joints[3], joints[4], joints[5],
                        ],
                        fault: false,
                    },
                    Message::Wrench {
                        force: [0.5, -0.3, -5.0 * (40.0 * phase).sin()],
                        torque: [0.01, 0.02, 0.0],
                        seq: k as u8,
                        saturated: false,
                    },
                ];
                msgs.iter()
                    .flat_map(|m| map::encode(m, layout).expect("in range"))
                    .collect()
            })
            .collect();
        let bus = VirtualBus::new(1);
        let link = CanLink::single(bus.attach(), layout, leg_mid);
        let devices = bus.attach();
        FrameDevices {
            link,
            bus,
            devices,
            frames,
            k: 0,
            time: 0.0,
        }
    }
}

impl RigIo for FrameDevices {
    fn exchange(&mut self) -> Vec<LinkEvent> {
        let _ = self.link.begin_cycle();
        // The devices take the sync and the commands off the bus and answer.
        while let Ok(Some(_)) = self.devices.try_recv() {}
        self.time += 1e-3;
        self.bus.advance_to(self.time);
        for f in &self.frames[self.k % CYCLES] {
            let _ = self.devices.send(f);
        }
        self.k += 1;
        self.link.receive(self.time)
    }
    fn time(&self) -> f64 {
        self.time
    }
    machines::rig_devices_on_link!(link);
}

/// A started machine ticked into Position-Force.
fn engaged<IO: RigIo>(io: IO) -> Machine<TeleopActions<IO>> {
    let rig = RigConfig::default();
    let config = TeleopConfig {
        puma: rig.puma,
        master: rig.master,
        ..TeleopConfig::default()
    };
    let mut machine = Machine::new(TeleopActions::new(io, config));
    machine.actions_mut().log.sample_every = 0;
    machine.start(&(), &mut ());
    for _ in 0..100 {
        machine.dispatch(Event::Tick, &(), &mut ());
    }
    assert_eq!(machine.state(), State::PositionForce, "engaged");
    machine
}

fn tick<IO: RigIo>(machine: &mut Machine<TeleopActions<IO>>) {
    let d = machine.dispatch(black_box(Event::Tick), &(), &mut ());
    black_box(d);
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("teleop_tick");
    for (name, layout) in [("fd", Layout::Fd), ("classic", Layout::Classic)] {
        let mut machine = engaged(FrameDevices::new(layout));
        group.bench_function(name, |b| b.iter(|| tick(&mut machine)));
        let faults = &machine.actions().log.faults;
        assert!(faults.is_empty(), "{faults:?}");
        assert_eq!(machine.state(), State::PositionForce);
    }
    group.finish();

    let mut group = c.benchmark_group("teleop_tick_with_sim_rig");
    let rig = RigConfig {
        operator: OperatorScript::Tapping {
            height: 0.005,
            depth: 0.006,
            period_s: 1.0,
            dip_s: 0.5,
            taps: usize::MAX,
        },
        ..RigConfig::default()
    };
    let mut machine = engaged(SimCanRig::new(rig, Layout::Fd));
    group.bench_function("fd", |b| b.iter(|| tick(&mut machine)));
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
