//! `machine!("fsm/tracker.fsm")`: compiles a `.fsm` dialog into a Rust state
//! machine module (see `fsm_lang::codegen` for what the module holds).
//!
//! A shell, as pest_derive and askama_macros are: parse the path literal,
//! resolve it against `CARGO_MANIFEST_DIR`, and call fsm-lang. Errors in the
//! file become `compile_error!`s naming `FILE:LINE:COL`, spanned at the
//! literal, beside a skeleton of the module so the user sees the file's
//! errors and no cascade. The file is tracked with `include_bytes!`, so
//! editing it rebuilds the crate. Never panics.
//!
//! ```ignore
//! fsm_macros::machine!("fsm/tracker.fsm"); // defines `mod tracker`
//! ```
//!
//! `FSM_MACROS_MANIFEST_DIR`, when set, replaces `CARGO_MANIFEST_DIR` as the
//! base of relative paths (the trybuild UI tests need it).

use proc_macro::TokenStream;
use quote::quote;
use std::path::PathBuf;

/// Expand a `.fsm` file, path relative to the invoking crate's manifest.
#[proc_macro]
pub fn machine(input: TokenStream) -> TokenStream {
    let lit = match syn::parse::<syn::LitStr>(input) {
        Ok(lit) => lit,
        Err(e) => return e.to_compile_error().into(),
    };
    expand(&lit).into()
}

fn expand(lit: &syn::LitStr) -> proc_macro2::TokenStream {
    let written = lit.value();
    let span = lit.span();
    // trybuild runs UI tests from a generated crate: the test sets the
    // override so paths stay relative to fsm-macros itself.
    let dir = std::env::var_os("FSM_MACROS_MANIFEST_DIR")
        .or_else(|| std::env::var_os("CARGO_MANIFEST_DIR"))
        .map_or_else(PathBuf::new, PathBuf::from);
    let path = dir.join(&written);
    let mut options = fsm_lang::codegen::GenOptions::for_path(&path);
    options.span = span;
    let error = |message: String| {
        let skeleton = fsm_lang::codegen::skeleton(&options);
        let error = syn::Error::new(span, message).to_compile_error();
        quote!(#error #skeleton)
    };
    let source = match std::fs::read(&path) {
        Ok(source) => source,
        Err(e) => return error(format!("cannot read `{}`: {e}", path.display())),
    };
    // Rebuild when the file changes.
    let tracked = path.to_string_lossy().into_owned();
    let track = quote!(
        const _: &[u8] = include_bytes!(#tracked);
    );
    let (tokens, errors) = fsm_lang::codegen::compile_to_tokens(&written, &source, &options);
    match errors {
        None => quote!(#track #tokens),
        Some(rendered) => {
            let error = syn::Error::new(span, rendered).to_compile_error();
            quote!(#track #error #tokens)
        }
    }
}
