//! What the integration tests share: the `paddysim` binary the tests built, run as a user
//! runs it.
#![allow(dead_code)] // each test file uses its own part of this module

use std::process::{Command, Output};

/// The `paddysim` binary, ready for arguments: the one these tests were built with, or
/// `PADDYSIM_BIN` when set (to show that a regression test fails on an older binary).
pub fn paddysim() -> Command {
    match std::env::var_os("PADDYSIM_BIN") {
        Some(bin) => Command::new(bin),
        None => Command::new(env!("CARGO_BIN_EXE_paddysim")),
    }
}

/// A sweep of two cells of one short run each.
pub const SMALL_SWEEP: &str = r#"{
  "base": "paper-row-0.7",
  "set": {"controller.field.row_length_m": 6.0, "run.duration_s": 8.0},
  "axes": [{"path": "controller.guidance.kp", "values": [0.2, 0.5]}],
  "seeds": 1
}"#;

/// Run `paddysim ARGS` to the end.
pub fn run(args: &[&str]) -> Output {
    paddysim()
        .args(args)
        .output()
        .expect("the paddysim binary runs")
}

/// What a run printed, stdout then stderr.
pub fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Assert the run succeeded, showing what it printed when not.
pub fn ok(o: &Output) {
    assert!(o.status.success(), "{}", text(o));
}
