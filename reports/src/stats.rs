//! Statistics over seeds and for the agreement between simulation and paper: quantiles,
//! Student's t, a seeded bootstrap of the mean, and rank correlation. Plain functions of
//! numbers, so the sweep's per-cell summaries and the table use one definition.

use serde::{Deserialize, Serialize};

/// Ranks (1-based) with ties given their average rank.
fn ranks(v: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && v[idx[j + 1]] == v[idx[i]] {
            j += 1;
        }
        let avg = (i + j) as f64 / 2.0 + 1.0;
        for &k in &idx[i..=j] {
            r[k] = avg;
        }
        i = j + 1;
    }
    r
}

/// Spearman's rank correlation: the Pearson correlation of the ranks. `None` for fewer
/// than two pairs, unequal lengths, or a constant series.
pub fn spearman(a: &[f64], b: &[f64]) -> Option<f64> {
    if a.len() != b.len() || a.len() < 2 {
        return None;
    }
    let (ra, rb) = (ranks(a), ranks(b));
    let n = ra.len() as f64;
    let (ma, mb) = (ra.iter().sum::<f64>() / n, rb.iter().sum::<f64>() / n);
    let cov: f64 = ra.iter().zip(&rb).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = ra.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = rb.iter().map(|y| (y - mb).powi(2)).sum();
    if va == 0.0 || vb == 0.0 {
        return None;
    }
    Some(cov / (va * vb).sqrt())
}

/// The `p`-quantile (0 ≤ p ≤ 1) of `values` by linear interpolation between order
/// statistics (Hyndman–Fan type 7, numpy's default): the 5th–95th percentile of 16 seeds
/// lies between the first and second smallest and the two largest. `None` without values
/// or with a non-finite one.
pub fn quantile(values: &[f64], p: f64) -> Option<f64> {
    if values.is_empty() || values.iter().any(|v| !v.is_finite()) || !(0.0..=1.0).contains(&p) {
        return None;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let h = (v.len() - 1) as f64 * p;
    let lo = h.floor() as usize;
    let hi = h.ceil() as usize;
    Some(v[lo] + (h - lo as f64) * (v[hi] - v[lo]))
}

/// Two-sided 97.5 % quantile of Student's t with `dof` degrees of freedom (NaN for 0).
pub fn t975(dof: usize) -> f64 {
    const TABLE: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    match dof {
        0 => f64::NAN,
        d if d <= 30 => TABLE[d - 1],
        d if d <= 60 => 2.000 + (2.042 - 2.000) * (60 - d) as f64 / 30.0,
        _ => 1.960,
    }
}

/// Resamples of [`bootstrap_mean_ci95`]: the percentile interval's ends move by well under
/// a percent of the spread between seeds of the generator at this count.
pub const BOOTSTRAP_RESAMPLES: usize = 4000;

/// The seed of [`bootstrap_mean_ci95`]'s generator: fixed, so an interval is a function of
/// the values alone (same values, same interval, on every machine).
pub const BOOTSTRAP_SEED: u64 = 0x5eed_b007;

/// SplitMix64: a small, well-mixed generator that needs no crate and gives the same
/// stream everywhere.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (Lemire's multiply-shift; the bias is below 2⁻⁵⁰ for our n).
    fn below(&mut self, n: usize) -> usize {
        ((self.next() as u128 * n as u128) >> 64) as usize
    }
}

/// The percentile bootstrap 95 % confidence interval of the mean, `(low, high)`:
/// [`BOOTSTRAP_RESAMPLES`] resamples with replacement from a generator seeded with
/// [`BOOTSTRAP_SEED`], their means' 2.5th and 97.5th percentiles. Unlike mean ± t·s/√n
/// it stays inside the values' range, so a bimodal cell (most runs on the line, a few
/// off it) gets a skewed interval, never a negative RMS. `None` below two values or with a
/// non-finite one.
pub fn bootstrap_mean_ci95(values: &[f64]) -> Option<(f64, f64)> {
    if values.len() < 2 || values.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let n = values.len();
    let mut rng = SplitMix64(BOOTSTRAP_SEED);
    let means: Vec<f64> = (0..BOOTSTRAP_RESAMPLES)
        .map(|_| (0..n).map(|_| values[rng.below(n)]).sum::<f64>() / n as f64)
        .collect();
    Some((quantile(&means, 0.025)?, quantile(&means, 0.975)?))
}

