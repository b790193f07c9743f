//! A test-only builder of [`Machine`]s by name, so the interpreter and the
//! diagrams can be unit-tested without the front end.
//!
//! States must be declared parent before child, in depth-first source order
//! (the order the front end assigns ids in). Events and actions are created on
//! first mention, so their ids follow first appearance as in the model.

use crate::model::{
    Action, ActionId, Builtin, Event, EventId, Machine, Name, Row, State, StateId, Target,
};
use crate::span::Span;

pub(crate) struct Builder {
    machine: Machine,
    /// Next states named before they were declared: (state, row's event or
    /// `None` for `$other`, target name), resolved by [`Builder::resolve`].
    fixups: Vec<(StateId, Option<EventId>, String)>,
}

impl Builder {
    pub(crate) fn new() -> Self {
        Builder {
            machine: Machine {
                options: Vec::new(),
                states: Vec::new(),
                events: Vec::new(),
                actions: Vec::new(),
                initial: StateId(0),
                defaults: None,
            },
            fixups: Vec::new(),
        }
    }

    fn id(&self, name: &str) -> StateId {
        self.machine
            .find_state(name)
            .unwrap_or_else(|| panic!("builder: state {name} not declared"))
    }

    /// Declare a state under `parent` (`None` for top level).
    pub(crate) fn state(&mut self, name: &str, parent: Option<&str>) -> &mut Self {
        let id = StateId(self.machine.states.len() as u32);
        let parent = parent.map(|p| self.id(p));
        let depth = parent.map_or(0, |p| self.machine.state(p).depth + 1);
        if let Some(p) = parent {
            self.machine.states[p.index()].children.push(id);
        }
        self.machine.states.push(State {
            name: Name::new(name),
            span: Span::default(),
            parent,
            children: Vec::new(),
            superstates: Vec::new(),
            depth,
            rows: Vec::new(),
            other: None,
            entry: Vec::new(),
            exit: Vec::new(),
        });
        self
    }

    /// Declare the top-level `Defaults` state.
    pub(crate) fn defaults(&mut self, name: &str) -> &mut Self {
        self.state(name, None);
        self.machine.defaults = Some(self.id(name));
        self
    }

    fn event(&mut self, name: &str) -> EventId {
        if let Some(e) = self.machine.find_event(name) {
            return e;
        }
        self.machine.events.push(Event {
            name: Name::new(name),
            span: Span::default(),
        });
        EventId(self.machine.events.len() as u32 - 1)
    }

    fn actions(&mut self, names: &[&str]) -> Vec<ActionId> {
        names.iter().map(|n| self.action(n)).collect()
    }

    fn action(&mut self, name: &str) -> ActionId {
        let key = crate::model::fold(name);
        if let Some(i) = self.machine.actions.iter().position(|a| a.name.key == key) {
            return ActionId(i as u32);
        }
        self.machine.actions.push(Action {
            name: Name::new(name),
            builtin: Builtin::from_key(&key),
            span: Span::default(),
        });
        ActionId(self.machine.actions.len() as u32 - 1)
    }

    fn make_row(
        &mut self,
        state: &str,
        event: Option<EventId>,
        next: Option<&str>,
        actions: &[&str],
    ) -> Row {
        if let Some(n) = next {
            self.fixups.push((self.id(state), event, n.to_string()));
        }
        // `$other` names no single event (the model's `EventId::OTHER`).
        let event = event.unwrap_or(EventId(u32::MAX));
        Row {
            target: Target::Stay,
            event,
            actions: self.actions(actions),
            span: Span::default(),
            defined_in: self.id(state),
        }
    }

    /// `(--) event -> next` in `state` (`None`: blank next state). A later row
    /// for the same event replaces the earlier one.
    pub(crate) fn row(
        &mut self,
        state: &str,
        event: &str,
        next: Option<&str>,
        actions: &[&str],
    ) -> &mut Self {
        let event = self.event(event);
        let id = self.id(state);
        self.fixups.retain(|f| (f.0, f.1) != (id, Some(event)));
        let row = self.make_row(state, Some(event), next, actions);
        let rows = &mut self.machine.states[id.index()].rows;
        rows.retain(|r| r.event != event);
        rows.push(row);
        self
    }

    /// `(--) $other -> next` in `state`.
    pub(crate) fn other(&mut self, state: &str, next: Option<&str>, actions: &[&str]) -> &mut Self {
        let id = self.id(state);
        self.fixups.retain(|f| (f.0, f.1) != (id, None));
        let row = self.make_row(state, None, next, actions);
        self.machine.states[id.index()].other = Some(row);
        self
    }

    pub(crate) fn entry(&mut self, state: &str, actions: &[&str]) -> &mut Self {
        let actions = self.actions(actions);
        let id = self.id(state);
        self.machine.states[id.index()].entry = actions;
        self
    }

    pub(crate) fn exit(&mut self, state: &str, actions: &[&str]) -> &mut Self {
        let actions = self.actions(actions);
        let id = self.id(state);
        self.machine.states[id.index()].exit = actions;
        self
    }

    /// `state: <sup>`: copy `sup`'s rows (and `$other`, `$entry`, `$exit`
    /// when `state` has none) that `state` does not define, redirecting rows
    /// whose next state is `sup` to `state`. Call after both have their rows.
    pub(crate) fn inherit(&mut self, state: &str, sup: &str) -> &mut Self {
        self.resolve();
        let (id, sup_id) = (self.id(state), self.id(sup));
        let sup_state = self.machine.state(sup_id).clone();
        let redirect = |mut row: Row| {
            if row.target == Target::State(sup_id) {
                row.target = Target::State(id);
            }
            row
        };
        let s = &mut self.machine.states[id.index()];
        s.superstates.push(sup_id);
        for row in sup_state.rows {
            if !s.rows.iter().any(|r| r.event == row.event) {
                s.rows.push(redirect(row));
            }
        }
        if s.other.is_none() {
            s.other = sup_state.other.map(redirect);
        }
        if s.entry.is_empty() {
            s.entry = sup_state.entry;
        }
        if s.exit.is_empty() {
            s.exit = sup_state.exit;
        }
        self
    }

    /// Point rows at next states declared after them.
    fn resolve(&mut self) {
        for (state, event, name) in std::mem::take(&mut self.fixups) {
            let target = Target::State(self.id(&name));
            let s = &mut self.machine.states[state.index()];
            let row = match event {
                Some(e) => s.rows.iter_mut().find(|r| r.event == e),
                None => s.other.as_mut(),
            };
            if let Some(row) = row {
                row.target = target;
            }
        }
    }

    pub(crate) fn build(&mut self) -> Machine {
        self.resolve();
        self.machine.clone()
    }
}
