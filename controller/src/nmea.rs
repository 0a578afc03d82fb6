//! NMEA 0183 sentences: parsing `GGA`, `VTG` and `RMC`, and formatting `GGA`.
//!
//! The real machine's RTK-GPS receiver sends `$GPGGA` at 1 Hz on a 19 200 baud serial line;
//! the simulator's receiver model emits the same sentence with [`format_gga`], and the
//! controller reads it with [`parse`].
//!
//! # What [`parse`] accepts
//! - One sentence, optionally followed by `"\r\n"`, `"\n"` or `"\r"`.
//! - It must start with `'$'` and carry a `*HH` checksum (two hex digits, either case) that
//!   matches the XOR of the bytes between `'$'` and `'*'` ([`checksum`]). Nothing may follow
//!   the checksum except the line ending.
//! - Every byte must be printable ASCII (`0x20..=0x7E`); anything else (a NUL, a control
//!   character, any non-ASCII or invalid UTF-8 byte) is [`NmeaError::NotAscii`].
//! - The address is a two-letter talker (`GP`, `GN`, `GL`, `GA`, `GB`, `BD`, ...) followed by
//!   the sentence type; `GGA`, `VTG` and `RMC` are understood, everything else (including
//!   proprietary `$P...` sentences) is [`NmeaError::UnsupportedSentence`].
//! - **Length:** NMEA 0183 limits a sentence to 82 characters including `'$'` and `"\r\n"`.
//!   Real RTK receivers exceed that (see [`MAX_SENTENCE_LEN`]), so this parser is lenient and
//!   accepts up to [`MAX_SENTENCE_LEN`] bytes (not counting the line ending).
//! - Fields beyond the ones a sentence defines are ignored (later NMEA versions append fields).
//!
//! # Field rules
//! - An empty field is `None`; an empty latitude/longitude with quality 0 is the normal
//!   "no fix" sentence.
//! - Latitude is `ddmm.mmmm…`, longitude `dddmm.mmmm…`, with any number of decimals (also
//!   none). The degree and minute digits are fixed width. Minutes must be `< 60`, latitude
//!   `≤ 90°`, longitude `≤ 180°`, and the hemisphere letter (`N`/`S`, `E`/`W`) is required when
//!   the value is present. North and east are positive.
//! - Time is `hhmmss` or `hhmmss.s…` with hour `< 24`, minute `< 60`, second `< 61` (leap
//!   second).
//! - Numbers are plain decimals (`[+-]digits[.digits]`): no exponent, no `inf`/`NaN`, always
//!   finite. HDOP, speeds and the age of corrections must be `≥ 0`, courses within `0..=360`.
//! - Unit / reference letters (`M` after altitudes, `T`, `M`, `N`, `K` in VTG) must be the
//!   expected letter or empty.
//!
//! The parser never panics, whatever the input bytes.

use std::str::FromStr;

/// The longest line [`parse`] accepts, in bytes, not counting a trailing `"\r\n"` / `"\n"`:
/// twice NMEA 0183's 82 characters.
///
/// The standard allows 82 characters (including `'$'` and `"\r\n"`), but real receivers
/// go beyond it. A GGA of an RTK receiver at 10 decimals of minutes
/// (`4807.0380001234,N,01131.0000005678,E`) with a 4-decimal altitude and geoid
/// separation, the age of corrections and a station id is about 101 bytes (gpsd's 102-byte
/// limit just holds it); receivers that append their own fields (a proprietary tail:
/// accuracy estimates, the base's id, a course) add 20–60 more. 120 bytes refused such
/// lines from real captures. The limit is kept as a guard against garbage: two sentences
/// run together by a lost line ending (the failure gpsd tosses overlong packets for) or a
/// stretch of binary data are refused here rather than read as one sentence.
pub const MAX_SENTENCE_LEN: usize = 164;

/// Metres per second in one knot (1852 m per hour).
const KNOT_MPS: f64 = 1852.0 / 3600.0;
/// Metres per second in one km/h.
const KMH_MPS: f64 = 1.0 / 3.6;

/// GGA field 6: the quality of the position fix.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub enum FixQuality {
    /// 0: no fix; the position fields are usually empty.
    Invalid,
    /// 1: autonomous GPS / GNSS fix.
    Gps,
    /// 2: differential GPS (SBAS, beacon) fix.
    Dgps,
    /// 3: PPS fix.
    Pps,
    /// 4: RTK with fixed integer ambiguities (centimetre level).
    RtkFixed,
    /// 5: RTK with float ambiguities (decimetre level).
    RtkFloat,
    /// 6: estimated / dead reckoning.
    DeadReckoning,
    /// 7: manual input mode.
    Manual,
    /// 8: simulation mode.
    Simulation,
}

