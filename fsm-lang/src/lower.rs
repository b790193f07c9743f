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
    Target, fold,
};
use crate::span::Span;
use crate::syntax::ast::{self, BodyItem, Item, OptionLine, StateDecl};
use std::collections::HashMap;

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
    let mut cx = Lower::default();
    cx.collect_items(&file.items, None, 0);
    if cx.decls.is_empty() {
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
    cx.diags = std::mem::take(diags);
    let machine = cx.build();
    *diags = cx.diags;
    Some(machine)
}

#[derive(Default)]
struct Lower<'a> {
    decls: Vec<&'a StateDecl>,
    parents: Vec<Option<StateId>>,
    depths: Vec<u32>,
    options: Vec<&'a OptionLine>,
    by_key: HashMap<String, StateId>,
    events: Vec<Event>,
    event_keys: HashMap<String, EventId>,
    actions: Vec<Action>,
    action_keys: HashMap<String, ActionId>,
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

impl<'a> Lower<'a> {
    fn collect_items(&mut self, items: &'a [Item], parent: Option<StateId>, depth: u32) {
        for item in items {
            match item {
                Item::Option(o) => self.options.push(o),
                Item::State(s) => self.collect_state(s, parent, depth),
            }
        }
    }

    fn collect_state(&mut self, decl: &'a StateDecl, parent: Option<StateId>, depth: u32) {
        let id = StateId(self.decls.len() as u32);
        self.decls.push(decl);
        self.parents.push(parent);
        self.depths.push(depth);
        for b in &decl.body {
            if let BodyItem::Option(o) = b {
                self.options.push(o);
            }
        }
        if let Some(block) = &decl.block {
            self.collect_items(&block.items, Some(id), depth + 1);
        }
    }

