//! The tracking-regression gate behind `paddysim check`: a fixed suite of scenarios and
//! seeds, its metrics per scenario, their comparison with a committed baseline under the
//! baseline's tolerances, and a digest of every run.
//!
//! Runs are deterministic, so the digests say whether anything changed at all; the
//! tolerances say whether a change made tracking worse. Every metric is "lower is better".

use crate::world::run::{run, RunError};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;

/// One scenario of the suite: a built-in with fields set, run over seeds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SuiteEntry {
    /// Its name in the baseline and the table.
    pub label: &'static str,
    /// The built-in scenario.
    pub base: &'static str,
    /// Fields set on it (path, value).
    pub set: &'static [(&'static str, f64)],
    /// Seeds.
    pub seeds: &'static [u64],
}

const fn entry(label: &'static str, base: &'static str, seeds: &'static [u64]) -> SuiteEntry {
    SuiteEntry {
        label,
        base,
        set: &[],
        seeds,
    }
}

/// The suite: the paper's rows at its three speeds, the paper's machine (its controller on
/// the calibrated machine, where Table 1 runs), a row started 30 cm off its line (the time
/// to acquire it), the go-turn-back test and a whole field with a hidden ditch, a slope
/// and U-turns. About 3,900 s simulated: a few seconds on 2 cores.
pub const SUITE: &[SuiteEntry] = &[
    entry("paper-row-0.3", "paper-row-0.3", &[1, 2, 3, 4, 5, 6]),
    entry("paper-row-0.7", "paper-row-0.7", &[1, 2, 3, 4, 5, 6]),
    entry("paper-row-1.2", "paper-row-1.2", &[1, 2, 3, 4, 5, 6]),
    entry(
        "paper-machine-0.7",
        "paper-machine-0.7",
        &[1, 2, 3, 4, 5, 6],
    ),
    SuiteEntry {
        label: "row-0.7-off-30cm",
        base: "paper-row-0.7",
        set: &[("run.start.offset_m", 0.3)],
        seeds: &[1, 2, 3, 4],
    },
    entry("go-turn-back", "go-turn-back", &[1, 2, 3, 4]),
    entry("paddy-field", "paddy-field", &[1, 2, 3, 4]),
];

/// The baseline file's format tag.
pub const FORMAT: &str = "paddysim-gate-v1";

/// How much worse than the baseline a metric may get: by `abs` in its unit or by `rel` of
/// the baseline's value, whichever allows more.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tolerance {
    /// Absolute allowance, in the metric's unit.
    pub abs: f64,
    /// Relative allowance, a fraction of the baseline's value.
    pub rel: f64,
}

/// The metrics the gate compares, with their default tolerances. Offsets in metres,
/// times in seconds, shares (`_pct`) in percent, the rest counts.
pub fn default_tolerances() -> BTreeMap<String, Tolerance> {
    let t = |abs, rel| Tolerance { abs, rel };
    [
        // Mean over the seeds of each run's value.
        ("xte_rms_m", t(0.002, 0.05)),
        ("xte_max_min_m", t(0.005, 0.10)),
        ("true_rms_m", t(0.002, 0.05)),
        ("true_max_min_m", t(0.005, 0.10)),
        // Longest time to come within the stationary band after a row's start, over the
        // rows that did: the time to acquire the line.
        ("settle_max_s", t(1.0, 0.25)),
        // After settling, per run its worst row (mean over the seeds): the share of the
        // distance beyond the band and the largest |true offset|; and the longest stretch
        // beyond the band over every row and seed. A row that comes in once and then
        // zigzags passes `settle_max_s` but not these.
        ("outside_after_settle_pct", t(2.0, 0.25)),
        ("max_after_settle_m", t(0.005, 0.10)),
        ("longest_outside_after_settle_m", t(0.5, 0.25)),
        // Longest U-turn, from its start to row following on the next pass.
        ("turn_max_s", t(2.0, 0.10)),
        // The ISO 12188-2-style report (mean over the seeds of each run's value): the
        // representative point's mean and 95th percentile |true XTE| (path interpolation),
        // the 95th percentile |GPS XTE|, and the worst |spacing − planned| between adjacent
        // passes (0 in a run of one row).
        ("iso_true_mean_m", t(0.002, 0.05)),
        ("iso_true_p95_m", t(0.005, 0.10)),
        ("iso_gps_p95_m", t(0.005, 0.10)),
        ("pass_spacing_worst_m", t(0.01, 0.10)),
        // Counts over the seeds: none may appear that the baseline does not have.
        ("rows_unsettled", t(0.0, 0.0)),
        ("turns_failed", t(0.0, 0.0)),
        ("runs_unfinished", t(0.0, 0.0)),
        // What the machine planted (mean over the seeds): the seedlings' offset RMS from
        // their ropes (the paper's Fig. 6(b)–(c)); and per run the largest deviation of
        // the neighbouring rows of adjacent passes from their planned distance (0 for a
        // field of one pass), the overlap or gap a farmer sees (Fig. 6(d)–(e)).
        ("seedling_rms_m", t(0.002, 0.05)),
        ("neighbour_rows_max_dev_m", t(0.01, 0.10)),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect()
}

/// One scenario's entry in the baseline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioResult {
    /// Built-in scenario name.
    pub scenario: String,
    /// The seeds it ran.
    pub seeds: Vec<u64>,
    /// Metric name → value over the seeds.
    pub metrics: BTreeMap<String, f64>,
    /// Seed → digest of that run's log and summary.
    pub digests: BTreeMap<String, String>,
}