impl FixQuality {
    /// All qualities, in the order of their digits `0..=8`.
    pub const ALL: [FixQuality; 9] = [
        FixQuality::Invalid,
        FixQuality::Gps,
        FixQuality::Dgps,
        FixQuality::Pps,
        FixQuality::RtkFixed,
        FixQuality::RtkFloat,
        FixQuality::DeadReckoning,
        FixQuality::Manual,
        FixQuality::Simulation,
    ];

    /// The quality for the numeric value `digit` (`0..=8`, not the ASCII character);
    /// `None` for anything else.
    pub fn from_digit(digit: u8) -> Option<Self> {
        Self::ALL.get(usize::from(digit)).copied()
    }

    /// The numeric value (`0..=8`) written in GGA field 6.
    pub fn as_digit(self) -> u8 {
        match self {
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
}

/// A UTC time of day as sent by the receiver (no date).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct UtcTime {
    /// Hour, `0..24`.
    pub hour: u8,
    /// Minute, `0..60`.
    pub minute: u8,
    /// Second with fraction, `0.0..61.0` (61 to allow a leap second).
    pub second: f64,
}

impl UtcTime {
    /// Seconds since midnight UTC.
    pub fn seconds_of_day(&self) -> f64 {
        f64::from(self.hour) * 3600.0 + f64::from(self.minute) * 60.0 + self.second
    }
}

/// `GGA`: global positioning system fix data.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Gga {
    /// Talker id, e.g. `*b"GP"`, `*b"GN"`.
    pub talker: [u8; 2],
    /// UTC time of the fix.
    pub time_utc: Option<UtcTime>,
    /// Latitude in degrees, north positive.
    pub lat_deg: Option<f64>,
    /// Longitude in degrees, east positive.
    pub lon_deg: Option<f64>,
    /// Fix quality.
    pub quality: FixQuality,
    /// Number of satellites in use.
    pub satellites: Option<u8>,
    /// Horizontal dilution of precision.
    pub hdop: Option<f64>,
    /// Antenna altitude above mean sea level, metres (field 9, units `M`).
    pub altitude_m: Option<f64>,
    /// Geoid separation (ellipsoid height minus mean sea level), metres.
    pub geoid_separation_m: Option<f64>,
    /// Age of the differential / RTK corrections, seconds.
    pub age_of_corrections_s: Option<f64>,
    /// Differential reference station id.
    pub station_id: Option<u16>,
}

/// `VTG`: course over ground and ground speed.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Vtg {
    /// Course over ground relative to true north, degrees.
    pub course_true_deg: Option<f64>,
    /// Course over ground relative to magnetic north, degrees.
    pub course_magnetic_deg: Option<f64>,
    /// Speed over ground, knots.
    pub speed_knots: Option<f64>,
    /// Speed over ground, km/h.
    pub speed_kmh: Option<f64>,
    /// FAA mode indicator (NMEA 2.3+), e.g. `'A'` autonomous, `'D'` differential, `'N'` not
    /// valid.
    pub mode: Option<char>,
}

impl Vtg {
    /// Ground speed in m/s, from the km/h field if present, else from the knots field.
    pub fn speed_mps(&self) -> Option<f64> {
        self.speed_kmh
            .map(|v| v * KMH_MPS)
            .or_else(|| self.speed_knots.map(|v| v * KNOT_MPS))
    }
}

/// `RMC`: recommended minimum specific GNSS data.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Rmc {
    /// UTC time of the fix.
    pub time_utc: Option<UtcTime>,
    /// Status: `true` for `A` (valid), `false` for `V` (navigation receiver warning).
    pub valid: bool,
    /// Latitude in degrees, north positive.
    pub lat_deg: Option<f64>,
    /// Longitude in degrees, east positive.
    pub lon_deg: Option<f64>,
    /// Speed over ground, knots.
    pub speed_knots: Option<f64>,
    /// Course over ground relative to true north, degrees.
    pub course_true_deg: Option<f64>,
    /// Date as `(day, month, yy)` (two-digit year, as sent).
    pub date: Option<(u8, u8, u8)>,
    /// FAA mode indicator (NMEA 2.3+).
    pub mode: Option<char>,
}

