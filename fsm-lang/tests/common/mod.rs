//! Helpers shared by the integration tests.

use fsm_lang::model::Machine;
use fsm_lang::span::Span;

/// The machine with every span zeroed: what must survive reformatting.
#[allow(dead_code)]
pub fn without_spans(m: &Machine) -> Machine {
    let mut m = m.clone();
    let zero = Span::default();
    for o in &mut m.options {
        o.span = zero;
    }
    for e in &mut m.events {
        e.span = zero;
    }
    for a in &mut m.actions {
        a.span = zero;
    }
    for s in &mut m.states {
        s.span = zero;
        for r in s.rows.iter_mut().chain(s.other.iter_mut()) {
            r.span = zero;
        }
    }
    m
}
