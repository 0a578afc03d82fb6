//! `paddysim calibrate`: fit named scenario parameters (by their `--set` paths) to single
//! observed trials, by default the paper's Table 1 on the table sweep's cells; the search,
//! the score and the fit are `sim::lab::calibrate`'s, this module reads the files, keeps
//! the runs and writes the results.
//!
//! Files in the output directory:
//! - `calibrate.json`: the resolved calibrate file, and `scenarios.json`: its scenarios
//!   (with `set`), what the cached runs were made with: a directory made with other
//!   inputs is refused, naming the fields that changed;
//! - `evaluations.jsonl`: every run, one JSON line each, appended as it finishes (a
//!   stopped calibration resumes; a last line cut short is repaired);
//! - `search.json`: the search's history (written when the search is done);
//! - `calibration.json`, `calibration.md`: per parameter its prior, source, fit,
//!   near-best range, profile and verdict; the best's score per cell;
//! - `fitted-set.json` (the adopted `[path, value]` list) and `fitted-scenario.json` (the
//!   first scenario with them);
//! - `fitted-validate.md`, `fitted-validate.json`: `paddysim validate`'s published tier
//!   with the file's `set` and the adopted values on every experiment's scenario (a check
//!   the fit did not see), summed up in calibration.md;
//! - `table.md`, `table.csv`, `table.json` (what `paddysim report` redraws the page from): the best's holdout as the paper's Table 1 (built-in
//!   observations only), with its figures (`table_rms`, `table_max_min`: each cell's
//!   single-trial PI90 and the paper's value) and `report.html`;
//! - `calibrate.log`: what was said on the terminal.
//!
//! `--shard K/N` runs restart K of N independent searches (restart 0 from the scenario's
//! own values, the others from a Latin hypercube in the priors) in `restart-K/`, each
//! with its own cache and `search.json`; shards may share the directory, and the one
//! that finds every restart done merges them (best over all, near-best from all) and
//! makes the fit.

use super::provenance::Kind;
use super::run_cache::{self, RunCache};
use super::{args as counts, atomic, outdir};
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use sim::lab::calibrate::fit::{self, Calibration};
use sim::lab::calibrate::observations::{self, Observations};
use sim::lab::calibrate::search::{self, Runs, SearchEvent, SearchRecord};
use sim::lab::calibrate::{CalibrateFile, Problem};
use sim::lab::search::{run_key, Values};
use sim::lab::sweep;
use sim::world::run::Summary;
use std::io::Write;
use std::path::{Path, PathBuf};

/// What `calibrate` was asked to do.
pub struct CalibrateArgs<'a> {
    /// A calibrate file (`.json`) or a trials CSV (`.csv`, fitted with the built-in
    /// parameters); the built-in when `None`.
    pub file: Option<&'a Path>,
    /// Output directory.
    pub out: &'a Path,
    /// Run only restart K of N (`--shard K/N`, parsed here).
    pub shard: Option<&'a str>,
    /// Override the seeds per candidate.
    pub seeds: Option<u32>,
    /// Override the generations.
    pub generations: Option<u32>,
    /// Override the profile's points per parameter.
    pub profile: Option<u32>,
    /// Worker threads.
    pub threads: Option<usize>,
    /// Print the built-in calibrate file instead.
    pub print_default: bool,
    /// Draw the holdout's figures and report.html.
    pub figures: bool,
}

/// One line of `evaluations.jsonl`.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Evaluation {
    base: usize,
    values: Values,
    seed: u64,
    summary: Summary,
}

fn key(base: usize, values: &[(String, Value)], seed: u64) -> String {
    format!("{base}|{}", run_key(values, seed))
}

impl run_cache::Line for Evaluation {
    fn key(&self) -> String {
        key(self.base, &self.values, self.seed)
    }
    fn into_summary(self) -> Summary {
        self.summary
    }
}

/// The cache of runs (`evaluations.jsonl`) and the problem's scenarios they run on.
struct Cache {
    runs: RunCache,
    bases: Vec<Value>,
}

impl Runs for Cache {
    type Error = anyhow::Error;

    fn evaluate(
        &mut self,
        base: usize,
        cells: &[Values],
        seeds: u32,
        first_seed: u64,
    ) -> Result<Vec<Vec<Summary>>> {
        self.runs.evaluate(
            &self.bases[base],
            cells,
            (seeds, first_seed),
            |values, seed| key(base, values, seed),
            |values, seed, summary| Evaluation {
                base,
                values: values.clone(),
                seed,
                summary,
            },
            Some("calibrate"),
        )
    }
}