impl Rmc {
    /// Ground speed in m/s, from the knots field.
    pub fn speed_mps(&self) -> Option<f64> {
        self.speed_knots.map(|v| v * KNOT_MPS)
    }
}

/// One parsed sentence.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Sentence {
    /// A `GGA` sentence.
    Gga(Gga),
    /// A `VTG` sentence.
    Vtg(Vtg),
    /// An `RMC` sentence.
    Rmc(Rmc),
}

/// Why a line could not be parsed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NmeaError {
    /// The line is empty (or only a line ending).
    #[error("empty line")]
    Empty,
    /// A byte that is not printable ASCII (`0x20..=0x7E`): NUL, control, non-ASCII.
    #[error("byte at position {position} is not printable ASCII")]
    NotAscii {
        /// Index of the first offending byte in the line.
        position: usize,
    },
    /// The line does not start with `'$'`.
    #[error("sentence does not start with '$'")]
    MissingDollar,
    /// There is no `'*'` introducing the checksum.
    #[error("sentence has no '*' checksum")]
    MissingChecksum,
    /// The checksum in the sentence does not match the body.
    #[error("checksum mismatch: sentence says {expected:02X}, body XORs to {computed:02X}")]
    BadChecksum {
        /// The checksum written after `'*'`.
        expected: u8,
        /// The XOR of the bytes between `'$'` and `'*'`.
        computed: u8,
    },
    /// What follows `'*'` is not exactly two hex digits.
    #[error("checksum {text:?} is not two hex digits")]
    MalformedChecksum {
        /// The text after `'*'` (line ending removed).
        text: String,
    },
    /// The address is not a supported sentence (`GGA`, `VTG`, `RMC` with a two-letter talker).
    #[error("unsupported sentence {kind:?}")]
    UnsupportedSentence {
        /// The address field as sent, e.g. `"GPGSV"`.
        kind: String,
    },
    /// The sentence has fewer fields than its type requires.
    #[error("{sentence} sentence has {found} fields, needs at least {needed}")]
    TooFewFields {
        /// Sentence type, e.g. `"GGA"`.
        sentence: &'static str,
        /// Number of fields after the address.
        found: usize,
        /// Number of fields required.
        needed: usize,
    },
    /// A field's value is malformed or out of range.
    #[error("{sentence} field {field}: bad value {value:?}")]
    BadField {
        /// Sentence type, e.g. `"GGA"`.
        sentence: &'static str,
        /// Field name, e.g. `"latitude"`.
        field: &'static str,
        /// The offending text.
        value: String,
    },
    /// The line is longer than [`MAX_SENTENCE_LEN`].
    #[error("line is {len} bytes long, more than the {max} accepted", max = MAX_SENTENCE_LEN)]
    TooLong {
        /// Length of the line without its line ending.
        len: usize,
    },
}

/// The NMEA checksum: XOR of all bytes of `body` (the bytes between `'$'` and `'*'`).
pub fn checksum(body: &[u8]) -> u8 {
    body.iter().fold(0, |acc, &b| acc ^ b)
}

/// Parse one NMEA sentence (see the [module documentation](self) for what is accepted).
pub fn parse(line: &[u8]) -> Result<Sentence, NmeaError> {
    let line = strip_line_ending(line);
    if line.is_empty() {
        return Err(NmeaError::Empty);
    }
    if line.len() > MAX_SENTENCE_LEN {
        return Err(NmeaError::TooLong { len: line.len() });
    }
    if let Some(position) = line.iter().position(|b| !(0x20..=0x7e).contains(b)) {
        return Err(NmeaError::NotAscii { position });
    }
    let rest = match line.split_first() {
        Some((b'$', rest)) => rest,
        _ => return Err(NmeaError::MissingDollar),
    };
    let star = rest
        .iter()
        .position(|&b| b == b'*')
        .ok_or(NmeaError::MissingChecksum)?;
    let body = rest.get(..star).unwrap_or_default();
    let hex = rest.get(star + 1..).unwrap_or_default();
    let expected = parse_hex_byte(hex).ok_or_else(|| NmeaError::MalformedChecksum {
        text: String::from_utf8_lossy(hex).into_owned(),
    })?;
    let computed = checksum(body);
    if expected != computed {
        return Err(NmeaError::BadChecksum { expected, computed });
    }
    // Every byte is printable ASCII, so this cannot fail; map the error anyway.
    let body = std::str::from_utf8(body).map_err(|e| NmeaError::NotAscii {
        position: e.valid_up_to() + 1,
    })?;

    let mut fields = body.split(',');
    let address = fields.next().unwrap_or_default();
    let data: Vec<&str> = fields.collect();
    let unsupported = || NmeaError::UnsupportedSentence {
        kind: address.to_owned(),
    };
    let (talker, kind) = match address.as_bytes() {
        [t0, t1, k0, k1, k2] if address.bytes().all(|b| b.is_ascii_uppercase()) && *t0 != b'P' => {
            ([*t0, *t1], [*k0, *k1, *k2])
        }
        _ => return Err(unsupported()),
    };
    match &kind {
        b"GGA" => parse_gga(talker, &data).map(Sentence::Gga),
        b"VTG" => parse_vtg(&data).map(Sentence::Vtg),
        b"RMC" => parse_rmc(&data).map(Sentence::Rmc),
        _ => Err(unsupported()),
    }
}

