//! `paddysim tune`: a CMA-ES search of the gains per target (speed, soil) on the sweep
//! engine, its gain schedule, the verification on held-out seeds and, if asked, a full grid
//! for comparison.
//!
//! Files in the output directory:
//! - `tune.json`: the resolved tune file (a directory belongs to one tune);
//! - `<label>/scenario.json`: the target's resolved scenario (its base after `set`), what
//!   its cached runs were made with: a tune whose base scenario changed is refused, naming
//!   the fields that changed, instead of serving stale runs;
//! - `<label>/evaluations.jsonl`: every run, one JSON line each, flushed as it finishes:
//!   a stopped tune resumes, and CMA-ES, being seeded, asks for the same candidates again
//!   and finds them here;
//! - `<label>/search.json`: the search's history and result;
//! - `schedule.json` (or `schedule-<soil>.json` per soil): the gain schedule, for
//!   `controller.guidance.schedule` or `GainSchedule::from_json`, when every target's law
//!   is the target-angle PID (the schedule is that law's); with another law, `tuned.json`
//!   instead: per target label, the chosen values by `--set` path;
//! - `verification.json`, `verification.md`, `verification.png/.svg`: the schedule (or
//!   each target's tuned values) against the targets' own (the paper's) gains on held-out
//!   seeds, and the cost.
//!
//! A tune file without `params` searches the targets' law's own space
//! (`controller::guidance::LawKind::search_space`), so any law can be tuned by setting
//! `controller.guidance.law` in its targets' `set`.
//!
//! `--shard K/N` runs the targets `i mod N = K` only; shards may share the directory (each
//! target has its own files). The schedule and the verification are made by the run that
//! finds every target's search done.
//!
//! One writer per file: a tune locks (`.paddysim.lock`, see `outdir::lock`) each target
//! directory it searches, and a tune without `--shard` the whole directory as well, for
//! the whole run; a second tune that would write the same files refuses at once.

use super::format::{cm, cm_ci};
use super::provenance::Kind;
use super::run_cache::{ensure_stored, SearchCache};
use super::{args as counts, atomic, outdir};
use anyhow::{Context, Result};
use controller::guidance::LawKind;
use controller::schedule::GainSchedule;
use reports::figures::compare::CompareFigure;
use serde_json::Value;
use sim::lab::search::{self, SearchEvent, SearchResult};
use sim::lab::sweep;
use sim::lab::tune::{self, TuneFile};
use sim::lab::verification::{comparison_figure, verify, GridResult, Verified, VerifiedTarget};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// What `tune` was asked to do.
pub struct TuneArgs<'a> {
    /// The tune file (the built-in when `None`).
    pub file: Option<&'a Path>,
    /// Output directory.
    pub out: &'a Path,
    /// Run only the targets `i mod N = K` (`--shard K/N`, parsed here).
    pub shard: Option<&'a str>,
    /// Worker threads.
    pub threads: Option<usize>,
    /// Override the generations.
    pub generations: Option<u32>,
    /// Override the seeds per candidate.
    pub seeds: Option<u32>,
    /// Override the grid levels.
    pub grid: Option<u32>,
    /// Draw the verification figure.
    pub figures: bool,
    /// Print the built-in tune file instead ([`print_default`]).
    pub print_default: bool,
}

fn load_file(args: &TuneArgs<'_>) -> Result<(TuneFile, PathBuf)> {
    let (text, dir) = match args.file {
        Some(path) => (
            std::fs::read_to_string(path)
                .with_context(|| format!("cannot read tune file {}", path.display()))?,
            path.parent().unwrap_or(Path::new(".")).to_path_buf(),
        ),
        None => (scenarios::builtin::TUNE.to_string(), PathBuf::from(".")),
    };
    let name = args
        .file
        .map_or_else(|| "(built-in)".into(), |p| p.display().to_string());
    let mut file: TuneFile =
        scenarios::json::from_str(&text).map_err(|e| anyhow::anyhow!("tune file {name}: {e}"))?;
    // The flags are named in their own words (`--seeds 0`), not as the file's fields
    // they override.
    if let Some(g) = args.generations {
        counts::at_least_one("--generations", u64::from(g))?;
        file.search.generations = g;
    }
    if let Some(s) = args.seeds {
        counts::at_least_one("--seeds", u64::from(s))?;
        file.seeds = s;
    }
    if let Some(g) = args.grid {
        file.grid_levels = g;
    }
    // Without params the space is the targets' law's, known once they are resolved
    // (`with_law_params`), and the file is validated then.
    if !file.params.is_empty() {
        file.validate().context("tune file")?;
    }
    check_names(&file).context("tune file")?;
    Ok((file, dir))
}

