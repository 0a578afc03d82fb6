//! Replay: run the controller over a recorded log, as it ran on the machine.
//!
//! # Log format (`paddysim replay log v1`)
//! A text file, one record a line, fields separated by single spaces; `#` starts a comment
//! line and blank lines are skipped. Every record starts with its time stamp in seconds on
//! the machine's clock:
//!
//! ```text
//! <t_s> NMEA <sentence exactly as the receiver sent it, without CR LF>
//! <t_s> ATT <heading_rad> <yaw_rate_radps> <roll_rad> <pitch_rad>
//! <t_s> POT <adc_counts>
//! ```
//!
//! Records must be in time order. The controller ticks every `tick_period_s` (5 Hz) from
//! the first record's time; all records stamped at or before a tick are fed to the
//! controller before that tick runs.

pub mod synthetic;

use controller::controller::{AttitudeSample, Controller, PotentiometerReading, Status};
use std::fmt::Write as _;

/// One record of a replay log.
#[derive(Debug, Clone, PartialEq)]
pub enum Record {
    /// A receiver sentence.
    Nmea {
        /// Time of arrival, seconds.
        t_s: f64,
        /// The sentence's bytes, without CR LF.
        line: Vec<u8>,
    },
    /// An attitude sample.
    Attitude {
        /// Time of the sample, seconds.
        t_s: f64,
        /// The sample.
        sample: AttitudeSample,
    },
    /// A potentiometer reading.
    Pot {
        /// Time of the reading, seconds.
        t_s: f64,
        /// The reading.
        reading: PotentiometerReading,
    },
}

impl Record {
    /// The record's time stamp.
    pub fn t_s(&self) -> f64 {
        match self {
            Record::Nmea { t_s, .. } | Record::Attitude { t_s, .. } | Record::Pot { t_s, .. } => {
                *t_s
            }
        }
    }

    /// The record as one log line (without the newline).
    pub fn to_line(&self) -> String {
        match self {
            Record::Nmea { t_s, line } => {
                format!("{t_s:.3} NMEA {}", String::from_utf8_lossy(line).trim_end())
            }
            Record::Attitude { t_s, sample } => format!(
                "{t_s:.3} ATT {:.6} {:.6} {:.6} {:.6}",
                sample.heading_rad, sample.yaw_rate_radps, sample.roll_rad, sample.pitch_rad
            ),
            Record::Pot { t_s, reading } => format!("{t_s:.3} POT {}", reading.counts),
        }
    }
}

/// A log line that could not be read, with its line number.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("line {line}: {what}")]
pub struct LogError {
    /// 1-based line number.
    pub line: usize,
    /// What is wrong, naming the field and the value.
    pub what: String,
}

fn field<'a>(
    parts: &mut impl Iterator<Item = &'a str>,
    line: usize,
    name: &str,
) -> Result<&'a str, LogError> {
    parts.next().ok_or_else(|| LogError {
        line,
        what: format!("missing field {name}"),
    })
}

fn number(text: &str, line: usize, name: &str) -> Result<f64, LogError> {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(LogError {
            line,
            what: format!("{name} = {text:?} is not a finite number"),
        }),
    }
}

/// Parse a whole log. Records out of time order are an error.
pub fn parse_log(text: &str) -> Result<Vec<Record>, LogError> {
    let mut records = Vec::new();
    let mut last_t = f64::NEG_INFINITY;
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let raw = raw.trim_end_matches('\r');
        if raw.trim().is_empty() || raw.starts_with('#') {
            continue;
        }
        let (t_text, rest) = raw.split_once(' ').ok_or_else(|| LogError {
            line: line_no,
            what: format!("expected '<t_s> <KIND> ...', found {raw:?}"),
        })?;
        let t_s = number(t_text, line_no, "t_s")?;
        if t_s < last_t {
            return Err(LogError {
                line: line_no,
                what: format!("t_s = {t_s} is before the previous record's {last_t}"),
            });
        }
        last_t = t_s;
        let (kind, payload) = rest.split_once(' ').unwrap_or((rest, ""));
        let record = match kind {
            "NMEA" => Record::Nmea {
                t_s,
                line: payload.as_bytes().to_vec(),
            },
            "ATT" => {
                let mut parts = payload.split(' ');
                let mut next = |name: &str| -> Result<f64, LogError> {
                    number(field(&mut parts, line_no, name)?, line_no, name)
                };
                Record::Attitude {
                    t_s,
                    sample: AttitudeSample {
                        heading_rad: next("heading_rad")?,
                        yaw_rate_radps: next("yaw_rate_radps")?,
                        roll_rad: next("roll_rad")?,
                        pitch_rad: next("pitch_rad")?,
                    },
                }
            }
            "POT" => {
                let text = payload.trim();
                let counts = text.parse::<u16>().map_err(|_| LogError {
                    line: line_no,
                    what: format!("adc_counts = {text:?} is not an integer in [0, 65535]"),
                })?;
                Record::Pot {
                    t_s,
                    reading: PotentiometerReading { counts },
                }
            }
            other => {
                return Err(LogError {
                    line: line_no,
                    what: format!("unknown record kind {other:?} (expected NMEA, ATT or POT)"),
                })
            }
        };
        records.push(record);
    }
    Ok(records)
}

