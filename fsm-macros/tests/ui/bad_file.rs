// A dialog with an error: one compile error naming FILE:LINE:COL, no cascade
// (the module still exists, so `bad::Machine` resolves).
fsm_macros::machine!("tests/ui/bad.fsm");

fn main() {
    let _ = bad::Machine::new(());
}
