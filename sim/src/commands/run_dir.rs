//! A run directory (`scenario.json`, `summary.json`, `log.csv`, `seedlings.csv`, the
//! figures, the page):
//! its one writer, shared by `paddysim run`, `run --from-sweep`, a sweep's kept logs,
//! `serve`'s session and the replay's output directory check, so that no command reaches
//! into `run` for it.

use super::provenance::Kind;
use anyhow::{bail, Context, Result};
use sim::world::planting::Seedling;
use sim::world::run::{RunOutput, Summary, TickRecord};
use std::path::{Path, PathBuf};

/// Where a sweep keeps the run directory of job `job`.
pub fn job_dir(sweep_dir: &Path, job: usize) -> PathBuf {
    sweep_dir.join("runs").join(format!("job-{job}"))
}

/// Make sure `dir` can take the files of a `kind` directory (a run's or a replay's) before
/// anything runs: create it (with its parents), refuse it when it holds another command's
/// output ([`super::provenance::check`]), and write and remove a probe file in it. An
/// existing file, a parent that is a file or a directory without write permission is
/// refused here, not after the run.
pub fn prepare_out_dir(dir: &Path, kind: Kind) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        bail!("--out {}: not a directory (a file is there)", dir.display());
    }
    std::fs::create_dir_all(dir)
        .with_context(|| format!("--out {}: cannot create the directory", dir.display()))?;
    super::provenance::check(dir, Some(kind))?;
    let probe = dir.join(".paddysim-write-probe");
    std::fs::write(&probe, b"")
        .with_context(|| format!("--out {}: cannot write in the directory", dir.display()))?;
    std::fs::remove_file(&probe)
        .with_context(|| format!("--out {}: cannot remove {}", dir.display(), probe.display()))
}

/// A run's scenario, summary, log and seedlings.
fn write_run_files(
    dir: &Path,
    s: &scenarios::Scenario,
    summary_json: &str,
    ticks: &[TickRecord],
    seedlings: &[Seedling],
) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let files = [
        (
            "scenario.json",
            format!("{}\n", serde_json::to_string_pretty(s)?),
        ),
        ("summary.json", format!("{summary_json}\n")),
        ("log.csv", sim::world::log::ticks_csv(ticks)),
        (
            "seedlings.csv",
            sim::world::planting::seedlings_csv(seedlings),
        ),
    ];
    for (name, text) in files {
        super::atomic::write(&dir.join(name), text)?;
    }
    Ok(())
}

/// Run `s` with `seed` into the run directory `out` (which [`prepare_out_dir`] checked):
/// scenario, log, summary and, with `figures`, the figures and the page. The one writer
/// of a run directory, so that `paddysim run`, `run --from-sweep` and a sweep's kept logs
/// give the same bytes for the same scenario and seed (all but `provenance.json`, which
/// says who made them and when, and the page's footer that shows it). Returns the summary, as JSON too,
/// and the wall time of the simulation, s.
pub fn write_run_dir(
    out: &Path,
    s: &scenarios::Scenario,
    seed: u64,
    figures: bool,
) -> Result<(Summary, String, f64)> {
    super::provenance::claim(out, Kind::Run)?;
    let started = std::time::Instant::now();
    let output = sim::world::run::run(s, seed, true)?;
    let wall_s = started.elapsed().as_secs_f64();
    let summary_json = write_output(out, s, seed, &output, figures)?;
    Ok((output.summary, summary_json, wall_s))
}

/// Write a run of `s` with `seed` that was made elsewhere (`paddysim serve`'s session)
/// into the run directory `out`, which provenance claimed as a run's: scenario, log,
/// summary and, with `figures`, the figures and the page, the same bytes as
/// [`write_run_dir`] writes for the same run. Returns the summary as JSON.
pub fn write_output(
    out: &Path,
    s: &scenarios::Scenario,
    seed: u64,
    output: &RunOutput,
    figures: bool,
) -> Result<String> {
    let summary_json = serde_json::to_string_pretty(&output.summary)?;
    let ticks = output.ticks.as_deref().unwrap_or_default();
    let seedlings = output.seedlings.as_deref().unwrap_or_default();
    write_run_files(out, s, &summary_json, ticks, seedlings)?;
    if figures {
        super::figures::run_figures(out, s, seed, ticks)?;
        super::figures::seedling_figures(out, s, seed, ticks, seedlings)?;
        super::pages::write(out)?;
    }
    Ok(summary_json)
}
