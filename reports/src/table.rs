//! The simulated Table 1 beside the paper's, and how well they agree.

use crate::paper::PaperCell;
use crate::stats::spearman;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// Mean, spread and 95 % confidence interval of a metric over seeds, metres.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SimStat {
    /// Seeds.
    pub n: usize,
    /// Mean over the seeds with the metric, m (`None` without one).
    pub mean_m: Option<f64>,
    /// Standard deviation over seeds, m (`None` below two seeds).
    pub std_m: Option<f64>,
    /// Half-width of the 95 % confidence interval of the mean, m (`None` below two seeds:
    /// one trial has no interval).
    pub ci95_m: Option<f64>,
}

/// One simulated cell: its parameters and statistics over seeds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SimCell {
    /// Ground speed, m/s.
    pub speed_mps: f64,
    /// Target point distance, m.
    pub lt_m: f64,
    /// Proportional gain.
    pub kp: f64,
    /// Integral gain.
    pub ki: f64,
    /// Derivative gain.
    pub kd: f64,
    /// RMS of the cross-track error (GPS position to track: the paper's metric).
    pub rms: SimStat,
    /// Max−min of the cross-track error.
    pub max_min: SimStat,
    /// RMS of the true offset of the reference point.
    pub true_rms: SimStat,
    /// Max−min of the true offset.
    pub true_max_min: SimStat,
}

/// A row of the table: the simulated cell, the paper's, their ratios.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TableRow {
    /// The simulated cell (its fields appear at the top level of the JSON record).
    #[serde(flatten)]
    pub sim: SimCell,
    /// The paper's offset RMS, m.
    pub paper_rms_m: Option<f64>,
    /// The paper's max−min, m.
    pub paper_max_min_m: Option<f64>,
    /// Simulated over paper RMS.
    pub ratio_rms: Option<f64>,
    /// Simulated over paper max−min.
    pub ratio_max_min: Option<f64>,
}

/// Agreement in one speed column.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SpeedAgreement {
    /// Ground speed, m/s.
    pub speed_mps: f64,
    /// Spearman's rank correlation over L_T of simulated and paper RMS.
    pub spearman_rms: Option<f64>,
    /// The same for max−min.
    pub spearman_max_min: Option<f64>,
    /// Mean simulated RMS over L_T, m.
    pub sim_mean_rms_m: f64,
    /// Mean paper RMS over L_T, m.
    pub paper_mean_rms_m: f64,
    /// Standard deviation over L_T of the simulated RMS, m: the spread over L_T.
    pub sim_spread_rms_m: f64,
    /// The same for the paper.
    pub paper_spread_rms_m: f64,
    /// Geometric mean of the RMS ratios.
    pub geo_mean_ratio_rms: Option<f64>,
}

/// The paper's findings, checked on the simulation and on the paper's own numbers.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Findings {
    /// Mean RMS over L_T rises from each speed to the next (simulation).
    pub sim_rms_grows_with_speed: bool,
    /// The same, in the paper.
    pub paper_rms_grows_with_speed: bool,
    /// Smallest simulated RMS, m …
    pub sim_min_rms_m: f64,
    /// … at this speed, m/s …
    pub sim_min_speed_mps: f64,
    /// … and this L_T, m.
    pub sim_min_lt_m: f64,
    /// Smallest paper RMS, m (3.08 cm in the table, 3.13 cm in the text).
    pub paper_min_rms_m: f64,
    /// The spread over L_T at the highest speed exceeds those at the lower ones (simulation).
    pub sim_spread_largest_at_top_speed: bool,
    /// The same, in the paper.
    pub paper_spread_largest_at_top_speed: bool,
}

/// The whole comparison.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Table {
    /// One row per cell.
    pub rows: Vec<TableRow>,
    /// Per speed column.
    pub speeds: Vec<SpeedAgreement>,
    /// The paper's findings.
    pub findings: Findings,
}

fn same(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.iter().sum::<f64>() / v.len() as f64
}

