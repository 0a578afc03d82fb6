//! `paddysim calibrate`'s library: the named scenario parameters fitted to single
//! observed trials (the paper's Table 1 by default) by a proper score on common random
//! numbers (design: `docs/plans/issue-25-timing-and-calibrate.md` §3).
//!
//! - `params`: the fitted parameters, their priors and bands, the unit box ↔ values;
//! - `objective`: the score (a Student-t posterior predictive per cell, the scale pooled
//!   per group, the off-track mass);
//! - `observations`: the built-in Table 1 and a user's trials CSV;
//! - `search`: CMA-ES over the box on a source of runs ([`search::Runs`]);
//! - `fit`: after the search: the rescore on fresh seeds, the near-best set, the profile,
//!   each parameter's verdict, the holdout.
//!
//! The file reading, the cache and the output files are the binary's
//! (`commands::calibrate`).

pub mod fit;
pub mod objective;
pub mod observations;
pub mod params;
pub mod search;

use crate::lab::search::Values;
use crate::lab::sweep;
use objective::{Bound, ObjectiveSpec, Trial};
use observations::Observations;
use params::{bad, ParamBox, ParamError, ParamSpec};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::path::Path;

/// CMA-ES settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[derive(schemars::JsonSchema)]
pub struct SearchSpec {
    /// Most generations.
    pub generations: u32,
    /// Candidates per generation (0: CMA-ES's default, `4 + ⌊3 ln n⌋`).
    #[serde(default)]
    pub population: u32,
    /// Initial step, a fraction of each band.
    pub sigma0: f64,
    /// Seed of the search's own sampling.
    pub seed: u64,
}

/// A batch of seeds (the rescore's, the holdout's).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[derive(schemars::JsonSchema)]
pub struct SeedsSpec {
    /// How many.
    pub seeds: u32,
    /// The first.
    pub first_seed: u64,
}

/// The rescore of the search's best candidates on fresh seeds (against the winner's curse).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[derive(schemars::JsonSchema)]
pub struct RescoreSpec {
    /// How many of the best (distinct) candidates.
    pub top: u32,
    /// How many seeds.
    pub seeds: u32,
    /// The first.
    pub first_seed: u64,
}

/// A calibrate file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[derive(schemars::JsonSchema)]
pub struct CalibrateFile {
    /// `builtin:table1` (the paper's Table 1) or a trials CSV relative to the file.
    pub observations: String,
    /// The scenario of the built-in observations' cells (a built-in name or a file).
    pub base: String,
    /// Where the built-in observations' cells come from: `builtin:table1-sweep`.
    #[serde(default)]
    pub cells_from: Option<String>,
    /// Fields set on every scenario before anything else: `[path, value]` pairs.
    #[serde(default)]
    pub set: Vec<(String, Value)>,
    /// Fields set on the observations' cells only, after their own (how the observed
    /// trials were run where the source says it, e.g. Table 1 without the stationary
    /// steering angle), not on the findings' cells.
    #[serde(default)]
    pub cells_set: Vec<(String, Value)>,
    /// The source's findings, each scored as one yes/no trial on its own cell.
    #[serde(default)]
    pub findings: Vec<FindingSpec>,
    /// The fitted parameters.
    pub params: Vec<ParamSpec>,
    /// Seeds per candidate and cell (the same for every candidate).
    pub seeds: u32,
    /// The first search seed (1001 in the built-in, apart from the table's 1–16).
    pub first_seed: u64,
    /// What is scored.
    #[serde(default)]
    pub objective: ObjectiveSpec,
    /// The search.
    pub search: SearchSpec,
    /// The rescore.
    pub rescore: RescoreSpec,
    /// The holdout of the best (the table's seeds).
    pub holdout: SeedsSpec,
    /// Profile points per parameter, half on each side, out to ± ¼ of the prior (0: no
    /// profile).
    #[serde(default = "default_profile")]
    pub profile: u32,
}

