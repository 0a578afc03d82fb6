//! A sweep's output directory, on files: shared by `paddysim sweep`, `merge` and `table`
//! (which runs the built-in table sweep through it), so that no command runs another's.
//!
//! An output directory holds `plan.json` (the resolved sweep), one results file per
//! process (`results.jsonl`, or `results.shard-K-of-N.jsonl`: one JSON line per finished
//! job, flushed as it finishes, so an interrupted sweep loses nothing and a restart skips
//! what is done), and the per-cell `summary.json` and `summary.csv`. Results files are
//! rewritten in job order at the end, so one sweep gives the same bytes whatever the
//! thread count or the sharding. The jobs themselves run on the lab's engine
//! ([`sim::lab::sweep::run_jobs_until`]); this module only keeps their files.

use super::format::csv_m;
use super::outdir;
use super::plan_file;
use super::progress::Progress;
use super::provenance::Kind;
use anyhow::{bail, Context, Result};
use sim::lab::sweep::{self, CellSummary, JobResult, SweepPlan};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

pub fn results_name(shard: Option<(usize, usize)>) -> String {
    match shard {
        Some((k, n)) => format!("results.shard-{k}-of-{n}.jsonl"),
        None => "results.jsonl".into(),
    }
}

/// The shard a results file name says it holds (`results.shard-K-of-N.jsonl`), `None`
/// for `results.jsonl`.
fn shard_of_name(path: &Path) -> Option<(usize, usize)> {
    let name = path.file_name()?.to_str()?;
    let rest = name
        .strip_prefix("results.shard-")?
        .strip_suffix(".jsonl")?;
    let (k, n) = rest.split_once("-of-")?;
    Some((k.parse().ok()?, n.parse().ok()?))
}

/// Read a results file, every line checked against the plan (its job exists, its cell
/// and seed are that job's, it belongs to the file's shard) and no job twice; a last
/// line cut short by an interruption (kill -9, a full disk) is dropped, to be run again.
pub fn read_results(
    path: &Path,
    plan: &SweepPlan,
    shard: Option<(usize, usize)>,
) -> Result<Vec<JobResult>> {
    if !path.exists() {
        return Ok(Vec::new());
    }
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let lines: Vec<(usize, &str)> = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .collect();
    let mut out = Vec::with_capacity(lines.len());
    let mut seen: BTreeMap<usize, usize> = BTreeMap::new();
    for (k, (i, line)) in lines.iter().enumerate() {
        let r = match serde_json::from_str::<JobResult>(line) {
            Ok(r) => r,
            Err(_) if k + 1 == lines.len() && !text.ends_with('\n') => {
                eprintln!("{}: dropping a last line cut short", path.display());
                continue;
            }
            Err(e) => bail!("{} line {}: {e}", path.display(), i + 1),
        };
        sweep::check_result(plan, shard, &r)
            .map_err(|e| anyhow::anyhow!("{} line {}: {e}", path.display(), i + 1))?;
        if let Some(first) = seen.insert(r.job, i + 1) {
            bail!(
                "{} line {}: job {} is already on line {first}",
                path.display(),
                i + 1,
                r.job
            );
        }
        out.push(r);
    }
    Ok(out)
}

/// Write results in job order, whole and synced ([`super::atomic`]).
fn write_sorted(path: &Path, results: &BTreeMap<usize, JobResult>) -> Result<()> {
    let mut text = String::new();
    for r in results.values() {
        text.push_str(&serde_json::to_string(r)?);
        text.push('\n');
    }
    super::atomic::write_synced(path, text)
}

/// Collect results by job; the same job twice must agree.
fn collect(
    into: &mut BTreeMap<usize, JobResult>,
    results: Vec<JobResult>,
    from: &Path,
) -> Result<()> {
    for r in results {
        if let Some(old) = into.get(&r.job) {
            if old != &r {
                bail!(
                    "job {} differs between result files ({})",
                    r.job,
                    from.display()
                );
            }
        } else {
            into.insert(r.job, r);
        }
    }
    Ok(())
}

/// `summary.json` and `summary.csv` of the results.
fn write_summary(
    dir: &Path,
    plan: &SweepPlan,
    results: &BTreeMap<usize, JobResult>,
) -> Result<Vec<CellSummary>> {
    let list: Vec<JobResult> = results.values().cloned().collect();
    let cells = sweep::summarise(plan, &list);
    super::atomic::write(
        &dir.join("summary.json"),
        format!("{}\n", serde_json::to_string_pretty(&cells)?),
    )?;
    let mut csv = String::from("cell");
    if let Some(first) = plan.cells.first() {
        for (path, _) in &first.values {
            csv.push(',');
            csv.push_str(path);
        }
    }
    csv.push_str(",seeds,finished,xte_rms_mean_m,xte_rms_std_m,xte_rms_ci95_m,xte_max_min_mean_m,xte_max_min_ci95_m,true_rms_mean_m,true_rms_ci95_m,true_max_min_mean_m,true_max_min_ci95_m\n");
    for c in &cells {
        csv.push_str(&c.cell.to_string());
        for (_, v) in &c.values {
            csv.push(',');
            csv.push_str(&v.to_string());
        }
        let figures = [
            c.xte_rms.mean_m,
            c.xte_rms.std_m,
            c.xte_rms.ci95_m,
            c.xte_max_min.mean_m,
            c.xte_max_min.ci95_m,
            c.true_rms.mean_m,
            c.true_rms.ci95_m,
            c.true_max_min.mean_m,
            c.true_max_min.ci95_m,
        ];
        csv.push_str(&format!(",{},{}", c.seeds.len(), c.finished));
        for v in figures {
            csv.push(',');
            csv.push_str(&csv_m(v));
        }
        csv.push('\n');
    }
    super::atomic::write(&dir.join("summary.csv"), csv)?;
    Ok(cells)
}

