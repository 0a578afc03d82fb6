//! The `paddysim` command: thin glue over the `sim` library.

mod commands;

use anyhow::Result;
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// Deterministic simulator and tuning lab for the guidance of a riding rice transplanter.
#[derive(Parser)]
#[command(name = "paddysim", version, about = ABOUT, help_template = GUIDE)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// What paddysim is, in one line (clap's default, the crate's description, describes the
/// library's modules).
const ABOUT: &str = "simulator and tuning lab for a rice transplanter's guidance";

/// The top-level `--help`: what paddysim is, its commands by what they are for, and where
/// to read more (clap's own list of every command with its first line is `paddysim help
/// COMMAND`'s job, not a newcomer's first screen).
const GUIDE: &str = "\
{name} {version}: a deterministic {about}
(the controller of Zhang et al. 2013, run through a simulated paddy).

{usage-heading} {usage}

Try it:
  scenarios               list the built-in scenarios (show NAME prints one in full)
  run NAME                run one through the simulated paddy; figures and a page in out/run/

Study the controller (parallel, resumable, shardable):
  sweep FILE, merge DIRS  a grid of settings over seeds, and shards merged
  table                   the paper's Table 1 again
  tune                    search the gains per speed; writes a gain schedule
  calibrate [FILE]        fit the machine's parameters to Table 1 (or your trials CSV)
  compare FILE            controllers paired on common random numbers, with intervals

Check it:
  check                   the tracking-regression gate against gate/baseline.json
  validate                the simulated machine against published measurements
  bench                   the simulator's speed

Real data:
  replay LOG              the controller over a recorded log or a receiver capture
  serve NAME              the simulated machine as a network peer your controller drives

Results and files:
  report DIR              the HTML page of any output directory
  schema, config          the files' JSON Schema; the controller's configuration

Exit codes: 0 done, 1 a check failed, 2 bad input or an I/O error.
More: `paddysim COMMAND --help`, and README.md (commands, file formats, what is measured).

Options:
{options}";

