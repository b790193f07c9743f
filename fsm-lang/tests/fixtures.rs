//! Walks `tests/fixtures/ok/` and `tests/fixtures/err/`.
//!
//! - `ok/*.fsm` compile with no error; their effective tables, their warnings
//!   and their formatted text are snapshots; formatting is idempotent and
//!   keeps the model.
//! - `err/*.fsm` hold one rule each; every `! expect: CODE LINE:COL` line in
//!   the file must match a diagnostic, and the rendered diagnostics are a
//!   snapshot.

mod common;

use fsm_lang::diag::Severity;
use std::path::{Path, PathBuf};

fn fixtures(kind: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(kind);
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "fsm"))
        .collect();
    files.sort();
    files
}

fn stem(p: &Path) -> String {
    p.file_stem().unwrap().to_string_lossy().into_owned()
}

/// Diagnostics render with the path as given; keep snapshots independent of
/// where the checkout is.
fn display_name(p: &Path) -> String {
    format!("{}.fsm", stem(p))
}

#[test]
fn ok_fixtures_compile_and_snapshot() {
    let files = fixtures("ok");
    assert!(files.len() >= 4);
    for f in files {
        let bytes = std::fs::read(&f).unwrap();
        let name = display_name(&f);
        let c = fsm_lang::compile(&name, &bytes);
        let m = c
            .machine
            .unwrap_or_else(|| panic!("{name}:\n{}", c.diagnostics.render()));
        insta::assert_snapshot!(
            format!("ok_table_{}", stem(&f)),
            fsm_lang::table::to_json(&m)
        );
        insta::assert_snapshot!(format!("ok_warnings_{}", stem(&f)), c.diagnostics.render());
        let formatted = fsm_lang::format::format_source(&name, &bytes).unwrap();
        insta::assert_snapshot!(format!("ok_fmt_{}", stem(&f)), formatted);
        let again = fsm_lang::format::format_source(&name, formatted.as_bytes()).unwrap();
        assert_eq!(formatted, again, "formatting {name} is not idempotent");
        let reformatted = fsm_lang::compile(&name, formatted.as_bytes())
            .machine
            .unwrap();
        assert_eq!(
            common::without_spans(&m),
            common::without_spans(&reformatted),
            "formatting {name} changed the model"
        );
    }
}

/// `(code, line, col)` from the `! expect: CODE LINE:COL` lines.
fn expectations(text: &str) -> Vec<(String, usize, usize)> {
    text.lines()
        .filter_map(|l| l.strip_prefix("! expect: "))
        .map(|rest| {
            let (code, at) = rest.trim().split_once(' ').unwrap();
            let (line, col) = at.split_once(':').unwrap();
            (
                code.to_string(),
                line.parse().unwrap(),
                col.parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn err_fixtures_report_what_they_expect() {
    let files = fixtures("err");
    assert!(files.len() >= 20);
    for f in files {
        let bytes = std::fs::read(&f).unwrap();
        let text = String::from_utf8_lossy(&bytes);
        let name = display_name(&f);
        let expected = expectations(&text);
        assert!(!expected.is_empty(), "{name} has no `! expect:` line");
        let c = fsm_lang::compile(&name, &bytes);
        let found: Vec<(String, String)> = c
            .diagnostics
            .iter()
            .map(|d| {
                (
                    d.code.as_str().to_string(),
                    c.diagnostics.location(d.primary.span.start),
                )
            })
            .collect();
        for (code, line, col) in &expected {
            let at = format!("{name}:{line}:{col}");
            assert!(
                found.iter().any(|(c, a)| c == code && *a == at),
                "{name}: expected {code} at {at}, found {found:?}"
            );
        }
        let any_error = c.diagnostics.iter().any(|d| d.severity == Severity::Error);
        assert_eq!(c.machine.is_none(), any_error, "{name}");
        insta::assert_snapshot!(format!("err_{}", stem(&f)), c.diagnostics.render());
    }
}

#[test]
fn thesis_tracker_names_the_state_it_probably_meant() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/err/thesis_tracker.fsm");
    let c = fsm_lang::compile("thesis_tracker.fsm", &std::fs::read(path).unwrap());
    assert!(c.machine.is_none());
    let rendered = c.diagnostics.render();
    let first = rendered.lines().next().unwrap();
    assert_eq!(
        first,
        "thesis_tracker.fsm:19:48: error: undefined state `Tracking-Initialised-State`"
    );
    assert!(rendered.contains("did you mean `Tracker-Initialised-State`?"));
    assert_eq!(c.diagnostics.errors().count(), 2);
}

#[test]
fn every_error_in_a_file_is_reported() {
    let src =
        b"Start:\n    (--) Go -> Nowhere\n    (--) Stop -> Elsewhere\nStart:\n    Oops -> Start\n";
    let c = fsm_lang::compile("many.fsm", src);
    let codes: Vec<&str> = c.diagnostics.errors().map(|d| d.code.as_str()).collect();
    assert_eq!(
        codes,
        [
            "undefined-state",
            "undefined-state",
            "duplicate-state",
            "missing-marker"
        ]
    );
}

#[test]
fn a_table_too_large_to_build_is_an_error_not_a_hang() {
    // 5,000 states, each with `$other` over 5,000 events: 25 million cells.
    let mut src = String::new();
    for i in 0..5_000 {
        src.push_str(&format!("S{i}:\n (--) E{i} -> S0\n (--) $other ->\n"));
    }
    let c = fsm_lang::compile("big.fsm", src.as_bytes());
    assert!(c.machine.is_none());
    let codes: Vec<&str> = c.diagnostics.errors().map(|d| d.code.as_str()).collect();
    assert_eq!(codes, ["too-large"]);
}
