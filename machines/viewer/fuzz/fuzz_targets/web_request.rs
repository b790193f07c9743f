//! The web viewer's request handling on arbitrary bytes: the request head,
//! the origin check, the WebSocket handshake and the page's frames never
//! panic or hang, on a loopback and on a public viewer.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::net::SocketAddr;
use viewer::web::decode::read_client;

fuzz_target!(|data: &[u8]| {
    // The first byte picks the viewer; the rest is what the client sent.
    let Some((&pick, input)) = data.split_first() else {
        return;
    };
    let bound: SocketAddr = if pick & 1 == 0 {
        "127.0.0.1:8080".parse().unwrap()
    } else {
        "0.0.0.0:8080".parse().unwrap()
    };
    let _ = read_client(input, bound, pick & 1 == 1);
});
