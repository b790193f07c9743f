//! Parse: bytes -> syntax tree ([`ast::File`]) plus diagnostics.
//!
//! The pest grammar (`fsm.pest`) accepts every text; this module walks its
//! pairs into the tree, checks the shape of every name, and reports the
//! tokens the grammar could only swallow as strays.

pub mod ast;

use crate::diag::{Code, Diagnostic, Label};
use crate::span::Span;
use ast::{
    ActionDecl, Block, BodyItem, Comment, File, Ident, Item, OptionLine, RowDecl, StateDecl,
};
use pest::Parser as _;
use pest::iterators::Pair;

#[derive(pest_derive::Parser)]
#[grammar = "syntax/fsm.pest"]
struct FsmParser;

/// Deepest `{ }` nesting accepted (guards the recursive grammar's stack).
pub const MAX_NESTING: usize = 100;

/// The DOS end-of-file byte: Libero stops reading there.
pub const DOS_EOF: u8 = 0x1A;

/// What happened to the bytes before parsing: the text, and where it ends.
#[derive(Debug)]
pub enum Text<'a> {
    /// UTF-8 text (cut at a 0x1A byte, if any) and where the cut was.
    Ok(&'a str, Option<usize>),
    /// Not text: the offset of the first offending byte.
    NotText(usize, &'static str),
}

/// Cut `source` at the first 0x1A byte and check that what is left is text.
pub fn text_of(source: &[u8]) -> Text<'_> {
    let cut = memchr::memchr(DOS_EOF, source);
    let bytes = &source[..cut.unwrap_or(source.len())];
    match std::str::from_utf8(bytes) {
        Err(e) => Text::NotText(e.valid_up_to(), "this byte is not UTF-8 text"),
        Ok(text) => match memchr::memchr(0, text.as_bytes()) {
            Some(at) => Text::NotText(at, "a NUL byte: this looks like a binary file"),
            None => Text::Ok(text, cut),
        },
    }
}

/// Parse `text` (already checked by [`text_of`]) into a syntax tree, pushing
/// every problem found into `diags`. `None` only when the text could not be
/// walked at all (nesting too deep).
pub fn parse_text(
    text: &str,
    eof_marker: Option<usize>,
    diags: &mut Vec<Diagnostic>,
) -> Option<File> {
    if let Some(at) = too_deep(text) {
        diags.push(Diagnostic::new(
            Code::NestingTooDeep,
            format!("blocks nest deeper than {MAX_NESTING} levels"),
            Label::new(Span::new(at, at + 1), "this `{` is too deep"),
        ));
        return None;
    }
    let mut pairs = match FsmParser::parse(Rule::file, text) {
        Ok(p) => p,
        Err(e) => {
            // The grammar is total; this is a safety net, not a path we expect.
            let at = match e.location {
                pest::error::InputLocation::Pos(p) => p,
                pest::error::InputLocation::Span((s, _)) => s,
            };
            diags.push(Diagnostic::new(
                Code::UnexpectedToken,
                "the file could not be parsed",
                Label::new(Span::new(at, at), "here"),
            ));
            return None;
        }
    };
    let file_pair = pairs.next()?;
    let mut b = Builder {
        text,
        diags,
        comments: Vec::new(),
    };
    let items = b.items(file_pair.into_inner(), true);
    let mut comments = b.comments;
    // The walk meets comments in source order; make sure of it.
    if !comments.is_sorted_by_key(|c| c.span.start) {
        comments.sort_by_key(|c| c.span.start);
    }
    Some(File {
        items,
        comments,
        eof_marker,
    })
}

/// The first `{` deeper than [`MAX_NESTING`], ignoring comments (from a
/// `!` to the end of its line). The characters that matter are ASCII, and
/// rare: jump from one to the next.
fn too_deep(text: &str) -> Option<usize> {
    let bytes = text.as_bytes();
    let mut depth = 0usize;
    let mut at = 0;
    while let Some(i) = memchr::memchr3(b'{', b'}', b'!', &bytes[at..]) {
        let i = at + i;
        at = i + 1;
        match bytes[i] {
            b'{' => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Some(i);
                }
            }
            b'}' => depth = depth.saturating_sub(1),
            // A comment: on to the end of its line.
            _ => match memchr::memchr(b'\n', &bytes[at..]) {
                Some(nl) => at += nl + 1,
                None => break,
            },
        }
    }
    None
}

