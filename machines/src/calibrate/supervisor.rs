//! The calibration supervisor: `fsm/calibrate.fsm` compiled by `machine!`,
//! and its actions, thin glue between the machine, a [`Workcell`] and
//! [`calibration::procedure::Procedure`] (Figure 4.9).
//!
//! Actions command the workcell (move the arm, ask the operator to click,
//! grab images) and queue its replies (`Arm-In-Place`, `Tips-Clicked`) in
//! an outbox; [`run`] feeds them back to the machine one by one until it
//! settles in `Calibrated` or `Failed`. Decisions come back as events: the
//! procedure's step that ends the manual phase raises
//! `Manual-Points-Placed`, an under-determined bootstrap `Need-More-Points`,
//! the last point of a round `Round-Complete`, and the stability judgement
//! sets `Stable`, `Unstable` or `Rounds-Exhausted`. A failed step records its
//! reason and raises `Exception`: the machine stops in `Failed`.

use super::workcell::{CameraInfo, Workcell};
use calibration::procedure::{
    BootstrapError, Measurement, Procedure, ProcedureConfig, ProcedureResult, RoundReport,
    RoundVerdict,
};
use runtime::machine::{ActionError, ActionResult, Ctx, StateMachine, Trace};
use std::collections::VecDeque;
use std::path::PathBuf;
use vision::camera::{CameraEntry, CameraFile};

fsm_macros::machine!("fsm/calibrate.fsm");

pub use calibrate::{Event, Machine, State};

type C<'a> = Ctx<'a, Event, ()>;

/// What the supervisor shows as it goes (one per round, the bootstrap is
/// round 0), and how it ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Progress {
    Round(RoundReport),
    /// The camera file was written.
    Written(PathBuf),
    Failed(String),
}

/// What the actions recorded.
#[derive(Clone, Debug, Default)]
pub struct CalibrateLog {
    /// Failures, oldest first (`Record-Failure`, `Record-Abort`).
    pub failures: Vec<String>,
    /// Tip measurements of every round: accepted, gated out, not found.
    pub measurements: [usize; 3],
    /// The camera file, once written.
    pub written: Option<PathBuf>,
}

/// The calibration supervisor's actions.
pub struct CalibrateActions {
    workcell: Box<dyn Workcell>,
    config: ProcedureConfig,
    cameras: Vec<CameraInfo>,
    procedure: Option<Procedure>,
    /// The workcell's replies, oldest first.
    outbox: VecDeque<Event>,
    /// The point the arm was last sent to.
    at: Option<usize>,
    /// The next point of the round.
    next_point: usize,
    clicks: Vec<Option<[f64; 2]>>,
    images: Vec<Option<calibration::GrayImage>>,
    out: PathBuf,
    progress: Box<dyn FnMut(&Progress)>,
    pub log: CalibrateLog,
    pending_failure: Option<String>,
}

impl CalibrateActions {
    /// Actions over `workcell` that write the camera file `out` and show
    /// `progress`.
    pub fn new(
        workcell: Box<dyn Workcell>,
        config: ProcedureConfig,
        out: PathBuf,
        progress: Box<dyn FnMut(&Progress)>,
    ) -> Self {
        CalibrateActions {
            workcell,
            config,
            cameras: Vec::new(),
            procedure: None,
            outbox: VecDeque::new(),
            at: None,
            next_point: 0,
            clicks: Vec::new(),
            images: Vec::new(),
            out,
            progress,
            log: CalibrateLog::default(),
            pending_failure: None,
        }
    }

    /// The supervisor machine over these actions.
    pub fn machine(self) -> Machine<CalibrateActions> {
        Machine::new(self)
    }

    /// The procedure's outcome so far (after the bootstrap).
    pub fn result(&self) -> Option<ProcedureResult> {
        self.procedure.as_ref()?.result()
    }

    pub fn cameras(&self) -> &[CameraInfo] {
        &self.cameras
    }

    /// The next queued workcell reply.
    pub fn take_reply(&mut self) -> Option<Event> {
        self.outbox.pop_front()
    }

