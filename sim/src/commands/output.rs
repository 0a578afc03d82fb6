//! The process's own output streams, stdout and stderr, and the exit code of failing to
//! write them (README, "Exit codes"): 141, quietly, when the reader closed the pipe
//! (`paddysim schema | head`), as for a tool killed by SIGPIPE; 2 with a message naming the
//! stream for any other failure (`> /dev/full`), as for any file that cannot be written.
//!
//! Every way to fail is caught here, so that no command has to: every `print!`, `println!`
//! and `eprintln!` of the binary and the library panics when its stream cannot be written
//! ([`exit_on_failed_print`] turns that panic into the exit); clap's help and usage errors
//! are written here too ([`clap_exit`]); a command that writes stdout through a `Write`
//! returns the `io::Error` ([`broken_pipe`] tells `main` which exit); and what is still
//! buffered at the end is flushed while an error can still be reported ([`flush_stdout`]).

use anyhow::Context;
use std::io::Write;
use std::process::ExitCode;

/// Exit code of a process whose reader closed the pipe, as a shell reports one killed by
/// SIGPIPE (128 + 13).
pub const BROKEN_PIPE_EXIT: u8 = 141;

/// Exit code of an error: bad input, a file or stream that cannot be read or written.
pub const ERROR_EXIT: u8 = 2;

/// The prefix of std's panic when a print macro cannot write its stream ("failed printing to
/// stdout: No space left on device (os error 28)").
const FAILED_PRINT: &str = "failed printing to ";

/// Install the panic hook that ends the process as the README says when a print macro cannot
/// write stdout or stderr: Rust ignores SIGPIPE, so a closed pipe is an error there too. Every
/// other panic keeps the default report.
pub fn exit_on_failed_print() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let payload = info.payload();
        let msg = payload
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| payload.downcast_ref::<&str>().copied())
            .unwrap_or("");
        let Some((stream, reason)) = msg
            .strip_prefix(FAILED_PRINT)
            .and_then(|rest| rest.split_once(": "))
        else {
            return default(info);
        };
        let code = write_failed(stream, &reason, reason.contains("Broken pipe"));
        std::process::exit(i32::from(code));
    }));
}

/// The exit code for a failure to write `stream` (`error`, EPIPE when `broken_pipe`), said on
/// stderr unless the reader closed the pipe. When stderr is the stream that failed, the line
/// is lost too; the exit code still tells.
fn write_failed(stream: &str, error: &dyn std::fmt::Display, broken_pipe: bool) -> u8 {
    if broken_pipe {
        return BROKEN_PIPE_EXIT;
    }
    let _ = writeln!(std::io::stderr(), "error: cannot write {stream}: {error}");
    ERROR_EXIT
}

/// Say what clap has to say (`--help`, `--version`, a command line it refuses) and give its
/// exit code (0 or 2), or the exit of a stream that cannot be written: clap's own `exit`
/// ignores a failed write and exits 0 after `--help > /dev/full`.
pub fn clap_exit(said: &clap::Error) -> ExitCode {
    let stream = if said.use_stderr() {
        "stderr"
    } else {
        "stdout"
    };
    match said.print() {
        Ok(()) => ExitCode::from(u8::try_from(said.exit_code()).unwrap_or(ERROR_EXIT)),
        Err(e) => ExitCode::from(write_failed(
            stream,
            &e,
            e.kind() == std::io::ErrorKind::BrokenPipe,
        )),
    }
}

/// Whether `error` comes from a closed pipe (EPIPE anywhere in its chain of causes): the
/// reader wants no more output, so `main` exits quietly with [`BROKEN_PIPE_EXIT`].
pub fn broken_pipe(error: &anyhow::Error) -> bool {
    error.chain().any(|cause| {
        cause
            .downcast_ref::<std::io::Error>()
            .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// Flush what `print!` left in stdout's buffer (a last line without its newline): at exit
/// std drops a failure to flush silently, and the output would be cut short with exit 0.
pub fn flush_stdout() -> anyhow::Result<()> {
    std::io::stdout().flush().context("cannot write stdout")
}