fn std(v: &[f64]) -> f64 {
    if v.len() < 2 {
        return 0.0;
    }
    let m = mean(v);
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

/// Join simulated cells with the paper's and compute the agreement.
pub fn build(cells: &[SimCell], paper: &[PaperCell]) -> Table {
    let rows: Vec<TableRow> = cells
        .iter()
        .map(|c| {
            let p = paper
                .iter()
                .find(|p| same(p.speed_mps, c.speed_mps) && same(p.lt_m, c.lt_m));
            let ratio =
                |sim: Option<f64>, paper: Option<f64>| Some(sim? / paper.filter(|v| *v > 0.0)?);
            let paper_rms_m = p.map(|p| p.offset_rms_m);
            let paper_max_min_m = p.map(|p| p.offset_max_min_m);
            TableRow {
                sim: *c,
                paper_rms_m,
                paper_max_min_m,
                ratio_rms: ratio(c.rms.mean_m, paper_rms_m),
                ratio_max_min: ratio(c.max_min.mean_m, paper_max_min_m),
            }
        })
        .collect();
    let mut speed_values: Vec<f64> = Vec::new();
    for r in &rows {
        if !speed_values.iter().any(|s| same(*s, r.sim.speed_mps)) {
            speed_values.push(r.sim.speed_mps);
        }
    }
    speed_values.sort_by(f64::total_cmp);
    let speeds: Vec<SpeedAgreement> = speed_values
        .iter()
        .map(|&speed| {
            let col: Vec<&TableRow> = rows
                .iter()
                .filter(|r| same(r.sim.speed_mps, speed) && r.paper_rms_m.is_some())
                .collect();
            let sim: Vec<f64> = col.iter().filter_map(|r| r.sim.rms.mean_m).collect();
            let pap: Vec<f64> = col.iter().filter_map(|r| r.paper_rms_m).collect();
            let sim_mm: Vec<f64> = col.iter().filter_map(|r| r.sim.max_min.mean_m).collect();
            let pap_mm: Vec<f64> = col.iter().filter_map(|r| r.paper_max_min_m).collect();
            let ratios: Vec<f64> = col.iter().filter_map(|r| r.ratio_rms).collect();
            SpeedAgreement {
                speed_mps: speed,
                spearman_rms: spearman(&sim, &pap),
                spearman_max_min: spearman(&sim_mm, &pap_mm),
                sim_mean_rms_m: mean(&sim),
                paper_mean_rms_m: mean(&pap),
                sim_spread_rms_m: std(&sim),
                paper_spread_rms_m: std(&pap),
                geo_mean_ratio_rms: (!ratios.is_empty())
                    .then(|| mean(&ratios.iter().map(|r| r.ln()).collect::<Vec<_>>()).exp()),
            }
        })
        .collect();
    let grows = |f: &dyn Fn(&SpeedAgreement) -> f64| speeds.windows(2).all(|w| f(&w[1]) > f(&w[0]));
    let top_spread = |f: &dyn Fn(&SpeedAgreement) -> f64| match speeds.split_last() {
        Some((top, rest)) if !rest.is_empty() => rest.iter().all(|s| f(top) > f(s)),
        _ => false,
    };
    // A cell is ranked only when every seed gave the metric (every cell runs the same
    // seeds, so a cell with fewer than the most has runs without samples).
    let seeds = rows.iter().map(|r| r.sim.rms.n).max().unwrap_or(0);
    let ranked = |r: &TableRow| r.sim.rms.mean_m.filter(|_| r.sim.rms.n == seeds);
    let min_row = rows
        .iter()
        .filter_map(|r| Some((r, ranked(r)?)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(r, _)| r);
    let findings = Findings {
        sim_rms_grows_with_speed: grows(&|s| s.sim_mean_rms_m),
        paper_rms_grows_with_speed: grows(&|s| s.paper_mean_rms_m),
        sim_min_rms_m: min_row.and_then(|r| r.sim.rms.mean_m).unwrap_or(f64::NAN),
        sim_min_speed_mps: min_row.map_or(f64::NAN, |r| r.sim.speed_mps),
        sim_min_lt_m: min_row.map_or(f64::NAN, |r| r.sim.lt_m),
        paper_min_rms_m: paper
            .iter()
            .map(|p| p.offset_rms_m)
            .fold(f64::INFINITY, f64::min),
        sim_spread_largest_at_top_speed: top_spread(&|s| s.sim_spread_rms_m),
        paper_spread_largest_at_top_speed: top_spread(&|s| s.paper_spread_rms_m),
    };
    Table {
        rows,
        speeds,
        findings,
    }
}

fn cm(v: f64) -> String {
    format!("{:.2}", v * 100.0)
}

fn opt_cm(v: Option<f64>) -> String {
    v.map_or_else(|| "–".into(), cm)
}

/// Mean ± interval, or the mean with its seed count where one seed gives no interval.
fn cm_ci(s: &SimStat) -> String {
    match (s.mean_m, s.ci95_m) {
        (Some(m), Some(ci)) => format!("{} ± {}", cm(m), cm(ci)),
        (Some(m), None) => format!("{} (n = {})", cm(m), s.n),
        (None, _) => format!("– (n = {})", s.n),
    }
}

fn opt2(v: Option<f64>) -> String {
    v.map_or_else(|| "–".into(), |v| format!("{v:.2}"))
}

/// The table as markdown: one row per cell, then the agreement per speed and the findings.
pub fn markdown(t: &Table) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "| v (m/s) | L_T (m) | Kp | Ki | Kd | sim RMS (cm) | paper RMS (cm) | ratio | sim max−min (cm) | paper max−min (cm) | ratio | true RMS (cm) |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in &t.rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.sim.speed_mps,
            r.sim.lt_m,
            r.sim.kp,
            r.sim.ki,
            r.sim.kd,
            cm_ci(&r.sim.rms),
            opt_cm(r.paper_rms_m),
            opt2(r.ratio_rms),
            cm_ci(&r.sim.max_min),
            opt_cm(r.paper_max_min_m),
            opt2(r.ratio_max_min),
            opt_cm(r.sim.true_rms.mean_m),
        );
    }
    let _ = writeln!(
        s,
        "\n± is the half-width of the 95 % confidence interval over seeds.\n"
    );
    let _ = writeln!(s, "| v (m/s) | Spearman RMS | Spearman max−min | sim mean RMS (cm) | paper mean RMS (cm) | sim spread (cm) | paper spread (cm) | geo-mean ratio |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for a in &t.speeds {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            a.speed_mps,
            opt2(a.spearman_rms),
            opt2(a.spearman_max_min),
            cm(a.sim_mean_rms_m),
            cm(a.paper_mean_rms_m),
            cm(a.sim_spread_rms_m),
            cm(a.paper_spread_rms_m),
            opt2(a.geo_mean_ratio_rms),
        );
    }
    let f = &t.findings;
    let yes = |b: bool| if b { "yes" } else { "no" };
    let _ = writeln!(s, "\n| finding | simulation | paper |");
    let _ = writeln!(s, "|---|---|---|");
    let _ = writeln!(
        s,
        "| RMS grows with speed | {} | {} |",
        yes(f.sim_rms_grows_with_speed),
        yes(f.paper_rms_grows_with_speed)
    );
    let _ = writeln!(
        s,
        "| smallest RMS | {} cm at {} m/s, L_T {} m | {} cm at 0.3 m/s |",
        cm(f.sim_min_rms_m),
        f.sim_min_speed_mps,
        f.sim_min_lt_m,
        cm(f.paper_min_rms_m)
    );
    let _ = writeln!(
        s,
        "| spread over L_T largest at the top speed | {} | {} |",
        yes(f.sim_spread_largest_at_top_speed),
        yes(f.paper_spread_largest_at_top_speed)
    );
    s
}

