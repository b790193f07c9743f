//! Every figure the docs quote, by block name, with what computes it: the
//! registry of the figures command (`cargo run --release --example figures
//! -- [--check | --update] [--slow]`) and of the test that fails on a stale
//! figure (`tests/figures.rs`). The mechanism (marked blocks, check, update)
//! is [`report::figures`]; a new figure is one entry here and a marked
//! block in the doc that quotes it.

use report::figures::Figure;
use std::path::PathBuf;

/// The workspace root, under which the quoting docs are searched.
pub fn workspace_root() -> PathBuf {
    let machines = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    machines.parent().unwrap_or(machines).to_path_buf()
}

/// `text` as a fenced block of `lang`.
fn fenced(lang: &str, text: &str) -> String {
    format!("```{lang}\n{}\n```\n", text.trim_end())
}

/// Every quoted figure.
pub fn all() -> Vec<Figure> {
    vec![
        Figure::cheap("processes", "machines::wiring::processes_doc()", || {
            Ok(crate::wiring::processes_doc())
        }),
        Figure::cheap("can-frames", "drivers::can::load::frames_table()", || {
            Ok(drivers::can::load::frames_table())
        }),
        Figure::cheap("can-load", "drivers::can::load::load_table()", || {
            Ok(drivers::can::load::load_table())
        }),
        Figure::cheap(
            "experiment-6-3",
            "view::experiment::documented_results()",
            || Ok(fenced("text", &view::experiment::documented_results())),
        ),
        // Renders and tracks every scene: seconds in release, minutes in debug.
        Figure::slow("scenes", "tracking::scenes::table()", || {
            Ok(tracking::scenes::table())
        }),
        // Round trips between hosts: a timing, as root (network namespaces); the
        // test profile reuses the test build.
        Figure::measured(
            "board-latency",
            workspace_root(),
            &[
                "cargo",
                "run",
                "--profile",
                "test",
                "-p",
                "hosts",
                "--features",
                "zenoh",
                "--example",
                "board_latency",
                "--",
                "2000",
            ],
        ),
    ]
}