fn default_profile() -> u32 {
    2
}

/// A finding of the source, a statement rather than a measurement ("the machine moved
/// smoothly at 6–8°"), scored on its own cell as a yes/no trial ([`Bound`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[derive(schemars::JsonSchema)]
pub struct FindingSpec {
    /// Its name, also its cell's pooling group.
    pub label: String,
    /// Where the source says it, quoted.
    pub source: String,
    /// The scenario of its runs (a built-in name or a file).
    pub scenario: String,
    /// The fields its runs set after the file's `set`: `[path, value]` pairs.
    #[serde(default)]
    pub set: Vec<(String, Value)>,
    /// What it states.
    pub bound: Bound,
    /// Its weight in the total.
    #[serde(default = "default_weight")]
    pub weight: f64,
}

fn default_weight() -> f64 {
    1.0
}

impl FindingSpec {
    fn validate(&self, i: usize) -> Result<(), ParamError> {
        let field = |f: &str| format!("findings[{i}].{f}");
        let b = &self.bound;
        if b.below.is_none() && b.above.is_none() {
            return Err(bad(field("bound"), &self.label, "needs `below` or `above`"));
        }
        for (name, v) in [("bound.below", b.below), ("bound.above", b.above)] {
            if let Some(v) = v.filter(|v| !(v.is_finite() && *v >= 0.0)) {
                return Err(bad(field(name), v, "must be a finite length ≥ 0, m"));
            }
        }
        if let (Some(lo), Some(hi)) = (b.above, b.below) {
            if lo >= hi {
                return Err(bad(
                    field("bound.above"),
                    lo,
                    format!("must be below `below` ({hi})"),
                ));
            }
        }
        if !(self.weight.is_finite() && self.weight > 0.0 && self.weight <= 100.0) {
            return Err(bad(field("weight"), self.weight, "must be in (0, 100]"));
        }
        Ok(())
    }
}

/// The name of the built-in observations' cells.
pub const TABLE1_SWEEP_CELLS: &str = "builtin:table1-sweep";

impl CalibrateFile {
    /// Check the counts (paths are checked when the problem is resolved).
    pub fn validate(&self) -> Result<(), ParamError> {
        let counts = [("seeds", f64::from(self.seeds), 2.0, 1000.0)]
            .into_iter()
            .chain(crate::lab::tune::search_ranges(
                self.search.generations,
                self.search.population,
                self.search.sigma0,
                0.0,
            ))
            .chain([
                ("rescore.top", f64::from(self.rescore.top), 1.0, 100.0),
                ("rescore.seeds", f64::from(self.rescore.seeds), 2.0, 1000.0),
                ("holdout.seeds", f64::from(self.holdout.seeds), 1.0, 1000.0),
                ("profile", f64::from(self.profile), 0.0, 20.0),
            ]);
        for (field, v, lo, hi) in counts {
            if !(v.is_finite() && v >= lo && v <= hi) {
                return Err(bad(
                    field,
                    v,
                    format!("must be in [{lo}, {hi}] (the pooled scale needs 2 seeds)"),
                ));
            }
        }
        for (i, f) in self.findings.iter().enumerate() {
            f.validate(i)?;
        }
        if self.search.population == 1 {
            return Err(bad("search.population", 1, "0 (the default) or at least 2"));
        }
        if self.objective.metrics.is_empty() {
            return Err(bad("objective.metrics", "[]", "needs at least one metric"));
        }
        let mut seen = std::collections::BTreeSet::new();
        for (i, m) in self.objective.metrics.iter().enumerate() {
            if !seen.insert(*m) {
                return Err(bad(
                    format!("objective.metrics[{i}]"),
                    format!("{m:?}"),
                    "listed twice",
                ));
            }
        }
        for (field, first, n) in [
            ("first_seed", self.first_seed, self.seeds),
            (
                "rescore.first_seed",
                self.rescore.first_seed,
                self.rescore.seeds,
            ),
            (
                "holdout.first_seed",
                self.holdout.first_seed,
                self.holdout.seeds,
            ),
        ] {
            if first.checked_add(u64::from(n)).is_none() {
                return Err(bad(
                    field,
                    first,
                    format!("{n} seeds from it pass the largest seed"),
                ));
            }
        }
        if self.observations == observations::BUILTIN_TABLE1 {
            if let Some(c) = self
                .cells_from
                .as_deref()
                .filter(|c| *c != TABLE1_SWEEP_CELLS)
            {
                return Err(bad(
                    "cells_from",
                    c,
                    format!("the built-in observations take their cells from {TABLE1_SWEEP_CELLS}"),
                ));
            }
        }
        Ok(())
    }
}

