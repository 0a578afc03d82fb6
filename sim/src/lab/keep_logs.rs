//! Which runs of a sweep keep their run directory (log, summary, figures, page), so that a
//! run worth a look (the one that left its line) can be opened without guessing its seed.
//!
//! In a sweep file:
//! ```json
//! "keep_logs": {"jobs": [0, 17], "worst": 2}
//! ```
//! `jobs` are job numbers (`cell · seeds + k`); `worst` keeps that many more, those of
//! the largest true-offset RMS (a run without samples counts as the worst). The kept runs
//! are run again with their log after the sweep (runs are deterministic, so they are the
//! sweep's runs) into `DIR/runs/job-N`, exactly what `paddysim run --from-sweep DIR --job N`
//! writes. Keeping logs changes neither the plan nor the results.

use crate::lab::sweep::{JobResult, SweepError, SweepPlan};
use serde::{Deserialize, Serialize};

/// Most runs a sweep keeps: each is a run again and a megabyte or so of files.
pub const MAX_KEPT: usize = 1000;

/// The runs to keep.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct KeepLogs {
    /// These jobs.
    #[serde(default)]
    pub jobs: Vec<usize>,
    /// This many more: the jobs of the largest true-offset RMS.
    #[serde(default)]
    pub worst: u32,
}

impl KeepLogs {
    /// Nothing to keep.
    pub fn is_empty(&self) -> bool {
        self.jobs.is_empty() && self.worst == 0
    }

    /// Check the selection against `plan` before the sweep runs: every job exists, and not
    /// more than [`MAX_KEPT`] in all.
    pub fn check(&self, plan: &SweepPlan) -> Result<(), SweepError> {
        if let Some((i, j)) = self
            .jobs
            .iter()
            .enumerate()
            .find(|(_, j)| **j >= plan.jobs())
        {
            return Err(SweepError {
                path: format!("keep_logs.jobs[{i}]"),
                message: format!(
                    "{j}: the sweep has jobs 0 to {}",
                    plan.jobs().saturating_sub(1)
                ),
            });
        }
        if self.jobs.len() + self.worst as usize > MAX_KEPT {
            return Err(SweepError {
                path: "keep_logs".into(),
                message: format!(
                    "{} jobs and {} worst: at most {MAX_KEPT} runs are kept",
                    self.jobs.len(),
                    self.worst
                ),
            });
        }
        Ok(())
    }

    /// The jobs to keep among `results` (those of one process or shard), in job order, each
    /// once: the listed jobs that have a result, and the `worst` of the rest.
    pub fn select(&self, results: &[JobResult]) -> Vec<usize> {
        let mut kept: Vec<usize> = self
            .jobs
            .iter()
            .copied()
            .filter(|j| results.iter().any(|r| r.job == *j))
            .collect();
        let mut rest: Vec<(f64, usize)> = results
            .iter()
            .filter(|r| !kept.contains(&r.job))
            .map(|r| {
                let rms = r.summary.metrics.true_offset.rms_m.unwrap_or(f64::INFINITY);
                (rms, r.job)
            })
            .collect();
        rest.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        kept.extend(rest.iter().take(self.worst as usize).map(|(_, j)| *j));
        kept.sort_unstable();
        kept.dedup();
        kept
    }
}
