//! Several hosts over zenoh: the runtime's boards and mail across machines.
//!
//! The thesis ran the teleop controller and the tracker on separate QNX
//! nodes and the virtual view on a third machine. This crate lets the
//! runtime's processes do the same over [zenoh](https://zenoh.io), with
//! explicit endpoints (`tcp/10.0.0.2:7447`), no multicast:
//!
//! - **boards** ([`Host::export_board`], [`Host::import_board`]): a
//!   [`runtime::board()`] written on one host is read on the others by key;
//! - **mail** ([`Host::export_process`], [`Host::remote`]): post, and
//!   request/reply with a timeout, to a process on another host; events
//!   travel by name with a JSON payload ([`EventCodec`], free for every
//!   machine whose payload is serde-serialisable);
//! - **admission** ([`Host::join`]): each host announces the hash of its
//!   `.fsm` dialogs and CAN frame map ([`Manifest`]); a host whose manifest
//!   differs is refused with a message naming the file, a second host for a
//!   role is refused, an unknown role or an unreachable endpoint is an error
//!   within the configured timeouts (about a second), never a hang;
//! - **streams** ([`Host::stream_out`], [`Host::stream_in`]): ordered
//!   messages under a key, none dropped (the CAN frames between the
//!   controller and devices on another host);
//! - **liveliness** ([`PeerEvent`]): zenoh liveliness tokens tell every host
//!   when another joins or disappears; a killed host is reported as soon as
//!   its TCP links close (measured by the tests well under 100 ms);
//! - a **test harness** ([`harness`]) that runs hosts as OS processes, one
//!   network namespace each (veth pairs on a bridge), or on 127.0.0.1 ports
//!   where namespaces cannot be made.
//!
//! The pure parts ([`manifest`], [`wire`], [`config`], [`harness`]) build
//! without zenoh; the transport is behind the cargo feature `zenoh` (TCP
//! only, zenoh's default features off). The key layout is in `keys.rs`.
//!
//! # Example
//!
//! ```no_run
//! # #[cfg(feature = "zenoh")] fn main() -> Result<(), Box<dyn std::error::Error>> {
//! use std::time::Duration;
//! use hosts::{Host, HostConfig, Manifest};
//! use runtime::testing::{Demo, DemoEvent};
//!
//! let manifest = Manifest::rig(std::path::Path::new("."))?;
//! let host = Host::join(
//!     HostConfig::new("view", manifest)
//!         .listen("tcp/10.0.0.3:7447")
//!         .connect("tcp/10.0.0.2:7447"),
//! )?;
//! // A pose board written on the vision host, read here.
//! let poses = host.import_board("tracker/pose", [0.0f64; 6])?;
//! let _latest = poses.wait_newer(0, Duration::from_secs(1));
//! // Ask a process on the teleop host.
//! let teleop = host.remote::<Demo>("teleop", "demo")?;
//! let _reply = teleop.send(DemoEvent::Get, &0, Duration::from_millis(200))?;
//! # Ok(()) }
//! # #[cfg(not(feature = "zenoh"))] fn main() {}
//! ```

pub mod config;
pub mod error;
pub mod harness;
pub mod manifest;
pub mod wire;

mod keys;

#[cfg(feature = "zenoh")]
mod board;
#[cfg(feature = "zenoh")]
mod host;
#[cfg(feature = "zenoh")]
mod mail;
#[cfg(feature = "zenoh")]
mod stream;

pub use config::{HostConfig, RIG_ROLES};
pub use error::{HostError, MailError};
pub use keys::Peer;
pub use manifest::{Difference, Manifest, RIG_FILES};
pub use wire::{EventCodec, WireError};

#[cfg(feature = "zenoh")]
pub use {
    board::{BoardExport, BoardImport},
    host::{Host, PeerEvent},
    mail::Remote,
    stream::{StreamIn, StreamOut},
};
