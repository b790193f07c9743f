use super::*;
use std::sync::atomic::{AtomicUsize, Ordering};

const DOC: &str =
    "# Title\n\ntext\n<!-- figures:table -->\n| a |\n| 1 |\n<!-- /figures -->\nmore\n";
const RUST: &str = "//! Docs.\n//!\n//! <!-- figures:result -->\n//! ```text\n//! x = 1\n//!\n//! y = 2\n//! ```\n//! <!-- /figures -->\n//! After.\nfn f() {}\n";

#[test]
fn blocks_are_found_with_their_prefix_taken_off() {
    let b = blocks(DOC).unwrap();
    assert_eq!(b.len(), 1);
    assert_eq!((b[0].name.as_str(), b[0].line), ("table", 4));
    assert_eq!(b[0].content, "| a |\n| 1 |\n");
    let b = blocks(RUST).unwrap();
    assert_eq!(b[0].prefix, "//! ");
    assert_eq!(b[0].content, "```text\nx = 1\n\ny = 2\n```\n");
}

#[test]
fn replacing_puts_the_prefix_back_and_leaves_the_rest() {
    let new = replace(RUST, "result", "```text\nx = 3\n\n```\n").unwrap();
    assert_eq!(
        new,
        "//! Docs.\n//!\n//! <!-- figures:result -->\n//! ```text\n//! x = 3\n//!\n//! ```\n//! <!-- /figures -->\n//! After.\nfn f() {}\n"
    );
    assert_eq!(blocks(&new).unwrap()[0].content, "```text\nx = 3\n\n```\n");
    // Another name: nothing changes.
    assert_eq!(replace(DOC, "other", "x\n").unwrap(), DOC);
    // Twice the same: both.
    let two = format!("{DOC}{DOC}");
    let new = replace(&two, "table", "t\n").unwrap();
    assert_eq!(new.matches("\nt\n").count(), 2);
}

#[test]
fn markers_inside_text_or_code_are_not_blocks() {
    let text = "say `<!-- figures:x -->` here\nlet s = \"<!-- figures:y -->\";\n    <!-- figures:z -->\n<!-- /figures -->\n";
    let b = blocks(text).unwrap();
    assert_eq!(b.len(), 1);
    assert_eq!(b[0].name, "z");
}

#[test]
fn markers_that_do_not_pair_up_name_their_line() {
    let e = blocks("a\n<!-- figures:t -->\nb\n").unwrap_err();
    assert_eq!(e.line, 2);
    assert!(e.message.contains("`t` is never closed"), "{e}");
    let e = blocks("a\n<!-- /figures -->\n").unwrap_err();
    assert_eq!((e.line, e.message.contains("closes no block")), (2, true));
    let e = blocks("<!-- figures:a -->\n<!-- figures:b -->\n").unwrap_err();
    assert!(
        e.to_string()
            .starts_with("line 2: a block opens inside the block `a`"),
        "{e}"
    );
    let e = blocks("<!-- figures: -->\n<!-- /figures -->\n").unwrap_err();
    assert!(e.message.contains("not a block name"), "{e}");
    let e = blocks("//! <!-- figures:a -->\n<!-- /figures -->\n").unwrap_err();
    assert!(e.message.contains("another prefix"), "{e}");
}

/// A fresh folder holding `files`.
fn folder(files: &[(&str, &str)]) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "report-figures-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    for (name, text) in files {
        let path = dir.join(name);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
    }
    dir
}

fn table() -> Figure {
    Figure::cheap("table", "table()", || Ok("| a |\n| 2 |\n".into()))
}

const CHECK: Options = Options {
    mode: Mode::Check,
    slow: false,
};
const UPDATE: Options = Options {
    mode: Mode::Update,
    slow: false,
};

#[test]
fn a_stale_block_is_reported_then_rewritten() {
    let dir = folder(&[("README.md", DOC), ("src/lib.rs", "fn f() {}\n")]);
    let out = run(&[table()], &dir, CHECK).unwrap();
    assert_eq!(out.stale.len(), 1);
    let st = &out.stale[0];
    assert_eq!((st.file.as_path(), st.line), (Path::new("README.md"), 4));
    let summary = out.summary();
    assert!(summary.contains("README.md:4: `table` stale"), "{summary}");
    assert!(summary.contains("quoted:   | 1 |"), "{summary}");
    assert!(summary.contains("computed: | 2 |"), "{summary}");
    // Checking writes nothing.
    assert_eq!(std::fs::read_to_string(dir.join("README.md")).unwrap(), DOC);
    let out = run(&[table()], &dir, UPDATE).unwrap();
    assert_eq!(out.stale.len(), 1);
    let text = std::fs::read_to_string(dir.join("README.md")).unwrap();
    assert_eq!(text, DOC.replace("| 1 |", "| 2 |"));
    let out = run(&[table()], &dir, CHECK).unwrap();
    assert!(out.stale.is_empty());
    assert_eq!(
        out.current,
        vec![(PathBuf::from("README.md"), "table".into())]
    );
}

