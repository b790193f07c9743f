//! Replaying a supervisor's recorded trace through fsm-lang's reference
//! interpreter, as it streams in: each dispatch chain of the recording (an
//! input and the exception or next events its actions raised) is fed to
//! the interpreter with a behaviour that makes the same actions raise the
//! same events, and the interpreter's records must match the recorded
//! ones: event, states, actions run and outcome. The generated machine and
//! the interpreter share one model, so a mismatch is a dispatcher or
//! runtime bug, not a difference of opinion.

use fsm_lang::interp::{Behaviour, Interpreter};
use fsm_lang::model::{ActionId, Machine};
use runtime::TraceRecord;

/// The first difference found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Divergence {
    pub t_ns: u64,
    pub recorded: String,
    pub replayed: String,
}

/// One process's replay.
pub struct Replay<'m> {
    machine: &'m Machine,
    interp: Interpreter<'m>,
    /// Records compared so far.
    pub compared: u64,
    pub divergence: Option<Divergence>,
    started: bool,
}

/// A record as the comparison sees it.
fn shape(
    event: Option<&str>,
    from: Option<&str>,
    to: &str,
    actions: &[String],
    outcome: &str,
) -> String {
    // A panicking action is the runtime's exception: the interpreter
    // raised it from the same action.
    let outcome = if outcome == "panic" {
        "exception"
    } else {
        outcome
    };
    format!(
        "{} {} -> {} [{}] {outcome}",
        event.unwrap_or("-"),
        from.unwrap_or("-"),
        to,
        actions.join(", ")
    )
}

impl<'m> Replay<'m> {
    pub fn new(machine: &'m Machine) -> Self {
        Replay {
            machine,
            interp: Interpreter::new(machine, Behaviour::default()),
            compared: 0,
            divergence: None,
            started: false,
        }
    }

    fn action(&self, name: &str) -> Option<ActionId> {
        let key = fsm_lang::model::fold(name);
        (0..self.machine.actions.len() as u32)
            .map(ActionId)
            .find(|&a| self.machine.action(a).name.key == key)
            .filter(|&a| self.machine.builtin(a).is_none())
    }

    /// What the actions of `chain` (one input and its follow-ups) did.
    fn behaviour(&self, chain: &[TraceRecord]) -> Behaviour {
        let mut b = Behaviour::default();
        for (i, r) in chain.iter().enumerate() {
            let follow = chain.get(i + 1).and_then(|n| n.event.as_deref());
            let Some(event) = follow.and_then(|e| self.machine.find_event(e)) else {
                continue;
            };
            // The raiser stopped its list (an exception), so it ran last; a
            // next event is set by the last user action that ran.
            let by = r.actions.iter().rev().find_map(|a| self.action(a));
            if let Some(action) = by {
                if r.raised.is_some() || r.outcome == "panic" {
                    b.raise.push((action, event));
                } else {
                    b.next.push((action, event));
                }
            }
        }
        b
    }

    /// Feed the next records of this process (whole dispatch chains, in order).
    pub fn feed(&mut self, records: &[TraceRecord]) {
        let mut i = 0;
        while i < records.len() && self.divergence.is_none() {
            let end = i + 1 + records[i + 1..].iter().take_while(|r| r.chain > 0).count();
            let chain = &records[i..end];
            i = end;
            let b = self.behaviour(chain);
            self.interp.set_behaviour(&b);
            let replayed = match chain[0].event.as_deref() {
                None => {
                    self.started = true;
                    self.interp.start()
                }
                Some(name) => match self.machine.find_event(name) {
                    Some(e) => self.interp.dispatch(e),
                    None => {
                        self.diverge(&chain[0], format!("no event `{name}` in the dialog"));
                        return;
                    }
                },
            };
            for (k, r) in chain.iter().enumerate() {
                let actions: Vec<String> = r.actions.iter().map(|a| a.to_string()).collect();
                let want = shape(
                    r.event.as_deref(),
                    r.from.as_deref(),
                    &r.to,
                    &actions,
                    &r.outcome,
                );
                let got = replayed.get(k).map_or("nothing".to_string(), |x| {
                    shape(
                        x.event.as_deref(),
                        x.from.as_deref(),
                        &x.to,
                        &x.actions,
                        &x.outcome,
                    )
                });
                self.compared += 1;
                if got != want {
                    self.diverge(r, got);
                    return;
                }
            }
        }
    }

    fn diverge(&mut self, r: &TraceRecord, replayed: String) {
        let actions: Vec<String> = r.actions.iter().map(|a| a.to_string()).collect();
        self.divergence = Some(Divergence {
            t_ns: r.t,
            recorded: shape(
                r.event.as_deref(),
                r.from.as_deref(),
                &r.to,
                &actions,
                &r.outcome,
            ),
            replayed,
        });
    }
}

/// The dialog of a process of the rig, compiled by fsm-lang (the same
/// file `machine!` compiled into the process).
pub fn dialog(process: &str) -> Result<Machine, String> {
    let (file, text) =
        crate::dialogs::of(process).ok_or_else(|| format!("no dialog for process `{process}`"))?;
    fsm_lang::compile(file, text)
        .machine
        .ok_or_else(|| format!("{file} does not compile"))
}
