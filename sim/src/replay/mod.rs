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
//! Records must be in time order, and no two consecutive records more than
//! [`MAX_GAP_S`] apart: a longer gap is an error naming its line (the recording stopped;
//! split the log there). The controller ticks every `tick_period_s` (5 Hz) from the first
//! record's time; all records stamped at or before a tick are fed to the controller before
//! that tick runs. Each tick's status is handed to the caller as it is made, so a replay
//! holds no more than one status, however long the log.
//!
//! # Modules
//! - [`synthetic`]: a synthetic hand-driven log;
//! - [`capture`]: the streaming reader of a raw receiver capture;
//! - [`clock`]: ISO-8601 time stamps and the UTC day rollover;
//! - [`attitude`]: the attitude CSV beside a capture;
//! - [`capture_replay`]: a capture's survey reading and its replay through the controller.

pub mod attitude;
pub mod capture;
pub mod capture_replay;
pub mod clock;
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

/// The longest time between two consecutive records, seconds. A working recording holds
/// a record every 50 ms (the attitude sensor at 20 Hz, the receiver at 1 Hz); after a
/// minute without any the recording has stopped (a paused logger, two sessions joined),
/// and ticking the controller through the silence would only coast on stale data (its
/// estimate is flagged degraded after `gps.max_coast_s`, 3 s by default). Two records
/// 10⁶ s apart once made 5·10⁶ ticks and exhausted the memory.
pub const MAX_GAP_S: f64 = 60.0;

/// Parse a whole log. Records out of time order, or more than [`MAX_GAP_S`] after the
/// previous one, are an error.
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
        if last_t.is_finite() && t_s - last_t > MAX_GAP_S {
            return Err(LogError {
                line: line_no,
                what: format!(
                    "t_s = {t_s} is {} s after the previous record's {last_t}: gaps longer \
                     than {MAX_GAP_S} s are refused (the recording stopped; split the log \
                     here)",
                    t_s - last_t
                ),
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

/// What a replay hands its caller, as it goes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ReplayEvent<'a> {
    /// The status of one tick.
    Tick(&'a Status),
    /// An input or a tick the controller refused: its time stamp and the error.
    Refused {
        /// Time stamp of the record or the tick, seconds.
        t_s: f64,
        /// The controller's error.
        error: &'a str,
    },
}

/// How much a replay did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ReplayCounts {
    /// Ticks run.
    pub ticks: u64,
    /// Inputs and ticks the controller refused.
    pub refused: u64,
}

/// Feed `records` to `controller`, ticking every `tick_period_s`, and hand each tick's
/// status and each refusal to `on_event` as it happens (nothing is collected: memory does
/// not grow with the log). An error of `on_event` (a write that failed) stops the replay
/// and is returned.
pub fn replay<E>(
    controller: &mut Controller,
    records: &[Record],
    tick_period_s: f64,
    mut on_event: impl FnMut(ReplayEvent<'_>) -> Result<(), E>,
) -> Result<ReplayCounts, E> {
    let mut counts = ReplayCounts::default();
    let (Some(first), Some(last)) = (records.first(), records.last()) else {
        return Ok(counts);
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
                counts.refused += 1;
                on_event(ReplayEvent::Refused {
                    t_s: r.t_s(),
                    error: &e.to_string(),
                })?;
            }
            next += 1;
        }
        match controller.tick(tick_t) {
            Ok(s) => {
                counts.ticks += 1;
                on_event(ReplayEvent::Tick(&s))?;
            }
            Err(e) => {
                counts.refused += 1;
                on_event(ReplayEvent::Refused {
                    t_s: tick_t,
                    error: &e.to_string(),
                })?;
            }
        }
        if tick_t >= last.t_s() {
            return Ok(counts);
        }
        k += 1;
    }
}

/// The CSV header of [`status_csv_row`].
pub const STATUS_CSV_HEADER: &str = "t_s,x_m,y_m,psi_rad,omega_radps,v_mps,var_x_m2,var_y_m2,var_psi_rad2,var_omega_radps2,var_v_mps2,mode,pass,offset_m,target_angle_rad,steer_target_rad,step_rate_hz";

fn opt(v: Option<f64>) -> String {
    v.map_or_else(String::new, |v| format!("{v:.6}"))
}

/// One tick as a CSV row with its newline: time, estimate, covariance diagonal, mode,
/// offset, target angle, steering command (signed step rate). Empty cells where there is
/// no value yet.
pub fn status_csv_row(st: &Status) -> String {
    let mut s = String::with_capacity(160);
    // The paper's five states; the crab angle (issue 11) is left out to keep the format.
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
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use controller::config::ControllerConfig;

    #[test]
    fn a_gap_longer_than_a_minute_is_refused_naming_its_line() {
        let ok = "0.000 POT 512\n60.000 POT 512\n";
        assert_eq!(parse_log(ok).unwrap().len(), 2);
        let e = parse_log("0.000 POT 512\n# a pause\n1000000.000 POT 512\n").unwrap_err();
        assert_eq!(e.line, 3);
        assert!(e.what.contains("1000000 s after"), "{}", e.what);
    }

    /// The ticks reach the caller one by one as they are made: a caller that stops after
    /// the third has seen three, and the replay stopped there (nothing collected first).
    #[test]
    fn each_tick_is_handed_over_as_it_is_made() {
        let records = parse_log("0.000 POT 512\n50.000 POT 512\n").unwrap();
        let mut ctl = Controller::new(ControllerConfig::default()).unwrap();
        let mut seen = 0;
        let stopped = replay(&mut ctl, &records, 0.2, |ev| {
            if let ReplayEvent::Tick(_) = ev {
                seen += 1;
            }
            if seen == 3 {
                Err("enough")
            } else {
                Ok(())
            }
        });
        assert_eq!(stopped, Err("enough"));
        assert_eq!(seen, 3);
        let mut ctl = Controller::new(ControllerConfig::default()).unwrap();
        let counts = replay(&mut ctl, &records, 0.2, |_| Ok::<(), ()>(())).unwrap();
        assert_eq!(counts.ticks, 250);
    }
}
