//! The run log as CSV, one row per controller tick, and its reader (so that figures and
//! reports can be made again from a log without running anything).
//!
//! [`COLUMNS`] is the log's one column list: its name, its decimals and how it reads and
//! writes a [`TickRecord`]. The CSV writer, the reader and the Python package's columns
//! all go through it, so a new column is one entry there (and its field in `TickRecord`).

use crate::world::run::{TickRecord, WheelTick};
use controller::uturn::Mode;

/// How a column's cells come from and go back into a [`TickRecord`].
#[derive(Debug, Clone, Copy)]
pub enum Access {
    /// A number every record has.
    Num(fn(&TickRecord) -> f64, fn(&mut TickRecord, f64)),
    /// A number a record may lack (an empty cell).
    Opt(
        fn(&TickRecord) -> Option<f64>,
        fn(&mut TickRecord, Option<f64>),
    ),
    /// One of the wheels' forces: a record has all of them or none (a log written before
    /// they were logged still reads).
    Wheel(fn(&WheelTick) -> f64, fn(&mut WheelTick, f64)),
    /// The controller's mode, by name (empty when a test rig drives).
    Mode,
    /// The pass number.
    Pass,
}

/// One column of the log.
#[derive(Debug, Clone, Copy)]
pub struct Column {
    /// Its name in the header.
    pub name: &'static str,
    /// Decimals its numbers are written with.
    pub decimals: usize,
    /// How it is read and written.
    pub access: Access,
}

/// A number every record has, written with `decimals`.
const fn num(
    name: &'static str,
    decimals: usize,
    get: fn(&TickRecord) -> f64,
    set: fn(&mut TickRecord, f64),
) -> Column {
    Column {
        name,
        decimals,
        access: Access::Num(get, set),
    }
}

/// A number a record may lack, written to the micro-unit.
const fn opt(
    name: &'static str,
    get: fn(&TickRecord) -> Option<f64>,
    set: fn(&mut TickRecord, Option<f64>),
) -> Column {
    Column {
        name,
        decimals: 6,
        access: Access::Opt(get, set),
    }
}

/// One of the wheels' forces, written with `decimals`.
const fn wheel(
    name: &'static str,
    decimals: usize,
    get: fn(&WheelTick) -> f64,
    set: fn(&mut WheelTick, f64),
) -> Column {
    Column {
        name,
        decimals,
        access: Access::Wheel(get, set),
    }
}

/// The log's columns, in the order they are written. The wheels' come last, so the first
/// columns of a row are what they were before the wheels were logged.
#[rustfmt::skip] // One column a line reads as the table it is.
pub const COLUMNS: [Column; 43] = [
    num("t_s", 3, |r| r.t_s, |r, v| r.t_s = v),
    num("true_x_m", 6, |r| r.true_x_m, |r, v| r.true_x_m = v),
    num("true_y_m", 6, |r| r.true_y_m, |r, v| r.true_y_m = v),
    num("true_heading_rad", 6, |r| r.true_heading_rad, |r, v| r.true_heading_rad = v),
    num("true_roll_rad", 6, |r| r.true_roll_rad, |r, v| r.true_roll_rad = v),
    num("true_pitch_rad", 6, |r| r.true_pitch_rad, |r, v| r.true_pitch_rad = v),
    num("true_speed_mps", 6, |r| r.true_speed_mps, |r, v| r.true_speed_mps = v),
    num("true_steer_rad", 6, |r| r.true_steer_rad, |r, v| r.true_steer_rad = v),
    num("sinkage_front_m", 6, |r| r.sinkage_m[0], |r, v| r.sinkage_m[0] = v),
    num("sinkage_rear_left_m", 6, |r| r.sinkage_m[1], |r, v| r.sinkage_m[1] = v),
    num("sinkage_rear_right_m", 6, |r| r.sinkage_m[2], |r, v| r.sinkage_m[2] = v),
    num("slip_front", 5, |r| r.slip[0], |r, v| r.slip[0] = v),
    num("slip_rear_left", 5, |r| r.slip[1], |r, v| r.slip[1] = v),
    num("slip_rear_right", 5, |r| r.slip[2], |r, v| r.slip[2] = v),
    opt("gps_x_m", |r| r.gps_x_m, |r, v| r.gps_x_m = v),
    opt("gps_y_m", |r| r.gps_y_m, |r, v| r.gps_y_m = v),
    opt("gyro_heading_rad", |r| r.gyro_heading_rad, |r, v| r.gyro_heading_rad = v),
    Column { name: "mode", decimals: 0, access: Access::Mode },
    Column { name: "pass", decimals: 0, access: Access::Pass },
    opt("est_x_m", |r| r.est_x_m, |r, v| r.est_x_m = v),
    opt("est_y_m", |r| r.est_y_m, |r, v| r.est_y_m = v),
    opt("est_heading_rad", |r| r.est_heading_rad, |r, v| r.est_heading_rad = v),
    opt("est_offset_m", |r| r.est_offset_m, |r, v| r.est_offset_m = v),
    opt("target_angle_rad", |r| r.target_angle_rad, |r, v| r.target_angle_rad = v),
    num("steer_target_rad", 6, |r| r.steer_target_rad, |r, v| r.steer_target_rad = v),
    num("step_rate_hz", 1, |r| r.step_rate_hz, |r, v| r.step_rate_hz = v),
    num("true_offset_m", 6, |r| r.true_offset_m, |r, v| r.true_offset_m = v),
    wheel("normal_front_n", 3, |w| w.normal_n[0], |w, v| w.normal_n[0] = v),
    wheel("normal_rear_left_n", 3, |w| w.normal_n[1], |w, v| w.normal_n[1] = v),
    wheel("normal_rear_right_n", 3, |w| w.normal_n[2], |w, v| w.normal_n[2] = v),
    wheel("long_front_n", 3, |w| w.long_n[0], |w, v| w.long_n[0] = v),
    wheel("long_rear_left_n", 3, |w| w.long_n[1], |w, v| w.long_n[1] = v),
    wheel("long_rear_right_n", 3, |w| w.long_n[2], |w, v| w.long_n[2] = v),
    wheel("lat_front_n", 3, |w| w.lat_n[0], |w, v| w.lat_n[0] = v),
    wheel("lat_rear_left_n", 3, |w| w.lat_n[1], |w, v| w.lat_n[1] = v),
    wheel("lat_rear_right_n", 3, |w| w.lat_n[2], |w, v| w.lat_n[2] = v),
    wheel("resistance_front_n", 3, |w| w.resistance_n[0], |w, v| w.resistance_n[0] = v),
    wheel("resistance_rear_left_n", 3, |w| w.resistance_n[1], |w, v| w.resistance_n[1] = v),
    wheel("resistance_rear_right_n", 3, |w| w.resistance_n[2], |w, v| w.resistance_n[2] = v),
    wheel("slip_angle_front_rad", 6, |w| w.slip_angle_rad[0], |w, v| w.slip_angle_rad[0] = v),
    wheel("slip_angle_rear_left_rad", 6, |w| w.slip_angle_rad[1], |w, v| w.slip_angle_rad[1] = v),
    wheel("slip_angle_rear_right_rad", 6, |w| w.slip_angle_rad[2], |w, v| w.slip_angle_rad[2] = v),
    wheel("tow_n", 3, |w| w.tow_n, |w, v| w.tow_n = v),
];

