//! `paddysim run`: one run of a scenario, with its files, figures and page.

use super::format::cm;
use super::provenance::Kind;
use anyhow::{bail, Context, Result};
use sha2::Digest;
use sim::world::run::{Summary, TickRecord};
use std::path::{Path, PathBuf};

/// What `paddysim run` was asked.
pub struct RunArgs<'a> {
    /// A built-in name or a scenario file (`None` with `from_sweep`).
    pub scenario: Option<&'a str>,
    /// Seed of the noise streams (default 1; the job's with `from_sweep`).
    pub seed: Option<u64>,
    /// The output directory (default: `out/run/NAME-seedK`, or `DIR/runs/job-N`).
    pub out: Option<PathBuf>,
    /// Print the summary as JSON.
    pub json: bool,
    /// Draw the figures and the page.
    pub figures: bool,
    /// A gain schedule to drive with instead of the fixed gains.
    pub schedule: Option<&'a Path>,
    /// `PATH=VALUE` overrides of scenario fields, as sweeps and the gate write them.
    pub set: &'a [String],
    /// A sweep's output directory and one of its jobs: run exactly that job.
    pub from_sweep: Option<(&'a Path, usize)>,
}

/// A built-in scenario by name, or a scenario file, validated.
pub fn load_scenario(name_or_path: &str) -> Result<scenarios::Scenario> {
    explained(
        name_or_path,
        sim::lab::sweep::load_base(name_or_path, Path::new(".")),
    )
}

/// [`load_scenario`] without the validation: for `--set`, which may repair the file.
fn read_scenario(name_or_path: &str) -> Result<scenarios::Scenario> {
    explained(
        name_or_path,
        sim::lab::sweep::read_base(name_or_path, Path::new(".")),
    )
}

/// A scenario's load error said as `run` says it: the file named, or the built-ins
/// listed when `name_or_path` is neither a file nor a built-in.
fn explained(
    name_or_path: &str,
    loaded: Result<scenarios::Scenario, String>,
) -> Result<scenarios::Scenario> {
    loaded.map_err(|e| {
        if Path::new(name_or_path).exists() {
            anyhow::anyhow!("scenario {e}")
        } else {
            let names: Vec<&str> = scenarios::builtin::names().collect();
            anyhow::anyhow!("{e} (built-ins: {})", names.join(", "))
        }
    })
}

fn print_summary(summary: &Summary) {
    let m = &summary.metrics;
    println!(
        "{}  seed {}  {:.1} s simulated, {:.1} m driven, {}",
        summary.scenario,
        summary.seed,
        summary.sim_time_s,
        summary.distance_m,
        if summary.finished {
            "finished"
        } else {
            "not finished"
        }
    );
    println!(
        "  XTE (GPS, paper's metric): RMS {} cm, max-min {} cm over {} fixes",
        cm(m.xte_gps.rms_m),
        cm(m.xte_gps.max_min_m),
        m.xte_gps.n
    );
    println!(
        "  true offset:               RMS {} cm, max-min {} cm over {} ticks",
        cm(m.true_offset.rms_m),
        cm(m.true_offset.max_min_m),
        m.true_offset.n
    );
}

/// Where `run` writes when no `--out` is given: `out/run/NAME-seedK`, and with `--set` or
/// `--schedule` `out/run/NAME-seedK-TAG` ([`overrides_tag`]), so that a run with other
/// settings does not replace the run of the scenario as given, nor one with others.
fn default_run_dir(name: &str, seed: u64, tag: Option<&str>) -> PathBuf {
    let safe = super::outdir::sanitized_name(name);
    let dir = match tag {
        Some(tag) => format!("{safe}-seed{seed}-{tag}"),
        None => format!("{safe}-seed{seed}"),
    };
    PathBuf::from("out").join("run").join(dir)
}

