//! `paddysim run`: one run of a scenario, with its files, figures and page.

use super::format::cm;
use anyhow::{bail, Context, Result};
use sim::world::run::{Summary, TickRecord};
use std::path::{Path, PathBuf};

/// What `paddysim run` was asked.
pub struct RunArgs<'a> {
    /// A built-in name or a scenario file.
    pub scenario: &'a str,
    /// Seed of the noise streams.
    pub seed: u64,
    /// The output directory (default: `out/run/NAME-seedK`).
    pub out: Option<PathBuf>,
    /// Print the summary as JSON.
    pub json: bool,
    /// Draw the figures and the page.
    pub figures: bool,
    /// A gain schedule to drive with instead of the fixed gains.
    pub schedule: Option<&'a Path>,
}

/// A built-in scenario by name, or a scenario file.
pub fn load_scenario(name_or_path: &str) -> Result<scenarios::Scenario> {
    sim::lab::sweep::load_base(name_or_path, Path::new(".")).map_err(|e| {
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

/// Where `run` writes when no `--out` is given.
fn default_run_dir(name: &str, seed: u64) -> PathBuf {
    let safe: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect();
    PathBuf::from("out")
        .join("run")
        .join(format!("{safe}-seed{seed}"))
}

/// Make sure `dir` can take the run's files before anything runs: create it (with its
/// parents) and write and remove a probe file in it. An existing file, a parent that is a
/// file or a directory without write permission is refused here, not after the run.
pub fn prepare_out_dir(dir: &Path) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        bail!("--out {}: not a directory (a file is there)", dir.display());
    }
    std::fs::create_dir_all(dir)
        .with_context(|| format!("--out {}: cannot create the directory", dir.display()))?;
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
        std::fs::write(dir.join(name), text)
            .with_context(|| format!("cannot write {}", dir.join(name).display()))?;
    }
    Ok(())
}

/// Run `paddysim run`.
pub fn run(args: &RunArgs<'_>) -> Result<()> {
    let seed = args.seed;
    let mut s = load_scenario(args.scenario)?;
    if let Some(path) = args.schedule {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read schedule {}", path.display()))?;
        let sched = controller::schedule::GainSchedule::from_json(&text)
            .with_context(|| format!("schedule {}", path.display()))?;
        s.controller.guidance.schedule = Some(sched);
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| default_run_dir(&s.name, seed));
    // Every input is checked before the work: the scenario and the schedule (above, and
    // the scenario again with the schedule in it), then the output directory.
    scenarios::validate(&s).with_context(|| format!("scenario {}", args.scenario))?;
    prepare_out_dir(&out)?;
    super::provenance::write(&out)?;
    let started = std::time::Instant::now();
    let output = sim::world::run::run(&s, seed, true)?;
    let wall_s = started.elapsed().as_secs_f64();
    eprintln!(
        "{:.1} s simulated in {:.3} s of wall time ({:.0}x real time)",
        output.summary.sim_time_s,
        wall_s,
        output.summary.sim_time_s / wall_s.max(1e-9)
    );
    let summary_json = serde_json::to_string_pretty(&output.summary)?;
    let ticks = output.ticks.as_deref().unwrap_or_default();
    write_run_files(&out, &s, &summary_json, ticks)?;
    if args.figures {
        super::figures::run_figures(&out, &s, seed, ticks)?;
        super::report::run(&out)?;
    }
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
        print_summary(&output.summary);
    }
    match output.summary.diverged() {
        // A verdict on the run, not an input error: exit 1.
        Some(d) => Err(super::Failed(format!(
            "error: the run diverged {d}; the log up to there and the summary are written"
        ))
        .into()),
        None => Ok(()),
    }
}
