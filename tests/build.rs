//! Compiles every corpus dialog (`../shared/corpus/libero/`, when present) and
//! the nested fixtures of fsm-lang into `OUT_DIR/machines.rs`, through
//! `fsm_lang::codegen` exactly as `machine!` does (only the metadata
//! constants, which dispatch never reads, are left out to keep the crate
//! small). For each dialog it also writes an `Actions` impl for
//! [`Scripted`](crate::Scripted), the actions type the equivalence tests
//! drive like `fsm sim --raise/--next`, and an entry in `MACHINES`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap_or_default());
    let root = manifest.parent().map(Path::to_path_buf).unwrap_or_default();
    let corpus = root.join("../shared/corpus/libero");
    let mut files = Vec::new();
    for dir in [
        root.join("fsm-lang/tests/fixtures/sim"),
        root.join("fsm-lang/tests/fixtures/codegen"),
    ] {
        println!("cargo:rerun-if-changed={}", dir.display());
        files.extend(list(&dir, "fsm"));
    }
    if corpus.is_dir() {
        println!("cargo:rerun-if-changed={}", corpus.display());
        for sub in list_dirs(&corpus) {
            files.extend(list(&sub, "l"));
        }
    } else {
        println!(
            "cargo:warning=no Libero corpus at {}: equivalence runs on the fixtures only",
            corpus.display()
        );
    }

    let mut out = String::new();
    let mut table = String::new();
    let mut skipped = 0;
    for (i, file) in files.iter().enumerate() {
        println!("cargo:rerun-if-changed={}", file.display());
        let Ok(source) = std::fs::read(file) else {
            skipped += 1;
            continue;
        };
        let name = file.display().to_string();
        let compiled = fsm_lang::compile(&name, &source);
        let Some(machine) = compiled.machine else {
            println!("cargo:warning=skipping {name}: it does not compile");
            skipped += 1;
            continue;
        };
        let module = format!("m{i}_{}", fsm_lang::codegen::module_name(file));
        let mut options = fsm_lang::codegen::GenOptions::new(&module);
        options.metadata = false;
        let tokens = fsm_lang::codegen::generate(&machine, &options);
        writeln!(out, "{tokens}").ok();
        // The generated method names, read back from the model in id order.
        write!(
            out,
            "impl {module}::Actions for crate::Scripted {{ type Payload = (); "
        )
        .ok();
        for (a, method) in user_methods(&machine) {
            write!(
                out,
                "fn {method}(&mut self, ctx: &mut ::runtime::machine::Ctx<'_, {module}::Event, ()>) \
                 -> ::runtime::machine::ActionResult {{ self.act({a}, ctx, &{module}::Event::ALL) }} "
            )
            .ok();
        }
        writeln!(out, "}}").ok();
        writeln!(
            table,
            "    crate::Entry {{ path: {name:?}, run: |s, e| crate::run({module}::Machine::new(s), &{module}::Event::ALL, e) }},"
        )
        .ok();
    }
    writeln!(
        out,
        "/// Every generated machine.\npub const MACHINES: &[crate::Entry] = &[\n{table}];"
    )
    .ok();
    writeln!(out, "/// Dialogs that were not generated (unreadable or with errors).\npub const SKIPPED: usize = {skipped};").ok();
    let dest = PathBuf::from(std::env::var("OUT_DIR").unwrap_or_default()).join("machines.rs");
    if let Err(e) = std::fs::write(&dest, out) {
        println!("cargo:warning=cannot write {}: {e}", dest.display());
    }
}

/// (action id, method name) for every user action, as the generator names them.
fn user_methods(machine: &fsm_lang::model::Machine) -> Vec<(usize, String)> {
    let names = fsm_lang::codegen::action_methods(machine);
    machine
        .actions
        .iter()
        .enumerate()
        .zip(names)
        .filter_map(|((i, _), name)| name.map(|n| (i, n)))
        .collect()
}

fn list(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    v.sort();
    v
}

fn list_dirs(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.is_dir())
        .collect();
    v.sort();
    v
}
