//! Controllers compared on common random numbers (`paddysim compare`): candidates, each a
//! named set of scenario overrides (a law, estimator settings, a preset, whole controller
//! configurations), run on the same scenarios, speeds and seeds, and each paired against
//! a reference.
//!
//! - [`paired`]: per cell and metric, the paired differences over seeds with their
//!   bootstrap interval, whether it excludes zero, medians and the runs off the track;
//! - [`tuning`]: `--tune-first`, each candidate's parameters tuned per cell on training
//!   seeds (the tune's search, [`crate::lab::search`]) before the comparison on held-out
//!   ones.
//!
//! # Compare file
//! ```json
//! {
//!   "scenarios": [{"base": "paper-row-0.7"},
//!                 {"base": "paddy-field", "speeds_mps": [0.3, 0.7], "set": {"run.duration_s": 120.0}}],
//!   "set": {"run.duration_s": 60.0},
//!   "candidates": [{"name": "paper", "set": {"controller.preset": "paper"}},
//!                  {"name": "improved", "set": {"controller.preset": "improved"},
//!                   "tune": [{"path": "controller.guidance.lt_m", "lo": 0.4, "hi": 2.0}]}],
//!   "reference": "paper",
//!   "seeds": 16
//! }
//! ```
//! A cell is a scenario at one speed: each of `speeds_mps` (set as `run.speed_mps`), or the
//! scenario's own speed without it. Every candidate runs every cell on seeds `first_seed …
//! first_seed + seeds − 1`, and seed `k` gives every candidate of a cell the same noise
//! and the same stretch of field, so the difference of two candidates on seed `k` is the
//! candidates' doing. `set` applies to every run, then the scenario's `set`, then the
//! speed, then the candidate's `set`. `metrics` are paths into a run summary's `metrics`
//! (default: XTE RMS, true-offset RMS, both max−min and the largest |true offset|).
//!
//! # Runs
//! Each scenario is a sweep ([`Group::plan`]): its cells are its speeds × the candidates
//! (speed-major), its jobs the sweep engine's, so a compare is resumed and sharded as a
//! sweep is.

pub mod paired;
pub mod tuning;

use crate::lab::sweep::{self, Cell, SweepError, SweepPlan};
use crate::lab::tune::{ObjectiveSpec, ParamSpec, SearchSpec};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;

pub use paired::{compare, CellComparison, Comparison};

/// One scenario of the comparison.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    /// Built-in scenario name, or a scenario file relative to the compare file.
    pub base: String,
    /// Speeds to run it at, m/s (`run.speed_mps`); empty: its own speed.
    #[serde(default)]
    pub speeds_mps: Vec<f64>,
    /// Fields set on this scenario (after the file's `set`).
    #[serde(default)]
    pub set: BTreeMap<String, Value>,
}

/// One candidate: a name and the fields it sets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CandidateSpec {
    /// Its name in tables, figures and files (a plain name: letters, digits, `-`, `_`, `.`).
    pub name: String,
    /// Scenario fields it sets, by path (`controller.guidance.lt_m`).
    #[serde(default)]
    pub set: BTreeMap<String, Value>,
    /// The parameters `--tune-first` tunes, with their bounds (a tune file's `params`);
    /// empty: the candidate is compared as it is set.
    #[serde(default)]
    pub tune: Vec<ParamSpec>,
}

/// How `--tune-first` tunes: on `seeds` training seeds from `first_seed` (disjoint from
/// the comparison's), by a tune file's objective and search.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TuneSettings {
    /// Training seeds per candidate evaluation.
    pub seeds: u32,
    /// The first training seed.
    pub first_seed: u64,
    /// The robust objective (as a tune file's).
    pub objective: ObjectiveSpec,
    /// The CMA-ES budget (as a tune file's).
    pub search: SearchSpec,
}

