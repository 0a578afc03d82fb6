//! The `paddysim` command: thin glue over the `sim` library.

mod commands;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use controller::config::ControllerConfig;
use controller::Controller;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Deterministic simulator and tuning lab for the guidance of a riding rice transplanter.
#[derive(Parser)]
#[command(name = "paddysim", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the controller over a recorded log (NMEA, attitude and potentiometer records).
    Replay {
        /// The log file (format: see the README).
        log: PathBuf,
        /// Controller configuration as JSON (default: the paper's defaults).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Write one CSV row per controller tick here (default: stdout).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Run a scenario (a built-in name or a JSON file) through the simulated paddy.
    Run {
        /// Built-in scenario name (see `paddysim scenarios`) or a scenario file.
        scenario: String,
        /// Seed of the noise streams.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Write the scenario (scenario.json), the log (log.csv), the summary
        /// (summary.json) and the figures (track.png, offset.png, field.png) here
        /// [default: out/run/NAME-seedK].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print the summary as JSON on stdout (no wall-clock figure in it).
        #[arg(long)]
        json: bool,
        /// Do not draw the figures.
        #[arg(long)]
        no_figures: bool,
        /// Drive with a gain schedule (the schedule.json `paddysim tune` writes) instead
        /// of the scenario's fixed gains.
        #[arg(long)]
        schedule: Option<PathBuf>,
    },
    /// Run every (cell, seed) of a sweep file in parallel, streaming results to DIR.
    Sweep {
        /// The sweep file (JSON; see the README).
        file: PathBuf,
        /// Output directory: plan.json, results*.jsonl, summary.json, summary.csv.
        #[arg(long)]
        out: PathBuf,
        /// Run only shard K of N (jobs j with j mod N = K), e.g. 3/16.
        #[arg(long)]
        shard: Option<String>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Do not draw the heatmaps (a shard never draws them: `merge` does).
        #[arg(long)]
        no_figures: bool,
    },
    /// Merge the output directories of shards into what one process gives.
    Merge {
        /// The shard output directories.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Where to write the merged results, summary and heatmaps.
        #[arg(long)]
        out: PathBuf,
        /// Do not draw the heatmaps.
        #[arg(long)]
        no_figures: bool,
    },
    /// Regenerate the paper's Table 1: offset RMS and max-min over L_T and speed.
    Table {
        /// Seeds per cell.
        #[arg(long, default_value_t = 8)]
        seeds: u32,
        /// Write table.csv, table.json, table.md, the figures (table_rms and
        /// table_max_min, .png and .svg), report.html and the sweep's files here.
        #[arg(long, default_value = "out/table")]
        out: PathBuf,
        /// Print the table as JSON on stdout, one record per cell.
        #[arg(long)]
        json: bool,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Do not draw the figures.
        #[arg(long)]
        no_figures: bool,
    },
    /// The tracking-regression gate: run a fixed suite of scenarios and compare its
    /// metrics with a baseline. Exit code 1 when a metric is worse than its tolerance
    /// (or, with --strict, when any run's digest changed); 2 on an error.
    Check {
        /// The baseline file (tolerances live in it).
        #[arg(long, default_value = "gate/baseline.json")]
        baseline: PathBuf,
        /// Rewrite the baseline from this run (keeping its tolerances).
        #[arg(long)]
        update: bool,
        /// Fail on any change of behaviour, even within tolerance.
        #[arg(long)]
        strict: bool,
        /// Override a scenario field in every run of the suite, e.g.
        /// controller.guidance.kp=0.3 (repeatable).
        #[arg(long, value_name = "PATH=VALUE")]
        set: Vec<String>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Search the gains (L_T, Kp, Ki, Kd, stationary angle) per speed with CMA-ES on the
    /// sweep engine, write a gain schedule and verify it on held-out seeds.
    Tune {
        /// The tune file (default: the built-in search at the paper's three speeds).
        file: Option<PathBuf>,
        /// Output directory (resumable; see the README).
        #[arg(long, default_value = "out/tune")]
        out: PathBuf,
        /// Run only the targets i with i mod N = K, e.g. 1/3.
        #[arg(long)]
        shard: Option<String>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Most generations of the search (overrides the file).
        #[arg(long)]
        generations: Option<u32>,
        /// Seeds per candidate (overrides the file).
        #[arg(long)]
        seeds: Option<u32>,
        /// Also run a full grid of this many levels per parameter, for comparison.
        #[arg(long)]
        grid: Option<u32>,
        /// Do not draw the verification figure.
        #[arg(long)]
        no_figures: bool,
    },
    /// Time the simulator: simulated seconds per wall second of a 60-s row at each speed
    /// on one core, and runs per second of the table sweep on one and on all threads.
    Bench {
        /// Repeats per row (the best is reported).
        #[arg(long, default_value_t = 3)]
        repeats: usize,
        /// Print one JSON record instead of the table (for CI logs to compare).
        #[arg(long)]
        json: bool,
    },
    /// Make a self-contained HTML page (DIR/report.html) from the output directory of a
    /// run, a sweep or the table: figures, tables and the scenario used.
    Report {
        /// The output directory.
        dir: PathBuf,
    },
    /// List the built-in scenarios, or print one as JSON.
    Scenarios {
        #[command(subcommand)]
        action: Option<ScenariosAction>,
    },
    /// Print the default controller configuration as JSON, or check and print one read
    /// from a file.
    Config {
        /// A configuration to read back and validate.
        #[arg(long)]
        config: Option<PathBuf>,
    },
}

#[derive(Subcommand)]
enum ScenariosAction {
    /// Print a built-in scenario in full, as JSON to copy and edit.
    Show {
        /// Its name.
        name: String,
    },
}

/// A built-in scenario by name, or a scenario file.
fn load_scenario(name_or_path: &str) -> Result<scenarios::Scenario> {
    sim::lab::sweep::load_base(name_or_path, Path::new(".")).map_err(|e| {
        if Path::new(name_or_path).exists() {
            anyhow::anyhow!("scenario {e}")
        } else {
            let names: Vec<&str> = scenarios::builtin::names().collect();
            anyhow::anyhow!("{e} (built-ins: {})", names.join(", "))
        }
    })
}

fn print_summary(summary: &sim::world::run::Summary) {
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
        "  XTE (GPS, paper's metric): RMS {:.2} cm, max-min {:.2} cm over {} fixes",
        m.xte_gps.rms_m * 100.0,
        m.xte_gps.max_min_m * 100.0,
        m.xte_gps.n
    );
    println!(
        "  true offset:               RMS {:.2} cm, max-min {:.2} cm over {} ticks",
        m.true_offset.rms_m * 100.0,
        m.true_offset.max_min_m * 100.0,
        m.true_offset.n
    );
}