/// Mean and the half-width of its 95 % Student-t confidence interval, `(mean, half)`;
/// `None` below two values (one value has no interval).
pub fn mean_t_ci95(values: &[f64]) -> Option<(f64, f64)> {
    let n = values.len();
    if n < 2 {
        return None;
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    Some((mean, t975(n - 1) * var.sqrt() / (n as f64).sqrt()))
}
#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate_between_order_statistics() {
        let v = [4.0, 1.0, 3.0, 2.0, 5.0];
        assert_eq!(quantile(&v, 0.0), Some(1.0));
        assert_eq!(quantile(&v, 0.5), Some(3.0));
        assert_eq!(quantile(&v, 1.0), Some(5.0));
        assert_eq!(quantile(&v, 0.25), Some(2.0));
        // numpy.percentile([1..=16], 5) = 1.75, 95 → 15.25.
        let s: Vec<f64> = (1..=16).map(f64::from).collect();
        assert!((quantile(&s, 0.05).unwrap() - 1.75).abs() < 1e-12);
        assert!((quantile(&s, 0.95).unwrap() - 15.25).abs() < 1e-12);
        assert_eq!(quantile(&[], 0.5), None);
        assert_eq!(quantile(&[1.0, f64::NAN], 0.5), None);
        assert_eq!(quantile(&[1.0], 1.5), None);
    }

    #[test]
    fn the_bootstrap_is_deterministic_and_stays_in_range() {
        // A bimodal cell: 13 runs near 5 cm, 3 off the line at 30 cm.
        let mut v = vec![0.05; 13];
        v.extend([0.30; 3]);
        let (lo, hi) = bootstrap_mean_ci95(&v).unwrap();
        assert_eq!(bootstrap_mean_ci95(&v), Some((lo, hi)));
        let mean = v.iter().sum::<f64>() / 16.0;
        assert!(
            lo > 0.05 - 1e-12 && lo < mean && mean < hi && hi <= 0.30,
            "{lo} {hi}"
        );
        // The t interval of the same values reaches further down than the bootstrap.
        let (m, half) = mean_t_ci95(&v).unwrap();
        assert!((m - mean).abs() < 1e-12 && m - half < lo);
        // Constant values: the interval is the value.
        assert_eq!(bootstrap_mean_ci95(&[0.5, 0.5, 0.5]), Some((0.5, 0.5)));
        assert_eq!(bootstrap_mean_ci95(&[0.1]), None);
        // Symmetric two-point data: the interval brackets the mean about symmetrically.
        let two: Vec<f64> = (0..40).map(|i| f64::from(i % 2)).collect();
        let (lo, hi) = bootstrap_mean_ci95(&two).unwrap();
        assert!(
            (lo + hi - 1.0).abs() < 0.05 && hi - lo > 0.2 && hi - lo < 0.4,
            "{lo} {hi}"
        );
    }

    #[test]
    fn t_interval_closed_form() {
        // [1, 2, 3]: mean 2, s = 1, half = 4.303 / √3.
        let (m, half) = mean_t_ci95(&[1.0, 2.0, 3.0]).unwrap();
        assert_eq!(m, 2.0);
        assert!((half - 4.303 / 3f64.sqrt()).abs() < 1e-12);
        assert_eq!(mean_t_ci95(&[1.0]), None);
        assert!(t975(0).is_nan());
        assert_eq!(t975(200), 1.96);
    }

    #[test]
    fn known_answers() {
        assert_eq!(spearman(&[1.0, 2.0, 3.0], &[10.0, 20.0, 30.0]), Some(1.0));
        assert_eq!(spearman(&[1.0, 2.0, 3.0], &[3.0, 2.0, 1.0]), Some(-1.0));
        // Textbook example with no ties: d² = 0+1+1+0 … ρ = 1 − 6Σd²/(n(n²−1)).
        let a = [1.0, 2.0, 3.0, 4.0, 5.0];
        let b = [2.0, 1.0, 4.0, 3.0, 5.0];
        let rho = spearman(&a, &b).unwrap();
        assert!((rho - (1.0 - 6.0 * 4.0 / (5.0 * 24.0))).abs() < 1e-12);
        // Ties share their average rank.
        assert_eq!(ranks(&[5.0, 1.0, 5.0]), vec![2.5, 1.0, 2.5]);
        assert_eq!(spearman(&[1.0, 1.0], &[1.0, 2.0]), None);
        assert_eq!(spearman(&[1.0], &[1.0]), None);
    }
}

