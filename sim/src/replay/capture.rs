//! Raw receiver captures: what came out of the receiver's serial port, as loggers save it.
//!
//! # What is read
//! - **Lines** end with CR, LF or CRLF, mixed in one file (a lone CR glues sentences
//!   together in an editor, not here). Blank lines are skipped.
//! - **A time-stamp prefix**, optional: whatever stands before the first `$` of a line,
//!   with spaces, tabs, `,`, `;`, `[`, `]` and a trailing `:` around it removed, is the
//!   logger's time stamp: seconds (`12.345 $GPGGA…`, `[12.345] $GPGGA…`) or ISO-8601
//!   (`2024-05-01T08:30:00.125Z $GPGGA…`). Every line of a capture must use the same kind.
//! - **Without a prefix**, time comes from the receiver: the UTC field of `GGA` and `RMC`,
//!   made into one clock across midnight ([`DayRollover`]); a sentence without a time
//!   (`VTG`, a `GGA` with an empty time field) takes the time of the last one that had it.
//!   The sentence then arrived one frame-transmission time after its UTC time (10 bits a
//!   byte at the configured baud rate), which the controller takes off again to date the fix.
//! - **Sentences**: any two-letter talker (`GP`, `GN`, `GL`, `GA`, `GB`, `BD`, …) with
//!   `GGA`, `VTG` or `RMC` goes to the controller. Proprietary sentences (`$P…`) and other
//!   types (`GSV`, `GSA`, `ZDA`, …) are **skipped** and counted by address. Two sentences run
//!   together without a line ending are split at the second `$` (a `$` cannot occur inside a
//!   sentence).
//! - **Refused** (counted, with the first few line numbers and reasons): a line longer than
//!   [`MAX_LINE_BYTES`], a line with no `$` sentence in it, a time stamp that does not parse
//!   or of another kind than the first, a time before the previous line's, a sentence before
//!   the first time is known. Sentences the controller refuses (a bad checksum, a GGA longer
//!   than [`controller::nmea::MAX_SENTENCE_LEN`]) are counted by the replay.
//!
//! A gap of more than [`super::MAX_GAP_S`] between two sentences is an error naming the
//! line, as in the replay log format: the recording stopped.

use super::clock::{parse_iso8601, DayRollover, DAY_S};
use super::LogError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The longest line read, in bytes, time-stamp prefix included. A sentence is at most
/// [`controller::nmea::MAX_SENTENCE_LEN`] (164) bytes and an ISO-8601 prefix about 35; a
/// line beyond 256 bytes is binary data or many sentences whose line endings were lost, and
/// is refused without being looked into.
pub const MAX_LINE_BYTES: usize = 256;

/// How many refusals are kept with their line and reason (all are counted).
pub const REFUSALS_KEPT: usize = 20;

/// Where a capture's times come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimeSource {
    /// The sentences' own UTC fields (no prefix).
    UtcField,
    /// A prefix in seconds.
    SecondsPrefix,
    /// An ISO-8601 prefix.
    Iso8601Prefix,
}

/// A line or sentence that was refused, with its 1-based line number.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Refusal {
    /// 1-based line number in the capture.
    pub line: usize,
    /// Why.
    pub reason: String,
}

/// What reading a capture counted.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct CaptureCounts {
    /// Lines that were not blank.
    pub lines: u64,
    /// Sentences handed on to the controller (`GGA`, `VTG`, `RMC`).
    pub usable: u64,
    /// Sentences skipped: proprietary or of a type the controller does not read.
    pub skipped: u64,
    /// The skipped sentences by address (`GPGSV`, `PUBX`, …).
    pub skipped_by_kind: BTreeMap<String, u64>,
    /// Lines or sentences refused while reading.
    pub refused: u64,
    /// The first [`REFUSALS_KEPT`] of them.
    pub first_refusals: Vec<Refusal>,
}

impl CaptureCounts {
    /// Count a refusal, keeping the first few with their reason.
    pub fn refuse(&mut self, line: usize, reason: String) {
        self.refused += 1;
        if self.first_refusals.len() < REFUSALS_KEPT {
            self.first_refusals.push(Refusal { line, reason });
        }
    }
}

