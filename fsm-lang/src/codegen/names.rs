//! Rust identifiers for the dialog's names: `CamelCase` variants for states and
//! events, `snake_case` methods for actions, `snake_case` module names.
//!
//! Names are folded (case-insensitive, `-` equals `_`) before they get here, so
//! two distinct folded names can still map to one identifier (`Foo-Bar` and
//! `FooBar` are different Libero names but both `FooBar`): later ones get a
//! numeric suffix, in id order, so the mapping is deterministic.

use proc_macro2::{Ident, Span};
use std::collections::BTreeSet;

/// Words of a name: runs of ASCII letters and digits; everything else separates.
fn words(name: &str) -> impl Iterator<Item = &str> {
    name.split(|c: char| !c.is_ascii_alphanumeric())
        .filter(|w| !w.is_empty())
}

/// `after-init` -> `AfterInit`.
pub fn camel(name: &str) -> String {
    let mut out = String::new();
    for w in words(name) {
        let mut chars = w.chars();
        if let Some(first) = chars.next() {
            out.push(first.to_ascii_uppercase());
            out.extend(chars.map(|c| c.to_ascii_lowercase()));
        }
    }
    fix_start(out, "X")
}

/// `Open-Agent-Log-File` -> `open_agent_log_file`.
pub fn snake(name: &str) -> String {
    let joined = words(name)
        .map(|w| w.to_ascii_lowercase())
        .collect::<Vec<_>>()
        .join("_");
    fix_start(joined, "x")
}

/// An identifier must not be empty or start with a digit.
fn fix_start(s: String, prefix: &str) -> String {
    match s.chars().next() {
        None => prefix.to_string(),
        Some(c) if c.is_ascii_digit() => format!("{prefix}{s}"),
        Some(_) => s,
    }
}

/// Rust keywords (2015-2024 editions, reserved ones included).
const KEYWORDS: &[&str] = &[
    "as", "break", "const", "continue", "crate", "else", "enum", "extern", "false", "fn", "for",
    "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref", "return",
    "self", "Self", "static", "struct", "super", "trait", "true", "type", "unsafe", "use", "where",
    "while", "async", "await", "dyn", "abstract", "become", "box", "do", "final", "macro",
    "override", "priv", "typeof", "unsized", "virtual", "yield", "try", "gen",
];

/// Keywords that cannot be raw identifiers: they get a trailing `_` instead.
const NOT_RAW: &[&str] = &["self", "Self", "super", "crate"];

/// A (possibly raw) identifier for `text`.
pub fn ident(text: &str) -> Ident {
    if NOT_RAW.contains(&text) {
        Ident::new(&format!("{text}_"), Span::call_site())
    } else if KEYWORDS.contains(&text) {
        Ident::new_raw(text, Span::call_site())
    } else {
        Ident::new(text, Span::call_site())
    }
}

/// Unique identifiers for a list of names, in order; `reserved` identifiers are
/// never handed out (they name other items in the same namespace).
pub fn unique(names: impl IntoIterator<Item = String>, reserved: &[&str]) -> Vec<String> {
    let mut taken: BTreeSet<String> = reserved.iter().map(|s| s.to_string()).collect();
    names
        .into_iter()
        .map(|base| {
            let mut candidate = base.clone();
            let mut n = 2;
            while !taken.insert(candidate.clone()) {
                candidate = format!("{base}_{n}");
                n += 1;
            }
            candidate
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn camel_and_snake() {
        assert_eq!(camel("After-Init"), "AfterInit");
        assert_eq!(
            camel("tracker_initialised_STATE"),
            "TrackerInitialisedState"
        );
        assert_eq!(snake("Open-Agent-Log-File"), "open_agent_log_file");
        assert_eq!(snake("Reply-OK"), "reply_ok");
        assert_eq!(camel("x2"), "X2");
    }

    #[test]
    fn keywords_become_raw_or_suffixed() {
        assert_eq!(ident("type").to_string(), "r#type");
        assert_eq!(ident("self").to_string(), "self_");
        assert_eq!(ident("track").to_string(), "track");
    }

    #[test]
    fn collisions_get_suffixes_in_order() {
        let names = ["FooBar", "FooBar", "Other", "FooBar"].map(String::from);
        assert_eq!(
            unique(names, &["Other"]),
            ["FooBar", "FooBar_2", "Other_2", "FooBar_3"]
        );
    }
}
