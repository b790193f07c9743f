// A path that does not exist: one error at the literal.
fsm_macros::machine!("tests/ui/no-such.fsm");

fn main() {}