/// A compare file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CompareFile {
    /// The scenarios.
    pub scenarios: Vec<ScenarioSpec>,
    /// Fields set in every run.
    #[serde(default)]
    pub set: BTreeMap<String, Value>,
    /// The candidates.
    pub candidates: Vec<CandidateSpec>,
    /// The name of the candidate every other is paired against.
    pub reference: String,
    /// Seeds per cell and candidate.
    #[serde(default = "default_seeds")]
    pub seeds: u32,
    /// The first seed.
    #[serde(default = "default_first_seed")]
    pub first_seed: u64,
    /// The metrics compared: paths into a run summary's `metrics`.
    #[serde(default = "default_metrics")]
    pub metrics: Vec<String>,
    /// How `--tune-first` tunes (needed only with it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tune: Option<TuneSettings>,
}

fn default_seeds() -> u32 {
    16
}

fn default_first_seed() -> u64 {
    1
}

/// XTE RMS (the paper's metric), true-offset RMS, both max−min, the largest |true offset|.
pub fn default_metrics() -> Vec<String> {
    [
        "xte_gps.rms_m",
        "true_offset.rms_m",
        "xte_gps.max_min_m",
        "true_offset.max_min_m",
        "true_offset.max_abs_m",
    ]
    .map(String::from)
    .to_vec()
}

/// Most seeds per cell and candidate (a tune file's limit).
pub const MAX_SEEDS: u32 = 1000;

/// One scenario's sweep: its cells are its speeds × the candidates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Group {
    /// The scenario's name (its `name` field after `set`).
    pub scenario: String,
    /// The speed of each row of cells, m/s.
    pub speeds_mps: Vec<f64>,
    /// The sweep: cell `speed · candidates + candidate`.
    pub plan: SweepPlan,
}

/// A resolved comparison: every scenario's sweep, the candidates and the reference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ComparePlan {
    /// One sweep per scenario, in file order.
    pub groups: Vec<Group>,
    /// The candidates' names, in file order.
    pub candidates: Vec<String>,
    /// The reference's index in `candidates`.
    pub reference: usize,
    /// The metrics compared.
    pub metrics: Vec<String>,
}

impl ComparePlan {
    /// The sweep cell of `speed` (its index in the group) and `candidate`.
    pub fn cell(&self, speed: usize, candidate: usize) -> usize {
        speed * self.candidates.len() + candidate
    }

    /// Jobs over every group.
    pub fn jobs(&self) -> usize {
        self.groups.iter().map(|g| g.plan.jobs()).sum()
    }

    /// Seeds per cell and candidate.
    pub fn seeds(&self) -> (u32, u64) {
        self.groups
            .first()
            .map_or((0, 0), |g| (g.plan.seeds, g.plan.first_seed))
    }
}

fn err(path: impl Into<String>, message: impl Into<String>) -> SweepError {
    SweepError {
        path: path.into(),
        message: message.into(),
    }
}

/// Check what needs no scenario: names, the reference, seeds, metrics.
fn check_file(file: &CompareFile) -> Result<usize, SweepError> {
    if file.scenarios.is_empty() {
        return Err(err("scenarios", "[]: needs at least one scenario"));
    }
    if file.candidates.len() < 2 {
        return Err(err(
            "candidates",
            format!(
                "{} candidates: needs a reference and at least one other",
                file.candidates.len()
            ),
        ));
    }
    let mut names = std::collections::BTreeSet::new();
    for (i, c) in file.candidates.iter().enumerate() {
        let plain = !c.name.is_empty()
            && c.name != "."
            && c.name != ".."
            && c.name.len() <= 64
            && c.name
                .chars()
                .all(|ch| ch.is_ascii_alphanumeric() || matches!(ch, '-' | '_' | '.'));
        if !plain {
            return Err(err(
                format!("candidates[{i}].name"),
                format!(
                    "{:?}: must be a plain name of 1 to 64 letters, digits, '-', '_' or '.'",
                    c.name
                ),
            ));
        }
        if !names.insert(&c.name) {
            return Err(err(
                format!("candidates[{i}].name"),
                format!("{:?}: used twice", c.name),
            ));
        }
    }
    let reference = file
        .candidates
        .iter()
        .position(|c| c.name == file.reference)
        .ok_or_else(|| {
            let all: Vec<&str> = file.candidates.iter().map(|c| c.name.as_str()).collect();
            err(
                "reference",
                format!(
                    "{:?}: no candidate of that name (the candidates: {})",
                    file.reference,
                    all.join(", ")
                ),
            )
        })?;
    if !(1..=MAX_SEEDS).contains(&file.seeds) {
        return Err(err(
            "seeds",
            format!("{}: must be in [1, {MAX_SEEDS}]", file.seeds),
        ));
    }
    if file
        .first_seed
        .checked_add(u64::from(file.seeds) - 1)
        .is_none()
    {
        return Err(err(
            "first_seed",
            format!(
                "{}: with {} seeds the last seed would pass {} (u64::MAX)",
                file.first_seed,
                file.seeds,
                u64::MAX
            ),
        ));
    }
    check_metrics(&file.metrics)?;
    Ok(reference)
}

