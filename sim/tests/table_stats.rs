//! `paddysim table`'s statistics on a small real run, recomputed here from the per-seed
//! values it writes: the single-trial prediction intervals and the paper inside them, the
//! paired speed rise and the true share (issue 12 §3).
#![allow(clippy::unwrap_used)]

mod common;
use common::{ok, paddysim};
use serde_json::Value;

/// Type-7 quantile (numpy's default), written out again so the test does not trust the
/// library's.
fn quantile(v: &[f64], p: f64) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    let h = (v.len() - 1) as f64 * p;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    v[lo] + (h - lo as f64) * (v[hi] - v[lo])
}

fn seeds_of(row: &Value, key: &str) -> Vec<(u64, f64)> {
    row["per_seed"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| (s["seed"].as_u64().unwrap(), s[key].as_f64().unwrap()))
        .collect()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-12
}

#[test]
fn the_tables_statistics_follow_from_its_seeds() {
    let dir = tempfile::tempdir().unwrap();
    let out = paddysim()
        .args(["table", "--seeds", "4", "--no-figures", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    ok(&out);
    let printed = String::from_utf8(out.stdout).unwrap();
    let table: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("table.json")).unwrap())
            .unwrap();
    let rows = table["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 27);

    let mut inside = [0usize; 2];
    for r in rows {
        for (k, (key, stat, paper, flag)) in [
            ("rms_m", "rms", "paper_rms_m", "paper_rms_in_pi90"),
            (
                "max_min_m",
                "max_min",
                "paper_max_min_m",
                "paper_max_min_in_pi90",
            ),
        ]
        .into_iter()
        .enumerate()
        {
            let v: Vec<f64> = seeds_of(r, key).iter().map(|s| s.1).collect();
            assert_eq!(v.len(), 4);
            let (p05, p95) = (quantile(&v, 0.05), quantile(&v, 0.95));
            assert!(close(r[stat]["p05_m"].as_f64().unwrap(), p05), "{r}");
            assert!(close(r[stat]["p95_m"].as_f64().unwrap(), p95), "{r}");
            assert!(close(
                r[stat]["median_m"].as_f64().unwrap(),
                quantile(&v, 0.5)
            ));
            let paper = r[paper].as_f64().unwrap();
            let is_in = p05 <= paper && paper <= p95;
            assert_eq!(r[flag].as_bool().unwrap(), is_in, "{r}");
            inside[k] += usize::from(is_in);
            // The bootstrap interval of the mean lies within the seeds' range.
            let boot = r[stat]["mean_ci95_boot_m"].as_array().unwrap();
            let (lo, hi) = (boot[0].as_f64().unwrap(), boot[1].as_f64().unwrap());
            assert!(quantile(&v, 0.0) <= lo && lo <= hi && hi <= quantile(&v, 1.0));
        }
    }
    let s = &table["summary"];
    assert_eq!(s["paper_cells_rms"], 27);
    assert_eq!(s["paper_rms_in_pi90"].as_u64().unwrap() as usize, inside[0]);
    assert_eq!(
        s["paper_max_min_in_pi90"].as_u64().unwrap() as usize,
        inside[1]
    );
    let line = format!(
        "Paper's single trials inside the simulated 90 % prediction interval: RMS {} of 27, max−min {} of 27.",
        inside[0], inside[1]
    );
    assert!(printed.contains(&line), "{printed}");
    let md = std::fs::read_to_string(dir.path().join("table.md")).unwrap();
    assert!(md.contains(&line));

    // The paired rise 0.3 → 0.7 m/s per L_T row, paired by seed.
    let at = |speed: f64, lt: f64| {
        rows.iter()
            .find(|r| r["speed_mps"] == speed && close(r["lt_m"].as_f64().unwrap(), lt))
            .unwrap()
    };
    let rises: Vec<&Value> = s["speed_rises"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| r["from_speed_mps"] == 0.3 && r["to_speed_mps"] == 0.7)
        .collect();
    assert_eq!(rises.len(), 9);
    let mut above = 0;
    for rise in &rises {
        let lt = rise["lt_m"].as_f64().unwrap();
        let slow = seeds_of(at(0.3, lt), "rms_m");
        let fast = seeds_of(at(0.7, lt), "rms_m");
        let d: Vec<f64> = slow
            .iter()
            .map(|(seed, a)| fast.iter().find(|(s, _)| s == seed).unwrap().1 - a)
            .collect();
        let mean = d.iter().sum::<f64>() / 4.0;
        let sd = (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 3.0).sqrt();
        let half = 3.182 * sd / 2.0; // t(0.975, 3) · s / √4
        assert_eq!(rise["pairs"], 4);
        assert!(close(rise["mean_diff_m"].as_f64().unwrap(), mean));
        assert!(close(rise["ci95_m"].as_f64().unwrap(), half));
        assert_eq!(rise["ci_above_zero"].as_bool().unwrap(), mean - half > 0.0);
        above += usize::from(mean - half > 0.0);
    }
    assert!(printed.contains(&format!(
        "from 0.3 to 0.7 m/s: the 95 % CI (Student t over the pairs) above zero in {above} of 9 L_T rows"
    )));

    // The true share per speed: mean true RMS over mean XTE RMS of the speed's cells.
    let shares = s["true_share"].as_array().unwrap();
    assert_eq!(shares.len(), 3);
    for sh in shares {
        let speed = sh["speed_mps"].as_f64().unwrap();
        let col: Vec<&Value> = rows.iter().filter(|r| r["speed_mps"] == speed).collect();
        let m = |k: &str| {
            col.iter()
                .map(|r| r[k]["mean_m"].as_f64().unwrap())
                .sum::<f64>()
                / 9.0
        };
        assert!(close(
            sh["share"].as_f64().unwrap(),
            m("true_rms") / m("rms")
        ));
    }
}
