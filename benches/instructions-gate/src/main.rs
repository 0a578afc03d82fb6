//! The instruction-count gate: compares one run of the `instructions` bench (gungraun's JSON
//! lines) with the committed baseline, or rewrites the baseline with `--update`.
//! `scripts/instructions-gate.sh` builds and runs the bench and then this.
//!
//! Exit codes: 0 pass; 1 a benchmark regressed beyond the threshold, went missing or is new;
//! 2 usage or input error; 3 measured with another toolchain than the baseline (nothing
//! gated), unless `PADDYSIM_INSTRUCTIONS_ACCEPT_MISMATCH=1` accepts comparing across it.

use instructions_gate::{self as gate_lib, Baseline, MeasuredWith, DEFAULT_THRESHOLD_PCT};
use std::path::PathBuf;
use std::process::{Command, ExitCode};

/// The command line.
#[derive(Debug)]
struct Args {
    /// gungraun's `--output-format=json` output of this run.
    run: PathBuf,
    /// The committed baseline.
    baseline: PathBuf,
    /// Rewrite the baseline with this run's counts and toolchain (on purpose).
    update: bool,
}

const USAGE: &str =
    "usage: instructions-gate --run RUN.jsonl [--baseline BASELINE.json] [--update]";

/// The accepting environment variable.
const ACCEPT: &str = "PADDYSIM_INSTRUCTIONS_ACCEPT_MISMATCH";

fn parse_args() -> Result<Args, String> {
    let mut run = None;
    let mut baseline = PathBuf::from("benches/instructions-baseline.json");
    let mut update = false;
    let mut args = std::env::args_os().skip(1);
    while let Some(a) = args.next() {
        match a.to_str() {
            Some("--run") => run = Some(PathBuf::from(args.next().ok_or(USAGE)?)),
            Some("--baseline") => baseline = PathBuf::from(args.next().ok_or(USAGE)?),
            Some("--update") => update = true,
            Some("-h" | "--help") => return Err(USAGE.into()),
            _ => return Err(format!("unknown argument {a:?}\n{USAGE}")),
        }
    }
    Ok(Args {
        run: run.ok_or(USAGE)?,
        baseline,
        update,
    })
}

fn main() -> ExitCode {
    match parse_args().and_then(|a| gate(&a)) {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("instructions-gate: {e}");
            ExitCode::from(2)
        }
    }
}

fn gate(args: &Args) -> Result<u8, String> {
    let text =
        std::fs::read_to_string(&args.run).map_err(|e| format!("{}: {e}", args.run.display()))?;
    let run = gate_lib::parse_run(&text).map_err(|e| format!("{}: {e}", args.run.display()))?;
    if run.is_empty() {
        return Err(format!("{}: no benchmark in the run", args.run.display()));
    }
    let with = measured_with()?;
    let old: Option<Baseline> = match std::fs::read_to_string(&args.baseline) {
        Ok(t) => Some(
            serde_json::from_str(&t).map_err(|e| format!("{}: {e}", args.baseline.display()))?,
        ),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound && args.update => None,
        Err(e) => return Err(format!("{}: {e}", args.baseline.display())),
    };
    let accept = std::env::var(ACCEPT).is_ok_and(|v| v == "1");
    println!(
        "Instruction-count gate: this run against {}",
        args.baseline.display()
    );
    println!("measured with:");
    for (field, value) in [
        ("rustc", &with.rustc),
        ("target", &with.target),
        ("valgrind", &with.valgrind),
        ("gungraun", &with.gungraun),
        ("libc", &with.libc),
        ("cpu", &with.cpu),
    ] {
        println!("  {field:<9} {value}");
    }
    println!();

    if args.update {
        let threshold = old
            .as_ref()
            .map_or(DEFAULT_THRESHOLD_PCT, |b| b.threshold_pct);
        if let Some(old) = &old {
            let report = gate_lib::compare(old, &run, &with, true);
            print!("{}", report.banner());
            println!("The baseline's counts (before) and this run's (after):");
            print!("{}", table_lines(&report.table()));
        }
        let new = Baseline::new(threshold, with, run);
        std::fs::write(&args.baseline, new.to_json()?)
            .map_err(|e| format!("{}: {e}", args.baseline.display()))?;
        println!(
            "\nbaseline updated: {} ({} benchmarks); commit it to gate on these counts.",
            args.baseline.display(),
            new.benchmarks.len()
        );
        return Ok(0);
    }

    let Some(baseline) = old else {
        return Err("no baseline".into());
    };
    let report = gate_lib::compare(&baseline, &run, &with, accept);
    print!("{}", report.banner());
    print!("{}", report.table());
    Ok(u8::try_from(report.outcome().exit_code()).unwrap_or(1))
}

/// The table without its result lines (for `--update`, which has its own).
fn table_lines(table: &str) -> String {
    table
        .lines()
        .take_while(|l| !l.is_empty())
        .map(|l| format!("{l}\n"))
        .collect()
}

/// The output of `program args`, trimmed, or an error naming it.
fn output(program: &str, args: &[&str]) -> Result<String, String> {
    let out = Command::new(program)
        .args(args)
        .output()
        .map_err(|e| format!("{program}: {e}"))?;
    if !out.status.success() {
        return Err(format!("{program} {}: {}", args.join(" "), out.status));
    }
    Ok(String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// What this machine measures with: the toolchain (the one `rustc` resolves to here, as for
/// the `cargo bench` before), valgrind, the runner, libc and the CPU.
fn measured_with() -> Result<MeasuredWith, String> {
    let vv = output("rustc", &["-vV"])?;
    let field = |key: &str| {
        vv.lines()
            .find_map(|l| l.strip_prefix(key))
            .map(|v| v.trim().to_string())
            .unwrap_or_default()
    };
    let version = vv.lines().next().unwrap_or_default();
    let rustc = format!("{version}, LLVM {}", field("LLVM version:"));
    let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let cpu_field = |key: &str| {
        cpuinfo
            .lines()
            .find(|l| l.starts_with(key))
            .and_then(|l| l.split_once(':'))
            .map(|(_, v)| v.trim().to_string())
            .unwrap_or_default()
    };
    let flags = cpu_field("flags");
    // The features glibc's memcpy, memset, strlen... dispatch on.
    let dispatch: Vec<&str> = flags
        .split_whitespace()
        .filter(|f| {
            [
                "sse4_2", "avx", "avx2", "avx512f", "avx512bw", "erms", "fsrm",
            ]
            .contains(f)
        })
        .collect();
    Ok(MeasuredWith {
        rustc,
        target: field("host:"),
        valgrind: output("valgrind", &["--version"])?,
        gungraun: output("gungraun-runner", &["--version"])?,
        libc: output("getconf", &["GNU_LIBC_VERSION"])?,
        cpu: format!("{}; {}", cpu_field("model name"), dispatch.join(" ")),
    })
}