/// A file without params gets the targets' law's search space, and is validated with it.
fn with_law_params(mut file: TuneFile, resolved: &[Resolved]) -> Result<TuneFile> {
    if file.params.is_empty() {
        let laws: Vec<LawKind> = resolved
            .iter()
            .map(|r| r.scenario.controller.guidance.law)
            .collect();
        file.params = tune::law_params(&laws).context("tune file")?;
        file.validate().context("tune file")?;
    }
    Ok(file)
}

/// Labels name the targets' directories and soils the schedules' files under `--out`: a
/// label `..` or a soil `x/../../../escaped` wrote outside it. Checked with the file, so
/// the error names the field and the value before anything runs.
fn check_names(file: &TuneFile) -> Result<()> {
    for (i, t) in file.targets.iter().enumerate() {
        outdir::plain_name(&format!("targets[{i}].label"), &t.label)?;
        outdir::plain_name(&format!("targets[{i}].soil"), &t.soil)?;
    }
    Ok(())
}

/// A target's directory, `out/<label>`, checked to stay under `out` (the label was
/// checked as a plain name already; this keeps every path written under `--out` even if
/// a caller forgets).
fn target_dir(out: &Path, t: &tune::TargetSpec) -> Result<PathBuf> {
    outdir::under(out, &t.label)
}

/// The schedule file of a soil: `schedule.json` for the default soil, else
/// `schedule-<soil>.json`, under `out`.
fn schedule_path(out: &Path, soil: &str) -> Result<PathBuf> {
    if soil == "default" {
        outdir::under(out, "schedule.json")
    } else {
        outdir::under(out, format!("schedule-{soil}.json"))
    }
}

/// A target's scenario, resolved once per run: its base (built-in or file) with its `set`
/// applied and checked. Read once, so that the copy stored in the directory, the search
/// and the verification all see one scenario, even if its file is edited meanwhile.
struct Resolved {
    /// As JSON: what the sweep engine runs and what `<label>/scenario.json` holds.
    base: Value,
    /// The same, typed.
    scenario: scenarios::Scenario,
}

/// Resolve a target's scenario (see [`Resolved`]).
fn target_base(t: &tune::TargetSpec, dir: &Path) -> Result<Resolved> {
    let base =
        sweep::load_base(&t.base, dir).map_err(|e| anyhow::anyhow!("target {}: {e}", t.label))?;
    let set: Vec<(String, Value)> = t.set.iter().map(|(p, v)| (p.clone(), v.clone())).collect();
    let scenario = sweep::scenario_with_values(&serde_json::to_value(&base)?, &set)
        .map_err(|e| anyhow::anyhow!("target {}: {e}", t.label))?;
    Ok(Resolved {
        base: serde_json::to_value(&scenario)?,
        scenario,
    })
}

