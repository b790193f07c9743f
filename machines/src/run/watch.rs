//! A supervisor whose current state others can read while it runs.
//!
//! The runtime owns a process's machine; the progress display and the web
//! viewer want each supervisor's state now. [`Watched`] wraps any
//! [`StateMachine`] and publishes its active state on a board after every
//! dispatch: the machine, its trace and its behaviour are unchanged.

use runtime::board::{BoardReader, BoardWriter, board};
use runtime::machine::{Dispatched, StateMachine, Trace};

/// `M` with its state on a board.
pub struct Watched<M: StateMachine> {
    inner: M,
    state: BoardWriter<M::State>,
}

impl<M: StateMachine> Watched<M> {
    /// Wrap `machine`; the reader shows its state (the initial one until started).
    pub fn new(machine: M) -> (Self, BoardReader<M::State>) {
        let (state, reader) = board(machine.state());
        (
            Watched {
                inner: machine,
                state,
            },
            reader,
        )
    }

    fn publish(&mut self) {
        let now = self.inner.state();
        self.state.publish(now);
    }
}

impl<M: StateMachine> StateMachine for Watched<M> {
    type State = M::State;
    type Event = M::Event;
    type Payload = M::Payload;

    const NAME: &'static str = M::NAME;

    fn start<T: Trace>(&mut self, payload: &Self::Payload, trace: &mut T) -> Dispatched {
        let d = self.inner.start(payload, trace);
        self.publish();
        d
    }

    fn dispatch<T: Trace>(
        &mut self,
        event: Self::Event,
        payload: &Self::Payload,
        trace: &mut T,
    ) -> Dispatched {
        let d = self.inner.dispatch(event, payload, trace);
        self.publish();
        d
    }

    fn state(&self) -> Self::State {
        self.inner.state()
    }

    fn is_terminated(&self) -> bool {
        self.inner.is_terminated()
    }

    fn exception_event() -> Option<Self::Event> {
        M::exception_event()
    }

    fn event_by_name(name: &str) -> Option<Self::Event> {
        M::event_by_name(name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::view::{Event, Machine, RecordedLink, ViewActions, ViewConfig, ViewInput};
    use nalgebra::Point3;
    use view::viewpoint::{ViewPair, Viewpoint};

    #[test]
    fn the_board_follows_the_machine() {
        let views = ViewPair::new(
            Viewpoint::new(Point3::origin(), 0.0, 1.0),
            Viewpoint::new(Point3::origin(), 1.0, 1.0),
        );
        let actions = ViewActions::new(RecordedLink::default(), views, ViewConfig::default())
            .expect("default config");
        let (mut m, state) = Watched::new(Machine::new(actions));
        m.start(&ViewInput::Nothing, &mut ());
        assert_eq!(state.get().to_string(), m.state().to_string());
        let before = state.version();
        m.dispatch(Event::ToggleMapping, &ViewInput::Nothing, &mut ());
        assert!(state.version() > before);
        assert_eq!(state.get(), m.state());
        assert_ne!(state.get().to_string(), "Showing-Fine");
    }
}
