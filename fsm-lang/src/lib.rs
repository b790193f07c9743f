//! The `.fsm` language: a Libero 2.32 dialog language extended with nested
//! states and `$entry`/`$exit` rows.
//!
//! Stages, each with a type between it and the next:
//! parse (pest) -> syntax tree -> lower -> [`model::Machine`] -> check ->
//! interpreter / diagrams / formatter / code generator.
//!
//! This is a plain library (no `proc_macro`): the `fsm` command line, the
//! `machine!` proc-macro, build scripts and tests all call it.

pub mod codegen;
pub mod diagram;
pub mod interp;
pub mod model;
pub mod span;