/// Store, or check against what is stored, what the directory's results depend on: the
/// tune file (`tune.json`) and each target's resolved scenario (`<label>/scenario.json`,
/// its base after `set`). Cached runs are keyed by candidate and seed only, so a base
/// scenario edited after they ran would silently serve stale runs: a change is refused,
/// naming the file and the fields that changed, never started over by itself (deleting
/// hours of runs because a file was touched by a checkout is worse than asking). Every
/// target is checked, not only a shard's: the schedule and the verification use them all.
fn ensure_same_tune(out: &Path, file: &TuneFile, resolved: &[Resolved]) -> Result<()> {
    // The grid is a comparison beside the search, not part of it: a directory may get one
    // later without starting over.
    let identity = TuneFile {
        grid_levels: 0,
        ..file.clone()
    };
    let tune_path = outdir::under(out, "tune.json")?;
    let unreadable = "a tune writes: delete it (and the results beside it) to start over";
    ensure_stored(
        &tune_path,
        &serde_json::to_value(&identity)?,
        unreadable,
        |what| {
            format!(
            "{} holds another tune (stored → given: {what}): use another --out, or delete {} to start over",
            tune_path.display(),
            out.display()
        )
        },
    )?;
    for (t, r) in file.targets.iter().zip(resolved) {
        let tdir = target_dir(out, t)?;
        std::fs::create_dir_all(&tdir)
            .with_context(|| format!("cannot create {}", tdir.display()))?;
        let path = tdir.join("scenario.json");
        if !path.exists() && tdir.join("evaluations.jsonl").exists() {
            eprintln!(
                "warning: {} has cached runs but no scenario.json (made before tune stored it): taken as made with {}'s scenario as it is now",
                tdir.display(),
                t.base
            );
        }
        ensure_stored(&path, &r.base, unreadable, |what| {
            format!(
                "{}: target {}'s scenario ({} with its set) is not the one its cached runs were made with (stored → now: {what}): use another --out, or delete {} to start this target over",
                path.display(),
                t.label,
                t.base,
                tdir.display()
            )
        })?;
    }
    Ok(())
}

fn describe(values: &[(String, Value)]) -> String {
    values
        .iter()
        .map(|(p, v)| format!("{}={v}", p.rsplit('.').next().unwrap_or(p)))
        .collect::<Vec<_>>()
        .join(" ")
}

fn search_target(
    file: &TuneFile,
    index: usize,
    resolved: &Resolved,
    out: &Path,
    threads: Option<usize>,
) -> Result<SearchResult> {
    let t = &file.targets[index];
    let tdir = target_dir(out, t)?;
    std::fs::create_dir_all(&tdir).with_context(|| format!("cannot create {}", tdir.display()))?;
    let mut cache = SearchCache::open(tdir.join("evaluations.jsonl"), threads, "tune")?;
    let mut on = |event: SearchEvent<'_>| match event {
        SearchEvent::Generation { generation, start } => eprintln!(
            "[{}] generation {}/{}: best {} cm (start {} cm) {}; {} runs",
            t.label,
            generation.generation,
            file.search.generations,
            cm(generation.best_objective_m),
            cm(start.objective.value_m),
            describe(&generation.best_values),
            generation.runs_so_far
        ),
        SearchEvent::Decided {
            gain_m,
            se_m,
            significant,
        } => eprintln!(
            "[{}] best beats the start by {} cm (paired standard error {} cm): {}",
            t.label,
            cm(Some(gain_m)),
            cm(Some(se_m)),
            if significant {
                "taken"
            } else {
                "within the noise, the start is kept"
            }
        ),
    };
    let result = search::search(
        file,
        index,
        &resolved.base,
        resolved.scenario.run.speed_mps,
        &mut cache,
        &mut on,
    )?;
    // Atomic: it marks the search done, and a shard sharing the directory may read it.
    atomic::write_synced(
        &tdir.join("search.json"),
        format!("{}\n", serde_json::to_string_pretty(&result)?),
    )?;
    Ok(result)
}

fn grid(
    file: &TuneFile,
    index: usize,
    base: &Value,
    out: &Path,
    threads: Option<usize>,
    search_best: Option<f64>,
) -> Result<GridResult> {
    let t = &file.targets[index];
    let mut cache = SearchCache::open(
        target_dir(out, t)?.join("evaluations.jsonl"),
        threads,
        "tune",
    )?;
    let values = search::grid_candidates(file);
    eprintln!(
        "[{}] grid of {} levels: {} cells × {} seeds",
        t.label,
        file.grid_levels,
        values.len(),
        file.seeds
    );
    let g = search::grid(file, base, &values, &mut cache, search_best)?.context("empty grid")?;
    eprintln!(
        "[{}] grid best {} cm ({}); the search found {} cm",
        t.label,
        cm(g.best.objective.value_m),
        describe(&g.best.values),
        cm(search_best)
    );
    Ok(g)
}

