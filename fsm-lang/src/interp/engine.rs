//! The stepping interpreter: one [`Interpreter`] per running machine.

use super::{Behaviour, Outcome, TraceRecord};
use crate::model::{ActionId, Builtin, EventId, Machine, StateId, Target};
use crate::semantics::{
    self, MAX_CHAINED_DISPATCHES, MAX_RETURN_MOVES, NO_RETURN_EVENT, RUNAWAY_EVENTS,
    RUNAWAY_RETURN, STACK_DEPTH, STACK_OVERFLOW, STACK_UNDERFLOW, TransitionPath,
};

/// A running machine. Create it, [`start`](Interpreter::start) it, then
/// [`dispatch`](Interpreter::dispatch) external events one at a time.
#[derive(Clone, Debug)]
pub struct Interpreter<'m> {
    machine: &'m Machine,
    /// Per action: the exception event it raises (`--raise`).
    raises: Vec<Option<EventId>>,
    /// Per action: the next event it sets (`--next`).
    nexts: Vec<Option<EventId>>,
    leaf: StateId,
    stack: Vec<StateId>,
    started: bool,
    terminated: bool,
}

/// What one dispatch has done so far.
#[derive(Debug)]
struct Dispatch {
    /// The leaf active when the event was dispatched: what `Dialog-Call` pushes.
    call_leaf: StateId,
    actions: Vec<ActionId>,
    /// The first exception raised wins.
    exception: Option<EventId>,
    /// The last next event set wins.
    next: Option<EventId>,
    terminate: bool,
    error: Option<String>,
    /// The leaf popped by the last `Dialog-Return` not yet moved to.
    pending_return: Option<StateId>,
}

impl Dispatch {
    fn new(call_leaf: StateId) -> Self {
        Dispatch {
            call_leaf,
            actions: Vec::new(),
            exception: None,
            next: None,
            terminate: false,
            error: None,
            pending_return: None,
        }
    }

    fn raise(&mut self, event: EventId) {
        self.exception.get_or_insert(event);
    }

    fn fail(&mut self, message: String) {
        self.error.get_or_insert(message);
    }

    /// The event to dispatch next: an exception replaces a next event.
    fn follow_up(&self) -> Option<EventId> {
        self.exception.or(self.next)
    }
}

/// How an action list ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ListEnd {
    Completed,
    /// An exception or an error cut it short.
    Stopped,
}

impl<'m> Interpreter<'m> {
    /// A machine in its initial state, not yet started (no `$entry` has run).
    pub fn new(machine: &'m Machine, behaviour: Behaviour) -> Self {
        let per_action = |pairs: &[(ActionId, EventId)]| {
            let mut table = vec![None; machine.actions.len()];
            // Later pairs win, as a later command-line flag overrides.
            // Built-ins do only what the language says.
            for &(action, event) in pairs {
                if action.index() < table.len()
                    && event.index() < machine.events.len()
                    && machine.builtin(action).is_none()
                {
                    table[action.index()] = Some(event);
                }
            }
            table
        };
        let leaf = if machine.initial.index() < machine.states.len() {
            machine.initial_leaf(machine.initial)
        } else {
            machine.initial
        };
        Interpreter {
            machine,
            raises: per_action(&behaviour.raise),
            nexts: per_action(&behaviour.next),
            leaf,
            stack: Vec::new(),
            started: false,
            terminated: false,
        }
    }

    /// Change what the simulated actions do from the next dispatch on (a
    /// replay of a recorded trace gives each dispatch its own behaviour).
    pub fn set_behaviour(&mut self, behaviour: &Behaviour) {
        let fresh = Interpreter::new(self.machine, behaviour.clone());
        self.raises = fresh.raises;
        self.nexts = fresh.nexts;
    }

    /// The active leaf (before [`start`](Self::start): the initial leaf).
    pub fn active_leaf(&self) -> StateId {
        self.leaf
    }

    /// True after `Terminate-The-Program` has ended the machine.
    pub fn is_terminated(&self) -> bool {
        self.terminated
    }

    /// The `Dialog-Call` stack, bottom first.
    pub fn stack(&self) -> &[StateId] {
        &self.stack
    }

