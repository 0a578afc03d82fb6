//! The process's own streams and its exit codes (README, "Exit codes"): stdout or stderr that
//! cannot be written is an error (exit 2, naming the stream), never a panic; a reader that
//! closes the pipe early ends the output quietly (141); Ctrl-C says it interrupted, and
//! whether the same command resumes.
#![allow(clippy::unwrap_used)]

mod common;
use common::{paddysim, text};
use std::fs::File;
use std::io::Read;
use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::{Child, Output, Stdio};
use std::time::{Duration, Instant};

/// `/dev/full`: every write to it fails with ENOSPC ("No space left on device").
fn full() -> Option<File> {
    File::options().write(true).open("/dev/full").ok()
}

/// `paddysim ARGS > /dev/full`, in `dir`.
fn stdout_to_full(args: &[&str], dir: &Path) -> Output {
    paddysim()
        .args(args)
        .current_dir(dir)
        .stdout(full().unwrap())
        .output()
        .unwrap()
}

#[test]
fn stdout_that_cannot_be_written_is_an_error_naming_stdout_not_a_panic() {
    if full().is_none() {
        eprintln!("no /dev/full here: skipped");
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let commands: [&[&str]; 7] = [
        &["schema", "scenario"],
        &["bench", "--help"],
        &["scenarios", "show", "paper-row-0.7"],
        &["scenarios"],
        &["config"],
        &["table", "--print-sweep"],
        &[
            "run",
            "paper-row-0.7",
            "--set",
            "run.duration_s=1",
            "--no-figures",
            "--json",
            "--out",
            "run",
        ],
    ];
    for args in commands {
        let o = stdout_to_full(args, tmp.path());
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains("cannot write stdout: No space left on device"),
            "{args:?}: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
}

#[test]
fn stderr_that_cannot_be_written_still_exits_2_not_101() {
    let Some(stderr) = full() else {
        eprintln!("no /dev/full here: skipped");
        return;
    };
    // The error message itself cannot be written; the exit code still tells.
    let o = paddysim()
        .args(["scenarios", "show", "no-such-scenario"])
        .stderr(stderr)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn a_replay_to_a_closed_pipe_exits_141_quietly() {
    // `paddysim replay examples/logs/straight-row.log | head -1`, with the reader gone before
    // the first row so that every write meets the closed pipe. The read end is closed before
    // the child starts: closed after the spawn, a child quicker than this test could write
    // its whole output into the pipe's buffer first and exit 0 (seen once on a loaded machine).
    let log = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/logs/straight-row.log");
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let o = paddysim()
        .arg("replay")
        .arg(log)
        .stdout(writer)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(141), "{}", text(&o));
    assert_eq!(String::from_utf8_lossy(&o.stderr), "");
}

/// Send SIGINT to `child` (as Ctrl-C does) once `started` holds, and wait for it.
fn interrupt(child: Child, started: impl Fn() -> bool) -> Output {
    signal(child, "-INT", started)
}

/// Send `signal` (a `kill` option) to `child` once `started` holds, and wait for it.
fn signal(mut child: Child, signal: &str, started: impl Fn() -> bool) -> Output {
    let since = Instant::now();
    while !started() {
        assert!(
            since.elapsed() < Duration::from_secs(120),
            "the command never got going"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "it ended before the signal"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let kill = std::process::Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let mut stderr = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut stderr)
        .unwrap();
    let mut o = child.wait_with_output().unwrap();
    o.stderr = stderr.into_bytes();
    o
}

#[test]
fn ctrl_c_says_interrupted_and_whether_the_same_command_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = tmp.path().join("sweep.json");
    std::fs::write(
        &sweep,
        r#"{"base": "paper-row-0.7", "set": {"run.duration_s": 4.0},
            "axes": [{"path": "controller.guidance.kp", "values": [0.2, 0.3, 0.4, 0.5]}],
            "seeds": 4}"#,
    )
    .unwrap();
    let out = tmp.path().join("sweep");
    let sweep_cmd = || {
        let mut c = paddysim();
        c.arg("sweep")
            .arg(&sweep)
            .arg("--out")
            .arg(&out)
            .args(["--threads", "1", "--no-figures"]);
        c
    };
    let results = out.join("results.jsonl");
    let child = sweep_cmd()
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let o = interrupt(child, || {
        std::fs::read_to_string(&results).is_ok_and(|r| r.lines().count() >= 1)
    });
    let stderr = String::from_utf8_lossy(&o.stderr);
    // It dies of the signal, as before (a shell reports 130), having said so first.
    assert_eq!(o.status.signal(), Some(2), "{stderr}");
    assert!(
        stderr.ends_with("interrupted; run the same command again to resume\n"),
        "{stderr}"
    );
    // And the same command does resume: what was done is not run again.
    let again = sweep_cmd().output().unwrap();
    assert!(again.status.success(), "{}", text(&again));
    let said = String::from_utf8_lossy(&again.stderr);
    let done: usize = said
        .split_once(" done, ")
        .and_then(|(head, _)| head.rsplit(' ').next()?.parse().ok())
        .unwrap_or_else(|| panic!("{said}"));
    assert!(done >= 1, "{said}");

    // SIGTERM (scancel, a Slurm time limit) says so too: a longer sweep, so it is still
    // running when the signal comes.
    let long = tmp.path().join("long.json");
    std::fs::write(
        &long,
        r#"{"base": "paper-row-0.7", "set": {"run.duration_s": 60.0},
            "axes": [{"path": "controller.guidance.kp", "values": [0.2, 0.3, 0.4, 0.5]}],
            "seeds": 8}"#,
    )
    .unwrap();
    let long_out = tmp.path().join("long");
    let child = paddysim()
        .arg("sweep")
        .arg(&long)
        .arg("--out")
        .arg(&long_out)
        .args(["--threads", "1", "--no-figures"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let long_results = long_out.join("results.jsonl");
    let o = signal(child, "-TERM", || {
        std::fs::read_to_string(&long_results).is_ok_and(|r| r.lines().count() >= 1)
    });
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.signal(), Some(15), "{stderr}");
    assert!(
        stderr.ends_with("terminated (SIGTERM); run the same command again to resume\n"),
        "{stderr}"
    );

    // A command that does not resume says only that it was interrupted.
    let run_dir = tmp.path().join("run");
    let child = paddysim()
        .args([
            "run",
            "paper-row-0.7",
            "--set",
            "run.duration_s=600",
            "--out",
        ])
        .arg(&run_dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let o = interrupt(child, || run_dir.is_dir());
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.signal(), Some(2), "{stderr}");
    assert!(
        stderr.ends_with("\ninterrupted\n") || stderr == "interrupted\n",
        "{stderr}"
    );
}