fn markdown(
    file: &TuneFile,
    rows: &[VerifiedTarget],
    searches: &[SearchResult],
    scheduled: bool,
) -> String {
    let (title, tuned) = if scheduled {
        ("Tuned gain schedule", "schedule")
    } else {
        ("Tuned parameters", "tuned")
    };
    let mut s = format!("# {title} against the targets' own gains\n\n");
    let o = &file.objective;
    s.push_str(&format!(
        "Held-out seeds {}–{} ({} per configuration); the search used seeds {}–{}. Objective ({}): mean RMS + {}·std + {}·max−min + {} m × share of runs off the track (> {} m){}.\n\n",
        file.holdout.first_seed,
        file.holdout.first_seed + u64::from(file.holdout.seeds) - 1,
        file.holdout.seeds,
        file.first_seed,
        file.first_seed + u64::from(file.seeds) - 1,
        o.metric.describe(),
        o.k_std,
        o.w_max_min,
        o.off_track_penalty_m,
        o.off_track_m,
        o.field_time.map_or_else(String::new, |t| format!(
            " + {} m × (time to finish / the same seed's at constant speed − 1)",
            t.weight_m
        ))
    ));
    let timed = o.field_time.is_some();
    s.push_str("| target | soil | v (m/s) | config | XTE RMS (cm) | true RMS (cm) | true max−min (cm) | objective (cm) | off track |");
    s.push_str(if timed {
        " metric mean (cm) | time / constant speed |\n|---|---|---|---|---|---|---|---|---|---|---|\n"
    } else {
        "\n|---|---|---|---|---|---|---|---|---|\n"
    });
    for r in rows {
        for (name, v) in [("own gains", &r.own_gains), (tuned, &r.schedule)] {
            s.push_str(&format!(
                "| {} | {} | {} | {name} | {} | {} | {} | {} | {}/{} |",
                r.label,
                r.soil,
                r.speed_mps,
                cm_ci(&v.xte_rms),
                cm_ci(&v.true_rms),
                cm_ci(&v.true_max_min),
                cm(v.objective.value_m),
                v.objective.off_track_runs,
                v.objective.runs
            ));
            if timed {
                s.push_str(&format!(
                    " {} | {} |",
                    cm(v.objective.mean_rms_m),
                    v.objective
                        .time_ratio
                        .map_or_else(|| "—".into(), |x| format!("{x:.3}"))
                ));
            }
            s.push('\n');
        }
    }
    s.push_str("\n## The search\n\n| target | start | best found | start objective (cm) | best objective (cm) | improvement ± paired SE (cm) | schedule takes | runs |\n|---|---|---|---|---|---|---|---|\n");
    for r in searches {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} ± {} | {} | {} |\n",
            r.label,
            describe(&r.start.values),
            describe(&r.best.values),
            cm(r.start.objective.value_m),
            cm(r.best.objective.value_m),
            cm(Some(r.improvement_m)),
            cm(Some(r.improvement_se_m)),
            if r.chosen.values == r.best.values {
                "best"
            } else {
                "start"
            },
            r.runs
        ));
    }
    if rows.iter().any(|r| r.grid.is_some()) {
        s.push_str("\n## Against a full grid (same objective, same seeds)\n\n| target | grid | grid runs | grid best (cm) | search best (cm) | search runs |\n|---|---|---|---|---|---|\n");
        for r in rows {
            if let Some(g) = &r.grid {
                s.push_str(&format!(
                    "| {} | {}^{} | {} | {} ({}) | {} | {} |\n",
                    r.label,
                    g.levels,
                    file.params.len(),
                    g.runs,
                    cm(g.best.objective.value_m),
                    describe(&g.best.values),
                    cm(g.search_best_objective_m),
                    r.search_runs
                ));
            }
        }
    }
    s
}

/// `tune --print-default`: the built-in tune file as it is compiled in, to copy and edit
/// (`--help` and the README quote its budget; this is the file itself).
fn print_default() -> Result<()> {
    let text = scenarios::builtin::TUNE;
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
        .context("cannot write the tune file to stdout")
}