fn span_of(p: &Pair<'_, Rule>) -> Span {
    let s = p.as_span();
    Span::new(s.start(), s.end())
}

fn ident(p: &Pair<'_, Rule>) -> Ident {
    Ident {
        text: p.as_str().into(),
        span: span_of(p),
    }
}

/// The characters Libero accepts in a token.
pub fn is_token_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '(' | ')' | '<' | '>' | '+' | '$' | ':')
}

/// A well-formed name: a letter, then letters, digits, `-` or `_`, ending in
/// a letter or digit.
pub fn is_valid_name(name: &str) -> bool {
    let b = name.as_bytes();
    match (b.first(), b.last()) {
        (Some(f), Some(l)) => {
            f.is_ascii_alphabetic()
                && l.is_ascii_alphanumeric()
                && b.iter()
                    .all(|c| c.is_ascii_alphanumeric() || *c == b'-' || *c == b'_')
        }
        _ => false,
    }
}

/// The special events written with a `$`.
pub fn is_special_event(name: &str) -> bool {
    matches!(
        crate::model::fold(name).as_str(),
        "$other" | "$entry" | "$exit"
    )
}

/// Walks the pairs once into the tree; comments are gathered on the way.
struct Builder<'t, 'd> {
    text: &'t str,
    diags: &'d mut Vec<Diagnostic>,
    comments: Vec<Comment>,
}

impl Builder<'_, '_> {
    fn push(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    /// Report a bad character inside a word, if there is one; true if clean.
    fn check_chars(&mut self, id: &Ident) -> bool {
        match id.text.char_indices().find(|&(_, c)| !is_token_char(c)) {
            Some((i, c)) => {
                let at = id.span.start + i;
                self.push(
                    Diagnostic::new(
                        Code::InvalidCharacter,
                        format!("invalid character `{}`", c.escape_default()),
                        Label::new(Span::new(at, at + c.len_utf8()), "not allowed here"),
                    )
                    .with_help("names use letters, digits, `-` and `_`; a comment starts with `!`"),
                );
                false
            }
            None => true,
        }
    }

    /// Check a state, superstate, target or action name.
    fn check_name(&mut self, id: &Ident, what: &str) {
        if self.check_chars(id) && !is_valid_name(&id.text) {
            self.push(
                Diagnostic::new(
                    Code::InvalidName,
                    format!("invalid {what} name `{}`", id.text),
                    Label::new(id.span, "not a valid name"),
                )
                .with_help("a name starts with a letter, ends with a letter or digit, and holds only letters, digits, `-` and `_`"),
            );
        }
    }

    fn check_event_name(&mut self, id: &Ident) {
        if id.text.starts_with('$') && self.check_chars(id) {
            if !is_special_event(&id.text) {
                self.push(
                    Diagnostic::new(
                        Code::InvalidName,
                        format!("unknown special event `{}`", id.text),
                        Label::new(id.span, "not a special event"),
                    )
                    .with_help("the special events are `$other`, `$entry` and `$exit`"),
                );
            }
        } else if !id.text.starts_with('$') {
            self.check_name(id, "event");
        }
    }

    /// A `comment` pair: keep it, noting whether code precedes it on its line.
    fn comment(&mut self, p: &Pair<'_, Rule>) {
        let start = p.as_span().start();
        let line_start = self.text[..start].rfind('\n').map_or(0, |i| i + 1);
        let trailing = !self.text[line_start..start].trim().is_empty();
        let text = p.as_str().trim_end_matches('\r');
        self.comments.push(Comment {
            text: text.to_string(),
            span: Span::new(start, start + text.len()),
            trailing,
        });
    }

    /// Every comment inside a pair the walk does not otherwise enter (rows
    /// and actions that are only reported as strays).
    fn comments_in(&mut self, p: &Pair<'_, Rule>) {
        for c in p.clone().into_inner().flatten() {
            if c.as_rule() == Rule::comment {
                self.comment(&c);
            }
        }
    }

    /// Items of the file (`top`) or of a block.
    fn items<'i>(&mut self, pairs: impl Iterator<Item = Pair<'i, Rule>>, top: bool) -> Vec<Item> {
        let mut items = Vec::new();
        for p in pairs {
            match p.as_rule() {
                Rule::option => items.push(Item::Option(option(&p))),
                Rule::state => items.push(Item::State(self.state(p))),
                Rule::stray_row => self.stray_row(p),
                Rule::stray_close => self.push(Diagnostic::new(
                    Code::UnmatchedBrace,
                    "unmatched `}`",
                    Label::new(span_of(&p), "no `{` is open here"),
                )),
                Rule::stray_top | Rule::stray_block => self.stray(p, top),
                Rule::comment => self.comment(&p),
                _ => {}
            }
        }
        items
    }