/// Check or write `plan.json` ([`plan_file`]): a directory belongs to one sweep. The one
/// change accepted is the seed count of a one-process sweep (`paddysim table --seeds 32`
/// after `paddysim table`): the results already there are renumbered into the new plan and
/// kept (the seeds beyond a smaller count are dropped), so only the new seeds run. A plan
/// written before plans had a digest is given one.
fn ensure_plan(dir: &Path, plan: &SweepPlan, shard: Option<(usize, usize)>) -> Result<()> {
    let path = dir.join(plan_file::FILE);
    let text = plan_file::text(plan)?;
    if path.exists() {
        let old_text = std::fs::read_to_string(&path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        if old_text == text {
            return Ok(());
        }
        let start_over = format!(
            "use another --out, or delete {} to start over",
            dir.display()
        );
        let old =
            plan_file::parse(&path, &old_text).map_err(|e| anyhow::anyhow!("{e}: {start_over}"))?;
        if old == *plan {
            return plan_file::write(dir, plan);
        }
        let other = || anyhow::anyhow!("{} holds another sweep: {start_over}", path.display());
        let seeds_only = old.base == plan.base
            && old.cells == plan.cells
            && old.first_seed == plan.first_seed
            && old.seeds != plan.seeds;
        if !seeds_only {
            return Err(other());
        }
        if shard.is_some() || has_shard_results(dir)? {
            bail!(
                "{}: the seed count changed from {} to {}; a sharded sweep cannot be extended in place: use another --out",
                path.display(),
                old.seeds,
                plan.seeds
            );
        }
        let results = dir.join(results_name(None));
        let kept = sweep::renumbered(plan, read_results(&results, &old, None)?);
        write_sorted(&results, &kept)?;
        eprintln!(
            "{}: {} seeds instead of {}: {} results kept",
            path.display(),
            plan.seeds,
            old.seeds,
            kept.len()
        );
    }
    plan_file::write(dir, plan)
}

/// Whether `dir` holds a shard's results.
fn has_shard_results(dir: &Path) -> Result<bool> {
    Ok(std::fs::read_dir(dir)
        .with_context(|| format!("cannot list {}", dir.display()))?
        .filter_map(|e| e.ok())
        .any(|e| shard_of_name(&e.path()).is_some()))
}

/// Run a planned sweep (or a shard of it) into `dir`, resuming what is there. The
/// directory is locked for the run; a result that cannot be written stops the sweep
/// with an error (what was written stays, and a restart resumes from it).
pub fn run(
    plan: &SweepPlan,
    dir: &Path,
    kind: Kind,
    shard: Option<(usize, usize)>,
    threads: Option<usize>,
) -> Result<Vec<CellSummary>> {
    let _lock = outdir::lock(dir, kind)?;
    ensure_plan(dir, plan, shard)?;
    let path = dir.join(results_name(shard));
    let mut done = BTreeMap::new();
    collect(&mut done, read_results(&path, plan, shard)?, &path)?;
    // Rewrite what was kept (drops a truncated last line) before appending to it.
    write_sorted(&path, &done)?;
    let mine = sweep::shard_jobs(plan, shard);
    let pending: Vec<usize> = mine
        .iter()
        .copied()
        .filter(|j| !done.contains_key(j))
        .collect();
    eprintln!(
        "{} jobs ({} cells × {} seeds){}: {} done, {} to run",
        mine.len(),
        plan.cells.len(),
        plan.seeds,
        shard.map_or(String::new(), |(k, n)| format!(", shard {k}/{n}")),
        mine.len() - pending.len(),
        pending.len()
    );
    let file = std::fs::OpenOptions::new()
        .append(true)
        .open(&path)
        .with_context(|| format!("cannot append to {}", path.display()))?;
    let sink = Mutex::new(Sink {
        file,
        results: Vec::new(),
        errors: Vec::new(),
        write_error: None,
    });
    let progress = Progress::new(
        &format!("sweep into {}", dir.display()),
        pending.len() as u64,
    );
    sweep::run_jobs_until(plan, &pending, threads, |result| {
        let keep_going = sink
            .lock()
            .map(|mut sink| sink.take(result, &path))
            .unwrap_or(false);
        progress.inc();
        keep_going
    })
    .map_err(|e| anyhow::anyhow!("thread pool: {e}"))?;
    progress.finish();
    let sink = sink
        .into_inner()
        .map_err(|_| anyhow::anyhow!("a worker panicked"))?;
    if let Some(e) = sink.write_error {
        bail!("{e}; the results written so far are kept, and a restart resumes from them");
    }
    if !sink.errors.is_empty() {
        bail!(
            "{} runs failed; first: {}",
            sink.errors.len(),
            sink.errors[0]
        );
    }
    collect(&mut done, sink.results, &path)?;
    write_sorted(&path, &done)?;
    write_summary(dir, plan, &done)
}

/// Where finished jobs go while a sweep runs.
struct Sink {
    file: std::fs::File,
    results: Vec<JobResult>,
    errors: Vec<String>,
    /// The first write that failed: once set, nothing more is written.
    write_error: Option<String>,
}

impl Sink {
    /// Store one finished job; `false` once the sweep must stop.
    fn take(&mut self, result: Result<JobResult, (usize, String)>, path: &Path) -> bool {
        match result {
            Ok(r) if self.write_error.is_none() => {
                // One line per job, flushed at once: a stopped sweep keeps it.
                let written = serde_json::to_string(&r)
                    .map_err(std::io::Error::other)
                    .and_then(|line| writeln!(self.file, "{line}"))
                    .and_then(|()| self.file.flush());
                match written {
                    Ok(()) => self.results.push(r),
                    Err(e) => {
                        self.write_error = Some(format!("cannot write {}: {e}", path.display()))
                    }
                }
            }
            Ok(_) => {}
            Err((job, e)) => self.errors.push(format!("job {job}: {e}")),
        }
        self.write_error.is_none()
    }
}

/// Merge the results of shard directories into `out`: the files one process would write.
/// Returns the plan and the cells' summaries.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<Merged> {
    let mut plan: Option<(SweepPlan, PathBuf)> = None;
    let mut all = BTreeMap::new();
    for dir in dirs {
        let plan_path = dir.join(plan_file::FILE);
        let p = plan_file::read(&plan_path)?;
        match &plan {
            Some((first, from)) if first != &p => {
                bail!(
                    "{} and {} are plans of different sweeps",
                    from.display(),
                    plan_path.display()
                )
            }
            Some(_) => {}
            None => plan = Some((p, plan_path.clone())),
        }
        let mut names: Vec<PathBuf> = std::fs::read_dir(dir)
            .with_context(|| format!("cannot list {}", dir.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with("results") && n.ends_with(".jsonl"))
            })
            .collect();
        names.sort();
        let Some((p, _)) = &plan else {
            continue;
        };
        for path in names {
            let results = read_results(&path, p, shard_of_name(&path))?;
            collect(&mut all, results, &path)?;
        }
    }
    let Some((plan, _)) = plan else {
        bail!("nothing to merge: give the shard directories");
    };
    let _lock = outdir::lock(out, Kind::Sweep)?;
    ensure_plan(out, &plan, None)?;
    write_sorted(&out.join(results_name(None)), &all)?;
    let cells = write_summary(out, &plan, &all)?;
    Ok(Merged {
        missing: plan.jobs().saturating_sub(all.len()),
        jobs: plan.jobs(),
        plan,
        cells,
    })
}

