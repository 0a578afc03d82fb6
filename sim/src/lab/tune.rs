//! Gain tuning: what `paddysim tune` searches, the robust objective over seeds, the mapping
//! between CMA-ES's unit box and gains, and the gain schedule it writes. The orchestration
//! (cache, files, progress) is in the binary's `commands::tune`.

use crate::lab::sweep::{Cell, SeedStat, SweepPlan};
use crate::world::run::Summary;
use controller::guidance::LawKind;
use controller::schedule::{GainPoint, GainSchedule};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::BTreeMap;

/// One search: a scenario (a speed, and optionally a soil condition).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[derive(schemars::JsonSchema)]
pub struct TargetSpec {
    /// Its name in files and tables, e.g. `0.7`.
    pub label: String,
    /// Built-in scenario name or scenario file (relative to the tune file).
    pub base: String,
    /// Fields set on it (a soil condition, a row length…).
    #[serde(default)]
    pub set: BTreeMap<String, Value>,
    /// The soil condition it stands for: one schedule is written per soil.
    #[serde(default = "default_soil")]
    pub soil: String,
}

fn default_soil() -> String {
    "default".into()
}

/// One searched parameter: a numeric scenario field and its bounds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[derive(schemars::JsonSchema)]
pub struct ParamSpec {
    /// Field path, e.g. `controller.guidance.kp`.
    pub path: String,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

/// Which offset the objective measures: per run a level (the "RMS" of the objective's
/// terms) and a max−min.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[derive(schemars::JsonSchema)]
pub enum MetricKind {
    /// The true offset of the reference point: what the planted row shows.
    True,
    /// The cross-track error of the GPS fixes (the paper's metric; holds GPS noise no gain
    /// can remove).
    Xte,
    /// The largest |true offset| while following a row, in place of the RMS (the max−min
    /// is the true offset's): on `ditch-crossing`, whose one row crosses the ditch, the
    /// ditch's largest offset, what ground-speed control is judged by (issue 30).
    #[serde(rename = "true_max")]
    TrueMax,
    /// The seedlings' offset RMS from their tensed ropes (`Summary.planting`), in place of
    /// the RMS; it has no max−min, so `w_max_min` must be 0.
    Seedlings,
}

impl MetricKind {
    /// A run's level and max−min, m (`None` where the run has no sample).
    pub fn pick(self, s: &Summary) -> (Option<f64>, Option<f64>) {
        let t = &s.metrics.true_offset;
        match self {
            MetricKind::True => (t.rms_m, t.max_min_m),
            MetricKind::Xte => (s.metrics.xte_gps.rms_m, s.metrics.xte_gps.max_min_m),
            MetricKind::TrueMax => (t.max_abs_m, t.max_min_m),
            MetricKind::Seedlings => (s.planting.offset_rms_m, None),
        }
    }

    /// Its name in tables: what the objective's level is.
    pub fn describe(self) -> &'static str {
        match self {
            MetricKind::True => "true offset",
            MetricKind::Xte => "XTE",
            MetricKind::TrueMax => "largest |true offset| in place of the RMS",
            MetricKind::Seedlings => "seedlings' offset RMS from the rope",
        }
    }
}

/// The objective's time term: `weight_m · (mean over seeds of T / T_const − 1)`, with `T`
/// a run's time to finish and `T_const` the same seed's at constant speed (the candidate
/// with `controller.speed.enabled = false`, [`reference_values`]): the share of field time
/// the ground-speed law costs, paired on seeds (common random numbers), priced in metres
/// of the metric.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[derive(schemars::JsonSchema)]
pub struct FieldTimeSpec {
    /// Metres of the metric one whole field time more is worth: 0.7 m makes issue 30's
    /// target (30 % off the ditch's 23.4 cm at 1.2 m/s for 10 % more time, 7 cm per 0.1)
    /// break even with constant speed.
    pub weight_m: f64,
}

/// The robust objective over seeds, metres:
/// `mean(RMS) + k_std·std(RMS) + w_max_min·mean(max−min) + off_track_penalty_m·(share of
/// runs off the track)`, plus with `field_time` its time term ([`FieldTimeSpec`]). A run
/// is off the track when its largest |true offset| while following a row exceeds
/// `off_track_m`, when a turn fails or when it does not finish. "RMS" is the metric's
/// level ([`MetricKind::pick`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[derive(schemars::JsonSchema)]
pub struct ObjectiveSpec {
    /// Which offset.
    pub metric: MetricKind,
    /// Weight of the spread over seeds.
    pub k_std: f64,
    /// Weight of the max−min.
    pub w_max_min: f64,
    /// Offset that counts as off the track, m.
    pub off_track_m: f64,
    /// Penalty of a run off the track, m.
    pub off_track_penalty_m: f64,
    /// The field time's price (none: tracking only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field_time: Option<FieldTimeSpec>,
}

/// CMA-ES settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[derive(schemars::JsonSchema)]
pub struct SearchSpec {
    /// Most generations.
    pub generations: u32,
    /// Candidates per generation.
    pub population: u32,
    /// Initial step, a fraction of each parameter's range.
    pub sigma0: f64,
    /// Seed of the search's own sampling.
    pub seed: u64,
}