/// One sentence for the controller, with its line and its time on the replay's clock.
#[derive(Debug, Clone, PartialEq)]
pub struct CaptureSentence {
    /// 1-based line number.
    pub line: usize,
    /// Time of arrival, s.
    pub t_s: f64,
    /// The sentence, without its line ending.
    pub bytes: Vec<u8>,
}

/// A capture read: the sentences for the controller in time order, and the counts.
#[derive(Debug, Clone, PartialEq)]
pub struct Capture {
    /// The sentences the controller reads.
    pub sentences: Vec<CaptureSentence>,
    /// What was read, skipped and refused.
    pub counts: CaptureCounts,
    /// Where the times came from (`None`: no sentence at all).
    pub time_source: Option<TimeSource>,
    /// With ISO-8601 prefixes: the first day (days since 1970-01-01), the zero of the clock.
    pub first_day: Option<i64>,
}

/// Whether `text` looks like a capture rather than a replay log (`<t_s> NMEA …`): its
/// first line that is not blank or a `#` comment has a `$` before any record kind.
pub fn looks_like_capture(text: &[u8]) -> bool {
    let first = text
        .split(|&b| b == b'\n' || b == b'\r')
        .map(|l| String::from_utf8_lossy(l).trim().to_string())
        .find(|l| !l.is_empty() && !l.starts_with('#'));
    let Some(first) = first else {
        return false;
    };
    let mut words = first.split_whitespace();
    let _t = words.next();
    !matches!(words.next(), Some("NMEA" | "ATT" | "POT"))
}