/// A baseline file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Baseline {
    /// Always [`FORMAT`].
    pub format: String,
    /// Metric name → tolerance.
    pub tolerances: BTreeMap<String, Tolerance>,
    /// One entry per scenario of the suite.
    pub scenarios: Vec<ScenarioResult>,
}

/// Why the suite could not run or a baseline could not be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GateError {
    /// A scenario of the suite, or an override, failed.
    #[error("{scenario} seed {seed}: {message}")]
    Run {
        /// Scenario.
        scenario: String,
        /// Seed.
        seed: u64,
        /// The error.
        message: String,
    },
    /// An override `PATH=VALUE` is malformed or names no field.
    #[error("--set {0}")]
    Set(String),
    /// The baseline is not one this suite can be compared with.
    #[error("baseline: {0}")]
    Baseline(String),
}

/// The scenario of a suite entry, with the user's overrides `set` applied after the
/// entry's own.
pub fn entry_scenario(
    e: &SuiteEntry,
    set: &[(String, Value)],
) -> Result<scenarios::Scenario, GateError> {
    let mut all: Vec<(String, Value)> = e
        .set
        .iter()
        .map(|(p, v)| (p.to_string(), Value::from(*v)))
        .collect();
    all.extend(set.iter().cloned());
    let mut s = scenario_with(e.base, &all)?;
    s.name = e.label.to_string();
    Ok(s)
}

/// A built-in scenario with the overrides `set` (`path`, JSON value) applied.
pub fn scenario_with(
    name: &str,
    set: &[(String, Value)],
) -> Result<scenarios::Scenario, GateError> {
    let run_err = |message: String| GateError::Run {
        scenario: name.to_string(),
        seed: 0,
        message,
    };
    let base = scenarios::builtin::get(name)
        .ok_or_else(|| run_err("no such built-in scenario".into()))?
        .map_err(|e| run_err(e.to_string()))?;
    if set.is_empty() {
        return Ok(base);
    }
    let doc = serde_json::to_value(&base).map_err(|e| run_err(e.to_string()))?;
    crate::lab::sweep::scenario_with_values(&doc, set).map_err(|e| {
        // Name an override by what was given (`PATH=VALUE`), anything else by its error.
        let what = match set.iter().find(|(p, _)| *p == e.path) {
            Some((p, v)) => format!("{p}={v}: {}", e.message),
            None => e.to_string(),
        };
        GateError::Set(format!("{name}: {what}"))
    })
}

/// One run of the suite: its summary and digest.
#[derive(Debug, Clone, PartialEq)]
pub struct SuiteRun {
    /// Scenario.
    pub scenario: String,
    /// Seed.
    pub seed: u64,
    /// The run's summary.
    pub summary: crate::world::run::Summary,
    /// SHA-256 (first 16 hex digits) of the log CSV and the summary JSON.
    pub digest: String,
}