    /// Record why the step failed; the machine raises `Exception`.
    fn fail(&mut self, message: impl Into<String>) -> ActionResult {
        self.pending_failure = Some(message.into());
        Err(ActionError::new("calibration step failed"))
    }

    fn procedure(&mut self) -> Result<&mut Procedure, ActionError> {
        match self.procedure {
            Some(ref mut p) => Ok(p),
            None => {
                self.pending_failure = Some("the procedure was not prepared".into());
                Err(ActionError::new("calibration step failed"))
            }
        }
    }

    fn move_arm(&mut self, point: usize) -> ActionResult {
        match self.workcell.move_to(point) {
            Ok(()) => {
                self.at = Some(point);
                self.outbox.push_back(Event::ArmInPlace);
                Ok(())
            }
            Err(e) => self.fail(format!("the arm cannot reach point {point}: {e}")),
        }
    }

    fn camera_file(&self) -> Option<CameraFile> {
        let cal = self.procedure.as_ref()?.calibration()?;
        let camera = cal
            .bundle
            .cameras
            .iter()
            .zip(&cal.bundle.camera_covariances)
            .zip(&self.cameras)
            .map(|((c, cov), info)| {
                CameraEntry::new(
                    info.name.clone(),
                    info.width,
                    info.height,
                    &vision::Camera::from_params(c),
                )
                .with_covariance(cov)
            })
            .collect();
        Some(CameraFile { camera })
    }
}

impl calibrate::Actions for CalibrateActions {
    type Payload = ();

    fn prepare_procedure(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        self.cameras = self.workcell.cameras();
        match Procedure::new(
            self.config.clone(),
            self.cameras.len(),
            self.workcell.visit_points(),
        ) {
            Ok(p) => {
                self.procedure = Some(p);
                Ok(())
            }
            Err(e) => self.fail(format!("cannot start the calibration: {e}")),
        }
    }

    /// Send the arm to the next manual point, or raise
    /// `Manual-Points-Placed` when enough are placed.
    fn request_manual_point(&mut self, ctx: &mut C<'_>) -> ActionResult {
        match self.procedure()?.manual_target() {
            Some(point) => self.move_arm(point),
            None => {
                ctx.raise(Event::ManualPointsPlaced);
                Ok(())
            }
        }
    }

    fn request_tip_clicks(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        self.clicks = self.workcell.click_tips();
        self.outbox.push_back(Event::TipsClicked);
        Ok(())
    }

    fn store_manual_point(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        let Some(point) = self.at else {
            return self.fail("tips clicked before the arm was placed");
        };
        let clicks = std::mem::take(&mut self.clicks);
        self.procedure()?.record_click(point, &clicks);
        Ok(())
    }

    fn bootstrap_calibration(&mut self, ctx: &mut C<'_>) -> ActionResult {
        match self.procedure()?.bootstrap() {
            Ok(_) => Ok(()),
            Err(BootstrapError::NeedMorePoints(_)) => {
                ctx.raise(Event::NeedMorePoints);
                Ok(())
            }
            Err(BootstrapError::Failed(e)) => {
                self.fail(format!("bootstrap from the manual points: {e}"))
            }
        }
    }

    fn show_progress(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        if let Some(r) = self.procedure()?.rounds().last().cloned() {
            (self.progress)(&Progress::Round(r));
        }
        Ok(())
    }

    fn begin_round(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        self.procedure()?.begin_round();
        self.next_point = 0;
        Ok(())
    }

    /// Send the arm to the round's next point, or raise `Round-Complete`
    /// after the last.
    fn move_to_next_point(&mut self, ctx: &mut C<'_>) -> ActionResult {
        let count = self.procedure()?.points().len();
        if self.next_point >= count {
            ctx.raise(Event::RoundComplete);
            return Ok(());
        }
        let point = self.next_point;
        self.next_point += 1;
        self.move_arm(point)
    }

    fn capture_images(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        self.images = self.workcell.capture();
        Ok(())
    }

