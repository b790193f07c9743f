//! `fsm sim` traces of the fixture machines in `tests/fixtures/sim/`, one
//! snapshot per fixture: every scenario of its `.sim` file, as JSON lines.
//!
//! The same fixtures and scenarios drive the code generator's equivalence
//! tests, so a change of semantics shows up here first.

use fsm_lang::interp::scenario::{Scenario, parse_scenarios};
use fsm_lang::interp::{TraceRecord, simulate};
use fsm_lang::model::Machine;
use std::path::{Path, PathBuf};

fn fixture_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/sim")
}

fn load(stem: &str) -> (Machine, Vec<Scenario>) {
    let path = fixture_dir().join(format!("{stem}.fsm"));
    let source = std::fs::read(&path).unwrap();
    let compiled = fsm_lang::compile(&path.display().to_string(), &source);
    let machine = compiled
        .machine
        .unwrap_or_else(|| panic!("{stem}.fsm does not compile: {:?}", compiled.diagnostics));
    let sim = std::fs::read_to_string(fixture_dir().join(format!("{stem}.sim"))).unwrap();
    let scenarios = parse_scenarios(&machine, &sim).unwrap_or_else(|e| panic!("{stem}.sim: {e}"));
    (machine, scenarios)
}

/// Long traces (the runaway loops) keep their first and last ten records.
fn render(records: &[TraceRecord]) -> String {
    const KEEP: usize = 10;
    let line = |r: &TraceRecord| serde_json::to_string(r).unwrap() + "\n";
    if records.len() <= 4 * KEEP {
        return records.iter().map(line).collect();
    }
    let mut out: String = records[..KEEP].iter().map(line).collect();
    out += &format!("... {} records ...\n", records.len() - 2 * KEEP);
    out.extend(records[records.len() - KEEP..].iter().map(line));
    out
}

fn traces(stem: &str) -> String {
    let (machine, scenarios) = load(stem);
    let mut out = String::new();
    for s in &scenarios {
        out += &format!("## {}: {}\n", s.name, s.args);
        out += &render(&simulate(&machine, &s.behaviour, &s.events));
        out.push('\n');
    }
    out
}

/// Snapshots live beside the fixtures, in `fixtures/sim/snapshots/`.
macro_rules! assert_traces {
    ($stem:literal) => {
        insta::with_settings!({ snapshot_path => "fixtures/sim/snapshots" }, {
            insta::assert_snapshot!(traces($stem));
        })
    };
}

#[test]
fn nested_traces() {
    assert_traces!("nested");
}

#[test]
fn dialog_traces() {
    assert_traces!("dialog");
}

#[test]
fn lifecycle_traces() {
    assert_traces!("lifecycle");
}

#[test]
fn tracker_traces() {
    assert_traces!("tracker");
}

/// Every fixture has scenarios, and every scenario file parses.
#[test]
fn every_fixture_has_scenarios() {
    let mut stems: Vec<String> = std::fs::read_dir(fixture_dir())
        .unwrap()
        .filter_map(|e| {
            let path = e.ok()?.path();
            (path.extension()? == "fsm").then(|| path.file_stem()?.to_str().map(String::from))?
        })
        .collect();
    stems.sort();
    assert_eq!(stems, ["dialog", "lifecycle", "nested", "tracker"]);
    for stem in stems {
        assert!(!load(&stem).1.is_empty(), "{stem}.sim has no scenarios");
    }
}

/// The nested fixture really has three levels.
#[test]
fn nested_fixture_is_three_levels_deep() {
    let (machine, _) = load("nested");
    assert_eq!(machine.states.iter().map(|s| s.depth).max(), Some(2));
}
