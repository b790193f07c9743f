//! One host's share of the wiring: the nodes of its role, the links that
//! stay inside it, and the links that cross to another host, each with the
//! key it travels under on the `hosts` crate (boards by key, mail by the
//! receiving role and process).
//!
//! Pure: computed from [`super::NODES`] and [`super::LINKS`] alone, so the
//! deployment a role gets is checked without a network, and every host of
//! a deployment derives the same keys from the same wiring.

use super::{Carrier, LINKS, Link, NODES, Node, Role, node};

/// How a link that crosses hosts travels.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Crossing {
    /// A board exported by the writer's host under this key and imported
    /// by the reader's host.
    Board { key: String },
    /// Events mailed to a process on another host (`hosts::Host::remote`
    /// with this role and process name), carried by event name.
    Mail {
        role: &'static str,
        process: &'static str,
        events: &'static [&'static str],
    },
    /// CAN frames between the controller and the devices on another host.
    Can { key: String },
}

/// A link that leaves or enters this host.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Remote {
    pub link: &'static Link,
    /// This host writes or sends (`true`), or reads and receives.
    pub outgoing: bool,
    pub crossing: Crossing,
}

/// What one host runs and what it exchanges with the others.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Share {
    pub role: Role,
    pub nodes: Vec<&'static Node>,
    /// Links with both ends on this host.
    pub local: Vec<&'static Link>,
    /// Links with one end on this host.
    pub remote: Vec<Remote>,
}

impl Role {
    /// The role named `name` (`teleop`, `vision`, `view`, `world`).
    pub fn parse(name: &str) -> Result<Role, String> {
        Role::ALL
            .into_iter()
            .find(|r| r.name() == name)
            .ok_or_else(|| {
                let known: Vec<_> = Role::ALL.iter().map(|r| r.name()).collect();
                format!("unknown role `{name}` (one of {})", known.join(", "))
            })
    }
}

fn role_of(name: &str) -> Role {
    // Every link joins declared nodes (checked by the wiring's tests).
    node(name).map_or(Role::World, |n| n.role)
}

/// The key a link's board or bus travels under between hosts (mail
/// travels to the receiving role and process, not by this key).
pub fn link_key(link: &Link) -> String {
    match link.carrier {
        Carrier::Board(board) => format!("{}/{board}", link.from),
        Carrier::Can => format!("can/{}-{}", link.from, link.to),
        Carrier::Message(_) => format!("mail/{}", link.to),
    }
}

/// `role`'s share of the rig.
pub fn share(role: Role) -> Share {
    let nodes = NODES.iter().filter(|n| n.role == role).collect();
    let mut local = Vec::new();
    let mut remote = Vec::new();
    for link in LINKS {
        let (from, to) = (role_of(link.from), role_of(link.to));
        if from == role && to == role {
            local.push(link);
            continue;
        }
        if from != role && to != role {
            continue;
        }
        let crossing = match link.carrier {
            Carrier::Message(events) => Crossing::Mail {
                role: to.name(),
                process: link.to,
                events,
            },
            Carrier::Board(_) => Crossing::Board {
                key: link_key(link),
            },
            Carrier::Can => Crossing::Can {
                key: link_key(link),
            },
        };
        remote.push(Remote {
            link,
            outgoing: from == role,
            crossing,
        });
    }
    Share {
        role,
        nodes,
        local,
        remote,
    }
}

impl Share {
    /// One line per node and link, for `rig --role R` to say what it runs.
    pub fn describe(&self) -> String {
        let mut s = format!("{} host:\n", self.role.name());
        for n in &self.nodes {
            s += &format!("  runs {} ({})\n", n.name, n.does);
        }
        for l in &self.local {
            s += &format!("  local {} -> {}\n", l.from, l.to);
        }
        for r in &self.remote {
            let (dir, other) = if r.outgoing {
                ("to", r.link.to)
            } else {
                ("from", r.link.from)
            };
            let how = match &r.crossing {
                Crossing::Board { key } => format!("board {key}"),
                Crossing::Mail {
                    role,
                    process,
                    events,
                } => format!("mail {role}/{process}: {}", events.join(", ")),
                Crossing::Can { key } => format!("CAN frames {key}"),
            };
            s += &format!(
                "  {dir} {other} on the {} host: {how}\n",
                role_of(other).name()
            );
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_node_is_run_by_exactly_one_share() {
        let mut run: Vec<&str> = Role::ALL
            .into_iter()
            .flat_map(|r| share(r).nodes.into_iter().map(|n| n.name))
            .collect();
        run.sort_unstable();
        let mut all: Vec<&str> = NODES.iter().map(|n| n.name).collect();
        all.sort_unstable();
        assert_eq!(run, all);
    }

    #[test]
    fn a_crossing_link_is_outgoing_on_one_host_and_incoming_on_the_other() {
        for link in LINKS {
            let seen: Vec<(Role, bool, Crossing)> = Role::ALL
                .into_iter()
                .flat_map(|r| {
                    share(r)
                        .remote
                        .into_iter()
                        .filter(|x| x.link == link)
                        .map(move |x| (r, x.outgoing, x.crossing))
                })
                .collect();
            let local = role_of(link.from) == role_of(link.to);
            if local {
                assert!(seen.is_empty(), "{link:?}");
                continue;
            }
            assert_eq!(seen.len(), 2, "{link:?}");
            assert_ne!(seen[0].1, seen[1].1, "one writes, one reads: {link:?}");
            assert_eq!(seen[0].2, seen[1].2, "both ends use one key: {link:?}");
        }
    }

    #[test]
    fn the_world_host_runs_the_physics_and_the_operator_and_reaches_teleop_over_can() {
        let world = share(Role::World);
        let names: Vec<_> = world.nodes.iter().map(|n| n.name).collect();
        assert_eq!(names, ["world", "operator"]);
        // The hand stays inside the world host; the CAN link crosses to teleop.
        assert!(
            world
                .local
                .iter()
                .any(|l| l.from == "operator" && l.to == "world")
        );
        assert!(world.remote.iter().any(|r| r.crossing
            == Crossing::Can {
                key: "can/teleop-world".into()
            }));
        let text = world.describe();
        assert!(
            text.contains("from view on the view host: board view/display"),
            "{text}"
        );
    }

    #[test]
    fn an_unknown_role_is_named_with_the_known_ones() {
        assert_eq!(Role::parse("vision"), Ok(Role::Vision));
        let err = Role::parse("camera").unwrap_err();
        assert_eq!(
            err,
            "unknown role `camera` (one of teleop, vision, view, world)"
        );
    }
}
