//! Just enough HTTP/1.1 for the viewer: read one request head, answer it.

use std::io::{self, Read, Write};

/// Request heads longer than this are refused.
pub const MAX_HEAD: usize = 16 * 1024;

/// The parts of a request the viewer routes on.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RequestHead {
    pub method: String,
    /// The path without the query string.
    pub path: String,
    /// `Upgrade: websocket` was asked for.
    pub websocket: bool,
    /// The `Origin` header (browsers send it with every WebSocket request).
    pub origin: Option<String>,
    /// The `Host` header.
    pub host: Option<String>,
    /// Bytes of the head, up to its blank line.
    pub len: usize,
}

/// Why a request head could not be read.
#[derive(Debug, thiserror::Error)]
pub enum HeadError {
    #[error("connection closed before the request head ended")]
    Closed,
    #[error("request head longer than {MAX_HEAD} bytes")]
    TooLong,
    #[error("malformed request head: {0}")]
    Malformed(String),
    #[error(transparent)]
    Io(#[from] io::Error),
}

/// Read from `stream` until the blank line ending the head. Returns every
/// byte read (the head, and anything after it) and the parsed head.
pub fn read_head(stream: &mut impl Read) -> Result<(Vec<u8>, RequestHead), HeadError> {
    let mut buf = Vec::with_capacity(1024);
    let mut chunk = [0u8; 1024];
    loop {
        let n = stream.read(&mut chunk)?;
        if n == 0 {
            return Err(HeadError::Closed);
        }
        buf.extend_from_slice(&chunk[..n]);
        if let Some(head) = parse_head(&buf)? {
            return Ok((buf, head));
        }
        if buf.len() > MAX_HEAD {
            return Err(HeadError::TooLong);
        }
    }
}

/// The head, once `buf` holds all of it; `None` while it is incomplete.
pub fn parse_head(buf: &[u8]) -> Result<Option<RequestHead>, HeadError> {
    let mut headers = [httparse::EMPTY_HEADER; 64];
    let mut req = httparse::Request::new(&mut headers);
    match req.parse(buf) {
        Ok(httparse::Status::Partial) => Ok(None),
        Ok(httparse::Status::Complete(len)) => {
            let method = req.method.unwrap_or_default().to_string();
            let target = req.path.unwrap_or("/");
            let path = target.split(['?', '#']).next().unwrap_or("/").to_string();
            let websocket = req.headers.iter().any(|h| {
                h.name.eq_ignore_ascii_case("upgrade")
                    && String::from_utf8_lossy(h.value)
                        .trim()
                        .eq_ignore_ascii_case("websocket")
            });
            let header = |name: &str| {
                req.headers
                    .iter()
                    .find(|h| h.name.eq_ignore_ascii_case(name))
                    .map(|h| String::from_utf8_lossy(h.value).trim().to_string())
            };
            Ok(Some(RequestHead {
                method,
                path,
                websocket,
                origin: header("origin"),
                host: header("host"),
                len,
            }))
        }
        Err(e) => Err(HeadError::Malformed(e.to_string())),
    }
}

/// Write a complete response and ask the client to close.
pub fn respond(
    stream: &mut impl Write,
    status: &str,
    content_type: &str,
    body: &[u8],
) -> io::Result<()> {
    let head = format!(
        "HTTP/1.1 {status}\r\nContent-Type: {content_type}\r\nContent-Length: {}\r\n\
         Cache-Control: no-store\r\nConnection: close\r\n\r\n",
        body.len()
    );
    // One write: a client that parses the head as soon as it arrives (as
    // tungstenite does with a refused upgrade) still finds the body with it.
    let mut all = Vec::with_capacity(head.len() + body.len());
    all.extend_from_slice(head.as_bytes());
    all.extend_from_slice(body);
    stream.write_all(&all)?;
    stream.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_path_without_query_and_sees_upgrade() {
        let h = parse_head(b"GET /?mode=wire HTTP/1.1\r\nHost: x\r\n\r\n")
            .unwrap()
            .unwrap();
        assert_eq!(h.method, "GET");
        assert_eq!(h.path, "/");
        assert!(!h.websocket);
        let h =
            parse_head(b"GET /ws HTTP/1.1\r\nUpgrade: WebSocket\r\nConnection: Upgrade\r\n\r\n")
                .unwrap()
                .unwrap();
        assert_eq!(h.path, "/ws");
        assert!(h.websocket);
        assert_eq!(h.origin, None);
        let h = parse_head(b"GET /ws HTTP/1.1\r\nHost: 127.0.0.1:80\r\nOrigin:  http://a \r\n\r\n")
            .unwrap()
            .unwrap();
        assert_eq!(h.origin.as_deref(), Some("http://a"));
        assert_eq!(h.host.as_deref(), Some("127.0.0.1:80"));
    }

    #[test]
    fn partial_and_malformed_heads() {
        assert_eq!(parse_head(b"GET / HTTP/1.1\r\nHost:").unwrap(), None);
        assert!(matches!(
            parse_head(b"\x01\x02 nonsense\r\n\r\n"),
            Err(HeadError::Malformed(_))
        ));
    }

    #[test]
    fn read_head_keeps_all_bytes_and_stops_on_close() {
        let mut input: &[u8] = b"GET / HTTP/1.1\r\n\r\nextra";
        let (bytes, head) = read_head(&mut input).unwrap();
        assert_eq!(head.path, "/");
        assert!(bytes.ends_with(b"extra"));
        let mut short: &[u8] = b"GET / HT";
        assert!(matches!(read_head(&mut short), Err(HeadError::Closed)));
        let long = vec![b'a'; MAX_HEAD + 2048];
        let mut long: &[u8] = &long;
        assert!(read_head(&mut long).is_err());
    }
}
