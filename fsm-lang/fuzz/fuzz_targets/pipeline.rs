//! The whole front end on arbitrary bytes: parse, lower, check, render the
//! diagnostics, build the table and format; when the input is valid, the
//! formatted text must compile to the same table and format to itself.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let compiled = fsm_lang::compile("fuzz.fsm", data);
    let _ = compiled.diagnostics.render();
    let Some(machine) = compiled.machine else {
        return;
    };
    let table = fsm_lang::table::table(&machine);
    let Ok(once) = fsm_lang::format::format_source("fuzz.fsm", data) else {
        panic!("a valid file did not format");
    };
    let again = fsm_lang::compile("fuzz.fsm", once.as_bytes());
    let Some(m2) = again.machine else {
        panic!("formatted text does not compile:\n{once}");
    };
    assert_eq!(
        table,
        fsm_lang::table::table(&m2),
        "formatting changed the table"
    );
    let twice = fsm_lang::format::format_source("fuzz.fsm", once.as_bytes()).ok();
    assert_eq!(Some(once), twice, "formatting is not idempotent");
});
