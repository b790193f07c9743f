//! rig.toml on arbitrary bytes: checking never panics, and an accepted file
//! describes a run the clock can hold.
#![no_main]

use libfuzzer_sys::fuzz_target;
use machines::run::config;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match config::parse(text, Path::new("fuzz.toml")) {
        Ok(file) => {
            assert!(config::check_seconds(file.seconds).is_ok());
            let _ = file.describe();
            let _ = file.scenario();
        }
        Err(e) => {
            let _ = e.to_string();
        }
    }
});