/// Run one (scenario, seed) of the suite.
pub fn run_one(s: &scenarios::Scenario, seed: u64) -> Result<SuiteRun, RunError> {
    let out = run(s, seed, true)?;
    let mut hash = Sha256::new();
    hash.update(crate::world::log::ticks_csv(
        out.ticks.as_deref().unwrap_or_default(),
    ));
    hash.update(serde_json::to_string(&out.summary).unwrap_or_default());
    let digest: String = hash.finalize().iter().map(|b| format!("{b:02x}")).collect();
    Ok(SuiteRun {
        scenario: s.name.clone(),
        seed,
        summary: out.summary,
        digest,
    })
}

/// The largest value of `f` over a run's rows (0 without a row).
fn worst_row(r: &SuiteRun, f: impl Fn(&crate::world::events::RowStat) -> f64) -> f64 {
    r.summary.events.rows.iter().map(f).fold(0.0, f64::max)
}

/// The largest deviation of the neighbouring rows of adjacent passes from their planned
/// distance in a run, m (0 without two passes planted side by side).
fn neighbour_rows_max_dev_m(p: &crate::world::planting::PlantingSummary) -> f64 {
    p.neighbour_rows.map_or(0.0, |g| {
        (g.max_m - p.neighbour_rows_planned_m)
            .abs()
            .max((g.min_m - p.neighbour_rows_planned_m).abs())
    })
}

/// The gate's metrics of one scenario's runs.
pub fn metrics(runs: &[&SuiteRun]) -> BTreeMap<String, f64> {
    let n = runs.len().max(1) as f64;
    // A metric that a run could not give (no samples: every fix lost, a machine that
    // never reached its row) is infinitely bad, so the gate fails rather than reading
    // it as 0, a perfect score.
    let mean = |f: &dyn Fn(&SuiteRun) -> Option<f64>| {
        runs.iter()
            .map(|r| f(r).unwrap_or(f64::INFINITY))
            .sum::<f64>()
            / n
    };
    let count = |f: &dyn Fn(&SuiteRun) -> usize| runs.iter().map(|r| f(r)).sum::<usize>() as f64;
    let settle_max_s = runs
        .iter()
        .flat_map(|r| r.summary.events.rows.iter().filter_map(|row| row.settle_s))
        .fold(0.0, f64::max);
    [
        ("xte_rms_m", mean(&|r| r.summary.metrics.xte_gps.rms_m)),
        (
            "xte_max_min_m",
            mean(&|r| r.summary.metrics.xte_gps.max_min_m),
        ),
        ("true_rms_m", mean(&|r| r.summary.metrics.true_offset.rms_m)),
        (
            "true_max_min_m",
            mean(&|r| r.summary.metrics.true_offset.max_min_m),
        ),
        ("settle_max_s", settle_max_s),
        (
            "iso_true_mean_m",
            mean(&|r| r.summary.iso_12188.true_xte.mean_m),
        ),
        (
            "iso_true_p95_m",
            mean(&|r| r.summary.iso_12188.true_xte.p95_m),
        ),
        (
            "iso_gps_p95_m",
            mean(&|r| r.summary.iso_12188.gps_xte.p95_m),
        ),
        (
            "pass_spacing_worst_m",
            mean(&|r| {
                let p = &r.summary.iso_12188.pass_to_pass;
                Some(
                    p.min_m
                        .zip(p.max_m)
                        .map_or(0.0, |(lo, hi)| lo.abs().max(hi.abs())),
                )
            }),
        ),
        (
            "outside_after_settle_pct",
            mean(&|r| Some(100.0 * worst_row(r, |row| row.outside_share_after_settle))),
        ),
        (
            "max_after_settle_m",
            mean(&|r| Some(worst_row(r, |row| row.max_abs_after_settle_m))),
        ),
        (
            "longest_outside_after_settle_m",
            runs.iter()
                .map(|r| worst_row(r, |row| row.longest_outside_after_settle_m))
                .fold(0.0, f64::max),
        ),
        (
            "turn_max_s",
            runs.iter()
                .flat_map(|r| r.summary.events.turns.iter().filter_map(|t| t.duration_s))
                .fold(0.0, f64::max),
        ),
        (
            "rows_unsettled",
            count(&|r| {
                r.summary
                    .events
                    .rows
                    .iter()
                    .filter(|row| row.settle_s.is_none())
                    .count()
            }),
        ),
        (
            "turns_failed",
            count(&|r| r.summary.events.turns.len() - r.summary.events.turns_succeeded()),
        ),
        (
            "runs_unfinished",
            count(&|r| usize::from(!r.summary.finished)),
        ),
        ("seedling_rms_m", mean(&|r| r.summary.planting.offset_rms_m)),
        (
            "neighbour_rows_max_dev_m",
            mean(&|r| Some(neighbour_rows_max_dev_m(&r.summary.planting))),
        ),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect()
}

/// The suite's runs, grouped into baseline entries in suite order.
pub fn results(runs: &[SuiteRun]) -> Vec<ScenarioResult> {
    SUITE
        .iter()
        .map(|e| {
            let mine: Vec<&SuiteRun> = runs.iter().filter(|r| r.scenario == e.label).collect();
            ScenarioResult {
                scenario: e.label.to_string(),
                seeds: e.seeds.to_vec(),
                metrics: metrics(&mine),
                digests: mine
                    .iter()
                    .map(|r| (r.seed.to_string(), r.digest.clone()))
                    .collect(),
            }
        })
        .collect()
}

/// The verdict on one metric.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Within tolerance.
    Ok,
    /// Better than the baseline by more than the tolerance: worth an `--update`.
    Better,
    /// Worse than the baseline by more than the tolerance: the gate fails.
    Worse,
}

