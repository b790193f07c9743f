//! The model operator: `fsm/operator.fsm` on its own sample-rate timer.
//! Each `Look` reads what the view controller displays (the display board)
//! and moves the hand that holds the master (the hand board), pressing the
//! master's buttons.
//!
//! Before the task, the operator takes one look around ([`Glance`]): it
//! switches the viewpoint (deadman + trigger), then moves the camera
//! (deadman + trigger + re-index, the hand moved sideways) and gives the
//! master back, so the camera path of the view controller is used in every
//! run. The task then starts from where the master was given back.

use crate::view::ViewFrame;
use crate::world::io::HandInput;
use crate::world::operator::HandMapping;
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use runtime::board::{BoardReader, BoardWriter};
use runtime::machine::{ActionResult, Ctx};
use view::model_operator::{ModelOperator, OperatorCommand, Phase};

fsm_macros::machine!("fsm/operator.fsm");

pub use self::operator::{Event, Machine, State};

/// The look around before the task (times in s from the first look).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Glance {
    /// Trigger pressed and let go: switch the viewpoint.
    pub switch: (f64, f64),
    /// Trigger and re-index held: the view controller has the master.
    pub camera_move: (f64, f64),
    /// How far the hand moves while steering the camera (world axes, m).
    pub hand_move: Vector3<f64>,
    /// When the task starts.
    pub task_start: f64,
}

impl Default for Glance {
    fn default() -> Self {
        Glance {
            switch: (0.05, 0.1),
            camera_move: (0.15, 0.55),
            hand_move: Vector3::new(0.0, 0.02, 0.0),
            task_start: 0.6,
        }
    }
}

impl Glance {
    /// The hand's offset from its start and the buttons at `t`.
    fn at(&self, t: f64) -> (f64, bool, bool) {
        let within = |(a, b): (f64, f64)| t >= a && t < b;
        let (a, b) = self.camera_move;
        // The hand moves over the first three quarters of the move, then holds.
        let moved = ((t - a) / (0.75 * (b - a))).clamp(0.0, 1.0);
        let moving = within(self.camera_move);
        (moved, within(self.switch) || moving, moving)
    }
}

/// What the operator has done so far (its board).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OperatorStatus {
    /// Seconds since the first look.
    pub t: f64,
    /// The task's phase, once the task has started.
    pub phase: Option<Phase>,
    /// When the operator first judged the task done (s).
    pub done_at: Option<f64>,
    /// Tasks done so far (more than one when the task repeats).
    pub tasks_done: u32,
    pub gain: Option<f64>,
    pub noise_m: Option<f64>,
}

/// The operator's actions.
pub struct OperatorActions {
    model: ModelOperator,
    mapping: HandMapping,
    glance: Glance,
    period_s: f64,
    looks: u64,
    display: BoardReader<ViewFrame>,
    hand: BoardWriter<HandInput>,
    status: BoardWriter<OperatorStatus>,
    /// The master's offset from home where the camera move gave it back.
    shift: Vector3<f64>,
}

impl OperatorActions {
    pub fn new(
        model: ModelOperator,
        mapping: HandMapping,
        glance: Glance,
        sample_hz: f64,
        display: BoardReader<ViewFrame>,
        hand: BoardWriter<HandInput>,
        status: BoardWriter<OperatorStatus>,
    ) -> Self {
        OperatorActions {
            model,
            mapping,
            glance,
            period_s: 1.0 / sample_hz,
            looks: 0,
            display,
            hand,
            status,
            shift: Vector3::zeros(),
        }
    }

    fn glance(&mut self, t: f64) {
        let (moved, trigger, reindex) = self.glance.at(t);
        let start = self.mapping.start_hand;
        let hand = Isometry3::from_parts(
            (start.translation.vector + moved * self.glance.hand_move).into(),
            start.rotation,
        );
        let offset = self.mapping.offset_from_home(&hand);
        self.shift = offset;
        self.hand.publish(HandInput {
            offset,
            rotation: UnitQuaternion::identity(),
            deadman: true,
            trigger,
            reindex,
        });
    }

