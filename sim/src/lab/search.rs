//! A tune target's search: CMA-ES over the unit box of its parameters, scored by the tune
//! file's robust objective on a source of runs ([`Runs`]); the significance test that
//! decides between the start and the best found; the full grid, for comparison; the
//! tuned gain point the schedule takes.
//!
//! Here, not in the binary, so that tests and Python reach the search. The runs come
//! through [`Runs`], so that where they are kept (`paddysim tune` caches them in
//! `<label>/evaluations.jsonl`, so a stopped tune resumes) is the caller's business, and
//! what is said while it searches goes to the caller's `on` ([`SearchEvent`]).

use crate::lab::optimize::Cmaes;
use crate::lab::sweep;
use crate::lab::sweep::SeedStat;
use crate::lab::tune::{self, Objective, TuneFile};
use crate::lab::verification::{GridResult, Scored, Verified};
use crate::world::run::Summary;
use controller::schedule::GainPoint;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::HashSet;

/// A candidate: (field path, value) pairs set on the target's base scenario.
pub type Values = Vec<(String, Value)>;

/// Where a search's runs come from.
pub trait Runs {
    /// What a run that cannot be made (or kept) fails with.
    type Error;

    /// The summaries of every candidate on `seeds` seeds from `first_seed`, per
    /// candidate, in seed order: a run made before (the same values, the same seed) may be
    /// served again, as common random numbers make it the same run.
    fn evaluate(
        &mut self,
        base: &Value,
        candidates: &[Values],
        seeds: u32,
        first_seed: u64,
    ) -> Result<Vec<Vec<Summary>>, Self::Error>;
}

/// The key of one run (a candidate on a seed): what a cache of runs is looked up by, and
/// what the search counts distinct runs by.
pub fn run_key(values: &[(String, Value)], seed: u64) -> String {
    format!(
        "{}#{seed}",
        serde_json::to_string(values).unwrap_or_default()
    )
}

/// One generation of a search, as `search.json` records it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Generation {
    /// Its number, from 1.
    pub generation: u32,
    /// CMA-ES's step size after it.
    pub sigma: f64,
    /// The lowest objective found so far, m.
    pub best_objective_m: Option<f64>,
    /// The values that found it.
    pub best_values: Values,
    /// Distinct runs (candidate, seed) so far.
    pub runs_so_far: usize,
}

/// A target's search, as `<label>/search.json` holds it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SearchResult {
    /// The target's label.
    pub label: String,
    /// The soil it is tuned on.
    pub soil: String,
    /// Its speed, m/s.
    pub speed_mps: f64,
    /// The target's own gains (the paper's for the built-ins), on the search's seeds.
    pub start: Scored,
    /// The lowest objective found.
    pub best: Scored,
    /// What the schedule takes: `best` if it beats `start` beyond the seeds' noise, else
    /// `start`.
    pub chosen: Scored,
    /// Objective of `start` minus that of `best`, m.
    pub improvement_m: f64,
    /// Standard error of the paired per-seed RMS differences, m.
    pub improvement_se_m: f64,
    /// The generations run.
    pub generations: Vec<Generation>,
    /// Distinct runs (candidate, seed) the search needed.
    pub runs: usize,
    /// Whether the step size fell below [`CONVERGED_SIGMA`] before the last generation.
    pub converged: bool,
}

/// The step size below which a search stops: the candidates no longer differ.
pub const CONVERGED_SIGMA: f64 = 2e-3;

/// What a search says while it runs.
pub enum SearchEvent<'a> {
    /// A generation is done; `start` is the target's own gains.
    Generation {
        /// The generation.
        generation: &'a Generation,
        /// The start, for comparison.
        start: &'a Scored,
    },
    /// The best against the start ([`tune::significant_improvement`]).
    Decided {
        /// Objective of the start minus that of the best, m.
        gain_m: f64,
        /// The paired standard error, m.
        se_m: f64,
        /// Whether the best is taken.
        significant: bool,
    },
}

