//! `paddysim check`: run the gate's suite, compare with the baseline file, print a
//! before/after table and the digests; `--update` rewrites the baseline.

use super::progress::Progress;
use anyhow::{bail, Context, Result};
use sim::lab::gate::{self, Baseline, Report, Verdict};
use std::path::Path;

/// What `check` was asked to do.
pub struct CheckArgs<'a> {
    /// The baseline file.
    pub baseline: &'a Path,
    /// Rewrite the baseline instead of comparing.
    pub update: bool,
    /// Fail on any digest change too.
    pub strict: bool,
    /// Overrides `PATH=VALUE` applied to every scenario of the suite.
    pub set: &'a [String],
    /// Worker threads (all cores when `None`).
    pub threads: Option<usize>,
}

fn read_baseline(path: &Path) -> Result<Baseline> {
    let text = std::fs::read_to_string(path).with_context(|| {
        format!(
            "cannot read the baseline {} (make one with `paddysim check --update --baseline {}`)",
            path.display(),
            path.display()
        )
    })?;
    scenarios::json::from_str(&text)
        .map_err(|e| anyhow::anyhow!("baseline {}: {e}", path.display()))
}

/// A value as the table prints it: offsets in cm, times in s, shares in %, counts as
/// integers.
fn shown(metric: &str, v: f64) -> String {
    if metric.ends_with("_m") {
        format!("{:.2} cm", v * 100.0)
    } else if metric.ends_with("_s") {
        format!("{v:.1} s")
    } else if metric.ends_with("_pct") {
        format!("{v:.1} %")
    } else {
        format!("{v:.0}")
    }
}

fn print_report(report: &Report, strict: bool) {
    println!(
        "{:16} {:16} {:>11} {:>11} {:>11}  verdict",
        "scenario", "metric", "baseline", "now", "limit"
    );
    for c in &report.comparisons {
        let verdict = match c.verdict {
            Verdict::Ok => "ok",
            Verdict::Better => "better (consider --update)",
            Verdict::Worse => "WORSE",
        };
        println!(
            "{:16} {:16} {:>11} {:>11} {:>11}  {verdict}",
            c.scenario,
            c.metric,
            shown(&c.metric, c.before),
            shown(&c.metric, c.after),
            shown(&c.metric, c.limit)
        );
    }
    if report.digest_changes.is_empty() {
        println!("digests: all runs identical to the baseline");
    } else {
        println!(
            "digests: {} runs behave differently from the baseline{}",
            report.digest_changes.len(),
            if strict { " (--strict: fails)" } else { "" }
        );
        for d in &report.digest_changes {
            println!(
                "  {:16} seed {:3} {} -> {}",
                d.scenario, d.seed, d.before, d.after
            );
        }
    }
}

/// Run the gate: a regression (or, with `--strict`, a changed digest) is a failed verdict
/// ([`super::Failed`], exit 1); within tolerance, or the baseline rewritten, passes.
pub fn run(args: &CheckArgs<'_>) -> Result<()> {
    let set = super::scenario_input::parse_set(args.set)?;
    // Read the baseline first: a missing file fails before minutes of runs.
    let old = if args.update {
        None
    } else {
        Some(read_baseline(args.baseline)?)
    };
    let started = std::time::Instant::now();
    let jobs = gate::suite_jobs(&set)?;
    let bar = Progress::new("the gate's suite", jobs.len() as u64);
    let runs = gate::run_suite(&jobs, args.threads, &|| bar.inc());
    bar.finish();
    let runs = runs.map_err(anyhow::Error::msg)?;
    let sim_s: f64 = runs.iter().map(|r| r.summary.sim_time_s).sum();
    eprintln!(
        "{} runs, {:.0} s simulated in {:.1} s",
        runs.len(),
        sim_s,
        started.elapsed().as_secs_f64()
    );
    for r in &runs {
        println!("digest {:16} seed {:3} {}", r.scenario, r.seed, r.digest);
    }
    let now = gate::results(&runs);
    let Some(old) = old else {
        for r in &now {
            if let Some((metric, _)) = r.metrics.iter().find(|(_, v)| !v.is_finite()) {
                bail!(
                    "cannot write a baseline: {} has no {metric} (a run gave no samples)",
                    r.scenario
                );
            }
        }
        // The old baseline's tolerances are kept as its author set them; a metric the
        // gate has gained since gets its default, so the new baseline can be checked.
        let mut tolerances = gate::default_tolerances();
        if let Ok(b) = read_baseline(args.baseline) {
            tolerances.extend(b.tolerances);
        }
        let baseline = Baseline {
            format: gate::FORMAT.into(),
            tolerances,
            scenarios: now,
        };
        if let Some(dir) = args.baseline.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("cannot create {}", dir.display()))?;
        }
        // The baseline's directory records which build wrote it, and is no other
        // command's.
        let dir = args.baseline.parent().filter(|d| !d.as_os_str().is_empty());
        let dir = dir.unwrap_or(std::path::Path::new("."));
        super::provenance::check(dir, Some(super::provenance::Kind::Baseline))?;
        super::atomic::write_synced(
            args.baseline,
            format!("{}\n", serde_json::to_string_pretty(&baseline)?),
        )?;
        super::provenance::claim(dir, super::provenance::Kind::Baseline)?;
        eprintln!("baseline written to {}", args.baseline.display());
        return Ok(());
    };
    let report = gate::compare(&old, &now)?;
    print_report(&report, args.strict);
    let worse = report.worse();
    let changed = !report.digest_changes.is_empty();
    if worse {
        println!(
            "FAIL: tracking is worse than the baseline ({})",
            args.baseline.display()
        );
    } else if args.strict && changed {
        println!("FAIL: behaviour changed (--strict)");
    } else {
        println!("PASS");
    }
    if worse || (args.strict && changed) {
        return Err(super::Failed("the gate failed".into()).into());
    }
    Ok(())
}