    /// Where the hand holds the master for `command`. With the deadman
    /// released the slave holds, and the hand takes the handle back to the
    /// middle of the master's workspace, as a person does between tasks.
    /// Pressing the deadman again re-indexes there, so the mapping starts
    /// afresh from where the hand means the peg to be; otherwise each
    /// re-index would leave the master further off centre, until it ran out
    /// of its travel (an hour's soak did, after 46 tasks).
    fn hand_for(&mut self, command: &OperatorCommand) -> HandInput {
        if !command.deadman {
            self.mapping.start_hand = command.hand;
            self.shift = Vector3::zeros();
            return HandInput::default();
        }
        let target = self.mapping.from_home(&command.hand);
        HandInput {
            offset: target.translation.vector + self.shift,
            rotation: target.rotation,
            deadman: true,
            trigger: false,
            reindex: false,
        }
    }

    fn task(&mut self, t: f64) {
        let shown = self.display.latest();
        let seen = |name: &str| {
            shown
                .value
                .objects
                .iter()
                .find(|o| o.name == name)
                .map(|o| o.pose)
        };
        if let (Some(peg), Some(hole)) = (seen("peg"), seen("hole")) {
            let command = self.model.step(&peg, &hole);
            let input = self.hand_for(&command);
            self.hand.publish(input);
        }
        let phase = self.model.phase();
        let old = self.status.reader().get();
        self.status.publish(OperatorStatus {
            t,
            phase: Some(phase),
            done_at: old.done_at.or((phase == Phase::Done).then_some(t)),
            tasks_done: self.model.tasks_done(),
            gain: self.model.gain(),
            noise_m: self.model.noise_estimate(),
        });
    }
}

impl operator::Actions for OperatorActions {
    type Payload = ();

    fn look_and_move(&mut self, _ctx: &mut Ctx<'_, Event, ()>) -> ActionResult {
        let t = self.looks as f64 * self.period_s;
        self.looks += 1;
        if t < self.glance.task_start {
            self.glance(t);
            self.status.publish(OperatorStatus {
                t,
                ..OperatorStatus::default()
            });
        } else {
            self.task(t);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn between_tasks_the_hand_recentres_the_master_and_the_next_press_starts_from_there() {
        let start = Isometry3::translation(0.5, 0.1, 0.2);
        let mapping = HandMapping {
            start_hand: start,
            home: Isometry3::translation(0.0, 0.0, 0.3),
            alignment: force_reflection::alignment::Alignment::direct(0.0),
            scale: 2.0,
        };
        let (_, display) = runtime::board(ViewFrame::default());
        let (hand, _) = runtime::board(HandInput::default());
        let (status, _) = runtime::board(OperatorStatus::default());
        let model = ModelOperator::new(Default::default(), 1, start);
        let mut op = OperatorActions::new(
            model,
            mapping,
            Glance::default(),
            100.0,
            display,
            hand,
            status,
        );
        let command = |x: f64, deadman| OperatorCommand {
            hand: Isometry3::translation(x, 0.1, 0.2),
            phase: Phase::Insert,
            deadman,
        };
        // Teleoperating 20 mm from the start: the master 10 mm off home.
        let held = op.hand_for(&command(0.52, true));
        assert!((held.offset.norm() - 0.01).abs() < 1e-12, "{held:?}");
        // Released: the handle goes home, the buttons up.
        assert_eq!(op.hand_for(&command(0.52, false)), HandInput::default());
        // Pressed again where the hand was: the master stays home.
        let again = op.hand_for(&command(0.52, true));
        assert!(again.offset.norm() < 1e-12, "{again:?}");
        assert!(again.deadman);
    }

    #[test]
    fn the_glance_switches_then_moves_then_lets_go() {
        let g = Glance::default();
        assert_eq!(g.at(0.0), (0.0, false, false));
        assert_eq!(g.at(0.07), (0.0, true, false), "switch");
        assert_eq!(g.at(0.12), (0.0, false, false));
        let (moved, trigger, reindex) = g.at(0.3);
        assert!(trigger && reindex && moved > 0.0 && moved < 1.0);
        assert_eq!(g.at(0.5), (1.0, true, true));
        assert_eq!(g.at(0.56), (1.0, false, false), "given back");
    }
}
