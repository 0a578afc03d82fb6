//! `paddysim sweep` and `paddysim merge`: the files of a sweep.
//!
//! An output directory holds `plan.json` (the resolved sweep), one results file per
//! process (`results.jsonl`, or `results.shard-K-of-N.jsonl`: one JSON line per finished
//! job, flushed as it finishes, so an interrupted sweep loses nothing and a restart skips
//! what is done), and the per-cell `summary.json` and `summary.csv`. Results files are
//! rewritten in job order at the end, so one sweep gives the same bytes whatever the
//! thread count or the sharding.

use super::format::{cm_ci, csv_m};
use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use sim::lab::sweep::{self, CellSummary, JobResult, SweepPlan};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// A shard `K/N`, parsed.
pub fn parse_shard(text: &str) -> Result<(usize, usize)> {
    let (k, n) = text
        .split_once('/')
        .with_context(|| format!("--shard {text:?}: expected K/N, such as 0/4"))?;
    let k: usize = k
        .trim()
        .parse()
        .with_context(|| format!("--shard {text:?}: K is not a number"))?;
    let n: usize = n
        .trim()
        .parse()
        .with_context(|| format!("--shard {text:?}: N is not a number"))?;
    if n == 0 || k >= n {
        bail!("--shard {text:?}: need 0 <= K < N");
    }
    Ok((k, n))
}

fn results_name(shard: Option<(usize, usize)>) -> String {
    match shard {
        Some((k, n)) => format!("results.shard-{k}-of-{n}.jsonl"),
        None => "results.jsonl".into(),
    }
}

/// Read a results file; a last line cut short by an interruption is dropped.
fn read_results(path: &Path) -> Result<Vec<JobResult>> {
    if !path.exists() {
        return Ok(Vec::new());
    }
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    let mut out = Vec::with_capacity(lines.len());
    for (i, line) in lines.iter().enumerate() {
        match serde_json::from_str::<JobResult>(line) {
            Ok(r) => out.push(r),
            Err(_) if i + 1 == lines.len() && !text.ends_with('\n') => {
                eprintln!("{}: dropping a last line cut short", path.display());
            }
            Err(e) => bail!("{} line {}: {e}", path.display(), i + 1),
        }
    }
    Ok(out)
}

/// Write results in job order, via a temporary file and a rename.
fn write_sorted(path: &Path, results: &BTreeMap<usize, JobResult>) -> Result<()> {
    let tmp = path.with_extension("jsonl.tmp");
    let mut text = String::new();
    for r in results.values() {
        text.push_str(&serde_json::to_string(r)?);
        text.push('\n');
    }
    std::fs::write(&tmp, text).with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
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
    std::fs::write(
        dir.join("summary.json"),
        format!("{}\n", serde_json::to_string_pretty(&cells)?),
    )
    .with_context(|| format!("cannot write {}", dir.join("summary.json").display()))?;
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
    std::fs::write(dir.join("summary.csv"), csv)
        .with_context(|| format!("cannot write {}", dir.join("summary.csv").display()))?;
    Ok(cells)
}