/// Seeds kept out of the search, for the verification.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[derive(schemars::JsonSchema)]
pub struct HoldoutSpec {
    /// How many.
    pub seeds: u32,
    /// The first.
    pub first_seed: u64,
}

/// A tune file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[derive(schemars::JsonSchema)]
pub struct TuneFile {
    /// The searches.
    pub targets: Vec<TargetSpec>,
    /// The parameters searched; left out (or empty), the search space of the targets'
    /// law (`controller.guidance.law`, see [`law_params`]).
    #[serde(default)]
    pub params: Vec<ParamSpec>,
    /// Seeds per candidate (the same for every candidate: common random numbers).
    pub seeds: u32,
    /// The first seed.
    pub first_seed: u64,
    /// The objective.
    pub objective: ObjectiveSpec,
    /// The search.
    pub search: SearchSpec,
    /// The verification.
    pub holdout: HoldoutSpec,
    /// Also run a full grid of this many levels per parameter, for comparison (0: none).
    #[serde(default)]
    pub grid_levels: u32,
}

/// A tune file that does not make sense, naming the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field} = {value}: {reason}")]
pub struct TuneError {
    /// Field path in the tune file.
    pub field: String,
    /// The value.
    pub value: String,
    /// What it should be.
    pub reason: String,
}

fn bad(field: impl Into<String>, value: impl ToString, reason: impl Into<String>) -> TuneError {
    TuneError {
        field: field.into(),
        value: value.to_string(),
        reason: reason.into(),
    }
}

