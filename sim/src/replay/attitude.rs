//! An attitude log beside a capture, as CSV.
//!
//! # Format
//! A header line names the columns, in any order (other columns are ignored); one sample a
//! line after it; blank lines and lines starting with `#` are skipped. The unit is in the
//! column's name:
//!
//! | column | unit | what |
//! |---|---|---|
//! | `t_s` or `time` | s, or an ISO-8601 time | when the sample was taken, on the capture's clock |
//! | `heading_deg` or `heading_rad` | ° or rad | the gyro's integrated heading from its own zero, clockwise |
//! | `yaw_rate_dps` or `yaw_rate_radps` | °/s or rad/s | yaw rate, positive turning right |
//! | `roll_deg` or `roll_rad` | ° or rad | roll, positive right side down |
//! | `pitch_deg` or `pitch_rad` | ° or rad | pitch, positive nose up |
//!
//! The capture's clock: seconds as its prefixes write them; or, for ISO-8601 prefixes and for
//! times from the sentences' UTC fields, seconds since 00:00 UTC of the capture's first day.
//! An ISO-8601 time here is read on that clock (from the capture's first day, or, when the
//! capture has no date, from this file's first day). Samples must be in time order; a value
//! that does not parse is an error naming the line and the column.

use super::clock::{parse_iso8601, DAY_S};
use super::LogError;
use controller::controller::AttitudeSample;

/// One attitude sample on the capture's clock.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimedAttitude {
    /// When it was taken, s.
    pub t_s: f64,
    /// The sample, in the controller's units.
    pub sample: AttitudeSample,
}

/// A column: its index and the factor to the controller's unit (radians).
struct Column {
    index: usize,
    to_rad: f64,
}

fn find(header: &[&str], names: [(&str, f64); 2], line: usize) -> Result<Column, LogError> {
    for (name, to_rad) in names {
        if let Some(index) = header.iter().position(|h| *h == name) {
            return Ok(Column { index, to_rad });
        }
    }
    Err(LogError {
        line,
        what: format!(
            "the header has no column {} or {} (found: {})",
            names[0].0,
            names[1].0,
            header.join(", ")
        ),
    })
}

/// Read an attitude CSV. `first_day` is the capture's first day (days since 1970-01-01)
/// when it has one, for ISO-8601 times.
pub fn parse_attitude_csv(
    text: &str,
    first_day: Option<i64>,
) -> Result<Vec<TimedAttitude>, LogError> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
        .filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
    let Some((header_line, header)) = lines.next() else {
        return Ok(Vec::new());
    };
    let header: Vec<&str> = header.split(',').map(str::trim).collect();
    let time = find(&header, [("t_s", 1.0), ("time", 1.0)], header_line)?;
    let iso_time = header[time.index] == "time";
    const DEG: f64 = std::f64::consts::PI / 180.0;
    let heading = find(
        &header,
        [("heading_deg", DEG), ("heading_rad", 1.0)],
        header_line,
    )?;
    let rate = find(
        &header,
        [("yaw_rate_dps", DEG), ("yaw_rate_radps", 1.0)],
        header_line,
    )?;
    let roll = find(&header, [("roll_deg", DEG), ("roll_rad", 1.0)], header_line)?;
    let pitch = find(
        &header,
        [("pitch_deg", DEG), ("pitch_rad", 1.0)],
        header_line,
    )?;
    let mut day0 = first_day;
    let mut out: Vec<TimedAttitude> = Vec::new();
    for (line, text) in lines {
        let cells: Vec<&str> = text.split(',').map(str::trim).collect();
        let cell = |c: &Column| -> Result<&str, LogError> {
            cells.get(c.index).copied().ok_or_else(|| LogError {
                line,
                what: format!("no column {} on the line", header[c.index]),
            })
        };
        let number = |c: &Column| -> Result<f64, LogError> {
            let v = cell(c)?;
            match v.parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(x * c.to_rad),
                _ => Err(LogError {
                    line,
                    what: format!("{} = {v:?} is not a finite number", header[c.index]),
                }),
            }
        };
        let t_s = if iso_time {
            let (day, sod) = parse_iso8601(cell(&time)?).map_err(|what| LogError {
                line,
                what: format!("time: {what}"),
            })?;
            (day - *day0.get_or_insert(day)) as f64 * DAY_S + sod
        } else {
            number(&time)?
        };
        if let Some(last) = out.last() {
            if t_s < last.t_s {
                return Err(LogError {
                    line,
                    what: format!(
                        "{} = {t_s} is before the previous sample's {}",
                        header[time.index], last.t_s
                    ),
                });
            }
        }
        out.push(TimedAttitude {
            t_s,
            sample: AttitudeSample {
                heading_rad: number(&heading)?,
                yaw_rate_radps: number(&rate)?,
                roll_rad: number(&roll)?,
                pitch_rad: number(&pitch)?,
            },
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_come_from_the_header() {
        let text = "pitch_deg,t_s,heading_deg,roll_rad,yaw_rate_dps,extra\n\
                    1.0,0.05,90,0.01,-2,x\n";
        let s = parse_attitude_csv(text, None).unwrap();
        assert_eq!(s.len(), 1);
        assert_eq!(s[0].t_s, 0.05);
        assert!((s[0].sample.heading_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!((s[0].sample.yaw_rate_radps + 2f64.to_radians()).abs() < 1e-12);
        assert_eq!(s[0].sample.roll_rad, 0.01);
        assert!((s[0].sample.pitch_rad - 1f64.to_radians()).abs() < 1e-12);
    }

    #[test]
    fn iso_times_and_errors_name_line_and_column() {
        let text = "time,heading_rad,yaw_rate_radps,roll_rad,pitch_rad\n\
                    2024-05-01T00:00:01Z,0,0,0,0\n";
        let day = crate::replay::clock::parse_iso8601("2024-04-30T12:00:00Z")
            .unwrap()
            .0;
        let s = parse_attitude_csv(text, Some(day)).unwrap();
        assert_eq!(s[0].t_s, DAY_S + 1.0);
        let e = parse_attitude_csv(
            "t_s,heading_rad,yaw_rate_radps,roll_rad,pitch_rad\n0,0,x,0,0\n",
            None,
        )
        .unwrap_err();
        assert_eq!(e.line, 2);
        assert!(e.what.contains("yaw_rate_radps = \"x\""), "{}", e.what);
        let e = parse_attitude_csv("t_s,heading_rad\n", None).unwrap_err();
        assert!(
            e.what.contains("yaw_rate_dps or yaw_rate_radps"),
            "{}",
            e.what
        );
    }
}