/// What a replay produced: one status a tick, and the inputs the controller refused.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayOutput {
    /// One status per tick.
    pub statuses: Vec<Status>,
    /// Refused inputs: time stamp and the controller's error.
    pub refused: Vec<(f64, String)>,
}

/// Feed `records` to `controller`, ticking every `tick_period_s`.
pub fn replay(controller: &mut Controller, records: &[Record], tick_period_s: f64) -> ReplayOutput {
    let mut out = ReplayOutput {
        statuses: Vec::new(),
        refused: Vec::new(),
    };
    let (Some(first), Some(last)) = (records.first(), records.last()) else {
        return out;
    };
    let t0 = first.t_s();
    let mut next = 0;
    let mut k = 1u64;
    loop {
        let tick_t = t0 + k as f64 * tick_period_s;
        while let Some(r) = records.get(next) {
            if r.t_s() > tick_t {
                break;
            }
            let result = match r {
                Record::Nmea { t_s, line } => controller.on_nmea(*t_s, line),
                Record::Attitude { t_s, sample } => controller.on_attitude(*t_s, *sample),
                Record::Pot { t_s, reading } => {
                    controller.on_potentiometer(*t_s, *reading).map(|_| ())
                }
            };
            if let Err(e) = result {
                out.refused.push((r.t_s(), e.to_string()));
            }
            next += 1;
        }
        match controller.tick(tick_t) {
            Ok(s) => out.statuses.push(s),
            Err(e) => out.refused.push((tick_t, e.to_string())),
        }
        if tick_t >= last.t_s() {
            return out;
        }
        k += 1;
    }
}

/// The CSV header of [`statuses_csv`].
pub const STATUS_CSV_HEADER: &str = "t_s,x_m,y_m,psi_rad,omega_radps,v_mps,var_x_m2,var_y_m2,var_psi_rad2,var_omega_radps2,var_v_mps2,mode,pass,offset_m,target_angle_rad,steer_target_rad,step_rate_hz";

fn opt(v: Option<f64>) -> String {
    v.map_or_else(String::new, |v| format!("{v:.6}"))
}

/// One CSV row per tick: time, estimate, covariance diagonal, mode, offset, target angle,
/// steering command (signed step rate). Empty cells where there is no value yet.
pub fn statuses_csv(statuses: &[Status]) -> String {
    let mut s = String::with_capacity(160 * (statuses.len() + 1));
    s.push_str(STATUS_CSV_HEADER);
    s.push('\n');
    for st in statuses {
        let est: [Option<f64>; 5] = std::array::from_fn(|i| st.estimate.map(|e| e[i]));
        let var: [Option<f64>; 5] = std::array::from_fn(|i| st.covariance.map(|p| p[i][i]));
        let _ = write!(s, "{:.3}", st.t_s);
        for v in est.into_iter().chain(var) {
            let _ = write!(s, ",{}", opt(v));
        }
        let _ = writeln!(
            s,
            ",{},{},{},{},{:.6},{:.1}",
            st.mode.as_str(),
            st.pass,
            opt(st.offset_m),
            opt(st.target_angle_rad),
            st.steer_target_rad,
            st.command.signed_rate_hz()
        );
    }
    s
}
