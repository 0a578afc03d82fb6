//! The `paddysim` command.
fn main() {}