/// The batch of runs for `candidates`: the candidates, then (with a time term) each
/// distinct constant-speed reference once; and for each candidate the index of its
/// reference among those.
fn with_references(file: &TuneFile, candidates: &[Values]) -> (Vec<Values>, Vec<Option<usize>>) {
    let mut batch = candidates.to_vec();
    if file.objective.field_time.is_none() {
        return (batch, vec![None; candidates.len()]);
    }
    let mut references: Vec<Values> = Vec::new();
    let mut index = Vec::with_capacity(candidates.len());
    for c in candidates {
        let r = tune::reference_values(c);
        let i = references.iter().position(|x| *x == r).unwrap_or_else(|| {
            references.push(r);
            references.len() - 1
        });
        index.push(Some(i));
    }
    batch.extend(references);
    (batch, index)
}

/// A candidate's runs on the search's seeds and, with a time term, its constant-speed
/// reference's.
type CandidateRuns = (Vec<Summary>, Option<Vec<Summary>>);

/// References to runs, as the objective takes them.
fn refs(runs: &[Summary]) -> Vec<&Summary> {
    runs.iter().collect()
}

/// The objective of a candidate's runs and its reference's.
fn objective_of(file: &TuneFile, runs: &[Summary], reference: Option<&[Summary]>) -> Objective {
    let reference: Option<Vec<&Summary>> = reference.map(|r| r.iter().collect());
    file.objective_with(&runs.iter().collect::<Vec<_>>(), reference.as_deref())
}

/// A search under way: the tune file, the target's base, its runs and the distinct runs
/// it has touched.
struct Searching<'a, R> {
    file: &'a TuneFile,
    base: &'a Value,
    runs: &'a mut R,
    touched: HashSet<String>,
}

impl<R: Runs> Searching<'_, R> {
    /// The runs of each candidate on the search's seeds and, with a time term, those of
    /// its constant-speed reference ([`tune::reference_values`]; each distinct reference
    /// once), all in one batch, their runs counted.
    fn runs_with_reference(
        &mut self,
        candidates: &[Values],
    ) -> Result<Vec<CandidateRuns>, R::Error> {
        let f = self.file;
        let (batch, reference_of) = with_references(f, candidates);
        let mut runs = self
            .runs
            .evaluate(self.base, &batch, f.seeds, f.first_seed)?;
        for c in &batch {
            for k in 0..f.seeds {
                self.touched.insert(run_key(c, f.first_seed + u64::from(k)));
            }
        }
        let references: Vec<Vec<Summary>> = runs.split_off(candidates.len());
        Ok(runs
            .into_iter()
            .zip(reference_of)
            .map(|(r, i)| (r, i.map(|i| references[i].clone())))
            .collect())
    }

    /// The objective of each candidate on the search's seeds, its runs counted.
    fn score(&mut self, candidates: &[Values]) -> Result<Vec<Objective>, R::Error> {
        let f = self.file;
        Ok(self
            .runs_with_reference(candidates)?
            .iter()
            .map(|(r, reference)| objective_of(f, r, reference.as_deref()))
            .collect())
    }

    /// The runs of one candidate on the search's seeds, and its reference's.
    fn runs_of(&mut self, values: &Values) -> Result<CandidateRuns, R::Error> {
        Ok(self
            .runs_with_reference(std::slice::from_ref(values))?
            .remove(0))
    }

    /// The generations from the start `x0`: the best found, the generations and whether
    /// the search converged.
    fn generations(
        &mut self,
        x0: &[f64],
        start: &Scored,
        seed: u64,
        on: &mut dyn FnMut(SearchEvent<'_>),
    ) -> Result<(Scored, Vec<Generation>, bool), R::Error> {
        let f = self.file;
        let mut best = start.clone();
        let mut es = Cmaes::new(x0, f.search.sigma0, f.search.population as usize, seed);
        let mut generations = Vec::new();
        for g in 0..f.search.generations {
            let cands = es.ask();
            let values: Vec<Values> = cands.iter().map(|c| f.values_of(&c.x)).collect();
            let objs = self.score(&values)?;
            let fitness: Vec<f64> = objs
                .iter()
                .zip(&cands)
                .map(|(o, c)| o.rank_m() + c.penalty)
                .collect();
            for (v, o) in values.iter().zip(&objs) {
                if o.rank_m() < best.objective.rank_m() {
                    best = Scored {
                        values: v.clone(),
                        objective: *o,
                    };
                }
            }
            es.tell(&fitness);
            generations.push(Generation {
                generation: g + 1,
                sigma: es.sigma(),
                best_objective_m: best.objective.value_m,
                best_values: best.values.clone(),
                runs_so_far: self.touched.len(),
            });
            on(SearchEvent::Generation {
                generation: generations.last().expect("just pushed"),
                start,
            });
            if es.sigma() < CONVERGED_SIGMA {
                return Ok((best, generations, true));
            }
        }
        Ok((best, generations, false))
    }
}