/// The log: each line to stderr and to `calibrate.log`.
struct Log {
    file: Option<std::fs::File>,
}

impl Log {
    /// Say `line` on the terminal and in the log.
    fn say(&mut self, line: &str) {
        eprintln!("{line}");
        self.write(line);
    }

    /// Write `line` to the log only (it was said on the terminal as it happened).
    fn write(&mut self, line: &str) {
        if let Some(f) = &mut self.file {
            // The log is a copy of the terminal: a failed write loses a line, not results.
            if f.write_all(format!("{line}\n").as_bytes()).is_err() {
                self.file = None;
            }
        }
    }
}

/// The calibrate file and its observations (read here: the library reads no files but
/// scenarios), with the flags' overrides.
fn load(args: &CalibrateArgs<'_>) -> Result<(CalibrateFile, Observations, PathBuf)> {
    let builtin = || -> Result<CalibrateFile> {
        scenarios::json::from_str(scenarios::builtin::CALIBRATE)
            .map_err(|e| anyhow::anyhow!("built-in calibrate file: {e}"))
    };
    let (mut file, dir) = match args.file {
        None => (builtin()?, PathBuf::from(".")),
        Some(p) if p.extension().is_some_and(|e| e == "csv") => {
            let mut f = builtin()?;
            f.observations = p.display().to_string();
            (f, PathBuf::from("."))
        }
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("cannot read calibrate file {}", p.display()))?;
            let f: CalibrateFile = scenarios::json::from_str(&text)
                .map_err(|e| anyhow::anyhow!("calibrate file {}: {e}", p.display()))?;
            (f, p.parent().unwrap_or(Path::new(".")).to_path_buf())
        }
    };
    if let Some(s) = args.seeds {
        counts::at_least_one("--seeds", u64::from(s))?;
        file.seeds = s;
    }
    if let Some(g) = args.generations {
        counts::at_least_one("--generations", u64::from(g))?;
        file.search.generations = g;
    }
    if let Some(k) = args.profile {
        file.profile = k;
    }
    file.validate().context("calibrate file")?;
    if file.observations == observations::BUILTIN_TABLE1 {
        let obs = observations::table1(&file.base).map_err(anyhow::Error::msg)?;
        return Ok((file, obs, dir));
    }
    let path = dir.join(&file.observations);
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("cannot read the trials CSV {}", path.display()))?;
    let obs =
        observations::parse_csv(&text).with_context(|| format!("trials CSV {}", path.display()))?;
    let csv_dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    Ok((file, obs, csv_dir))
}

/// The number of runs the calibration makes at most, said before it starts.
fn budget(problem: &Problem) -> String {
    let f = &problem.file;
    let n = problem.params.len();
    let lambda = if f.search.population >= 2 {
        f.search.population as u64
    } else {
        4 + (3.0 * (n as f64).ln()).floor() as u64
    };
    let search =
        problem.runs_per_candidate(f.seeds) * (1 + lambda * u64::from(f.search.generations));
    let after = problem.runs_per_candidate(f.rescore.seeds)
        * (u64::from(f.rescore.top) + n as u64 * u64::from(f.profile.div_ceil(2) * 2))
        + problem.runs_per_candidate(f.holdout.seeds);
    format!(
        "budget: {} parameters, {} cells × {} seeds per candidate; search ≤ {} runs (1 + {lambda} × {} generations), rescore, profile and holdout {} runs: ≤ {} runs, about {:.1} min at 40 runs/s (2 quiet cores, BENCHMARKS.md; a loaded machine is slower)",
        n,
        problem.cells.len(),
        f.seeds,
        search,
        f.search.generations,
        after,
        search + after,
        (search + after) as f64 / 40.0 / 60.0
    )
}

/// `calibrate --print-default`.
fn print_default() -> Result<()> {
    let text = scenarios::builtin::CALIBRATE;
    let mut stdout = std::io::stdout().lock();
    stdout
        .write_all(text.as_bytes())
        .and_then(|()| {
            if text.ends_with('\n') {
                Ok(())
            } else {
                stdout.write_all(b"\n")
            }
        })
        .context("cannot write the calibrate file to stdout")
}