/// One cell of the resolved problem.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProblemCell {
    /// Its scenario, an index into [`Problem::bases`].
    pub base: usize,
    /// The fields it sets.
    pub values: Values,
    /// Its pooling group, an index into [`Problem::groups`].
    pub group: usize,
    /// A finding's cell, not an observation's (left out of the holdout's table).
    #[serde(default)]
    pub finding: bool,
}

/// A calibrate file resolved: its scenarios read once, its cells, trials and box.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Problem {
    /// The file.
    pub file: CalibrateFile,
    /// The scenarios' names, as the file or the CSV gives them.
    pub base_names: Vec<String>,
    /// The scenarios as JSON, with the file's `set` applied and checked.
    pub bases: Vec<Value>,
    /// The cells.
    pub cells: Vec<ProblemCell>,
    /// The pooling groups' names.
    pub groups: Vec<String>,
    /// The observed trials.
    pub trials: Vec<Trial>,
    /// Each trial's label.
    pub trial_labels: Vec<String>,
    /// The searched box.
    pub params: ParamBox,
}

/// A calibrate file's problem that cannot be resolved, naming the field.
pub type ProblemError = ParamError;

/// The scenarios of a problem's cells, each read once with the file's `set` applied.
#[derive(Default)]
struct Bases {
    names: Vec<String>,
    docs: Vec<Value>,
}

impl Bases {
    /// The index of scenario `name`, read (relative to `dir`) the first time.
    fn index(
        &mut self,
        name: &str,
        file: &CalibrateFile,
        dir: &Path,
    ) -> Result<usize, ProblemError> {
        if let Some(b) = self.names.iter().position(|n| n == name) {
            return Ok(b);
        }
        let s = sweep::load_base(name, dir).map_err(|e| bad("scenario", name, e))?;
        let doc = serde_json::to_value(&s).map_err(|e| bad("scenario", name, e.to_string()))?;
        let with_set = sweep::scenario_with_values(&doc, &file.set)
            .map_err(|e| bad("set", &e.path, e.message))?;
        self.names.push(name.into());
        self.docs
            .push(serde_json::to_value(&with_set).map_err(|e| bad("set", "", e.to_string()))?);
        Ok(self.docs.len() - 1)
    }
}

