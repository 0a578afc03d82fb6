//! Ctrl-C (SIGINT) and SIGTERM (what `kill`, `scancel` and a Slurm time limit send): say on
//! stderr that the command was interrupted or terminated, and whether running it again
//! resumes it, then die of the signal as before (a shell reports 130 or 143, and a script's
//! loop or the batch system sees the signal rather than an exit code). Nothing is cleaned
//! up first: an interrupted command leaves what a `kill -9` leaves, which `sweep`, `table`
//! and `tune` resume from.

use signal_hook::consts::{SIGINT, SIGTERM};
use std::io::{IsTerminal, Write};

/// What a shell reports for a process killed by signal `n`, where the signal's default
/// action cannot be had again: 128 + n.
const fn killed_exit(signal: i32) -> i32 {
    128 + signal
}

/// Watch for SIGINT and SIGTERM on a thread of its own; `resumable`: the command resumes
/// from what it wrote. Without the watcher (it cannot be installed) the signals kill
/// silently, as before.
pub fn on_interrupt(resumable: bool) {
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) else {
        return;
    };
    let again = if resumable {
        "; run the same command again to resume"
    } else {
        ""
    };
    // On a terminal the line follows the progress bar and the echoed `^C`: a line of its own.
    let first = if std::io::stderr().is_terminal() {
        "\n"
    } else {
        ""
    };
    std::thread::spawn(move || {
        if let Some(signal) = signals.forever().next() {
            let what = if signal == SIGTERM {
                "terminated (SIGTERM)"
            } else {
                "interrupted"
            };
            let _ = writeln!(std::io::stderr(), "{first}{what}{again}");
            let _ = signal_hook::low_level::emulate_default_handler(signal);
            std::process::exit(killed_exit(signal));
        }
    });
}
