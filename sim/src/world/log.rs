//! The run log as CSV, one row per controller tick, and its reader (so that figures and
//! reports can be made again from a log without running anything).

use crate::world::run::{TickRecord, WheelTick};
use controller::uturn::Mode;

/// The CSV header of [`ticks_csv`].
pub const TICKS_CSV_HEADER: &str = "t_s,true_x_m,true_y_m,true_heading_rad,true_roll_rad,true_pitch_rad,true_speed_mps,true_steer_rad,sinkage_front_m,sinkage_rear_left_m,sinkage_rear_right_m,slip_front,slip_rear_left,slip_rear_right,gps_x_m,gps_y_m,gyro_heading_rad,mode,pass,est_x_m,est_y_m,est_heading_rad,est_offset_m,target_angle_rad,steer_target_rad,step_rate_hz,true_offset_m";

/// The columns of the wheels' forces, after [`TICKS_CSV_HEADER`]'s (written by every run
/// since they were added; a log without them still reads).
pub const WHEELS_CSV_HEADER: &str = "normal_front_n,normal_rear_left_n,normal_rear_right_n,long_front_n,long_rear_left_n,long_rear_right_n,lat_front_n,lat_rear_left_n,lat_rear_right_n,resistance_front_n,resistance_rear_left_n,resistance_rear_right_n,slip_angle_front_rad,slip_angle_rear_left_rad,slip_angle_rear_right_rad,tow_n";

/// The log as CSV, one row per controller tick; empty cells where there is no value. The
/// wheels' columns come after the others, so the first columns of a row are what they were
/// before the wheels were logged.
pub fn ticks_csv(ticks: &[TickRecord]) -> String {
    use std::fmt::Write as _;
    let o = |v: Option<f64>| v.map_or_else(String::new, |v| format!("{v:.6}"));
    let mut s = String::with_capacity(260 * (ticks.len() + 1));
    s.push_str(TICKS_CSV_HEADER);
    s.push(',');
    s.push_str(WHEELS_CSV_HEADER);
    s.push('\n');
    for r in ticks {
        let _ = writeln!(
            s,
            "{:.3},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.5},{:.5},{:.5},{},{},{},{},{},{},{},{},{},{},{:.6},{:.1},{:.6},{}",
            r.t_s,
            r.true_x_m,
            r.true_y_m,
            r.true_heading_rad,
            r.true_roll_rad,
            r.true_pitch_rad,
            r.true_speed_mps,
            r.true_steer_rad,
            r.sinkage_m[0],
            r.sinkage_m[1],
            r.sinkage_m[2],
            r.slip[0],
            r.slip[1],
            r.slip[2],
            o(r.gps_x_m),
            o(r.gps_y_m),
            o(r.gyro_heading_rad),
            r.mode.map_or("", |m| m.as_str()),
            r.pass,
            o(r.est_x_m),
            o(r.est_y_m),
            o(r.est_heading_rad),
            o(r.est_offset_m),
            o(r.target_angle_rad),
            r.steer_target_rad,
            r.step_rate_hz,
            r.true_offset_m,
            wheel_cells(r.wheels.as_ref())
        );
    }
    s
}

/// The wheels' cells of a row: forces to the millinewton, angles to the microradian;
/// empty cells without them.
fn wheel_cells(w: Option<&WheelTick>) -> String {
    use std::fmt::Write as _;
    let Some(w) = w else {
        return ",".repeat(WHEELS_CSV_HEADER.split(',').count() - 1);
    };
    let mut s = String::with_capacity(160);
    for v in [w.normal_n, w.long_n, w.lat_n, w.resistance_n] {
        for x in v {
            let _ = write!(s, "{x:.3},");
        }
    }
    for x in w.slip_angle_rad {
        let _ = write!(s, "{x:.6},");
    }
    let _ = write!(s, "{:.3}", w.tow_n);
    s
}

/// Largest magnitude a log value may have. Nothing a run logs comes near it: positions
/// lie within the terrain's ±1e5 m plus what the divergence guard's 20 m/s covers in the
/// longest run (86 400 s: 1.7e6 m), times within 86 400 s, stepper rates within
/// thousands of steps a second, angles, speeds and slips far smaller. A larger value (or a
/// NaN or an infinity) is refused with its line and column: one value of 1e306 hung the
/// figures of `paddysim report`.
pub const MAX_LOG_VALUE: f64 = 1e7;

