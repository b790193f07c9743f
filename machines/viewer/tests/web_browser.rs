//! The web viewer in headless Chromium: the page loads, receives poses,
//! switches views (a new camera, as the switch-camera event sends), toggles
//! wireframe, and the screenshots show the object where the camera puts it.
//!
//! Chromium missing: a failure when `CI` is set, a skip otherwise.

mod common;

use common::{ChildGuard, TempDir};
use image::RgbImage;
use nalgebra::{Isometry3, Point3};
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Duration;
use viewer::{Camera, Mesh, Scene, SceneObject, ViewUpdate, WebViewer};

const COLOUR: [u8; 3] = [240, 120, 20];
const PEG_COLOUR: [u8; 3] = [40, 200, 60];
/// The peg runs through the box along z, 0.05 m out of either face, offset
/// in y so the box's centre stays in sight.
const PEG_HALF: [f64; 3] = [0.01, 0.01, 0.1];
const PEG_Y: f64 = 0.03;
const BACKGROUND: [u8; 3] = [30, 34, 38];
const WINDOW: (u32, u32) = (1200, 800);
const HALF: f64 = 0.05;

/// Two viewpoints looking along world +z from 0.5 m, the second shifted
/// 0.1 m sideways, so the box lands in a different place.
fn cameras() -> [Camera; 2] {
    [
        Camera::new(0, Isometry3::translation(0.0, 0.0, -0.5)),
        Camera::new(1, Isometry3::translation(0.1, 0.0, -0.5)),
    ]
}

/// Where the page draws a camera-frame point: canvas `w x h` at the top left,
/// principal point at its centre, vertical field of view `fov_y_deg`.
fn project(cam: &Camera, world: Point3<f64>, w: f64, h: f64) -> (f64, f64) {
    let p = cam.pose.inverse() * world;
    let f = (h / 2.0) / (cam.fov_y_deg.to_radians() / 2.0).tan();
    (w / 2.0 + f * p.x / p.z, h / 2.0 + f * p.y / p.z)
}

struct Shot {
    dom: String,
    image: RgbImage,
}

impl Shot {
    fn attr(&self, name: &str) -> Option<String> {
        let key = format!("data-{name}=\"");
        let start = self.dom.find(&key)? + key.len();
        let end = self.dom[start..].find('"')? + start;
        Some(self.dom[start..end].to_string())
    }

    /// The workcell canvas in the screenshot: 60% of the window's width,
    /// 62% of its height, at the top left. (The DOM dump may be taken at
    /// another viewport size than the screenshot, so its `data-canvas` is
    /// not used.)
    fn canvas(&self) -> (f64, f64) {
        let (w, h) = self.image.dimensions();
        ((f64::from(w) * 0.6).round(), (f64::from(h) * 0.62).round())
    }

    /// Pixels of the canvas for which `pred` holds, and their mean place.
    fn find(&self, pred: impl Fn([u8; 3]) -> bool) -> (usize, (f64, f64)) {
        let (w, h) = self.canvas();
        self.find_in((0, 0, w as u32, h as u32), pred)
    }

    fn find_in(
        &self,
        (x0, y0, x1, y1): (u32, u32, u32, u32),
        pred: impl Fn([u8; 3]) -> bool,
    ) -> (usize, (f64, f64)) {
        let (mut n, mut sx, mut sy) = (0usize, 0.0, 0.0);
        for y in y0..y1.min(self.image.height()) {
            for x in x0..x1.min(self.image.width()) {
                if pred(self.image.get_pixel(x, y).0) {
                    n += 1;
                    sx += f64::from(x);
                    sy += f64::from(y);
                }
            }
        }
        let k = n.max(1) as f64;
        (n, (sx / k, sy / k))
    }

    fn pixel(&self, (u, v): (f64, f64)) -> [u8; 3] {
        self.image.get_pixel(u as u32, v as u32).0
    }

    /// Whether the canvas part of the screenshot has anything but background
    /// (the DOM is dumped and the screenshot taken at different moments).
    fn drew_something(&self) -> bool {
        let (w, h) = self.canvas();
        (0..h as u32).any(|y| (0..w as u32).any(|x| !is_background(self.image.get_pixel(x, y).0)))
    }

