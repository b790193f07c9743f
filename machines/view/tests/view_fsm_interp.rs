//! `machines/fsm/view.fsm` under the reference interpreter gives the traces in
//! `machines/tests/snapshots/view_traces.txt`, the same file the generated
//! machine is checked against (`machines/tests/view_traces.rs`): so the
//! generated machine and `fsm_lang::interp::simulate` agree on every scenario.

use fsm_lang::interp::{scenario::parse_args, simulate, to_json_lines};

const FSM: &str = include_str!("../../fsm/view.fsm");
const TRACES: &str = include_str!("../../tests/snapshots/view_traces.txt");

#[test]
fn interpreter_gives_the_recorded_traces() {
    let compiled = fsm_lang::compile("view.fsm", FSM.as_bytes());
    let machine = compiled.machine.expect("view.fsm compiles");
    let mut scenarios = 0;
    let mut blocks = TRACES.split("\n== ").skip(1);
    // The header lines come before the first `== `.
    assert!(TRACES.contains("\n== "), "no scenarios");
    for block in blocks.by_ref() {
        let (head, body) = block.split_once('\n').unwrap_or((block, ""));
        let (name, args) = head.split_once(':').unwrap_or((head, ""));
        let args: Vec<&str> = args.split_whitespace().collect();
        let (behaviour, events) =
            parse_args(&machine, &args).unwrap_or_else(|e| panic!("{name}: {e}"));
        let got = to_json_lines(&simulate(&machine, &behaviour, &events));
        let want: String = body.lines().map(|l| format!("{l}\n")).collect();
        assert_eq!(got, want, "scenario {name}");
        scenarios += 1;
    }
    assert_eq!(scenarios, 7);
}