/// The search of restart `k` of `n` in `dir` (its `search.json`), or the one done before.
fn search_or_resume(
    problem: &Problem,
    dir: &Path,
    restart: (usize, usize),
    cache: &mut Cache,
    log: &mut Log,
) -> Result<SearchRecord> {
    let path = outdir::under(dir, "search.json")?;
    if path.exists() {
        log.say(&format!("search done before: {}", path.display()));
        return read_record(&path);
    }
    let g_total = problem.file.search.generations;
    let mut lines = Vec::new();
    let record = search::search(problem, restart, cache, &mut |SearchEvent::Generation(
        g,
    )| {
        lines.push(format!(
            "restart {}: generation {}/{g_total}: best {} nats at {}; sigma {:.4}",
            restart.0,
            g.generation,
            nats(g.best.total),
            describe(problem, &g.best.values),
            g.sigma
        ));
        eprintln!("{}", lines.last().map_or("", String::as_str));
    })?;
    for l in &lines {
        log.write(l);
    }
    atomic::write_synced(
        &path,
        format!("{}\n", serde_json::to_string_pretty(&record)?),
    )?;
    Ok(record)
}

fn read_record(path: &Path) -> Result<SearchRecord> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{}", path.display()))
}

fn open_cache(path: PathBuf, problem: &Problem, threads: Option<usize>) -> Result<Cache> {
    Ok(Cache {
        runs: RunCache::open::<Evaluation>(path, threads, "calibrate")?,
        bases: problem.bases.clone(),
    })
}

/// A value as printed: to 1e-6, as the candidates' values are rounded.
fn num(v: f64) -> f64 {
    (v * 1e6).round() / 1e6
}

fn nats(v: Option<f64>) -> String {
    v.map_or_else(|| "–".into(), |v| format!("{v:.2}"))
}

fn describe(problem: &Problem, values: &[f64]) -> String {
    problem
        .params
        .params
        .iter()
        .zip(values)
        .map(|(p, v)| {
            format!(
                "{}={v}",
                p.spec.path.rsplit('.').next().unwrap_or(&p.spec.path)
            )
        })
        .collect::<Vec<_>>()
        .join(" ")
}

fn markdown(problem: &Problem, c: &Calibration) -> String {
    let f = &problem.file;
    let mut s = String::from("# Calibration\n\n");
    s.push_str(&format!(
        "Observations: {} ({} trials in {} cells, {} pooling groups). Search seeds {}–{}, rescore seeds {}–{}, holdout seeds {}–{}. Score: negative log predictive density of each trial (nats, lower is better; metrics {:?}).\n\n",
        f.observations,
        problem.trials.len(),
        problem.cells.len(),
        problem.groups.len(),
        f.first_seed,
        f.first_seed + u64::from(f.seeds) - 1,
        f.rescore.first_seed,
        f.rescore.first_seed + u64::from(f.rescore.seeds) - 1,
        f.holdout.first_seed,
        f.holdout.first_seed + u64::from(f.holdout.seeds) - 1,
        f.objective.metrics
    ));
    s.push_str(&format!(
        "Start (the scenario's own values) {} nats; best {} nats on the search's seeds, {} on the rescore's, {} on the holdout's. {} candidates evaluated, {} near-best (within {} nats).\n\n",
        nats(c.start.total), nats(c.best.search_total), nats(c.best.rescore_total), nats(c.holdout_total), c.evaluated, c.near_best, fit::NEAR_BEST_NATS
    ));
    s.push_str("| parameter | prior | band | source | fitted | near-best range | profile ΔL (nats) | verdict | adopted? |\n|---|---|---|---|---|---|---|---|---|\n");
    for p in &c.params {
        let profile = p
            .profile
            .iter()
            .map(|q| format!("{}: {}", q.value, nats(q.delta)))
            .collect::<Vec<_>>()
            .join("; ");
        s.push_str(&format!(
            "| `{}` | [{}, {}] | [{}, {}] | {} | {} | {}–{} | {} | {} | {} |\n",
            p.path,
            p.prior[0],
            p.prior[1],
            num(p.band[0]),
            num(p.band[1]),
            p.source.replace('|', "/"),
            p.fitted,
            p.near_best[0],
            p.near_best[1],
            profile,
            p.verdict,
            if p.adopted {
                "yes"
            } else {
                "no (outside its prior)"
            }
        ));
    }
    if !c.ridges.is_empty() {
        s.push_str("\n## Ridges (|r| > 0.7 over the near-best set)\n\n");
        for r in &c.ridges {
            s.push_str(&format!("- `{}` with `{}`: r = {:.2}\n", r.a, r.b, r.r));
        }
    }
    s.push_str("\n## The best's score per cell (rescore seeds)\n\n| cell | group | NLL (nats) | finished | off-track mass | typical (m) |\n|---|---|---|---|---|---|\n");
    for row in &c.cells {
        let cell = row
            .values
            .iter()
            .map(|(p, v)| format!("{}={v}", p.rsplit('.').next().unwrap_or(p)))
            .collect::<Vec<_>>()
            .join(" ");
        let typical = match row.score.finding_share {
            Some(share) => format!("the finding holds: (k + ½)/(S + 1) = {share:.3}"),
            None => row
                .score
                .typical_m
                .iter()
                .map(|v| v.map_or("–".into(), |v| format!("{v:.4}")))
                .collect::<Vec<_>>()
                .join(", "),
        };
        s.push_str(&format!(
            "| {cell} | {} | {} | {} | {:.3} | {typical} |\n",
            row.group,
            nats(row.score.nll),
            row.score.finished,
            row.score.off_track_mass
        ));
    }
    s
}

