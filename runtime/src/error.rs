//! What can go wrong when talking to a process: every failure is a value.

use std::sync::Arc;
use std::time::Duration;

/// Why a `post`, `send` or request was not answered by the machine.
///
/// A full mailbox, a stopped or faulted process and a timeout are all values:
/// no call in this crate hangs past its timeout or panics on them.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SendError {
    /// The mailbox was at capacity; the event was not queued.
    #[error("mailbox of process `{process}` is full")]
    Full { process: Arc<str> },
    /// The process has stopped (shutdown, or its machine terminated).
    #[error("process `{process}` has stopped")]
    Stopped { process: Arc<str> },
    /// The process is in its fault state.
    #[error("process `{process}` has faulted")]
    Faulted { process: Arc<str> },
    /// No reply came within the timeout (wall time for threads, virtual time
    /// for the deterministic scheduler).
    #[error("process `{process}` did not reply within {after:?}")]
    Timeout { process: Arc<str>, after: Duration },
    /// The machine has no row for the event in its current state.
    #[error("process `{process}` cannot handle event `{event}` in state `{state}`")]
    Unhandled {
        process: Arc<str>,
        event: String,
        state: String,
    },
    /// The machine handled the event but ran neither `Reply-Ok` nor `Reply-Error`.
    #[error("process `{process}` handled `{event}` without replying")]
    NoReply { process: Arc<str>, event: String },
    /// A blocking `send` on a process driven by the deterministic scheduler:
    /// use `Sim::send` or `Address::request` there.
    #[error(
        "process `{process}` runs on the deterministic scheduler: blocking send would never return; use Sim::send or Address::request"
    )]
    WouldBlock { process: Arc<str> },
}

impl SendError {
    /// The process the error is about.
    pub fn process(&self) -> &str {
        match self {
            SendError::Full { process }
            | SendError::Stopped { process }
            | SendError::Faulted { process }
            | SendError::Timeout { process, .. }
            | SendError::Unhandled { process, .. }
            | SendError::NoReply { process, .. }
            | SendError::WouldBlock { process } => process,
        }
    }
}