/// How [`format_gga`] prints the fields whose resolution a receiver chooses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct GgaFormat {
    /// Decimals of the minutes of latitude and longitude, e.g. 7 for an RTK receiver
    /// (`ddmm.mmmmmmm`, 0.2 mm resolution); clamped to [`GgaFormat::MAX_DECIMALS_MINUTES`].
    pub decimals_minutes: usize,
    /// Decimals of the seconds of the time field (`hhmmss.ss` → 2); clamped to
    /// [`GgaFormat::MAX_DECIMALS_SECONDS`].
    pub decimals_seconds: usize,
}

impl GgaFormat {
    /// Largest honoured [`GgaFormat::decimals_minutes`].
    pub const MAX_DECIMALS_MINUTES: usize = 10;
    /// Largest honoured [`GgaFormat::decimals_seconds`].
    pub const MAX_DECIMALS_SECONDS: usize = 6;
    /// Decimals printed for HDOP.
    pub const HDOP_DECIMALS: usize = 2;
    /// Decimals printed for the altitude and the geoid separation (millimetres).
    pub const ALTITUDE_DECIMALS: usize = 3;
    /// Decimals printed for the age of corrections.
    pub const AGE_DECIMALS: usize = 1;
    /// A typical RTK receiver: `ddmm.mmmmmmm`, `hhmmss.ss`.
    pub const RTK: GgaFormat = GgaFormat {
        decimals_minutes: 7,
        decimals_seconds: 2,
    };
}

impl Default for GgaFormat {
    /// [`GgaFormat::RTK`].
    fn default() -> Self {
        Self::RTK
    }
}

/// Format `gga` as a complete sentence: `"$"`, the fields, `"*HH"` and `"\r\n"`.
///
/// The result always parses with [`parse`] and gives back the values to within the printed
/// resolution: latitude/longitude to half a unit of the last minute digit, time to half a unit
/// of the last second digit, HDOP to 0.005, altitude and geoid separation to 0.0005 m, age of
/// corrections to 0.05 s. Rounding carries (minutes never print as `60.000`, seconds carry into
/// minutes, hours and across midnight).
///
/// Values no receiver could send are made representable rather than producing an unparsable
/// line: a non-finite number becomes an empty field; out-of-range values are clamped (latitude
/// to ±90°, longitude to ±180°, hour to 23, minute to 59, second to `[0, 61)`, HDOP to
/// `0..=99.99`, altitude to ±99 999.999 m, geoid separation to ±999.999 m, age to
/// `0..=9999.9` s); a talker that is not two ASCII uppercase letters, or that starts with `P` (which would
/// make it a proprietary sentence), is replaced by `GP`.
pub fn format_gga(gga: &Gga, fmt: &GgaFormat) -> String {
    let talker = if gga.talker.iter().all(u8::is_ascii_uppercase) && gga.talker[0] != b'P' {
        gga.talker
    } else {
        *b"GP"
    };
    let talker: String = talker.iter().map(|&b| char::from(b)).collect();
    let time = format_time(gga.time_utc, fmt.decimals_seconds);
    let (lat, ns) = format_angle(gga.lat_deg, &LAT, fmt.decimals_minutes);
    let (lon, ew) = format_angle(gga.lon_deg, &LON, fmt.decimals_minutes);
    let quality = gga.quality.as_digit();
    let sats = gga
        .satellites
        .map(|s| format!("{s:02}"))
        .unwrap_or_default();
    let hdop = format_num(gga.hdop, GgaFormat::HDOP_DECIMALS, 0.0, 99.99);
    let alt = format_num(
        gga.altitude_m,
        GgaFormat::ALTITUDE_DECIMALS,
        -99_999.999,
        99_999.999,
    );
    let alt_unit = if alt.is_empty() { "" } else { "M" };
    let geoid = format_num(
        gga.geoid_separation_m,
        GgaFormat::ALTITUDE_DECIMALS,
        -999.999,
        999.999,
    );
    let geoid_unit = if geoid.is_empty() { "" } else { "M" };
    let age = format_num(
        gga.age_of_corrections_s,
        GgaFormat::AGE_DECIMALS,
        0.0,
        9_999.9,
    );
    let station = gga
        .station_id
        .map(|s| format!("{s:04}"))
        .unwrap_or_default();
    let body = format!(
        "{talker}GGA,{time},{lat},{ns},{lon},{ew},{quality},{sats},{hdop},{alt},{alt_unit},\
         {geoid},{geoid_unit},{age},{station}"
    );
    let cs = checksum(body.as_bytes());
    format!("${body}*{cs:02X}\r\n")
}

