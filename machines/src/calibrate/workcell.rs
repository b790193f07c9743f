//! What the calibration supervisor commands: the arm, the cameras and the
//! operator, behind one trait, implemented by the simulated workcell.
//!
//! The supervisor only asks; the workcell answers with the events of
//! `calibrate.fsm` (`Arm-In-Place` after a move, `Tips-Clicked` after the
//! operator has clicked the tip in every image), which the driver feeds back
//! to the machine. The simulated workcell
//! ([`calibration::sim_workcell::SimWorkcell`]) answers at once.

use calibration::GrayImage;
use calibration::procedure::VisitPoint;
use calibration::sim_workcell::SimWorkcell;

/// A camera of the workcell as the camera file names it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CameraInfo {
    pub name: String,
    pub width: u32,
    pub height: u32,
}

/// The arm, the cameras and the operator.
pub trait Workcell {
    fn cameras(&self) -> Vec<CameraInfo>;
    /// The point set the arm visits, as its controller reports the tool
    /// poses there, with the robot's covariances.
    fn visit_points(&self) -> Vec<VisitPoint>;
    /// Move the arm to point `point`; the reply is `Arm-In-Place`.
    fn move_to(&mut self, point: usize) -> Result<(), String>;
    /// The operator clicks the tool's tip in every camera's image (`None`
    /// where it cannot be seen); the reply is `Tips-Clicked`.
    fn click_tips(&mut self) -> Vec<Option<[f64; 2]>>;
    /// Every camera's image of the arm where it is now (`None` for a camera
    /// that gave no frame).
    fn capture(&mut self) -> Vec<Option<GrayImage>>;
}

impl Workcell for SimWorkcell {
    fn cameras(&self) -> Vec<CameraInfo> {
        SimWorkcell::cameras(self)
            .into_iter()
            .map(|(name, width, height)| CameraInfo {
                name,
                width,
                height,
            })
            .collect()
    }

    fn visit_points(&self) -> Vec<VisitPoint> {
        SimWorkcell::visit_points(self)
    }

    fn move_to(&mut self, point: usize) -> Result<(), String> {
        SimWorkcell::move_to(self, point)
    }

    fn click_tips(&mut self) -> Vec<Option<[f64; 2]>> {
        SimWorkcell::click_tips(self)
    }

    fn capture(&mut self) -> Vec<Option<GrayImage>> {
        SimWorkcell::capture(self)
    }
}