#[derive(Subcommand)]
enum Command {
    /// Run the controller over a recorded log or a receiver capture.
    ///
    /// A replay log (NMEA, attitude and potentiometer records) gives one CSV row per tick; a
    /// raw receiver capture (NMEA as the serial port gave it) gives a run directory with
    /// figures and a page.
    Replay {
        /// The replay log or the capture (formats: see the README).
        log: PathBuf,
        /// Controller configuration as JSON (default: the paper's defaults).
        #[arg(long)]
        config: Option<PathBuf>,
        /// A replay log: one CSV row per controller tick here (default: stdout). A capture:
        /// the run directory [default: out/replay/STEM].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Capture: an attitude CSV (t_s, heading, yaw rate, roll, pitch; see the README).
        #[arg(long)]
        attitude: Option<PathBuf>,
        /// Capture: the AB line, A then B, in degrees (a negative first latitude is taken
        /// as the value: `--ab-line -33.9,18.4,-33.9,18.5`).
        #[arg(long, value_name = "LAT,LON,LAT,LON", allow_hyphen_values = true)]
        ab_line: Option<String>,
        /// Capture: the line from the first fix at this heading (degrees clockwise from north).
        #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
        heading: Option<f64>,
        /// Capture: a field plan (the `controller.field` of a scenario) as JSON.
        #[arg(long)]
        field: Option<PathBuf>,
        /// Capture: overlay this `paddysim run` directory's offsets (compare.png).
        #[arg(long, value_name = "DIR")]
        compare: Option<PathBuf>,
        /// Capture: do not draw the figures and the page.
        #[arg(long)]
        no_figures: bool,
    },
    /// Run a scenario (a built-in name or a JSON file) through the simulated paddy.
    ///
    /// Or run one job of a sweep again (--from-sweep DIR --job N).
    Run {
        /// Built-in scenario name (see `paddysim scenarios`) or a scenario file.
        #[arg(required_unless_present = "from_sweep")]
        scenario: Option<String>,
        /// Seed of the noise streams, a whole number in [0, 18446744073709551615]
        /// [default: 1].
        #[arg(long, allow_negative_numbers = true, value_parser = commands::args::seed)]
        seed: Option<u64>,
        /// Write the scenario (scenario.json), the log (log.csv), the summary
        /// (summary.json) and the figures (track.png, offset.png, field.png) here
        /// [default: out/run/NAME-seedK, out/run/NAME-seedK-TAG with --set or --schedule
        /// (TAG from a hash of the scenario they make), or DIR/runs/job-N with --from-sweep].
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
        /// Set a scenario field, e.g. controller.guidance.kp=0.3 (repeatable; the paths
        /// of sweeps and the gate).
        #[arg(long, value_name = "PATH=VALUE")]
        set: Vec<String>,
        /// Run job N of the sweep whose --out is DIR, as the sweep ran it (its cell and
        /// seed from DIR/plan.json), into DIR/runs/job-N.
        #[arg(long, value_name = "DIR", requires = "job")]
        from_sweep: Option<PathBuf>,
        /// The job of --from-sweep.
        #[arg(long, value_name = "N", requires = "from_sweep")]
        job: Option<usize>,
    },
    /// The simulated machine as a network peer that a controller drives (software in the
    /// loop).
    ///
    /// The machine sends its receiver's sentences, attitude samples and potentiometer
    /// readings and takes steering commands, over paddysim's native protocol (TCP,
    /// docs/serve-protocol.md) or as AgOpenGPS's steer module (UDP). At the end, --out
    /// holds what `paddysim run` writes, and serve.json, the session's counts.
    Serve {
        /// Built-in scenario name (see `paddysim scenarios`) or a scenario file.
        scenario: String,
        /// Seed of the noise streams [default: 1].
        #[arg(long, allow_negative_numbers = true, value_parser = commands::args::seed)]
        seed: Option<u64>,
        /// Set a scenario field, e.g. run.duration_s=20 (repeatable), as `run --set`.
        #[arg(long, value_name = "PATH=VALUE")]
        set: Vec<String>,
        /// Listen here, HOST:PORT [default: 127.0.0.1:7700 native, 127.0.0.1:8888
        /// agopengps]. Any other host than the loopback is warned of: the protocol is
        /// unauthenticated.
        #[arg(long, value_name = "ADDR")]
        listen: Option<String>,
        /// The protocol.
        #[arg(long, value_enum, default_value = "native")]
        protocol: commands::serve::Protocol,
        /// agopengps: where AgIO listens [default: 127.0.0.1:9999].
        #[arg(long, value_name = "ADDR")]
        agio: Option<String>,
        /// lockstep (wait for every answer: deterministic), realtime, or xN (N times real
        /// time).
        #[arg(long, default_value = "lockstep")]
        pace: String,
        /// realtime/xN: stop the steering after this many simulated seconds without a
        /// command.
        #[arg(
            long,
            value_name = "SECONDS",
            default_value_t = 0.5,
            allow_negative_numbers = true
        )]
        watchdog: f64,
        /// lockstep: end the session when an answer takes longer (wall clock); also the
        /// time for the controller's hello.
        #[arg(
            long,
            value_name = "SECONDS",
            default_value_t = 10.0,
            allow_negative_numbers = true
        )]
        reply_timeout: f64,
        /// The run directory [default: out/serve/NAME-seedK].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Do not draw the figures.
        #[arg(long)]
        no_figures: bool,
    },
    /// The lab's commands: sweeps and their merge, the table, the tune, the calibration, the
    /// comparison.
    #[command(flatten)]
    Lab(LabCommand),
    /// The tracking-regression gate: a fixed suite of scenarios against a baseline.
    ///
    /// Exit code 1 when a metric is worse than its tolerance (or, with --strict, when any
    /// run's digest changed); 2 on an error.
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
    /// Time the simulator.
    ///
    /// Simulated seconds per wall second of a 60-s row at each speed on one core, and runs
    /// per second of the table sweep on one and on all threads.
    Bench {
        /// Repeats per row (the best is reported).
        #[arg(long, default_value_t = 3)]
        repeats: usize,
        /// Print one JSON record instead of the table (for CI logs to compare).
        #[arg(long)]
        json: bool,
    },
    /// Make the HTML page (DIR/report.html) of an output directory.
    ///
    /// DIR is the --out of a run, a sweep or a merge, the table, a tune (once its
    /// verification is written), a validate, a compare, or a replay of a receiver capture. The
    /// page is self-contained (figures, tables and the scenario or configuration used); a
    /// run's or a capture's figures are drawn from its log.
    Report {
        /// The output directory of run, sweep, merge, table, tune, calibrate, validate,
        /// compare or replay.
        dir: PathBuf,
    },
    /// Print the JSON Schema (draft 7) of scenario, sweep, tune, calibrate or compare files.
    ///
    /// Each field's description, unit and valid range, for an editor (see the README).
    Schema {
        /// scenario, sweep, tune, calibrate or compare.
        #[arg(default_value = "scenario")]
        kind: String,
        /// Write all five here as KIND.schema.json instead.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// List the built-in scenarios, or print one as JSON.
    Scenarios {
        #[command(subcommand)]
        action: Option<ScenariosAction>,
    },
    /// Run the validation suite against published measurements and closed forms.
    ///
    /// Experiments on the simulated machine against published measurements (tier
    /// published) and the geometry, closed forms and the actuator (tier sanity). Exit 1
    /// when an experiment is outside its band, 2 on an error.
    Validate {
        /// Print the records as JSON instead of the table.
        #[arg(long)]
        json: bool,
        /// The output directory: validate.md (the table), validate.json (every record),
        /// the figures (validate_*.png: each experiment's measurement against its band, the
        /// families against speed) and report.html, the page of them all (`paddysim report
        /// DIR` makes it again).
        #[arg(long, default_value = "out/validate")]
        out: PathBuf,
        /// Only this experiment.
        #[arg(long)]
        only: Option<String>,
        /// sanity, published or all.
        #[arg(long, default_value = "all")]
        tier: String,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Seeds per experiment (1, 2, ..., at most 1000).
        #[arg(long, default_value_t = sim::lab::validate::DEFAULT_SEEDS)]
        seeds: u32,
        /// Set a scenario field on every experiment's scenario, e.g.
        /// terrain.hardpan_depth_field.sigma=0.021288 (repeatable): the suite on another
        /// machine, such as a calibration's fit (its fitted-set.json).
        #[arg(long, value_name = "PATH=VALUE")]
        set: Vec<String>,
    },
    /// Print the default controller configuration as JSON, or check and print a file's.
    Config {
        /// A configuration to read back and validate.
        #[arg(long)]
        config: Option<PathBuf>,
    },
}