    fn stray_row(&mut self, p: Pair<'_, Rule>) {
        let span = span_of(&p);
        self.comments_in(&p);
        let what = match p.into_inner().next().map(|i| i.as_rule()) {
            Some(Rule::action) => "an action line",
            _ => "a row",
        };
        self.push(
            Diagnostic::new(
                Code::RowOutsideState,
                format!("{what} outside a state"),
                Label::new(span, "no state header before this"),
            )
            .with_help("rows follow a state header such as `Ready:`"),
        );
    }

    fn stray(&mut self, p: Pair<'_, Rule>, top: bool) {
        let Some(tok) = p.into_inner().next() else {
            return;
        };
        let id = ident(&tok);
        match tok.as_rule() {
            Rule::open if top => self.push(
                Diagnostic::new(
                    Code::UnexpectedToken,
                    "`{` without a state",
                    Label::new(id.span, "a block must follow a state's rows"),
                )
                .with_help("write the parent state's header before its block"),
            ),
            Rule::open => self.push(Diagnostic::new(
                Code::UnexpectedToken,
                "`{` without a state",
                Label::new(id.span, "a block must follow a state's rows"),
            )),
            Rule::colon => self.push(Diagnostic::new(
                Code::UnexpectedToken,
                "unexpected `:`",
                Label::new(id.span, "no state name before this"),
            )),
            _ => {
                if self.check_chars(&id) {
                    self.push(
                        Diagnostic::new(
                            Code::UnexpectedToken,
                            format!("unexpected `{}`", id.text),
                            Label::new(id.span, "expected a state header `Name:` or an option"),
                        )
                        .with_help("a state header ends with `:`"),
                    );
                }
            }
        }
    }

    fn state(&mut self, p: Pair<'_, Rule>) -> StateDecl {
        let mut inner = p.into_inner();
        let (name, header_span) = match inner.next() {
            Some(h) => {
                let span = span_of(&h);
                // `Name`, blanks, `:`: a name holds no blank and no `:`.
                let text = h.as_str();
                let len = text
                    .bytes()
                    .position(|b| matches!(b, b' ' | b'\t' | b':'))
                    .unwrap_or(text.len());
                let name = Ident {
                    text: text[..len].into(),
                    span: Span::new(span.start, span.start + len),
                };
                (name, span)
            }
            None => (
                Ident {
                    text: Default::default(),
                    span: Span::default(),
                },
                Span::default(),
            ),
        };
        self.check_name(&name, "state");
        // Sized once from the pairs left (rows, mostly): a big file has a
        // body per state, and growing each by doubling wastes half of them.
        let mut decl = StateDecl {
            name,
            header: header_span,
            supers: Vec::new(),
            body: Vec::with_capacity(inner.len()),
            block: None,
        };
        for b in inner {
            let span = span_of(&b);
            match b.as_rule() {
                Rule::superref => {
                    let text = b.as_str();
                    let id = Ident {
                        text: text[1..text.len() - 1].into(),
                        span: Span::new(span.start + 1, span.end - 1),
                    };
                    self.check_name(&id, "superstate");
                    if !decl.body.is_empty() || decl.block.is_some() {
                        self.push(
                            Diagnostic::new(
                                Code::MisplacedSuperstate,
                                format!(
                                    "superstate `<{}>` after the rows of `{}`",
                                    id.text, decl.name.text
                                ),
                                Label::new(span, "must follow the state header"),
                            )
                            .with_secondary(Label::new(decl.header, "the state header")),
                        );
                    }
                    decl.supers.push(id);
                }
                Rule::row | Rule::row_fast => {
                    let row = if b.as_rule() == Rule::row_fast {
                        Some(self.row_fast(&b))
                    } else {
                        self.row(b)
                    };
                    if let Some(block) = &decl.block {
                        // The row itself (marker to next state), not the
                        // layout its pair may have taken in after it.
                        let at = row.as_ref().map_or(span, |r| r.span);
                        self.push(
                            Diagnostic::new(
                                Code::RowAfterBlock,
                                format!("row after the child block of `{}`", decl.name.text),
                                Label::new(at, "rows must come before the block"),
                            )
                            .with_secondary(Label::new(block.open, "the block opens here")),
                        );
                    }
                    if let Some(row) = row {
                        decl.body.push(BodyItem::Row(row));
                    }
                }
                Rule::unmarked_row => {
                    self.comments_in(&b);
                    let first = b.into_inner().next();
                    let at = first.as_ref().map_or(span, span_of);
                    self.push(
                        Diagnostic::new(
                            Code::MissingMarker,
                            "row without a `(--)` marker",
                            Label::new(at, "expected `(--)` before the event"),
                        )
                        .with_help(format!("write `(--) {}`", first.map_or("", |f| f.as_str()))),
                    );
                }
                Rule::option => decl.body.push(BodyItem::Option(option(&b))),
                Rule::block => {
                    let block = self.block(b);
                    if let Some(first) = &decl.block {
                        self.push(
                            Diagnostic::new(
                                Code::RowAfterBlock,
                                format!("second child block for `{}`", decl.name.text),
                                Label::new(block.open, "a state has at most one block"),
                            )
                            .with_secondary(Label::new(first.open, "the first block")),
                        );
                    } else {
                        decl.block = Some(block);
                    }
                }
                Rule::stray_body => self.stray_body(b, &decl),
                Rule::comment => self.comment(&b),
                _ => {}
            }
        }
        decl
    }

