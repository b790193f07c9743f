//! Errors of the kinematics functions.

use std::fmt;

/// Why a kinematics computation could not give an answer.
#[derive(Debug, Clone, PartialEq)]
pub enum KinematicsError {
    /// The target pose is out of the arm's reach (`what` says which test failed).
    Unreachable { what: &'static str, value: f64 },
    /// A joint value lies outside its limit.
    JointLimit {
        joint: usize,
        value: f64,
        min: f64,
        max: f64,
    },
    /// An input held NaN or infinity.
    NotFinite { what: &'static str },
    /// The table does not have the Puma structure the closed-form solution needs.
    NotPumaStructure { link: usize, what: &'static str },
    /// A matrix that had to be inverted was singular (e.g. the Stewart Jacobian).
    Singular { what: &'static str },
    /// Wrong number of joints for the table.
    JointCount { expected: usize, got: usize },
}

impl fmt::Display for KinematicsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Unreachable { what, value } => write!(f, "pose unreachable: {what} ({value})"),
            Self::JointLimit {
                joint,
                value,
                min,
                max,
            } => write!(
                f,
                "joint {} at {value} outside its limit [{min}, {max}]",
                joint + 1
            ),
            Self::NotFinite { what } => write!(f, "{what} is not finite"),
            Self::NotPumaStructure { link, what } => {
                write!(f, "link {} lacks the puma structure: {what}", link + 1)
            }
            Self::Singular { what } => write!(f, "singular matrix: {what}"),
            Self::JointCount { expected, got } => {
                write!(f, "expected {expected} joint values, got {got}")
            }
        }
    }
}

impl std::error::Error for KinematicsError {}