// ---------------------------------------------------------------------------------------------
// Framing helpers

fn strip_line_ending(line: &[u8]) -> &[u8] {
    let line = line.strip_suffix(b"\n").unwrap_or(line);
    line.strip_suffix(b"\r").unwrap_or(line)
}

fn hex_digit(b: u8) -> Option<u8> {
    match b {
        b'0'..=b'9' => Some(b - b'0'),
        b'a'..=b'f' => Some(b - b'a' + 10),
        b'A'..=b'F' => Some(b - b'A' + 10),
        _ => None,
    }
}

fn parse_hex_byte(text: &[u8]) -> Option<u8> {
    match text {
        [hi, lo] => Some(hex_digit(*hi)? << 4 | hex_digit(*lo)?),
        _ => None,
    }
}

// ---------------------------------------------------------------------------------------------
// Field helpers

/// The sentence being parsed, for error messages.
#[derive(Clone, Copy)]
struct Ctx(&'static str);

impl Ctx {
    fn bad(self, field: &'static str, value: &str) -> NmeaError {
        NmeaError::BadField {
            sentence: self.0,
            field,
            value: value.to_owned(),
        }
    }

    fn need(self, fields: &[&str], needed: usize) -> Result<(), NmeaError> {
        if fields.len() < needed {
            Err(NmeaError::TooFewFields {
                sentence: self.0,
                found: fields.len(),
                needed,
            })
        } else {
            Ok(())
        }
    }

    /// A decimal number within `min..=max`, `None` if empty.
    fn num(
        self,
        field: &'static str,
        text: &str,
        min: f64,
        max: f64,
    ) -> Result<Option<f64>, NmeaError> {
        if text.is_empty() {
            return Ok(None);
        }
        if !is_decimal(text) {
            return Err(self.bad(field, text));
        }
        match f64::from_str(text) {
            Ok(v) if v.is_finite() && v >= min && v <= max => Ok(Some(v)),
            _ => Err(self.bad(field, text)),
        }
    }

    /// An unsigned integer of digits only, `None` if empty.
    fn uint<T: FromStr>(self, field: &'static str, text: &str) -> Result<Option<T>, NmeaError> {
        if text.is_empty() {
            return Ok(None);
        }
        if !text.bytes().all(|b| b.is_ascii_digit()) {
            return Err(self.bad(field, text));
        }
        text.parse::<T>()
            .map(Some)
            .map_err(|_| self.bad(field, text))
    }

    /// A unit or reference letter: empty or exactly `unit`.
    fn unit(self, field: &'static str, text: &str, unit: &str) -> Result<(), NmeaError> {
        if text.is_empty() || text == unit {
            Ok(())
        } else {
            Err(self.bad(field, text))
        }
    }

    /// The FAA mode indicator: empty or one uppercase letter.
    fn mode(self, text: &str) -> Result<Option<char>, NmeaError> {
        match text.as_bytes() {
            [] => Ok(None),
            [c] if c.is_ascii_uppercase() => Ok(Some(char::from(*c))),
            _ => Err(self.bad("mode", text)),
        }
    }

    /// `hhmmss` or `hhmmss.s…`.
    fn time(self, text: &str) -> Result<Option<UtcTime>, NmeaError> {
        if text.is_empty() {
            return Ok(None);
        }
        let bad = || self.bad("time", text);
        let b = text.as_bytes();
        let frac_ok = match b.get(6..) {
            Some([]) => true,
            Some([b'.', digits @ ..]) => digits.iter().all(u8::is_ascii_digit),
            _ => false,
        };
        if !frac_ok {
            return Err(bad());
        }
        let hour = two_digits(b, 0).ok_or_else(bad)?;
        let minute = two_digits(b, 2).ok_or_else(bad)?;
        two_digits(b, 4).ok_or_else(bad)?;
        let second = text
            .get(4..)
            .and_then(|s| f64::from_str(s).ok())
            .ok_or_else(bad)?;
        if hour < 24 && minute < 60 && second.is_finite() && (0.0..61.0).contains(&second) {
            Ok(Some(UtcTime {
                hour,
                minute,
                second,
            }))
        } else {
            Err(bad())
        }
    }

    /// `ddmmyy`.
    fn date(self, text: &str) -> Result<Option<(u8, u8, u8)>, NmeaError> {
        if text.is_empty() {
            return Ok(None);
        }
        let b = text.as_bytes();
        let parsed = if b.len() == 6 {
            two_digits(b, 0)
                .zip(two_digits(b, 2))
                .zip(two_digits(b, 4))
                .map(|((d, m), y)| (d, m, y))
        } else {
            None
        };
        match parsed {
            Some((d, m, y)) if (1..=31).contains(&d) && (1..=12).contains(&m) => {
                Ok(Some((d, m, y)))
            }
            _ => Err(self.bad("date", text)),
        }
    }

    /// Latitude or longitude with its hemisphere letter.
    fn angle(self, spec: &AngleSpec, value: &str, hemi: &str) -> Result<Option<f64>, NmeaError> {
        let sign = match hemi {
            h if h == spec.pos => Some(1.0),
            h if h == spec.neg => Some(-1.0),
            "" => None,
            _ => return Err(self.bad(spec.hemi_field, hemi)),
        };
        if value.is_empty() {
            return Ok(None);
        }
        let bad = || self.bad(spec.field, value);
        let b = value.as_bytes();
        let int_len = b.iter().position(|&c| c == b'.').unwrap_or(b.len());
        let int_ok = int_len == spec.deg_digits + 2
            && b.get(..int_len)
                .is_some_and(|d| d.iter().all(u8::is_ascii_digit));
        let frac_ok = b
            .get(int_len..)
            .is_some_and(|f| f.iter().skip(1).all(u8::is_ascii_digit));
        if !(int_ok && frac_ok) {
            return Err(bad());
        }
        let degrees = value
            .get(..spec.deg_digits)
            .and_then(|d| d.parse::<u16>().ok())
            .ok_or_else(bad)?;
        let minutes = value
            .get(spec.deg_digits..)
            .and_then(|m| f64::from_str(m).ok())
            .ok_or_else(bad)?;
        if !(minutes.is_finite() && (0.0..60.0).contains(&minutes)) {
            return Err(bad());
        }
        let v = f64::from(degrees) + minutes / 60.0;
        if v > spec.max {
            return Err(bad());
        }
        match sign {
            Some(s) => Ok(Some(s * v)),
            None => Err(self.bad(spec.hemi_field, hemi)),
        }
    }
}

/// The text of field `i`, empty if absent.
fn field<'a>(fields: &[&'a str], i: usize) -> &'a str {
    fields.get(i).copied().unwrap_or_default()
}

