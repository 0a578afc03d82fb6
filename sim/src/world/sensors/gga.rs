//! The simulated receiver's own `GGA` printer, written from NMEA 0183 and the receiver's
//! field widths, not from the controller's code.
//!
//! The controller parses what this prints; if both sides shared one formatter, a bug in it
//! (a minute printed as `60.0000000`, a lost carry into the hour, a field out of place, a
//! wrong checksum) would be the same on both sides and no test of the closed loop could
//! see it. Here the receiver prints its own sentence, and `sim/tests/gga_oracle.rs` checks
//! that the two printers agree byte for byte (known cases, seeded random values, the
//! carry and rounding edges) and that the controller reads the receiver's sentences back
//! to the values printed.
//!
//! # The sentence
//! `$ttGGA,hhmmss.ss,ddmm.mmmmmmm,N,dddmm.mmmmmmm,E,q,ss,h.hh,a.aaa,M,g.ggg,M,c.c,iiii*XX`:
//! talker, UTC time, latitude, longitude (with hemispheres), quality digit, satellites in
//! use, HDOP, altitude and geoid separation (metres, unit `M`), age of corrections, station
//! id, and the XOR of the bytes between `$` and `*` as two uppercase hex digits. Without a
//! solution the receiver sends the time, quality 0, `00` satellites and nothing else.
//!
//! # Rounding
//! The receiver rounds each angle to the last printed digit of minutes: the number of
//! those units is `round(|deg| × 60 × 10^d)` (halves away from zero, the product taken in
//! that order in double precision), split into degrees, whole minutes and the fraction, so
//! the rounding carries into degrees and minutes never print as 60. The time rounds its
//! seconds to `10^−s` the same way, carrying into the minute, the hour and across midnight;
//! a leap second (`60.x`) is printed as such. The other numbers are printed to their fixed
//! decimals by Rust's formatter.
//!
//! Values a receiver cannot print are kept within its field widths: a non-finite number
//! is an empty field; latitude is clamped to 90°, longitude to 180°, the hour to 23, the
//! minute to 59, the second to `[0, 61)`, HDOP to `0..=99.99`, the altitude to ±99 999.999 m,
//! the geoid separation to ±999.999 m and the age of corrections to `0..=9999.9` s.

use controller::nmea::FixQuality;

/// Largest number of decimals of minutes the receiver prints (0.02 mm of latitude).
pub const MAX_DECIMALS_MINUTES: usize = 10;
/// Largest number of decimals of seconds the receiver prints.
pub const MAX_DECIMALS_SECONDS: usize = 6;

/// Seconds in a UTC day: the time field wraps at midnight.
const SECONDS_PER_DAY: f64 = 86_400.0;

/// `10^k` for the decimals a field can have.
const TEN_POW: [u64; MAX_DECIMALS_MINUTES + 1] = [
    1,
    10,
    100,
    1_000,
    10_000,
    100_000,
    1_000_000,
    10_000_000,
    100_000_000,
    1_000_000_000,
    10_000_000_000,
];

/// How finely the receiver prints the fields whose resolution it chooses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GgaDecimals {
    /// Decimals of the minutes of latitude and longitude, at most [`MAX_DECIMALS_MINUTES`].
    pub minutes: usize,
    /// Decimals of the seconds of the time, at most [`MAX_DECIMALS_SECONDS`].
    pub seconds: usize,
}

/// The receiver's UTC clock at an epoch, as the fields of a time of day.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClockTime {
    /// Hour, `0..=23`.
    pub hour: u8,
    /// Minute, `0..=59`.
    pub minute: u8,
    /// Second with its fraction, `[0, 61)` (61 for a leap second).
    pub second: f64,
}

impl ClockTime {
    /// The clock at `seconds` since midnight UTC, wrapped to one day. Rounding to the
    /// printed decimals (and its carry into minutes and hours) is [`sentence`]'s job.
    pub fn of_day(seconds: f64) -> ClockTime {
        let s = seconds.rem_euclid(SECONDS_PER_DAY);
        let hour = (s / 3600.0).floor();
        let minute = ((s - hour * 3600.0) / 60.0).floor();
        let second = s - hour * 3600.0 - minute * 60.0;
        ClockTime {
            hour: hour.clamp(0.0, 23.0) as u8,
            minute: minute.clamp(0.0, 59.0) as u8,
            second: second.max(0.0),
        }
    }
}