/// The ranges of a CMA-ES search's counts, as `(field, value, lo, hi)` (a tune's and a
/// calibration's search alike; `min_population` is the least population allowed).
pub fn search_ranges(
    generations: u32,
    population: u32,
    sigma0: f64,
    min_population: f64,
) -> [(&'static str, f64, f64, f64); 3] {
    [
        ("search.generations", f64::from(generations), 1.0, 10_000.0),
        (
            "search.population",
            f64::from(population),
            min_population,
            1000.0,
        ),
        ("search.sigma0", sigma0, 1e-3, 1.0),
    ]
}

impl TuneFile {
    /// Check the numbers; paths are checked when the targets' scenarios are built. Labels
    /// and soils become file names only in the binary, which checks them as plain names
    /// there (`commands::tune`, with the same field paths), so that one rule decides what
    /// may name a file under `--out`; here they only must not repeat.
    pub fn validate(&self) -> Result<(), TuneError> {
        if self.targets.is_empty() {
            return Err(bad("targets", "[]", "needs at least one target"));
        }
        let mut labels = std::collections::BTreeSet::new();
        for (i, t) in self.targets.iter().enumerate() {
            if !labels.insert(&t.label) {
                return Err(bad(format!("targets[{i}].label"), &t.label, "used twice"));
            }
        }
        if self.params.is_empty() {
            return Err(bad(
                "params",
                "[]",
                "needs at least one parameter (left out, the targets' law's search space is taken)",
            ));
        }
        if self.params.len() > MAX_PARAMS {
            return Err(bad(
                "params",
                format!("{} parameters", self.params.len()),
                format!("at most {MAX_PARAMS} (CMA-ES keeps a covariance of their square)"),
            ));
        }
        let mut paths = std::collections::BTreeSet::new();
        for (i, p) in self.params.iter().enumerate() {
            if !(p.lo.is_finite() && p.hi.is_finite() && p.hi > p.lo) {
                return Err(bad(
                    format!("params[{i}]"),
                    format!("[{}, {}]", p.lo, p.hi),
                    "need finite lo < hi",
                ));
            }
            if !paths.insert(&p.path) {
                return Err(bad(
                    format!("params[{i}].path"),
                    &p.path,
                    "searched twice (its two values would fight over one field)",
                ));
            }
        }
        let checks = [
            ("seeds", f64::from(self.seeds), 1.0, 1000.0),
            ("objective.k_std", self.objective.k_std, 0.0, 100.0),
            ("objective.w_max_min", self.objective.w_max_min, 0.0, 100.0),
            (
                "objective.off_track_m",
                self.objective.off_track_m,
                1e-3,
                100.0,
            ),
            (
                "objective.off_track_penalty_m",
                self.objective.off_track_penalty_m,
                0.0,
                100.0,
            ),
        ]
        .into_iter()
        .chain(search_ranges(
            self.search.generations,
            self.search.population,
            self.search.sigma0,
            2.0,
        ))
        .chain([
            ("holdout.seeds", f64::from(self.holdout.seeds), 1.0, 1000.0),
            ("grid_levels", f64::from(self.grid_levels), 0.0, 50.0),
        ]);
        for (field, v, lo, hi) in checks {
            if !(v.is_finite() && v >= lo && v <= hi) {
                return Err(bad(field, v, format!("must be in [{lo}, {hi}]")));
            }
        }
        self.validate_objective()?;
        if self.grid_levels == 1 {
            return Err(bad("grid_levels", 1, "0 (no grid) or at least 2"));
        }
        if self.grid_levels >= 2 && grid_cells(self.params.len(), self.grid_levels).is_none() {
            return Err(bad(
                "grid_levels",
                self.grid_levels,
                format!(
                    "{} levels in {} parameters is more than {MAX_GRID_CELLS} grid cells (the grid is held in memory)",
                    self.grid_levels,
                    self.params.len()
                ),
            ));
        }
        let train_last = last_seed("first_seed", self.first_seed, self.seeds)?;
        let hold_last = last_seed(
            "holdout.first_seed",
            self.holdout.first_seed,
            self.holdout.seeds,
        )?;
        if self.holdout.first_seed <= train_last && self.first_seed <= hold_last {
            return Err(bad(
                "holdout.first_seed",
                self.holdout.first_seed,
                format!(
                    "the held-out seeds overlap the search's ({}–{train_last})",
                    self.first_seed
                ),
            ));
        }
        Ok(())
    }

    /// The objective's terms that the numbers' ranges do not cover.
    fn validate_objective(&self) -> Result<(), TuneError> {
        let o = &self.objective;
        if o.metric == MetricKind::Seedlings && o.w_max_min != 0.0 {
            return Err(bad(
                "objective.w_max_min",
                o.w_max_min,
                "must be 0 with metric seedlings (the seedlings' offset has no max−min)",
            ));
        }
        if let Some(t) = o.field_time {
            if !(t.weight_m.is_finite() && (0.0..=100.0).contains(&t.weight_m)) {
                return Err(bad(
                    "objective.field_time.weight_m",
                    t.weight_m,
                    "must be in [0, 100]",
                ));
            }
        }
        Ok(())
    }

    /// Parameter values of a point of the unit box, rounded to 1/10,000 of each range (so
    /// that they print cleanly and identify a candidate exactly in the cache).
    pub fn values_of(&self, x: &[f64]) -> Vec<(String, Value)> {
        self.params
            .iter()
            .zip(x)
            .map(|(p, &u)| {
                let k = (u.clamp(0.0, 1.0) * 10_000.0).round() / 10_000.0;
                let v = p.lo + k * (p.hi - p.lo);
                let v = (v * 1e6).round() / 1e6;
                (p.path.clone(), Value::from(v))
            })
            .collect()
    }

    /// The point of the unit box of a scenario's current parameter values (the start of the
    /// search: the base scenario's gains, the paper's for the `paper-row-*` built-ins).
    pub fn unit_of(&self, scenario: &Value) -> Vec<f64> {
        self.params
            .iter()
            .map(|p| {
                let v = get_path(scenario, &p.path)
                    .and_then(Value::as_f64)
                    .unwrap_or(p.lo);
                ((v - p.lo) / (p.hi - p.lo)).clamp(0.0, 1.0)
            })
            .collect()
    }

    /// The objective of one candidate's runs (one per seed). With a time term it needs the
    /// runs at constant speed ([`TuneFile::objective_with`]) and has no value without them.
    pub fn objective_of(&self, runs: &[&Summary]) -> Objective {
        objective(&self.objective, runs, None)
    }

    /// The objective of one candidate's runs (one per seed) and, for the time term, the
    /// same seeds' runs at constant speed (`reference`, of [`reference_values`]).
    pub fn objective_with(&self, runs: &[&Summary], reference: Option<&[&Summary]>) -> Objective {
        objective(&self.objective, runs, reference)
    }
}

/// The candidate at constant speed, for the time term: its values outside the speed law's
/// (`controller.speed.*`, which do nothing while the law is off) and the law off. Two
/// candidates that differ only in the law's parameters share one reference, run once.
pub fn reference_values(values: &[(String, Value)]) -> Vec<(String, Value)> {
    values
        .iter()
        .filter(|(p, _)| !p.starts_with(SPEED_LAW_PREFIX))
        .cloned()
        .chain([(SPEED_LAW_ENABLED.to_string(), Value::Bool(false))])
        .collect()
}

/// The speed law's scenario fields.
const SPEED_LAW_PREFIX: &str = "controller.speed.";

/// The field that turns the speed law on.
const SPEED_LAW_ENABLED: &str = "controller.speed.enabled";

/// The search space of the targets' law, as scenario paths (`controller.` and the law's
/// own path, [`controller::guidance::LawKind::search_space`]): what a tune file without
/// `params` searches. `laws[i]` is target `i`'s law; the targets must share one, since
/// one list of parameters serves them all.
pub fn law_params(laws: &[LawKind]) -> Result<Vec<ParamSpec>, TuneError> {
    let Some(&first) = laws.first() else {
        return Err(bad("targets", "[]", "needs at least one target"));
    };
    if let Some(i) = laws.iter().position(|&l| l != first) {
        return Err(bad(
            format!("targets[{i}]"),
            format!("controller.guidance.law = {}", laws[i].as_str()),
            format!(
                "without params every target must have the first's law ({}): give params, or tune each law apart",
                first.as_str()
            ),
        ));
    }
    Ok(first
        .search_space()
        .iter()
        .map(|p| ParamSpec {
            path: format!("controller.{}", p.path),
            lo: p.lo,
            hi: p.hi,
        })
        .collect())
}

/// The last of `seeds` seeds from `first` (`seeds` is at least 1 here), refused when it
/// does not fit in a u64: the seeds would wrap to 0, 1, … and silently repeat other runs
/// (in a release build; a debug build panicked).
fn last_seed(field: &str, first: u64, seeds: u32) -> Result<u64, TuneError> {
    first
        .checked_add(u64::from(seeds.saturating_sub(1)))
        .ok_or_else(|| {
            bad(
                field,
                first,
                format!(
                    "{seeds} seeds from it pass the largest seed {}: at most {}",
                    u64::MAX,
                    u64::MAX - u64::from(seeds.saturating_sub(1))
                ),
            )
        })
}

/// A value at a dotted path of a JSON document (`a.b[2].c`).
pub fn get_path<'v>(doc: &'v Value, path: &str) -> Option<&'v Value> {
    let mut at = doc;
    for piece in path.split('.') {
        let (name, mut rest) = match piece.find('[') {
            Some(i) => (&piece[..i], &piece[i..]),
            None => (piece, ""),
        };
        at = at.get(name)?;
        while let Some(stripped) = rest.strip_prefix('[') {
            let close = stripped.find(']')?;
            at = at.get(stripped[..close].parse::<usize>().ok()?)?;
            rest = &stripped[close + 1..];
        }
    }
    Some(at)
}

