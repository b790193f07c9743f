//! Graphviz DOT and Mermaid export of a machine: composite states as clusters /
//! nested states; `Defaults` and superstates drawn so a reader sees them.
//!
//! (Stub: being written.)

use crate::model::Machine;

/// The machine as a Graphviz `digraph`.
pub fn dot(machine: &Machine) -> String {
    let _ = machine;
    String::new()
}

/// The machine as a Mermaid `stateDiagram-v2`.
pub fn mermaid(machine: &Machine) -> String {
    let _ = machine;
    String::new()
}
