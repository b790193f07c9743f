//! The web viewer's HTTP answers and WebSocket stream, with a plain client.

mod common;

use nalgebra::Isometry3;
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::Duration;
use tungstenite::Message;
use viewer::{Camera, Mesh, Scene, SceneObject, ViewUpdate, ViewerConfig, WebViewer};

fn scene() -> Scene {
    Scene {
        objects: vec![SceneObject {
            name: "box".into(),
            mesh: Mesh::cuboid([0.05, 0.05, 0.05]),
            colour: [240, 120, 20],
        }],
        ..Default::default()
    }
}

fn local() -> SocketAddr {
    "127.0.0.1:0".parse().unwrap()
}

fn update(time_s: f64, camera: usize) -> ViewUpdate {
    ViewUpdate {
        time_s,
        camera: Camera::new(camera, Isometry3::translation(0.0, 0.0, -0.5)),
        poses: vec![("box".into(), Isometry3::identity())],
        states: vec![("view".into(), "Idle".into())],
        ..Default::default()
    }
}

fn get(addr: SocketAddr, request: &str) -> String {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    s.write_all(request.as_bytes()).unwrap();
    let mut out = String::new();
    s.read_to_string(&mut out).unwrap();
    out
}

type Client = tungstenite::WebSocket<tungstenite::stream::MaybeTlsStream<TcpStream>>;

/// A stream request as the viewer's own page sends it, with `origin`.
fn try_connect(web: &WebViewer, origin: Option<&str>) -> Result<Client, tungstenite::Error> {
    use tungstenite::client::IntoClientRequest;
    let mut req = format!("ws://{}/ws", web.addr())
        .into_client_request()
        .unwrap();
    if let Some(o) = origin {
        req.headers_mut().insert("Origin", o.parse().unwrap());
    }
    let (ws, _) = tungstenite::connect(req)?;
    if let tungstenite::stream::MaybeTlsStream::Plain(s) = ws.get_ref() {
        s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    }
    Ok(ws)
}

fn own_origin(web: &WebViewer) -> String {
    format!("http://{}", web.addr())
}

fn connect(web: &WebViewer) -> Client {
    try_connect(web, Some(&own_origin(web))).unwrap()
}

/// The status line and body of a refused stream request.
fn refusal(e: tungstenite::Error) -> (u16, String) {
    match e {
        tungstenite::Error::Http(resp) => (
            resp.status().as_u16(),
            String::from_utf8_lossy(resp.body().as_deref().unwrap_or_default()).into_owned(),
        ),
        other => panic!("not an HTTP refusal: {other:?}"),
    }
}

fn next_json(ws: &mut Client) -> serde_json::Value {
    loop {
        match ws.read().unwrap() {
            Message::Text(t) => return serde_json::from_str(t.as_str()).unwrap(),
            Message::Ping(_) | Message::Pong(_) => continue,
            other => panic!("unexpected message {other:?}"),
        }
    }
}

#[test]
fn serves_the_page_script_scene_and_errors() {
    let web = WebViewer::start(local(), scene()).unwrap();
    assert!(web.url().starts_with("http://127.0.0.1:"));
    let page = get(web.addr(), "GET /?mode=wire HTTP/1.1\r\nHost: x\r\n\r\n");
    assert!(page.starts_with("HTTP/1.1 200 OK"), "{page}");
    assert!(page.contains("<canvas id=\"view\">"));
    let js = get(web.addr(), "GET /viewer.js HTTP/1.1\r\n\r\n");
    assert!(js.contains("text/javascript") && js.contains("new WebSocket"));
    let scene = get(web.addr(), "GET /scene.json HTTP/1.1\r\n\r\n");
    assert!(scene.contains("\"type\":\"scene\""));
    assert!(get(web.addr(), "GET /nope HTTP/1.1\r\n\r\n").starts_with("HTTP/1.1 404"));
    assert!(get(web.addr(), "POST / HTTP/1.1\r\n\r\n").starts_with("HTTP/1.1 405"));
    assert!(get(web.addr(), "\u{1}\u{2} x\r\n\r\n").starts_with("HTTP/1.1 400"));
    web.shutdown();
}

#[test]
fn invalid_scene_is_refused_with_the_object_named() {
    let mut s = scene();
    s.objects[0].mesh.faces.push(vec![0, 1, 99]);
    let e = WebViewer::start(local(), s).err().unwrap();
    assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput);
    assert!(e.to_string().contains("object `box`"), "{e}");
}

