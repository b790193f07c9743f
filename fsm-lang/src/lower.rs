//! Lower: syntax tree -> [`Machine`], resolving names the way Libero does.
//!
//! - names fold (case, `-` = `_`) and keep their first spelling;
//! - states get ids depth-first in source order; events and actions in order of
//!   first appearance;
//! - a state's own rows: the later of two rows for one event wins (a warning);
//!   a blank next state is [`Target::Stay`]; `$other`, `$entry`, `$exit` are
//!   kept apart;
//! - `<Super>` inheritance, to any depth: a state takes every row (and its
//!   `$other`, `$entry` and `$exit` rows) of each superstate, in the order
//!   listed, for the events it does not define itself; an inherited row whose
//!   next state is that superstate goes to the inheriting state instead.
//!
//! Problems become diagnostics; the machine is still built (with the broken
//! parts left out) so the later checks can report everything else.

use crate::diag::{Code, Diagnostic, Label};
use crate::model::{
    Action, ActionId, Builtin, DialogOption, Event, EventId, Machine, Name, Row, State, StateId,
    Target, fold, fold_compact,
};
use crate::span::Span;
use crate::syntax::ast::{self, BodyItem, Item, OptionLine, StateDecl};
use compact_str::CompactString;
use hashbrown::HashTable;
use rustc_hash::FxHashMap;
use std::collections::hash_map::Entry;
use std::hash::{Hash, Hasher};

/// Past this many diagnostics, "did you mean" is no longer computed.
const MAX_SUGGESTIONS: usize = 200;

/// The most rows all states may hold after superstate inheritance and
/// `$other` expansion; beyond it the file is `too-large` (inheritance can
/// grow the table quadratically in the file's size).
pub const MAX_EFFECTIVE_ROWS: usize = 20_000_000;

/// The default name of the fallback state.
pub const DEFAULTS: &str = "Defaults";

/// Lower `file` into a machine, or `None` when it has no states at all.
pub fn lower(file: &ast::File, diags: &mut Vec<Diagnostic>) -> Option<Machine> {
    let mut cx = Lower {
        diags: std::mem::take(diags),
        ..Lower::default()
    };
    cx.collect_items(&file.items, None, 0);
    if cx.decls.is_empty() {
        *diags = cx.diags;
        diags.push(
            Diagnostic::new(
                Code::NoStates,
                "the file has no states",
                Label::new(Span::new(0, 0), "expected a state header such as `Ready:`"),
            )
            .with_help(
                "a dialog is a list of states: `Name:` followed by rows `(--) Event -> Next`",
            ),
        );
        return None;
    }
    let machine = cx.build();
    *diags = cx.diags;
    Some(machine)
}

/// A name as a lookup key: hashed and compared as [`fold`] would fold it,
/// without building the folded string. Folding only touches ASCII bytes, so
/// it can work byte by byte on UTF-8.
#[derive(Clone, Copy, Debug)]
struct Key<'a>(&'a str);

fn fold_byte(b: u8) -> u8 {
    if b == b'-' {
        b'_'
    } else {
        b.to_ascii_lowercase()
    }
}

impl PartialEq for Key<'_> {
    fn eq(&self, other: &Self) -> bool {
        self.0.len() == other.0.len()
            && self
                .0
                .bytes()
                .zip(other.0.bytes())
                .all(|(a, b)| fold_byte(a) == fold_byte(b))
    }
}

impl Eq for Key<'_> {}

impl Hash for Key<'_> {
    fn hash<H: Hasher>(&self, h: &mut H) {
        // Eight folded bytes at a time, each word mixed into every bit (a
        // multiply only carries upwards; the shift brings the top back down),
        // so whatever the hasher does with the result, names that differ
        // in one late character still spread over the table.
        let mut acc = self.0.len() as u64;
        for chunk in self.0.as_bytes().chunks(8) {
            let mut word = [0u8; 8];
            for (w, &b) in word.iter_mut().zip(chunk) {
                *w = fold_byte(b);
            }
            acc = (acc ^ u64::from_le_bytes(word)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
            acc ^= acc >> 29;
        }
        h.write_u64(acc);
    }
}

