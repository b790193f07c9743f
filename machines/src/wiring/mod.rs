//! The rig as processes and links, declared in one place.
//!
//! [`NODES`] and [`LINKS`] name every process of the rig, the devices
//! beside them, and every link between them, each with the host role that
//! owns it (teleop | vision | view | world), so one host's share can be
//! split off by role. [`build`] wires exactly these, by these names, on
//! either executor; [`mermaid`] draws them (`docs/PROCESSES.md` is its
//! output, checked by a test).
//!
//! A link is a runtime message (mail into a process's mailbox) or a board
//! (latest value, one writer): no loop carries messages between processes.
//!
//! - [`ports`]: the supervisors' links to each other as mailbox addresses;
//! - [`grabber`]: the frame grabber process (renders the cameras, posts frames);
//! - [`operator`]: the model operator process (looks at the display, moves the hand);
//! - [`world`]: the simulated world process (physics, contact, truth; answers the CAN frames);
//! - [`share`]: one host role's share: its nodes, and the links that cross hosts with their keys;
//! - [`crossings`]: where each end of a link goes: this process, or another host;
//! - [`build`]: the simulated rig's processes and links on one executor (all
//!   of them, or one host's share).

pub mod build;
pub mod crossings;
pub mod grabber;
pub mod operator;
pub mod ports;
pub mod share;
pub mod world;

pub use build::{Built, Wired, build, build_with};
pub use crossings::Crossings;

/// Which host of a deployment a node belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
pub enum Role {
    /// The teleop controller and the arms' CAN devices (a real-time node).
    Teleop,
    /// The cameras and the visual tracker.
    Vision,
    /// The view controller and its renderers.
    View,
    /// The simulated world: physics and truth, and the model operator.
    World,
}

impl Role {
    pub const ALL: [Role; 4] = [Role::Teleop, Role::Vision, Role::View, Role::World];

    pub fn name(self) -> &'static str {
        match self {
            Role::Teleop => "teleop",
            Role::Vision => "vision",
            Role::View => "view",
            Role::World => "world",
        }
    }
}

/// What a node is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A runtime process running the named `.fsm` dialog.
    Process { dialog: &'static str },
    /// Devices outside the runtime (the CAN nodes, a renderer).
    Device,
}

/// One node of the rig.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Node {
    pub name: &'static str,
    pub role: Role,
    pub kind: Kind,
    /// What it does, in a few words.
    pub does: &'static str,
}

/// How a link carries its values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Carrier {
    /// Events posted into the receiver's mailbox.
    Message(&'static [&'static str]),
    /// A board: the latest value, read when the reader wants it.
    Board(&'static str),
    /// CAN frames on a bus (virtual in simulation, SocketCAN on the rig).
    Can,
}

/// One link between two nodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Link {
    pub from: &'static str,
    pub to: &'static str,
    pub carrier: Carrier,
}

pub const TELEOP: &str = "teleop";
pub const TRACKER: &str = "tracker";
pub const VIEW: &str = "view";
pub const GRABBER: &str = "grabber";
pub const OPERATOR: &str = "operator";
pub const WORLD: &str = "world";
pub const VIEWER: &str = "viewer";

/// The boards, by name.
pub const TRUTH: &str = "truth";
pub const HAND: &str = "hand";
pub const CONTACT: &str = "contact";
pub const DISPLAY: &str = "display";

/// Every node of the rig.
pub const NODES: &[Node] = &[
    Node {
        name: TELEOP,
        role: Role::Teleop,
        kind: Kind::Process {
            dialog: "teleop.fsm",
        },
        does: "teleop controller, 1 kHz",
    },
    Node {
        name: WORLD,
        role: Role::World,
        kind: Kind::Process {
            dialog: "world.fsm",
        },
        does: "master, slave, F/T sensor on CAN, 1 kHz (simulated: physics, contact, truth)",
    },
    Node {
        name: GRABBER,
        role: Role::Vision,
        kind: Kind::Process {
            dialog: "grabber.fsm",
        },
        does: "frame grabber, 25 Hz (simulated: renders the cameras)",
    },
    Node {
        name: TRACKER,
        role: Role::Vision,
        kind: Kind::Process {
            dialog: "tracker.fsm",
        },
        does: "visual tracker",
    },
    Node {
        name: VIEW,
        role: Role::View,
        kind: Kind::Process { dialog: "view.fsm" },
        does: "virtual view controller",
    },
    Node {
        name: VIEWER,
        role: Role::View,
        kind: Kind::Device,
        does: "web viewer / geomview",
    },
    Node {
        name: OPERATOR,
        role: Role::World,
        kind: Kind::Process {
            dialog: "operator.fsm",
        },
        does: "model operator, 100 Hz (the person at the master)",
    },
];