/// One line of the comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// Scenario.
    pub scenario: String,
    /// Metric.
    pub metric: String,
    /// The baseline's value.
    pub before: f64,
    /// This run's value.
    pub after: f64,
    /// The largest value that passes.
    pub limit: f64,
    /// The verdict.
    pub verdict: Verdict,
}

/// A digest that differs from the baseline's.
#[derive(Debug, Clone, PartialEq)]
pub struct DigestChange {
    /// Scenario.
    pub scenario: String,
    /// Seed.
    pub seed: String,
    /// The baseline's digest.
    pub before: String,
    /// This run's digest.
    pub after: String,
}

/// Everything the gate found.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// Every metric of every scenario.
    pub comparisons: Vec<Comparison>,
    /// The runs whose digest changed.
    pub digest_changes: Vec<DigestChange>,
}

impl Report {
    /// Some metric is worse than its tolerance allows.
    pub fn worse(&self) -> bool {
        self.comparisons.iter().any(|c| c.verdict == Verdict::Worse)
    }
}

/// Compare this run's results with a baseline.
pub fn compare(baseline: &Baseline, now: &[ScenarioResult]) -> Result<Report, GateError> {
    if baseline.format != FORMAT {
        return Err(GateError::Baseline(format!(
            "format = {:?}: expected {FORMAT:?}",
            baseline.format
        )));
    }
    for (name, tol) in &baseline.tolerances {
        if !(tol.abs.is_finite() && tol.abs >= 0.0 && tol.rel.is_finite() && tol.rel >= 0.0) {
            return Err(GateError::Baseline(format!(
                "tolerances.{name} = {{abs: {}, rel: {}}}: both must be finite and >= 0",
                tol.abs, tol.rel
            )));
        }
    }
    let mut comparisons = Vec::new();
    let mut digest_changes = Vec::new();
    for result in now {
        let Some(old) = baseline
            .scenarios
            .iter()
            .find(|b| b.scenario == result.scenario)
        else {
            return Err(GateError::Baseline(format!(
                "no entry for scenario {:?}: rewrite it with --update",
                result.scenario
            )));
        };
        if old.seeds != result.seeds {
            return Err(GateError::Baseline(format!(
                "{}: seeds {:?}, the suite runs {:?}: rewrite it with --update",
                result.scenario, old.seeds, result.seeds
            )));
        }
        for (metric, &after) in &result.metrics {
            let Some(&before) = old.metrics.get(metric) else {
                return Err(GateError::Baseline(format!(
                    "{}: no value of {metric}: rewrite it with --update",
                    result.scenario
                )));
            };
            let tol = baseline
                .tolerances
                .get(metric)
                .copied()
                .ok_or_else(|| GateError::Baseline(format!("tolerances: none for {metric}")))?;
            let allowance = tol.abs.max(tol.rel * before.abs());
            let limit = before + allowance;
            let verdict = if after > limit {
                Verdict::Worse
            } else if after < before - allowance {
                Verdict::Better
            } else {
                Verdict::Ok
            };
            comparisons.push(Comparison {
                scenario: result.scenario.clone(),
                metric: metric.clone(),
                before,
                after,
                limit,
                verdict,
            });
        }
        for (seed, after) in &result.digests {
            let before = old.digests.get(seed).cloned().unwrap_or_default();
            if &before != after {
                digest_changes.push(DigestChange {
                    scenario: result.scenario.clone(),
                    seed: seed.clone(),
                    before,
                    after: after.clone(),
                });
            }
        }
    }
    Ok(Report {
        comparisons,
        digest_changes,
    })
}