/// The hash of a folded name.
fn key_hash(key: &str) -> u64 {
    let mut h = rustc_hash::FxHasher::default();
    h.write(key.as_bytes());
    h.finish()
}

#[derive(Default)]
struct Lower<'a> {
    decls: Vec<&'a StateDecl>,
    parents: Vec<Option<StateId>>,
    depths: Vec<u32>,
    options: Vec<&'a OptionLine>,
    /// State ids by folded name: the table holds ids only (4 bytes each,
    /// so it stays in cache in a big file) and compares against
    /// `state_keys`, the folded names in state order (next states are
    /// mostly near the state that names them, so that is in cache too).
    by_key: HashTable<StateId>,
    state_keys: Vec<CompactString>,
    /// States whose name an earlier state already has (reported).
    dups: Vec<StateId>,
    events: Vec<Event>,
    event_keys: FxHashMap<Key<'a>, EventId>,
    actions: Vec<Action>,
    action_keys: FxHashMap<Key<'a>, ActionId>,
    diags: Vec<Diagnostic>,
}

/// A state's rows as written (after the later-row-wins rule), before
/// inheritance.
#[derive(Clone, Default)]
struct OwnRows {
    rows: Vec<Row>,
    other: Option<Row>,
    entry: Option<Vec<ActionId>>,
    exit: Option<Vec<ActionId>>,
}

/// Per-state work space of [`Lower::own_rows`], kept to spare allocations.
#[derive(Default)]
struct RowScratch<'a> {
    /// Where each event's surviving row was written, for the warning.
    seen: FxHashMap<Key<'a>, Span>,
    /// Index of each event's row in the rows so far; overridden rows are
    /// dropped at the end (the later row wins).
    slot: FxHashMap<EventId, usize>,
    replaced: Vec<bool>,
}

const ENTRY: Key<'static> = Key("$entry");
const EXIT: Key<'static> = Key("$exit");
const OTHER: Key<'static> = Key("$other");

impl<'a> Lower<'a> {
    fn collect_items(&mut self, items: &'a [Item], parent: Option<StateId>, depth: u32) {
        for item in items {
            match item {
                Item::Option(o) => self.options.push(o),
                Item::State(s) => self.collect_state(s, parent, depth),
            }
        }
    }

    /// Number the state, register its name, and go down its block. The
    /// walk touches each declaration's header only: its body is read once,
    /// later, by [`Lower::own_rows`] (a big file's syntax tree does not fit
    /// in the cache, so every extra pass over it costs a trip to memory).
    fn collect_state(&mut self, decl: &'a StateDecl, parent: Option<StateId>, depth: u32) {
        let id = StateId(self.decls.len() as u32);
        self.decls.push(decl);
        self.parents.push(parent);
        self.depths.push(depth);
        self.state_keys.push(CompactString::default());
        self.register_state(id, decl);
        if let Some(block) = &decl.block {
            self.collect_items(&block.items, Some(id), depth + 1);
        }
    }

    /// Map the state's folded name to its id; report a duplicate (across
    /// all levels).
    fn register_state(&mut self, id: StateId, d: &'a StateDecl) {
        if d.name.text.is_empty() {
            return;
        }
        let key = fold_compact(&d.name.text);
        let hash = key_hash(&key);
        self.state_keys[id.index()] = key;
        let keys = &self.state_keys;
        let same = |s: &StateId| keys[s.index()] == keys[id.index()];
        match self
            .by_key
            .entry(hash, same, |s| key_hash(&keys[s.index()]))
        {
            hashbrown::hash_table::Entry::Occupied(first) => {
                let f = self.decls[first.get().index()];
                self.dups.push(id);
                self.diags.push(
                    Diagnostic::new(
                        Code::DuplicateState,
                        format!("state `{}` is defined twice", d.name.text),
                        Label::new(d.name.span, "defined again here"),
                    )
                    .with_secondary(Label::new(f.name.span, "first defined here"))
                    .with_note("state names are unique across the whole file, at every nesting level, ignoring case and `-`/`_`"),
                );
            }
            hashbrown::hash_table::Entry::Vacant(slot) => {
                slot.insert(id);
            }
        }
    }