/// The log's header line, without its newline: the names of [`COLUMNS`].
pub fn header() -> String {
    COLUMNS.map(|c| c.name).join(",")
}

impl Column {
    /// Whether this is one of the wheels' columns (all there or none).
    pub fn is_wheel(&self) -> bool {
        matches!(self.access, Access::Wheel(..))
    }

    /// Append this column's cell of `r`: empty where there is no value.
    fn write(&self, out: &mut String, r: &TickRecord) {
        use std::fmt::Write as _;
        let d = self.decimals;
        let _ = match self.access {
            Access::Num(get, _) => write!(out, "{:.d$}", get(r)),
            Access::Opt(get, _) => get(r).map_or(Ok(()), |v| write!(out, "{v:.d$}")),
            Access::Wheel(get, _) => r
                .wheels
                .as_ref()
                .map_or(Ok(()), |w| write!(out, "{:.d$}", get(w))),
            Access::Mode => out.write_str(r.mode.map_or("", |m| m.as_str())),
            Access::Pass => write!(out, "{}", r.pass),
        };
    }
}

/// The log as CSV, one row per controller tick, with [`header`]'s columns.
pub fn ticks_csv(ticks: &[TickRecord]) -> String {
    let mut s = String::with_capacity(260 * (ticks.len() + 1));
    s.push_str(&header());
    s.push('\n');
    for r in ticks {
        for (i, c) in COLUMNS.iter().enumerate() {
            if i > 0 {
                s.push(',');
            }
            c.write(&mut s, r);
        }
        s.push('\n');
    }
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

impl LogError {
    fn new(line: usize, column: &str, message: impl Into<String>) -> Self {
        LogError {
            line,
            column: column.into(),
            message: message.into(),
        }
    }
}

/// A cell's number: `None` when empty; an error naming the line and column when it is not
/// a number, or not a physical value (finite, within [`MAX_LOG_VALUE`]).
fn value(line: usize, column: &str, cell: &str) -> Result<Option<f64>, LogError> {
    if cell.is_empty() {
        return Ok(None);
    }
    match cell.parse::<f64>() {
        Ok(v) if v.is_finite() && v.abs() <= MAX_LOG_VALUE => Ok(Some(v)),
        Ok(_) => Err(LogError::new(
            line,
            column,
            format!("{cell:?} is not a physical value (finite, within ±{MAX_LOG_VALUE:e})"),
        )),
        Err(_) => Err(LogError::new(
            line,
            column,
            format!("{cell:?} is not a number"),
        )),
    }
}

/// Where each of [`COLUMNS`] is in a log's `header`: every column but the wheels' must be
/// there; the wheels' all or none (a log from before they were logged).
fn positions(header: &str) -> Result<[Option<usize>; COLUMNS.len()], LogError> {
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let at = COLUMNS.map(|c| names.iter().position(|n| *n == c.name));
    let wheels_found = COLUMNS
        .iter()
        .zip(&at)
        .any(|(c, a)| c.is_wheel() && a.is_some());
    for (c, a) in COLUMNS.iter().zip(&at) {
        if a.is_none() && !c.is_wheel() {
            return Err(LogError::new(1, c.name, "missing from the header"));
        }
        if a.is_none() && wheels_found {
            let message = "missing from the header (the other wheel columns are there)";
            return Err(LogError::new(1, c.name, message));
        }
    }
    Ok(at)
}

/// A record every cell of which is still to be read.
fn blank_record() -> TickRecord {
    TickRecord {
        t_s: 0.0,
        true_x_m: 0.0,
        true_y_m: 0.0,
        true_heading_rad: 0.0,
        true_roll_rad: 0.0,
        true_pitch_rad: 0.0,
        true_speed_mps: 0.0,
        true_steer_rad: 0.0,
        sinkage_m: [0.0; 3],
        slip: [0.0; 3],
        gps_x_m: None,
        gps_y_m: None,
        gyro_heading_rad: None,
        mode: None,
        pass: 0,
        est_x_m: None,
        est_y_m: None,
        est_heading_rad: None,
        est_offset_m: None,
        target_angle_rad: None,
        steer_target_rad: 0.0,
        step_rate_hz: 0.0,
        true_offset_m: 0.0,
        wheels: None,
    }
}

/// Row `line` of a log whose columns are `at` ([`positions`]).
fn read_row(line: usize, text: &str, at: &[Option<usize>]) -> Result<TickRecord, LogError> {
    let cells: Vec<&str> = text.split(',').map(str::trim).collect();
    let cell = |i: usize| at[i].and_then(|a| cells.get(a).copied());
    let tow = COLUMNS.iter().position(|c| c.name == "tow_n");
    // No wheel columns (an old log), or an empty pull (a row without them): no forces.
    let has_wheels = tow.and_then(cell).is_some_and(|c| !c.is_empty());
    let mut r = blank_record();
    if has_wheels {
        r.wheels = Some(WheelTick {
            normal_n: [0.0; 3],
            long_n: [0.0; 3],
            lat_n: [0.0; 3],
            resistance_n: [0.0; 3],
            slip_angle_rad: [0.0; 3],
            tow_n: 0.0,
        });
    }
    for (i, c) in COLUMNS.iter().enumerate() {
        let short = || LogError::new(line, c.name, format!("the row has {} cells", cells.len()));
        let empty = || LogError::new(line, c.name, "empty");
        match (c.access, cell(i)) {
            (Access::Wheel(_, set), raw) => {
                if let Some(w) = r.wheels.as_mut() {
                    set(
                        w,
                        value(line, c.name, raw.unwrap_or_default())?.ok_or_else(empty)?,
                    );
                }
            }
            (_, None) => return Err(short()),
            (Access::Num(_, set), Some(raw)) => {
                set(&mut r, value(line, c.name, raw)?.ok_or_else(empty)?);
            }
            (Access::Opt(_, set), Some(raw)) => set(&mut r, value(line, c.name, raw)?),
            (Access::Mode, Some("")) => r.mode = None,
            (Access::Mode, Some(raw)) => {
                let unknown = || LogError::new(line, c.name, format!("unknown mode {raw:?}"));
                r.mode = Some(Mode::parse(raw).ok_or_else(unknown)?);
            }
            (Access::Pass, Some(raw)) => {
                let bad = |_| LogError::new(line, c.name, format!("{raw:?} is not a pass number"));
                r.pass = raw.parse().map_err(bad)?;
            }
        }
    }
    Ok(r)
}

/// Read a log [`ticks_csv`] wrote. Columns are found by name, so a log with extra columns
/// (or in another order) reads too; each of [`COLUMNS`] must be there, the wheels' all or
/// none.
pub fn parse_ticks_csv(text: &str) -> Result<Vec<TickRecord>, LogError> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines
        .next()
        .ok_or_else(|| LogError::new(1, "", "empty log: no header"))?;
    let at = positions(header)?;
    lines.map(|(i, l)| read_row(i + 1, l, &at)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A two-row log whose second row holds `value` in `column`.
    fn log_with(column: &str, value: &str) -> String {
        let header: Vec<&str> = COLUMNS
            .iter()
            .filter(|c| !c.is_wheel())
            .map(|c| c.name)
            .collect();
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
        format!(
            "{}\n{}\n{}\n",
            header.join(","),
            row(None),
            row(Some(value))
        )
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
