//! Mermaid `stateDiagram-v2`: composite states as nested `state X { }`
//! blocks, `[*] -->` initial arrows.
//!
//! Mermaid ids are the names with every character other than a letter, digit
//! or `_` replaced by `_` (`Tracking-State` is `Tracking_State`; a clash or a
//! Mermaid keyword gets a suffix). A leaf whose id differs from its name is
//! declared `state "Tracking-State" as Tracking_State`; a composite state is
//! shown by its id, because Mermaid mishandles named composite states.
//!
//! The blocks hold only states, initial arrows and what is written inside the
//! states (description lines on leaves, notes on composite states); every
//! transition follows at the top level, so Mermaid keeps each state in its own
//! block.

use super::{inside_lines, own_edges, top_level};
use crate::model::{Machine, StateId};
use std::collections::HashSet;
use std::fmt::Write;

/// Words Mermaid's state-diagram grammar reserves.
const KEYWORDS: &[&str] = &[
    "as",
    "class",
    "classdef",
    "direction",
    "end",
    "left",
    "note",
    "of",
    "right",
    "state",
    "statediagram",
    "style",
];

/// The machine as a Mermaid `stateDiagram-v2`.
pub fn mermaid(machine: &Machine) -> String {
    let ids = mermaid_ids(machine);
    let mut out = String::from("stateDiagram-v2\n");
    if machine.initial.index() < machine.states.len() {
        let _ = writeln!(out, "    [*] --> {}", ids[machine.initial.index()]);
    }
    for state in top_level(machine) {
        emit_state(machine, &ids, state, 1, &mut out);
    }
    for state in machine.state_ids() {
        for (target, label) in own_edges(machine, state) {
            let _ = writeln!(
                out,
                "    {} --> {} : {}",
                ids[state.index()],
                ids[target.index()],
                escape(&label)
            );
        }
    }
    if let Some(defaults) = machine.defaults {
        out.push_str("    classDef defaults stroke-dasharray: 5 5\n");
        let _ = writeln!(out, "    class {} defaults", ids[defaults.index()]);
    }
    out
}

fn emit_state(machine: &Machine, ids: &[String], state: StateId, depth: usize, out: &mut String) {
    let pad = "    ".repeat(depth);
    let s = machine.state(state);
    let id = &ids[state.index()];
    let mut notes = Vec::new();
    if Some(state) == machine.defaults {
        notes.push("Defaults: searched when no active state handles an event".to_string());
    }
    if !s.superstates.is_empty() {
        let supers: Vec<&str> = s
            .superstates
            .iter()
            .map(|&p| machine.state(p).name.text.as_str())
            .collect();
        notes.push(format!("inherits {}", supers.join(", ")));
    }
    if let Some(&first) = s.children.first() {
        let _ = writeln!(out, "{pad}state {id} {{");
        let _ = writeln!(out, "{pad}    [*] --> {}", ids[first.index()]);
        for &child in &s.children {
            emit_state(machine, ids, child, depth + 1, out);
        }
        let _ = writeln!(out, "{pad}}}");
        // A description line would turn a composite back into a leaf: notes.
        notes.extend(inside_lines(machine, state));
    } else {
        if *id == s.name.text {
            let _ = writeln!(out, "{pad}{id}");
        } else {
            let _ = writeln!(out, "{pad}state \"{}\" as {id}", escape(&s.name.text));
        }
        for line in inside_lines(machine, state) {
            let _ = writeln!(out, "{pad}{id} : {}", escape(&line));
        }
    }
    match notes.as_slice() {
        [] => {}
        [one] => {
            let _ = writeln!(out, "{pad}note right of {id} : {}", escape(one));
        }
        many => {
            let _ = writeln!(out, "{pad}note right of {id}");
            for line in many {
                let _ = writeln!(out, "{pad}    {}", escape(line));
            }
            let _ = writeln!(out, "{pad}end note");
        }
    }
}

/// One Mermaid id per state, unique, in state order.
fn mermaid_ids(machine: &Machine) -> Vec<String> {
    let mut taken = HashSet::new();
    machine
        .states
        .iter()
        .map(|s| {
            let base: String = s
                .name
                .text
                .chars()
                .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
                .collect();
            let base = if base.is_empty() || KEYWORDS.contains(&base.to_lowercase().as_str()) {
                format!("{base}_")
            } else {
                base
            };
            let mut id = base.clone();
            let mut n = 2;
            while !taken.insert(id.to_lowercase()) {
                id = format!("{base}_{n}");
                n += 1;
            }
            id
        })
        .collect()
}

/// Mermaid entity codes for the characters its parser or its HTML labels
/// would take as syntax.
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '#' => out.push_str("#35;"),
            '"' => out.push_str("#34;"),
            '<' => out.push_str("#60;"),
            '>' => out.push_str("#62;"),
            ';' => out.push_str("#59;"),
            '\n' => out.push(' '),
            _ => out.push(c),
        }
    }
    out
}
