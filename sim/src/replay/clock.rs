//! Time stamps of a raw capture: the logger's prefix (seconds or ISO-8601), or the
//! receiver's own UTC field with the day rollover.
//!
//! A replay's clock is in seconds. With a seconds prefix it is the logger's clock as
//! written. With an ISO-8601 prefix, and without any prefix (time from the sentences' UTC
//! fields), it is seconds since 00:00 UTC of the capture's first day, so a capture that
//! runs past midnight goes on counting (86,400 s and beyond) instead of jumping back.

/// Seconds in a day.
pub const DAY_S: f64 = 86_400.0;

/// Days since 1970-01-01 of a proleptic Gregorian date (Howard Hinnant's
/// `days_from_civil`), exact for any year an `i64` holds here.
fn days_from_civil(year: i64, month: u32, day: u32) -> i64 {
    let y = if month <= 2 { year - 1 } else { year };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let m = i64::from(month);
    let doy = (153 * (if m > 2 { m - 3 } else { m + 9 }) + 2) / 5 + i64::from(day) - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

fn days_in_month(year: i64, month: u32) -> u32 {
    match month {
        4 | 6 | 9 | 11 => 30,
        2 if (year % 4 == 0 && year % 100 != 0) || year % 400 == 0 => 29,
        2 => 28,
        _ => 31,
    }
}

fn digits(text: &str, what: &str) -> Result<u32, String> {
    if text.is_empty() || !text.bytes().all(|b| b.is_ascii_digit()) {
        return Err(format!("{what} {text:?} is not a number"));
    }
    text.parse()
        .map_err(|_| format!("{what} {text:?} is too large"))
}

/// An ISO-8601 date and time, `YYYY-MM-DDThh:mm:ss[.fff][Z|±hh:mm|±hhmm]` (a space for
/// the `T` as well; no zone means UTC), as UTC seconds since 1970-01-01 split into the
/// day and the second of that day.
pub fn parse_iso8601(text: &str) -> Result<(i64, f64), String> {
    let bad = |why: String| format!("time stamp {text:?}: {why}");
    let (date, rest) = text
        .split_once(['T', ' '])
        .ok_or_else(|| bad("expected YYYY-MM-DDThh:mm:ss".into()))?;
    let mut d = date.split('-');
    let (Some(y), Some(mo), Some(da), None) = (d.next(), d.next(), d.next(), d.next()) else {
        return Err(bad("the date is not YYYY-MM-DD".into()));
    };
    let year = i64::from(digits(y, "year").map_err(bad)?);
    let month = digits(mo, "month").map_err(bad)?;
    let day = digits(da, "day").map_err(bad)?;
    if !(1..=12).contains(&month) || day == 0 || day > days_in_month(year, month) {
        return Err(bad(format!("{date} is no date")));
    }
    // The zone: `Z`, or a signed offset after the time.
    let (clock, offset_s) = if let Some(c) = rest.strip_suffix(['Z', 'z']) {
        (c, 0.0)
    } else if let Some(i) = rest.rfind(['+', '-']) {
        let (c, zone) = rest.split_at(i);
        let sign = if zone.starts_with('-') { -1.0 } else { 1.0 };
        let z = zone[1..].replace(':', "");
        if z.len() != 4 {
            return Err(bad(format!("zone {zone:?} is not ±hh:mm")));
        }
        let h = digits(&z[..2], "zone hour").map_err(bad)?;
        let m = digits(&z[2..], "zone minute").map_err(bad)?;
        (c, sign * f64::from(h * 3600 + m * 60))
    } else {
        (rest, 0.0)
    };
    let mut t = clock.split(':');
    let (Some(h), Some(mi), Some(s), None) = (t.next(), t.next(), t.next(), t.next()) else {
        return Err(bad("the time is not hh:mm:ss".into()));
    };
    let hour = digits(h, "hour").map_err(bad)?;
    let minute = digits(mi, "minute").map_err(bad)?;
    let (whole, frac) = s.split_once(['.', ',']).unwrap_or((s, ""));
    let second = digits(whole, "second").map_err(bad)?;
    let frac_s = if frac.is_empty() {
        0.0
    } else {
        digits(frac, "fraction of a second").map_err(bad)?;
        format!("0.{frac}")
            .parse::<f64>()
            .map_err(|_| bad(format!("fraction {frac:?}")))?
    };
    if hour > 23 || minute > 59 || second > 60 {
        return Err(bad(format!("{clock} is no time of day")));
    }
    let sod = f64::from(hour * 3600 + minute * 60 + second) + frac_s - offset_s;
    let days = days_from_civil(year, month, day) + sod.div_euclid(DAY_S) as i64;
    Ok((days, sod.rem_euclid(DAY_S)))
}

/// The UTC seconds of day of successive sentences made into one clock that goes on
/// across midnight: a time more than 12 h before the last one is the next day's.
#[derive(Debug, Clone, Copy, Default)]
pub struct DayRollover {
    last_sod: Option<f64>,
    day: i64,
}

impl DayRollover {
    /// The clock's time of a second of day `sod` (`0..86_401`), seconds.
    pub fn time_s(&mut self, sod: f64) -> f64 {
        if let Some(last) = self.last_sod {
            if sod < last - DAY_S / 2.0 {
                self.day += 1;
            } else if sod > last + DAY_S / 2.0 {
                // A late sentence of the day before, just after midnight.
                return sod + (self.day - 1) as f64 * DAY_S;
            }
        }
        self.last_sod = Some(sod);
        sod + self.day as f64 * DAY_S
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iso_times_in_utc() {
        let (d, s) = parse_iso8601("1970-01-02T00:00:01Z").unwrap();
        assert_eq!((d, s), (1, 1.0));
        let (d, s) = parse_iso8601("2024-02-29 23:59:59.250").unwrap();
        assert_eq!(d, days_from_civil(2024, 2, 29));
        assert!((s - 86_399.25).abs() < 1e-9);
        // 01:30 at +02:00 is 23:30 UTC the day before.
        let (d2, s2) = parse_iso8601("2024-03-01T01:30:00+02:00").unwrap();
        assert_eq!(d2, d);
        assert!((s2 - 84_600.0).abs() < 1e-9);
        for bad in [
            "2023-02-29T00:00:00Z",
            "2024-13-01T00:00:00",
            "2024-01-01T24:00:00",
            "2024-01-01",
            "yesterday",
            "2024-01-01T10:00:00+2",
        ] {
            assert!(parse_iso8601(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_day_rolls_over_at_midnight() {
        let mut c = DayRollover::default();
        assert_eq!(c.time_s(86_399.0), 86_399.0);
        assert_eq!(c.time_s(0.5), DAY_S + 0.5);
        assert_eq!(
            c.time_s(86_399.8),
            86_399.8,
            "a late sentence of the day before"
        );
        assert_eq!(c.time_s(1.0), DAY_S + 1.0);
    }
}
