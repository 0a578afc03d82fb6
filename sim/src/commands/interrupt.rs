//! Ctrl-C (SIGINT): say on stderr that the command was interrupted, and whether running it
//! again resumes it, then die of the signal as before (a shell reports 130, and a script's
//! loop sees an interrupt rather than an exit code). Nothing is cleaned up first: an
//! interrupted command leaves what a `kill -9` leaves, which `sweep`, `table` and `tune`
//! resume from.

use signal_hook::consts::SIGINT;
use std::io::{IsTerminal, Write};

/// Exit code when the signal's default action cannot be had again: what a shell reports for
/// a process killed by SIGINT (128 + 2).
const INTERRUPTED_EXIT: i32 = 130;

/// Watch for SIGINT on a thread of its own; `resumable`: the command resumes from what it
/// wrote. Without the watcher (it cannot be installed) Ctrl-C kills silently, as before.
pub fn on_interrupt(resumable: bool) {
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT]) else {
        return;
    };
    let line = if resumable {
        "interrupted; run the same command again to resume"
    } else {
        "interrupted"
    };
    // On a terminal the line follows the progress bar and the echoed `^C`: a line of its own.
    let first = if std::io::stderr().is_terminal() {
        "\n"
    } else {
        ""
    };
    std::thread::spawn(move || {
        if signals.forever().next().is_some() {
            let _ = writeln!(std::io::stderr(), "{first}{line}");
            let _ = signal_hook::low_level::emulate_default_handler(SIGINT);
            std::process::exit(INTERRUPTED_EXIT);
        }
    });
}
