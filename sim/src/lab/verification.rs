//! A tuned gain schedule's verification on held-out seeds ([`verify`]), as `paddysim
//! tune` writes it to `verification.json` and the report page reads it back, and the
//! figure's data made from it. Here rather than in the binary's tuner so that the report
//! needs only the library (the tuner writes the page, the page does not call the tuner).

use crate::lab::sweep::{self, SeedStat};
use crate::lab::tune::{self, Objective, TuneFile};
use crate::world::run::Summary;
use controller::schedule::GainSchedule;
use reports::figures::compare::{Comparison, MeanCi, Panel, Series};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::sync::Mutex;

/// A candidate (field path, value pairs) and its objective.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Scored {
    /// The candidate's values by field path.
    pub values: Vec<(String, Value)>,
    /// Its objective over the search's seeds.
    pub objective: Objective,
}

/// One configuration's figures on the held-out seeds.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Verified {
    /// XTE RMS over the seeds.
    pub xte_rms: SeedStat,
    /// True-offset RMS over the seeds.
    pub true_rms: SeedStat,
    /// True-offset max−min over the seeds.
    pub true_max_min: SeedStat,
    /// The tuner's objective on these seeds.
    pub objective: Objective,
}

/// One target's verification: its own gains against the tuned schedule.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct VerifiedTarget {
    /// The target's label.
    pub label: String,
    /// The soil it was tuned on.
    pub soil: String,
    /// Its speed, m/s.
    pub speed_mps: f64,
    /// The target's own (for the built-ins, the paper's) gains.
    pub own_gains: Verified,
    /// The tuned schedule.
    pub schedule: Verified,
    /// Distinct runs the search needed.
    pub search_runs: usize,
    /// The optional full grid, for comparison.
    pub grid: Option<GridResult>,
}

/// The full grid's best point, beside the search's.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct GridResult {
    /// Levels per parameter.
    pub levels: u32,
    /// Runs the grid took.
    pub runs: usize,
    /// Its best point.
    pub best: Scored,
    /// The search's best objective on the same seeds, m.
    pub search_best_objective_m: Option<f64>,
}

/// A target's base scenario (`base`, as JSON) on the tune file's held-out seeds, driven by
/// `schedule` or, with `None`, by its own gains.
pub fn verify(
    file: &TuneFile,
    base: &Value,
    schedule: Option<&GainSchedule>,
    threads: Option<usize>,
) -> Result<Verified, String> {
    let mut doc = base.clone();
    if let Some(s) = schedule {
        doc["controller"]["guidance"]["schedule"] =
            serde_json::to_value(s).map_err(|e| e.to_string())?;
    }
    let plan = tune::plan_of(
        &doc,
        &[Vec::new()],
        file.holdout.seeds,
        file.holdout.first_seed,
    );
    let jobs: Vec<usize> = (0..plan.jobs()).collect();
    let done = Mutex::new(Vec::new());
    sweep::run_jobs(&plan, &jobs, threads, |r| {
        if let Ok(mut d) = done.lock() {
            d.push(r);
        }
    })
    .map_err(|e| format!("thread pool: {e}"))?;
    let mut results = Vec::new();
    for r in done
        .into_inner()
        .map_err(|_| "a worker panicked".to_string())?
    {
        results.push(r.map_err(|(j, e)| format!("verification job {j}: {e}"))?);
    }
    results.sort_by_key(|r| r.job);
    let s: Vec<&Summary> = results.iter().map(|r| &r.summary).collect();
    let stat = |f: &dyn Fn(&Summary) -> Option<f64>| {
        SeedStat::of_present(&s.iter().map(|x| f(x)).collect::<Vec<_>>())
    };
    Ok(Verified {
        xte_rms: stat(&|x| x.metrics.xte_gps.rms_m),
        true_rms: stat(&|x| x.metrics.true_offset.rms_m),
        true_max_min: stat(&|x| x.metrics.true_offset.max_min_m),
        objective: file.objective_of(&s),
    })
}

/// The verification figure's data.
pub fn comparison_figure(rows: &[VerifiedTarget]) -> Comparison {
    let mc = |v: &Verified, s: &SeedStat| {
        Some(MeanCi {
            mean: s.mean_m? * 100.0,
            // One held-out seed gives no interval: the mean is drawn without a bar.
            ci95: s.ci95_m.unwrap_or(0.0) * 100.0,
            note: Some(format!(
                "off {}/{}",
                v.objective.off_track_runs, v.objective.runs
            )),
        })
    };
    let panel = |label: &str, pick: &dyn Fn(&Verified) -> SeedStat| Panel {
        y_label: label.to_string(),
        series: vec![
            Series {
                label: "own (paper's) gains".into(),
                values: rows
                    .iter()
                    .map(|r| mc(&r.own_gains, &pick(&r.own_gains)))
                    .collect(),
            },
            Series {
                label: "tuned schedule".into(),
                values: rows
                    .iter()
                    .map(|r| mc(&r.schedule, &pick(&r.schedule)))
                    .collect(),
            },
        ],
        band: Vec::new(),
    };
    Comparison {
        title: "Tuned gain schedule against the paper's gains, held-out seeds (mean ± 95 % CI; off: runs off the track)"
            .into(),
        x_label: "target (speed, m/s)".into(),
        groups: rows.iter().map(|r| r.label.clone()).collect(),
        panels: vec![
            panel("XTE RMS (cm)", &|v| v.xte_rms),
            panel("true offset RMS (cm)", &|v| v.true_rms),
        ],
    }
}