    /// Enter the initial state and descend through initial children, running
    /// `$entry` actions: the `init` record, then a record for every next or
    /// exception event those actions chained. Empty if already started.
    pub fn start(&mut self) -> Vec<TraceRecord> {
        if self.started {
            return Vec::new();
        }
        self.started = true;
        let m = self.machine;
        if m.states.is_empty() || m.initial.index() >= m.states.len() {
            self.terminated = true;
            return vec![TraceRecord {
                event: None,
                from: None,
                to: String::new(),
                actions: Vec::new(),
                outcome: Outcome::Error.as_str().to_string(),
                raised: None,
                message: Some("the machine has no states".to_string()),
            }];
        }
        let mut d = Dispatch::new(self.leaf);
        self.run_path(&mut d, &semantics::start_path(m));
        self.run_pending_returns(&mut d);
        let record = TraceRecord {
            event: None,
            from: None,
            to: self.leaf_name(),
            actions: self.action_names(&d.actions),
            outcome: Outcome::Init.as_str().to_string(),
            raised: d.exception.map(|e| self.event_name(e)),
            message: d.error.clone(),
        };
        let mut records = vec![record];
        self.finish(&d, 1, &mut records);
        records
    }

    /// Dispatch one external event: its record, then one per next or
    /// exception event it chained. Starts the machine first if needed (the
    /// start's records come first).
    pub fn dispatch(&mut self, event: EventId) -> Vec<TraceRecord> {
        let mut records = self.start();
        if self.terminated {
            records.push(self.refused(event, "the machine has terminated".to_string()));
            return records;
        }
        if event.index() >= self.machine.events.len() {
            records.push(self.refused(event, format!("no event with id {}", event.0)));
            return records;
        }
        let d = self.dispatch_one(event, &mut records);
        self.finish(&d, 1, &mut records);
        records
    }

    /// Chain the follow-up events of `d` (the `count`-th dispatch of this chain).
    fn finish(&mut self, d: &Dispatch, mut count: usize, records: &mut Vec<TraceRecord>) {
        if d.terminate {
            self.terminated = true;
        }
        if d.error.is_some() || self.terminated {
            return;
        }
        let mut pending = d.follow_up();
        while let Some(event) = pending {
            if count >= MAX_CHAINED_DISPATCHES {
                records.push(self.refused(event, RUNAWAY_EVENTS.to_string()));
                return;
            }
            count += 1;
            let d = self.dispatch_one(event, records);
            if d.terminate {
                self.terminated = true;
            }
            if d.error.is_some() || self.terminated {
                return;
            }
            pending = d.follow_up();
        }
    }

    /// An `error` record for an event that was not run.
    fn refused(&self, event: EventId, message: String) -> TraceRecord {
        TraceRecord {
            event: Some(self.event_name(event)),
            from: Some(self.leaf_name()),
            to: self.leaf_name(),
            actions: Vec::new(),
            outcome: Outcome::Error.as_str().to_string(),
            raised: None,
            message: Some(message),
        }
    }

    /// Look `event` up, run its row, push its record.
    fn dispatch_one(&mut self, event: EventId, records: &mut Vec<TraceRecord>) -> Dispatch {
        let m = self.machine;
        let from = self.leaf_name();
        let mut d = Dispatch::new(self.leaf);
        let Some(found) = semantics::lookup(m, self.leaf, event) else {
            records.push(TraceRecord {
                event: Some(self.event_name(event)),
                from: Some(from),
                to: self.leaf_name(),
                actions: Vec::new(),
                outcome: Outcome::Unhandled.as_str().to_string(),
                raised: None,
                message: None,
            });
            return d;
        };
        let mut moved = false;
        // Row actions first; an exception or error here means no state change.
        if self.run_list(&mut d, &found.row.actions) == ListEnd::Completed
            && let Target::State(target) = found.row.target
        {
            let path = semantics::transition_path(m, found.source, self.leaf, target);
            self.run_path(&mut d, &path);
            moved = true;
        }
        moved |= self.run_pending_returns(&mut d);
        let outcome = if d.error.is_some() {
            Outcome::Error
        } else if d.terminate {
            Outcome::Terminated
        } else if d.exception.is_some() {
            Outcome::Exception
        } else if moved {
            Outcome::Transition
        } else {
            Outcome::Internal
        };
        records.push(TraceRecord {
            event: Some(self.event_name(event)),
            from: Some(from),
            to: self.leaf_name(),
            actions: self.action_names(&d.actions),
            outcome: outcome.as_str().to_string(),
            raised: match outcome {
                Outcome::Exception => d.exception.map(|e| self.event_name(e)),
                _ => None,
            },
            message: d.error.clone(),
        });
        d
    }

