//! The calibration's objective: a proper score of single observed trials under the
//! simulated machine (design, issue 25 §3 "Objective").
//!
//! Per cell `c`, the candidate's `S` runs on the search's seeds (common random numbers)
//! that finished with every scored metric give `y_cj = ln(metrics)`; the `k_c` others
//! (diverged, unfinished, no sample) give the off-track mass `π̂_c = (k_c + ½)/(S + 1)`.
//! The scale is pooled over a group's cells (a speed column of Table 1: one machine and
//! one set of gains), `Σ̂_v = Σ_c Σ_j (y_cj − ȳ_c)(y_cj − ȳ_c)ᵀ / ν`, `ν = n_v − K_v` (runs
//! minus cells), because a covariance from 8 seeds alone is too noisy to rank candidates.
//! One more trial is predicted by the Student t with `ν` degrees of freedom, location
//! `ȳ_c` and scale `Σ̂_v (1 + 1/n_c)`, the posterior predictive of a log-normal of unknown
//! mean and covariance; its heavy tails suit a loop near its delay limit. An observed
//! trial `z` (metres) scores `−ln(1 − π̂_c) − ln t_ν(ln z) + Σ ln z`: the last term is the
//! Jacobian back to metres, constant over candidates, kept so that the value is a true
//! log score (nats). A trial scores only the metrics it measured (the t's marginal).

use crate::world::run::Summary;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// A metric a trial may have measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[derive(schemars::JsonSchema)]
pub enum Metric {
    /// RMS of the cross-track error of the GPS fixes (the paper's XTE), m.
    Rms,
    /// Max−min of that error, m.
    MaxMin,
    /// RMS of the true offset, m.
    TrueRms,
    /// Max−min of the true offset, m.
    TrueMaxMin,
    /// Half of max − min of the true offset over the first row's second half: the
    /// zigzag's amplitude once the start is behind (the paper's stationary-angle findings),
    /// m.
    HalfAmplitude,
}

/// Every metric, in the order of [`Measured`]'s slots.
pub const METRICS: [Metric; 5] = [
    Metric::Rms,
    Metric::MaxMin,
    Metric::TrueRms,
    Metric::TrueMaxMin,
    Metric::HalfAmplitude,
];

/// A value per metric ([`METRICS`]' order), `None` where not measured, m.
pub type Measured = [Option<f64>; 5];

impl Metric {
    /// Its slot in [`Measured`].
    pub fn slot(self) -> usize {
        self as usize
    }

    /// Its column in a trials CSV.
    pub fn column(self) -> &'static str {
        match self {
            Metric::Rms => "xte_rms_m",
            Metric::MaxMin => "xte_max_min_m",
            Metric::TrueRms => "true_rms_m",
            Metric::TrueMaxMin => "true_max_min_m",
            Metric::HalfAmplitude => "half_amplitude_m",
        }
    }
}

/// What the objective scores.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[derive(schemars::JsonSchema)]
pub struct ObjectiveSpec {
    /// The metrics scored jointly (`["rms"]` gives the univariate t).
    pub metrics: Vec<Metric>,
}

impl Default for ObjectiveSpec {
    fn default() -> Self {
        ObjectiveSpec {
            metrics: vec![Metric::Rms, Metric::MaxMin],
        }
    }
}

/// One simulated run as the objective sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimRun {
    /// Its metrics, m.
    pub metrics: Measured,
    /// Whether it finished its plan without the divergence guard stopping it.
    pub completed: bool,
}

impl SimRun {
    /// A run's metrics from its summary.
    pub fn of(s: &Summary) -> SimRun {
        let (x, t) = (&s.metrics.xte_gps, &s.metrics.true_offset);
        let half = s
            .events
            .rows
            .first()
            .and_then(|r| r.second_half_half_amplitude_m);
        SimRun {
            metrics: [x.rms_m, x.max_min_m, t.rms_m, t.max_min_m, half],
            completed: s.finished && s.events.diverged.is_none(),
        }
    }
}