/// A log that could not be read, naming the line and the column.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("log line {line}, column {column}: {message}")]
pub struct LogError {
    /// 1-based line.
    pub line: usize,
    /// Column name.
    pub column: String,
    /// What is wrong.
    pub message: String,
}

/// A cell's number: `None` when empty; an error naming the line and column when it is not
/// a number, or not a physical value (finite, within [`MAX_LOG_VALUE`]).
fn value(line: usize, column: &str, cell: &str) -> Result<Option<f64>, LogError> {
    if cell.is_empty() {
        return Ok(None);
    }
    let error = |message: String| LogError {
        line,
        column: column.into(),
        message,
    };
    match cell.parse::<f64>() {
        Ok(v) if v.is_finite() && v.abs() <= MAX_LOG_VALUE => Ok(Some(v)),
        Ok(_) => Err(error(format!(
            "{cell:?} is not a physical value (finite, within ±{MAX_LOG_VALUE:e})"
        ))),
        Err(_) => Err(error(format!("{cell:?} is not a number"))),
    }
}

/// Read a log [`ticks_csv`] wrote. Columns are found by name, so a log with extra columns
/// (or in another order) reads too; each one [`TICKS_CSV_HEADER`] names must be there.
pub fn parse_ticks_csv(text: &str) -> Result<Vec<TickRecord>, LogError> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines.next().ok_or_else(|| LogError {
        line: 1,
        column: String::new(),
        message: "empty log: no header".into(),
    })?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let mut index = std::collections::HashMap::new();
    for wanted in TICKS_CSV_HEADER.split(',') {
        let at = names
            .iter()
            .position(|n| *n == wanted)
            .ok_or_else(|| LogError {
                line: 1,
                column: wanted.into(),
                message: "missing from the header".into(),
            })?;
        index.insert(wanted, at);
    }
    // The wheels' columns: all or none (a log from before they were logged).
    let mut wheel_index = std::collections::HashMap::new();
    for wanted in WHEELS_CSV_HEADER.split(',') {
        if let Some(at) = names.iter().position(|n| *n == wanted) {
            wheel_index.insert(wanted.to_string(), at);
        }
    }
    if !wheel_index.is_empty() && wheel_index.len() != WHEELS_CSV_HEADER.split(',').count() {
        let missing = WHEELS_CSV_HEADER
            .split(',')
            .find(|w| !wheel_index.contains_key(*w))
            .unwrap_or_default();
        return Err(LogError {
            line: 1,
            column: missing.into(),
            message: "missing from the header (the other wheel columns are there)".into(),
        });
    }
    let mut out = Vec::new();
    for (i, line) in lines {
        let cells: Vec<&str> = line.split(',').collect();
        let raw = |name: &'static str| -> Result<&str, LogError> {
            cells
                .get(index[name])
                .map(|c| c.trim())
                .ok_or_else(|| LogError {
                    line: i + 1,
                    column: name.into(),
                    message: format!("the row has {} cells", cells.len()),
                })
        };
        let opt = |name: &'static str| -> Result<Option<f64>, LogError> {
            value(i + 1, name, raw(name)?)
        };
        let num = |name: &'static str| -> Result<f64, LogError> {
            opt(name)?.ok_or_else(|| LogError {
                line: i + 1,
                column: name.into(),
                message: "empty".into(),
            })
        };
        let mode_name = raw("mode")?;
        // An empty mode: a test rig drove (no controller).
        let mode = if mode_name.is_empty() {
            None
        } else {
            Some(Mode::parse(mode_name).ok_or_else(|| LogError {
                line: i + 1,
                column: "mode".into(),
                message: format!("unknown mode {mode_name:?}"),
            })?)
        };
        let wheel_num = |name: &str| -> Result<f64, LogError> {
            let at = wheel_index.get(name).copied().unwrap_or(usize::MAX);
            let c = cells.get(at).map(|c| c.trim()).unwrap_or_default();
            value(i + 1, name, c)?.ok_or_else(|| LogError {
                line: i + 1,
                column: name.into(),
                message: "empty".into(),
            })
        };
        // No wheel columns (an old log), or empty ones (a row without them): no forces.
        let no_wheels = wheel_index.is_empty()
            || cells
                .get(wheel_index["tow_n"])
                .is_none_or(|c| c.trim().is_empty());
        let wheels = if no_wheels {
            None
        } else {
            let three = |what: &str, unit: &str| -> Result<[f64; 3], LogError> {
                Ok([
                    wheel_num(&format!("{what}_front_{unit}"))?,
                    wheel_num(&format!("{what}_rear_left_{unit}"))?,
                    wheel_num(&format!("{what}_rear_right_{unit}"))?,
                ])
            };
            Some(WheelTick {
                normal_n: three("normal", "n")?,
                long_n: three("long", "n")?,
                lat_n: three("lat", "n")?,
                resistance_n: three("resistance", "n")?,
                slip_angle_rad: three("slip_angle", "rad")?,
                tow_n: wheel_num("tow_n")?,
            })
        };
        let pass_text = raw("pass")?;
        let pass = pass_text.parse().map_err(|_| LogError {
            line: i + 1,
            column: "pass".into(),
            message: format!("{pass_text:?} is not a pass number"),
        })?;
        out.push(TickRecord {
            t_s: num("t_s")?,
            true_x_m: num("true_x_m")?,
            true_y_m: num("true_y_m")?,
            true_heading_rad: num("true_heading_rad")?,
            true_roll_rad: num("true_roll_rad")?,
            true_pitch_rad: num("true_pitch_rad")?,
            true_speed_mps: num("true_speed_mps")?,
            true_steer_rad: num("true_steer_rad")?,
            sinkage_m: [
                num("sinkage_front_m")?,
                num("sinkage_rear_left_m")?,
                num("sinkage_rear_right_m")?,
            ],
            slip: [
                num("slip_front")?,
                num("slip_rear_left")?,
                num("slip_rear_right")?,
            ],
            gps_x_m: opt("gps_x_m")?,
            gps_y_m: opt("gps_y_m")?,
            gyro_heading_rad: opt("gyro_heading_rad")?,
            mode,
            pass,
            est_x_m: opt("est_x_m")?,
            est_y_m: opt("est_y_m")?,
            est_heading_rad: opt("est_heading_rad")?,
            est_offset_m: opt("est_offset_m")?,
            target_angle_rad: opt("target_angle_rad")?,
            steer_target_rad: num("steer_target_rad")?,
            step_rate_hz: num("step_rate_hz")?,
            true_offset_m: num("true_offset_m")?,
            wheels,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A two-row log whose second row holds `value` in `column`.
    fn log_with(column: &str, value: &str) -> String {
        let header: Vec<&str> = TICKS_CSV_HEADER.split(',').collect();
        let row = |v: Option<&str>| {
            header
                .iter()
                .map(|&h| match (h, v) {
                    ("mode", _) => "row",
                    ("pass", _) => "0",
                    (h, Some(v)) if h == column => v,
                    _ => "0.5",
                })
                .collect::<Vec<_>>()
                .join(",")
        };
        format!("{TICKS_CSV_HEADER}\n{}\n{}\n", row(None), row(Some(value)))
    }

    #[test]
    fn non_physical_and_non_finite_values_are_refused_with_line_column_and_value() {
        assert_eq!(
            parse_ticks_csv(&log_with("true_x_m", "1e6")).unwrap().len(),
            2
        );
        for (column, value) in [
            ("true_offset_m", "1e306"),
            ("true_x_m", "1e8"),
            ("est_offset_m", "NaN"),
            ("t_s", "inf"),
            ("gps_y_m", "-1e300"),
        ] {
            let e = parse_ticks_csv(&log_with(column, value)).unwrap_err();
            assert_eq!((e.line, e.column.as_str()), (3, column));
            assert!(e.message.contains(value), "{e}");
        }
    }

    /// A log from before the wheels were logged reads (their forces absent); a log with
    /// them reads them back; a header with only some of them is refused.
    #[test]
    fn the_wheels_columns_read_back_and_are_optional() {
        let old = parse_ticks_csv(&log_with("true_x_m", "1.0")).unwrap();
        assert!(old.iter().all(|t| t.wheels.is_none()));
        let mut s = scenarios::builtin::get("paper-row-0.7").unwrap().unwrap();
        s.run.duration_s = 2.0;
        let out = crate::world::run::run(&s, 1, true).unwrap();
        let ticks = out.ticks.unwrap();
        let back = parse_ticks_csv(&ticks_csv(&ticks)).unwrap();
        let (w, b) = (ticks[5].wheels.unwrap(), back[5].wheels.unwrap());
        assert!((w.normal_n[1] - b.normal_n[1]).abs() < 1e-3);
        assert!((w.slip_angle_rad[0] - b.slip_angle_rad[0]).abs() < 1e-6);
        let text = ticks_csv(&ticks).replacen(",tow_n", ",tow", 1);
        let e = parse_ticks_csv(&text).unwrap_err();
        assert_eq!(e.column, "tow_n");
    }
}
