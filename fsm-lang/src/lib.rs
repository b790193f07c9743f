//! The `.fsm` language: a Libero 2.32 dialog language extended with nested
//! states and `$entry`/`$exit` rows.
//!
//! Stages, each with a type between it and the next:
//! parse (pest, [`syntax`]) -> syntax tree ([`syntax::ast::File`]) -> lower
//! ([`lower`]) -> [`model::Machine`] -> check ([`check`]) ->
//! interpreter / diagrams / formatter / table / code generator.
//!
//! [`compile`] runs the front end and collects every diagnostic of every
//! stage; the machine comes back only when there is no error.
//!
//! This is a plain library (no `proc_macro`): the `fsm` command line, the
//! `machine!` proc-macro, build scripts and tests all call it.
//!
//! The transition rules ([`semantics`]) need nothing but `core`: without the
//! default `compiler` feature they are the whole crate, `no_std` and without
//! dependencies, so the runtime and the machines generated for it share them.

#![cfg_attr(not(feature = "compiler"), no_std)]

pub mod semantics;

/// Items that only the compiler (the default `compiler` feature) has: the
/// one place that says so.
macro_rules! compiler {
    ($($item:item)*) => { $( #[cfg(feature = "compiler")] $item )* };
}

compiler! {
    pub mod check;
    pub mod codegen;
    pub mod diag;
    pub mod diagram;
    pub mod format;
    pub mod interp;
    pub mod lower;
    pub mod model;
    pub mod random;
    pub mod span;
    pub mod syntax;
    pub mod table;

    mod front;
    pub use diag::Severity;
    pub use front::*;
}

#[cfg(feature = "lsp")]
pub mod lsp;