/// The objective's value and its parts. A figure the runs cannot give is `None`: a
/// candidate with a run that gave no samples has no value and ranks after every other.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Objective {
    /// The objective, m (`None` when a run gave no samples).
    pub value_m: Option<f64>,
    /// Mean RMS over the seeds that have it, m.
    pub mean_rms_m: Option<f64>,
    /// Standard deviation of the RMS over seeds, m (`None` below two seeds).
    pub std_rms_m: Option<f64>,
    /// Mean max−min, m.
    pub mean_max_min_m: Option<f64>,
    /// Runs off the track (a run without samples counts as off the track).
    pub off_track_runs: usize,
    /// Runs.
    pub runs: usize,
    /// With a time term: the mean over seeds of the time to finish over the same seed's at
    /// constant speed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_ratio: Option<f64>,
}

impl Objective {
    /// The value for ranking candidates, lower is better: a candidate without a value
    /// ranks last.
    pub fn rank_m(&self) -> f64 {
        self.value_m.unwrap_or(f64::INFINITY)
    }
}

/// Whether a run left the track (see [`ObjectiveSpec`]); a run without a true-offset
/// sample never was on it.
pub fn off_track(spec: &ObjectiveSpec, s: &Summary) -> bool {
    !s.finished
        || s.metrics
            .true_offset
            .max_abs_m
            .is_none_or(|m| m > spec.off_track_m)
        || s.events.turns_succeeded() < s.events.turns.len()
}

/// The objective of runs (one per seed) and, for the time term, the same seeds' runs at
/// constant speed (`reference`; without it a time term has no value).
pub fn objective(
    spec: &ObjectiveSpec,
    runs: &[&Summary],
    reference: Option<&[&Summary]>,
) -> Objective {
    let rms: Vec<Option<f64>> = runs.iter().map(|s| spec.metric.pick(s).0).collect();
    let mm: Vec<Option<f64>> = runs.iter().map(|s| spec.metric.pick(s).1).collect();
    let r = SeedStat::of_present(&rms);
    let m = SeedStat::of_present(&mm);
    let off = runs.iter().filter(|s| off_track(spec, s)).count();
    let n = runs.len().max(1) as f64;
    // A metric without a max−min (the seedlings') is complete with its level alone; it
    // is validated to weigh the max−min 0.
    let mm_needed = spec.w_max_min != 0.0;
    let complete = r.n == runs.len() && (m.n == runs.len() || !mm_needed) && !runs.is_empty();
    let mm_mean = if mm_needed {
        m.mean_m
    } else {
        m.mean_m.or(Some(0.0))
    };
    let time_ratio = spec
        .field_time
        .and_then(|_| mean_time_ratio(runs, reference?));
    // One seed has no spread: the k_std term is then 0, as it was before the spread
    // became undefined there.
    let value = match (r.mean_m, mm_mean) {
        (Some(rms), Some(mm)) if complete => {
            let tracking = rms
                + spec.k_std * r.std_m.unwrap_or(0.0)
                + spec.w_max_min * mm
                + spec.off_track_penalty_m * off as f64 / n;
            match (spec.field_time, time_ratio) {
                (None, _) => Some(tracking),
                (Some(t), Some(ratio)) => Some(tracking + t.weight_m * (ratio - 1.0)),
                (Some(_), None) => None,
            }
        }
        _ => None,
    };
    Objective {
        value_m: value.filter(|v| v.is_finite()),
        mean_rms_m: r.mean_m,
        std_rms_m: r.std_m,
        mean_max_min_m: m.mean_m,
        off_track_runs: off,
        runs: runs.len(),
        time_ratio,
    }
}

