//! The README's picture of the web viewer, from a real run: the whole
//! simulated rig (`machines::run::whole_rig`, the run `cargo run --release`
//! makes: the model operator inserts the peg, the tracker follows it with
//! three cameras), fed to the viewer through `machines::world::display`
//! as the `rig` binary feeds it, recorded and served as a replay, then shot
//! with headless Chromium.
//!
//! `cargo run --release -p viewer --example screenshot` writes
//! `docs/viewer.png` (`OUT=path` writes elsewhere; `SEED=n` picks the run;
//! `SERVE=1` keeps serving the replay for a look by hand until Ctrl-C).

use machines::run::whole_rig as scenario;
use machines::world::display;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use viewer::{ViewerConfig, WebViewer};

const WINDOW: (u32, u32) = (1400, 900);

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut rig = scenario::WholeRig::default();
    if let Some(seed) = std::env::var_os("SEED") {
        rig.seed = seed.to_string_lossy().parse()?;
    }
    let cell = rig.workcell();
    let mut feed = display::Feed::new(&cell);
    let (mut updates, mut shown) = (Vec::new(), 0);
    let outcome = scenario::run(&rig, |p| {
        if p.view_version != shown {
            shown = p.view_version;
            updates.push(feed.update(p));
        }
    })?;
    println!(
        "ran the whole rig (seed {}): {:.2} s, {} view updates, peg inserted: {}",
        rig.seed,
        outcome.seconds,
        updates.len(),
        outcome.inserted()
    );

    let web = WebViewer::replay_of(ViewerConfig::default(), display::scene(&cell), &updates)?;
    println!("replay of the run at {}", web.url());
    if std::env::var_os("SERVE").is_some() {
        let stop = std::sync::atomic::AtomicBool::new(false);
        web.serve_replay(&stop);
        return Ok(());
    }
    let out = std::env::var_os("OUT")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/viewer.png"));
    let chromium = ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .find(|c| {
            Command::new(c)
                .arg("--version")
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .status()
                .is_ok_and(|s| s.success())
        })
        .ok_or("chromium not found (.ci/install-deps installs it)")?;
    let profile = std::env::temp_dir().join(format!("viewer-screenshot-{}", std::process::id()));
    let status = Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--disable-background-networking",
            "--hide-scrollbars",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--window-size={},{}", WINDOW.0, WINDOW.1))
        .arg("--virtual-time-budget=6000")
        .arg(format!("--screenshot={}", out.display()))
        .arg(format!(
            "{}?view=overview&click=teleop/Teleoperating",
            web.url()
        ))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()?;
    let _ = std::fs::remove_dir_all(&profile);
    if !status.success() || !out.exists() {
        return Err(format!("chromium failed ({status}) to write {}", out.display()).into());
    }
    println!("wrote {}", out.display());
    web.shutdown();
    Ok(())
}