fn print_cells(cells: &[sim::lab::sweep::CellSummary]) {
    for c in cells {
        let values: Vec<String> = c.values.iter().map(|(p, v)| format!("{p}={v}")).collect();
        println!(
            "cell {:3} {:40} XTE RMS {:.2} ± {:.2} cm, max-min {:.2} ± {:.2} cm ({} seeds)",
            c.cell,
            values.join(" "),
            c.xte_rms.mean_m * 100.0,
            c.xte_rms.ci95_m * 100.0,
            c.xte_max_min.mean_m * 100.0,
            c.xte_max_min.ci95_m * 100.0,
            c.seeds.len()
        );
    }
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

/// The title of a sweep's heatmaps.
fn sweep_title(file: &sim::lab::sweep::SweepFile) -> String {
    format!("sweep of {}", file.base)
}

/// A run's scenario, summary and log.
fn write_run_files(
    dir: &Path,
    s: &scenarios::Scenario,
    summary_json: &str,
    ticks: &[sim::world::run::TickRecord],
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

fn read_config(path: Option<&Path>) -> Result<ControllerConfig> {
    let Some(path) = path else {
        return Ok(ControllerConfig::default());
    };
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read configuration {}", path.display()))?;
    let cfg: ControllerConfig = serde_json::from_str(&text)
        .with_context(|| format!("configuration {} is not valid", path.display()))?;
    cfg.validate()
        .with_context(|| format!("configuration {}", path.display()))?;
    Ok(cfg)
}

/// The gate found a regression: not an error (nothing went wrong running it), but the
/// process must exit with 1.
#[derive(Debug, thiserror::Error)]
#[error("the gate failed")]
struct GateFailed;

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Check {
            baseline,
            update,
            strict,
            set,
            threads,
        } => {
            let outcome = commands::check::run(&commands::check::CheckArgs {
                baseline: &baseline,
                update,
                strict,
                set: &set,
                threads,
            })?;
            match outcome {
                commands::check::Outcome::Pass => Ok(()),
                commands::check::Outcome::Fail => Err(GateFailed.into()),
            }
        }
        Command::Replay { log, config, out } => {
            let cfg = read_config(config.as_deref())?;
            let text = std::fs::read_to_string(&log)
                .with_context(|| format!("cannot read log {}", log.display()))?;
            let records =
                sim::replay::parse_log(&text).with_context(|| format!("log {}", log.display()))?;
            let mut ctl = Controller::new(cfg)?;
            let output = sim::replay::replay(&mut ctl, &records, 0.2);
            for (t_s, err) in &output.refused {
                eprintln!("refused at {t_s:.3} s: {err}");
            }
            let csv = sim::replay::statuses_csv(&output.statuses);
            match out {
                Some(path) => {
                    std::fs::write(&path, csv)
                        .with_context(|| format!("cannot write {}", path.display()))?;
                    eprintln!(
                        "{} ticks from {} records ({} refused) written to {}",
                        output.statuses.len(),
                        records.len(),
                        output.refused.len(),
                        path.display()
                    );
                }
                None => print!("{csv}"),
            }
            Ok(())
        }
        Command::Run {
            scenario,
            seed,
            out,
            json,
            no_figures,
            schedule,
        } => {
            let mut s = load_scenario(&scenario)?;
            if let Some(path) = schedule {
                let text = std::fs::read_to_string(&path)
                    .with_context(|| format!("cannot read schedule {}", path.display()))?;
                let sched = controller::schedule::GainSchedule::from_json(&text)
                    .with_context(|| format!("schedule {}", path.display()))?;
                s.controller.guidance.schedule = Some(sched);
            }
            let out = out.unwrap_or_else(|| default_run_dir(&s.name, seed));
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
            if !no_figures {
                commands::figures::run_figures(&out, &s, seed, ticks)?;
                commands::report::run(&out)?;
            }
            eprintln!(
                "scenario, log, summary{} written to {}",
                if no_figures {
                    ""
                } else {
                    ", figures and report.html"
                },
                out.display()
            );
            if json {
                println!("{summary_json}");
            } else {
                print_summary(&output.summary);
            }
            Ok(())
        }
        Command::Sweep {
            file,
            out,
            shard,
            threads,
            no_figures,
        } => {
            let shard = shard
                .as_deref()
                .map(commands::sweep::parse_shard)
                .transpose()?;
            let text = std::fs::read_to_string(&file)
                .with_context(|| format!("cannot read sweep file {}", file.display()))?;
            let de = &mut serde_json::Deserializer::from_str(&text);
            let sweep_file: sim::lab::sweep::SweepFile = serde_path_to_error::deserialize(de)
                .map_err(|e| {
                    anyhow::anyhow!("sweep file {}: {}: {}", file.display(), e.path(), e.inner())
                })?;
            let base_dir = file.parent().unwrap_or(Path::new("."));
            let plan = sim::lab::sweep::plan(&sweep_file, base_dir)
                .with_context(|| format!("sweep file {}", file.display()))?;
            let started = std::time::Instant::now();
            let cells = commands::sweep::run(&plan, &out, shard, threads)?;
            if !no_figures && shard.is_none() {
                commands::figures::sweep_figures(&out, &sweep_title(&sweep_file), &cells)?;
                commands::report::run(&out)?;
            }
            eprintln!(
                "{:.1} s of wall time; results in {}",
                started.elapsed().as_secs_f64(),
                out.display()
            );
            print_cells(&cells);
            Ok(())
        }
        Command::Merge {
            dirs,
            out,
            no_figures,
        } => {
            let (plan, cells) = commands::sweep::merge(&dirs, &out)?;
            if !no_figures {
                let name = plan
                    .base
                    .get("name")
                    .and_then(|v| v.as_str())
                    .unwrap_or("sweep");
                commands::figures::sweep_figures(&out, &format!("sweep of {name}"), &cells)?;
                commands::report::run(&out)?;
            }
            eprintln!("merged {} directories into {}", dirs.len(), out.display());
            print_cells(&cells);
            Ok(())
        }
        Command::Table {
            seeds,
            out,
            json,
            threads,
            no_figures,
        } => commands::table::run(seeds, &out, json, threads, !no_figures),
        Command::Tune {
            file,
            out,
            shard,
            threads,
            generations,
            seeds,
            grid,
            no_figures,
        } => {
            let shard = shard
                .as_deref()
                .map(commands::sweep::parse_shard)
                .transpose()?;
            commands::tune::run(&commands::tune::TuneArgs {
                file: file.as_deref(),
                out: &out,
                shard,
                threads,
                generations,
                seeds,
                grid,
                figures: !no_figures,
            })
        }
        Command::Bench { repeats, json } => {
            let report = sim::lab::bench::measure(&[0.3, 0.7, 1.2], repeats, &|what| {
                eprintln!("timing {what} ...");
            })
            .map_err(|e| anyhow::anyhow!("bench: {e}"))?;
            if json {
                println!("{}", serde_json::to_string(&report)?);
            } else {
                println!("machine: {} cores, {}", report.cores, report.arch);
                for r in &report.rows {
                    println!(
                        "row at {} m/s, {} Hz, one core: {:.0} s simulated in {:.4} s = {:.0}x real time",
                        r.speed_mps,
                        r.physics_hz,
                        sim::lab::bench::ROW_S,
                        r.wall_s,
                        r.realtime_factor
                    );
                }
                for w in [&report.sweep_one_thread, &report.sweep_all_threads] {
                    println!(
                        "table sweep, {} runs on {} thread(s): {:.2} s = {:.1} runs/s",
                        w.runs, w.threads, w.wall_s, w.runs_per_s
                    );
                }
                println!(
                    "sweep speed-up on {} threads: {:.2}x",
                    report.sweep_all_threads.threads, report.sweep_speedup
                );
            }
            Ok(())
        }
        Command::Report { dir } => {
            let path = commands::report::run(&dir)?;
            eprintln!("report written to {}", path.display());
            Ok(())
        }
        Command::Scenarios { action } => {
            match action {
                None => {
                    for name in scenarios::builtin::names() {
                        let s = load_scenario(name)?;
                        println!("{name:16} {}", s.description);
                    }
                }
                Some(ScenariosAction::Show { name }) => {
                    let s = scenarios::builtin::get(&name)
                        .with_context(|| format!("no built-in scenario {name:?}"))?
                        .with_context(|| format!("built-in scenario {name}"))?;
                    println!("{}", serde_json::to_string_pretty(&s)?);
                }
            }
            Ok(())
        }
        Command::Config { config } => {
            let cfg = read_config(config.as_deref())?;
            println!("{}", serde_json::to_string_pretty(&cfg)?);
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.downcast_ref::<GateFailed>().is_some() => ExitCode::from(1),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
