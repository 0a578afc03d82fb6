//! A run as the figures see it: plain numbers, so that this crate needs nothing of the
//! simulator's types (the `sim` crate fills these from its log).

use serde::{Deserialize, Serialize};

/// One controller tick.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TraceSample {
    /// Time, s.
    pub t_s: f64,
    /// Distance driven since the start, m.
    pub distance_m: f64,
    /// The true reference point, field frame, m.
    pub true_xy_m: [f64; 2],
    /// The last GPS fix, field frame, m (repeated until the next one).
    pub gps_xy_m: Option<[f64; 2]>,
    /// The controller's estimate, field frame, m.
    pub est_xy_m: Option<[f64; 2]>,
    /// The controller is following a row (not turning, acquiring or waiting).
    pub following_row: bool,
    /// True offset from the current pass, m.
    pub true_offset_m: f64,
    /// The controller's offset, m.
    pub est_offset_m: Option<f64>,
    /// Front-wheel angle commanded, rad.
    pub steer_cmd_rad: f64,
    /// True front-wheel angle, rad.
    pub steer_true_rad: f64,
}

/// A straight line segment in the field frame, m.
pub type Segment = [[f64; 2]; 2];

/// What a trace's "truth" is: a simulated run knows where the machine really was; a replayed
/// capture has only its receiver's fixes, which the figures then draw in the truth's place
/// and must name as such.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Truth {
    /// The simulator's true reference point and its true offset.
    #[default]
    Simulated,
    /// A capture's fixes and their cross-track error against the line.
    Fixes,
}

impl Truth {
    /// The legend's name of the truth's track.
    pub fn track_label(self) -> &'static str {
        match self {
            Truth::Simulated => "ground truth",
            Truth::Fixes => "receiver fixes (a capture has no truth)",
        }
    }

    /// The legend's name of the truth's offset.
    pub fn offset_label(self) -> &'static str {
        match self {
            Truth::Simulated => "true offset",
            Truth::Fixes => "XTE of the fixes",
        }
    }
}

/// A whole run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RunTrace {
    /// What to call it in titles, e.g. `paper-row-0.7, seed 1`.
    pub title: String,
    /// The ticks in time order.
    pub samples: Vec<TraceSample>,
    /// The planned passes.
    pub passes: Vec<Segment>,
    /// Offset beyond which the stationary steering angle takes over, m.
    pub stationary_band_m: f64,
    /// What `true_xy_m` and `true_offset_m` hold.
    pub truth: Truth,
    /// The receiver's fix rate, Hz, where the source knows it better than the ticks show
    /// (a capture's fixes counted over its duration: a 10 Hz receiver read by 5 Hz ticks);
    /// `None`: measured from the fixes the ticks hold ([`RunTrace::fix_rate_hz`]).
    pub fix_rate_hz: Option<f64>,
}

impl RunTrace {
    /// The GPS fixes: each distinct position once, with the time it first appeared.
    pub fn fixes(&self) -> Vec<(f64, [f64; 2])> {
        let mut out: Vec<(f64, [f64; 2])> = Vec::new();
        for s in &self.samples {
            if let Some(p) = s.gps_xy_m {
                if out.last().is_none_or(|(_, q)| *q != p) {
                    out.push((s.t_s, p));
                }
            }
        }
        out
    }

    /// The fixes per second: [`RunTrace::fix_rate_hz`]'s field where set, else one over the
    /// median interval between the distinct fixes (`None` below two fixes).
    pub fn fix_rate_hz(&self) -> Option<f64> {
        if let Some(hz) = self.fix_rate_hz.filter(|hz| hz.is_finite() && *hz > 0.0) {
            return Some(hz);
        }
        let times: Vec<f64> = self.fixes().iter().map(|(t, _)| *t).collect();
        median_rate_hz(&times)
    }

    /// The ticks per second: one over the median interval between the samples.
    pub fn tick_rate_hz(&self) -> Option<f64> {
        let times: Vec<f64> = self.samples.iter().map(|s| s.t_s).collect();
        median_rate_hz(&times)
    }

    /// Index ranges of the samples where the controller follows a row.
    pub fn row_stretches(&self) -> Vec<std::ops::Range<usize>> {
        let mut out = Vec::new();
        let mut start = None;
        for (i, s) in self.samples.iter().enumerate() {
            match (s.following_row, start) {
                (true, None) => start = Some(i),
                (false, Some(a)) => {
                    out.push(a..i);
                    start = None;
                }
                _ => {}
            }
        }
        if let Some(a) = start {
            out.push(a..self.samples.len());
        }
        out
    }
}