    /// Run the `$exit` lists, move to the new leaf, run the `$entry` lists.
    fn run_path(&mut self, d: &mut Dispatch, path: &TransitionPath) {
        let m = self.machine;
        for &state in &path.exits {
            self.run_list(d, &m.state(state).exit);
        }
        if let Some(leaf) = path.leaf() {
            self.leaf = leaf;
        }
        for &state in &path.entries {
            self.run_list(d, &m.state(state).entry);
        }
    }

    /// Perform the moves `Dialog-Return` asked for; true if any happened. A
    /// `Dialog-Return` run by the move's own `$exit`/`$entry` actions pops
    /// again and moves again (bounded by the stack depth).
    fn run_pending_returns(&mut self, d: &mut Dispatch) -> bool {
        let mut moves = 0;
        while let Some(popped) = d.pending_return.take() {
            // `$entry` lists that call and `$exit` lists that return could
            // otherwise move back and forth for ever.
            if moves == MAX_RETURN_MOVES {
                d.fail(RUNAWAY_RETURN.to_string());
                break;
            }
            let path = semantics::return_path(self.machine, self.leaf, popped);
            self.run_path(d, &path);
            self.leaf = popped;
            moves += 1;
        }
        moves > 0
    }

    /// Run an action list until an action raises an exception or fails.
    fn run_list(&mut self, d: &mut Dispatch, actions: &[ActionId]) -> ListEnd {
        for &action in actions {
            d.actions.push(action);
            if self.run_action(d, action) == ListEnd::Stopped {
                return ListEnd::Stopped;
            }
        }
        ListEnd::Completed
    }

    /// One action: its built-in effect, then its `--raise` / `--next` behaviour.
    fn run_action(&mut self, d: &mut Dispatch, action: ActionId) -> ListEnd {
        let m = self.machine;
        match m.builtin(action) {
            Some(Builtin::DialogCall) => {
                if self.stack.len() >= STACK_DEPTH {
                    d.fail(STACK_OVERFLOW.to_string());
                    return ListEnd::Stopped;
                }
                self.stack.push(d.call_leaf);
            }
            Some(Builtin::DialogReturn) => {
                let Some(return_event) = m.find_event("Return") else {
                    d.fail(NO_RETURN_EVENT.to_string());
                    return ListEnd::Stopped;
                };
                let Some(popped) = self.stack.pop() else {
                    d.fail(STACK_UNDERFLOW.to_string());
                    return ListEnd::Stopped;
                };
                d.pending_return = Some(popped);
                d.raise(return_event);
                return ListEnd::Stopped;
            }
            Some(Builtin::TerminateTheProgram) => d.terminate = true,
            Some(Builtin::ReplyOk | Builtin::ReplyError | Builtin::ReceiveEvent) | None => {}
        }
        if let Some(Some(event)) = self.raises.get(action.index()) {
            d.raise(*event);
            return ListEnd::Stopped;
        }
        if let Some(Some(event)) = self.nexts.get(action.index()) {
            d.next = Some(*event);
        }
        ListEnd::Completed
    }

    fn leaf_name(&self) -> String {
        self.machine
            .states
            .get(self.leaf.index())
            .map_or_else(String::new, |s| s.name.text.to_string())
    }

    fn event_name(&self, event: EventId) -> String {
        self.machine
            .events
            .get(event.index())
            .map_or_else(|| format!("#{}", event.0), |e| e.name.text.to_string())
    }

    fn action_names(&self, actions: &[ActionId]) -> Vec<String> {
        actions
            .iter()
            .map(|&a| self.machine.action(a).name.text.to_string())
            .collect()
    }
}
