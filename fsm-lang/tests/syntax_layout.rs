//! The syntax tree does not depend on how the grammar gets to it: a row on
//! one line (read in one piece) and a row spread over lines with comments
//! (read token by token) give the same spans, and every comment is kept, in
//! order, wherever it sits.

use fsm_lang::syntax::ast::{BodyItem, File, Item, RowDecl};

fn parse(text: &str) -> File {
    let parsed = fsm_lang::parse("t.fsm", text.as_bytes());
    parsed.file.expect("text parses")
}

fn first_row(file: &File) -> &RowDecl {
    let Item::State(s) = &file.items[0] else {
        panic!("expected a state first");
    };
    match &s.body[0] {
        BodyItem::Row(r) => r,
        BodyItem::Option(_) => panic!("expected a row first"),
    }
}

fn at(text: &str, needle: &str) -> usize {
    text.find(needle).expect("needle in text")
}

#[test]
fn one_line_row_spans() {
    let text = "Ready:\n    (--) Go\t->  Done\n          + Start\nDone:\n";
    let file = parse(text);
    let row = first_row(&file);
    assert_eq!(row.marker.text, "(--)");
    assert_eq!(row.marker.span.start, at(text, "(--)"));
    assert_eq!(row.event.text, "Go");
    assert_eq!(row.event.span.start, at(text, "Go"));
    assert_eq!(row.arrow.map(|a| a.start), Some(at(text, "->")));
    let target = row.target.as_ref().expect("a next state");
    assert_eq!(target.text, "Done");
    assert_eq!(target.span.start, at(text, "Done"));
    assert_eq!(row.span.end, target.span.end);
    assert_eq!(row.actions.len(), 1);
    assert_eq!(row.actions[0].plus.start, at(text, "+"));
}

#[test]
fn one_line_and_spread_rows_agree() {
    let one = "A:\n (--) Ev -> B\nB:\n";
    let spread = "A:\n (--) ! c1\n Ev\n -> ! c2\n B\nB:\n";
    let (f1, f2) = (parse(one), parse(spread));
    let (r1, r2) = (first_row(&f1), first_row(&f2));
    assert_eq!(r1.event.text, r2.event.text);
    assert_eq!(
        r1.target.as_ref().map(|t| &t.text),
        r2.target.as_ref().map(|t| &t.text)
    );
    assert_eq!(r2.event.span.start, at(spread, "Ev"));
    assert_eq!(r2.arrow.map(|a| a.start), Some(at(spread, "->")));
    assert_eq!(
        r2.target.as_ref().map(|t| t.span.start),
        Some(at(spread, " B\n") + 1)
    );
    assert!(f1.comments.is_empty());
    let texts: Vec<&str> = f2.comments.iter().map(|c| c.text.as_str()).collect();
    assert_eq!(texts, ["! c1", "! c2"]);
    assert!(f2.comments.iter().all(|c| c.trailing));
}

#[test]
fn comments_everywhere_are_kept_in_order() {
    let text = "! head\n-schema=x ! opt\nA: ! hdr\n (--) Go -> B ! row\n + ! act\n Run\nB:\n (--) X -> A\n + Stop ! end\n";
    let file = parse(text);
    let got: Vec<(&str, bool)> = file
        .comments
        .iter()
        .map(|c| (c.text.as_str(), c.trailing))
        .collect();
    assert_eq!(
        got,
        [
            ("! head", false),
            ("! opt", true),
            ("! hdr", true),
            ("! row", true),
            ("! act", true),
            ("! end", true),
        ]
    );
    for c in &file.comments {
        assert_eq!(&text[c.span.range()], c.text);
    }
}

#[test]
fn comments_inside_strays_are_kept() {
    // A row before any state and a row without a marker (with an action):
    // each is a diagnostic, and the comments inside them still count.
    let text = "(--) Go ! a\n -> B\nB:\n Ev ! b\n -> B\n + ! c\n Act\n";
    let parsed = fsm_lang::parse("t.fsm", text.as_bytes());
    let file = parsed.file.expect("text parses");
    let texts: Vec<&str> = file.comments.iter().map(|c| c.text.as_str()).collect();
    assert_eq!(texts, ["! a", "! b", "! c"]);
    assert!(parsed.diagnostics.has_errors());
}

// The grammar reads a plain row (`(--) Event -> Next` and `+ Action` lines,
// nothing else between) in one piece, and anything else token by token. The
// one-piece form only takes `(--)` markers, so writing `(00)` instead sends
// the same text down the token-by-token path: both must give the same tree
// and the same diagnostics (markers aside, which differ by construction).
/// Text that is mostly rows, each a near miss of the plain shape: every
/// piece (blank, name, arrow, `+`, tail) drawn from plain and odd variants.
fn rowish() -> impl proptest::strategy::Strategy<Value = String> {
    use proptest::prelude::*;
    let sep = prop::sample::select(vec![
        " ", " ", "\t", "  ", "", "\n", "\r\n", " ! c\n", "\u{0B}",
    ]);
    let name = prop::sample::select(vec![
        "Go",
        "Go",
        "A",
        "Foo-Bar_1",
        "x.y",
        "$other",
        "\u{e9}",
        "9z",
        "A:",
        "B :",
        "",
        "{",
        "}",
    ]);
    let tail = prop::sample::select(vec![
        "",
        "\n",
        " ",
        " :",
        ":",
        " ! c",
        "\n+ X",
        "\n+\nX",
        "\n  + X:",
        "{",
        "}",
        "+x",
        "\n    Next:\n",
        "\n(--) Go -> A",
        " -> B",
        "\n-x\n",
        "\n<A>",
    ]);
    let action = (
        sep.clone(),
        prop::sample::select(vec!["+", "+", "+x", "-"]),
        sep.clone(),
        name.clone(),
    );
    let row = (
        prop::sample::select(vec!["(--)", "(--)", "(--)", "(12)", "(-)"]),
        sep.clone(),
        name.clone(),
        sep.clone(),
        prop::sample::select(vec!["->", "->", "-->", "-", ""]),
        sep.clone(),
        name,
        prop::collection::vec(action, 0..3),
        tail,
    )
        .prop_map(|(m, s1, e, s2, a, s3, t, acts, tail)| {
            let mut r = format!("{m}{s1}{e}{s2}{a}{s3}{t}");
            for (s4, plus, s5, n) in acts {
                r.push_str(&format!("{s4}{plus}{s5}{n}"));
            }
            r.push_str(tail);
            r
        });
    (prop::collection::vec((row, sep), 1..4)).prop_map(|rows| {
        rows.into_iter()
            .map(|(r, s)| format!("{r}{s}\n"))
            .collect::<String>()
    })
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(2000))]

    #[test]
    fn one_piece_rows_read_as_the_long_form_does(
        rows in rowish()
    ) {
        let fast = format!("S:\n    {rows}T:\n");
        let slow = fast.replace("(--)", "(00)");
        let a = fsm_lang::parse("t.fsm", fast.as_bytes());
        let b = fsm_lang::parse("t.fsm", slow.as_bytes());
        let norm = |s: String| s.replace("(00)", "(--)");
        proptest::prop_assert_eq!(
            norm(format!("{:#?}", a.file)),
            norm(format!("{:#?}", b.file)),
            "text: {:?}", fast
        );
        proptest::prop_assert_eq!(
            norm(a.diagnostics.render()),
            norm(b.diagnostics.render()),
            "text: {:?}", fast
        );
    }
}
