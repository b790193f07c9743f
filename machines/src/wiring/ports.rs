//! The supervisors' links to each other, as mailbox addresses.
//!
//! Teleop and view talk both ways, so one of them is started before the
//! other's address exists: [`Late`] is an address filled in once the
//! receiver runs (mail sent before that is dropped and counted). When the
//! receiver runs on another host, the address is its remote mailbox there
//! ([`Late::set_elsewhere`]); the sender does not change.

use crate::teleop::supervisor::{Event as TeleopEvent, ViewPort, ViewRequest};
use crate::view::{Event as ViewEvent, TeleopLink, TeleopMessage, ViewInput};
use runtime::Address;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, OnceLock};

/// Posts to a process on another host (its error says why it failed).
pub type Elsewhere<E, P> = Box<dyn Fn(E, P) -> Result<(), String> + Send + Sync>;

enum Target<E, P> {
    Here(Address<E, P>),
    Elsewhere(Elsewhere<E, P>),
}

/// An address set after the process it names has started.
pub struct Late<E, P> {
    address: Arc<OnceLock<Target<E, P>>>,
    /// Mail that found no address or a refusing mailbox.
    pub lost: Arc<AtomicU64>,
}

impl<E, P> Clone for Late<E, P> {
    fn clone(&self) -> Self {
        Late {
            address: self.address.clone(),
            lost: self.lost.clone(),
        }
    }
}

impl<E, P> Default for Late<E, P> {
    fn default() -> Self {
        Late {
            address: Arc::new(OnceLock::new()),
            lost: Arc::new(AtomicU64::new(0)),
        }
    }
}

impl<E, P> Late<E, P> {
    /// Fill in the address (once; later calls are ignored).
    pub fn set(&self, address: Address<E, P>) {
        let _ = self.address.set(Target::Here(address));
    }

    /// Fill in a process on another host (once; later calls are ignored).
    pub fn set_elsewhere(&self, post: Elsewhere<E, P>) {
        let _ = self.address.set(Target::Elsewhere(post));
    }

    /// Post `event` when the address is known.
    pub fn post(&self, event: E, payload: P) {
        let sent = match self.address.get() {
            Some(Target::Here(a)) => a.post(event, payload).is_ok(),
            Some(Target::Elsewhere(post)) => post(event, payload).is_ok(),
            None => false,
        };
        if !sent {
            self.lost.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// Mail lost so far.
    pub fn lost(&self) -> u64 {
        self.lost.load(Ordering::Relaxed)
    }
}

/// Teleop's requests as `view.fsm` events.
pub struct ToView(pub Late<ViewEvent, ViewInput>);

impl ViewPort for ToView {
    fn request(&mut self, request: ViewRequest) {
        let (event, input) = match request {
            ViewRequest::MoveCamera(m) => (ViewEvent::MoveCamera, ViewInput::Master(m)),
            ViewRequest::SampleTick(m) => (ViewEvent::SampleTick, ViewInput::Master(m)),
            ViewRequest::SwitchCamera => (ViewEvent::SwitchCamera, ViewInput::Nothing),
            ViewRequest::Release => (ViewEvent::Release, ViewInput::Nothing),
        };
        self.0.post(event, input);
    }
}

/// The view controller's hand-over messages as `teleop.fsm` events: the
/// master is released into Camera-Move, and returned out of it.
pub struct ToTeleop(pub Late<TeleopEvent, ()>);

impl TeleopLink for ToTeleop {
    fn send(&mut self, message: TeleopMessage) {
        let event = match message {
            TeleopMessage::ReleaseMaster => TeleopEvent::CameraMoveRequested,
            TeleopMessage::ReturnMaster => TeleopEvent::CameraMoveReleased,
        };
        self.0.post(event, ());
    }
}