/// The sentence type the controller reads, from an address such as `GNGGA`.
fn kind_of(address: &[u8]) -> Kind {
    match address {
        [b'P', ..] => Kind::Skipped,
        [t0, t1, k @ ..] if t0.is_ascii_uppercase() && t1.is_ascii_uppercase() && k.len() == 3 => {
            match k {
                b"GGA" | b"RMC" => Kind::Timed,
                b"VTG" => Kind::Untimed,
                _ => Kind::Skipped,
            }
        }
        _ if !address.is_empty() && address.iter().all(u8::is_ascii_alphanumeric) => Kind::Skipped,
        _ => Kind::Garbage,
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// GGA, RMC: a UTC field.
    Timed,
    /// VTG: no time of its own.
    Untimed,
    /// Proprietary or unread.
    Skipped,
    /// Not an address.
    Garbage,
}

/// The UTC seconds of day of a GGA or RMC sentence: its first field, `hhmmss[.sss]`.
fn utc_field_s(sentence: &[u8]) -> Option<f64> {
    let text = std::str::from_utf8(sentence).ok()?;
    let field = text.split([',', '*']).nth(1)?;
    if field.len() < 6 || !field.is_char_boundary(6) {
        return None;
    }
    let (hms, frac) = field.split_at(6);
    if !hms.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    let n = |i: usize| f64::from(hms.as_bytes()[i] - b'0');
    let (h, m, s) = (n(0) * 10.0 + n(1), n(2) * 10.0 + n(3), n(4) * 10.0 + n(5));
    let frac_s = if frac.is_empty() || frac == "." {
        0.0
    } else {
        format!("0{frac}").parse::<f64>().ok()?
    };
    (h < 24.0 && m < 60.0 && s < 61.0).then_some(h * 3600.0 + m * 60.0 + s + frac_s)
}

/// The logger's time stamp before the first `$`, trimmed, or `None` when there is none.
fn prefix_of(text: &str) -> Option<&str> {
    let p = text
        .trim_matches(|c: char| c.is_whitespace() || matches!(c, ',' | ';' | '[' | ']'))
        .trim_end_matches(':')
        .trim_matches(|c: char| c.is_whitespace() || matches!(c, ',' | ';' | '[' | ']'));
    (!p.is_empty()).then_some(p)
}

/// Read a capture. `baud` is the receiver's line rate (the controller's `gps.baud`): a
/// sentence timed by its own UTC field arrived one frame time later. Errors only for a gap
/// longer than [`super::MAX_GAP_S`]; everything else is counted.
pub fn parse_capture(bytes: &[u8], baud: u32) -> Result<Capture, LogError> {
    let mut cap = Capture {
        sentences: Vec::new(),
        counts: CaptureCounts::default(),
        time_source: None,
        first_day: None,
    };
    let mut rollover = DayRollover::default();
    let mut last_t: Option<f64> = None;
    let byte_s = 10.0 / f64::from(baud.max(1));
    let mut line_no = 0usize;
    for raw in lines(bytes) {
        line_no += 1;
        if raw.iter().all(u8::is_ascii_whitespace) {
            continue;
        }
        cap.counts.lines += 1;
        if raw.len() > MAX_LINE_BYTES {
            cap.counts.refuse(
                line_no,
                format!(
                    "{} bytes, more than the {MAX_LINE_BYTES} a line may have",
                    raw.len()
                ),
            );
            continue;
        }
        let Some(dollar) = raw.iter().position(|&b| b == b'$') else {
            cap.counts
                .refuse(line_no, "no '$' sentence on the line".to_string());
            continue;
        };
        let prefix_text = String::from_utf8_lossy(&raw[..dollar]);
        let prefix = match prefix_of(&prefix_text) {
            None => None,
            Some(p) => match read_prefix(p, &mut cap) {
                Ok(t) => Some(t),
                Err(reason) => {
                    cap.counts.refuse(line_no, reason);
                    continue;
                }
            },
        };
        if prefix.is_none() && cap.time_source.is_some_and(|s| s != TimeSource::UtcField) {
            cap.counts.refuse(
                line_no,
                "no time stamp, where the lines before had one".into(),
            );
            continue;
        }
        let rest = &raw[dollar..];
        let mut starts: Vec<usize> = rest
            .iter()
            .enumerate()
            .filter(|(_, &b)| b == b'$')
            .map(|(i, _)| i)
            .collect();
        starts.push(rest.len());
        for w in starts.windows(2) {
            let sentence = trim_end(&rest[w[0]..w[1]]);
            let address_end = sentence
                .iter()
                .position(|&b| b == b',' || b == b'*')
                .unwrap_or(sentence.len());
            let address = &sentence[1..address_end];
            let kind = kind_of(address);
            match kind {
                Kind::Garbage => {
                    cap.counts.refuse(
                        line_no,
                        format!(
                            "{:?} is not a sentence address",
                            String::from_utf8_lossy(address)
                        ),
                    );
                    continue;
                }
                Kind::Skipped => {
                    cap.counts.skipped += 1;
                    *cap.counts
                        .skipped_by_kind
                        .entry(String::from_utf8_lossy(address).into_owned())
                        .or_default() += 1;
                    continue;
                }
                Kind::Timed | Kind::Untimed => {}
            }
            let t_s = match prefix {
                Some(t) => t,
                None => {
                    cap.time_source.get_or_insert(TimeSource::UtcField);
                    match (kind, utc_field_s(sentence)) {
                        (Kind::Timed, Some(sod)) => {
                            // Arrival: one frame time after the time of validity (the
                            // controller takes it off again), never before the last one.
                            let t = rollover.time_s(sod) + sentence.len() as f64 * byte_s;
                            last_t.map_or(t, |l| t.max(l))
                        }
                        _ => match last_t {
                            Some(l) => l,
                            None => {
                                cap.counts.refuse(
                                    line_no,
                                    "no time yet (before the first GGA or RMC with a UTC time)"
                                        .into(),
                                );
                                continue;
                            }
                        },
                    }
                }
            };
            if let Some(l) = last_t {
                if t_s < l {
                    cap.counts.refuse(
                        line_no,
                        format!("time {t_s:.3} s is before the previous line's {l:.3} s"),
                    );
                    continue;
                }
                if t_s - l > super::MAX_GAP_S {
                    return Err(LogError {
                        line: line_no,
                        what: format!(
                            "time {t_s:.3} s is {:.3} s after the previous sentence's: gaps \
                             longer than {} s are refused (the recording stopped; split the \
                             capture here)",
                            t_s - l,
                            super::MAX_GAP_S
                        ),
                    });
                }
            }
            last_t = Some(t_s);
            cap.counts.usable += 1;
            cap.sentences.push(CaptureSentence {
                line: line_no,
                t_s,
                bytes: sentence.to_vec(),
            });
        }
    }
    Ok(cap)
}

/// The lines of `bytes`, numbered as an editor shows them: a line ends at LF, CRLF or a
/// lone CR.
fn lines(bytes: &[u8]) -> impl Iterator<Item = &[u8]> {
    let mut rest = bytes;
    std::iter::from_fn(move || {
        if rest.is_empty() {
            return None;
        }
        let Some(i) = rest.iter().position(|&b| b == b'\n' || b == b'\r') else {
            return Some(std::mem::take(&mut rest));
        };
        let line = &rest[..i];
        let crlf = rest[i] == b'\r' && rest.get(i + 1) == Some(&b'\n');
        rest = &rest[i + if crlf { 2 } else { 1 }..];
        Some(line)
    })
}

fn trim_end(b: &[u8]) -> &[u8] {
    let end = b
        .iter()
        .rposition(|c| !c.is_ascii_whitespace())
        .map_or(0, |i| i + 1);
    &b[..end]
}

/// A prefix's time on the replay's clock; the first prefix fixes the kind.
fn read_prefix(p: &str, cap: &mut Capture) -> Result<f64, String> {
    let (source, t) = if let Ok(t) = p.parse::<f64>() {
        if !t.is_finite() {
            return Err(format!("time stamp {p:?} is not a finite number"));
        }
        (TimeSource::SecondsPrefix, t)
    } else {
        let (day, sod) = parse_iso8601(p)?;
        let first = *cap.first_day.get_or_insert(day);
        (
            TimeSource::Iso8601Prefix,
            (day - first) as f64 * DAY_S + sod,
        )
    };
    match cap.time_source {
        Some(s) if s != source => Err(format!(
            "time stamp {p:?} is of another kind than the first line's ({s:?})"
        )),
        _ => {
            cap.time_source = Some(source);
            Ok(t)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_fields() {
        assert_eq!(utc_field_s(b"$GPGGA,123519.50,4807.0"), Some(45_319.5));
        assert_eq!(utc_field_s(b"$GPGGA,,,"), None);
        assert_eq!(utc_field_s(b"$GPGGA,2a3519,"), None);
        assert_eq!(utc_field_s(b"$GPGGA,246000,"), None);
    }

    #[test]
    fn kinds_of_addresses() {
        assert_eq!(kind_of(b"GNGGA"), Kind::Timed);
        assert_eq!(kind_of(b"GBRMC"), Kind::Timed);
        assert_eq!(kind_of(b"GAVTG"), Kind::Untimed);
        assert_eq!(kind_of(b"GPGSV"), Kind::Skipped);
        assert_eq!(kind_of(b"PUBX"), Kind::Skipped);
        assert_eq!(kind_of(b"PGGA"), Kind::Skipped);
        assert_eq!(kind_of(b""), Kind::Garbage);
        assert_eq!(kind_of(b"GP GGA"), Kind::Garbage);
    }

    #[test]
    fn line_numbers_count_crlf_once_and_lone_cr_as_a_line() {
        let text = b"\r\n$GPGSV,1*00\r$GPGSV,2*00\n\n$GPGSV,3*00\r\n# x\r\n";
        let cap = parse_capture(text, 19_200).unwrap();
        assert_eq!(cap.counts.skipped, 3);
        // "# x" is refused as having no sentence: it is the sixth line.
        assert_eq!(cap.counts.first_refusals[0].line, 6);
    }

    #[test]
    fn prefixes() {
        assert_eq!(prefix_of("  [12.5] "), Some("12.5"));
        assert_eq!(
            prefix_of("2024-05-01T08:30:00Z: "),
            Some("2024-05-01T08:30:00Z")
        );
        assert_eq!(prefix_of(" \t"), None);
    }
}
