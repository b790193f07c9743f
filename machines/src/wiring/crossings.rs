//! Where the links of [`super::LINKS`] go: inside this process, or to
//! another host over the `hosts` crate.
//!
//! [`super::build`] makes every board and mailbox port the same way for one
//! process and for one host of several, then hands each end of a link to
//! [`Crossings`]. In one process ([`Crossings::one_process`]) every end is
//! returned as it is. On a host ([`Crossings::on_host`], cargo feature
//! `zenoh`) the ends whose other side runs elsewhere are joined to that
//! host, under the keys of [`super::share`]:
//!
//! - a board written here and read elsewhere is mirrored (the writing
//!   process keeps its `BoardWriter`); one read here and written elsewhere
//!   is imported (the reading process keeps its `BoardReader`);
//! - mail to a process elsewhere is posted to its remote mailbox (the
//!   sending process keeps its [`Late`] port); a process here that gets mail
//!   from elsewhere is exported;
//! - the CAN bus between the controller and the devices is bridged: each
//!   host keeps its own virtual bus, and an outlet node carries every frame
//!   put on it, as a candump line, to the other host's bus, in order (the
//!   frames sent together, one cycle's, in one message). The
//!   teleop host's bus clock follows the world's, from the frames' times.

use super::ports::Late;
#[cfg(feature = "zenoh")]
use super::share::link_key;
use super::{Carrier, LINKS, Link, Role, node};
use drivers::can::VirtualBus;
use runtime::board::{BoardReader, BoardWriter};
use serde::Serialize;
use serde::de::DeserializeOwned;

/// How this process's links leave it (see the module docs).
pub struct Crossings {
    /// The roles whose nodes run here.
    roles: Vec<Role>,
    #[cfg(feature = "zenoh")]
    host: Option<std::sync::Arc<hosts::Host>>,
    /// Imports, bridges and streams, alive as long as the run.
    #[cfg(feature = "zenoh")]
    keep: Vec<Box<dyn std::any::Any + Send>>,
}

impl Crossings {
    /// Every node in this process: no link leaves it.
    pub fn one_process() -> Self {
        Crossings {
            roles: Role::ALL.to_vec(),
            #[cfg(feature = "zenoh")]
            host: None,
            #[cfg(feature = "zenoh")]
            keep: Vec::new(),
        }
    }

    /// `host`'s role runs here; the other roles' nodes are reached through it.
    #[cfg(feature = "zenoh")]
    pub fn on_host(role: Role, host: std::sync::Arc<hosts::Host>) -> Self {
        Crossings {
            roles: vec![role],
            host: Some(host),
            keep: Vec::new(),
        }
    }

    /// The roles that run here.
    pub fn roles(&self) -> &[Role] {
        &self.roles
    }

    /// Whether node `name` runs here.
    pub fn here(&self, name: &str) -> bool {
        node(name).is_some_and(|n| self.roles.contains(&n.role))
    }