/// Check or write `plan.json`: a directory belongs to one sweep.
fn ensure_plan(dir: &Path, plan: &SweepPlan) -> Result<()> {
    let path = dir.join("plan.json");
    let text = format!("{}\n", serde_json::to_string_pretty(plan)?);
    if path.exists() {
        let old = std::fs::read_to_string(&path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        if old != text {
            bail!(
                "{} holds another sweep: use another --out, or delete it to start over",
                path.display()
            );
        }
    } else {
        std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}

/// Run a planned sweep (or a shard of it) into `dir`, resuming what is there.
pub fn run(
    plan: &SweepPlan,
    dir: &Path,
    shard: Option<(usize, usize)>,
    threads: Option<usize>,
) -> Result<Vec<CellSummary>> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    ensure_plan(dir, plan)?;
    let path = dir.join(results_name(shard));
    let mut done = BTreeMap::new();
    collect(&mut done, read_results(&path)?, &path)?;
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
    let sink = Mutex::new((file, Vec::<JobResult>::new(), Vec::<String>::new()));
    let bar = ProgressBar::new(pending.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} runs, {elapsed} elapsed, ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    sweep::run_jobs(plan, &pending, threads, |result| {
        if let Ok(mut guard) = sink.lock() {
            let (file, results, errors) = &mut *guard;
            match result {
                Ok(r) => {
                    if let Ok(line) = serde_json::to_string(&r) {
                        // One line per job, flushed at once: a stopped sweep keeps it.
                        let _ = writeln!(file, "{line}").and_then(|()| file.flush());
                    }
                    results.push(r);
                }
                Err((job, e)) => errors.push(format!("job {job}: {e}")),
            }
        }
        bar.inc(1);
    })
    .map_err(|e| anyhow::anyhow!("thread pool: {e}"))?;
    bar.finish_and_clear();
    let (_, results, errors) = sink
        .into_inner()
        .map_err(|_| anyhow::anyhow!("a worker panicked"))?;
    if !errors.is_empty() {
        bail!("{} runs failed; first: {}", errors.len(), errors[0]);
    }
    collect(&mut done, results, &path)?;
    write_sorted(&path, &done)?;
    write_summary(dir, plan, &done)
}

/// Merge the results of shard directories into `out`: the files one process would write.
/// Returns the plan and the cells' summaries.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<(SweepPlan, Vec<CellSummary>)> {
    let mut plan: Option<(SweepPlan, PathBuf)> = None;
    let mut all = BTreeMap::new();
    for dir in dirs {
        let plan_path = dir.join("plan.json");
        let text = std::fs::read_to_string(&plan_path)
            .with_context(|| format!("cannot read {}", plan_path.display()))?;
        let p: SweepPlan =
            serde_json::from_str(&text).with_context(|| format!("{}", plan_path.display()))?;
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
        for path in names {
            let results = read_results(&path)?;
            collect(&mut all, results, &path)?;
        }
    }
    let Some((plan, _)) = plan else {
        bail!("nothing to merge: give the shard directories");
    };
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    ensure_plan(out, &plan)?;
    let missing = plan.jobs() - all.len();
    if missing > 0 {
        eprintln!(
            "warning: {missing} of {} jobs have no result yet",
            plan.jobs()
        );
    }
    write_sorted(&out.join(results_name(None)), &all)?;
    let cells = write_summary(out, &plan, &all)?;
    Ok((plan, cells))
}

/// Print one line per cell.
fn print_cells(cells: &[CellSummary]) {
    for c in cells {
        let values: Vec<String> = c.values.iter().map(|(p, v)| format!("{p}={v}")).collect();
        println!(
            "cell {:3} {:40} XTE RMS {} cm, max-min {} cm ({} seeds)",
            c.cell,
            values.join(" "),
            cm_ci(&c.xte_rms),
            cm_ci(&c.xte_max_min),
            c.seeds.len()
        );
    }
}

/// Run `paddysim sweep FILE`: plan it, run it (or one shard), draw its figures.
pub fn run_file(
    file: &Path,
    out: &Path,
    shard: Option<&str>,
    threads: Option<usize>,
    figures: bool,
) -> Result<()> {
    let shard = shard.map(parse_shard).transpose()?;
    let text = std::fs::read_to_string(file)
        .with_context(|| format!("cannot read sweep file {}", file.display()))?;
    let de = &mut serde_json::Deserializer::from_str(&text);
    let sweep_file: sweep::SweepFile = serde_path_to_error::deserialize(de).map_err(|e| {
        anyhow::anyhow!("sweep file {}: {}: {}", file.display(), e.path(), e.inner())
    })?;
    let base_dir = file.parent().unwrap_or(Path::new("."));
    let plan = sweep::plan(&sweep_file, base_dir)
        .with_context(|| format!("sweep file {}", file.display()))?;
    let started = std::time::Instant::now();
    let cells = run(&plan, out, shard, threads)?;
    if figures && shard.is_none() {
        let title = format!("sweep of {}", sweep_file.base);
        super::figures::sweep_figures(out, &title, &cells)?;
        super::report::run(out)?;
    }
    eprintln!(
        "{:.1} s of wall time; results in {}",
        started.elapsed().as_secs_f64(),
        out.display()
    );
    print_cells(&cells);
    Ok(())
}

/// Run `paddysim merge DIR... --out DIR`, with the figures.
pub fn merge_dirs(dirs: &[PathBuf], out: &Path, figures: bool) -> Result<()> {
    let (plan, cells) = merge(dirs, out)?;
    if figures {
        let name = plan
            .base
            .get("name")
            .and_then(|v| v.as_str())
            .unwrap_or("sweep");
        super::figures::sweep_figures(out, &format!("sweep of {name}"), &cells)?;
        super::report::run(out)?;
    }
    eprintln!("merged {} directories into {}", dirs.len(), out.display());
    print_cells(&cells);
    Ok(())
}