/// One writer per file. A tune holds, for the whole run, the lock of every target
/// directory it searches (`<label>/.paddysim.lock`: two processes appending to one cache
/// would each miss the other's runs and interleave lines), and a tune of every target
/// (no `--shard`), the only writer of the directory, holds the directory's own lock too.
/// Shards share a directory by design (each target has its own files; the shared ones
/// are written atomically and with the same bytes by whichever shard writes them), so a
/// shard does not take the directory's lock. Either way a second tune that would write
/// the same target (the same tune twice, a shard beside a tune of every target, one shard
/// twice) refuses at once, naming the lock.
fn lock_dirs(
    out: &Path,
    file: &TuneFile,
    mine: &[usize],
    whole: bool,
) -> Result<Vec<outdir::DirLock>> {
    let mut locks = Vec::new();
    if whole {
        locks.push(outdir::lock(out, Kind::Tune)?);
    } else {
        // A shard claims no directory, but writes into none of another command's.
        std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
        super::provenance::check(out, Some(Kind::Tune))?;
    }
    for &i in mine {
        locks.push(outdir::lock(
            &target_dir(out, &file.targets[i])?,
            Kind::Tune,
        )?);
    }
    Ok(locks)
}

/// A target's base with `schedule` loaded into its controller (`None`: the base itself).
fn verified_base(base: &Value, schedule: Option<&GainSchedule>) -> Result<Value> {
    let mut doc = base.clone();
    if let Some(s) = schedule {
        doc["controller"]["guidance"]["schedule"] = serde_json::to_value(s)?;
    }
    Ok(doc)
}

/// The gain schedule of each soil from the searches, written as `schedule[-<soil>].json`.
fn write_schedules(
    out: &Path,
    file: &TuneFile,
    searches: &[SearchResult],
    resolved: &[Resolved],
) -> Result<BTreeMap<String, GainSchedule>> {
    let bases: Vec<&Value> = resolved.iter().map(|r| &r.base).collect();
    let by_soil = search::points_by_soil(file, searches, &bases).map_err(anyhow::Error::msg)?;
    let mut schedules = BTreeMap::new();
    for (soil, points) in by_soil {
        let schedule = tune::schedule_of(points);
        schedule
            .validate()
            .with_context(|| format!("the schedule of soil {soil}"))?;
        let path = schedule_path(out, &soil)?;
        atomic::write_synced(
            &path,
            format!("{}\n", serde_json::to_string_pretty(&schedule)?),
        )?;
        eprintln!("{}: {} points", path.display(), schedule.points.len());
        schedules.insert(soil, schedule);
    }
    Ok(schedules)
}

/// Each target's chosen values, by label, written as `tuned.json` (`{label: {path:
/// value}}`, each usable as a tune target's `set` or as `--set PATH=VALUE`), and each
/// target's base with them set, for the verification.
fn write_tuned(out: &Path, searches: &[SearchResult], resolved: &[Resolved]) -> Result<Vec<Value>> {
    let mut tuned = serde_json::Map::new();
    let mut bases = Vec::new();
    for (r, res) in searches.iter().zip(resolved) {
        let values: serde_json::Map<String, Value> = r.chosen.values.iter().cloned().collect();
        tuned.insert(r.label.clone(), Value::Object(values));
        bases.push(search::tuned_base(&res.base, r).map_err(anyhow::Error::msg)?);
    }
    let path = outdir::under(out, "tuned.json")?;
    atomic::write_synced(
        &path,
        format!("{}\n", serde_json::to_string_pretty(&Value::Object(tuned))?),
    )?;
    eprintln!("{}: {} targets", path.display(), searches.len());
    Ok(bases)
}

/// A target's own configuration (`base`) and its tuned one (`tuned`, the base with the
/// schedule or the chosen values) on the held-out seeds. A time term needs the held-out
/// seeds at constant speed too: then each is the search's values on the target's base.
fn verify_target(
    file: &TuneFile,
    base: &Value,
    tuned: &Value,
    r: &SearchResult,
    threads: Option<usize>,
) -> Result<(Verified, Verified)> {
    if file.objective.field_time.is_some() {
        let mut fresh = search::FreshRuns { threads };
        let mut on_holdout = |values| {
            search::verify_on_holdout(file, base, values, &mut fresh).map_err(anyhow::Error::msg)
        };
        Ok((on_holdout(&r.start.values)?, on_holdout(&r.chosen.values)?))
    } else {
        Ok((
            verify(file, base, None, threads).map_err(anyhow::Error::msg)?,
            verify(file, tuned, None, threads).map_err(anyhow::Error::msg)?,
        ))
    }
}