/// The lab's commands (`sim::lab` behind them), dispatched by [`run_lab`].
#[derive(Subcommand)]
enum LabCommand {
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
        /// Keep job N's log, figures and page in OUT/runs/job-N (repeatable; beside the
        /// sweep file's keep_logs.jobs).
        #[arg(long, value_name = "N")]
        keep_job: Vec<usize>,
        /// Keep the logs of the K runs of the largest true-offset RMS.
        #[arg(long, value_name = "K")]
        keep_worst: Option<u32>,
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
        /// Exit 0 even when jobs have no result (a shard missing or unfinished); without
        /// it such a merge writes what it has, marked partial, and exits 1.
        #[arg(long)]
        allow_partial: bool,
    },
    /// Regenerate the paper's Table 1: offset RMS and max-min over L_T and speed.
    Table {
        /// Seeds per cell. Run again with more (or fewer) seeds on the same --out, the
        /// results there are kept and only the new seeds run.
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
        /// Print the built-in sweep behind the table (JSON, to copy and edit for
        /// `paddysim sweep`) and exit.
        #[arg(long)]
        print_sweep: bool,
    },
    /// Search the gains per speed and write a gain schedule.
    ///
    /// CMA-ES over L_T, Kp, Ki, Kd and the stationary angle on the sweep engine; the
    /// schedule is verified on held-out seeds.
    Tune {
        /// The tune file (default: the built-in search at the paper's three speeds, at most
        /// 30 generations of 8 candidates on 6 seeds each, verified on 16 held-out seeds;
        /// print it with --print-default to copy and edit).
        file: Option<PathBuf>,
        /// Output directory (resumable; one tune per directory, one writer at a time; see
        /// the README).
        #[arg(long, default_value = "out/tune")]
        out: PathBuf,
        /// Run only the targets i with i mod N = K, e.g. 1/3 (shards may share --out).
        #[arg(long)]
        shard: Option<String>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Most generations of the search, overriding the tune file's (the built-in's: 30).
        #[arg(long)]
        generations: Option<u32>,
        /// Seeds per candidate, overriding the tune file's (the built-in's: 6).
        #[arg(long)]
        seeds: Option<u32>,
        /// Also run a full grid of this many levels per parameter, for comparison,
        /// overriding the tune file's (the built-in's: 0, no grid).
        #[arg(long)]
        grid: Option<u32>,
        /// Do not draw the verification figure.
        #[arg(long)]
        no_figures: bool,
        /// Print the built-in tune file as JSON (to copy and edit) and exit.
        #[arg(long, exclusive = true)]
        print_default: bool,
    },
    /// Fit named scenario parameters to single observed trials (the paper's Table 1).
    ///
    /// CMA-ES over the parameters' bands on common random numbers, scored by each trial's
    /// predictive density; then the best rescored on fresh seeds, a profile and a verdict
    /// per parameter, and the best's holdout on the table's seeds. The built-in fits 6
    /// parameters in at most 18 generations of 9 candidates on 8 seeds × 27 cells (at
    /// most 39,312 runs: about 17 min on 2 quiet cores, over an hour on a loaded machine).
    Calibrate {
        /// A calibrate file (.json), or a trials CSV (.csv) fitted with the built-in
        /// parameters (default: the built-in fit to Table 1; print it with
        /// --print-default to copy and edit).
        file: Option<PathBuf>,
        /// Output directory: calibration.json/.md, fitted-set.json, fitted-scenario.json,
        /// fitted-validate.md/.json (validate's published tier on the fitted machine),
        /// table.md/.csv (the holdout), the run cache (resumable, one writer at a time).
        #[arg(long, default_value = "out/calibrate")]
        out: PathBuf,
        /// Run only restart K of N independent searches, e.g. 1/4 (shards may share
        /// --out; the shard that finds every restart done makes the fit).
        #[arg(long)]
        shard: Option<String>,
        /// Seeds per candidate and cell, overriding the file's (the built-in's: 8).
        #[arg(long)]
        seeds: Option<u32>,
        /// Most generations, overriding the file's (the built-in's: 18).
        #[arg(long)]
        generations: Option<u32>,
        /// Profile points per parameter, out to ± ¼ of its prior (the built-in's: 2).
        #[arg(long)]
        profile: Option<u32>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Do not draw the holdout's figures and report.html.
        #[arg(long)]
        no_figures: bool,
        /// Print the built-in calibrate file as JSON (to copy and edit) and exit.
        #[arg(long, exclusive = true)]
        print_default: bool,
    },
    /// Compare controllers: candidates on the same scenarios, speeds and seeds.
    ///
    /// Each candidate (a named set of scenario overrides: a law, estimator settings, a
    /// preset) runs every cell (a scenario at a speed) on the same seeds (common random
    /// numbers); each is paired against the reference, seed by seed, with a 95 %
    /// bootstrap interval per cell and metric. Resumable and shardable as a sweep.
    Compare {
        /// The compare file (JSON; see the README and examples/compare-*.json).
        file: PathBuf,
        /// Output directory: compare.md, compare.json, compare.png/.svg, report.html and
        /// each scenario's sweep (scenarios/G-NAME/).
        #[arg(long, default_value = "out/compare")]
        out: PathBuf,
        /// Seeds per cell and candidate, overriding the file's (1, 2, ..., at most 1000).
        #[arg(long)]
        seeds: Option<u32>,
        /// First tune each candidate's `tune` parameters per cell on the file's training
        /// seeds, then compare on the (disjoint) comparison seeds.
        #[arg(long)]
        tune_first: bool,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Run only shard K of N (jobs j with j mod N = K of each scenario), e.g. 1/4,
        /// each into its own --out; then gather them with --merge.
        #[arg(long)]
        shard: Option<String>,
        /// Gather these shard directories' results into --out, run what is missing and
        /// write the comparison.
        #[arg(long, value_name = "DIR", num_args = 1..)]
        merge: Vec<PathBuf>,
        /// Do not draw the figure and report.html.
        #[arg(long)]
        no_figures: bool,
    },
}