/// A position solution: what a sentence with a fix carries beyond the time and quality.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solution {
    /// Latitude, degrees, north positive.
    pub lat_deg: f64,
    /// Longitude, degrees, east positive.
    pub lon_deg: f64,
    /// Horizontal dilution of precision.
    pub hdop: f64,
    /// Antenna altitude, metres.
    pub altitude_m: f64,
    /// Geoid separation, metres.
    pub geoid_separation_m: f64,
    /// Age of the RTK corrections, seconds.
    pub age_of_corrections_s: f64,
    /// The base station's id, if the receiver sends one.
    pub station_id: Option<u16>,
}

/// One epoch of the receiver, as it goes into a sentence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GgaEpoch {
    /// Talker: two uppercase ASCII letters not starting with `P` (what
    /// `GpsParams::validate` admits); anything else is sent as `GP`.
    pub talker: [u8; 2],
    /// UTC time of the epoch.
    pub time: ClockTime,
    /// The fix quality.
    pub quality: FixQuality,
    /// Satellites in use.
    pub satellites: u8,
    /// The solution; `None` for a sentence without a position.
    pub solution: Option<Solution>,
}

/// The sentence of `epoch`, from `$` to the checksum, without the line ending.
pub fn sentence(epoch: &GgaEpoch, decimals: GgaDecimals) -> Vec<u8> {
    let talker = if is_talker(epoch.talker) {
        epoch.talker
    } else {
        *b"GP"
    };
    let mut fields = vec![
        time_field(epoch.time, decimals.seconds),
        String::new(),
        String::new(),
        String::new(),
        String::new(),
        quality_digit(epoch.quality).to_string(),
        format!("{:02}", epoch.satellites),
    ];
    if let Some(s) = &epoch.solution {
        let lat = angle_field(s.lat_deg, 2, 90.0, decimals.minutes);
        let lon = angle_field(s.lon_deg, 3, 180.0, decimals.minutes);
        let hemisphere = |v: f64, neg: &str, pos: &str| {
            let letter = if v < 0.0 { neg } else { pos };
            if v.is_finite() { letter } else { "" }.to_string()
        };
        fields[1] = lat;
        fields[2] = hemisphere(s.lat_deg, "S", "N");
        fields[3] = lon;
        fields[4] = hemisphere(s.lon_deg, "W", "E");
        let altitude = fixed(s.altitude_m, 3, -99_999.999, 99_999.999);
        let geoid = fixed(s.geoid_separation_m, 3, -999.999, 999.999);
        let unit = |field: &str| if field.is_empty() { "" } else { "M" }.to_string();
        let (altitude_unit, geoid_unit) = (unit(&altitude), unit(&geoid));
        fields.extend([
            fixed(s.hdop, 2, 0.0, 99.99),
            altitude,
            altitude_unit,
            geoid,
            geoid_unit,
            fixed(s.age_of_corrections_s, 1, 0.0, 9_999.9),
            s.station_id
                .map(|id| format!("{id:04}"))
                .unwrap_or_default(),
        ]);
    } else {
        fields.extend(std::iter::repeat_n(String::new(), 7));
    }
    let mut body = Vec::with_capacity(96);
    body.extend_from_slice(&talker);
    body.extend_from_slice(b"GGA");
    for f in &fields {
        body.push(b',');
        body.extend_from_slice(f.as_bytes());
    }
    framed(&body)
}

/// `$`, the body (address and fields), `*` and the XOR of the body's bytes as two
/// uppercase hex digits: every sentence the receiver prints ends so.
pub(super) fn framed(body: &[u8]) -> Vec<u8> {
    let xor = body.iter().fold(0u8, |acc, b| acc ^ b);
    let mut line = Vec::with_capacity(body.len() + 4);
    line.push(b'$');
    line.extend_from_slice(body);
    line.push(b'*');
    line.extend_from_slice(&hex_byte(xor));
    line
}