#[test]
fn stream_sends_scene_then_latest_then_new_updates() {
    let web = WebViewer::start(local(), scene()).unwrap();
    web.publish(&update(1.0, 0));
    let mut ws = connect(&web);
    let first = next_json(&mut ws);
    assert_eq!(first["type"], "scene");
    assert_eq!(first["objects"][0]["name"], "box");
    assert_eq!(first["objects"][0]["edges"].as_array().unwrap().len(), 12);
    let latest = next_json(&mut ws);
    assert_eq!(latest["type"], "update");
    assert_eq!(latest["time_s"], 1.0);
    web.publish(&update(2.0, 1));
    let next = next_json(&mut ws);
    assert_eq!(next["time_s"], 2.0);
    assert_eq!(next["camera"]["id"], 1);
    assert_eq!(next["states"][0]["state"], "Idle");
    assert!(common::wait_until(Duration::from_secs(2), || web
        .stats()
        .clients
        == 1));
    assert_eq!(web.stats().published, 2);
    web.shutdown();
    // The server closes the stream on shutdown.
    let closed = loop {
        match ws.read() {
            Ok(Message::Close(_)) | Err(_) => break true,
            Ok(_) => continue,
        }
    };
    assert!(closed);
}

#[test]
fn a_client_that_never_reads_does_not_block_publish() {
    let web = WebViewer::start(local(), scene()).unwrap();
    let _stuck = connect(&web); // never read
    let mut live = connect(&web);
    assert_eq!(next_json(&mut live)["type"], "scene");
    // Big enough to fill the stuck client's socket buffers many times over.
    let mut big = update(0.0, 0);
    big.states = (0..200)
        .map(|i| (format!("machine-{i}"), "x".repeat(100)))
        .collect();
    let start = std::time::Instant::now();
    for i in 0..2000 {
        big.time_s = i as f64;
        web.publish(&big);
    }
    assert!(
        start.elapsed() < Duration::from_secs(5),
        "publish blocked: {:?}",
        start.elapsed()
    );
    // The live client ends up with the newest update; older ones may drop.
    let newest = loop {
        let m = next_json(&mut live);
        if m["time_s"] == 1999.0 {
            break m;
        }
    };
    assert_eq!(newest["type"], "update");
    web.shutdown();
}

#[test]
fn shutdown_does_not_wait_for_a_silent_connection() {
    let web = WebViewer::start(local(), scene()).unwrap();
    // Connected, but never sends its request.
    let mut silent = TcpStream::connect(web.addr()).unwrap();
    silent
        .set_read_timeout(Some(Duration::from_secs(5)))
        .unwrap();
    std::thread::sleep(Duration::from_millis(100));
    let start = std::time::Instant::now();
    web.shutdown();
    // Well under the 5 s the server would wait for a request head.
    assert!(
        start.elapsed() < Duration::from_secs(3),
        "{:?}",
        start.elapsed()
    );
    let mut buf = [0u8; 16];
    assert_eq!(
        silent.read(&mut buf).unwrap_or(0),
        0,
        "connection still open"
    );
}

#[test]
fn client_that_closes_is_forgotten() {
    let web = WebViewer::start(local(), scene()).unwrap();
    let mut ws = connect(&web);
    assert_eq!(next_json(&mut ws)["type"], "scene");
    assert!(common::wait_until(Duration::from_secs(2), || web
        .stats()
        .clients
        == 1));
    ws.close(None).unwrap();
    while ws.read().is_ok() {}
    assert!(common::wait_until(Duration::from_secs(2), || web
        .stats()
        .clients
        == 0));
    drop(web); // drop stops it as shutdown does
}

#[test]
fn only_the_pages_own_origin_may_open_the_stream() {
    let web = WebViewer::start(local(), scene()).unwrap();
    let (status, why) = refusal(
        try_connect(&web, Some("http://evil.example"))
            .err()
            .unwrap(),
    );
    assert_eq!(status, 403);
    assert!(why.contains("origin `http://evil.example`"), "{why}");
    let (status, why) = refusal(try_connect(&web, None).err().unwrap());
    assert_eq!(status, 403);
    assert!(why.contains("no Origin"), "{why}");
    // Another port of the same host is another site.
    let other = format!("http://127.0.0.1:{}", web.addr().port().wrapping_add(1));
    assert_eq!(
        refusal(try_connect(&web, Some(&other)).err().unwrap()).0,
        403
    );
    assert_eq!(web.stats().refused, 3);
    assert_eq!(web.stats().clients, 0);
    // The page's own origin gets the scene.
    let mut ws = connect(&web);
    assert_eq!(next_json(&mut ws)["type"], "scene");
}

#[test]
fn a_non_loopback_address_needs_the_opt_in() {
    let config = ViewerConfig::new("0.0.0.0:0".parse().unwrap());
    let e = WebViewer::start_with(config, scene()).err().unwrap();
    assert_eq!(e.kind(), std::io::ErrorKind::PermissionDenied);
    assert!(e.to_string().contains("--viewer-public"), "{e}");
    let web = WebViewer::start_with(
        ViewerConfig {
            public: true,
            ..config
        },
        scene(),
    )
    .unwrap();
    assert!(viewer::public_warning(web.addr()).is_some());
}

