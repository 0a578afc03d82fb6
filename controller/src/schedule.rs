//! Speed-scheduled guidance gains: the paper concludes that `L_T` and the PID gains must
//! change with ground speed. A schedule is a list of gain sets at increasing speeds; the
//! controller interpolates linearly at its estimated speed and holds the end points beyond
//! them. `paddysim tune` writes one as JSON (`GainSchedule::from_json`).

use crate::config::ConfigError;
#[cfg(feature = "serde")]
use serde::{Deserialize, Serialize};

/// The gains at one ground speed.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(Serialize, Deserialize),
    serde(deny_unknown_fields)
)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct GainPoint {
    /// Ground speed, m/s.
    pub speed_mps: f64,
    /// Target point distance `L_T`, m.
    pub lt_m: f64,
    /// Proportional gain.
    pub kp: f64,
    /// Integral gain, 1/s.
    pub ki: f64,
    /// Derivative gain, s.
    pub kd: f64,
    /// Stationary steering angle, degrees.
    pub stationary_angle_deg: f64,
}

/// Gains by speed.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(Serialize, Deserialize),
    serde(deny_unknown_fields)
)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct GainSchedule {
    /// Gain sets at strictly increasing speeds.
    pub points: Vec<GainPoint>,
}

fn bad(field: String, value: impl ToString, reason: &str) -> ConfigError {
    ConfigError {
        field,
        value: value.to_string(),
        reason: reason.to_string(),
    }
}

impl GainSchedule {
    /// Check every point (the same ranges as the fixed gains) and the order of the speeds;
    /// errors name the field, e.g. `guidance.schedule.points[1].kp`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let at = |i: usize, name: &str| format!("guidance.schedule.points[{i}].{name}");
        if self.points.is_empty() {
            return Err(bad(
                "guidance.schedule.points".into(),
                "[]",
                "needs at least one gain set",
            ));
        }
        for (i, p) in self.points.iter().enumerate() {
            for (name, v, lo, hi) in [
                ("speed_mps", p.speed_mps, 0.0, 10.0),
                ("lt_m", p.lt_m, 0.1, 20.0),
                ("kp", p.kp, 0.0, 20.0),
                ("ki", p.ki, 0.0, 20.0),
                ("kd", p.kd, 0.0, 20.0),
                ("stationary_angle_deg", p.stationary_angle_deg, 5.0, 20.0),
            ] {
                if !(v.is_finite() && v >= lo && v <= hi) {
                    return Err(bad(
                        at(i, name),
                        v,
                        &format!("must be a number in [{lo}, {hi}]"),
                    ));
                }
            }
            if i > 0 && p.speed_mps <= self.points[i - 1].speed_mps {
                return Err(bad(
                    at(i, "speed_mps"),
                    p.speed_mps,
                    "speeds must increase from one point to the next",
                ));
            }
        }
        Ok(())
    }

    /// The gains at `speed_mps`: linear between the two points around it, the end point's
    /// beyond the ends (and for a speed that is not a number). The schedule must be valid.
    pub fn at(&self, speed_mps: f64) -> GainPoint {
        let pts = &self.points;
        let (Some(first), Some(last)) = (pts.first(), pts.last()) else {
            return GainPoint {
                speed_mps,
                lt_m: 1.0,
                kp: 0.0,
                ki: 0.0,
                kd: 0.0,
                stationary_angle_deg: 7.0,
            };
        };
        if !speed_mps.is_finite() || speed_mps <= first.speed_mps {
            return *first;
        }
        if speed_mps >= last.speed_mps {
            return *last;
        }
        let k = pts
            .windows(2)
            .position(|w| speed_mps <= w[1].speed_mps)
            .unwrap_or(pts.len() - 2);
        let (a, b) = (pts[k], pts[k + 1]);
        let f = (speed_mps - a.speed_mps) / (b.speed_mps - a.speed_mps);
        let mix = |x: f64, y: f64| x + f * (y - x);
        GainPoint {
            speed_mps,
            lt_m: mix(a.lt_m, b.lt_m),
            kp: mix(a.kp, b.kp),
            ki: mix(a.ki, b.ki),
            kd: mix(a.kd, b.kd),
            stationary_angle_deg: mix(a.stationary_angle_deg, b.stationary_angle_deg),
        }
    }

    /// Read a schedule from JSON (the file `paddysim tune` writes) and validate it.
    #[cfg(feature = "serde")]
    pub fn from_json(text: &str) -> Result<GainSchedule, ConfigError> {
        let s: GainSchedule = serde_json::from_str(text)
            .map_err(|e| bad("guidance.schedule".into(), "(file)", &e.to_string()))?;
        s.validate()?;
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(v: f64, lt: f64, kp: f64) -> GainPoint {
        GainPoint {
            speed_mps: v,
            lt_m: lt,
            kp,
            ki: 0.0,
            kd: kp,
            stationary_angle_deg: 7.0,
        }
    }

    fn schedule() -> GainSchedule {
        GainSchedule {
            points: vec![
                point(0.3, 0.8, 0.6),
                point(0.7, 1.0, 0.5),
                point(1.2, 1.5, 0.2),
            ],
        }
    }

    #[test]
    fn interpolates_between_points_and_holds_the_ends() {
        let s = schedule();
        s.validate().unwrap();
        assert_eq!(s.at(0.7), s.points[1]);
        let mid = s.at(0.5);
        assert!((mid.lt_m - 0.9).abs() < 1e-12 && (mid.kp - 0.55).abs() < 1e-12);
        let q = s.at(0.95);
        assert!((q.lt_m - 1.25).abs() < 1e-12 && (q.kd - 0.35).abs() < 1e-12);
        assert_eq!(s.at(0.1), s.points[0]);
        assert_eq!(s.at(3.0), s.points[2]);
        assert_eq!(s.at(f64::NAN), s.points[0]);
    }

    #[test]
    fn bad_schedules_name_the_point_and_field() {
        let mut s = schedule();
        s.points[1].speed_mps = 0.3;
        let e = s.validate().unwrap_err();
        assert_eq!(e.field, "guidance.schedule.points[1].speed_mps");
        let mut s = schedule();
        s.points[2].kp = f64::NAN;
        assert_eq!(
            s.validate().unwrap_err().field,
            "guidance.schedule.points[2].kp"
        );
        assert!(GainSchedule::default().validate().is_err());
    }

    #[cfg(feature = "serde")]
    #[test]
    fn loads_from_json() {
        let text = r#"{"points": [
            {"speed_mps": 0.3, "lt_m": 0.8, "kp": 0.6, "ki": 0, "kd": 0.6, "stationary_angle_deg": 7},
            {"speed_mps": 1.2, "lt_m": 1.5, "kp": 0.2, "ki": 0, "kd": 0.2, "stationary_angle_deg": 7}
        ]}"#;
        let s = GainSchedule::from_json(text).unwrap();
        assert!((s.at(0.75).lt_m - 1.15).abs() < 1e-12);
        let e = GainSchedule::from_json(&text.replace("\"kp\": 0.2", "\"kp\": -1")).unwrap_err();
        assert_eq!(e.field, "guidance.schedule.points[1].kp");
        assert!(GainSchedule::from_json("{\"points\": [{\"speed\": 1}]}").is_err());
    }
}