/// The rows as CSV (metres).
pub fn csv(t: &Table) -> String {
    let o = |v: Option<f64>| v.map_or_else(String::new, |v| format!("{v:.6}"));
    let mut s = String::from("speed_mps,lt_m,kp,ki,kd,seeds,rms_mean_m,rms_std_m,rms_ci95_m,max_min_mean_m,max_min_std_m,max_min_ci95_m,true_rms_mean_m,true_max_min_mean_m,paper_rms_m,paper_max_min_m,ratio_rms,ratio_max_min\n");
    for r in &t.rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.sim.speed_mps,
            r.sim.lt_m,
            r.sim.kp,
            r.sim.ki,
            r.sim.kd,
            r.sim.rms.n,
            o(r.sim.rms.mean_m),
            o(r.sim.rms.std_m),
            o(r.sim.rms.ci95_m),
            o(r.sim.max_min.mean_m),
            o(r.sim.max_min.std_m),
            o(r.sim.max_min.ci95_m),
            o(r.sim.true_rms.mean_m),
            o(r.sim.true_max_min.mean_m),
            o(r.paper_rms_m),
            o(r.paper_max_min_m),
            o(r.ratio_rms),
            o(r.ratio_max_min)
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::paper::table1;

    fn stat(m: f64) -> SimStat {
        SimStat {
            n: 4,
            mean_m: Some(m),
            std_m: Some(0.001),
            ci95_m: Some(0.0016),
        }
    }

    /// Simulated cells at the paper's parameters, with RMS and max−min from `values`.
    fn cells(paper: &[PaperCell], values: impl Fn(&PaperCell) -> (f64, f64)) -> Vec<SimCell> {
        paper
            .iter()
            .map(|p| {
                let (rms, max_min) = values(p);
                SimCell {
                    speed_mps: p.speed_mps,
                    lt_m: p.lt_m,
                    kp: p.kp,
                    ki: p.ki,
                    kd: p.kd,
                    rms: stat(rms),
                    max_min: stat(max_min),
                    true_rms: stat(rms),
                    true_max_min: stat(max_min),
                }
            })
            .collect()
    }

    /// The paper's own numbers fed in as a "simulation" agree with themselves perfectly.
    #[test]
    fn the_paper_against_itself() {
        let paper = table1();
        let cells = cells(&paper, |p| (p.offset_rms_m, p.offset_max_min_m));
        let t = build(&cells, &paper);
        assert_eq!(t.rows.len(), 27);
        assert!(t
            .rows
            .iter()
            .all(|r| (r.ratio_rms.unwrap() - 1.0).abs() < 1e-12));
        assert_eq!(t.speeds.len(), 3);
        for s in &t.speeds {
            assert!((s.spearman_rms.unwrap() - 1.0).abs() < 1e-12);
        }
        let f = t.findings;
        assert!(f.paper_rms_grows_with_speed && f.sim_rms_grows_with_speed);
        assert!(f.paper_spread_largest_at_top_speed && f.sim_spread_largest_at_top_speed);
        assert_eq!(
            (f.sim_min_rms_m, f.sim_min_speed_mps, f.sim_min_lt_m),
            (0.0308, 0.3, 1.1)
        );
        let md = markdown(&t);
        assert!(
            md.contains("| 0.3 | 1.1 | 0.5 | 0 | 0.5 | 3.08 ± 0.16 | 3.08 | 1.00 |"),
            "{md}"
        );
        assert_eq!(csv(&t).lines().count(), 28);
    }

    #[test]
    fn a_flat_simulation_is_found_out() {
        let paper = table1();
        let cells = cells(&paper, |_| (0.03, 0.12));
        let t = build(&cells, &paper);
        assert!(!t.findings.sim_rms_grows_with_speed);
        assert!(!t.findings.sim_spread_largest_at_top_speed);
        assert!(t.speeds.iter().all(|s| s.spearman_rms.is_none()));
    }
}