    /// The links of `carrier` from `from` whose reader runs elsewhere.
    fn leaving<'a>(
        &'a self,
        from: &'a str,
        carrier: Carrier,
    ) -> impl Iterator<Item = &'static Link> + 'a {
        LINKS
            .iter()
            .filter(move |l| l.from == from && l.carrier == carrier && !self.here(l.to))
    }

    /// The writer of board `board` of `from` (running here), mirrored to the
    /// hosts that read it.
    pub fn board_out<T>(
        &mut self,
        from: &str,
        board: &'static str,
        writer: BoardWriter<T>,
    ) -> Result<BoardWriter<T>, String>
    where
        T: Serialize + Send + 'static,
    {
        if !self.here(from) {
            return Ok(writer);
        }
        let Some(link) = self.leaving(from, Carrier::Board(board)).next() else {
            return Ok(writer);
        };
        self.mirror(link, writer)
    }

    /// A reader of board `board` of `from`: `local` when `from` runs here,
    /// else imported from its host (`initial` until the first value).
    pub fn board_in<T>(
        &mut self,
        from: &str,
        board: &'static str,
        local: BoardReader<T>,
        initial: T,
    ) -> Result<BoardReader<T>, String>
    where
        T: DeserializeOwned + Send + Sync + 'static,
    {
        if self.here(from) {
            return Ok(local);
        }
        let read_here = LINKS
            .iter()
            .find(|l| l.from == from && l.carrier == Carrier::Board(board) && self.here(l.to));
        match read_here {
            Some(link) => self.import(link, initial),
            // Nothing here reads it: the local board stays as it started.
            None => Ok(local),
        }
    }

    /// Point `port` (mail to process `to`) at `to`'s host when it runs elsewhere.
    pub fn mail_to<M>(&mut self, port: &Late<M::Event, M::Payload>, to: &str) -> Result<(), String>
    where
        M: runtime::StateMachine + 'static,
        M::Event: Send + Sync,
        M::Payload: Serialize + DeserializeOwned + Send + Sync,
    {
        if self.here(to) {
            return Ok(());
        }
        self.remote::<M>(port, to)
    }

    /// Let the processes elsewhere that mail `name` (running here) reach it.
    pub fn serve<M>(
        &mut self,
        name: &str,
        address: &runtime::Address<M::Event, M::Payload>,
    ) -> Result<(), String>
    where
        M: runtime::StateMachine + 'static,
        M::Event: Send + Sync,
        M::Payload: Serialize + DeserializeOwned + Send + Sync,
    {
        let from_elsewhere = LINKS.iter().any(|l| {
            l.to == name && matches!(l.carrier, Carrier::Message(_)) && !self.here(l.from)
        });
        if !from_elsewhere {
            return Ok(());
        }
        self.export::<M>(name, address)
    }

    /// Join `bus` (the side of the CAN link between `from` and `to` that
    /// runs here) to the other side's bus when that runs elsewhere.
    pub fn can(&mut self, bus: &VirtualBus, from: &str, to: &str) -> Result<(), String> {
        if self.here(from) && self.here(to) {
            return Ok(());
        }
        let link = LINKS
            .iter()
            .find(|l| l.from == from && l.to == to && l.carrier == Carrier::Can)
            .ok_or_else(|| format!("no CAN link {from} - {to}"))?;
        self.bridge(link, bus)
    }

    /// Keep `thing` alive for the run.
    #[cfg(feature = "zenoh")]
    fn keep(&mut self, thing: impl std::any::Any + Send) {
        self.keep.push(Box::new(thing));
    }
}

#[cfg(not(feature = "zenoh"))]
impl Crossings {
    fn no_hosts(link: &Link) -> String {
        format!(
            "the link {} -> {} leaves this process, but this rig was built without the \
             `zenoh` feature",
            link.from, link.to
        )
    }

    fn mirror<T>(&mut self, link: &Link, _: BoardWriter<T>) -> Result<BoardWriter<T>, String> {
        Err(Self::no_hosts(link))
    }

    fn import<T>(&mut self, link: &Link, _: T) -> Result<BoardReader<T>, String> {
        Err(Self::no_hosts(link))
    }

    fn remote<M: runtime::StateMachine>(
        &mut self,
        _: &Late<M::Event, M::Payload>,
        to: &str,
    ) -> Result<(), String> {
        Err(format!(
            "mail to {to} leaves this process, but this rig was built without the `zenoh` feature"
        ))
    }

    fn export<M: runtime::StateMachine>(
        &mut self,
        name: &str,
        _: &runtime::Address<M::Event, M::Payload>,
    ) -> Result<(), String> {
        Err(format!(
            "mail to {name} comes from another host, but this rig was built without the `zenoh` \
             feature"
        ))
    }

    fn bridge(&mut self, link: &Link, _: &VirtualBus) -> Result<(), String> {
        Err(Self::no_hosts(link))
    }
}

#[cfg(feature = "zenoh")]
impl Crossings {
    fn host(&self) -> Result<&std::sync::Arc<hosts::Host>, String> {
        self.host
            .as_ref()
            .ok_or_else(|| "a link leaves this process, but it joined no hosts".to_string())
    }

    fn mirror<T>(&mut self, link: &Link, writer: BoardWriter<T>) -> Result<BoardWriter<T>, String>
    where
        T: Serialize + Send + 'static,
    {
        let key = link_key(link);
        self.host()?
            .mirror_board(&key, writer)
            .map_err(|e| format!("board {key}: {e}"))
    }