/// One observed trial of a cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trial {
    /// Its cell.
    pub cell: usize,
    /// What was measured, m.
    pub metrics: Measured,
    /// Its weight in the total (1 unless the data say otherwise).
    pub weight: f64,
    /// A finding instead of a measurement: the trial says only that a metric lay below or
    /// above a bound (the paper's "smooth at 6–8°", "a zigzag beyond 20 cm"). It scores
    /// `−ln π̂` with `π̂ = (k + ½)/(S + 1)` the share of the cell's `S` runs where the
    /// statement holds, the log score of a yes/no observation; `metrics` is then unused.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bound: Option<Bound>,
}

/// What a finding states: `metric` below `below` and above `above` (either may be
/// absent), m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[derive(schemars::JsonSchema)]
pub struct Bound {
    /// The metric.
    pub metric: Metric,
    /// It lay below this, m.
    #[serde(default)]
    pub below: Option<f64>,
    /// It lay above this, m.
    #[serde(default)]
    pub above: Option<f64>,
}

impl Bound {
    /// Whether `run` bears the statement out. A run the guard stopped, or that did not
    /// finish, counts as beyond every bound: it left the track, so it was not below any
    /// and was above all of them.
    pub fn holds(&self, run: &SimRun) -> bool {
        let value = if run.completed {
            run.metrics[self.metric.slot()]
        } else {
            Some(f64::INFINITY)
        };
        value.is_some_and(|v| self.below.is_none_or(|b| v < b) && self.above.is_none_or(|a| v > a))
    }

    /// The share of `runs` where it holds, `(k + ½)/(S + 1)` (never 0 or 1).
    pub fn share(&self, runs: &[SimRun]) -> f64 {
        let k = runs.iter().filter(|r| self.holds(r)).count();
        smoothed_share(k, runs.len())
    }
}

/// A cell's part of the score.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellScore {
    /// Its trials' negative log score, nats (`None`: no run finished with the metrics,
    /// or the group has no spread to pool).
    pub nll: Option<f64>,
    /// Runs that finished with every scored metric.
    pub finished: usize,
    /// The off-track mass `π̂ = (k + ½)/(S + 1)`.
    pub off_track_mass: f64,
    /// The predictive's location: the mean log of each scored metric over the finished
    /// runs, back in metres (the geometric mean), in the objective's metric order.
    pub typical_m: Vec<Option<f64>>,
    /// For a finding's cell, the share of its runs where the finding holds,
    /// `(k + ½)/(S + 1)`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub finding_share: Option<f64>,
}

/// The score of a candidate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Score {
    /// The total negative log score, nats; `None` if any cell has none (ranks last).
    pub total: Option<f64>,
    /// Per cell.
    pub cells: Vec<CellScore>,
}

impl Score {
    /// The value for ranking, lower is better.
    pub fn rank(&self) -> f64 {
        self.total.unwrap_or(f64::INFINITY)
    }
}

/// The share of `k` runs out of `s`, smoothed to `(k + ½)/(s + 1)`: never 0 or 1, so that
/// no outcome seen or unseen in a cell's runs is ever impossible. It is a cell's off-track
/// mass (`k` runs without metrics) and a finding's share (`k` runs where it holds).
pub fn smoothed_share(k: usize, s: usize) -> f64 {
    (k as f64 + 0.5) / (s as f64 + 1.0)
}

