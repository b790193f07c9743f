//! The table of issue 15's scenes in the tracking README: every case of
//! `tracking::scenes::cases` rendered, tracked and summarised.
//!
//! `cargo run -p tracking --profile test --example scene_table` prints it;
//! `-- --update-doc` also writes it into README.md's `figures:scenes`
//! block (as `cargo run --release -p machines --example figures -- --update
//! --slow` does with every figure). `tests/scenes.rs` fails while a row
//! there differs from what its case prints.

use std::path::Path;

fn main() -> std::process::ExitCode {
    let update = std::env::args().any(|a| a == "--update-doc");
    let table = tracking::scenes::table();
    print!("{table}");
    if update {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md");
        let written = std::fs::read_to_string(&path)
            .map_err(|e| e.to_string())
            .and_then(|text| {
                report::figures::replace(&text, "scenes", &table).map_err(|e| e.to_string())
            })
            .and_then(|text| std::fs::write(&path, text).map_err(|e| e.to_string()));
        if let Err(e) = written {
            eprintln!("scene_table: cannot update {}: {e}", path.display());
            return std::process::ExitCode::FAILURE;
        }
        println!("updated {}", path.display());
    }
    std::process::ExitCode::SUCCESS
}
