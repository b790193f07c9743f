//! What a user sees when the dialog or the actions are wrong.

#[test]
fn ui() {
    // Relative paths in the UI tests are relative to this crate, not to the
    // crate trybuild generates (see the macro's docs). Set before trybuild
    // starts cargo, while no other thread reads the environment.
    unsafe { std::env::set_var("FSM_MACROS_MANIFEST_DIR", env!("CARGO_MANIFEST_DIR")) };
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/*.rs");
}
