//! Tracking metrics: RMS and max−min of an offset, accumulated as the run goes so a long run
//! needs no per-tick memory.

use serde::{Deserialize, Serialize};

/// Running sums of a signed offset.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Accumulator {
    n: u64,
    sum: f64,
    sum_sq: f64,
    min: f64,
    max: f64,
}

impl Accumulator {
    /// Add one sample; non-finite samples are ignored.
    pub fn push(&mut self, v: f64) {
        if !v.is_finite() {
            return;
        }
        if self.n == 0 {
            self.min = v;
            self.max = v;
        } else {
            self.min = self.min.min(v);
            self.max = self.max.max(v);
        }
        self.n += 1;
        self.sum += v;
        self.sum_sq += v * v;
    }

    /// The statistics so far.
    pub fn stat(&self) -> OffsetStat {
        if self.n == 0 {
            return OffsetStat::default();
        }
        let n = self.n as f64;
        OffsetStat {
            n: self.n,
            rms_m: (self.sum_sq / n).sqrt(),
            mean_m: self.sum / n,
            max_min_m: self.max - self.min,
            max_abs_m: self.max.abs().max(self.min.abs()),
        }
    }
}

/// Statistics of an offset over the row-following parts of a run.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OffsetStat {
    /// Number of samples.
    pub n: u64,
    /// Root mean square, metres (the paper's "offset RMS").
    pub rms_m: f64,
    /// Mean (a bias to one side), metres.
    pub mean_m: f64,
    /// Largest minus smallest, metres (the paper's "max−min").
    pub max_min_m: f64,
    /// Largest magnitude, metres.
    pub max_abs_m: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_forms() {
        let mut a = Accumulator::default();
        for v in [0.03, -0.04, 0.0, 0.05] {
            a.push(v);
        }
        a.push(f64::NAN);
        let s = a.stat();
        assert_eq!(s.n, 4);
        assert!((s.rms_m - ((0.0009f64 + 0.0016 + 0.0025) / 4.0).sqrt()).abs() < 1e-15);
        assert!((s.max_min_m - 0.09).abs() < 1e-15);
        assert!((s.mean_m - 0.01).abs() < 1e-15);
        assert_eq!(s.max_abs_m, 0.05);
        assert_eq!(Accumulator::default().stat().n, 0);
    }
}