    fn build(&mut self) -> Machine {
        let n = self.decls.len();
        // One pass over the bodies: rows (naming events and actions as they
        // first appear), superstates, options.
        let mut scratch = RowScratch::default();
        let mut rows: Vec<OwnRows> = Vec::with_capacity(n);
        let mut supers: Vec<Vec<StateId>> = Vec::with_capacity(n);
        let mut heads: Vec<(Name, Span)> = Vec::with_capacity(n);
        for i in 0..n {
            let d = self.decls[i];
            let name = Name {
                text: d.name.text.clone(),
                key: self.state_keys[i].clone(),
            };
            heads.push((name, d.header));
            rows.push(self.own_rows(StateId(i as u32), &mut scratch));
            supers.push(self.superstates_of(i));
        }
        self.options.sort_by_key(|o| o.span.start);
        let defaults = self.find_defaults();
        self.break_superstate_loops(&mut supers);
        if inherit(&mut rows, &supers, self.events.len()).is_err() {
            let first = self.decls[0];
            self.diags.push(
                Diagnostic::new(
                    Code::TooLarge,
                    format!("the dialog's table would exceed {MAX_EFFECTIVE_ROWS} rows"),
                    Label::new(first.name.span, "in this dialog"),
                )
                .with_note(
                    "superstate inheritance and `$other` copy rows into every state that uses them",
                ),
            );
            rows.iter_mut().for_each(|r| *r = OwnRows::default());
        }

        let mut states: Vec<State> = rows
            .into_iter()
            .zip(heads)
            .enumerate()
            .map(|(i, (r, (name, span)))| State {
                name,
                span,
                parent: self.parents[i],
                children: Vec::new(),
                superstates: std::mem::take(&mut supers[i]),
                depth: self.depths[i],
                rows: r.rows,
                other: r.other,
                entry: r.entry.unwrap_or_default(),
                exit: r.exit.unwrap_or_default(),
            })
            .collect();
        for i in 0..states.len() {
            if let Some(p) = self.parents[i] {
                states[p.index()].children.push(StateId(i as u32));
            }
        }
        Machine {
            options: self
                .options
                .iter()
                .map(|o| DialogOption {
                    text: o.text.clone(),
                    span: o.span,
                })
                .collect(),
            states,
            events: std::mem::take(&mut self.events),
            actions: std::mem::take(&mut self.actions),
            initial: StateId(0),
            defaults,
        }
    }

    /// The fallback state: top level, named `Defaults` or by `-defaults=`.
    fn find_defaults(&mut self) -> Option<StateId> {
        let option = self.options.iter().rev().find_map(|o| {
            let (k, v) = o.text.split_once('=')?;
            (fold(k.trim()) == "defaults").then(|| (v.trim().to_string(), o.span))
        });
        let name = option
            .as_ref()
            .map_or(DEFAULTS.to_string(), |(n, _)| n.clone());
        let key = Key(&name);
        // Every state of that name: the first one registered, and the
        // duplicates (few), in source order.
        let mut named: Vec<usize> = self
            .state_named(&name)
            .map(|s| s.index())
            .into_iter()
            .collect();
        named.extend(
            self.dups
                .iter()
                .map(|s| s.index())
                .filter(|&i| Key(&self.decls[i].name.text) == key),
        );
        named.sort_unstable();
        let mut found = None;
        for i in named {
            let d = self.decls[i];
            if self.parents[i].is_some() {
                self.diags.push(
                    Diagnostic::new(
                        Code::DefaultsInBlock,
                        format!("`{}` inside a block", d.name.text),
                        Label::new(d.name.span, "the fallback state must be at the top level"),
                    )
                    .with_note(
                        "the fallback state is searched from every state; move it out of the block",
                    ),
                );
            } else if found.is_none() {
                found = Some(StateId(i as u32));
            }
        }
        if let (None, Some((n, span))) = (found, option) {
            let d = self.undefined_state(&n, span, "the `-defaults=` option names no state");
            self.diags.push(d);
        }
        found
    }