#[test]
fn unknown_blocks_unquoted_figures_and_failures_are_errors() {
    let dir = folder(&[("docs/a.md", DOC)]);
    let e = run(&[], &dir, CHECK).unwrap_err().to_string();
    assert!(e.contains("a.md:4: no figure is named `table`"), "{e}");
    let other = Figure::cheap("other", "other()", || Ok(String::new()));
    let e = run(&[table(), other], &dir, CHECK).unwrap_err().to_string();
    assert!(
        e.contains("figure `other` (other()) is quoted nowhere"),
        "{e}"
    );
    let e = run(&[table(), table()], &dir, CHECK)
        .unwrap_err()
        .to_string();
    assert!(e.contains("registered twice"), "{e}");
    let failing = Figure::cheap("table", "table()", || Err("no data".into()));
    let e = run(&[failing], &dir, CHECK).unwrap_err().to_string();
    assert_eq!(e, "figure `table` (table()): no data");
    let dir = folder(&[("a.md", "<!-- figures:x -->\n")]);
    let e = run(&[], &dir, CHECK).unwrap_err().to_string();
    assert!(
        e.contains("a.md:line 1: the block `x` is never closed"),
        "{e}"
    );
}

#[test]
fn slow_figures_only_when_asked_and_measured_ones_never_compared() {
    let dir = folder(&[
        ("a.md", DOC),
        ("b.md", "<!-- figures:timing -->\nold\n<!-- /figures -->\n"),
    ]);
    let slow = || Figure::slow("table", "study()", || Ok("| a |\n| 3 |\n".into()));
    let timing = || Figure::measured("timing", ".", &["sh", "-c", "echo 1.5 ms"]);
    let slow_update = Options {
        mode: Mode::Update,
        slow: true,
    };
    let slow_check = Options {
        mode: Mode::Check,
        slow: true,
    };
    // A timing block that does not name its command is stale, and only
    // rerunning the command renews it.
    for options in [CHECK, UPDATE] {
        let out = run(&[slow(), timing()], &dir, options).unwrap();
        assert_eq!(out.stale.len(), 1);
        assert!(!out.stale[0].rewritten);
        assert!(
            out.summary().contains("b.md:1: `timing` stale"),
            "{}",
            out.summary()
        );
    }
    run(&[slow(), timing()], &dir, slow_update).unwrap();
    let b = std::fs::read_to_string(dir.join("b.md")).unwrap();
    assert!(b.contains("Measured by `sh -c echo 1.5 ms`"), "{b}");
    assert!(b.contains("```text\n1.5 ms\n```\n<!-- /figures -->"), "{b}");
    // Then the slow figure is current, and the timing is never compared.
    let out = run(&[slow(), timing()], &dir, CHECK).unwrap();
    assert!(out.stale.is_empty() && out.current.is_empty());
    assert_eq!(out.skipped.len(), 2);
    let out = run(&[slow(), timing()], &dir, slow_check).unwrap();
    assert!(out.stale.is_empty());
    assert_eq!(out.current, vec![("a.md".into(), "table".into())]);
    assert_eq!(
        out.skipped,
        vec![("b.md".into(), "timing".into(), Cost::Measured)]
    );
    // The slow figure's change is seen only with --slow.
    let changed = || Figure::slow("table", "study()", || Ok("| a |\n| 4 |\n".into()));
    assert!(
        run(&[changed(), timing()], &dir, CHECK)
            .unwrap()
            .stale
            .is_empty()
    );
    assert_eq!(
        run(&[changed(), timing()], &dir, slow_check)
            .unwrap()
            .stale
            .len(),
        1
    );
    let failing = Figure::measured("timing", ".", &["false"]);
    let e = run(&[slow(), failing], &dir, slow_update)
        .unwrap_err()
        .to_string();
    assert!(e.contains("`false` failed"), "{e}");
}

#[test]
fn arguments() {
    let args = |a: &[&str]| parse_args(a.iter().map(|s| s.to_string()));
    assert_eq!(args(&[]).unwrap(), CHECK);
    assert_eq!(args(&["--update"]).unwrap(), UPDATE);
    assert!(args(&["--update", "--slow"]).unwrap().slow);
    assert!(
        args(&["--fast"])
            .unwrap_err()
            .contains("unknown argument `--fast`")
    );
}
