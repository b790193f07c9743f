//! The web viewer's request handling (`viewer::web::decode::read_client`:
//! the request head, the origin check, the WebSocket handshake and the
//! page's frames) on valid requests and on mutated ones: the valid ones read
//! as the server routes them, and no mutation panics.

use proptest::prelude::*;
use std::net::SocketAddr;
use viewer::web::decode::{ClientBytes, read_client};

fn local() -> SocketAddr {
    "127.0.0.1:8080".parse().unwrap()
}

const PAGE: &[u8] = b"GET /?mode=wire HTTP/1.1\r\nHost: 127.0.0.1:8080\r\n\r\n";

fn upgrade(origin: &str) -> Vec<u8> {
    format!(
        "GET /ws HTTP/1.1\r\nHost: 127.0.0.1:8080\r\nOrigin: {origin}\r\nUpgrade: websocket\r\n\
         Connection: Upgrade\r\nSec-WebSocket-Version: 13\r\n\
         Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n\r\n"
    )
    .into_bytes()
}

/// A client frame (masked, as a page sends it) with `opcode` and `payload`.
fn frame(opcode: u8, payload: &[u8]) -> Vec<u8> {
    let key = [1u8, 2, 3, 4];
    assert!(payload.len() < 126);
    let mut f = vec![0x80 | opcode, 0x80 | payload.len() as u8];
    f.extend_from_slice(&key);
    f.extend(payload.iter().enumerate().map(|(i, b)| b ^ key[i % 4]));
    f
}

/// A page that opens the stream, sends a text, a ping and closes.
fn stream() -> Vec<u8> {
    let mut s = upgrade("http://127.0.0.1:8080");
    s.extend(frame(0x1, b"hello"));
    s.extend(frame(0x9, b"p"));
    s.extend(frame(0x8, &[]));
    s
}

#[test]
fn valid_requests_read_as_the_server_routes_them() {
    assert_eq!(
        read_client(PAGE, local(), false),
        ClientBytes::Request {
            method: "GET".into(),
            path: "/".into()
        }
    );
    assert_eq!(
        read_client(&stream(), local(), false),
        ClientBytes::Stream {
            messages: 2,
            end: "close".into()
        }
    );
    let ClientBytes::Refused(why) = read_client(&upgrade("http://evil.example"), local(), false)
    else {
        panic!("another origin was not refused");
    };
    assert!(why.contains("evil.example"), "{why}");
    assert_eq!(
        read_client(b"GET / HT", local(), false),
        ClientBytes::Incomplete
    );
    assert!(matches!(
        read_client(b"\x01\x02 nonsense\r\n\r\n", local(), false),
        ClientBytes::Malformed(_)
    ));
    assert_eq!(
        read_client(&vec![b'a'; 20_000], local(), false),
        ClientBytes::TooLong
    );
    // A stream cut in the middle of a frame ends with an error, not a hang.
    let mut cut = stream();
    cut.truncate(cut.len() - 8);
    assert!(matches!(
        read_client(&cut, local(), false),
        ClientBytes::Stream { messages: 1, end } if end != "close"
    ));
    // An upgrade without the WebSocket key fails its handshake.
    let no_key = String::from_utf8(upgrade("http://127.0.0.1:8080"))
        .unwrap()
        .replace("Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n", "");
    assert!(matches!(
        read_client(no_key.as_bytes(), local(), false),
        ClientBytes::BadHandshake(_)
    ));
}

/// One change to a byte string.
#[derive(Debug, Clone)]
enum Mutation {
    Flip(usize, u8),
    Insert(usize, u8),
    Delete(usize),
    Truncate(usize),
    Duplicate(usize, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Mutation::Flip(i, b)),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Mutation::Insert(i, b)),
        any::<usize>().prop_map(Mutation::Delete),
        any::<usize>().prop_map(Mutation::Truncate),
        (any::<usize>(), 1usize..64).prop_map(|(i, n)| Mutation::Duplicate(i, n)),
    ]
}

fn mutate(mut bytes: Vec<u8>, mutations: &[Mutation]) -> Vec<u8> {
    for m in mutations {
        let n = bytes.len().max(1);
        match *m {
            Mutation::Flip(i, b) if !bytes.is_empty() => bytes[i % n] ^= b,
            Mutation::Insert(i, b) => bytes.insert(i % (bytes.len() + 1), b),
            Mutation::Delete(i) if !bytes.is_empty() => {
                bytes.remove(i % n);
            }
            Mutation::Truncate(i) => bytes.truncate(i % (bytes.len() + 1)),
            Mutation::Duplicate(i, len) if !bytes.is_empty() => {
                let at = i % n;
                let piece: Vec<u8> = bytes[at..(at + len).min(bytes.len())].to_vec();
                bytes.splice(at..at, piece);
            }
            _ => {}
        }
    }
    bytes
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn mutated_requests_never_panic(
        which in 0usize..3,
        public in any::<bool>(),
        mutations in prop::collection::vec(mutation(), 1..8),
    ) {
        let base = match which {
            0 => PAGE.to_vec(),
            1 => stream(),
            _ => upgrade("http://127.0.0.1:8080"),
        };
        let bound: SocketAddr = if public { "0.0.0.0:8080".parse().unwrap() } else { local() };
        let input = mutate(base, &mutations);
        let _ = read_client(&input, bound, public);
    }
}