/// Every link of the rig.
pub const LINKS: &[Link] = &[
    Link {
        from: TELEOP,
        to: WORLD,
        carrier: Carrier::Can,
    },
    Link {
        from: WORLD,
        to: GRABBER,
        carrier: Carrier::Board(TRUTH),
    },
    Link {
        from: GRABBER,
        to: TRACKER,
        carrier: Carrier::Message(&["Frame"]),
    },
    Link {
        from: TRACKER,
        to: VIEW,
        carrier: Carrier::Message(&["Pose-Update"]),
    },
    Link {
        from: TRACKER,
        to: TELEOP,
        carrier: Carrier::Board(CONTACT),
    },
    Link {
        from: TELEOP,
        to: VIEW,
        carrier: Carrier::Message(&["Move-Camera", "Sample-Tick", "Switch-Camera", "Release"]),
    },
    Link {
        from: VIEW,
        to: TELEOP,
        carrier: Carrier::Message(&["Camera-Move-Requested", "Camera-Move-Released"]),
    },
    Link {
        from: VIEW,
        to: VIEWER,
        carrier: Carrier::Board(DISPLAY),
    },
    Link {
        from: VIEW,
        to: OPERATOR,
        carrier: Carrier::Board(DISPLAY),
    },
    Link {
        from: OPERATOR,
        to: WORLD,
        carrier: Carrier::Board(HAND),
    },
];

/// The node named `name`.
pub fn node(name: &str) -> Option<&'static Node> {
    NODES.iter().find(|n| n.name == name)
}

/// The processes and links as a Mermaid flowchart: one subgraph per host
/// role, processes as boxes (with their dialog), devices as rounded boxes,
/// messages as solid arrows labelled with their events, boards as dotted
/// arrows labelled with the board's name, CAN as a thick arrow.
pub fn mermaid() -> String {
    let mut s = String::from("flowchart LR\n");
    for role in Role::ALL {
        // Subgraph ids differ from node ids (Mermaid keeps one namespace).
        s += &format!(
            "  subgraph host_{}[\"{} host\"]\n",
            role.name(),
            role.name()
        );
        for n in NODES.iter().filter(|n| n.role == role) {
            match n.kind {
                Kind::Process { dialog } => {
                    s += &format!(
                        "    {}[\"{}<br/>{}<br/><i>{}</i>\"]\n",
                        n.name, n.name, dialog, n.does
                    )
                }
                Kind::Device => {
                    s += &format!("    {}([\"{}<br/><i>{}</i>\"])\n", n.name, n.name, n.does)
                }
            }
        }
        s += "  end\n";
    }
    for l in LINKS {
        match l.carrier {
            Carrier::Message(events) => {
                s += &format!("  {} -->|\"{}\"| {}\n", l.from, events.join(", "), l.to)
            }
            Carrier::Board(board) => {
                s += &format!("  {} -.->|\"board: {}\"| {}\n", l.from, board, l.to)
            }
            Carrier::Can => s += &format!("  {} <==>|\"CAN\"| {}\n", l.from, l.to),
        }
    }
    s
}

/// `docs/PROCESSES.md`: the diagram with a short text around it.
pub fn processes_doc() -> String {
    let mut s = String::from(
        "# The rig's processes and links\n\n\
         Generated by `machines::wiring::processes_doc()` from the wiring's own\n\
         declarations (`machines/src/wiring/mod.rs`); the figures test\n\
         (`machines/tests/figures.rs`) fails when this file is stale, and\n\
         `cargo run --example figures -- --update` rewrites it.\n\n\
         Boxes are runtime processes (each runs the `.fsm` dialog named in it),\n\
         rounded boxes are devices. Solid arrows are messages (the events\n\
         posted), dotted arrows are boards (latest value), the thick arrow is\n\
         the CAN bus. Each subgraph is the share of one host role.\n\n\
         ```mermaid\n",
    );
    s += &mermaid();
    s += "```\n";
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_link_joins_declared_nodes_and_names_are_unique() {
        for l in LINKS {
            assert!(node(l.from).is_some(), "{} is not a node", l.from);
            assert!(node(l.to).is_some(), "{} is not a node", l.to);
        }
        let mut names: Vec<_> = NODES.iter().map(|n| n.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), NODES.len());
    }

    #[test]
    fn message_links_carry_events_of_the_receivers_dialog() {
        use runtime::StateMachine;
        for l in LINKS {
            let Carrier::Message(events) = l.carrier else {
                continue;
            };
            for e in events {
                let known = match l.to {
                    TELEOP => {
                        crate::teleop::supervisor::Machine::<NoTeleop>::event_by_name(e).is_some()
                    }
                    VIEW => crate::view::Machine::<NoView>::event_by_name(e).is_some(),
                    TRACKER => crate::tracker::supervisor::Machine::<
                        crate::tracker::supervisor::TrackerActions,
                    >::event_by_name(e)
                    .is_some(),
                    other => panic!("messages to {other} are not checked"),
                };
                assert!(known, "{} has no event {e}", l.to);
            }
        }
    }

    type NoTeleop = crate::teleop::supervisor::TeleopActions<crate::world::devices::DirectSimRig>;
    type NoView = crate::view::ViewActions<crate::view::RecordedLink>;
}