#[derive(Subcommand)]
enum ScenariosAction {
    /// Print a built-in scenario in full, as JSON to copy and edit.
    Show {
        /// Its name.
        name: String,
    },
    /// Check a scenario file without running it: exit 0 when valid, 2 with the field's
    /// path and value when not.
    Validate {
        /// The scenario file (or a built-in name).
        file: String,
    },
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Check {
            baseline,
            update,
            strict,
            set,
            threads,
        } => commands::check::run(&commands::check::CheckArgs {
            baseline: &baseline,
            update,
            strict,
            set: &set,
            threads: commands::args::threads(threads)?,
        }),
        Command::Replay {
            log,
            config,
            out,
            attitude,
            ab_line,
            heading,
            field,
            compare,
            no_figures,
        } => commands::replay::run(&commands::replay::ReplayArgs {
            log: &log,
            config: config.as_deref(),
            out: out.as_deref(),
            attitude: attitude.as_deref(),
            ab_line: ab_line.as_deref(),
            heading_deg: heading,
            field: field.as_deref(),
            compare: compare.as_deref(),
            figures: !no_figures,
        }),
        Command::Run {
            scenario,
            seed,
            out,
            json,
            no_figures,
            schedule,
            set,
            from_sweep,
            job,
        } => commands::run::run(&commands::run::RunArgs {
            scenario: scenario.as_deref(),
            seed,
            out,
            json,
            figures: !no_figures,
            schedule: schedule.as_deref(),
            set: &set,
            from_sweep: from_sweep.as_deref().zip(job),
        }),
        Command::Serve {
            scenario,
            seed,
            set,
            listen,
            protocol,
            agio,
            pace,
            watchdog,
            reply_timeout,
            out,
            no_figures,
        } => commands::serve::run(&commands::serve::ServeArgs {
            scenario: &scenario,
            seed,
            set: &set,
            listen: listen.as_deref(),
            agio: agio.as_deref(),
            protocol,
            pace: &pace,
            watchdog_s: watchdog,
            reply_timeout_s: reply_timeout,
            out,
            figures: !no_figures,
        }),
        Command::Bench { repeats, json } => commands::bench::run(repeats, json),
        Command::Report { dir } => commands::report::run(&dir),
        Command::Scenarios { action } => match action {
            None => commands::scenarios::list(),
            Some(ScenariosAction::Show { name }) => commands::scenarios::show(&name),
            Some(ScenariosAction::Validate { file }) => commands::scenarios::validate(&file),
        },
        Command::Schema { kind, out } => commands::schema::run(&kind, out.as_deref()),
        Command::Config { config } => commands::config::run(config.as_deref()),
        Command::Validate {
            json,
            out,
            only,
            tier,
            threads,
            seeds,
            set,
        } => commands::validate::run(&commands::validate::ValidateArgs {
            json,
            out: &out,
            only: only.as_deref(),
            tier: &tier,
            threads: commands::args::threads(threads)?,
            seeds,
            set: &set,
        }),
        Command::Lab(lab) => run_lab(lab),
    }
}

