//! `fsm sim FILE ARGS... --json` prints exactly the interpreter's records, for
//! every scenario of every fixture in `tests/fixtures/sim/`.

use fsm_lang::interp::scenario::parse_scenarios;
use fsm_lang::interp::{simulate, to_json_lines};
use std::path::Path;
use std::process::Command;

#[test]
fn fsm_sim_prints_the_interpreters_records() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/sim");
    for stem in ["nested", "dialog", "lifecycle", "tracker"] {
        let file = dir.join(format!("{stem}.fsm"));
        let source = std::fs::read(&file).unwrap();
        let machine = fsm_lang::compile(stem, &source).machine.unwrap();
        let sim = std::fs::read_to_string(dir.join(format!("{stem}.sim"))).unwrap();
        for s in parse_scenarios(&machine, &sim).unwrap() {
            let out = Command::new(env!("CARGO_BIN_EXE_fsm"))
                .arg("sim")
                .arg(&file)
                .args(s.args.split_whitespace())
                .arg("--json")
                .output()
                .unwrap();
            assert!(out.status.success(), "{stem}/{}: {:?}", s.name, out);
            let expected = to_json_lines(&simulate(&machine, &s.behaviour, &s.events));
            assert_eq!(
                String::from_utf8_lossy(&out.stdout),
                expected,
                "{stem}/{}",
                s.name
            );
        }
    }
}
