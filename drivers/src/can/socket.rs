//! The real rig's buses: SocketCAN interfaces (`can0`, `vcan0`, ...) through the
//! `socketcan` crate, classic or CAN FD, non-blocking.

use super::bus::{BusError, CanBus, Received};
use super::frame::CanFrame;
use socketcan::{
    CanAnyFrame, CanDataFrame, CanFdFrame, CanFdSocket, EmbeddedFrame, Frame, Socket, StandardId,
};
use std::io::ErrorKind;
use std::time::Instant;

/// A SocketCAN interface opened for classic and FD frames.
pub struct SocketBus {
    socket: CanFdSocket,
    iface: String,
    start: Instant,
}

impl SocketBus {
    /// Open `iface` (e.g. `can0`) in non-blocking mode.
    pub fn open(iface: &str) -> Result<Self, BusError> {
        let socket = CanFdSocket::open(iface)
            .map_err(|e| BusError::Io(format!("cannot open {iface}: {e}")))?;
        socket
            .set_nonblocking(true)
            .map_err(|e| BusError::Io(format!("{iface}: cannot set non-blocking: {e}")))?;
        Ok(SocketBus {
            socket,
            iface: iface.to_string(),
            start: Instant::now(),
        })
    }

    pub fn iface(&self) -> &str {
        &self.iface
    }
}

fn to_socketcan(frame: &CanFrame) -> Result<CanAnyFrame, BusError> {
    let id = StandardId::new(frame.id() as u16)
        .ok_or_else(|| BusError::Io(format!("bad id {:#x}", frame.id())))?;
    let bad = || BusError::Io(format!("frame {:?} does not fit", frame));
    Ok(if frame.is_fd() {
        CanAnyFrame::Fd(CanFdFrame::new(id, frame.data()).ok_or_else(bad)?)
    } else {
        CanAnyFrame::Normal(CanDataFrame::new(id, frame.data()).ok_or_else(bad)?)
    })
}

impl CanBus for SocketBus {
    fn send(&mut self, frame: &CanFrame) -> Result<(), BusError> {
        let f = to_socketcan(frame)?;
        match self.socket.write_frame(&f) {
            Ok(()) => Ok(()),
            Err(e) if e.kind() == ErrorKind::WouldBlock => Err(BusError::Full),
            Err(e) => Err(BusError::Io(format!("{}: {e}", self.iface))),
        }
    }

    fn try_recv(&mut self) -> Result<Option<Received>, BusError> {
        let frame = match self.socket.read_frame() {
            Ok(f) => f,
            Err(e) if e.kind() == ErrorKind::WouldBlock => return Ok(None),
            Err(e) => return Err(BusError::Io(format!("{}: {e}", self.iface))),
        };
        let timestamp = self.start.elapsed().as_secs_f64();
        let id_of = |raw: u32| raw & 0x7FF;
        let ours = match frame {
            CanAnyFrame::Normal(f) => CanFrame::classic(id_of(f.raw_id()), f.data()),
            CanAnyFrame::Fd(f) => CanFrame::fd(id_of(f.raw_id()), f.data()),
            CanAnyFrame::Remote(_) => return Ok(None),
            CanAnyFrame::Error(e) => return Err(BusError::Bus(format!("{}: {:?}", self.iface, e))),
        }
        .map_err(|e| BusError::Io(e.to_string()))?;
        Ok(Some(Received {
            frame: ours,
            timestamp,
        }))
    }
}