/// One over the median interval between `times` (in order), `None` below two or when the
/// median interval is not positive. The median, so that a dropped fix or a pause does not
/// move it.
fn median_rate_hz(times: &[f64]) -> Option<f64> {
    let mut dt: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    if dt.is_empty() {
        return None;
    }
    dt.sort_by(f64::total_cmp);
    let mid = dt[dt.len() / 2];
    (mid > 0.0 && mid.is_finite()).then(|| 1.0 / mid)
}

/// A rate for a legend: "10 Hz", "2.5 Hz", or "every 2 s" below 1 Hz.
pub fn rate_label(hz: f64) -> String {
    if hz < 0.95 {
        return format!("every {} s", trimmed(1.0 / hz));
    }
    format!("{} Hz", trimmed(hz))
}

/// `x` with one decimal, without a trailing `.0`; a whole number within 2 % of `x` as it.
fn trimmed(x: f64) -> String {
    if (x - x.round()).abs() <= 0.02 * x.abs() {
        format!("{:.0}", x.round())
    } else {
        format!("{x:.1}")
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A run along the y axis at 0.5 m/s with a sine offset and one U-turn to x = 3 m.
    pub fn synthetic_trace() -> RunTrace {
        let mut samples = Vec::new();
        let mut d = 0.0;
        let mut last = [0.0, 0.0];
        let mut fix = [0.0, 0.0];
        for k in 0..400 {
            let t = 0.2 * f64::from(k);
            let (x, y, row, off) = if t < 30.0 {
                let off = 0.04 * (0.4 * t).sin();
                (off, 0.5 * t, true, off)
            } else if t < 50.0 {
                let a = std::f64::consts::PI * (t - 30.0) / 20.0;
                (1.5 - 1.5 * a.cos(), 15.0 + 1.5 * a.sin(), false, 1.0)
            } else {
                let off = 0.03 * (0.5 * t).cos();
                (3.0 + off, 15.0 - 0.5 * (t - 50.0), true, off)
            };
            d += ((x - last[0]).powi(2) + (y - last[1]).powi(2)).sqrt();
            last = [x, y];
            if k % 5 == 0 {
                fix = [x + 0.01 * (7.0 * t).sin(), y];
            }
            samples.push(TraceSample {
                t_s: t,
                distance_m: d,
                true_xy_m: [x, y],
                gps_xy_m: Some(fix),
                est_xy_m: Some([x + 0.005, y]),
                following_row: row,
                true_offset_m: off,
                est_offset_m: row.then_some(off + 0.005),
                steer_cmd_rad: 0.1 * (0.4 * t).cos(),
                steer_true_rad: 0.1 * (0.4 * t - 0.2).cos(),
            });
        }
        RunTrace {
            title: "synthetic".into(),
            samples,
            passes: vec![[[0.0, 0.0], [0.0, 15.0]], [[3.0, 15.0], [3.0, 0.0]]],
            stationary_band_m: 0.05,
            truth: Truth::Simulated,
            fix_rate_hz: None,
        }
    }

    /// Caught: the track's legend said "GPS fix (1 Hz)" for a 10 Hz capture.
    #[test]
    fn rates_are_measured_and_labelled() {
        let mut t = synthetic_trace();
        assert_eq!(t.fix_rate_hz().map(rate_label).as_deref(), Some("1 Hz"));
        assert_eq!(t.tick_rate_hz().map(rate_label).as_deref(), Some("5 Hz"));
        t.fix_rate_hz = Some(10.02);
        assert_eq!(t.fix_rate_hz().map(rate_label).as_deref(), Some("10 Hz"));
        assert_eq!(rate_label(2.5), "2.5 Hz");
        assert_eq!(rate_label(0.5), "every 2 s");
        assert_eq!(median_rate_hz(&[1.0]), None);
    }

    #[test]
    fn fixes_are_the_distinct_positions() {
        let t = synthetic_trace();
        let fixes = t.fixes();
        // One fix per second over 80 s (the synthetic fix changes every whole second).
        assert_eq!(fixes.len(), 80);
        assert!(fixes.windows(2).all(|w| w[0].0 < w[1].0));
    }

    #[test]
    fn row_stretches_leave_the_turn_out() {
        let t = synthetic_trace();
        let stretches = t.row_stretches();
        assert_eq!(stretches.len(), 2);
        assert_eq!(stretches[0], 0..150);
        assert_eq!(stretches[1].start, 250);
    }
}