/// Runs of a candidate, one per seed, and the same seeds' runs at constant speed (for a
/// time term; `None` without one).
pub type WithReference<'a> = (&'a [&'a Summary], Option<&'a [&'a Summary]>);

/// The mean over seeds of `T / T_const` (time to finish against the same seed's at
/// constant speed); `None` unless every run has its reference with a positive time.
pub fn mean_time_ratio(runs: &[&Summary], reference: &[&Summary]) -> Option<f64> {
    if runs.is_empty() || runs.len() != reference.len() {
        return None;
    }
    let mut sum = 0.0;
    for (s, r) in runs.iter().zip(reference) {
        // A NaN time is no positive time either.
        if r.sim_time_s.is_nan() || r.sim_time_s <= 0.0 {
            return None;
        }
        sum += s.sim_time_s / r.sim_time_s;
    }
    Some(sum / runs.len() as f64)
}

/// Whether `best` beats `start` by more than the noise of the seeds: with common random
/// numbers, seed k of both ran on the same noise, so the per-seed differences of the RMS
/// (with a time term, of the RMS plus the seed's time term against `reference`, the
/// seeds' runs at constant speed) are paired; the improvement of the objective must
/// exceed twice their standard error. Each side comes with its own constant-speed runs
/// (one and the same when the two differ only in the speed law's values). Returns the verdict, the improvement and the
/// standard error, m. A search that only found a lucky draw keeps the start (at 0.7 m/s
/// the paper's gains were kept so).
pub fn significant_improvement(
    spec: &ObjectiveSpec,
    (start, start_reference): WithReference<'_>,
    (best, best_reference): WithReference<'_>,
) -> (bool, f64, f64) {
    let per_seed = |s: &Summary, reference: Option<&[&Summary]>, k: usize| {
        let level = spec.metric.pick(s).0?;
        match spec.field_time {
            None => Some(level),
            Some(t) => {
                let r = reference?.get(k)?;
                (r.sim_time_s > 0.0)
                    .then(|| level + t.weight_m * (s.sim_time_s / r.sim_time_s - 1.0))
            }
        }
    };
    let d: Vec<Option<f64>> = start
        .iter()
        .zip(best)
        .enumerate()
        .map(|(k, (a, b))| Some(per_seed(a, start_reference, k)? - per_seed(b, best_reference, k)?))
        .collect();
    let n = d.iter().flatten().count();
    // One pair has no spread: its standard error is taken as 0 (any gain counts).
    let se = SeedStat::of_present(&d).std_m.unwrap_or(0.0) / (n.max(1) as f64).sqrt();
    let (start_value, best_value) = (
        objective(spec, start, start_reference).value_m,
        objective(spec, best, best_reference).value_m,
    );
    match (start_value, best_value) {
        (Some(a), Some(b)) => {
            let gain = a - b;
            (gain > 2.0 * se && gain > 0.0, gain, se)
        }
        // A best with a value beats a start without one; without a best value, keep the
        // start. There is no gain to report in metres.
        (None, Some(_)) => (true, 0.0, se),
        (_, None) => (false, 0.0, se),
    }
}

/// A sweep plan of candidates over seeds on a base scenario (the sweep engine runs it).
pub fn plan_of(
    base: &Value,
    candidates: &[Vec<(String, Value)>],
    seeds: u32,
    first_seed: u64,
) -> SweepPlan {
    SweepPlan {
        base: base.clone(),
        cells: candidates
            .iter()
            .enumerate()
            .map(|(index, values)| Cell {
                index,
                values: values.clone(),
            })
            .collect(),
        seeds,
        first_seed,
    }
}

/// The gain point of a target: its scenario's guidance with the tuned values set.
pub fn gain_point(scenario: &scenarios::Scenario) -> GainPoint {
    let g = &scenario.controller.guidance;
    GainPoint {
        speed_mps: scenario.run.speed_mps,
        lt_m: g.lt_m,
        kp: g.kp,
        ki: g.ki,
        kd: g.kd,
        stationary_angle_deg: g.stationary_angle_deg,
    }
}

/// A schedule from gain points (sorted by speed; of two at one speed the first is kept).
pub fn schedule_of(mut points: Vec<GainPoint>) -> GainSchedule {
    points.sort_by(|a, b| a.speed_mps.total_cmp(&b.speed_mps));
    points.dedup_by(|b, a| (a.speed_mps - b.speed_mps).abs() < 1e-9);
    GainSchedule { points }
}

/// Most parameters searched at once.
pub const MAX_PARAMS: usize = 32;

/// Most cells of a comparison grid: its points, their values and every run's summary are
/// held in memory (100,000 cells on 6 seeds: some hundreds of MB).
pub const MAX_GRID_CELLS: usize = 100_000;

/// The cells of a grid of `levels` per dimension, `None` beyond [`MAX_GRID_CELLS`] (or
/// past `usize`, where `levels.pow(dims)` would wrap or panic).
pub fn grid_cells(dims: usize, levels: u32) -> Option<usize> {
    let dims = u32::try_from(dims).ok()?;
    (levels.max(2) as usize)
        .checked_pow(dims)
        .filter(|&n| n <= MAX_GRID_CELLS)
}

/// Every point of a grid with `levels` values per dimension over the unit box; empty
/// when it has more than [`MAX_GRID_CELLS`] cells (a validated tune file has not).
pub fn grid_points(dims: usize, levels: u32) -> Vec<Vec<f64>> {
    let levels = levels.max(2) as usize;
    let total = grid_cells(dims, levels as u32).unwrap_or(0);
    (0..total)
        .map(|mut k| {
            (0..dims)
                .map(|_| {
                    let i = k % levels;
                    k /= levels;
                    i as f64 / (levels - 1) as f64
                })
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file() -> TuneFile {
        serde_json::from_str(scenarios::builtin::TUNE).unwrap()
    }

    #[test]
    fn the_built_in_tune_file_is_valid_and_starts_from_the_papers_gains() {
        let f = file();
        f.validate().unwrap();
        let s = scenarios::builtin::get("paper-row-1.2").unwrap().unwrap();
        let doc = serde_json::to_value(&s).unwrap();
        let x = f.unit_of(&doc);
        let values = f.values_of(&x);
        let get = |name: &str| {
            values
                .iter()
                .find(|(p, _)| p.ends_with(name))
                .and_then(|(_, v)| v.as_f64())
                .unwrap()
        };
        assert_eq!(get(".kp"), 0.2);
        assert_eq!(get(".kd"), 0.2);
        assert_eq!(get(".lt_m"), 1.0);
        assert_eq!(get(".stationary_angle_deg"), 7.0);
    }

    #[test]
    fn bad_tune_files_name_the_field() {
        let mut f = file();
        f.params[1].hi = f.params[1].lo;
        assert_eq!(f.validate().unwrap_err().field, "params[1]");
        let mut f = file();
        f.holdout.first_seed = 3;
        assert_eq!(f.validate().unwrap_err().field, "holdout.first_seed");
        let mut f = file();
        f.targets[1].label = "0.3".into();
        assert_eq!(f.validate().unwrap_err().field, "targets[1].label");
        let mut f = file();
        f.search.sigma0 = f64::NAN;
        assert_eq!(f.validate().unwrap_err().field, "search.sigma0");
    }

    /// Caught: `first_seed = u64::MAX` (or the holdout's) wrapped to seeds 0, 1, … in a
    /// release build and panicked in a debug one.
    #[test]
    fn seeds_past_the_largest_u64_are_refused_naming_the_field() {
        let mut f = file();
        f.first_seed = u64::MAX;
        let e = f.validate().unwrap_err();
        assert_eq!(e.field, "first_seed");
        assert_eq!(e.value, u64::MAX.to_string());
        let mut f = file();
        f.holdout.first_seed = u64::MAX - 1;
        let e = f.validate().unwrap_err();
        assert_eq!(e.field, "holdout.first_seed");
        assert!(e.to_string().contains(&(u64::MAX - 1).to_string()), "{e}");
        // The last seed may be the largest itself.
        let mut f = file();
        f.holdout.first_seed = u64::MAX - u64::from(f.holdout.seeds - 1);
        f.validate().unwrap();
        // Overlap is still found with inclusive ends: search seeds 1–6, held out 6–21.
        let mut f = file();
        f.holdout.first_seed = 6;
        assert_eq!(f.validate().unwrap_err().field, "holdout.first_seed");
        f.holdout.first_seed = 7;
        f.validate().unwrap();
    }

    fn summary(rms_m: f64) -> Summary {
        let stat = crate::world::metrics::OffsetStat {
            n: 100,
            rms_m: Some(rms_m),
            mean_m: Some(0.0),
            max_min_m: Some(4.0 * rms_m),
            max_abs_m: Some(2.0 * rms_m),
        };
        Summary {
            scenario: "t".into(),
            seed: 1,
            sim_time_s: 60.0,
            finished: true,
            distance_m: 40.0,
            metrics: crate::world::run::Metrics {
                xte_gps: stat,
                true_offset: stat,
            },
            counts: crate::world::run::Counts::default(),
            events: crate::world::events::Events::default(),
            wheels: crate::world::wheel_stats::WheelSummary::default(),
            planting: crate::world::planting::PlantingSummary::default(),
            iso_12188: crate::world::iso::IsoReport::default(),
        }
    }

    fn refs(v: &[Summary]) -> Vec<&Summary> {
        v.iter().collect()
    }

    #[test]
    fn an_improvement_within_the_seeds_noise_is_not_taken() {
        let spec = file().objective;
        let runs = |v: &[f64]| v.iter().map(|&r| summary(r)).collect::<Vec<_>>();
        let start = runs(&[0.020, 0.015, 0.030, 0.018]);
        // Better by 1 mm on every seed: a clear gain.
        let better = runs(&[0.019, 0.014, 0.029, 0.017]);
        // Better on average by 0.25 mm, but worse on half of the seeds.
        let noisy = runs(&[0.015, 0.019, 0.026, 0.022]);
        let (taken, gain, se) =
            significant_improvement(&spec, (&refs(&start), None), (&refs(&better), None));
        assert!(taken && gain > 0.0 && se < 1e-9, "{gain} {se}");
        let (taken, _, _) =
            significant_improvement(&spec, (&refs(&start), None), (&refs(&noisy), None));
        assert!(!taken);
        let (taken, gain, _) =
            significant_improvement(&spec, (&refs(&better), None), (&refs(&start), None));
        assert!(!taken && gain < 0.0);
    }

    /// Caught: a run without samples had an RMS of 0, the best objective there is.
    #[test]
    fn a_candidate_with_a_run_without_samples_ranks_last() {
        let spec = file().objective;
        let good = [summary(0.02), summary(0.03)];
        let mut empty = [summary(0.02), summary(0.03)];
        empty[1].metrics.true_offset = crate::world::metrics::Accumulator::default().stat();
        empty[1].metrics.xte_gps = empty[1].metrics.true_offset;
        let (g, e) = (
            objective(&spec, &refs(&good), None),
            objective(&spec, &refs(&empty), None),
        );
        assert!(g.value_m.is_some() && e.value_m.is_none(), "{e:?}");
        assert!(e.rank_m() > g.rank_m());
        assert_eq!(
            e.off_track_runs, 1,
            "a run without samples was never on the track"
        );
        let (taken, _, _) =
            significant_improvement(&spec, (&refs(&good), None), (&refs(&empty), None));
        assert!(!taken);
        let (taken, _, _) =
            significant_improvement(&spec, (&refs(&empty), None), (&refs(&good), None));
        assert!(taken, "a best with a value beats a start without one");
    }

    /// A run of `max_abs_m` largest offset finishing at `t_s`.
    fn timed(max_abs_m: f64, t_s: f64) -> Summary {
        let mut s = summary(max_abs_m / 2.0);
        s.sim_time_s = t_s;
        s
    }

    /// The time-weighted objective on a closed form: two seeds, the largest offsets 0.10
    /// and 0.14 m (mean 0.12, SD 0.04/√2), max−min 4·RMS = 2·max (0.20, 0.28: mean
    /// 0.24), times 33 and 36 s against 30 s at constant speed on both seeds (ratios 1.1
    /// and 1.2: mean 1.15), weight 0.7 m: 0.12 + 0.5·0.028284 + 0.1·0.24 + 0.7·0.15.
    #[test]
    fn the_time_weighted_objective_is_its_closed_form() {
        let spec = ObjectiveSpec {
            metric: MetricKind::TrueMax,
            k_std: 0.5,
            w_max_min: 0.1,
            off_track_m: 0.25,
            off_track_penalty_m: 0.5,
            field_time: Some(FieldTimeSpec { weight_m: 0.7 }),
        };
        let runs = [timed(0.10, 33.0), timed(0.14, 36.0)];
        let reference = [timed(0.20, 30.0), timed(0.22, 30.0)];
        let o = objective(&spec, &refs(&runs), Some(&refs(&reference)));
        let std = 0.04 / 2f64.sqrt();
        let want = 0.12 + 0.5 * std + 0.1 * 0.24 + 0.7 * 0.15;
        assert!((o.value_m.unwrap() - want).abs() < 1e-12, "{o:?} {want}");
        assert!((o.time_ratio.unwrap() - 1.15).abs() < 1e-12);
        // Without the constant-speed runs (or with too few) a time term has no value.
        assert_eq!(objective(&spec, &refs(&runs), None).value_m, None);
        assert_eq!(
            objective(&spec, &refs(&runs), Some(&refs(&reference[..1]))).value_m,
            None
        );
        // A run off the track (0.30 m > 0.25 m) pays its penalty on top: half the runs.
        let off = [timed(0.10, 33.0), timed(0.30, 36.0)];
        let o = objective(&spec, &refs(&off), Some(&refs(&reference)));
        let std = 0.2 / 2f64.sqrt();
        let want = 0.2 + 0.5 * std + 0.1 * 0.4 + 0.5 * 0.5 + 0.7 * 0.15;
        assert!((o.value_m.unwrap() - want).abs() < 1e-12, "{o:?} {want}");
        // The same runs at the constant speed's time cost nothing: the tracking alone.
        let tracking = ObjectiveSpec {
            field_time: None,
            ..spec
        };
        let same = objective(&spec, &refs(&reference), Some(&refs(&reference)));
        let alone = objective(&tracking, &refs(&reference), None);
        assert_eq!(same.value_m, alone.value_m);
        assert_eq!(alone.time_ratio, None);
    }

    /// With a time term the paired test weighs each seed's time: a candidate 2 cm better
    /// on every seed but 10 % slower, at 0.7 m a field time, is 5 cm worse, and is not
    /// taken over the start.
    #[test]
    fn the_significance_test_pairs_the_time_term_on_seeds() {
        let spec = ObjectiveSpec {
            metric: MetricKind::TrueMax,
            k_std: 0.0,
            w_max_min: 0.0,
            off_track_m: 0.25,
            off_track_penalty_m: 0.5,
            field_time: Some(FieldTimeSpec { weight_m: 0.7 }),
        };
        let reference = [timed(0.20, 30.0), timed(0.22, 40.0), timed(0.18, 35.0)];
        let start = [timed(0.15, 30.0), timed(0.16, 40.0), timed(0.14, 35.0)];
        let slower = [timed(0.13, 33.0), timed(0.14, 44.0), timed(0.12, 38.5)];
        let r = refs(&reference);
        let (taken, gain, se) =
            significant_improvement(&spec, (&refs(&start), Some(&r)), (&refs(&slower), Some(&r)));
        assert!(
            !taken && (gain + 0.05).abs() < 1e-12 && se < 1e-9,
            "{gain} {se}"
        );
        let (taken, gain, _) =
            significant_improvement(&spec, (&refs(&slower), Some(&r)), (&refs(&start), Some(&r)));
        assert!(taken && (gain - 0.05).abs() < 1e-12, "{gain}");
    }

    /// The seedlings' metric has no max−min: weighing one is refused, naming the field, and
    /// a bad time weight is too.
    #[test]
    fn the_seedlings_metric_and_the_time_weight_are_checked() {
        let mut f = file();
        f.objective.metric = MetricKind::Seedlings;
        assert_eq!(f.validate().unwrap_err().field, "objective.w_max_min");
        f.objective.w_max_min = 0.0;
        f.validate().unwrap();
        let mut s = summary(0.02);
        s.planting.offset_rms_m = Some(0.031);
        let o = objective(&f.objective, &[&s], None);
        assert_eq!(o.mean_rms_m, Some(0.031));
        assert!((o.value_m.unwrap() - 0.031).abs() < 1e-15, "{o:?}");
        f.objective.field_time = Some(FieldTimeSpec { weight_m: -1.0 });
        let e = f.validate().unwrap_err();
        assert_eq!(
            (e.field.as_str(), e.value.as_str()),
            ("objective.field_time.weight_m", "-1")
        );
    }

    /// The constant-speed reference keeps a candidate's other values and drops the speed
    /// law's, which do nothing while it is off.
    #[test]
    fn the_reference_is_the_candidate_at_constant_speed() {
        let values = vec![
            ("controller.guidance.kp".to_string(), Value::from(0.4)),
            (
                "controller.speed.min_fraction".to_string(),
                Value::from(0.6),
            ),
        ];
        assert_eq!(
            reference_values(&values),
            [
                ("controller.guidance.kp".to_string(), Value::from(0.4)),
                ("controller.speed.enabled".to_string(), Value::Bool(false)),
            ]
        );
    }

    /// Caught: `grid_levels = 50` on the built-in's 5 parameters asked for 312,500,000
    /// cells, held in memory (and more levels or parameters overflowed `levels.pow`); any
    /// number of parameters was taken, CMA-ES's covariance growing with their square, and
    /// one path could be searched twice.
    #[test]
    fn grids_and_parameters_past_what_fits_in_memory_are_refused() {
        let mut f = file();
        f.grid_levels = 50;
        let e = f.validate().unwrap_err();
        assert_eq!((e.field.as_str(), e.value.as_str()), ("grid_levels", "50"));
        assert!(grid_points(5, 50).is_empty());
        assert!(grid_points(64, 50).is_empty());
        f.grid_levels = 10;
        f.validate().unwrap();
        assert_eq!(grid_points(5, 10).len(), 100_000);
        let mut f = file();
        let p = f.params[0].clone();
        f.params = (0..=MAX_PARAMS)
            .map(|i| ParamSpec {
                path: format!("{}{i}", p.path),
                ..p.clone()
            })
            .collect();
        assert_eq!(f.validate().unwrap_err().field, "params");
        let mut f = file();
        f.params[3].path = f.params[1].path.clone();
        let e = f.validate().unwrap_err();
        assert_eq!(e.field, "params[3].path");
        assert_eq!(e.value, "controller.guidance.kp");
    }

    /// The built-in tune file searches the target-angle PID's own space, and every law's
    /// space lies inside what its validation accepts, at both ends.
    #[test]
    fn each_law_brings_its_search_space() {
        let f = file();
        assert_eq!(law_params(&[LawKind::TargetAnglePid; 3]).unwrap(), f.params);
        for law in LawKind::ALL {
            let params = law_params(&[law]).unwrap();
            assert!(!params.is_empty());
            let base = scenarios::builtin::get("paper-row-0.7").unwrap().unwrap();
            let mut doc = serde_json::to_value(&base).unwrap();
            crate::lab::sweep::set_path(
                &mut doc,
                "controller.guidance.law",
                Value::from(law.as_str()),
            )
            .unwrap();
            for p in &params {
                for v in [p.lo, p.hi] {
                    let s = crate::lab::sweep::scenario_with_values(
                        &doc,
                        &[(p.path.clone(), Value::from(v))],
                    );
                    assert!(s.is_ok(), "{law:?} {} = {v}: {:?}", p.path, s.err());
                }
            }
        }
        let e = law_params(&[LawKind::Stanley, LawKind::Lqr]).unwrap_err();
        assert_eq!(e.field, "targets[1]");
        assert!(e.value.contains("lqr"), "{e}");
    }

    #[test]
    fn grids_cover_the_box() {
        let g = grid_points(3, 3);
        assert_eq!(g.len(), 27);
        assert!(g.contains(&vec![0.0, 0.5, 1.0]));
        let distinct: std::collections::BTreeSet<String> =
            g.iter().map(|p| format!("{p:?}")).collect();
        assert_eq!(distinct.len(), 27);
    }

    #[test]
    fn schedules_sort_by_speed() {
        let p = |v: f64| GainPoint {
            speed_mps: v,
            lt_m: 1.0,
            kp: v,
            ki: 0.0,
            kd: 0.5,
            stationary_angle_deg: 7.0,
        };
        let s = schedule_of(vec![p(1.2), p(0.3), p(0.7)]);
        s.validate().unwrap();
        assert_eq!(s.points[0].speed_mps, 0.3);
        assert!((s.at(0.5).kp - 0.5).abs() < 1e-12);
    }
}