fn write_json(path: &Path, v: &impl Serialize) -> Result<()> {
    atomic::write_synced(path, format!("{}\n", serde_json::to_string_pretty(v)?))
}

/// `paddysim validate`'s published tier on the fitted machine (the file's `set` and the
/// adopted values on every experiment's scenario), a check the fit did not see: writes
/// `fitted-validate.md` and `fitted-validate.json` and returns calibration.md's section.
/// A machine the built-in experiments cannot take (a field of the user's own scenario) is
/// said there, not an error: the fit's results stand without it.
fn validate_fitted(
    problem: &Problem,
    fitted: &[(String, Value)],
    out: &Path,
    threads: Option<usize>,
) -> Result<String> {
    use sim::lab::validate::{self, Tier};
    let machine: Vec<(String, Value)> = problem.file.set.iter().chain(fitted).cloned().collect();
    let published: Vec<_> = validate::suite()
        .into_iter()
        .filter(|e| e.tier == Tier::Published)
        .collect();
    let seeds: Vec<u64> = (1..=u64::from(validate::DEFAULT_SEEDS)).collect();
    let head = "\n## `paddysim validate`'s published tier on the fitted machine\n\n";
    match validate::run_suite(&published, &seeds, threads, &machine) {
        Ok(records) => {
            let md = validate::markdown_on(&records, &machine);
            atomic::write(
                &outdir::under(out, "fitted-validate.md")?,
                format!("{md}\n"),
            )?;
            write_json(&outdir::under(out, "fitted-validate.json")?, &records)?;
            let within = records.iter().filter(|r| r.pass).count();
            Ok(format!(
                "{head}{within} of {} experiments within their bands ({} seeds; `fitted-validate.md`).\n",
                records.len(),
                seeds.len()
            ))
        }
        Err(e) => Ok(format!("{head}Not run: {e}.\n")),
    }
}

fn write_outputs(
    problem: &Problem,
    out: &Path,
    c: &Calibration,
    holdout: Vec<Vec<Summary>>,
    figures: bool,
    threads: Option<usize>,
) -> Result<String> {
    write_json(&outdir::under(out, "calibration.json")?, c)?;
    let set = fit::fitted_set(c);
    let md = markdown(problem, c) + &validate_fitted(problem, &set, out, threads)?;
    atomic::write_synced(&outdir::under(out, "calibration.md")?, &md)?;
    write_json(&outdir::under(out, "fitted-set.json")?, &set)?;
    let scenario = sweep::scenario_with_values(&problem.bases[0], &set)
        .map_err(|e| anyhow::anyhow!("the fitted scenario: {e}"))?;
    write_json(&outdir::under(out, "fitted-scenario.json")?, &scenario)?;
    if problem.file.observations == observations::BUILTIN_TABLE1 {
        let cells = fit::holdout_cells(
            problem,
            &c.best.values,
            holdout,
            problem.file.holdout.first_seed,
        );
        let table = sim::lab::table::build(&cells);
        atomic::write(
            &outdir::under(out, "table.md")?,
            reports::table::markdown(&table),
        )?;
        atomic::write(
            &outdir::under(out, "table.csv")?,
            reports::table::csv(&table),
        )?;
        write_json(&outdir::under(out, "table.json")?, &table)?;
        if figures {
            let pngs = super::figures::table_figures(out, &table)?;
            let page = super::pages::calibrate_page(&table, &md, problem.file.holdout.seeds, pngs)?;
            super::pages::write_page(out, page)?;
        }
    }
    Ok(md)
}