/// The suite's runs: each (scenario, seed) pair, `set` applied to each scenario.
pub fn suite_jobs(set: &[(String, Value)]) -> Result<Vec<(scenarios::Scenario, u64)>, GateError> {
    let mut jobs = Vec::new();
    for e in SUITE {
        let s = entry_scenario(e, set)?;
        for &seed in e.seeds {
            jobs.push((s.clone(), seed));
        }
    }
    Ok(jobs)
}

/// Run `jobs` ([`suite_jobs`]) in parallel on `threads` workers (all cores when `None`);
/// results in the jobs' order. `on_done` is called as each run finishes (a progress bar).
pub fn run_suite(
    jobs: &[(scenarios::Scenario, u64)],
    threads: Option<usize>,
    on_done: &(dyn Fn() + Sync),
) -> Result<Vec<SuiteRun>, String> {
    use rayon::prelude::*;
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        builder = builder.num_threads(n.max(1));
    }
    let pool = builder.build().map_err(|e| format!("thread pool: {e}"))?;
    let errors = std::sync::Mutex::new(Vec::new());
    let runs: Vec<Option<SuiteRun>> = pool.install(|| {
        jobs.par_iter()
            .map(|(s, seed)| {
                let r = run_one(s, *seed);
                on_done();
                r.map_err(|e| {
                    if let Ok(mut errs) = errors.lock() {
                        errs.push(format!("{} seed {seed}: {e}", s.name));
                    }
                })
                .ok()
            })
            .collect()
    });
    let errors = errors.into_inner().unwrap_or_default();
    if let Some(first) = errors.first() {
        return Err(format!(
            "{} runs of the suite failed; first: {first}",
            errors.len()
        ));
    }
    Ok(runs.into_iter().flatten().collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn result(name: &str, xte: f64, turns_failed: f64) -> ScenarioResult {
        ScenarioResult {
            scenario: name.into(),
            seeds: vec![1, 2],
            metrics: [
                ("xte_rms_m".to_string(), xte),
                ("turns_failed".to_string(), turns_failed),
            ]
            .into_iter()
            .collect(),
            digests: [("1".to_string(), "aa".to_string())].into_iter().collect(),
        }
    }

    /// Caught: digests were 16 hex digits where the README promises SHA-256.
    #[test]
    fn a_runs_digest_is_the_full_sha256() {
        let mut s = scenarios::builtin::get("paper-row-0.7").unwrap().unwrap();
        s.run.duration_s = 1.0;
        let r = run_one(&s, 1).unwrap();
        assert_eq!(r.digest.len(), 64, "{}", r.digest);
        assert!(r.digest.chars().all(|c| c.is_ascii_hexdigit()));
    }

    /// Caught: a run without samples reported `rms_m: 0.0`, a perfect score for the gate.
    #[test]
    fn a_run_without_samples_is_infinitely_bad_for_the_gate() {
        let mut s = scenarios::builtin::get("paper-row-0.7").unwrap().unwrap();
        s.run.duration_s = 1.0;
        let mut r = run_one(&s, 1).unwrap();
        r.summary.metrics.xte_gps = crate::world::metrics::Accumulator::default().stat();
        r.summary.iso_12188.true_xte = crate::world::iso::AbsStat::default();
        let m = metrics(&[&r]);
        assert_eq!(m["xte_rms_m"], f64::INFINITY);
        assert_eq!(m["iso_true_p95_m"], f64::INFINITY);
        assert_eq!(m["pass_spacing_worst_m"], 0.0, "one row: no pass to pass");
        // The worst of a field run's spacing errors is the larger of overlap and gap.
        r.summary.iso_12188.pass_to_pass.min_m = Some(-0.03);
        r.summary.iso_12188.pass_to_pass.max_m = Some(0.02);
        assert_eq!(metrics(&[&r])["pass_spacing_worst_m"], 0.03);
    }

    fn baseline() -> Baseline {
        Baseline {
            format: FORMAT.into(),
            tolerances: default_tolerances(),
            scenarios: vec![result("a", 0.040, 0.0)],
        }
    }

    #[test]
    fn a_metric_worse_than_its_tolerance_fails() {
        // xte_rms_m: abs 2 mm or 5 %: at 4 cm the limit is 4.2 cm.
        let r = compare(&baseline(), &[result("a", 0.0419, 0.0)]).unwrap();
        assert!(!r.worse());
        let c = &r
            .comparisons
            .iter()
            .find(|c| c.metric == "xte_rms_m")
            .unwrap();
        assert!((c.limit - 0.042).abs() < 1e-12);
        let r = compare(&baseline(), &[result("a", 0.0421, 0.0)]).unwrap();
        assert!(r.worse());
        let r = compare(&baseline(), &[result("a", 0.030, 0.0)]).unwrap();
        assert!(!r.worse());
        assert!(r.comparisons.iter().any(|c| c.verdict == Verdict::Better));
        // One failed turn more than the baseline fails, whatever the offsets.
        let r = compare(&baseline(), &[result("a", 0.030, 1.0)]).unwrap();
        assert!(r.worse());
    }

    #[test]
    fn digests_are_compared_and_reported() {
        let mut now = result("a", 0.040, 0.0);
        assert!(compare(&baseline(), &[now.clone()])
            .unwrap()
            .digest_changes
            .is_empty());
        now.digests.insert("1".into(), "bb".into());
        let r = compare(&baseline(), &[now]).unwrap();
        assert_eq!(r.digest_changes.len(), 1);
        assert_eq!(r.digest_changes[0].before, "aa");
        assert!(!r.worse());
    }

    #[test]
    fn a_baseline_that_does_not_fit_says_why() {
        let mut b = baseline();
        b.format = "v0".into();
        let e = compare(&b, &[result("a", 0.04, 0.0)])
            .unwrap_err()
            .to_string();
        assert!(e.contains("format") && e.contains("v0"), "{e}");
        let e = compare(&baseline(), &[result("b", 0.04, 0.0)])
            .unwrap_err()
            .to_string();
        assert!(e.contains("\"b\"") && e.contains("--update"), "{e}");
        let mut b = baseline();
        b.tolerances.insert(
            "xte_rms_m".into(),
            Tolerance {
                abs: f64::NAN,
                rel: 0.0,
            },
        );
        let e = compare(&b, &[result("a", 0.04, 0.0)])
            .unwrap_err()
            .to_string();
        assert!(e.contains("tolerances.xte_rms_m"), "{e}");
    }

    #[test]
    fn overrides_name_the_bad_path() {
        let set = vec![("controller.guidance.kpp".to_string(), Value::from(0.1))];
        let e = scenario_with("paper-row-0.7", &set)
            .unwrap_err()
            .to_string();
        assert!(e.contains("kpp"), "{e}");
        let set = vec![("controller.guidance.kp".to_string(), Value::from(-1.0))];
        let e = scenario_with("paper-row-0.7", &set)
            .unwrap_err()
            .to_string();
        assert!(e.contains("kp") && e.contains("-1"), "{e}");
        let set = vec![("controller.guidance.kp".to_string(), Value::from(0.3))];
        let s = scenario_with("paper-row-0.7", &set).unwrap();
        assert_eq!(s.controller.guidance.kp, 0.3);
    }
}