    fn locate_tips(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        let Some(point) = self.at else {
            return self.fail("images taken before the arm was placed");
        };
        let images = std::mem::take(&mut self.images);
        let cameras = self.procedure()?.camera_count();
        for camera in 0..cameras {
            let image = images.get(camera).and_then(Option::as_ref);
            let m = self.procedure()?.measure(point, camera, image);
            let k = match m {
                Measurement::Accepted => 0,
                Measurement::GatedOut => 1,
                Measurement::NotFound => 2,
            };
            self.log.measurements[k] += 1;
        }
        Ok(())
    }

    fn recalibrate(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        let round = self.procedure()?.round();
        match self.procedure()?.finish_round() {
            Ok(_) => Ok(()),
            Err(e) => self.fail(format!("round {round}: {e}")),
        }
    }

    fn judge_stability(&mut self, ctx: &mut C<'_>) -> ActionResult {
        let event = match self.procedure()?.verdict() {
            Some(RoundVerdict::Stable) => Event::Stable,
            Some(RoundVerdict::RoundsExhausted) => Event::RoundsExhausted,
            Some(RoundVerdict::Unstable) => Event::Unstable,
            None => return self.fail("no round has been judged"),
        };
        ctx.set_next(event);
        Ok(())
    }

    fn write_camera_file(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        let Some(file) = self.camera_file() else {
            return self.fail("no calibration to write");
        };
        if let Some(parent) = self.out.parent().filter(|p| !p.as_os_str().is_empty())
            && let Err(e) = std::fs::create_dir_all(parent)
        {
            return self.fail(format!("cannot create {}: {e}", parent.display()));
        }
        match file.save(&self.out) {
            Ok(()) => {
                self.log.written = Some(self.out.clone());
                Ok(())
            }
            Err(e) => self.fail(format!("cannot write the camera file: {e}")),
        }
    }

    fn report_result(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        if let Some(path) = self.log.written.clone() {
            (self.progress)(&Progress::Written(path));
        }
        Ok(())
    }

    fn record_failure(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        let message = self
            .pending_failure
            .take()
            .unwrap_or_else(|| "a calibration step failed".into());
        self.log.failures.push(message);
        Ok(())
    }

    fn record_abort(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        self.log.failures.push("aborted by the operator".into());
        Ok(())
    }

    fn report_failure(&mut self, _ctx: &mut C<'_>) -> ActionResult {
        let message = self.log.failures.last().cloned().unwrap_or_default();
        (self.progress)(&Progress::Failed(message));
        Ok(())
    }
}

/// How a supervised run ended.
#[derive(Clone, Debug)]
pub enum Outcome {
    Calibrated(Box<ProcedureResult>),
    Failed(String),
}

/// Start `machine`, send `Start`, and feed it the workcell's replies until
/// none is left (the machine then sits in `Calibrated` or `Failed`). Every
/// step goes to `trace`. At most `max_events` replies are fed (a guard
/// against a workcell that never lets the procedure finish).
pub fn run<T: Trace>(
    machine: &mut Machine<CalibrateActions>,
    trace: &mut T,
    max_events: usize,
) -> Outcome {
    machine.start(&(), trace);
    machine.dispatch(Event::Start, &(), trace);
    let mut fed = 0;
    while let Some(event) = machine.actions_mut().take_reply() {
        if fed >= max_events {
            machine.dispatch(Event::Abort, &(), trace);
            break;
        }
        fed += 1;
        machine.dispatch(event, &(), trace);
    }
    match machine.state() {
        State::Calibrated => match machine.actions().result() {
            Some(r) => Outcome::Calibrated(Box::new(r)),
            None => Outcome::Failed("calibrated without a result".into()),
        },
        State::Failed => Outcome::Failed(
            machine
                .actions()
                .log
                .failures
                .last()
                .cloned()
                .unwrap_or_else(|| "the calibration failed".into()),
        ),
        other => Outcome::Failed(format!(
            "the calibration stopped in state {other} with nothing left to do"
        )),
    }
}
