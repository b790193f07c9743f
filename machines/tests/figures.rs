//! Every figure the docs quote is what the code computes now (the cheap
//! ones; slow and measured figures are checked by hand with
//! `cargo run --release --example figures -- --check --slow`).

use report::figures::{Mode, Options, run};

#[test]
fn every_quoted_figure_is_current() {
    let root = machines::figures::workspace_root();
    let options = Options {
        mode: Mode::Check,
        slow: false,
    };
    let outcome = run(&machines::figures::all(), &root, options).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        outcome.stale.is_empty(),
        "{}renew with `cargo run --release --example figures -- --update`",
        outcome.summary()
    );
    assert!(!outcome.current.is_empty());
}