#[test]
fn clients_beyond_the_limit_get_a_clear_refusal() {
    let config = ViewerConfig {
        max_clients: 2,
        ..ViewerConfig::default()
    };
    let web = WebViewer::start_with(config, scene()).unwrap();
    let mut a = connect(&web);
    let mut b = connect(&web);
    assert_eq!(next_json(&mut a)["type"], "scene");
    assert_eq!(next_json(&mut b)["type"], "scene");
    let (status, why) = refusal(try_connect(&web, Some(&own_origin(&web))).err().unwrap());
    assert_eq!(status, 503);
    assert!(why.contains("at most 2 pages"), "{why}");
    assert_eq!(web.stats().clients, 2);
    // A place frees when a page leaves.
    a.close(None).unwrap();
    while a.read().is_ok() {}
    assert!(common::wait_until(Duration::from_secs(2), || web
        .stats()
        .clients
        == 1));
    let mut c = connect(&web);
    assert_eq!(next_json(&mut c)["type"], "scene");
}

/// An update big enough that a few fill a socket's buffers.
fn big_update(i: usize) -> ViewUpdate {
    let mut big = update(i as f64, 0);
    big.states = (0..200)
        .map(|k| (format!("machine-{k}"), "x".repeat(100)))
        .collect();
    big
}

#[test]
fn a_stalled_client_keeps_a_bounded_queue_and_drops_the_oldest() {
    let config = ViewerConfig {
        queue: 16,
        ..ViewerConfig::default()
    };
    let web = WebViewer::start_with(config, scene()).unwrap();
    let _stuck = connect(&web); // never read
    let mut live = connect(&web);
    assert_eq!(next_json(&mut live)["type"], "scene");
    assert!(common::wait_until(Duration::from_secs(2), || web
        .stats()
        .clients
        == 2));
    for i in 0..2000 {
        web.publish(&big_update(i));
        // However far behind, no queue grows past its bound.
        assert!(web.stats().longest_queue <= 16);
    }
    let stats = web.stats();
    assert_eq!(stats.published, 2000);
    // The stalled page took at most its socket buffers' worth; the rest of
    // what it missed was dropped, oldest first.
    assert!(stats.dropped > 1000, "{stats:?}");
    // The live page ends with the newest update, and what it got came in order.
    let mut last = -1.0;
    loop {
        let m = next_json(&mut live);
        let t = m["time_s"].as_f64().unwrap();
        assert!(t > last, "{t} after {last}");
        last = t;
        if t == 1999.0 {
            break;
        }
    }
    web.shutdown();
}

#[test]
fn a_hundred_clients_are_bounded_and_do_not_slow_publish() {
    let web = WebViewer::start(local(), scene()).unwrap();
    // Connected, none reading.
    let mut held = Vec::new();
    let mut refused = 0;
    for _ in 0..100 {
        match try_connect(&web, Some(&own_origin(&web))) {
            Ok(ws) => held.push(ws),
            Err(e) => {
                assert_eq!(refusal(e).0, 503);
                refused += 1;
            }
        }
    }
    assert_eq!(held.len(), 8, "the default limit");
    assert_eq!(refused, 92);
    for i in 0..500 {
        web.publish(&big_update(i));
    }
    let stats = web.stats();
    assert_eq!((stats.published, stats.clients), (500, 8));
    assert!(stats.longest_queue <= ViewerConfig::default().queue);
    // Threads: one per stream, never one per attempt.
    assert!(
        web.threads() <= 8 + viewer::web::MAX_HTTP,
        "{}",
        web.threads()
    );
    web.shutdown();
}

#[test]
fn replay_sends_the_recorded_run_to_new_and_connected_pages() {
    let web = WebViewer::start(local(), scene()).unwrap();
    let mut early = connect(&web);
    assert_eq!(next_json(&mut early)["type"], "scene");
    for i in 0..5 {
        let mut u = update(i as f64, 0);
        u.images = vec![viewer::CameraImage::grey(0, 1, 1, vec![9])];
        web.publish(&u);
    }
    // The live stream carries the image.
    let live = next_json(&mut early);
    assert_eq!(live["images"][0]["grey"], "CQ==");
    assert_eq!(web.stats().recorded, 5);
    web.start_replay();
    // Ignored from now on.
    web.publish(&update(99.0, 0));
    let replay = loop {
        let m = next_json(&mut early);
        if m["type"] == "replay" {
            break m;
        }
    };
    let times: Vec<f64> = replay["updates"]
        .as_array()
        .unwrap()
        .iter()
        .map(|u| u["time_s"].as_f64().unwrap())
        .collect();
    assert_eq!(times, [0.0, 1.0, 2.0, 3.0, 4.0]);
    // The recording leaves the images out, but for the last ones.
    let with_images: Vec<usize> = replay["updates"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
        .filter(|(_, u)| !u["images"].as_array().unwrap().is_empty())
        .map(|(i, _)| i)
        .collect();
    assert_eq!(with_images, [4]);
    assert_eq!(replay["updates"][4]["images"][0]["grey"], "CQ==");
    let mut late = connect(&web);
    assert_eq!(next_json(&mut late)["type"], "scene");
    let again = next_json(&mut late);
    assert_eq!(again, replay);
    // serve_replay returns once told to stop.
    let stop = std::sync::atomic::AtomicBool::new(true);
    web.serve_replay(&stop);
}
