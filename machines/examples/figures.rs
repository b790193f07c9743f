//! Check or renew every figure the docs quote (the registry is
//! `machines::figures`, the mechanism `report::figures`):
//!
//! ```text
//! cargo run --release --example figures                    # check the cheap ones
//! cargo run --release --example figures -- --update        # rewrite the stale ones
//! cargo run --release --example figures -- --update --slow # also the slow and measured ones
//! ```
//!
//! Exits 1 when a figure is left stale (`--check`, or a timing without
//! `--slow`), 2 on an error (a block that
//! names no figure, a marker that does not pair up, a generator that fails).

use report::figures::{parse_args, run};

fn main() {
    let options = match parse_args(std::env::args().skip(1)) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("figures: {e}");
            std::process::exit(2);
        }
    };
    let root = machines::figures::workspace_root();
    match run(&machines::figures::all(), &root, options) {
        Ok(outcome) => {
            print!("{}", outcome.summary());
            if outcome.stale.iter().any(|s| !s.rewritten) {
                eprintln!("renew with `cargo run --release --example figures -- --update`");
                std::process::exit(1);
            }
        }
        Err(e) => {
            eprintln!("figures: {e}");
            std::process::exit(2);
        }
    }
}