/// Every metric names a single figure of a summary's `metrics`.
fn check_metrics(metrics: &[String]) -> Result<(), SweepError> {
    if metrics.is_empty() {
        return Err(err("metrics", "[]: needs at least one metric"));
    }
    let doc = serde_json::to_value(crate::world::run::Metrics::default())
        .map_err(|e| err("metrics", e.to_string()))?;
    for (i, m) in metrics.iter().enumerate() {
        match crate::lab::tune::get_path(&doc, m) {
            Some(v) if v.is_number() || v.is_null() => {}
            _ => {
                let known: Vec<String> = doc
                    .as_object()
                    .into_iter()
                    .flatten()
                    .flat_map(|(k, v)| {
                        v.as_object()
                            .into_iter()
                            .flatten()
                            .map(move |(f, _)| format!("{k}.{f}"))
                    })
                    .collect();
                return Err(err(
                    format!("metrics[{i}]"),
                    format!(
                        "{m:?}: no figure of a run summary's metrics (they are: {})",
                        known.join(", ")
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// `set` applied to `doc`, an error naming `at.<path>` and the value.
fn apply(doc: &mut Value, set: &BTreeMap<String, Value>, at: &str) -> Result<(), SweepError> {
    for (path, value) in set {
        sweep::set_path(doc, path, value.clone())
            .map_err(|m| err(format!("{at}.{path}"), format!("{value}: {m}")))?;
    }
    Ok(())
}

/// The cells of scenario `g` (its base `doc`, the file's and its own `set` applied): each
/// speed × each candidate, every cell's scenario checked, an error naming the candidate's
/// field or the speed.
fn group(
    file: &CompareFile,
    g: usize,
    doc: Value,
    extra: &dyn Fn(usize, usize) -> Vec<(String, Value)>,
) -> Result<Group, SweepError> {
    let spec = &file.scenarios[g];
    let own_speed = doc
        .get("run")
        .and_then(|r| r.get("speed_mps"))
        .and_then(Value::as_f64)
        .unwrap_or(f64::NAN);
    let speeds: Vec<Option<f64>> = if spec.speeds_mps.is_empty() {
        vec![None]
    } else {
        spec.speeds_mps.iter().copied().map(Some).collect()
    };
    let mut cells = Vec::new();
    for (k, speed) in speeds.iter().enumerate() {
        if let Some(v) = speed {
            if !(v.is_finite() && *v > 0.0) {
                return Err(err(
                    format!("scenarios[{g}].speeds_mps[{k}]"),
                    format!("{v}: must be a speed > 0"),
                ));
            }
        }
        for (c, cand) in file.candidates.iter().enumerate() {
            let mut values: Vec<(String, Value)> = speed
                .map(|v| ("run.speed_mps".to_string(), Value::from(v)))
                .into_iter()
                .collect();
            values.extend(cand.set.iter().map(|(p, v)| (p.clone(), v.clone())));
            values.extend(extra(k, c));
            sweep::scenario_with_values(&doc, &values).map_err(|e| {
                let at = format!(
                    "candidates[{c}] ({}) on scenarios[{g}] ({}{})",
                    cand.name,
                    spec.base,
                    speed.map_or(String::new(), |v| format!(" at {v} m/s"))
                );
                if cand.set.contains_key(&e.path) {
                    let value = &cand.set[&e.path];
                    err(
                        format!("candidates[{c}].set.{}", e.path),
                        format!("{value}: {} ({at})", e.message),
                    )
                } else if e.path.is_empty() {
                    err(at, e.message)
                } else {
                    err(format!("{at}: {}", e.path), e.message)
                }
            })?;
            cells.push(Cell {
                index: cells.len(),
                values,
            });
        }
    }
    let scenario = doc
        .get("name")
        .and_then(Value::as_str)
        .unwrap_or(&spec.base)
        .to_string();
    Ok(Group {
        scenario,
        speeds_mps: speeds.iter().map(|s| s.unwrap_or(own_speed)).collect(),
        plan: SweepPlan {
            base: doc,
            cells,
            seeds: file.seeds,
            first_seed: file.first_seed,
        },
    })
}

/// The base of every scenario: loaded (built-in or relative to `base_dir`), the file's
/// `set` then its own applied, as JSON.
pub fn bases(file: &CompareFile, base_dir: &Path) -> Result<Vec<Value>, SweepError> {
    file.scenarios
        .iter()
        .enumerate()
        .map(|(g, spec)| {
            let s = sweep::load_base(&spec.base, base_dir)
                .map_err(|m| err(format!("scenarios[{g}].base"), m))?;
            let mut doc = serde_json::to_value(&s)
                .map_err(|e| err(format!("scenarios[{g}]"), e.to_string()))?;
            apply(&mut doc, &file.set, "set")?;
            apply(&mut doc, &spec.set, &format!("scenarios[{g}].set"))?;
            Ok(doc)
        })
        .collect()
}

/// Resolve a compare file: check it, load every scenario, build and check every cell.
pub fn plan(file: &CompareFile, base_dir: &Path) -> Result<ComparePlan, SweepError> {
    plan_with(file, base_dir, &|_, _, _| Vec::new())
}

/// [`plan`] with `extra(group, speed, candidate)` set after each candidate's own fields
/// (the tuned values of `--tune-first`).
pub fn plan_with(
    file: &CompareFile,
    base_dir: &Path,
    extra: &dyn Fn(usize, usize, usize) -> Vec<(String, Value)>,
) -> Result<ComparePlan, SweepError> {
    let reference = check_file(file)?;
    // Each candidate's paths first, on the first scenario, so that a misspelt field is
    // named as the candidate's before any scenario-specific check.
    let docs = bases(file, base_dir)?;
    for (c, cand) in file.candidates.iter().enumerate() {
        let mut doc = docs[0].clone();
        apply(&mut doc, &cand.set, &format!("candidates[{c}].set"))?;
    }
    let groups = docs
        .into_iter()
        .enumerate()
        .map(|(g, doc)| group(file, g, doc, &|k, c| extra(g, k, c)))
        .collect::<Result<Vec<_>, _>>()?;
    let jobs: u64 = groups.iter().map(|g| g.plan.jobs() as u64).sum();
    if jobs > sweep::MAX_JOBS {
        return Err(err(
            "seeds",
            format!("{}: {jobs} runs, more than {}", file.seeds, sweep::MAX_JOBS),
        ));
    }
    Ok(ComparePlan {
        groups,
        candidates: file.candidates.iter().map(|c| c.name.clone()).collect(),
        reference,
        metrics: file.metrics.clone(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(json: &str) -> CompareFile {
        scenarios::json::from_str(json).unwrap()
    }

    const SMALL: &str = r#"{
        "scenarios": [{"base": "paper-row-0.7"}, {"base": "paper-row-1.2", "speeds_mps": [1.0, 1.2]}],
        "set": {"run.duration_s": 8.0},
        "candidates": [{"name": "ref", "set": {"controller.guidance.lt_m": 1.0}},
                       {"name": "long", "set": {"controller.guidance.lt_m": 1.6}}],
        "reference": "ref", "seeds": 2}"#;

    #[test]
    fn cells_are_speeds_times_candidates_per_scenario() {
        let p = plan(&file(SMALL), Path::new(".")).unwrap();
        assert_eq!(p.groups.len(), 2);
        assert_eq!(p.groups[0].speeds_mps, [0.7]);
        assert_eq!(p.groups[1].speeds_mps, [1.0, 1.2]);
        assert_eq!(p.groups[1].plan.cells.len(), 4);
        assert_eq!(p.jobs(), (2 + 4) * 2);
        let s = p.groups[1].plan.scenario(p.cell(1, 1)).unwrap();
        assert_eq!((s.run.speed_mps, s.controller.guidance.lt_m), (1.2, 1.6));
        assert_eq!(s.run.duration_s, 8.0);
        assert_eq!(p.reference, 0);
    }

    /// The built-in comparisons: the presets' plans today; the laws' file parses (its
    /// `controller.guidance.law` is planned once the laws are in the controller).
    #[test]
    fn the_example_files_parse_and_the_presets_plan() {
        let presets = file(include_str!("../../../../examples/compare-presets.json"));
        let p = plan(&presets, Path::new(".")).unwrap();
        assert_eq!(
            p.groups.iter().map(|g| g.speeds_mps[0]).collect::<Vec<_>>(),
            [0.3, 0.7, 1.2]
        );
        assert_eq!(
            (p.candidates[p.reference].as_str(), p.jobs()),
            ("paper", 3 * 2 * 16)
        );
        let laws = file(include_str!("../../../../examples/compare-laws.json"));
        assert_eq!(laws.candidates.len(), 4);
        assert_eq!(laws.reference, "target_angle_pid");
        assert_eq!(laws.scenarios[3].speeds_mps, [0.3, 0.7, 1.2]);
        check_file(&laws).unwrap();
    }

    /// A bad file names the field and the value.
    #[test]
    fn bad_files_name_the_field_and_the_value() {
        let check = |edit: &dyn Fn(&mut CompareFile), path: &str, needle: &str| {
            let mut f = file(SMALL);
            edit(&mut f);
            let e = plan(&f, Path::new(".")).unwrap_err();
            assert_eq!(e.path, path, "{e}");
            assert!(e.to_string().contains(needle), "{e}");
        };
        check(
            &|f| f.reference = "paper".into(),
            "reference",
            "\"paper\": no candidate",
        );
        check(
            &|f| {
                f.candidates[1]
                    .set
                    .insert("controller.guidance.lt".into(), Value::from(2.0));
            },
            "candidates[1].set.controller.guidance.lt",
            "2.0: no field \"lt\"",
        );
        check(
            &|f| {
                f.candidates[1]
                    .set
                    .insert("controller.preset".into(), Value::from("fancy"));
            },
            "candidates[1].set.controller.preset",
            "\"fancy\": unknown variant `fancy`",
        );
        check(
            &|f| {
                f.candidates[1]
                    .set
                    .insert("controller.guidance.kp".into(), Value::from(-1.0));
            },
            "candidates[1] (long) on scenarios[0] (paper-row-0.7)",
            "kp = -1",
        );
        check(
            &|f| f.scenarios[1].speeds_mps[0] = -1.0,
            "scenarios[1].speeds_mps[0]",
            "-1",
        );
        check(
            &|f| f.candidates[1].name = "ref".into(),
            "candidates[1].name",
            "used twice",
        );
        check(
            &|f| f.candidates[1].name = "../x".into(),
            "candidates[1].name",
            "plain name",
        );
        check(&|f| f.candidates.truncate(1), "candidates", "1 candidates");
        check(&|f| f.seeds = 0, "seeds", "0: must be in [1, 1000]");
        check(
            &|f| f.metrics = vec!["true_offset.rmss_m".into()],
            "metrics[0]",
            "true_offset.rms_m",
        );
        check(
            &|f| f.metrics = vec!["true_offset".into()],
            "metrics[0]",
            "no figure",
        );
        check(
            &|f| f.scenarios[0].base = "nope".into(),
            "scenarios[0].base",
            "nope",
        );
        // Unknown fields and a missing reference: the reader names them.
        let e = scenarios::json::from_str::<CompareFile>(
            &SMALL.replace("\"seeds\": 2", "\"seeds\": 2, \"seed\": 3"),
        )
        .unwrap_err();
        assert!(e.to_string().contains("unknown field `seed`"), "{e}");
        let e =
            scenarios::json::from_str::<CompareFile>(&SMALL.replace("\"reference\": \"ref\",", ""))
                .unwrap_err();
        assert!(e.to_string().contains("missing field `reference`"), "{e}");
    }
}