/// Whether a talker can be sent as given: two uppercase letters, not a proprietary `P…`.
pub(super) fn is_talker(t: [u8; 2]) -> bool {
    t[0].is_ascii_uppercase() && t[1].is_ascii_uppercase() && t[0] != b'P'
}

/// The digit NMEA 0183 gives each fix quality (GGA field 6).
fn quality_digit(q: FixQuality) -> u8 {
    match q {
        FixQuality::Invalid => 0,
        FixQuality::Gps => 1,
        FixQuality::Dgps => 2,
        FixQuality::Pps => 3,
        FixQuality::RtkFixed => 4,
        FixQuality::RtkFloat => 5,
        FixQuality::DeadReckoning => 6,
        FixQuality::Manual => 7,
        FixQuality::Simulation => 8,
    }
}

/// `x` to `decimals` decimals, kept within `lo..=hi` (the field's width), empty if not
/// finite. Compared, not `max`/`min`, so that a `-0.0` stays `-0.0` whatever the platform.
pub(super) fn fixed(x: f64, decimals: usize, lo: f64, hi: f64) -> String {
    if !x.is_finite() {
        return String::new();
    }
    let kept = if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    };
    format!("{kept:.decimals$}")
}

/// Two uppercase hex digits.
fn hex_byte(b: u8) -> [u8; 2] {
    const DIGITS: &[u8; 16] = b"0123456789ABCDEF";
    [DIGITS[usize::from(b >> 4)], DIGITS[usize::from(b & 0x0f)]]
}

/// `|deg|` as `d…dmm.m…` with `degree_digits` digits of degrees and `decimals` of minutes,
/// empty if not finite. The units of the last minute digit are rounded once; degrees,
/// minutes and the fraction are cut from that count, so the rounding carries.
fn angle_field(deg: f64, degree_digits: usize, max_deg: f64, decimals: usize) -> String {
    if !deg.is_finite() {
        return String::new();
    }
    let d = decimals.min(MAX_DECIMALS_MINUTES);
    let per_minute = TEN_POW[d];
    let units = (deg.abs().min(max_deg) * 60.0 * per_minute as f64).round() as u64;
    let whole_minutes = units / per_minute;
    let fraction = units % per_minute;
    let (degrees, minutes) = (whole_minutes / 60, whole_minutes % 60);
    let mut text = format!("{degrees:0degree_digits$}{minutes:02}");
    if d > 0 {
        text.push_str(&format!(".{fraction:0d$}"));
    }
    text
}

/// The time as `hhmmss` and `decimals` decimals of seconds. The units of the last digit
/// are rounded once; a normal minute that rounds up to 60 seconds carries into the minute,
/// the hour and the day.
fn time_field(t: ClockTime, decimals: usize) -> String {
    let d = decimals.min(MAX_DECIMALS_SECONDS);
    let per_second = TEN_POW[d];
    // A clock that gives no finite second prints 0; the rest is kept within `[0, 61]`.
    let second = match t.second {
        s if !s.is_finite() => 0.0,
        s if s < 0.0 => 0.0,
        s if s > 61.0 => 61.0,
        s => s,
    };
    let mut units = (second * per_second as f64).round() as u64;
    let (mut hour, mut minute) = (u32::from(t.hour.min(23)), u32::from(t.minute.min(59)));
    if second < 60.0 && units >= 60 * per_second {
        units -= 60 * per_second;
        let minute_of_day = (hour * 60 + minute + 1) % (24 * 60);
        (hour, minute) = (minute_of_day / 60, minute_of_day % 60);
    }
    // A leap second that rounds to 61 stays within its minute.
    let units = units.min(61 * per_second - 1);
    let mut text = format!("{hour:02}{minute:02}{:02}", units / per_second);
    if d > 0 {
        text.push_str(&format!(".{:0d$}", units % per_second));
    }
    text
}
