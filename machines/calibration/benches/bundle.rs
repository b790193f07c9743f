//! Bundle adjustment benchmark (being built).
fn main() {}