/// The value of the two ASCII digits at `b[i..i + 2]`.
fn two_digits(b: &[u8], i: usize) -> Option<u8> {
    match b.get(i..i.checked_add(2)?)? {
        [hi @ b'0'..=b'9', lo @ b'0'..=b'9'] => Some((hi - b'0') * 10 + (lo - b'0')),
        _ => None,
    }
}

/// `[+-](digits[.digits*] | .digits)`: what NMEA numbers look like. Rejects exponents,
/// `inf`, `NaN`, which `f64::from_str` would accept.
fn is_decimal(text: &str) -> bool {
    let b = text.as_bytes();
    let b = match b.split_first() {
        Some((b'+' | b'-', rest)) => rest,
        _ => b,
    };
    let mut digits = 0usize;
    let mut dot = false;
    for &c in b {
        if c.is_ascii_digit() {
            digits += 1;
        } else if c == b'.' && !dot {
            dot = true;
        } else {
            return false;
        }
    }
    digits > 0
}

/// How latitude or longitude is written.
struct AngleSpec {
    field: &'static str,
    hemi_field: &'static str,
    deg_digits: usize,
    max: f64,
    pos: &'static str,
    neg: &'static str,
}

const LAT: AngleSpec = AngleSpec {
    field: "latitude",
    hemi_field: "latitude hemisphere",
    deg_digits: 2,
    max: 90.0,
    pos: "N",
    neg: "S",
};