    /// Pixels of the object's hue (orange, in any shade) in the canvas.
    fn object_pixels(&self) -> usize {
        let (w, h) = self.canvas();
        let mut n = 0;
        for y in 0..h as u32 {
            for x in 0..w as u32 {
                if is_object(self.image.get_pixel(x, y).0) {
                    n += 1;
                }
            }
        }
        n
    }
}

fn is_object([r, g, b]: [u8; 3]) -> bool {
    r > 120 && r > g + 30 && g > b + 20
}

fn is_peg([r, g, b]: [u8; 3]) -> bool {
    // Any shade: the peg's side is seen at a grazing angle.
    g > 50 && g > r + 25 && g > b + 25
}

/// Any peg pixel within 2 px of `at`.
fn peg_near(shot: &Shot, (u, v): (f64, f64)) -> bool {
    (-2..=2).any(|dy| (-2..=2).any(|dx| is_peg(shot.pixel((u + f64::from(dx), v + f64::from(dy))))))
}

fn is_background(p: [u8; 3]) -> bool {
    p.iter().zip(BACKGROUND).all(|(a, b)| a.abs_diff(b) <= 3)
}

/// `budget_ms`: the virtual time Chromium gives the page before the shot.
fn shoot(chromium: &std::path::Path, url: &str, tmp: &TempDir, tag: &str, budget_ms: u32) -> Shot {
    let png = tmp.path().join(format!("{tag}.png"));
    let profile = TempDir::new(&format!("chromium-{tag}"));
    let child = Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .arg(format!("--window-size={},{}", WINDOW.0, WINDOW.1))
        .arg(format!("--virtual-time-budget={budget_ms}"))
        .arg(format!("--screenshot={}", png.display()))
        .arg("--dump-dom")
        .arg(url)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("start chromium");
    let mut guard = ChildGuard::new(child);
    // Read the DOM on another thread so a hung browser can be killed.
    let mut stdout = guard.0.as_mut().and_then(|c| c.stdout.take()).unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut stdout, &mut s);
        s
    });
    assert!(
        guard.wait_for(Duration::from_secs(40)),
        "chromium did not finish ({tag})"
    );
    let dom = reader.join().unwrap();
    let image = image::open(&png)
        .unwrap_or_else(|e| panic!("screenshot {}: {e}", png.display()))
        .to_rgb8();
    assert_eq!(image.dimensions(), WINDOW, "screenshot size");
    // For a look by hand: VIEWER_TEST_SHOTS=/some/dir keeps the screenshots.
    if let Some(dir) = std::env::var_os("VIEWER_TEST_SHOTS") {
        let _ = std::fs::copy(&png, std::path::Path::new(&dir).join(format!("{tag}.png")));
    }
    Shot { dom, image }
}

/// A shot in which the page shows `camera` in `mode`.
fn shot_showing(
    chromium: &std::path::Path,
    url: &str,
    tmp: &TempDir,
    tag: &str,
    camera: &str,
    mode: &str,
) -> Shot {
    shot_where(chromium, url, tmp, tag, |shot| {
        shot.attr("camera").as_deref() == Some(camera)
            && shot.attr("mode").as_deref() == Some(mode)
            && shot.drew_something()
    })
}

/// A shot of a page that has had an update and for which `ready` holds.
/// Headless Chromium takes its screenshot when virtual time runs out, which
/// on a loaded machine can come before the stream's first update: then it
/// is asked again, with more time each try.
fn shot_where(
    chromium: &std::path::Path,
    url: &str,
    tmp: &TempDir,
    tag: &str,
    ready: impl Fn(&Shot) -> bool,
) -> Shot {
    let mut last = None;
    for attempt in 0..5 {
        let budget_ms = 2000 * (attempt + 1);
        let shot = shoot(chromium, url, tmp, &format!("{tag}-{attempt}"), budget_ms);
        let updates: u64 = shot
            .attr("updates")
            .and_then(|u| u.parse().ok())
            .unwrap_or(0);
        if updates >= 1 && ready(&shot) {
            return shot;
        }
        eprintln!("attempt {attempt}: page not ready yet ({tag}), again");
        last = Some(shot);
    }
    let dom = last.map(|s| s.dom).unwrap_or_default();
    panic!("page never got ready ({tag}):\n{dom}");
}