    /// The state of that name (folded), if any.
    fn state_named(&self, name: &str) -> Option<StateId> {
        let key = fold_compact(name);
        self.by_key
            .find(key_hash(&key), |s| self.state_keys[s.index()] == key)
            .copied()
    }

    /// The id of an event, numbered in order of first appearance.
    fn intern_event(&mut self, id: &'a ast::Ident) -> EventId {
        match self.event_keys.entry(Key(&id.text)) {
            Entry::Occupied(e) => *e.get(),
            Entry::Vacant(slot) => {
                let e = EventId(self.events.len() as u32);
                slot.insert(e);
                self.events.push(Event {
                    name: Name::new(&id.text),
                    span: id.span,
                });
                e
            }
        }
    }

    /// The id of an action, numbered in order of first appearance.
    fn intern_action(&mut self, id: &'a ast::Ident) -> ActionId {
        match self.action_keys.entry(Key(&id.text)) {
            Entry::Occupied(a) => *a.get(),
            Entry::Vacant(slot) => {
                let a = ActionId(self.actions.len() as u32);
                slot.insert(a);
                let name = Name::new(&id.text);
                self.actions.push(Action {
                    builtin: Builtin::from_key(&name.key),
                    name,
                    span: id.span,
                });
                a
            }
        }
    }

    fn undefined_state(&self, name: &str, span: Span, message: &str) -> Diagnostic {
        let mut d = Diagnostic::new(
            Code::UndefinedState,
            format!("undefined state `{name}`"),
            Label::new(span, message),
        );
        if let Some(s) = self.suggest(name) {
            let sd = self.decls[s.index()];
            d = d
                .with_help(format!("did you mean `{}`?", sd.name.text))
                .with_secondary(Label::new(sd.name.span, "a state with a similar name"));
        }
        d
    }

    /// The state whose name is closest to `name` by edit distance, if close.
    fn suggest(&self, name: &str) -> Option<StateId> {
        // Each suggestion scans every state: bound the work on huge broken files.
        if self.diags.len() > MAX_SUGGESTIONS {
            return None;
        }
        let key = fold(name);
        let limit = (key.chars().count() / 3).max(2);
        self.decls
            .iter()
            .enumerate()
            .filter(|(_, d)| !d.name.text.is_empty())
            .map(|(i, d)| (strsim::levenshtein(&key, &fold(&d.name.text)), i))
            .filter(|&(dist, _)| dist <= limit)
            .min()
            .map(|(_, i)| StateId(i as u32))
    }

