//! How the commands print figures that may be missing: a metric no run could give is
//! shown as such, never as a number.

use sim::lab::sweep::SeedStat;

/// Metres as centimetres with two decimals, or `—` when there is no value.
pub fn cm(v: Option<f64>) -> String {
    v.map_or_else(|| "—".into(), |v| format!("{:.2}", v * 100.0))
}

/// A mean over seeds with its 95 % interval in centimetres: `4.52 ± 0.31`, or
/// `4.52 (n = 1)` where one seed gives no interval, or `— (n = 0)` without a seed.
pub fn cm_ci(s: &SeedStat) -> String {
    match (s.mean_m, s.ci95_m) {
        (Some(m), Some(ci)) => format!("{:.2} ± {:.2}", m * 100.0, ci * 100.0),
        (Some(m), None) => format!("{:.2} (n = {})", m * 100.0, s.n),
        (None, _) => format!("— (n = {})", s.n),
    }
}

/// A value for a CSV cell, metres with six decimals, empty when missing.
pub fn csv_m(v: Option<f64>) -> String {
    v.map_or_else(String::new, |v| format!("{v:.6}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Caught: `--seeds 1` printed `± 0.00`, an interval of zero width.
    #[test]
    fn one_seed_has_no_interval_and_none_has_no_mean() {
        assert_eq!(cm_ci(&SeedStat::of(&[0.0452])), "4.52 (n = 1)");
        assert_eq!(cm_ci(&SeedStat::of(&[])), "— (n = 0)");
        assert!(cm_ci(&SeedStat::of(&[0.04, 0.05])).contains(" ± "));
        assert_eq!(cm(None), "—");
        assert_eq!(csv_m(None), "");
    }
}