#[test]
fn page_receives_poses_switches_views_and_toggles_wireframe() {
    let Some(chromium) = common::require(
        "chromium",
        &["chromium", "chromium-browser", "google-chrome"],
    ) else {
        return;
    };
    let scene = Scene {
        objects: vec![
            SceneObject {
                name: "box".into(),
                mesh: Mesh::cuboid([HALF; 3]),
                colour: COLOUR,
            },
            SceneObject {
                name: "peg".into(),
                mesh: Mesh::cuboid(PEG_HALF),
                colour: PEG_COLOUR,
            },
        ],
        ..Default::default()
    };
    let web = Arc::new(WebViewer::start("127.0.0.1:0".parse().unwrap(), scene).unwrap());
    let cams = cameras();
    let current = Arc::new(AtomicUsize::new(0));
    let stop = Arc::new(AtomicBool::new(false));
    // The rig side: a stream of updates at 50 Hz with the current camera.
    let publisher = {
        let (web, current, stop) = (web.clone(), current.clone(), stop.clone());
        std::thread::spawn(move || {
            let mut k = 0u32;
            while !stop.load(Ordering::Relaxed) {
                web.publish(&ViewUpdate {
                    time_s: f64::from(k) * 0.02,
                    camera: cams[current.load(Ordering::Relaxed)],
                    poses: vec![
                        ("box".into(), Isometry3::identity()),
                        ("peg".into(), Isometry3::translation(0.0, PEG_Y, 0.0)),
                    ],
                    states: vec![
                        ("teleop".into(), "Teleoperating".into()),
                        (
                            "view".into(),
                            format!("Camera-{}", current.load(Ordering::Relaxed)),
                        ),
                    ],
                    ..Default::default()
                });
                k += 1;
                std::thread::sleep(Duration::from_millis(20));
            }
        })
    };
    let tmp = TempDir::new("browser");
    // The view controller's camera, not the overview.
    let url = format!("{}?view=rig", web.url());

    let first = shot_showing(&chromium, &url, &tmp, "solid-0", "0", "solid");
    assert!(
        first.dom.contains("Teleoperating"),
        "supervisor states not shown"
    );
    let (w, h) = first.canvas();
    let centre0 = project(&cams[0], Point3::origin(), w, h);
    assert!(
        is_object(first.pixel(centre0)),
        "no object at {centre0:?}: {:?}",
        first.pixel(centre0)
    );
    assert!(is_background(first.pixel((5.0, 5.0))));
    // The box's front face spans +-HALF at 0.45 m: its corner, just inside.
    let inside = project(&cams[0], Point3::new(HALF * 0.9, HALF * 0.9, -HALF), w, h);
    let outside = project(&cams[0], Point3::new(HALF * 1.2, HALF * 1.2, -HALF), w, h);
    assert!(is_object(first.pixel(inside)) && is_background(first.pixel(outside)));

    // Switch views: the rig now sends the other camera.
    current.store(1, Ordering::Relaxed);
    std::thread::sleep(Duration::from_millis(100));
    let second = shot_showing(&chromium, &url, &tmp, "solid-1", "1", "solid");
    let centre1 = project(&cams[1], Point3::origin(), w, h);
    assert!((centre1.0 - centre0.0).abs() > 100.0);
    assert!(is_object(second.pixel(centre1)));
    assert!(is_background(second.pixel(centre0)), "old view still drawn");
    assert_ne!(first.image, second.image);
    assert!(second.dom.contains("Camera-1"));
    // Depth is per pixel: the peg's side shows where it stands out in front
    // of the box's face (a painter's sort by face would paint the face over
    // it), and not where it is inside the box.
    let side = |z: f64| project(&cams[1], Point3::new(PEG_HALF[0], PEG_Y, z), w, h);
    let (out_front, inside_box) = (side(-0.08), side(0.0));
    assert!(
        is_peg(second.pixel(out_front)),
        "{:?}",
        second.pixel(out_front)
    );
    assert!(
        is_object(second.pixel(inside_box)),
        "{:?}",
        second.pixel(inside_box)
    );

    // Hidden-line wireframe: the face interior is background, the outline is
    // drawn in the object's colour.
    let wire = shot_showing(
        &chromium,
        &format!("{url}&mode=wire"),
        &tmp,
        "wire-1",
        "1",
        "wire",
    );
    assert!(is_background(wire.pixel(centre1)), "wireframe face filled");
    let (solid_px, wire_px) = (second.object_pixels(), wire.object_pixels());
    assert!(wire_px > 50, "no wireframe lines ({wire_px} pixels)");
    assert!(
        wire_px * 4 < solid_px,
        "wireframe {wire_px} vs solid {solid_px} object pixels"
    );
    // Hidden lines: the peg's edge shows in front of the box, not inside it.
    let edge = |z: f64| {
        let y = PEG_Y + PEG_HALF[1];
        project(&cams[1], Point3::new(PEG_HALF[0], y, z), w, h)
    };
    assert!(peg_near(&wire, edge(-0.08)), "visible peg edge missing");
    assert!(!peg_near(&wire, edge(0.0)), "hidden peg edge drawn");

    // The toggle (the `w` key, pressed through the page's own handler) from
    // wireframe back to solid.
    let toggled = shot_showing(
        &chromium,
        &format!("{url}&mode=wire&press=w"),
        &tmp,
        "toggled-1",
        "1",
        "solid",
    );
    assert!(is_object(toggled.pixel(centre1)), "toggle did not shade");

    stop.store(true, Ordering::Relaxed);
    publisher.join().unwrap();
    assert!(web.stats().published > 0);
}