    fn own_rows(&mut self, id: StateId, scratch: &mut RowScratch<'a>) -> OwnRows {
        let decl: &'a StateDecl = self.decls[id.index()];
        let mut own = OwnRows {
            rows: Vec::with_capacity(decl.body.len()),
            ..OwnRows::default()
        };
        let RowScratch {
            seen,
            slot,
            replaced,
        } = scratch;
        seen.clear();
        slot.clear();
        replaced.clear();
        for b in &decl.body {
            let row = match b {
                BodyItem::Row(row) => row,
                BodyItem::Option(o) => {
                    self.options.push(o);
                    continue;
                }
            };
            let key = Key(&row.event.text);
            let actions: Vec<ActionId> = row
                .actions
                .iter()
                .filter_map(|a| a.name.as_ref())
                .map(|a| self.intern_action(a))
                .collect();
            if let Some(prev) = seen.insert(key, row.span) {
                self.diags.push(
                    Diagnostic::new(
                        Code::DuplicateRow,
                        format!(
                            "state `{}` has two rows for `{}`; the later one wins",
                            decl.name.text, row.event.text
                        ),
                        Label::new(row.span, "this row is used"),
                    )
                    .with_secondary(Label::new(prev, "this row is overridden"))
                    .with_help("remove one of the rows"),
                );
            }
            if key == ENTRY || key == EXIT {
                if let Some(t) = &row.target {
                    self.diags.push(
                        Diagnostic::new(
                            Code::EntryExitNextState,
                            format!("`{}` row with a next state", row.event.text),
                            Label::new(t.span, "must be blank"),
                        )
                        .with_help(format!(
                            "write `(--) {} ->` with no next state; entry and exit actions never change the state",
                            row.event.text
                        )),
                    );
                }
                if key == ENTRY {
                    own.entry = Some(actions);
                } else {
                    own.exit = Some(actions);
                }
                continue;
            }
            let target = match &row.target {
                None => Target::Stay,
                Some(t) => match self.state_named(&t.text) {
                    Some(s) => Target::State(s),
                    None => {
                        if !t.text.is_empty() && crate::syntax::is_valid_name(&t.text) {
                            let d = self.undefined_state(&t.text, t.span, "no state has this name");
                            self.diags.push(d);
                        }
                        Target::Stay
                    }
                },
            };
            if key == OTHER {
                own.other = Some(Row {
                    event: EventId::OTHER,
                    target,
                    actions,
                    span: row.span,
                    defined_in: id,
                });
                continue;
            }
            if row.event.text.starts_with('$') {
                continue; // an unknown special event, already reported
            }
            let event = self.intern_event(&row.event);
            let new = Row {
                event,
                target,
                actions,
                span: row.span,
                defined_in: id,
            };
            if let Some(i) = slot.insert(event, own.rows.len()) {
                replaced[i] = true;
            }
            own.rows.push(new);
            replaced.push(false);
        }
        if replaced.iter().any(|&r| r) {
            let mut keep = replaced.iter().map(|&r| !r);
            own.rows.retain(|_| keep.next().unwrap_or(true));
        }
        own
    }

    /// The span of the first `<Super>` of state `s` that names `p`.
    fn super_span(&self, s: usize, p: StateId) -> Span {
        self.decls[s]
            .supers
            .iter()
            .find(|r| self.state_named(&r.text) == Some(p))
            .map_or(Span::default(), |r| r.span)
    }

    /// Resolve the `<Super>`s of state `i`; report undefined ones.
    fn superstates_of(&mut self, i: usize) -> Vec<StateId> {
        let d: &'a StateDecl = self.decls[i];
        let mut supers = Vec::new();
        for s in &d.supers {
            match self.state_named(&s.text) {
                Some(p) => {
                    if !supers.contains(&p) {
                        supers.push(p);
                    }
                }
                None => {
                    if !crate::syntax::is_valid_name(&s.text) {
                        continue;
                    }
                    let mut d = Diagnostic::new(
                        Code::UndefinedSuperstate,
                        format!("undefined superstate `{}`", s.text),
                        Label::new(s.span, "no state has this name"),
                    );
                    if let Some(sug) = self.suggest(&s.text) {
                        d = d.with_help(format!(
                            "did you mean `{}`?",
                            self.decls[sug.index()].name.text
                        ));
                    }
                    self.diags.push(d);
                }
            }
        }
        supers
    }