/// The log-gamma function (Lanczos, g = 7, 9 terms: 15 digits for x > 0).
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The log density of a multivariate Student t (`nu` degrees of freedom, location `mu`,
/// scale matrix `scale`) at `z`; `None` when the scale is not positive definite.
pub fn ln_student_t(
    z: &DVector<f64>,
    mu: &DVector<f64>,
    scale: &DMatrix<f64>,
    nu: f64,
) -> Option<f64> {
    let d = z.len() as f64;
    let chol = scale.clone().cholesky()?;
    let diff = z - mu;
    let solved = chol.solve(&diff);
    let delta2 = diff.dot(&solved);
    let ln_det: f64 = 2.0 * chol.l().diagonal().iter().map(|v| v.ln()).sum::<f64>();
    let v = ln_gamma((nu + d) / 2.0)
        - ln_gamma(nu / 2.0)
        - 0.5 * d * (nu * std::f64::consts::PI).ln()
        - 0.5 * ln_det
        - 0.5 * (nu + d) * (delta2 / nu).ln_1p();
    v.is_finite().then_some(v)
}

/// A cell's finished runs as log-metric vectors, and their count of runs.
struct CellRuns {
    logs: Vec<DVector<f64>>,
    runs: usize,
}

impl CellRuns {
    fn of(runs: &[SimRun], slots: &[usize]) -> CellRuns {
        let logs = runs
            .iter()
            .filter(|r| r.completed)
            .filter_map(|r| {
                let v: Option<Vec<f64>> = slots
                    .iter()
                    .map(|&k| {
                        r.metrics[k]
                            .filter(|m| *m > 0.0 && m.is_finite())
                            .map(f64::ln)
                    })
                    .collect();
                v.map(DVector::from_vec)
            })
            .collect();
        CellRuns {
            logs,
            runs: runs.len(),
        }
    }

    fn mean(&self, d: usize) -> Option<DVector<f64>> {
        (!self.logs.is_empty()).then(|| {
            self.logs.iter().fold(DVector::zeros(d), |a, y| a + y) / self.logs.len() as f64
        })
    }
}

/// The pooled scale per group: `(Σ scatter / ν, ν)`, `None` where `ν < 1`.
fn pooled_scales(
    cells: &[CellRuns],
    groups: &[usize],
    d: usize,
) -> Vec<Option<(DMatrix<f64>, f64)>> {
    let n_groups = groups.iter().copied().max().map_or(0, |g| g + 1);
    let mut scatter = vec![DMatrix::<f64>::zeros(d, d); n_groups];
    let mut dof = vec![0i64; n_groups];
    for (c, &g) in cells.iter().zip(groups) {
        let Some(mean) = c.mean(d) else { continue };
        for y in &c.logs {
            let e = y - &mean;
            scatter[g] += &e * e.transpose();
        }
        dof[g] += c.logs.len() as i64 - 1;
    }
    scatter
        .into_iter()
        .zip(dof)
        .map(|(s, nu)| (nu >= 1).then(|| (s / nu as f64, nu as f64)))
        .collect()
}

/// The score of a candidate: `groups[c]` is cell `c`'s group (pooled scale), `runs[c]`
/// its runs on the search's seeds, `trials` the observations.
pub fn score(
    spec: &ObjectiveSpec,
    groups: &[usize],
    trials: &[Trial],
    runs: &[Vec<SimRun>],
) -> Score {
    let slots: Vec<usize> = spec.metrics.iter().map(|m| m.slot()).collect();
    let d = slots.len();
    let cells: Vec<CellRuns> = runs.iter().map(|r| CellRuns::of(r, &slots)).collect();
    let scales = pooled_scales(&cells, groups, d);
    let mut out: Vec<CellScore> = cells
        .iter()
        .map(|c| {
            let mean = c.mean(d);
            CellScore {
                nll: Some(0.0),
                finished: c.logs.len(),
                off_track_mass: smoothed_share(c.runs - c.logs.len(), c.runs),
                typical_m: (0..d).map(|k| mean.as_ref().map(|m| m[k].exp())).collect(),
                finding_share: None,
            }
        })
        .collect();
    for t in trials {
        let c = t.cell;
        let nll = match &t.bound {
            Some(b) => {
                let share = b.share(&runs[c]);
                out[c].finding_share = Some(share);
                Some(-share.ln())
            }
            None => trial_nll(&slots, &cells[c], scales[groups[c]].as_ref(), t),
        };
        out[c].nll = match (out[c].nll, nll) {
            (Some(a), Some(b)) => Some(a + t.weight * b),
            _ => None,
        };
    }
    let total = out.iter().try_fold(0.0, |a, c| c.nll.map(|v| a + v));
    Score {
        total: total.filter(|v: &f64| v.is_finite()),
        cells: out,
    }
}

/// One trial's negative log score (without its weight).
fn trial_nll(
    slots: &[usize],
    cell: &CellRuns,
    scale: Option<&(DMatrix<f64>, f64)>,
    t: &Trial,
) -> Option<f64> {
    let measured: Vec<usize> = (0..slots.len())
        .filter(|&k| t.metrics[slots[k]].is_some_and(|v| v > 0.0))
        .collect();
    if measured.is_empty() {
        return Some(0.0);
    }
    let (sigma, nu) = scale?;
    let n = cell.logs.len();
    let mean = cell.mean(slots.len())?;
    let pi = smoothed_share(cell.runs - n, cell.runs);
    let m = measured.len();
    let z = DVector::from_fn(m, |i, _| t.metrics[slots[measured[i]]].unwrap_or(1.0).ln());
    let mu = DVector::from_fn(m, |i, _| mean[measured[i]]);
    let lam = DMatrix::from_fn(m, m, |i, j| {
        sigma[(measured[i], measured[j])] * (1.0 + 1.0 / n as f64)
    });
    let ln_t = ln_student_t(&z, &mu, &lam, *nu)?;
    Some(-(1.0 - pi).ln() - ln_t + z.sum())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_distr::{Distribution, StandardNormal};

    fn run(rms: f64, mm: f64) -> SimRun {
        SimRun {
            metrics: [Some(rms), Some(mm), None, None, None],
            completed: true,
        }
    }

    fn trial(cell: usize, rms: f64, mm: f64) -> Trial {
        Trial {
            cell,
            metrics: [Some(rms), Some(mm), None, None, None],
            weight: 1.0,
            bound: None,
        }
    }

    fn zigzag(half_m: f64, completed: bool) -> SimRun {
        SimRun {
            metrics: [Some(0.05), Some(0.2), None, None, Some(half_m)],
            completed,
        }
    }

    #[test]
    fn a_finding_scores_the_share_of_runs_that_bear_it_out() {
        let smooth = Bound {
            metric: Metric::HalfAmplitude,
            below: Some(0.05),
            above: None,
        };
        let zigzags = Bound {
            metric: Metric::HalfAmplitude,
            below: None,
            above: Some(0.2),
        };
        // 3 of 6 below 5 cm; the stopped run is above every bound.
        let runs = vec![
            zigzag(0.02, true),
            zigzag(0.04, true),
            zigzag(0.049, true),
            zigzag(0.05, true),
            zigzag(0.3, true),
            zigzag(0.01, false),
        ];
        assert_eq!(smooth.share(&runs), 3.5 / 7.0);
        assert_eq!(zigzags.share(&runs), 2.5 / 7.0);
        let finding = |b: Bound| Trial {
            cell: 0,
            metrics: [None; 5],
            weight: 2.0,
            bound: Some(b),
        };
        let sc = score(
            &ObjectiveSpec::default(),
            &[0],
            &[finding(smooth)],
            std::slice::from_ref(&runs),
        );
        assert!((sc.total.unwrap() - 2.0 * (7.0f64 / 3.5).ln()).abs() < 1e-12);
        assert_eq!(sc.cells[0].finding_share, Some(0.5));
        // More runs bearing it out score better; a run without the metric does not.
        let better: Vec<SimRun> = (0..6).map(|_| zigzag(0.01, true)).collect();
        let mut missing = better.clone();
        missing[0].metrics[4] = None;
        let of = |r: &[SimRun]| {
            score(
                &ObjectiveSpec::default(),
                &[0],
                &[finding(smooth)],
                &[r.to_vec()],
            )
            .total
            .unwrap()
        };
        assert!(of(&better) < of(&runs));
        assert!(of(&better) < of(&missing));
    }

    #[test]
    fn ln_gamma_matches_factorials_and_the_half() {
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-12);
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-12);
        assert!((ln_gamma(10.5) - 1_133_278.388_7_f64.ln()).abs() < 1e-9);
    }

    /// Synthetic log-normal trials: 3 speed groups × 3 cells, the log-RMS `μ_c + θ`, the
    /// max−min about 5× it and correlated. The paper's trials are drawn at θ* = 0; the
    /// expected score over many draws (of the trials and of the candidate's 8 seeds) is
    /// lowest at θ*: the score is proper.
    #[test]
    fn the_right_parameter_minimises_the_expected_score() {
        let mut rng = crate::world::rng::stream(7, "test.calibrate");
        let mut draw = |theta: f64, c: usize| -> (f64, f64) {
            let a: f64 = StandardNormal.sample(&mut rng);
            let b: f64 = StandardNormal.sample(&mut rng);
            let lr = -3.0 + 0.1 * c as f64 + theta + 0.25 * a;
            (lr.exp(), (lr + 5f64.ln() + 0.1 * b).exp())
        };
        let groups: Vec<usize> = (0..9).map(|c| c / 3).collect();
        let spec = ObjectiveSpec::default();
        let thetas = [-0.3, -0.1, 0.0, 0.1, 0.3];
        let mut totals = [0.0; 5];
        for _ in 0..300 {
            let trials: Vec<Trial> = (0..9)
                .map(|c| {
                    let (r, m) = draw(0.0, c);
                    trial(c, r, m)
                })
                .collect();
            for (i, &th) in thetas.iter().enumerate() {
                let runs: Vec<Vec<SimRun>> = (0..9)
                    .map(|c| {
                        (0..8)
                            .map(|_| {
                                let (r, m) = draw(th, c);
                                run(r, m)
                            })
                            .collect()
                    })
                    .collect();
                totals[i] += score(&spec, &groups, &trials, &runs).total.unwrap();
            }
        }
        let best = (0..5)
            .min_by(|&a, &b| totals[a].total_cmp(&totals[b]))
            .unwrap();
        assert_eq!(thetas[best], 0.0, "{totals:?}");
        assert!(
            totals[0] > totals[2] + 100.0 && totals[4] > totals[2] + 100.0,
            "{totals:?}"
        );
    }

    /// Two runs of eight without metrics cost `−ln(1 − 2.5/9)` against none of six: the
    /// density of the six finished runs is the same.
    #[test]
    fn runs_without_metrics_are_the_off_track_mass() {
        let spec = ObjectiveSpec::default();
        let six: Vec<SimRun> = (0..6)
            .map(|k| run(0.03 + 0.002 * k as f64, 0.15 - 0.004 * k as f64))
            .collect();
        let mut eight = six.clone();
        for _ in 0..2 {
            eight.push(SimRun {
                metrics: [None; 5],
                completed: false,
            });
        }
        let t = [trial(0, 0.035, 0.14)];
        let a = score(&spec, &[0], &t, &[six]);
        let b = score(&spec, &[0], &t, &[eight]);
        assert_eq!(b.cells[0].off_track_mass, 2.5 / 9.0);
        assert_eq!(b.cells[0].finished, 6);
        let expected = -(1.0 - 2.5 / 9.0f64).ln() + (1.0 - 0.5 / 7.0f64).ln();
        assert!((b.total.unwrap() - a.total.unwrap() - expected).abs() < 1e-12);
        // A run that diverged with metrics counts as off the track too.
        let mut diverged = vec![run(0.03, 0.15), run(0.031, 0.14), run(0.029, 0.16)];
        diverged[0].completed = false;
        assert_eq!(score(&spec, &[0], &t, &[diverged]).cells[0].finished, 2);
        // No finished run: no score, and the candidate ranks last.
        let none = score(
            &spec,
            &[0],
            &t,
            &[vec![SimRun {
                metrics: [None; 5],
                completed: false,
            }]],
        );
        assert_eq!(none.total, None);
        assert_eq!(none.rank(), f64::INFINITY);
    }

    /// The univariate t by hand, for `metrics: ["rms"]`, with the scale pooled over the
    /// group's two cells and not over another group's.
    #[test]
    fn the_scale_is_pooled_per_group() {
        let spec = ObjectiveSpec {
            metrics: vec![Metric::Rms],
        };
        let tight = vec![run(0.030, 1.0), run(0.031, 9.0), run(0.029, 0.1)];
        let wide = vec![run(0.02, 1.0), run(0.04, 1.0), run(0.03, 1.0)];
        let trials = [trial(0, 0.033, 0.5), trial(2, 0.033, 0.5)];
        // Cells 0 and 1 pooled (group 0); cell 2 has cell 0's runs, alone in group 1.
        let s = score(
            &spec,
            &[0, 0, 1],
            &trials,
            &[tight.clone(), wide.clone(), tight.clone()],
        );
        let logs = |v: &[SimRun]| {
            v.iter()
                .map(|r| r.metrics[0].unwrap().ln())
                .collect::<Vec<_>>()
        };
        let ss = |l: &[f64]| {
            let m = l.iter().sum::<f64>() / l.len() as f64;
            (m, l.iter().map(|x| (x - m).powi(2)).sum::<f64>())
        };
        let (m0, s0) = ss(&logs(&tight));
        let (_, s1) = ss(&logs(&wide));
        let by_hand = |var: f64, nu: f64| {
            let scale2 = var * (1.0 + 1.0 / 3.0);
            let z = 0.033f64.ln();
            let d2 = (z - m0).powi(2) / scale2;
            let ln_t = ln_gamma((nu + 1.0) / 2.0)
                - ln_gamma(nu / 2.0)
                - 0.5 * (nu * std::f64::consts::PI).ln()
                - 0.5 * scale2.ln()
                - 0.5 * (nu + 1.0) * (d2 / nu).ln_1p();
            -(1.0 - 0.5 / 4.0f64).ln() - ln_t + z
        };
        let pooled = by_hand((s0 + s1) / 4.0, 4.0);
        let alone = by_hand(s0 / 2.0, 2.0);
        assert!(
            (s.cells[0].nll.unwrap() - pooled).abs() < 1e-10,
            "{:?} {pooled}",
            s.cells[0]
        );
        assert!((s.cells[2].nll.unwrap() - alone).abs() < 1e-10);
        // The max−min is not scored: its wild values change nothing.
        assert_eq!(
            s.cells[1].nll,
            Some(0.0),
            "a cell without trials scores nothing"
        );
    }

    /// A trial that measured only the RMS is scored by the bivariate t's marginal, which
    /// is the univariate t of the RMS with the same pooled scale.
    #[test]
    fn a_trial_missing_a_metric_is_scored_by_the_marginal() {
        let runs = vec![
            run(0.03, 0.15),
            run(0.034, 0.16),
            run(0.028, 0.12),
            run(0.031, 0.17),
        ];
        let only_rms = Trial {
            cell: 0,
            metrics: [Some(0.032), None, None, None, None],
            weight: 1.0,
            bound: None,
        };
        let joint = score(
            &ObjectiveSpec::default(),
            &[0],
            std::slice::from_ref(&only_rms),
            std::slice::from_ref(&runs),
        );
        let uni = score(
            &ObjectiveSpec {
                metrics: vec![Metric::Rms],
            },
            &[0],
            &[only_rms],
            &[runs],
        );
        assert!((joint.total.unwrap() - uni.total.unwrap()).abs() < 1e-12);
    }
}