impl Problem {
    /// Resolve `file`: `observations` are the built-in Table 1 (when `file.observations`
    /// says so) or a user's, parsed; their scenarios are read relative to `dir`.
    pub fn resolve(
        file: &CalibrateFile,
        obs: Observations,
        dir: &Path,
    ) -> Result<Problem, ProblemError> {
        file.validate()?;
        if obs.cells.is_empty() {
            return Err(bad("observations", &file.observations, "holds no trial"));
        }
        let mut bases = Bases::default();
        let mut groups: Vec<String> = Vec::new();
        let mut group_of = |name: &str| match groups.iter().position(|g| g == name) {
            Some(g) => g,
            None => {
                groups.push(name.into());
                groups.len() - 1
            }
        };
        let mut cells = Vec::new();
        for (i, c) in obs.cells.iter().enumerate() {
            let base = bases.index(&c.scenario, file, dir)?;
            let values: Values = c.values.iter().chain(&file.cells_set).cloned().collect();
            sweep::scenario_with_values(&bases.docs[base], &values).map_err(|e| {
                bad(
                    format!("observations cell {i} ({})", c.scenario),
                    &e.path,
                    e.message,
                )
            })?;
            cells.push(ProblemCell {
                base,
                values,
                group: group_of(&c.group),
                finding: false,
            });
        }
        let mut trials: Vec<Trial> = obs
            .trials
            .iter()
            .map(|t| Trial {
                cell: t.cell,
                metrics: t.metrics,
                weight: t.weight,
                bound: None,
            })
            .collect();
        let mut trial_labels: Vec<String> = obs.trials.iter().map(|t| t.label.clone()).collect();
        for (i, f) in file.findings.iter().enumerate() {
            let base = bases.index(&f.scenario, file, dir)?;
            sweep::scenario_with_values(&bases.docs[base], &f.set)
                .map_err(|e| bad(format!("findings[{i}].set"), &e.path, e.message))?;
            trials.push(Trial {
                cell: cells.len(),
                metrics: [None; objective::METRICS.len()],
                weight: f.weight,
                bound: Some(f.bound),
            });
            trial_labels.push(format!("finding: {}", f.label));
            cells.push(ProblemCell {
                base,
                values: f.set.clone(),
                group: group_of(&format!("finding: {}", f.label)),
                finding: true,
            });
        }
        for (i, p) in file.params.iter().enumerate() {
            for path in std::iter::once(&p.path).chain(&p.also) {
                if cells
                    .iter()
                    .any(|c| c.values.iter().any(|(q, _)| q == path))
                {
                    return Err(bad(
                        format!("params[{i}].path"),
                        path,
                        "the observations' cells set it",
                    ));
                }
            }
        }
        let params = ParamBox::new(&file.params, &bases.docs[0])?;
        for b in &bases.docs[1..] {
            ParamBox::new(&file.params, b)?;
        }
        Ok(Problem {
            file: file.clone(),
            base_names: bases.names,
            bases: bases.docs,
            cells,
            groups,
            trials,
            trial_labels,
            params,
        })
    }

    /// The fields a run of `cell` sets for the candidate `candidate`: the cell's, then
    /// the candidate's.
    pub fn run_values(&self, cell: usize, candidate: &Values) -> Values {
        self.cells[cell]
            .values
            .iter()
            .chain(candidate)
            .cloned()
            .collect()
    }

    /// Each cell's group, for the objective.
    pub fn cell_groups(&self) -> Vec<usize> {
        self.cells.iter().map(|c| c.group).collect()
    }

    /// The candidate the search starts from: the first scenario's own values, clamped
    /// into the band.
    pub fn start(&self) -> Vec<f64> {
        self.params.unit_of(&self.bases[0])
    }

    /// Runs of one candidate on `seeds` seeds.
    pub fn runs_per_candidate(&self, seeds: u32) -> u64 {
        self.cells.len() as u64 * u64::from(seeds)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn builtin() -> CalibrateFile {
        scenarios::json::from_str(scenarios::builtin::CALIBRATE).unwrap()
    }

    #[test]
    fn the_built_in_file_resolves_to_table1_the_findings_and_three_parameters() {
        let f = builtin();
        let obs = observations::table1(&f.base).unwrap();
        let p = Problem::resolve(&f, obs, Path::new(".")).unwrap();
        // Table 1's 27 cells in its 3 speed columns, and the 3 findings, each its own cell
        // and group.
        assert_eq!((p.cells.len(), p.groups.len(), p.params.len()), (30, 6, 3));
        assert_eq!(p.cells.iter().filter(|c| c.finding).count(), 3);
        assert_eq!(p.bases.len(), 1);
        assert_eq!(p.params.values_of(&[0.5; 3]).len(), 3);
        // Table 1's trials ran the PID alone: the stationary angle's limit out of reach on
        // the observations' cells only.
        assert!(p.cells.iter().all(|c| c.finding
            != c.values
                .iter()
                .any(|(k, _)| k == "controller.guidance.offset_limit_m")));
        // Search seeds apart from the table's 1–16.
        assert!(f.first_seed > 16 && f.rescore.first_seed > f.first_seed + u64::from(f.seeds));
    }

    fn with_findings() -> CalibrateFile {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../examples/calibrate-paper-findings.json"
        );
        scenarios::json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
    }

