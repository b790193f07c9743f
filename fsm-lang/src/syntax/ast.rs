//! The syntax tree: what the file says, before any name is resolved.
//!
//! Every node carries its byte [`Span`]. Comments are kept beside the tree in
//! [`File::comments`] (a trivia list) so the formatter can put them back.

use crate::span::Span;
use compact_str::CompactString;

/// A word as written, with where it is.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Ident {
    /// Inline up to 24 bytes: a dialog's names are short, and a big file
    /// has hundreds of thousands of them.
    pub text: CompactString,
    pub span: Span,
}

/// A parsed dialog file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct File {
    /// Options and top-level states in source order.
    pub items: Vec<Item>,
    /// Every `!` comment, in source order.
    pub comments: Vec<Comment>,
    /// Where a DOS end-of-file byte (0x1A) cut the file, if one did.
    pub eof_marker: Option<usize>,
}

/// A `!` comment: from the `!` to the end of the line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Comment {
    /// The text including the leading `!`, without the line break.
    pub text: String,
    pub span: Span,
    /// True when something else precedes it on its line.
    pub trailing: bool,
}

/// Something at the top level or inside a `{ }` block.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Item {
    Option(OptionLine),
    State(StateDecl),
}

/// A `-name=value` or `/name` option, to the end of its line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OptionLine {
    /// The leading `-` or `/`.
    pub lead: char,
    /// The text after the lead, trailing blanks trimmed.
    pub text: String,
    pub span: Span,
}

/// `Name:` with its superstates, rows and child block.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StateDecl {
    pub name: Ident,
    /// The whole header `Name:`.
    pub header: Span,
    /// `<Super>` references, in order.
    pub supers: Vec<Ident>,
    /// Rows and options between the header and the block, in order.
    pub body: Vec<BodyItem>,
    pub block: Option<Block>,
}

impl StateDecl {
    pub fn rows(&self) -> impl Iterator<Item = &RowDecl> {
        self.body.iter().filter_map(|b| match b {
            BodyItem::Row(r) => Some(r),
            BodyItem::Option(_) => None,
        })
    }
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub enum BodyItem {
    Row(RowDecl),
    Option(OptionLine),
}

/// `{ child states }`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Block {
    /// The `{`.
    pub open: Span,
    /// The `}`; `None` when the block is never closed (an error).
    pub close: Option<Span>,
    pub items: Vec<Item>,
}

/// `(--) Event -> Next` followed by `+ Action` lines.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RowDecl {
    /// `(--)` or `(nn)` as written.
    pub marker: Ident,
    pub event: Ident,
    /// The `->`, when written (Libero lets it be left out).
    pub arrow: Option<Span>,
    /// The next state; `None` for a blank next state.
    pub target: Option<Ident>,
    pub actions: Vec<ActionDecl>,
    /// From the marker to the end of the next state (or of the event).
    pub span: Span,
}

/// `+ Action` or a bare `+`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ActionDecl {
    pub plus: Span,
    /// `None` for a bare `+` (an empty action).
    pub name: Option<Ident>,
}