/// Search the gains of target `index` of `file` from its own (`base`, the target's
/// resolved scenario as JSON, at `speed_mps`): CMA-ES seeded from the file's search seed
/// and the target's index, then the best kept only if it beats the start beyond the
/// seeds' noise.
pub fn search<R: Runs>(
    file: &TuneFile,
    index: usize,
    base: &Value,
    speed_mps: f64,
    runs: &mut R,
    on: &mut dyn FnMut(SearchEvent<'_>),
) -> Result<SearchResult, R::Error> {
    let t = &file.targets[index];
    let mut s = Searching {
        file,
        base,
        runs,
        touched: HashSet::new(),
    };
    let x0 = file.unit_of(base);
    let start_values = file.values_of(&x0);
    let start_obj = s.score(std::slice::from_ref(&start_values))?[0];
    let start = Scored {
        values: start_values,
        objective: start_obj,
    };
    let seed = crate::world::rng::derive_seed(file.search.seed, index as u64, "tune.target");
    let (best, generations, converged) = s.generations(&x0, &start, seed, on)?;
    // Keep the start unless the best is better by more than the seeds' noise.
    let (start_runs, start_reference) = s.runs_of(&start.values)?;
    let (best_runs, best_reference) = s.runs_of(&best.values)?;
    let (start_ref, best_ref) = (
        start_reference.as_deref().map(refs),
        best_reference.as_deref().map(refs),
    );
    let (significant, gain_m, se_m) = tune::significant_improvement(
        &file.objective,
        (&refs(&start_runs), start_ref.as_deref()),
        (&refs(&best_runs), best_ref.as_deref()),
    );
    on(SearchEvent::Decided {
        gain_m,
        se_m,
        significant,
    });
    let chosen = if significant {
        best.clone()
    } else {
        start.clone()
    };
    Ok(SearchResult {
        label: t.label.clone(),
        soil: t.soil.clone(),
        speed_mps,
        start,
        best,
        chosen,
        improvement_m: gain_m,
        improvement_se_m: se_m,
        generations,
        runs: s.touched.len(),
        converged,
    })
}

/// The candidates of the full grid of `file` (its `grid_levels` per parameter).
pub fn grid_candidates(file: &TuneFile) -> Vec<Values> {
    tune::grid_points(file.params.len(), file.grid_levels)
        .iter()
        .map(|x| file.values_of(x))
        .collect()
}

/// Cells of the grid run per batch, so that a caller's cache keeps what is done and a stop
/// loses little.
const GRID_CHUNK: usize = 64;

/// The full grid's best (`candidates` from [`grid_candidates`]) on the search's seeds,
/// beside the search's best objective `search_best`; `None` for an empty grid.
pub fn grid<R: Runs>(
    file: &TuneFile,
    base: &Value,
    candidates: &[Values],
    runs: &mut R,
    search_best: Option<f64>,
) -> Result<Option<GridResult>, R::Error> {
    let mut best: Option<Scored> = None;
    for chunk in candidates.chunks(GRID_CHUNK) {
        let (batch, reference_of) = with_references(file, chunk);
        let mut done = runs.evaluate(base, &batch, file.seeds, file.first_seed)?;
        let references = done.split_off(chunk.len());
        for ((v, r), i) in chunk.iter().zip(&done).zip(reference_of) {
            let o = objective_of(file, r, i.map(|i| references[i].as_slice()));
            if best
                .as_ref()
                .is_none_or(|b| o.rank_m() < b.objective.rank_m())
            {
                best = Some(Scored {
                    values: v.clone(),
                    objective: o,
                });
            }
        }
    }
    Ok(best.map(|best| GridResult {
        levels: file.grid_levels,
        runs: candidates.len() * file.seeds as usize,
        best,
        search_best_objective_m: search_best,
    }))
}

/// A target's base (the resolved scenario as JSON) with the search's chosen values set:
/// what a law without a gain schedule is verified with.
pub fn tuned_base(base: &Value, r: &SearchResult) -> Result<Value, String> {
    let mut doc = base.clone();
    for (p, v) in &r.chosen.values {
        sweep::set_path(&mut doc, p, v.clone()).map_err(|e| format!("{p}: {e}"))?;
    }
    Ok(doc)
}

/// The tuned gain point of a target: its base (the resolved scenario as JSON) with the
/// search's chosen values set.
pub fn tuned_point(base: &Value, r: &SearchResult) -> Result<GainPoint, String> {
    let doc = tuned_base(base, r)?;
    let s: scenarios::Scenario = serde_json::from_value(doc).map_err(|e| e.to_string())?;
    Ok(tune::gain_point(&s))
}

/// The tuned gain points by soil, each soil's in target order: what each soil's schedule
/// ([`tune::schedule_of`]) is made of. `bases[i]` is target `i`'s resolved scenario as
/// JSON, `searches[i]` its search.
pub fn points_by_soil(
    file: &TuneFile,
    searches: &[SearchResult],
    bases: &[&Value],
) -> Result<std::collections::BTreeMap<String, Vec<GainPoint>>, String> {
    let mut by_soil: std::collections::BTreeMap<String, Vec<GainPoint>> = Default::default();
    for ((t, r), base) in file.targets.iter().zip(searches).zip(bases) {
        by_soil
            .entry(t.soil.clone())
            .or_default()
            .push(tuned_point(base, r)?);
    }
    Ok(by_soil)
}

/// Runs made afresh on the sweep engine and kept nowhere: a verification's held-out runs,
/// which no later search asks for again.
pub struct FreshRuns {
    /// Worker threads (all cores when `None`).
    pub threads: Option<usize>,
}

impl Runs for FreshRuns {
    type Error = String;

    fn evaluate(
        &mut self,
        base: &Value,
        candidates: &[Values],
        seeds: u32,
        first_seed: u64,
    ) -> Result<Vec<Vec<Summary>>, String> {
        let plan = tune::plan_of(base, candidates, seeds, first_seed);
        let jobs: Vec<usize> = (0..plan.jobs()).collect();
        let done = std::sync::Mutex::new(Vec::new());
        sweep::run_jobs(&plan, &jobs, self.threads, |r| {
            if let Ok(mut d) = done.lock() {
                d.push(r);
            }
        })
        .map_err(|e| format!("thread pool: {e}"))?;
        let mut out = vec![Vec::new(); candidates.len()];
        let mut results = done
            .into_inner()
            .map_err(|_| "a worker panicked".to_string())?
            .into_iter()
            .map(|r| r.map_err(|(j, e)| format!("job {j}: {e}")))
            .collect::<Result<Vec<_>, _>>()?;
        results.sort_by_key(|r| r.job);
        for r in results {
            out[plan.job(r.job).0].push(r.summary);
        }
        Ok(out)
    }
}

/// A candidate (`values` on the target's `base`) on the tune file's held-out seeds and,
/// for a time term, the same seeds at constant speed ([`tune::reference_values`]): the
/// verification of a time-weighted search, whose objective needs both.
pub fn verify_on_holdout<R: Runs>(
    file: &TuneFile,
    base: &Value,
    values: &Values,
    runs: &mut R,
) -> Result<Verified, R::Error> {
    let (batch, reference_of) = with_references(file, std::slice::from_ref(values));
    let mut done = runs.evaluate(base, &batch, file.holdout.seeds, file.holdout.first_seed)?;
    let references = done.split_off(1);
    let s = &done[0];
    let stat = |f: &dyn Fn(&Summary) -> Option<f64>| {
        SeedStat::of_present(&s.iter().map(f).collect::<Vec<_>>())
    };
    Ok(Verified {
        xte_rms: stat(&|x| x.metrics.xte_gps.rms_m),
        true_rms: stat(&|x| x.metrics.true_offset.rms_m),
        true_max_min: stat(&|x| x.metrics.true_offset.max_min_m),
        objective: objective_of(file, s, reference_of[0].map(|i| references[i].as_slice())),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    /// Runs kept in memory, each made once: what a test or Python gives the search instead
    /// of `paddysim tune`'s file cache.
    #[derive(Default)]
    struct MemoryRuns {
        made: HashMap<String, Summary>,
        asked: usize,
    }

    impl Runs for MemoryRuns {
        type Error = String;

        fn evaluate(
            &mut self,
            base: &Value,
            candidates: &[Values],
            seeds: u32,
            first_seed: u64,
        ) -> Result<Vec<Vec<Summary>>, String> {
            let plan = tune::plan_of(base, candidates, seeds, first_seed);
            let mut out = vec![Vec::new(); candidates.len()];
            for job in 0..plan.jobs() {
                let (cell, seed) = plan.job(job);
                self.asked += 1;
                let key = run_key(&candidates[cell], seed);
                if !self.made.contains_key(&key) {
                    let r = sweep::run_job(&plan, job)?;
                    self.made.insert(key.clone(), r.summary);
                }
                out[cell].push(self.made[&key].clone());
            }
            Ok(out)
        }
    }

    fn small_tune() -> (TuneFile, Value) {
        let file: TuneFile = serde_json::from_str(
            r#"{
              "targets": [{"label": "0.7", "base": "paper-row-0.7",
                           "set": {"controller.field.row_length_m": 6.0, "run.duration_s": 6.0}}],
              "params": [{"path": "controller.guidance.kp", "lo": 0.0, "hi": 2.0}],
              "seeds": 1,
              "first_seed": 1,
              "objective": {"metric": "true", "k_std": 1.0, "w_max_min": 0.1,
                            "off_track_m": 0.25, "off_track_penalty_m": 0.5},
              "search": {"generations": 1, "population": 2, "sigma0": 0.3, "seed": 1},
              "holdout": {"seeds": 1, "first_seed": 101}
            }"#,
        )
        .unwrap();
        file.validate().unwrap();
        let t = &file.targets[0];
        let base = sweep::load_base(&t.base, std::path::Path::new(".")).unwrap();
        let set: Values = t.set.iter().map(|(p, v)| (p.clone(), v.clone())).collect();
        let s = sweep::scenario_with_values(&serde_json::to_value(&base).unwrap(), &set).unwrap();
        (file, serde_json::to_value(&s).unwrap())
    }

    /// The search runs from the library on any source of runs: the start, one generation
    /// of two candidates, then the start and the best again (served from memory), and it
    /// counts each distinct run once.
    #[test]
    fn a_search_runs_on_runs_kept_in_memory() {
        let (file, base) = small_tune();
        let mut runs = MemoryRuns::default();
        let mut events = Vec::new();
        let r = search(&file, 0, &base, 0.7, &mut runs, &mut |e| {
            events.push(matches!(e, SearchEvent::Generation { .. }));
        })
        .unwrap();
        assert_eq!(events, [true, false], "one generation, then the decision");
        assert_eq!(r.generations.len(), 1);
        assert_eq!(r.runs, runs.made.len(), "distinct runs, as made");
        assert_eq!(runs.asked, 1 + 2 + 1 + 1);
        assert!(r.chosen.values == r.start.values || r.chosen.values == r.best.values);
        let points = points_by_soil(&file, std::slice::from_ref(&r), &[&base]).unwrap();
        assert_eq!(points["default"].len(), 1);
    }

    /// A time-weighted search on `ditch-crossing` (shortened to the ditch's first metres):
    /// the candidates' constant-speed reference, the same for all as they differ only in
    /// the law's values, is run once per seed, and every objective carries its time ratio;
    /// the held-out verification pairs the same way.
    #[test]
    fn a_time_weighted_search_runs_the_constant_speed_reference_once() {
        let (mut file, _) = small_tune();
        file.targets[0].base = "ditch-crossing".into();
        file.targets[0].set = [
            ("controller.field.row_length_m", Value::from(20.0)),
            ("run.speed_mps", Value::from(1.2)),
            ("controller.speed.enabled", Value::Bool(true)),
        ]
        .into_iter()
        .map(|(p, v)| (p.to_string(), v))
        .collect();
        file.params = vec![tune::ParamSpec {
            path: "controller.speed.min_fraction".into(),
            lo: 0.3,
            hi: 0.9,
        }];
        file.objective.metric = tune::MetricKind::TrueMax;
        file.objective.field_time = Some(tune::FieldTimeSpec { weight_m: 0.7 });
        file.validate().unwrap();
        let t = &file.targets[0];
        let base = sweep::load_base(&t.base, std::path::Path::new(".")).unwrap();
        let set: Values = t.set.iter().map(|(p, v)| (p.clone(), v.clone())).collect();
        let s = sweep::scenario_with_values(&serde_json::to_value(&base).unwrap(), &set).unwrap();
        let base = serde_json::to_value(&s).unwrap();
        let mut runs = MemoryRuns::default();
        let r = search(&file, 0, &base, 1.2, &mut runs, &mut |_| {}).unwrap();
        let reference = run_key(&tune::reference_values(&r.start.values), 1);
        assert!(runs.made.contains_key(&reference));
        // The start, two candidates and the one reference: four distinct runs at most.
        assert!(r.runs <= 4 && r.runs == runs.made.len(), "{}", r.runs);
        let ratio = r.start.objective.time_ratio.unwrap();
        assert!(ratio >= 1.0, "the law only slows the machine: {ratio}");
        let v = verify_on_holdout(&file, &base, &r.chosen.values, &mut runs).unwrap();
        assert!(v.objective.value_m.is_some() && v.objective.time_ratio.is_some());
        assert!(runs
            .made
            .contains_key(&run_key(&tune::reference_values(&r.chosen.values), 101)));
    }

    /// A tune file without params on a Stanley target searches Stanley's own space, from
    /// the law's defaults, and its chosen values set on the base make a valid scenario.
    #[test]
    fn a_stanley_target_searches_the_laws_space() {
        let (mut file, mut base) = small_tune();
        sweep::set_path(&mut base, "controller.guidance.law", Value::from("stanley")).unwrap();
        file.params = tune::law_params(&[controller::guidance::LawKind::Stanley]).unwrap();
        file.validate().unwrap();
        assert!(file
            .params
            .iter()
            .all(|p| p.path.starts_with("controller.guidance.stanley.")));
        let mut runs = MemoryRuns::default();
        let r = search(&file, 0, &base, 0.7, &mut runs, &mut |_| {}).unwrap();
        let start: Vec<f64> = r
            .start
            .values
            .iter()
            .map(|(_, v)| v.as_f64().unwrap())
            .collect();
        let d = controller::guidance::stanley::StanleyConfig::default();
        // The start is the defaults, on the box's grid of 1/10,000 of each range.
        for ((x, want), p) in start
            .iter()
            .zip([d.cross_track_gain_per_s, d.softening_speed_mps])
            .zip(&file.params)
        {
            assert!((x - want).abs() <= 1e-4 * (p.hi - p.lo), "{x} {want}");
        }
        let tuned = tuned_base(&base, &r).unwrap();
        let s: scenarios::Scenario = serde_json::from_value(tuned).unwrap();
        scenarios::validate::validate(&s).unwrap();
        assert_eq!(
            s.controller.guidance.law,
            controller::guidance::LawKind::Stanley
        );
    }
}
