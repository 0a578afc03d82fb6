//! `paddysim run`: one run of a scenario, with its files, figures and page.

use super::format::cm;
use super::provenance::Kind;
use anyhow::{bail, Context, Result};
use sha2::Digest;
use sim::world::run::Summary;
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

/// A job of a sweep's output directory: its scenario (the plan's cell) and seed.
fn sweep_job(dir: &Path, job: usize) -> Result<(scenarios::Scenario, u64)> {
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
    let set = super::scenario_input::parse_set(args.set)?;
    // With `--set`, the file is validated after the overrides: they may repair it.
    let mut s = if set.is_empty() {
        super::scenario_input::load_scenario(name)?
    } else {
        super::scenario_input::read_scenario(name)?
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
        (None, Some((dir, job))) => super::run_dir::job_dir(dir, job),
        (None, None) => default_run_dir(&s.name, seed, overrides_tag(args, &s)?.as_deref()),
    };
    // Every input is checked before the work: the scenario and the schedule (above, and
    // the scenario again with the schedule in it), then the output directory.
    scenarios::validate(&s).with_context(|| format!("scenario {}", s.name))?;
    super::run_dir::prepare_out_dir(&out, Kind::Run)?;
    let (summary, summary_json, wall_s) =
        super::run_dir::write_run_dir(&out, &s, seed, args.figures)?;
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