    #[test]
    fn findings_are_cells_of_their_own_and_cells_set_reaches_only_the_observations() {
        let f = with_findings();
        let obs = observations::table1(&f.base).unwrap();
        let p = Problem::resolve(&f, obs, Path::new(".")).unwrap();
        assert_eq!(p.cells.len(), 27 + 3);
        assert_eq!(p.groups.len(), 3 + 3);
        let (table, found): (Vec<_>, Vec<_>) = p.cells.iter().partition(|c| !c.finding);
        assert_eq!((table.len(), found.len()), (27, 3));
        let relay_off = |c: &&ProblemCell| {
            c.values
                .iter()
                .any(|(k, v)| k == "controller.guidance.offset_limit_m" && v.as_f64() == Some(10.0))
        };
        assert!(table.iter().all(relay_off));
        assert!(!found.iter().any(relay_off));
        let bound: Vec<_> = p.trials.iter().filter_map(|t| t.bound).collect();
        assert_eq!(bound.len(), 3);
        assert_eq!(bound[0].below, Some(0.05));
        assert!(p.trials[27..].iter().all(|t| t.cell >= 27));
        assert_eq!(p.trial_labels[27], "finding: 7° settles smoothly");
    }

    #[test]
    fn a_bad_finding_is_refused_naming_the_field() {
        let mut f = with_findings();
        f.findings[1].bound.above = None;
        assert_eq!(f.validate().unwrap_err().field, "findings[1].bound");
        let mut f = with_findings();
        f.findings[0].bound.below = Some(-0.1);
        assert_eq!(f.validate().unwrap_err().field, "findings[0].bound.below");
        let mut f = with_findings();
        f.findings[0].bound.above = Some(0.1);
        assert_eq!(f.validate().unwrap_err().field, "findings[0].bound.above");
        let mut f = with_findings();
        f.findings[2].weight = 0.0;
        assert_eq!(f.validate().unwrap_err().field, "findings[2].weight");
        let mut f = with_findings();
        f.findings[0].set = vec![("controller.guidance.no_such".into(), Value::from(1.0))];
        let obs = observations::table1(&f.base).unwrap();
        assert_eq!(
            Problem::resolve(&f, obs, Path::new(".")).unwrap_err().field,
            "findings[0].set"
        );
    }

    #[test]
    fn a_parameter_the_cells_set_or_a_bad_count_is_refused_naming_the_field() {
        let mut f = builtin();
        f.params[0].path = "controller.guidance.lt_m".into();
        let obs = observations::table1(&f.base).unwrap();
        let e = Problem::resolve(&f, obs.clone(), Path::new(".")).unwrap_err();
        assert_eq!(e.field, "params[0].path");
        let mut f = builtin();
        f.seeds = 1;
        assert_eq!(
            Problem::resolve(&f, obs.clone(), Path::new("."))
                .unwrap_err()
                .field,
            "seeds"
        );
        let mut f = builtin();
        f.cells_from = Some("builtin:other".into());
        assert_eq!(f.validate().unwrap_err().field, "cells_from");
        let mut f = builtin();
        f.set = vec![("sensors.gps.no_such".into(), Value::from(1.0))];
        assert_eq!(
            Problem::resolve(&f, obs, Path::new(".")).unwrap_err().field,
            "set"
        );
    }
}