/// The lab's commands: sweeps and their merge, the table, the tune.
fn run_lab(command: LabCommand) -> Result<()> {
    match command {
        LabCommand::Sweep {
            file,
            out,
            shard,
            threads,
            no_figures,
            keep_job,
            keep_worst,
        } => {
            let threads = commands::args::threads(threads)?;
            let keep = sim::lab::keep_logs::KeepLogs {
                jobs: keep_job,
                worst: keep_worst.unwrap_or(0),
            };
            commands::sweep::run_file(&file, &out, shard.as_deref(), threads, !no_figures, &keep)
        }
        LabCommand::Merge {
            dirs,
            out,
            no_figures,
            allow_partial,
        } => commands::sweep::merge_dirs(&dirs, &out, !no_figures, allow_partial),
        LabCommand::Table {
            seeds,
            out,
            json,
            threads,
            no_figures,
            print_sweep,
        } => commands::table::run(&commands::table::TableArgs {
            seeds,
            out: &out,
            json,
            threads,
            figures: !no_figures,
            print_sweep,
        }),
        LabCommand::Tune {
            file,
            out,
            shard,
            threads,
            generations,
            seeds,
            grid,
            no_figures,
            print_default,
        } => commands::tune::run(&commands::tune::TuneArgs {
            file: file.as_deref(),
            out: &out,
            shard: shard.as_deref(),
            threads,
            generations,
            seeds,
            grid,
            figures: !no_figures,
            print_default,
        }),
        LabCommand::Compare {
            file,
            out,
            seeds,
            tune_first,
            threads,
            shard,
            merge,
            no_figures,
        } => commands::compare::run(&commands::compare::CompareArgs {
            file: &file,
            out: &out,
            seeds,
            tune_first,
            threads,
            shard: shard.as_deref(),
            merge: &merge,
            figures: !no_figures,
        }),
        LabCommand::Calibrate {
            file,
            out,
            shard,
            seeds,
            generations,
            profile,
            threads,
            no_figures,
            print_default,
        } => commands::calibrate::run(&commands::calibrate::CalibrateArgs {
            file: file.as_deref(),
            out: &out,
            shard: shard.as_deref(),
            seeds,
            generations,
            profile,
            threads,
            print_default,
            figures: !no_figures,
        }),
    }
}

impl Command {
    /// Whether running the command again resumes it from what it wrote (said on Ctrl-C).
    fn resumes(&self) -> bool {
        matches!(
            self,
            Command::Lab(
                LabCommand::Sweep { .. }
                    | LabCommand::Table { .. }
                    | LabCommand::Tune { .. }
                    | LabCommand::Calibrate { .. }
                    | LabCommand::Compare { .. }
            )
        )
    }
}

fn main() -> ExitCode {
    commands::output::exit_on_failed_print();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(said) => return commands::output::clap_exit(&said),
    };
    commands::interrupt::on_interrupt(cli.command.resumes());
    match run(cli).and_then(|()| commands::output::flush_stdout()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if commands::output::broken_pipe(&e) => {
            ExitCode::from(commands::output::BROKEN_PIPE_EXIT)
        }
        Err(e) if e.downcast_ref::<commands::Failed>().is_some() => {
            eprintln!("{e}");
            ExitCode::from(1)
        }
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(commands::output::ERROR_EXIT)
        }
    }
}