const LON: AngleSpec = AngleSpec {
    field: "longitude",
    hemi_field: "longitude hemisphere",
    deg_digits: 3,
    max: 180.0,
    pos: "E",
    neg: "W",
};

// ---------------------------------------------------------------------------------------------
// Sentences

fn parse_gga(talker: [u8; 2], f: &[&str]) -> Result<Gga, NmeaError> {
    let c = Ctx("GGA");
    c.need(f, 14)?;
    let time_utc = c.time(field(f, 0))?;
    let lat_deg = c.angle(&LAT, field(f, 1), field(f, 2))?;
    let lon_deg = c.angle(&LON, field(f, 3), field(f, 4))?;
    let q = field(f, 5);
    let quality = match q.as_bytes() {
        [d @ b'0'..=b'9'] => FixQuality::from_digit(d - b'0'),
        _ => None,
    }
    .ok_or_else(|| c.bad("quality", q))?;
    let satellites = c.uint::<u8>("satellites", field(f, 6))?;
    let hdop = c.num("hdop", field(f, 7), 0.0, f64::INFINITY)?;
    let altitude_m = c.num("altitude", field(f, 8), f64::NEG_INFINITY, f64::INFINITY)?;
    c.unit("altitude units", field(f, 9), "M")?;
    let geoid_separation_m = c.num(
        "geoid separation",
        field(f, 10),
        f64::NEG_INFINITY,
        f64::INFINITY,
    )?;
    c.unit("geoid separation units", field(f, 11), "M")?;
    let age_of_corrections_s = c.num("age of corrections", field(f, 12), 0.0, f64::INFINITY)?;
    let station_id = c.uint::<u16>("station id", field(f, 13))?;
    Ok(Gga {
        talker,
        time_utc,
        lat_deg,
        lon_deg,
        quality,
        satellites,
        hdop,
        altitude_m,
        geoid_separation_m,
        age_of_corrections_s,
        station_id,
    })
}

fn parse_vtg(f: &[&str]) -> Result<Vtg, NmeaError> {
    let c = Ctx("VTG");
    c.need(f, 8)?;
    let course_true_deg = c.num("course true", field(f, 0), 0.0, 360.0)?;
    c.unit("course true reference", field(f, 1), "T")?;
    let course_magnetic_deg = c.num("course magnetic", field(f, 2), 0.0, 360.0)?;
    c.unit("course magnetic reference", field(f, 3), "M")?;
    let speed_knots = c.num("speed knots", field(f, 4), 0.0, f64::INFINITY)?;
    c.unit("speed knots units", field(f, 5), "N")?;
    let speed_kmh = c.num("speed km/h", field(f, 6), 0.0, f64::INFINITY)?;
    c.unit("speed km/h units", field(f, 7), "K")?;
    let mode = c.mode(field(f, 8))?;
    Ok(Vtg {
        course_true_deg,
        course_magnetic_deg,
        speed_knots,
        speed_kmh,
        mode,
    })
}

fn parse_rmc(f: &[&str]) -> Result<Rmc, NmeaError> {
    let c = Ctx("RMC");
    c.need(f, 11)?;
    let time_utc = c.time(field(f, 0))?;
    let status = field(f, 1);
    let valid = match status {
        "A" => true,
        "V" => false,
        _ => return Err(c.bad("status", status)),
    };
    let lat_deg = c.angle(&LAT, field(f, 2), field(f, 3))?;
    let lon_deg = c.angle(&LON, field(f, 4), field(f, 5))?;
    let speed_knots = c.num("speed knots", field(f, 6), 0.0, f64::INFINITY)?;
    let course_true_deg = c.num("course true", field(f, 7), 0.0, 360.0)?;
    let date = c.date(field(f, 8))?;
    // Magnetic variation: validated, not kept.
    c.num("magnetic variation", field(f, 9), 0.0, 180.0)?;
    let var_dir = field(f, 10);
    if !matches!(var_dir, "" | "E" | "W") {
        return Err(c.bad("magnetic variation direction", var_dir));
    }
    let mode = c.mode(field(f, 11))?;
    Ok(Rmc {
        time_utc,
        valid,
        lat_deg,
        lon_deg,
        speed_knots,
        course_true_deg,
        date,
        mode,
    })
}