/// What a merge gave.
pub struct Merged {
    /// The sweep's plan.
    pub plan: SweepPlan,
    /// Per-cell summaries of the results there are.
    pub cells: Vec<CellSummary>,
    /// Jobs of the plan.
    pub jobs: usize,
    /// Jobs without a result (a shard missing or unfinished).
    pub missing: usize,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Caught: `let _ = writeln!(…)` hid a full disk, left a cut line in the middle of
    /// `results.jsonl` and went on.
    #[test]
    fn a_write_error_stops_the_sweep_and_is_reported() {
        let Ok(full) = std::fs::OpenOptions::new().append(true).open("/dev/full") else {
            eprintln!("no /dev/full here: skipped");
            return;
        };
        let mut sink = Sink {
            file: full,
            results: Vec::new(),
            errors: Vec::new(),
            write_error: None,
        };
        let f: sweep::SweepFile = serde_json::from_str(
            r#"{"base": "paper-row-0.7", "set": {"run.duration_s": 2.0}, "seeds": 1}"#,
        )
        .unwrap();
        let plan = sweep::plan(&f, Path::new(".")).unwrap();
        let r = sweep::run_job(&plan, 0).unwrap();
        assert!(!sink.take(Ok(r.clone()), Path::new("results.jsonl")));
        let e = sink.write_error.clone().unwrap();
        assert!(e.contains("cannot write results.jsonl"), "{e}");
        assert!(
            sink.results.is_empty(),
            "a result not written is not counted"
        );
        assert!(
            !sink.take(Ok(r), Path::new("results.jsonl")),
            "nothing after the first"
        );
    }

    #[test]
    fn shard_file_names_read_back() {
        assert_eq!(
            shard_of_name(Path::new("d/results.shard-3-of-16.jsonl")),
            Some((3, 16))
        );
        assert_eq!(shard_of_name(Path::new("d/results.jsonl")), None);
        assert_eq!(results_name(Some((3, 16))), "results.shard-3-of-16.jsonl");
    }
}