    /// Report superstate loops. Edges that close a loop are dropped so
    /// inheritance stays well defined.
    fn break_superstate_loops(&mut self, supers: &mut [Vec<StateId>]) {
        // Iterative depth-first search for back edges (chains may be long).
        let n = self.decls.len();
        let mut colour = vec![0u8; n]; // 0 new, 1 on the stack, 2 done
        let mut stack: Vec<(usize, usize)> = Vec::new();
        for root in 0..n {
            if colour[root] != 0 {
                continue;
            }
            stack.clear();
            stack.push((root, 0));
            colour[root] = 1;
            while let Some(&(s, next)) = stack.last() {
                if next >= supers[s].len() {
                    colour[s] = 2;
                    stack.pop();
                    continue;
                }
                let p = supers[s][next].index();
                if let Some(top) = stack.last_mut() {
                    top.1 += 1;
                }
                match colour[p] {
                    0 => {
                        colour[p] = 1;
                        stack.push((p, 0));
                    }
                    1 => {
                        // The loop: from `p` along the stack back to `s`, then `p`.
                        let from = stack.iter().position(|&(x, _)| x == p).unwrap_or(0);
                        let mut names: Vec<&str> = stack[from..]
                            .iter()
                            .map(|&(x, _)| self.decls[x].name.text.as_str())
                            .collect();
                        names.push(self.decls[p].name.text.as_str());
                        let span = self.super_span(s, StateId(p as u32));
                        let d = Diagnostic::new(
                            Code::SuperstateLoop,
                            format!("superstate loop: {}", names.join(" -> ")),
                            Label::new(span, "this reference closes the loop"),
                        )
                        .with_note("a state cannot inherit from itself, directly or through other superstates");
                        self.diags.push(d);
                        supers[s].remove(next);
                        if let Some(top) = stack.last_mut() {
                            top.1 -= 1;
                        }
                    }
                    _ => {}
                }
            }
        }
    }
}

/// Apply superstate inheritance to every state, in place: `rows[s]` goes
/// from the state's own rows to its effective ones (the graph has no
/// loops). `Err` when the table grows past [`MAX_EFFECTIVE_ROWS`].
fn inherit(rows: &mut [OwnRows], supers: &[Vec<StateId>], events: usize) -> Result<(), ()> {
    let n = rows.len();
    let mut total = 0usize;
    let mut done = vec![false; n];
    // `mark[e] == s` when state `s` already has a row for event `e`.
    let mut mark: Vec<u32> = vec![u32::MAX; events];
    let mut stack = Vec::new();
    for root in 0..n {
        // Post-order over the superstate graph, iteratively.
        stack.clear();
        stack.push((root, false));
        while let Some((s, expanded)) = stack.pop() {
            if done[s] {
                continue;
            }
            if !expanded {
                stack.push((s, true));
                for p in &supers[s] {
                    if !done[p.index()] {
                        stack.push((p.index(), false));
                    }
                }
                continue;
            }
            let mut eff = std::mem::take(&mut rows[s]);
            let me = StateId(s as u32);
            for r in &eff.rows {
                mark[r.event.index()] = s as u32;
            }
            for &p in &supers[s] {
                if !done[p.index()] {
                    continue;
                }
                let parent = &rows[p.index()];
                let redirect = |r: &Row| {
                    let mut r = r.clone();
                    if r.target == Target::State(p) {
                        r.target = Target::State(me);
                    }
                    r
                };
                eff.rows.reserve(parent.rows.len());
                for r in &parent.rows {
                    let m = &mut mark[r.event.index()];
                    if *m != s as u32 {
                        *m = s as u32;
                        eff.rows.push(redirect(r));
                    }
                }
                if eff.other.is_none() {
                    eff.other = parent.other.as_ref().map(redirect);
                }
                if eff.entry.is_none() {
                    eff.entry = parent.entry.clone();
                }
                if eff.exit.is_none() {
                    eff.exit = parent.exit.clone();
                }
            }
            total += if eff.other.is_some() {
                events
            } else {
                eff.rows.len()
            };
            if total > MAX_EFFECTIVE_ROWS {
                return Err(());
            }
            rows[s] = eff;
            done[s] = true;
        }
    }
    Ok(())
}