// ---------------------------------------------------------------------------------------------
// Formatting helpers

/// `10^exp` for `exp ≤ 19`.
fn pow10(exp: usize) -> u64 {
    (0..exp).fold(1u64, |acc, _| acc.saturating_mul(10))
}

fn format_num(v: Option<f64>, decimals: usize, min: f64, max: f64) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{:.*}", decimals, x.clamp(min, max)),
        _ => String::new(),
    }
}

fn format_time(t: Option<UtcTime>, decimals: usize) -> String {
    let Some(t) = t else {
        return String::new();
    };
    let d = decimals.min(GgaFormat::MAX_DECIMALS_SECONDS);
    let scale = pow10(d);
    let mut hour = t.hour.min(23);
    let mut minute = t.minute.min(59);
    let second = if t.second.is_finite() {
        t.second.clamp(0.0, 61.0)
    } else {
        0.0
    };
    // Work in integer ticks of the last printed digit so rounding carries exactly.
    let mut ticks = (second * scale as f64).round() as u64;
    let minute_ticks = 60 * scale;
    if second < 60.0 && ticks >= minute_ticks {
        ticks -= minute_ticks;
        minute += 1;
        if minute == 60 {
            minute = 0;
            hour += 1;
            if hour == 24 {
                hour = 0;
            }
        }
    }
    let ticks = ticks.min(61 * scale - 1);
    let (whole, frac) = (ticks / scale, ticks % scale);
    if d == 0 {
        format!("{hour:02}{minute:02}{whole:02}")
    } else {
        format!("{hour:02}{minute:02}{whole:02}.{frac:0d$}")
    }
}

/// The value field and the hemisphere field of a latitude or longitude.
fn format_angle(v: Option<f64>, spec: &AngleSpec, decimals: usize) -> (String, &'static str) {
    let Some(v) = v.filter(|v| v.is_finite()) else {
        return (String::new(), "");
    };
    let d = decimals.min(GgaFormat::MAX_DECIMALS_MINUTES);
    let scale = pow10(d);
    let a = v.abs().min(spec.max);
    // Integer ticks of the last printed minute digit: rounding carries into degrees.
    let ticks = (a * 60.0 * scale as f64).round() as u64;
    let per_degree = 60 * scale;
    let degrees = ticks / per_degree;
    let rem = ticks % per_degree;
    let (minutes, frac) = (rem / scale, rem % scale);
    let hemi = if v < 0.0 { spec.neg } else { spec.pos };
    let w = spec.deg_digits;
    let text = if d == 0 {
        format!("{degrees:0w$}{minutes:02}")
    } else {
        format!("{degrees:0w$}{minutes:02}.{frac:0d$}")
    };
    (text, hemi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn is_decimal_accepts_nmea_numbers_only() {
        for ok in ["0", "1.5", "-3.25", "+2", ".5", "+.5", "-5.", "5.", "007.0"] {
            assert!(is_decimal(ok), "{ok}");
            assert!(f64::from_str(ok).is_ok(), "{ok}");
        }
        for bad in [
            "", ".", "-", "1e5", "inf", "NaN", "1.2.3", "1,2", " 1", "--1",
        ] {
            assert!(!is_decimal(bad), "{bad}");
        }
    }

    #[test]
    fn two_digits_bounds() {
        assert_eq!(two_digits(b"1234", 2), Some(34));
        assert_eq!(two_digits(b"123", 2), None);
        assert_eq!(two_digits(b"12", usize::MAX), None);
        assert_eq!(two_digits(b"1a", 0), None);
    }

    #[test]
    fn hex_byte() {
        assert_eq!(parse_hex_byte(b"6A"), Some(0x6a));
        assert_eq!(parse_hex_byte(b"6a"), Some(0x6a));
        assert_eq!(parse_hex_byte(b"6"), None);
        assert_eq!(parse_hex_byte(b"6G"), None);
        assert_eq!(parse_hex_byte(b"6A0"), None);
    }

    #[test]
    fn pow10_values() {
        assert_eq!(pow10(0), 1);
        assert_eq!(pow10(7), 10_000_000);
    }
}