/// For a run with `--set` or `--schedule`, the first 8 hex digits of the SHA-256 of the
/// scenario they made (its JSON), else `None`: the same settings give the same tag
/// (`--set run.duration_s=6` and `=6.0` too), other ones another.
fn overrides_tag(args: &RunArgs<'_>, s: &scenarios::Scenario) -> Result<Option<String>> {
    if args.set.is_empty() && args.schedule.is_none() {
        return Ok(None);
    }
    let hash = sha2::Sha256::digest(serde_json::to_string(s)?);
    Ok(Some(hash[..4].iter().map(|b| format!("{b:02x}")).collect()))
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

/// A run's scenario, summary and log.
fn write_run_files(
    dir: &Path,
    s: &scenarios::Scenario,
    summary_json: &str,
    ticks: &[TickRecord],
) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let files = [
        (
            "scenario.json",
            format!("{}\n", serde_json::to_string_pretty(s)?),
        ),
        ("summary.json", format!("{summary_json}\n")),
        ("log.csv", sim::world::log::ticks_csv(ticks)),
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
    let summary_json = serde_json::to_string_pretty(&output.summary)?;
    let ticks = output.ticks.as_deref().unwrap_or_default();
    write_run_files(out, s, &summary_json, ticks)?;
    if figures {
        super::figures::run_figures(out, s, seed, ticks)?;
        super::report::run(out)?;
    }
    Ok((output.summary, summary_json, wall_s))
}

/// A job of a sweep's output directory: its scenario (the plan's cell) and seed.
pub fn sweep_job(dir: &Path, job: usize) -> Result<(scenarios::Scenario, u64)> {
    let path = dir.join(super::plan_file::FILE);
    let text = std::fs::read_to_string(&path).with_context(|| {
        format!(
            "--from-sweep {}: cannot read {} (give a sweep's --out directory)",
            dir.display(),
            path.display()
        )
    })?;
    // An edited plan is refused: its job would not be the one the sweep ran.
    let plan = super::plan_file::parse(&path, &text)
        .with_context(|| format!("--from-sweep {}", dir.display()))?;
    if job >= plan.jobs() {
        bail!(
            "--job {job}: the sweep in {} has jobs 0 to {} ({} cells × {} seeds)",
            dir.display(),
            plan.jobs().saturating_sub(1),
            plan.cells.len(),
            plan.seeds
        );
    }
    let (cell, seed) = plan.job(job);
    let s = plan
        .scenario(cell)
        .with_context(|| format!("{}", path.display()))?;
    Ok((s, seed))
}

/// Where a sweep keeps the run directory of job `job`.
pub fn job_dir(sweep_dir: &Path, job: usize) -> PathBuf {
    sweep_dir.join("runs").join(format!("job-{job}"))
}

/// The scenario and seed asked for: a sweep's job, or a scenario with its schedule and
/// `--set` overrides.
fn scenario_of(args: &RunArgs<'_>) -> Result<(scenarios::Scenario, u64)> {
    if let Some((dir, job)) = args.from_sweep {
        let given = [
            ("SCENARIO", args.scenario.is_some()),
            ("--seed", args.seed.is_some()),
            ("--set", !args.set.is_empty()),
            ("--schedule", args.schedule.is_some()),
        ];
        if let Some((what, _)) = given.iter().find(|(_, g)| *g) {
            bail!("--from-sweep runs the job as the sweep ran it: {what} cannot be given with it");
        }
        return sweep_job(dir, job);
    }
    let Some(name) = args.scenario else {
        bail!("give a SCENARIO (a built-in name or a file), or --from-sweep DIR --job N");
    };
    let set = super::check::parse_set(args.set)?;
    // With `--set`, the file is validated after the overrides: they may repair it.
    let mut s = if set.is_empty() {
        load_scenario(name)?
    } else {
        read_scenario(name)?
    };
    if let Some(path) = args.schedule {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read schedule {}", path.display()))?;
        let sched = controller::schedule::GainSchedule::from_json(&text)
            .with_context(|| format!("schedule {}", path.display()))?;
        s.controller.guidance.schedule = Some(sched);
    }
    if !set.is_empty() {
        let doc = serde_json::to_value(&s)?;
        s = sim::lab::sweep::scenario_with_values(&doc, &set).map_err(|e| {
            if e.path.is_empty() {
                anyhow::anyhow!("--set: scenario {name}: {}", e.message)
            } else {
                anyhow::anyhow!("--set {}: {}", e.path, e.message)
            }
        })?;
    }
    Ok((s, args.seed.unwrap_or(1)))
}

/// Run `paddysim run`.
pub fn run(args: &RunArgs<'_>) -> Result<()> {
    let (s, seed) = scenario_of(args)?;
    let out = match (&args.out, args.from_sweep) {
        (Some(out), _) => out.clone(),
        (None, Some((dir, job))) => job_dir(dir, job),
        (None, None) => default_run_dir(&s.name, seed, overrides_tag(args, &s)?.as_deref()),
    };
    // Every input is checked before the work: the scenario and the schedule (above, and
    // the scenario again with the schedule in it), then the output directory.
    scenarios::validate(&s).with_context(|| format!("scenario {}", s.name))?;
    prepare_out_dir(&out, Kind::Run)?;
    let (summary, summary_json, wall_s) = write_run_dir(&out, &s, seed, args.figures)?;
    eprintln!(
        "{:.1} s simulated in {:.3} s of wall time ({:.0}x real time)",
        summary.sim_time_s,
        wall_s,
        summary.sim_time_s / wall_s.max(1e-9)
    );
    eprintln!(
        "scenario, log, summary{} written to {}",
        if args.figures {
            ", figures and report.html"
        } else {
            ""
        },
        out.display()
    );
    if args.json {
        println!("{summary_json}");
    } else {
        print_summary(&summary);
    }
    match summary.diverged() {
        // A verdict on the run, not an input error: exit 1.
        Some(d) => Err(super::Failed(format!(
            "error: the run diverged {d}; the log up to there and the summary are written"
        ))
        .into()),
        None => Ok(()),
    }
}