/// A metric over the seeds that have it: the mean with two intervals, and the spread as
/// quantiles. A figure that the data cannot give is `None` (`null` in JSON), never 0: no
/// mean without a seed, no spread or interval from one seed.
///
/// Which to use: `ci95_m` (Student t) and `mean_ci95_boot_m` (bootstrap) are intervals of
/// the *mean*; the bootstrap one stays inside the values' range, so it is the one to show
/// for a skewed or bimodal cell. `median_m` with `q25_m`–`q75_m` describe a typical run.
/// `p05_m`–`p95_m` is the single-trial 90 % prediction interval: where one more run would
/// fall, the interval to set a single published trial against.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SeedStat {
    /// Number of seeds with the metric (a run without samples has none).
    pub n: usize,
    /// Mean, metres.
    pub mean_m: Option<f64>,
    /// Sample standard deviation, metres (`None` below two seeds).
    pub std_m: Option<f64>,
    /// Half-width of the 95 % confidence interval of the mean (Student t), metres (`None`
    /// below two seeds).
    pub ci95_m: Option<f64>,
    /// The percentile bootstrap 95 % confidence interval of the mean, `[low, high]`, metres
    /// ([`bootstrap_mean_ci95`], seeded; `None` below two seeds).
    #[serde(default)]
    pub mean_ci95_boot_m: Option<(f64, f64)>,
    /// Median, metres.
    #[serde(default)]
    pub median_m: Option<f64>,
    /// First quartile, metres (`None` below two seeds, as are the other quantiles).
    #[serde(default)]
    pub q25_m: Option<f64>,
    /// Third quartile, metres.
    #[serde(default)]
    pub q75_m: Option<f64>,
    /// 5th percentile: the low end of the single-trial 90 % prediction interval, metres.
    #[serde(default)]
    pub p05_m: Option<f64>,
    /// 95th percentile: its high end, metres.
    #[serde(default)]
    pub p95_m: Option<f64>,
}

impl SeedStat {
    /// Statistics of samples.
    pub fn of(samples: &[f64]) -> SeedStat {
        let n = samples.len();
        if n == 0 {
            return SeedStat::default();
        }
        let mean = samples.iter().sum::<f64>() / n as f64;
        let median = quantile(samples, 0.5);
        if n == 1 {
            return SeedStat {
                n,
                mean_m: Some(mean),
                median_m: median,
                ..SeedStat::default()
            };
        }
        let var = samples.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        SeedStat {
            n,
            mean_m: Some(mean),
            std_m: Some(var.sqrt()),
            ci95_m: mean_t_ci95(samples).map(|(_, half)| half),
            mean_ci95_boot_m: bootstrap_mean_ci95(samples),
            median_m: median,
            q25_m: quantile(samples, 0.25),
            q75_m: quantile(samples, 0.75),
            p05_m: quantile(samples, 0.05),
            p95_m: quantile(samples, 0.95),
        }
    }

    /// Statistics of the samples that exist (a run without samples gives `None`).
    pub fn of_present(samples: &[Option<f64>]) -> SeedStat {
        SeedStat::of(&samples.iter().flatten().copied().collect::<Vec<_>>())
    }

    /// Whether a single trial's `value` falls inside the 90 % prediction interval (ends
    /// included); `None` without an interval.
    pub fn in_pi90(&self, value: f64) -> Option<bool> {
        Some(self.p05_m? <= value && value <= self.p95_m?)
    }
}
