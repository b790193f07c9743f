//! The force-reflection signal paths of the teleoperation controller (thesis
//! sections 3.2, 3.3.1, 5.5): pure functions and small filter types over
//! nalgebra, stepped once per 1 kHz cycle; no state-machine code.
//!
//! - [`filters`]: biquads, first-order sections and the Butterworth band-stop,
//!   each with `step` and an analytic `frequency_response`.
//! - [`forward`]: master pose -> low-pass -> alignment -> scale -> re-index -> slave command.
//! - [`alignment`]: rotation about the vertical plus the camera's `R^-1(phi, 0, 0)`.
//! - [`rate`]: rate-force mode (displacement -> velocity, dead band, saturation).
//! - [`backward`]: slave wrench -> notch -> ratio split -> master axes -> actuator efforts.
//! - [`cycle`]: one whole 1 kHz cycle of the numerical work.
//! - [`impact`]: the minimum-expected-cost approach and the approach brake.

pub mod alignment;
pub mod backward;
pub mod cycle;
pub mod filters;
pub mod forward;
pub mod impact;
pub mod rate;

pub use alignment::Alignment;
pub use backward::{BackwardConfig, BackwardPath, ReflectionChannel, master_efforts};
pub use cycle::{CycleError, CycleInput, CycleOutput, TeleopCycle};
pub use filters::{BandStopDesign, Biquad, Cascade, DesignError, Filter};
pub use forward::{ForwardConfig, ForwardPath, PoseFilter, PoseMap};
pub use impact::{ApproachBrake, MecController, MecProblem, MecTrajectory, mec_trajectory};
pub use rate::{RateMode, RateShape};