fn chromium_or_skip() -> Option<std::path::PathBuf> {
    common::require(
        "chromium",
        &["chromium", "chromium-browser", "google-chrome"],
    )
}

/// A rig-side thread publishing `make(k)` at 50 Hz until dropped.
struct Publisher {
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Publisher {
    fn start(web: Arc<WebViewer>, make: impl Fn(u32) -> ViewUpdate + Send + 'static) -> Publisher {
        let stop = Arc::new(AtomicBool::new(false));
        let s = stop.clone();
        let thread = std::thread::spawn(move || {
            let mut k = 0;
            while !s.load(Ordering::Relaxed) {
                web.publish(&make(k));
                k += 1;
                std::thread::sleep(Duration::from_millis(20));
            }
        });
        Publisher {
            stop,
            thread: Some(thread),
        }
    }
}

impl Drop for Publisher {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

const CHART: &[u8] = b"Idle:\n (--) Start -> Working\nWorking:\n (--) Stop -> Idle\n{\n  Align:\n   (--) Aligned -> Insert\n  Insert:\n   (--) Inserted -> Idle\n}\n";

/// The `class` of the statechart box of `state`.
fn box_classes(dom: &str, state: &str) -> String {
    let at = dom
        .find(&format!("data-state=\"{state}\""))
        .unwrap_or_else(|| panic!("no box for {state}"));
    let tag = &dom[dom[..at].rfind('<').unwrap()..at];
    tag.split("class=\"")
        .nth(1)
        .and_then(|c| c.split('"').next())
        .unwrap_or("")
        .to_string()
}

/// The states a trace goes through, and the transition into each.
const TRACE: [(&str, &str, &str); 3] = [
    ("Idle", "Inserted", "Insert"),
    ("Align", "Start", "Idle"),
    ("Insert", "Aligned", "Align"),
];

#[test]
fn shown_states_and_the_statechart_follow_the_trace() {
    let Some(chromium) = chromium_or_skip() else {
        return;
    };
    let scene = Scene {
        objects: vec![SceneObject {
            name: "box".into(),
            mesh: Mesh::cuboid([HALF; 3]),
            colour: COLOUR,
        }],
        charts: vec![viewer::Chart::from_source("task", "task.fsm", CHART).unwrap()],
        ..Default::default()
    };
    let web = Arc::new(WebViewer::start("127.0.0.1:0".parse().unwrap(), scene).unwrap());
    let step = Arc::new(AtomicUsize::new(1));
    let _publisher = {
        let step = step.clone();
        Publisher::start(web.clone(), move |k| {
            let (to, event, from) = TRACE[step.load(Ordering::Relaxed)];
            ViewUpdate {
                time_s: f64::from(k) * 0.02,
                camera: cameras()[0],
                states: vec![("task".into(), to.into())],
                // The trace record of the step into `to`, sent once with the
                // update after it fired, as the rig's adapter sends them.
                transitions: if k % 10 == 0 {
                    vec![viewer::Transition {
                        machine: "task".into(),
                        event: event.into(),
                        from: from.into(),
                        to: to.into(),
                    }]
                } else {
                    vec![]
                },
                ..Default::default()
            }
        })
    };
    let tmp = TempDir::new("charts");
    let chart_attr = |shot: &Shot, name: &str| -> Option<String> {
        // The chart's own `data-` attributes, on its opening tag.
        let start = shot.dom.find("class=\"chart\"")?;
        let tag_end = shot.dom[start..].find('>')? + start;
        let tag = &shot.dom[start..tag_end];
        let key = format!("data-{name}=\"");
        let a = tag.find(&key)? + key.len();
        Some(tag[a..].split('"').next()?.to_string())
    };
    for (n, &(state, event, from)) in TRACE.iter().enumerate().skip(1) {
        step.store(n, Ordering::Relaxed);
        std::thread::sleep(Duration::from_millis(100));
        let url = format!("{}?view=rig&click=task/Working", web.url());
        let shot = shot_where(&chromium, &url, &tmp, &format!("chart-{n}"), |s| {
            chart_attr(s, "last").is_some_and(|l| !l.is_empty())
                && chart_attr(s, "active").as_deref() == Some(state)
        });
        // The states table shows the trace's state.
        assert!(
            shot.dom
                .contains(&format!("<td class=\"state\">{state}</td>")),
            "state {state} not in the table"
        );
        assert_eq!(
            shot.attr("active").as_deref(),
            Some(format!("task={state}").as_str())
        );
        // The leaf is highlighted, and its ancestor too; the last transition
        // is the trace's.
        let classes = box_classes(&shot.dom, state);
        assert!(
            classes.split(' ').any(|c| c == "active") && classes.split(' ').any(|c| c == "to"),
            "{state} not highlighted and marked entered: {classes}"
        );
        assert!(box_classes(&shot.dom, from).split(' ').any(|c| c == "from"));
        assert_eq!(chart_attr(&shot, "ancestors").as_deref(), Some("Working"));
        assert_eq!(
            chart_attr(&shot, "last"),
            Some(format!("{from}|{event}|{state}"))
        );
        let working = box_classes(&shot.dom, "Working");
        assert!(
            working.split(' ').any(|c| c == "active-anc"),
            "ancestor not marked: {working}"
        );
        // The click lists Working's effective rows: Stop, and inherited
        // nothing else; Start is Idle's.
        assert!(
            shot.dom.contains("task / Working: 1 rows") && shot.dom.contains("Stop -&gt; Idle"),
            "rows not listed:\n{}",
            shot.dom
        );
        // The highlighted box is drawn in the highlight colour.
        let (lit, _) = shot.find_in((720, 0, 1200, 800), |[r, g, b]| {
            r > 220 && (190..=215).contains(&g) && (90..=125).contains(&b)
        });
        assert!(lit > 50, "no highlighted box in the panel ({lit} px)");
    }
}

/// The camera panel test's picture: one grey level.
const GREY: u8 = 77;

fn arm_colour([r, g, b]: [u8; 3]) -> bool {
    // Not the frusta's light blue.
    b > 120 && g < 150 && b > r + 40
}

fn overlay_colour([r, g, b]: [u8; 3]) -> bool {
    g > 200 && r < 120 && b < 140
}

/// Two links of an "arm" turning about world z at the origin, by `q`.
fn arm_poses(q: f64) -> Vec<(String, Isometry3<f64>)> {
    let turn = Isometry3::rotation(nalgebra::Vector3::z() * q);
    vec![
        ("link1".into(), turn),
        ("link2".into(), turn * Isometry3::translation(0.0, 0.0, 0.0)),
    ]
}

/// A rig camera 0.6 m above the peg, looking down.
fn rig_camera() -> viewer::SceneCamera {
    viewer::SceneCamera {
        name: "above".into(),
        pose: Isometry3::from_parts(
            nalgebra::Translation3::new(0.0, 0.0, 0.6),
            nalgebra::UnitQuaternion::from_axis_angle(
                &nalgebra::Vector3::x_axis(),
                std::f64::consts::PI,
            ),
        ),
        focal_px: 500.0,
        width: 320,
        height: 240,
    }
}

#[test]
fn the_arm_moves_between_two_frames_and_the_cameras_show_the_overlay() {
    let Some(chromium) = chromium_or_skip() else {
        return;
    };
    let scene = Scene {
        objects: vec![
            SceneObject {
                name: "link1".into(),
                mesh: Mesh::segment([0.0, 0.0, 0.0], [0.15, 0.0, 0.0], 0.015),
                colour: [60, 110, 230],
            },
            SceneObject {
                name: "link2".into(),
                mesh: Mesh::segment([0.15, 0.0, 0.0], [0.15, 0.1, 0.0], 0.015),
                colour: [60, 110, 230],
            },
            SceneObject {
                name: "peg".into(),
                mesh: Mesh::cuboid([0.02, 0.02, 0.02]),
                colour: COLOUR,
            },
        ],
        cameras: vec![rig_camera()],
        ..Default::default()
    };
    let web = Arc::new(WebViewer::start("127.0.0.1:0".parse().unwrap(), scene).unwrap());
    let q = Arc::new(std::sync::Mutex::new(0.0f64));
    let _publisher = {
        let q = q.clone();
        Publisher::start(web.clone(), move |k| {
            let mut poses = arm_poses(*q.lock().unwrap());
            // The tracker is 1 cm off the truth.
            poses.push(("peg".into(), Isometry3::translation(-0.08, 0.01, 0.0)));
            ViewUpdate {
                time_s: f64::from(k) * 0.02,
                // Looking down from above at the arm's plane.
                camera: Camera::new(0, rig_camera().pose),
                poses,
                true_poses: vec![("peg".into(), Isometry3::translation(-0.08, 0.0, 0.0))],
                signals: vec![("tracking error (mm)".into(), 10.0)],
                // A flat grey picture from the camera, now and then.
                images: if k % 5 == 0 {
                    vec![viewer::CameraImage::grey(0, 64, 48, vec![GREY; 64 * 48])]
                } else {
                    vec![]
                },
                ..Default::default()
            }
        })
    };
    let tmp = TempDir::new("arm");
    let url = format!("{}?view=rig", web.url());
    let ready = |s: &Shot| {
        s.attr("overlay").is_some_and(|o| !o.is_empty() && o != "0")
            && s.attr("images").as_deref() == Some("1")
    };
    let before = shot_where(&chromium, &url, &tmp, "arm-0", ready);
    *q.lock().unwrap() = std::f64::consts::FRAC_PI_2;
    std::thread::sleep(Duration::from_millis(100));
    let after = shot_where(&chromium, &url, &tmp, "arm-1", ready);
    let (n0, c0) = before.find(arm_colour);
    let (n1, c1) = after.find(arm_colour);
    assert!(n0 > 100 && n1 > 100, "arm not drawn: {n0}, {n1} px");
    let moved = ((c1.0 - c0.0).powi(2) + (c1.1 - c0.1).powi(2)).sqrt();
    assert!(moved > 40.0, "the arm moved {moved} px: {c0:?} -> {c1:?}");
    // The tracking error is shown.
    assert!(
        before.dom.contains("tracking error peg: 10.00 mm"),
        "no error shown"
    );
    // The camera panel: the overlay (the tracker's model, green) drawn in
    // the panel, right of the workcell canvas.
    let (green, _) = before.find_in((720, 0, 1200, 800), overlay_colour);
    assert!(green > 30, "no overlay in the camera panel ({green} px)");
    assert!(before.dom.contains("data-camera=\"0\""));
    // Under the overlay, the camera's own picture.
    let (grey, _) = before.find_in((720, 0, 1200, 800), |p| p == [GREY; 3]);
    assert!(grey > 1000, "the camera image is not shown ({grey} px)");
    // The plots got the signal.
    assert!(before.dom.contains("data-signals=\"tracking error (mm)\""));
}

#[test]
fn the_replay_slider_moves_the_scene_back() {
    let Some(chromium) = chromium_or_skip() else {
        return;
    };
    let scene = Scene {
        objects: vec![SceneObject {
            name: "box".into(),
            mesh: Mesh::cuboid([HALF; 3]),
            colour: COLOUR,
        }],
        ..Default::default()
    };
    // The box travels from 0.1 m left to 0.1 m right over the run.
    let updates: Vec<ViewUpdate> = (0..50)
        .map(|k| ViewUpdate {
            time_s: f64::from(k) * 0.1,
            camera: cameras()[0],
            poses: vec![(
                "box".into(),
                Isometry3::translation(-0.1 + 0.2 * f64::from(k) / 49.0, 0.0, 0.0),
            )],
            states: vec![("task".into(), format!("Step-{k}"))],
            ..Default::default()
        })
        .collect();
    let web = WebViewer::replay_of(viewer::ViewerConfig::default(), scene, &updates).unwrap();
    let tmp = TempDir::new("replay");
    let end = shot_where(
        &chromium,
        &format!("{}?view=rig", web.url()),
        &tmp,
        "end",
        |s| s.attr("replay").as_deref() == Some("49"),
    );
    let start = shot_where(
        &chromium,
        &format!("{}?view=rig&seek=0", web.url()),
        &tmp,
        "start",
        |s| s.attr("replay").as_deref() == Some("0"),
    );
    assert_eq!(start.attr("time").as_deref(), Some("0.000"));
    assert!(start.dom.contains("Step-0") && end.dom.contains("Step-49"));
    let (w, h) = end.canvas();
    let at = |x: f64| project(&cameras()[0], Point3::new(x, 0.0, -HALF), w, h);
    assert!(is_object(end.pixel(at(0.1))) && is_background(end.pixel(at(-0.1))));
    assert!(
        is_object(start.pixel(at(-0.1))) && is_background(start.pixel(at(0.1))),
        "the slider did not move the box back"
    );
}

/// A real run of the whole simulated rig (2 s of it: the tracker locks on,
/// the operator starts its reach), fed to the viewer as the `rig` binary
/// feeds it, through `machines::world::display`: the scene and every
/// update. Run once for all the tests that look at it.
fn real_run() -> &'static (Scene, Vec<ViewUpdate>) {
    use machines::run::whole_rig as scenario;
    use machines::world::display;
    static RUN: std::sync::OnceLock<(Scene, Vec<ViewUpdate>)> = std::sync::OnceLock::new();
    RUN.get_or_init(|| {
        let rig = scenario::WholeRig {
            limit_s: 2.0,
            ..scenario::WholeRig::default()
        };
        let cell = rig.workcell();
        let mut feed = display::Feed::new(&cell);
        let (mut updates, mut shown) = (Vec::new(), 0);
        scenario::run(&rig, |p| {
            if p.view_version != shown {
                shown = p.view_version;
                updates.push(feed.update(p));
            }
        })
        .expect("the whole rig runs");
        (display::scene(&cell), updates)
    })
}

/// `NAME=COUNT;...` as the plots canvas reports its points per signal.
fn plotted(shot: &Shot, name: &str) -> usize {
    let counts = shot.attr("counts").unwrap_or_default();
    counts
        .split(';')
        .find_map(|c| c.strip_prefix(&format!("{name}=")))
        .and_then(|n| n.parse().ok())
        .unwrap_or(0)
}

/// The tracker's overlay colours (`tracker::overlay`): the model in its lock
/// state's colour, control points and the edges found.
fn tracker_overlay_colour([r, g, b]: [u8; 3]) -> bool {
    let hi = r.max(g).max(b);
    let lo = r.min(g).min(b);
    hi > 180 && hi - lo > 120
}

#[test]
fn a_real_run_fills_the_plots_the_camera_panel_and_marks_the_last_transition() {
    let Some(chromium) = chromium_or_skip() else {
        return;
    };
    let (scene, updates) = real_run();
    let web =
        WebViewer::replay_of(viewer::ViewerConfig::default(), scene.clone(), updates).unwrap();
    let tmp = TempDir::new("real");
    let last = updates.len() - 1;
    let shot = shot_where(&chromium, &web.url(), &tmp, "real", |s| {
        s.attr("replay") == Some(last.to_string())
    });
    // The reflected force and the cycle time are plotted, the cycle time
    // on a log axis.
    assert!(
        plotted(&shot, "reflected force (N)") > 20,
        "{:?}",
        shot.attr("counts")
    );
    assert!(
        plotted(&shot, "cycle time (ms)") > 20,
        "{:?}",
        shot.attr("counts")
    );
    assert_eq!(shot.attr("log-axes").as_deref(), Some("cycle time (ms)"));
    // The camera panel shows the three cameras' images as the tracker drew
    // them, with its model over them.
    assert_eq!(shot.dom.matches("data-source=\"tracker\"").count(), 3);
    let (overlay, _) = shot.find_in((720, 0, 1200, 800), tracker_overlay_colour);
    assert!(
        overlay > 100,
        "no tracker overlay in the camera panel ({overlay} px)"
    );
    // Each statechart marks the last transition its supervisor fired.
    let mut marked = Vec::new();
    for machine in ["teleop", "tracker", "view"] {
        let Some(t) = updates
            .iter()
            .flat_map(|u| &u.transitions)
            .rev()
            .find(|t| t.machine == machine)
        else {
            continue;
        };
        marked.push(machine);
        let chart = shot
            .dom
            .find(&format!("data-machine=\"{machine}\""))
            .map(|i| &shot.dom[i..])
            .unwrap();
        let tag = &chart[..chart.find('>').unwrap()];
        let mark = format!("data-last=\"{}|{}|{}\"", t.from, t.event, t.to);
        assert!(tag.contains(&mark), "{machine}: no {mark} in {tag}");
        // The box of the state it went to is outlined (found by its folded
        // name, as the page matches trace names to the dialog's spelling).
        let key = format!("data-key=\"{}\"", t.to.to_lowercase().replace('-', "_"));
        let at = chart.find(&key).unwrap_or_else(|| panic!("no box {key}"));
        let open = &chart[chart[..at].rfind('<').unwrap()..at];
        assert!(
            open.split('"')
                .any(|c| c.split_whitespace().any(|w| w == "to")),
            "{machine}: {} not marked: {open}",
            t.to
        );
    }
    assert!(
        marked.contains(&"tracker") && marked.len() >= 2,
        "{marked:?}"
    );
    // The lock state badges each tracked object.
    let locks = shot.attr("locks").unwrap_or_default();
    assert!(locks.contains("peg=") && locks.contains("hole="), "{locks}");
}

#[test]
fn the_lock_badge_and_the_loss_banner_follow_a_planted_loss() {
    let Some(chromium) = chromium_or_skip() else {
        return;
    };
    let (scene, run) = real_run();
    // The real run's updates with the peg's lock planted Lost over a
    // stretch in the middle (as the tracker reports a pose it lost).
    let n = run.len();
    let (from, to) = (n / 2, n / 2 + 10);
    let updates: Vec<ViewUpdate> = run
        .iter()
        .enumerate()
        .map(|(i, u)| {
            let mut u = u.clone();
            if (from..to).contains(&i) {
                for (name, state) in &mut u.locks {
                    if name == "peg" {
                        *state = "Lost".into();
                    }
                }
            }
            u
        })
        .collect();
    let peg = |u: &ViewUpdate| {
        u.locks
            .iter()
            .find(|(n, _)| n == "peg")
            .map(|(_, s)| s.clone())
    };
    let (before, after) = (from - 1, n - 1);
    for i in [before, after] {
        assert!(
            peg(&updates[i]).is_some_and(|s| s != "Lost"),
            "the real run lost the peg at {i}"
        );
    }
    let web =
        WebViewer::replay_of(viewer::ViewerConfig::default(), scene.clone(), &updates).unwrap();
    let tmp = TempDir::new("loss");
    let at = |i: usize, tag: &str| {
        let url = format!("{}?view=rig&seek={i}", web.url());
        shot_where(&chromium, &url, &tmp, tag, |s| {
            s.attr("replay") == Some(i.to_string())
        })
    };
    let badge = |s: &Shot| {
        let i = s.dom.find("class=\"badge ")?;
        let tail = &s.dom[i..];
        let key = "data-lock=\"";
        let j = tail.find(key)? + key.len();
        let end = tail[j..].find('"')? + j;
        Some((tail[..40].to_string(), tail[j..end].to_string()))
    };
    let lost_banner = |s: &Shot| s.find(|[r, g, b]| r > 160 && g < 50 && b < 50).0;

    let ok = at(before, "before");
    assert_eq!(ok.attr("lost").as_deref(), Some(""));
    assert!(
        !ok.dom.contains("data-lock=\"Lost\""),
        "Lost before the loss"
    );
    let lost = at(from + 5, "lost");
    assert_eq!(lost.attr("lost").as_deref(), Some("peg"));
    assert!(
        lost.dom.contains("data-object=\"peg\" data-lock=\"Lost\""),
        "{:?}",
        badge(&lost)
    );
    assert!(lost.dom.contains("TRACKER LOST: peg"));
    assert!(
        lost_banner(&lost) > 200,
        "no red banner or badge ({} px)",
        lost_banner(&lost)
    );
    assert!(lost_banner(&ok) < lost_banner(&lost) / 4);
    // The tracking-error plot marks the lost stretch.
    let marks: usize = lost
        .attr("lost-marks")
        .and_then(|m| m.parse().ok())
        .unwrap_or(0);
    assert!(marks >= 5, "{marks} lost marks");
    let back = at(after, "after");
    assert_eq!(back.attr("lost").as_deref(), Some(""));
    assert!(back.dom.contains(&format!(
        "data-object=\"peg\" data-lock=\"{}\"",
        peg(&updates[after]).unwrap()
    )));
}
