//! Graphviz DOT: leaves are rounded boxes, composite states `cluster_*`
//! subgraphs.
//!
//! Every state's node id is `s<index>`. A composite state's node is the point
//! inside its cluster that marks its initial child; edges to or from the
//! composite attach to that point and are clipped at the cluster's border
//! (`compound=true` with `lhead`/`ltail`).

use super::{inside_lines, own_edges, top_level};
use crate::model::{Machine, StateId};
use std::fmt::Write;

/// The machine as a Graphviz `digraph`.
pub fn dot(machine: &Machine) -> String {
    let mut out = String::new();
    out.push_str("digraph fsm {\n");
    out.push_str("    compound=true;\n");
    out.push_str("    rankdir=LR;\n");
    out.push_str("    node [shape=box, style=rounded, fontname=\"Helvetica\", fontsize=11];\n");
    out.push_str("    edge [fontname=\"Helvetica\", fontsize=9];\n");
    if machine.initial.index() < machine.states.len() {
        out.push_str("    start [shape=point, width=0.15, label=\"\"];\n");
        let _ = writeln!(
            out,
            "    start -> {}{};",
            id(machine.initial),
            attr_list(&clip(machine, None, machine.initial))
        );
    }
    for state in top_level(machine) {
        if Some(state) == machine.defaults {
            out.push_str("    subgraph cluster_defaults {\n");
            out.push_str("        style=dashed;\n");
            out.push_str(
                "        label=\"Defaults: searched when no active state handles an event\";\n",
            );
            emit_state(machine, state, 2, &mut out);
            out.push_str("    }\n");
        } else {
            emit_state(machine, state, 1, &mut out);
        }
    }
    for state in machine.state_ids() {
        for (target, label) in own_edges(machine, state) {
            let mut attrs = vec![format!("label=\"{}\"", escape(&label))];
            if Some(state) == machine.defaults {
                attrs.push("style=dashed".to_string());
            }
            attrs.extend(clip(machine, Some(state), target));
            let _ = writeln!(
                out,
                "    {} -> {}{};",
                id(state),
                id(target),
                attr_list(&attrs)
            );
        }
    }
    for state in machine.state_ids() {
        for &sup in &machine.state(state).superstates {
            let mut attrs = [
                "label=\"inherits\"",
                "style=dashed",
                "arrowhead=empty",
                "constraint=false",
            ]
            .map(String::from)
            .to_vec();
            attrs.extend(clip(machine, Some(state), sup));
            let _ = writeln!(
                out,
                "    {} -> {}{};",
                id(state),
                id(sup),
                attr_list(&attrs)
            );
        }
    }
    out.push_str("}\n");
    out
}

/// A leaf node, or a cluster holding the composite's point and its children.
fn emit_state(machine: &Machine, state: StateId, depth: usize, out: &mut String) {
    let pad = "    ".repeat(depth);
    let s = machine.state(state);
    let mut label = vec![escape(&s.name.text)];
    label.extend(inside_lines(machine, state).iter().map(|l| escape(l)));
    let label = label.join("\\n");
    let Some(&first) = s.children.first() else {
        let shape = if Some(state) == machine.defaults {
            ", shape=note, style=dashed"
        } else {
            ""
        };
        let _ = writeln!(out, "{pad}{} [label=\"{label}\"{shape}];", id(state));
        return;
    };
    let _ = writeln!(out, "{pad}subgraph cluster_{} {{", id(state));
    let _ = writeln!(out, "{pad}    label=\"{label}\";");
    let _ = writeln!(out, "{pad}    style=rounded;");
    let _ = writeln!(
        out,
        "{pad}    {} [shape=point, width=0.1, label=\"\"];",
        id(state)
    );
    let _ = writeln!(
        out,
        "{pad}    {} -> {}{};",
        id(state),
        id(first),
        attr_list(&clip(machine, Some(state), first))
    );
    for &child in &s.children {
        emit_state(machine, child, depth + 1, out);
    }
    let _ = writeln!(out, "{pad}}}");
}

fn id(state: StateId) -> String {
    format!("s{}", state.0)
}

/// `lhead`/`ltail` attributes so an edge to or from a composite state ends
/// at its cluster's border. Graphviz refuses clipping at a cluster that holds
/// the edge's other end, so that case is left out. `from` is `None` for the
/// start marker.
fn clip(machine: &Machine, from: Option<StateId>, to: StateId) -> Vec<String> {
    let composite = |s: StateId| !machine.state(s).is_leaf();
    let mut attrs = Vec::new();
    if let Some(f) = from
        && composite(f)
        && !machine.is_ancestor_or_self(f, to)
    {
        attrs.push(format!("ltail=cluster_{}", id(f)));
    }
    if composite(to) && from.is_none_or(|f| !machine.is_ancestor_or_self(to, f)) {
        attrs.push(format!("lhead=cluster_{}", id(to)));
    }
    attrs
}

/// ` [a, b]`, or nothing for no attributes.
fn attr_list(attrs: &[String]) -> String {
    if attrs.is_empty() {
        String::new()
    } else {
        format!(" [{}]", attrs.join(", "))
    }
}

/// Escape text for a double-quoted DOT string.
pub(super) fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '\\' => out.push_str("\\\\"),
            '"' => out.push_str("\\\""),
            '\n' => out.push_str("\\n"),
            _ => out.push(c),
        }
    }
    out
}