    fn stray_body(&mut self, p: Pair<'_, Rule>, decl: &StateDecl) {
        self.comments_in(&p);
        let Some(tok) = p.into_inner().next() else {
            return;
        };
        let id = ident(&tok);
        match tok.as_rule() {
            Rule::colon => self.push(Diagnostic::new(
                Code::UnexpectedToken,
                "unexpected `:`",
                Label::new(id.span, "no state name before this"),
            )),
            Rule::action => self.push(
                Diagnostic::new(
                    Code::UnexpectedToken,
                    "action line without a row",
                    Label::new(id.span, "no `(--) Event ->` row before this"),
                )
                .with_secondary(Label::new(decl.header, "in this state")),
            ),
            _ => {
                if self.check_chars(&id) {
                    self.push(
                        Diagnostic::new(
                            Code::UnexpectedToken,
                            format!("unexpected `{}`", id.text),
                            Label::new(
                                id.span,
                                "expected a row `(--) Event -> Next`, `+ Action` or a state header",
                            ),
                        )
                        .with_help("a state header ends with `:`; a row starts with `(--)`"),
                    );
                }
            }
        }
    }

    /// A `row_fast` pair: marker, event, `->`, next state, then `+ Action`
    /// pairs, separated by blanks and line breaks only.
    fn row_fast(&mut self, p: &Pair<'_, Rule>) -> RowDecl {
        let start = p.as_span().start();
        let mut words = words(p);
        let marker = words.next().unwrap_or_default();
        let event = words.next().unwrap_or_default();
        let arrow = words.next().unwrap_or_default().span;
        let target = words.next().unwrap_or_default();
        let mut actions = Vec::new();
        while let Some(plus) = words.next() {
            actions.push(ActionDecl {
                plus: plus.span,
                name: words.next(),
            });
        }
        self.check_event_name(&event);
        self.check_name(&target, "state");
        for name in actions.iter().filter_map(|a| a.name.as_ref()) {
            self.check_name(name, "action");
        }
        let span = Span::new(start, target.span.end);
        RowDecl {
            marker,
            event,
            arrow: Some(arrow),
            target: Some(target),
            actions,
            span,
        }
    }