    fn import<T>(&mut self, link: &Link, initial: T) -> Result<BoardReader<T>, String>
    where
        T: DeserializeOwned + Send + Sync + 'static,
    {
        let key = link_key(link);
        let import = self
            .host()?
            .import_board(&key, initial)
            .map_err(|e| format!("board {key}: {e}"))?;
        let reader = import.reader();
        self.keep(import);
        Ok(reader)
    }

    fn remote<M>(&mut self, port: &Late<M::Event, M::Payload>, to: &str) -> Result<(), String>
    where
        M: runtime::StateMachine + 'static,
        M::Event: Send + Sync,
        M::Payload: Serialize + DeserializeOwned + Send + Sync,
    {
        let role = node(to).map(|n| n.role.name()).unwrap_or("world");
        let remote = self
            .host()?
            .remote::<M>(role, to)
            .map_err(|e| format!("mail to {to}: {e}"))?;
        port.set_elsewhere(Box::new(move |event, payload| {
            remote.post(event, &payload).map_err(|e| e.to_string())
        }));
        Ok(())
    }

    fn export<M>(
        &mut self,
        name: &str,
        address: &runtime::Address<M::Event, M::Payload>,
    ) -> Result<(), String>
    where
        M: runtime::StateMachine + 'static,
        M::Event: Send + Sync,
        M::Payload: Serialize + DeserializeOwned + Send + Sync,
    {
        self.host()?
            .export_process::<M>(name, address.clone())
            .map_err(|e| format!("process {name}: {e}"))
    }

    fn bridge(&mut self, link: &Link, bus: &VirtualBus) -> Result<(), String> {
        use drivers::can::CanBus;
        use drivers::can::candump::{LogEntry, format_line, parse_line};
        use std::sync::{Arc, Mutex};
        let host = self.host()?.clone();
        let key = link_key(link);
        // Each side sends under its own role's name and takes the other's.
        let mine = host.role().to_string();
        let theirs = if self.here(link.from) {
            node(link.to)
        } else {
            node(link.from)
        }
        .map(|n| n.role.name())
        .unwrap_or("world");
        let out = host
            .stream_out(&format!("{key}/{mine}"))
            .map_err(|e| format!("CAN {key}: {e}"))?;
        let (outlet, frames) = bus.attach_outlet();
        let outlet = Arc::new(Mutex::new(outlet));
        let here = bus.clone();
        let into_bus = outlet.clone();
        let incoming = host
            .stream_in(&format!("{key}/{theirs}"), move |bytes| {
                let Ok(text) = std::str::from_utf8(bytes) else {
                    return tracing::warn!("CAN frames from another host are not text");
                };
                let mut node = into_bus.lock().unwrap_or_else(|p| p.into_inner());
                for line in text.lines() {
                    match parse_line(line) {
                        Ok(entry) => {
                            here.advance_to(entry.timestamp);
                            let _ = node.send(&entry.frame);
                        }
                        Err(e) => tracing::warn!("a CAN frame from another host: {e}"),
                    }
                }
            })
            .map_err(|e| format!("CAN {key}: {e}"))?;
        let iface = key.replace('/', "-");
        std::thread::Builder::new()
            .name(format!("can-{mine}"))
            .spawn(move || {
                let line = |received: drivers::can::Received| {
                    format_line(&LogEntry {
                        timestamp: received.timestamp,
                        iface: iface.clone(),
                        frame: received.frame,
                    })
                };
                // The frames put on the bus together (one cycle's) travel
                // as one message, a candump line each.
                while let Ok(first) = frames.recv() {
                    let mut text = line(first);
                    for next in frames.try_iter() {
                        text.push('\n');
                        text.push_str(&line(next));
                    }
                    if let Err(e) = out.send(text.into_bytes()) {
                        tracing::warn!("CAN frames not sent to the other host: {e}");
                    }
                }
            })
            .map_err(|e| format!("cannot start the CAN bridge: {e}"))?;
        self.keep((incoming, outlet));
        Ok(())
    }
}