/// Run the tune.
pub fn run(args: &TuneArgs<'_>) -> Result<()> {
    if args.print_default {
        return print_default();
    }
    let shard = args.shard.map(counts::parse_shard).transpose()?;
    // `--threads 0` is refused (the pool took it for 1); a huge count is capped.
    let threads = counts::threads(args.threads)?;
    let (file, dir) = load_file(args)?;
    let resolved = file
        .targets
        .iter()
        .map(|t| target_base(t, &dir))
        .collect::<Result<Vec<_>>>()?;
    let file = with_law_params(file, &resolved)?;
    let out = args.out;
    let (k, n) = shard.unwrap_or((0, 1));
    let mine: Vec<usize> = (0..file.targets.len()).filter(|i| i % n == k).collect();
    // Held to the end of the run: dropped when `run` returns.
    let _locks = lock_dirs(out, &file, &mine, shard.is_none())?;
    ensure_same_tune(out, &file, &resolved)?;
    for &i in &mine {
        let done = target_dir(out, &file.targets[i])?.join("search.json");
        if done.exists() {
            eprintln!(
                "[{}] search done before: {}",
                file.targets[i].label,
                done.display()
            );
            continue;
        }
        search_target(&file, i, &resolved[i], out, threads)?;
    }
    // The schedule and the verification need every target.
    let mut searches = Vec::new();
    for t in &file.targets {
        let path = target_dir(out, t)?.join("search.json");
        if !path.exists() {
            eprintln!(
                "target {} not searched yet: the schedule is made once every shard is done",
                t.label
            );
            return Ok(());
        }
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let r: SearchResult =
            serde_json::from_str(&text).with_context(|| format!("{}", path.display()))?;
        searches.push(r);
    }
    // The gain schedule is the target-angle PID's gains; another law, or parameters
    // beside the gains (the speed law's), are verified with each target's tuned values
    // instead.
    let scheduled = resolved
        .iter()
        .all(|r| r.scenario.controller.guidance.law == LawKind::TargetAnglePid)
        && file
            .params
            .iter()
            .all(|p| p.path.starts_with("controller.guidance."));
    let tuned_bases = if scheduled {
        let schedules = write_schedules(out, &file, &searches, &resolved)?;
        resolved
            .iter()
            .zip(&file.targets)
            .map(|(r, t)| verified_base(&r.base, schedules.get(&t.soil)))
            .collect::<Result<Vec<_>>>()?
    } else {
        write_tuned(out, &searches, &resolved)?
    };
    let mut rows = Vec::new();
    for (i, (t, r)) in file.targets.iter().zip(&searches).enumerate() {
        eprintln!(
            "[{}] verifying on {} held-out seeds",
            t.label, file.holdout.seeds
        );
        let base = &resolved[i].base;
        let (own_gains, schedule) = verify_target(&file, base, &tuned_bases[i], r, threads)?;
        let grid = if file.grid_levels >= 2 && i % n == k {
            Some(grid(
                &file,
                i,
                base,
                out,
                threads,
                r.best.objective.value_m,
            )?)
        } else {
            None
        };
        rows.push(VerifiedTarget {
            label: t.label.clone(),
            soil: t.soil.clone(),
            speed_mps: r.speed_mps,
            own_gains,
            schedule,
            search_runs: r.runs,
            grid,
        });
    }
    let path = outdir::under(out, "verification.json")?;
    atomic::write_synced(&path, format!("{}\n", serde_json::to_string_pretty(&rows)?))?;
    let md = markdown(&file, &rows, &searches, scheduled);
    let path = outdir::under(out, "verification.md")?;
    atomic::write_synced(&path, &md)?;
    if args.figures {
        let data = comparison_figure(&rows);
        let fig = CompareFigure::new(&data);
        super::figures::write_png(out, "verification", &fig)?;
        super::figures::write_svg(out, "verification", &fig)?;
        super::pages::write(out)?;
    }
    // Not print!: it panics when stdout is closed (`paddysim tune | head`).
    std::io::stdout()
        .lock()
        .write_all(md.as_bytes())
        .context("cannot write the verification to stdout")?;
    Ok(())
}