    fn row(&mut self, p: Pair<'_, Rule>) -> Option<RowDecl> {
        let span = span_of(&p);
        // A row starts with its marker, `(--)` or `(nn)`: four ASCII bytes.
        let marker_span = Span::new(span.start, (span.start + 4).min(span.end));
        let marker = Ident {
            text: self.text[marker_span.range()].into(),
            span: marker_span,
        };
        let mut event = None;
        let mut arrow = None;
        let mut target = None;
        let mut actions = Vec::new();
        let mut end = marker_span.end;
        for part in p.into_inner() {
            match part.as_rule() {
                Rule::row_line => {
                    // Marker, event, `->`, next state.
                    let mut words = words(&part).skip(1);
                    let id = words.next().unwrap_or_default();
                    self.check_event_name(&id);
                    event = Some(id);
                    arrow = words.next().map(|a| a.span);
                    let id = words.next().unwrap_or_default();
                    self.check_name(&id, "state");
                    end = id.span.end;
                    target = Some(id);
                }
                Rule::event => {
                    let id = ident(&part);
                    end = id.span.end;
                    self.check_event_name(&id);
                    event = Some(id);
                }
                Rule::arrow => {
                    let a = span_of(&part);
                    end = a.end;
                    arrow = Some(a);
                }
                Rule::target => {
                    let id = ident(&part);
                    end = id.span.end;
                    self.check_name(&id, "state");
                    target = Some(id);
                }
                Rule::action => actions.push(self.action(part)),
                Rule::comment => self.comment(&part),
                _ => {}
            }
        }
        let Some(event) = event else {
            self.push(
                Diagnostic::new(
                    Code::MissingEvent,
                    "row without an event name",
                    Label::new(marker.span, "expected an event name after this"),
                )
                .with_help("write `(--) Event -> Next`"),
            );
            return None;
        };
        Some(RowDecl {
            marker,
            event,
            arrow,
            target,
            actions,
            span: Span::new(span.start, end),
        })
    }

    fn action(&mut self, p: Pair<'_, Rule>) -> ActionDecl {
        let start = p.as_span().start();
        // An action starts with its `+`, one byte.
        let plus = Span::new(start, start + 1);
        let mut name = None;
        for part in p.into_inner() {
            match part.as_rule() {
                Rule::action_name => {
                    let id = ident(&part);
                    self.check_name(&id, "action");
                    name = Some(id);
                }
                Rule::comment => self.comment(&part),
                _ => {}
            }
        }
        ActionDecl { plus, name }
    }

    fn block(&mut self, p: Pair<'_, Rule>) -> Block {
        let mut inner = p.into_inner();
        let open = inner.next().map_or(Span::default(), |o| span_of(&o));
        let mut close = None;
        // Everything after `{` is an item (or a comment) but the final `}`.
        let items = self.items(
            inner.filter(|part| {
                let is_close = part.as_rule() == Rule::close;
                if is_close {
                    close = Some(span_of(part));
                }
                !is_close
            }),
            false,
        );
        if close.is_none() {
            self.push(
                Diagnostic::new(
                    Code::UnclosedBrace,
                    "unclosed `{`",
                    Label::new(open, "this block is never closed"),
                )
                .with_help("add a `}` after the block's last child state"),
            );
        }
        Block { open, close, items }
    }
}

/// The blank-separated words of a pair that holds no comment (`row_line`,
/// `row_fast`), in order.
fn words<'i>(p: &Pair<'i, Rule>) -> impl Iterator<Item = Ident> + 'i {
    let start = p.as_span().start();
    let text = p.as_str();
    let bytes = text.as_bytes();
    let mut at = 0;
    std::iter::from_fn(move || {
        while at < bytes.len() && bytes[at].is_ascii_whitespace() {
            at += 1;
        }
        if at == bytes.len() {
            return None;
        }
        let from = at;
        while at < bytes.len() && !bytes[at].is_ascii_whitespace() {
            at += 1;
        }
        Some(Ident {
            text: text[from..at].into(),
            span: Span::new(start + from, start + at),
        })
    })
}

fn option(p: &Pair<'_, Rule>) -> OptionLine {
    let text = p.as_str();
    let lead = text.chars().next().unwrap_or('-');
    let body = text.get(lead.len_utf8()..).unwrap_or("").trim_end();
    let start = p.as_span().start();
    OptionLine {
        lead,
        text: body.to_string(),
        span: Span::new(start, start + lead.len_utf8() + body.len()),
    }
}