    fn build(&mut self) -> Machine {
        self.options.sort_by_key(|o| o.span.start);
        self.register_states();
        let defaults = self.find_defaults();
        self.intern_names();
        let own: Vec<OwnRows> = (0..self.decls.len())
            .map(|i| self.own_rows(StateId(i as u32)))
            .collect();
        let supers = self.resolve_superstates();
        let (rows, other, entry, exit) = match inherit(&own, &supers, self.events.len()) {
            Ok(t) => t,
            Err(()) => {
                let first = self.decls[0];
                self.diags.push(
                    Diagnostic::new(
                        Code::TooLarge,
                        format!("the dialog's table would exceed {MAX_EFFECTIVE_ROWS} rows"),
                        Label::new(first.name.span, "in this dialog"),
                    )
                    .with_note("superstate inheritance and `$other` copy rows into every state that uses them"),
                );
                let n = own.len();
                (
                    vec![Vec::new(); n],
                    vec![None; n],
                    vec![Vec::new(); n],
                    vec![Vec::new(); n],
                )
            }
        };

        let mut states: Vec<State> = self
            .decls
            .iter()
            .enumerate()
            .map(|(i, d)| State {
                name: Name::new(&d.name.text),
                span: d.header,
                parent: self.parents[i],
                children: Vec::new(),
                superstates: supers[i].clone(),
                depth: self.depths[i],
                rows: Vec::new(),
                other: None,
                entry: Vec::new(),
                exit: Vec::new(),
            })
            .collect();
        for (i, (((r, o), en), ex)) in rows.into_iter().zip(other).zip(entry).zip(exit).enumerate()
        {
            states[i].rows = r;
            states[i].other = o;
            states[i].entry = en;
            states[i].exit = ex;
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

    /// Map folded names to ids; report duplicates (across all levels).
    fn register_states(&mut self) {
        for (i, d) in self.decls.iter().enumerate() {
            let key = fold(&d.name.text);
            if d.name.text.is_empty() {
                continue;
            }
            match self.by_key.get(&key) {
                Some(&first) => {
                    let f = self.decls[first.index()];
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
                None => {
                    self.by_key.insert(key, StateId(i as u32));
                }
            }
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
        let key = fold(&name);
        let mut found = None;
        for (i, d) in self.decls.iter().enumerate() {
            if fold(&d.name.text) != key {
                continue;
            }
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

    fn intern_names(&mut self) {
        for d in &self.decls {
            for row in d.rows() {
                let key = fold(&row.event.text);
                if !row.event.text.starts_with('$') && !self.event_keys.contains_key(&key) {
                    self.event_keys
                        .insert(key, EventId(self.events.len() as u32));
                    self.events.push(Event {
                        name: Name::new(&row.event.text),
                        span: row.event.span,
                    });
                }
                for a in row.actions.iter().filter_map(|a| a.name.as_ref()) {
                    let key = fold(&a.text);
                    if !self.action_keys.contains_key(&key) {
                        self.action_keys
                            .insert(key.clone(), ActionId(self.actions.len() as u32));
                        self.actions.push(Action {
                            name: Name::new(&a.text),
                            builtin: Builtin::from_key(&key),
                            span: a.span,
                        });
                    }
                }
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

    fn own_rows(&mut self, id: StateId) -> OwnRows {
        let decl = self.decls[id.index()];
        let mut own = OwnRows::default();
        // Where each event's surviving row was written, for the warning.
        let mut seen: HashMap<String, Span> = HashMap::new();
        // Index of each event's row in `own.rows`; overridden rows are dropped
        // at the end (the later row wins).
        let mut slot: HashMap<EventId, usize> = HashMap::new();
        let mut replaced: Vec<bool> = Vec::new();
        for row in decl.rows() {
            let key = fold(&row.event.text);
            let actions: Vec<ActionId> = row
                .actions
                .iter()
                .filter_map(|a| a.name.as_ref())
                .filter_map(|a| self.action_keys.get(&fold(&a.text)).copied())
                .collect();
            if let Some(prev) = seen.insert(key.clone(), row.span) {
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
            match key.as_str() {
                "$entry" | "$exit" => {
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
                    if key == "$entry" {
                        own.entry = Some(actions);
                    } else {
                        own.exit = Some(actions);
                    }
                    continue;
                }
                _ => {}
            }
            let target = match &row.target {
                None => Target::Stay,
                Some(t) => match self.by_key.get(&fold(&t.text)) {
                    Some(&s) => Target::State(s),
                    None => {
                        if !t.text.is_empty() && crate::syntax::is_valid_name(&t.text) {
                            let d = self.undefined_state(&t.text, t.span, "no state has this name");
                            self.diags.push(d);
                        }
                        Target::Stay
                    }
                },
            };
            if key == "$other" {
                own.other = Some(Row {
                    event: EventId::OTHER,
                    target,
                    actions,
                    span: row.span,
                    defined_in: id,
                });
                continue;
            }
            if key.starts_with('$') {
                continue; // an unknown special event, already reported
            }
            let Some(&event) = self.event_keys.get(&key) else {
                continue;
            };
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

    /// Resolve every `<Super>`; report undefined ones and loops. Edges that
    /// close a loop are dropped so inheritance stays well defined.
    fn resolve_superstates(&mut self) -> Vec<Vec<StateId>> {
        let mut supers: Vec<Vec<StateId>> = vec![Vec::new(); self.decls.len()];
        let mut spans: HashMap<(StateId, StateId), Span> = HashMap::new();
        for (i, d) in self.decls.iter().enumerate() {
            for s in &d.supers {
                match self.by_key.get(&fold(&s.text)) {
                    Some(&p) => {
                        if !supers[i].contains(&p) {
                            supers[i].push(p);
                            spans.insert((StateId(i as u32), p), s.span);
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
        }
        // Iterative depth-first search for back edges (chains may be long).
        let n = self.decls.len();
        let mut colour = vec![0u8; n]; // 0 new, 1 on the stack, 2 done
        for root in 0..n {
            if colour[root] != 0 {
                continue;
            }
            let mut stack: Vec<(usize, usize)> = vec![(root, 0)];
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
                        let edge = (StateId(s as u32), StateId(p as u32));
                        let span = spans.get(&edge).copied().unwrap_or_default();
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
        supers
    }
}

type Inherited = (
    Vec<Vec<Row>>,
    Vec<Option<Row>>,
    Vec<Vec<ActionId>>,
    Vec<Vec<ActionId>>,
);

/// Apply superstate inheritance to every state (the graph has no loops).
fn inherit(own: &[OwnRows], supers: &[Vec<StateId>], events: usize) -> Result<Inherited, ()> {
    let n = own.len();
    let mut total = 0usize;
    let mut done: Vec<Option<OwnRows>> = vec![None; n];
    for root in 0..n {
        // Post-order over the superstate graph, iteratively.
        let mut stack = vec![(root, false)];
        while let Some((s, expanded)) = stack.pop() {
            if done[s].is_some() {
                continue;
            }
            if !expanded {
                stack.push((s, true));
                for p in &supers[s] {
                    if done[p.index()].is_none() {
                        stack.push((p.index(), false));
                    }
                }
                continue;
            }
            let mut eff = own[s].clone();
            let me = StateId(s as u32);
            let mut have: std::collections::HashSet<EventId> =
                eff.rows.iter().map(|r| r.event).collect();
            for &p in &supers[s] {
                let Some(parent) = done[p.index()].as_ref() else {
                    continue;
                };
                let redirect = |r: &Row| {
                    let mut r = r.clone();
                    if r.target == Target::State(p) {
                        r.target = Target::State(me);
                    }
                    r
                };
                for r in &parent.rows {
                    if have.insert(r.event) {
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
            done[s] = Some(eff);
        }
    }
    let mut rows = Vec::with_capacity(n);
    let mut other = Vec::with_capacity(n);
    let mut entry = Vec::with_capacity(n);
    let mut exit = Vec::with_capacity(n);
    for d in done {
        let d = d.unwrap_or_default();
        rows.push(d.rows);
        other.push(d.other);
        entry.push(d.entry.unwrap_or_default());
        exit.push(d.exit.unwrap_or_default());
    }
    Ok((rows, other, entry, exit))
}
