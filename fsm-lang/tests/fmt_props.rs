//! Properties of the formatter and of the front end on generated input:
//! formatting is idempotent and keeps the model, and no input panics.

mod common;

use proptest::prelude::*;

#[derive(Clone, Debug)]
struct RowSpec {
    /// 0..6 an event, 6 `$other`, 7 `$entry`, 8 `$exit`.
    event: u8,
    target: Option<usize>,
    actions: Vec<u8>,
    bare_plus: bool,
    numbered: bool,
    omit_arrow: bool,
    respell: u8,
}

#[derive(Clone, Debug)]
struct StateSpec {
    depth: u8,
    rows: Vec<RowSpec>,
    supers: Vec<usize>,
    comment: bool,
    blank: bool,
}

fn row() -> impl Strategy<Value = RowSpec> {
    (
        0u8..9,
        proptest::option::of(0usize..64),
        prop::collection::vec(0u8..5, 0..3),
        any::<bool>(),
        any::<bool>(),
        any::<bool>(),
        any::<u8>(),
    )
        .prop_map(
            |(event, target, actions, bare_plus, numbered, omit_arrow, respell)| RowSpec {
                event,
                target,
                actions,
                bare_plus,
                numbered,
                omit_arrow,
                respell,
            },
        )
}

fn state() -> impl Strategy<Value = StateSpec> {
    (
        0u8..4,
        prop::collection::vec(row(), 0..4),
        prop::collection::vec(0usize..64, 0..2),
        any::<bool>(),
        any::<bool>(),
    )
        .prop_map(|(depth, rows, supers, comment, blank)| StateSpec {
            depth,
            rows,
            supers,
            comment,
            blank,
        })
}

/// Spell a name differently without changing its folded key.
fn respell(name: &str, how: u8) -> String {
    match how % 3 {
        0 => name.to_string(),
        1 => name.to_ascii_uppercase(),
        _ => name.replace('-', "_"),
    }
}

/// Render a valid dialog with an untidy layout.
fn render(states: &[StateSpec]) -> String {
    let n = states.len();
    let name = |i: usize| format!("State-{i}");
    let mut depths = Vec::new();
    for (i, s) in states.iter().enumerate() {
        let prev = if i == 0 { 0 } else { depths[i - 1] };
        depths.push(if i == 0 { 0 } else { s.depth.min(prev + 1) });
    }
    let mut out = String::from("! generated\n-schema=x.c\n");
    let mut open = 0u8;
    for (i, s) in states.iter().enumerate() {
        let d = depths[i];
        while open > d {
            out.push_str("}\n");
            open -= 1;
        }
        if d > open {
            out.push_str(" {\n");
            open += 1;
        }
        if s.blank {
            out.push('\n');
        }
        if s.comment {
            out.push_str("   ! about this state\n");
        }
        out.push_str(&name(i));
        out.push(':');
        // Superstates: only later states, so there is no loop.
        for &sup in &s.supers {
            let j = i + 1 + sup % n.max(1);
            if j < n {
                out.push_str(&format!(" <{}>", respell(&name(j), sup as u8)));
            }
        }
        out.push('\n');
        for r in &s.rows {
            let marker = if r.numbered { "(07)" } else { "(--)" };
            let event = match r.event {
                6 => "$other".to_string(),
                7 => "$entry".to_string(),
                8 => "$exit".to_string(),
                e => respell(&format!("Event-{e}"), r.respell),
            };
            let target = if r.event >= 7 {
                None
            } else {
                r.target.map(|t| respell(&name(t % n), r.respell))
            };
            out.push_str(&format!("  {marker}\t{event}"));
            match &target {
                Some(t) => out.push_str(&format!(" -> {t}")),
                None if r.omit_arrow => {}
                None => out.push_str("   ->"),
            }
            if r.respell % 4 == 0 {
                out.push_str(" ! note");
            }
            out.push('\n');
            for a in &r.actions {
                out.push_str(&format!("      + {}\n", respell(&format!("Act-{a}"), *a)));
            }
            if r.bare_plus {
                out.push_str("  +\n");
            }
        }
    }
    while open > 0 {
        out.push_str("}\n");
        open -= 1;
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn fmt_is_idempotent_and_keeps_the_model(states in prop::collection::vec(state(), 1..10)) {
        let src = render(&states);
        let c = fsm_lang::compile("gen.fsm", src.as_bytes());
        prop_assert!(c.machine.is_some(), "{}\n{}", src, c.diagnostics.render());
        let m = c.machine.unwrap();
        let once = fsm_lang::format::format_source("gen.fsm", src.as_bytes()).unwrap();
        let twice = fsm_lang::format::format_source("gen.fsm", once.as_bytes()).unwrap();
        prop_assert_eq!(&once, &twice);
        let m2 = fsm_lang::compile("gen.fsm", once.as_bytes()).machine.unwrap();
        prop_assert_eq!(common::without_spans(&m), common::without_spans(&m2));
        // Comments survive.
        prop_assert_eq!(src.matches('!').count(), once.matches('!').count());
    }

    #[test]
    fn no_bytes_make_the_front_end_panic(bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        let c = fsm_lang::compile("any.fsm", &bytes);
        let _ = c.diagnostics.render();
        let _ = fsm_lang::format::format_source("any.fsm", &bytes);
    }

    #[test]
    fn token_soup_never_panics_and_round_trips_when_valid(
        toks in prop::collection::vec(prop::sample::select(vec![
            "A:", "B:", "C:", "Defaults:", "(--)", "(12)", "->", "+", "{", "}", "<A>", "<B>",
            "$other", "$entry", "$exit", "Go", "Stop", "A", "B", "Dialog-Return", "Return",
            "\n", " ", "\t", "! c\n", "-opt\n", "/x\n", ":", "x.y", "9z", "\u{1a}", "é",
        ]), 0..60)
    ) {
        let src: String = toks.concat();
        let c = fsm_lang::compile("soup.fsm", src.as_bytes());
        let _ = c.diagnostics.render();
        if let Some(m) = c.machine {
            let once = fsm_lang::format::format_source("soup.fsm", src.as_bytes()).unwrap();
            let twice = fsm_lang::format::format_source("soup.fsm", once.as_bytes()).unwrap();
            prop_assert_eq!(&once, &twice);
            let m2 = fsm_lang::compile("soup.fsm", once.as_bytes()).machine.unwrap();
            prop_assert_eq!(common::without_spans(&m), common::without_spans(&m2));
        }
    }
}

/// A big generated file checks without stack trouble (the speed figure is
/// the criterion bench `benches/check.rs`).
#[test]
fn a_deep_superstate_chain_and_wide_file_check() {
    let mut src = String::new();
    for i in 0..5_000 {
        src.push_str(&format!(
            "S{i}: <S{}>\n    (--) E{} -> S{}\n",
            i + 1,
            i % 50,
            (i + 7) % 5_000
        ));
    }
    src.push_str("S5000:\n    (--) Done ->\n");
    let c = fsm_lang::compile("chain.fsm", src.as_bytes());
    assert!(!c.diagnostics.has_errors(), "{}", c.diagnostics.render());
}
