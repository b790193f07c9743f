//! What the server reads from a client, on bytes instead of a socket: the
//! request head (`http::read_head`), the origin check for a stream
//! ([`access::check_origin`]), the WebSocket handshake and the frames the
//! page sends, each step the one the server runs. The fuzz target
//! (`machines/viewer/fuzz`) and the no-panic property test
//! (`tests/requests.rs`) drive it with arbitrary and mutated bytes.

use super::{access, http};
use std::io::{self, Cursor, Read, Write};
use std::net::SocketAddr;
use tungstenite::Message;

/// What the server makes of a connection that sent `input` and then closed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ClientBytes {
    /// The head never ended (the server waits, then drops the connection).
    Incomplete,
    /// The head is longer than the server takes.
    TooLong,
    /// Not HTTP: answered `400` with the reason.
    Malformed(String),
    /// A plain request, routed on its method and path.
    Request { method: String, path: String },
    /// A stream from a page the server refuses (`403`, the reason).
    Refused(String),
    /// A stream whose WebSocket handshake failed.
    BadHandshake(String),
    /// A stream: the messages the page sent, and how the stream ended.
    Stream { messages: usize, end: String },
}

/// A connection that replays `input`, then reads end of file; what the
/// server writes goes nowhere.
struct Bytes<'a> {
    input: Cursor<&'a [u8]>,
}

impl Read for Bytes<'_> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        self.input.read(buf)
    }
}

impl Write for Bytes<'_> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        Ok(buf.len())
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// Read `input` as the server reads a connection bound to `bound`
/// (`public`: the viewer serves beyond loopback).
pub fn read_client(input: &[u8], bound: SocketAddr, public: bool) -> ClientBytes {
    let mut stream = Bytes {
        input: Cursor::new(input),
    };
    let (_, head) = match http::read_head(&mut stream) {
        Ok(x) => x,
        Err(http::HeadError::Malformed(why)) => return ClientBytes::Malformed(why),
        Err(http::HeadError::TooLong) => return ClientBytes::TooLong,
        Err(http::HeadError::Closed | http::HeadError::Io(_)) => return ClientBytes::Incomplete,
    };
    if !(head.method == "GET" && head.path == "/ws" && head.websocket) {
        return ClientBytes::Request {
            method: head.method,
            path: head.path,
        };
    }
    if let Err(why) =
        access::check_origin(head.origin.as_deref(), head.host.as_deref(), bound, public)
    {
        return ClientBytes::Refused(why);
    }
    // As the server does: the handshake re-reads the head, then the rest of
    // the connection. A page sends its frames after the server's answer, so
    // the handshake reads the head alone.
    let len = head.len.min(input.len());
    let replay = Paced {
        head: Cursor::new(&input[..len]),
        rest: Cursor::new(&input[len..]),
    };
    let mut ws = match tungstenite::accept(replay) {
        Ok(ws) => ws,
        Err(e) => return ClientBytes::BadHandshake(e.to_string()),
    };
    let mut messages = 0;
    loop {
        match ws.read() {
            Ok(Message::Close(_)) => {
                return ClientBytes::Stream {
                    messages,
                    end: "close".into(),
                };
            }
            Ok(_) => messages += 1,
            Err(e) => {
                return ClientBytes::Stream {
                    messages,
                    end: e.to_string(),
                };
            }
        }
    }
}

/// The head, then the rest: a read never runs from one into the other.
struct Paced<'a> {
    head: Cursor<&'a [u8]>,
    rest: Cursor<&'a [u8]>,
}

impl Read for Paced<'_> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = self.head.read(buf)?;
        if n > 0 {
            return Ok(n);
        }
        self.rest.read(buf)
    }
}

impl Write for Paced<'_> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        Ok(buf.len())
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}