/// Store, or check against what is stored, the inputs the directory's runs depend on.
fn ensure_inputs(problem: &Problem, out: &Path) -> Result<()> {
    let ensure = |name: &str, now: Value| -> Result<()> {
        let path = outdir::under(out, name)?;
        let unreadable = format!("calibrate writes: delete {} to start over", out.display());
        run_cache::ensure_stored(&path, &now, &unreadable, |what| {
            format!(
                "{} holds another calibration's input (stored → given: {what}): use another --out, or delete {} to start over",
                path.display(),
                out.display()
            )
        })
    };
    ensure("calibrate.json", serde_json::to_value(&problem.file)?)?;
    ensure("scenarios.json", serde_json::to_value(&problem.bases)?)
}

/// The search of every restart, or `None` while a shard's is not done. Without `shard`
/// the one search is the directory's own; with `--shard K/N` restart K searches in
/// `restart-K/` (its own lock, cache and `search.json`), and the shard that finds every
/// restart done merges them.
fn searches(
    problem: &Problem,
    out: &Path,
    shard: Option<(usize, usize)>,
    threads: Option<usize>,
    log: &mut Log,
) -> Result<Option<SearchRecord>> {
    let Some((k, n)) = shard else {
        let mut cache = open_cache(outdir::under(out, "evaluations.jsonl")?, problem, threads)?;
        return search_or_resume(problem, out, (0, 1), &mut cache, log).map(Some);
    };
    let dir = outdir::under(out, format!("restart-{k}"))?;
    {
        let _lock = outdir::lock(&dir, Kind::Calibrate)?;
        let mut cache = open_cache(dir.join("evaluations.jsonl"), problem, threads)?;
        search_or_resume(problem, &dir, (k, n), &mut cache, log)?;
    }
    let mut records = Vec::new();
    for r in 0..n {
        let path = outdir::under(out, format!("restart-{r}/search.json"))?;
        if !path.exists() {
            log.say(&format!(
                "restart {r} not searched yet: the fit is made by the shard that finds every restart done"
            ));
            return Ok(None);
        }
        records.push(read_record(&path)?);
    }
    Ok(search::merged(&records))
}

/// Run the calibration.
pub fn run(args: &CalibrateArgs<'_>) -> Result<()> {
    if args.print_default {
        return print_default();
    }
    let shard = args.shard.map(counts::parse_shard).transpose()?;
    let threads = counts::threads(args.threads)?;
    let (file, obs, dir) = load(args)?;
    let problem = Problem::resolve(&file, obs, &dir).context("calibrate file")?;
    let out = args.out;
    // Calibrate has no output kind of its own yet: its directory is claimed as a tune's
    // (see the report of issue 25's calibrate branch). Held to the end of the run; a
    // shard shares the directory and takes only its restart's lock while it searches.
    let mut lock = None;
    if shard.is_none() {
        lock = Some(outdir::lock(out, Kind::Calibrate)?);
    } else {
        std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
        super::provenance::check(out, Some(Kind::Calibrate))?;
    }
    ensure_inputs(&problem, out)?;
    let mut log = Log {
        file: std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(outdir::under(out, "calibrate.log")?)
            .ok(),
    };
    log.say(&budget(&problem));
    let Some(record) = searches(&problem, out, shard, threads, &mut log)? else {
        return Ok(());
    };
    // The fit's runs go to the directory's own cache: one writer, the merging shard.
    let _lock = match lock {
        Some(l) => l,
        None => outdir::lock(out, Kind::Calibrate)?,
    };
    let mut cache = open_cache(outdir::under(out, "evaluations.jsonl")?, &problem, threads)?;
    let mut said = Vec::new();
    let (calibration, holdout) = fit::fit(&problem, &record, &mut cache, &mut |m| {
        eprintln!("{m}");
        said.push(m.to_string());
    })?;
    for m in &said {
        log.write(m);
    }
    let md = write_outputs(&problem, out, &calibration, holdout, args.figures, threads)?;
    log.say(&format!("calibration written to {}", out.display()));
    std::io::stdout()
        .lock()
        .write_all(md.as_bytes())
        .context("cannot write the calibration to stdout")?;
    Ok(())
}
