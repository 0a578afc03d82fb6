//! Raw receiver captures: what came out of the receiver's serial port, as loggers save it.
//!
//! # What is read
//! - **Lines** end with LF or CRLF, as `wc -l` and editors count them, and are numbered so.
//!   A lone CR ends a sentence but not a line (a logger that writes CR alone glues its
//!   sentences into one line in an editor); a refusal names the line and the sentence's
//!   index on it. A UTF-8 byte-order mark at the start of the file is dropped. Blank lines
//!   are skipped.
//! - **A time-stamp prefix**, optional: whatever stands before the first `$` after a line
//!   end or a lone CR, with spaces, tabs, `,`, `;`, `[`, `]` and a trailing `:` around it
//!   removed, is the logger's time stamp: seconds (`12.345 $GPGGA…`, `[12.345] $GPGGA…`)
//!   or ISO-8601 (`2024-05-01T08:30:00.125Z $GPGGA…`). Every line of a capture must use the
//!   same kind.
//! - **Without a prefix**, time comes from the receiver: the UTC field of `GGA` and `RMC`,
//!   made into one clock across midnight ([`DayRollover`]); a sentence without a time
//!   (`VTG`, a `GGA` with an empty time field) takes the time of the last one that had it.
//!   The sentence then arrived one frame-transmission time after its UTC time (10 bits a
//!   byte at the configured baud rate), which the controller takes off again to date the fix.
//! - **Sentences**: any two-letter talker (`GP`, `GN`, `GL`, `GA`, `GB`, `BD`, …) with
//!   `GGA`, `VTG` or `RMC` goes to the controller. Proprietary sentences (`$P…`) and other
//!   types (`GSV`, `GSA`, `ZDA`, …) are **skipped** and counted by address. Two sentences run
//!   together without a line ending are split at the second `$` (a `$` cannot occur inside a
//!   sentence) before any length is checked.
//! - **Refused** (counted, with the first few line numbers, sentence indices and reasons): a
//!   sentence longer than [`MAX_STAMPED_SENTENCE_BYTES`] with its time stamp, text with no
//!   `$` sentence in it, a time stamp that does not parse or of another kind than the first,
//!   a time before the previous sentence's (a UTC time going backwards too: out of order), a
//!   sentence before the first time is known, and an outlier in time: a sentence more than
//!   [`super::MAX_GAP_S`] after the previous one whose next timed sentence returns to the
//!   clock before it. Sentences the controller refuses (a bad checksum, a GGA longer than
//!   [`controller::nmea::MAX_SENTENCE_LEN`]) are counted by the replay.
//!
//! A gap of more than [`super::MAX_GAP_S`] between two sentences that the next sentence
//! confirms is an error naming the line, as in the replay log format: the recording stopped.
//!
//! # Memory
//! The capture is read as a stream ([`CaptureReader`]): a piece of text is kept up to
//! [`MAX_STAMPED_SENTENCE_BYTES`] and only counted beyond, and at most
//! [`MAX_HELD_SENTENCES`] sentences wait while an outlier is judged, so a capture of any
//! size is read in a few kilobytes.

use super::clock::{parse_iso8601, DayRollover, DAY_S};
use super::LogError;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, VecDeque};
use std::io::BufRead;

/// The longest sentence read, in bytes, with the time-stamp prefix before it (sentences
/// glued into one line are split first, each measured alone). A sentence is at most
/// [`controller::nmea::MAX_SENTENCE_LEN`] (164) bytes and an ISO-8601 prefix about 35; a
/// piece beyond 256 bytes is binary data, and is refused without being looked into.
pub const MAX_STAMPED_SENTENCE_BYTES: usize = 256;

/// How many refusals are kept with their line and reason (all are counted).
pub const REFUSALS_KEPT: usize = 20;

/// The most sentences without a time of their own (`VTG`) that wait behind a sentence that
/// jumped ahead in time, until the next timed sentence tells an outlier from a gap; those
/// beyond are read at once, at the time before the jump (as they are when it is an
/// outlier; when it is a gap, the capture is refused anyway).
pub const MAX_HELD_SENTENCES: usize = 64;

/// A UTF-8 byte-order mark, which some Windows loggers write before the first sentence.
const BYTE_ORDER_MARK: &[u8] = b"\xEF\xBB\xBF";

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

/// A sentence (or text without one) that was refused, with where it stands.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Refusal {
    /// 1-based line number, as editors count lines (LF and CRLF end a line).
    pub line: usize,
    /// 1-based index of the sentence on its line (a lone CR or a second `$` starts the
    /// next one).
    pub sentence: usize,
    /// Why.
    pub reason: String,
}

impl std::fmt::Display for Refusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "line {}, sentence {}: {}",
            self.line, self.sentence, self.reason
        )
    }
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
    /// Sentences (or text without one) refused while reading.
    pub refused: u64,
    /// The first [`REFUSALS_KEPT`] of them.
    pub first_refusals: Vec<Refusal>,
}

impl CaptureCounts {
    /// Count a refusal, keeping the first few with their reason.
    pub fn refuse(&mut self, at: Place, reason: String) {
        self.refused += 1;
        if self.first_refusals.len() < REFUSALS_KEPT {
            self.first_refusals.push(Refusal {
                line: at.line,
                sentence: at.sentence,
                reason,
            });
        }
    }
}

/// Where a sentence stands in the capture.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Place {
    /// 1-based line number, as editors count lines.
    pub line: usize,
    /// 1-based index of the sentence on its line.
    pub sentence: usize,
}

/// One sentence for the controller, with its place and its time on the replay's clock.
#[derive(Debug, Clone, PartialEq)]
pub struct CaptureSentence {
    /// Where it stands.
    pub at: Place,
    /// Time of arrival, s.
    pub t_s: f64,
    /// The sentence, without its line ending.
    pub bytes: Vec<u8>,
}

/// Whether `head` (the start of a file) looks like a capture rather than a replay log
/// (`<t_s> NMEA …`): its first line that is not blank or a `#` comment has a `$` before
/// any record kind.
pub fn looks_like_capture(head: &[u8]) -> bool {
    let first = head
        .strip_prefix(BYTE_ORDER_MARK)
        .unwrap_or(head)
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

fn trim_end(b: &[u8]) -> &[u8] {
    let end = b
        .iter()
        .rposition(|c| !c.is_ascii_whitespace())
        .map_or(0, |i| i + 1);
    &b[..end]
}

/// A piece of a capture: one `$` sentence, with the text before it when it is the first
/// after a line end or a lone CR (the time-stamp prefix), or such text alone.
#[derive(Debug, Default)]
struct Piece {
    at: Place,
    /// The first piece after a line end or a lone CR: `text` is its prefix.
    starts_segment: bool,
    /// Text before the `$` (kept up to [`MAX_STAMPED_SENTENCE_BYTES`]).
    text: Vec<u8>,
    /// The sentence from its `$` (empty: none; kept up to the same length).
    sentence: Vec<u8>,
    /// Its length in the file, bytes.
    len: usize,
}

impl Default for Place {
    fn default() -> Self {
        Place {
            line: 1,
            sentence: 0,
        }
    }
}

impl Piece {
    fn is_blank(&self) -> bool {
        self.sentence.is_empty() && self.text.iter().all(u8::is_ascii_whitespace)
    }

    fn push(&mut self, bytes: &[u8]) {
        let keep = |v: &mut Vec<u8>| {
            let room = MAX_STAMPED_SENTENCE_BYTES.saturating_sub(v.len());
            v.extend_from_slice(&bytes[..bytes.len().min(room)]);
        };
        if self.sentence.is_empty() {
            keep(&mut self.text);
        } else {
            keep(&mut self.sentence);
        }
        self.len += bytes.len();
    }
}

/// The pieces of a stream, with their places: the tokenizer under [`CaptureReader`].
struct Pieces<R> {
    reader: R,
    /// The line the next piece is on, and the index of the last piece on it.
    at: Place,
    /// The next piece follows a line end or a lone CR.
    at_segment_start: bool,
    /// The byte-order mark has been looked for.
    started: bool,
}

impl<R: BufRead> Pieces<R> {
    fn new(reader: R) -> Self {
        Pieces {
            reader,
            at: Place::default(),
            at_segment_start: true,
            started: false,
        }
    }

    /// The next piece that is not blank, or `None` at the end.
    fn next_piece(&mut self) -> std::io::Result<Option<Piece>> {
        if !self.started {
            self.started = true;
            if self.reader.fill_buf()?.starts_with(BYTE_ORDER_MARK) {
                self.reader.consume(BYTE_ORDER_MARK.len());
            }
        }
        loop {
            let mut piece = Piece {
                at: Place {
                    line: self.at.line,
                    sentence: self.at.sentence + 1,
                },
                starts_segment: self.at_segment_start,
                ..Piece::default()
            };
            let ended = self.read_piece(&mut piece)?;
            if !piece.is_blank() {
                if self.at.line == piece.at.line {
                    self.at.sentence = piece.at.sentence;
                }
                return Ok(Some(piece));
            }
            if !ended {
                return Ok(None);
            }
        }
    }

    /// Read one piece into `piece`, up to a line end, a lone CR or the next `$`; whether
    /// anything follows.
    fn read_piece(&mut self, piece: &mut Piece) -> std::io::Result<bool> {
        loop {
            let buf = self.reader.fill_buf()?;
            if buf.is_empty() {
                return Ok(false);
            }
            let stop = buf.iter().position(|&b| matches!(b, b'\r' | b'\n' | b'$'));
            let Some(i) = stop else {
                let n = buf.len();
                piece.push(buf);
                self.reader.consume(n);
                continue;
            };
            let (run, b) = (&buf[..i], buf[i]);
            if b == b'$' {
                if piece.sentence.is_empty() {
                    // The sentence starts here: what stood before it is its prefix.
                    piece.push(run);
                    piece.sentence.push(b'$');
                    piece.len += 1;
                    self.reader.consume(i + 1);
                    continue;
                }
                // The next sentence, glued on.
                piece.push(run);
                self.reader.consume(i);
                self.at_segment_start = false;
                return Ok(true);
            }
            piece.push(run);
            self.reader.consume(i + 1);
            if b == b'\r' && self.reader.fill_buf()?.first() != Some(&b'\n') {
                // A lone CR: the next sentence is on the same line.
                self.at_segment_start = true;
                return Ok(true);
            }
            if b == b'\r' {
                self.reader.consume(1);
            }
            self.at = Place {
                line: self.at.line + 1,
                sentence: 0,
            };
            self.at_segment_start = true;
            return Ok(true);
        }
    }
}

/// A sentence whose time is known, waiting to be accepted.
#[derive(Debug, Clone)]
struct Timed {
    sentence: CaptureSentence,
    /// The time it was valid (its UTC time, or the prefix's), s.
    valid_s: f64,
    /// The day rollover with its UTC time counted in.
    rollover: DayRollover,
}

/// A sentence more than [`super::MAX_GAP_S`] after the one before, waiting for the next
/// timed sentence to say whether it is an outlier or the recording went on after a gap.
#[derive(Debug)]
struct Jump {
    timed: Timed,
    /// Sentences without a time of their own that came after it.
    followers: Vec<CaptureSentence>,
}

/// A capture read as a stream: an iterator of the sentences for the controller, in time
/// order, whose counts and time source are complete once it has ended.
pub struct CaptureReader<R> {
    pieces: Pieces<R>,
    /// Seconds a byte takes on the receiver's line.
    byte_s: f64,
    /// What was read, skipped and refused.
    pub counts: CaptureCounts,
    /// Where the times came from (`None`: no sentence yet).
    pub time_source: Option<TimeSource>,
    /// With ISO-8601 prefixes: the first day (days since 1970-01-01), the zero of the clock.
    pub first_day: Option<i64>,
    rollover: DayRollover,
    /// The last accepted sentence's arrival and validity times, s.
    last: Option<(f64, f64)>,
    /// The time of the current segment (after a line end or a lone CR): its prefix's,
    /// `Ok(None)` without one, `Err(())` when its prefix was refused.
    segment_time: Result<Option<f64>, ()>,
    jump: Option<Jump>,
    ready: VecDeque<CaptureSentence>,
    ended: bool,
}

impl<R: BufRead> CaptureReader<R> {
    /// Read a capture from `reader`. `baud` is the receiver's line rate (the controller's
    /// `gps.baud`): a sentence timed by its own UTC field arrived one frame time later.
    pub fn new(reader: R, baud: u32) -> Self {
        CaptureReader {
            pieces: Pieces::new(reader),
            byte_s: 10.0 / f64::from(baud.max(1)),
            counts: CaptureCounts::default(),
            time_source: None,
            first_day: None,
            rollover: DayRollover::default(),
            last: None,
            segment_time: Ok(None),
            jump: None,
            ready: VecDeque::new(),
            ended: false,
        }
    }

    /// Read on until a sentence is ready or the capture has ended.
    fn fill(&mut self) -> Result<(), LogError> {
        while self.ready.is_empty() && !self.ended {
            let piece = self.pieces.next_piece().map_err(|e| LogError {
                line: self.pieces.at.line,
                what: format!("cannot read the capture: {e}"),
            })?;
            match piece {
                Some(p) => self.read(p)?,
                None => {
                    self.ended = true;
                    if let Some(jump) = self.jump.take() {
                        self.refuse_jump(jump, "nothing follows it");
                    }
                }
            }
        }
        Ok(())
    }

    /// One piece: refused, skipped, or offered as a sentence.
    fn read(&mut self, p: Piece) -> Result<(), LogError> {
        if p.at.sentence == 1 {
            self.counts.lines += 1;
        }
        if p.len > MAX_STAMPED_SENTENCE_BYTES {
            let what = if p.starts_segment && !p.text.iter().all(u8::is_ascii_whitespace) {
                "with its time stamp "
            } else {
                ""
            };
            self.counts.refuse(
                p.at,
                format!(
                    "{} bytes {what}without a line ending or a next '$', more than the \
                     {MAX_STAMPED_SENTENCE_BYTES} a sentence may have",
                    p.len
                ),
            );
            return Ok(());
        }
        if p.sentence.is_empty() {
            self.counts
                .refuse(p.at, "no '$' sentence on the line".to_string());
            return Ok(());
        }
        if p.starts_segment {
            self.segment_time = self.read_segment_prefix(&p);
        }
        let Ok(prefix_s) = self.segment_time else {
            self.counts.refuse(
                p.at,
                "glued to a sentence whose time stamp was refused".into(),
            );
            return Ok(());
        };
        let sentence = trim_end(&p.sentence);
        let address_end = sentence
            .iter()
            .position(|&b| b == b',' || b == b'*')
            .unwrap_or(sentence.len());
        let address = &sentence[1..address_end];
        let kind = kind_of(address);
        match kind {
            Kind::Garbage => {
                self.counts.refuse(
                    p.at,
                    format!(
                        "{:?} is not a sentence address",
                        String::from_utf8_lossy(address)
                    ),
                );
                return Ok(());
            }
            Kind::Skipped => {
                self.counts.skipped += 1;
                *self
                    .counts
                    .skipped_by_kind
                    .entry(String::from_utf8_lossy(address).into_owned())
                    .or_default() += 1;
                return Ok(());
            }
            Kind::Timed | Kind::Untimed => {}
        }
        let sentence = CaptureSentence {
            at: p.at,
            t_s: 0.0,
            bytes: sentence.to_vec(),
        };
        let own_time = match prefix_s {
            Some(t) => Some((t, t, self.rollover)),
            None => {
                self.time_source.get_or_insert(TimeSource::UtcField);
                match (kind, utc_field_s(&sentence.bytes)) {
                    (Kind::Timed, Some(sod)) => {
                        let mut rollover = self.rollover;
                        let valid_s = rollover.time_s(sod);
                        // Arrival: one frame time after the time of validity (the
                        // controller takes it off again).
                        let t = valid_s + sentence.bytes.len() as f64 * self.byte_s;
                        Some((t, valid_s, rollover))
                    }
                    _ => None,
                }
            }
        };
        match own_time {
            Some((t_s, valid_s, rollover)) => self.offer_timed(Timed {
                sentence: CaptureSentence { t_s, ..sentence },
                valid_s,
                rollover,
            }),
            None => {
                self.offer_untimed(sentence);
                Ok(())
            }
        }
    }

    /// The time of the segment that `p` starts: its prefix's, or none.
    fn read_segment_prefix(&mut self, p: &Piece) -> Result<Option<f64>, ()> {
        let prefix_text = String::from_utf8_lossy(&p.text);
        let prefix = match prefix_of(&prefix_text) {
            None => None,
            Some(text) => match self.read_prefix(text) {
                Ok(t) => Some(t),
                Err(reason) => {
                    self.counts.refuse(p.at, reason);
                    return Err(());
                }
            },
        };
        if prefix.is_none() && self.time_source.is_some_and(|s| s != TimeSource::UtcField) {
            self.counts
                .refuse(p.at, "no time stamp, where the lines before had one".into());
            return Err(());
        }
        Ok(prefix)
    }

    /// A prefix's time on the replay's clock; the first prefix fixes the kind.
    fn read_prefix(&mut self, p: &str) -> Result<f64, String> {
        let (source, t) = if let Ok(t) = p.parse::<f64>() {
            if !t.is_finite() {
                return Err(format!("time stamp {p:?} is not a finite number"));
            }
            (TimeSource::SecondsPrefix, t)
        } else {
            let (day, sod) = parse_iso8601(p)?;
            let first = *self.first_day.get_or_insert(day);
            (
                TimeSource::Iso8601Prefix,
                (day - first) as f64 * DAY_S + sod,
            )
        };
        match self.time_source {
            Some(s) if s != source => Err(format!(
                "time stamp {p:?} is of another kind than the first line's ({s:?})"
            )),
            _ => {
                self.time_source = Some(source);
                Ok(t)
            }
        }
    }

    /// A sentence without a time of its own: the last accepted time, once there is one.
    fn offer_untimed(&mut self, sentence: CaptureSentence) {
        if let Some(jump) = &mut self.jump {
            if jump.followers.len() < MAX_HELD_SENTENCES {
                jump.followers.push(sentence);
                return;
            }
        }
        match self.last {
            Some((t_s, _)) => self.accept(CaptureSentence { t_s, ..sentence }, None),
            None => self.counts.refuse(
                sentence.at,
                "no time yet (before the first GGA or RMC with a UTC time)".into(),
            ),
        }
    }

    /// A sentence with a time: accepted, refused as out of order, or held as a jump
    /// ahead; a jump held before it is judged by it.
    fn offer_timed(&mut self, timed: Timed) -> Result<(), LogError> {
        if let Some(jump) = self.jump.take() {
            let back_in_step = self
                .last
                .is_some_and(|(_, l)| timed.valid_s >= l && timed.valid_s - l <= super::MAX_GAP_S);
            // Judged on the clock the jump would have started.
            let after_jump = {
                let mut rollover = jump.timed.rollover;
                let valid_s = match utc_field_s(&timed.sentence.bytes) {
                    Some(sod) if self.time_source == Some(TimeSource::UtcField) => {
                        rollover.time_s(sod)
                    }
                    _ => timed.valid_s,
                };
                valid_s - jump.timed.valid_s
            };
            if !back_in_step && (0.0..=super::MAX_GAP_S).contains(&after_jump) {
                return Err(self.gap_error(&jump.timed));
            }
            self.refuse_jump(jump, "the next timed sentence is not after it");
        }
        let Some((last_t, last_valid)) = self.last else {
            self.rollover = timed.rollover;
            self.accept(timed.sentence, Some(timed.valid_s));
            return Ok(());
        };
        if timed.valid_s < last_valid {
            let what = match self.time_source {
                Some(TimeSource::UtcField) => "UTC time",
                _ => "time",
            };
            self.counts.refuse(
                timed.sentence.at,
                format!(
                    "out of order: {what} {:.3} s is {:.3} s before the previous sentence's \
                     {last_valid:.3} s",
                    timed.valid_s,
                    last_valid - timed.valid_s
                ),
            );
            return Ok(());
        }
        if timed.valid_s - last_valid > super::MAX_GAP_S {
            self.jump = Some(Jump {
                timed,
                followers: Vec::new(),
            });
            return Ok(());
        }
        self.rollover = timed.rollover;
        let t_s = timed.sentence.t_s.max(last_t);
        self.accept(
            CaptureSentence {
                t_s,
                ..timed.sentence
            },
            Some(timed.valid_s),
        );
        Ok(())
    }

    /// A jump that its next timed sentence did not follow: refused as an outlier, the
    /// sentences after it given the time before it.
    fn refuse_jump(&mut self, jump: Jump, why: &str) {
        let Jump { timed, followers } = jump;
        let last_valid = self.last.map_or(timed.valid_s, |l| l.1);
        self.counts.refuse(
            timed.sentence.at,
            format!(
                "an outlier in time: {:.3} s is {:.3} s after the previous sentence's and {why}",
                timed.valid_s,
                timed.valid_s - last_valid
            ),
        );
        for s in followers {
            self.offer_untimed(s);
        }
    }

    fn gap_error(&self, timed: &Timed) -> LogError {
        let last_valid = self.last.map_or(timed.valid_s, |l| l.1);
        LogError {
            line: timed.sentence.at.line,
            what: format!(
                "time {:.3} s is {:.3} s after the previous sentence's: gaps longer than {} s \
                 are refused (the recording stopped; split the capture here)",
                timed.valid_s,
                timed.valid_s - last_valid,
                super::MAX_GAP_S
            ),
        }
    }

    /// Hand `sentence` on; `valid_s`: the time it was valid, for a sentence with a time of
    /// its own (one without keeps the last).
    fn accept(&mut self, sentence: CaptureSentence, valid_s: Option<f64>) {
        let valid_s = valid_s.or(self.last.map(|l| l.1)).unwrap_or(sentence.t_s);
        self.last = Some((sentence.t_s, valid_s));
        self.counts.usable += 1;
        self.ready.push_back(sentence);
    }
}

impl<R: BufRead> Iterator for CaptureReader<R> {
    type Item = Result<CaptureSentence, LogError>;

    fn next(&mut self) -> Option<Self::Item> {
        if let Err(e) = self.fill() {
            self.ended = true;
            self.jump = None;
            self.ready.clear();
            return Some(Err(e));
        }
        self.ready.pop_front().map(Ok)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Read `text` to the end: the sentences, or the first error, and the counts.
    fn read_all(text: &[u8]) -> (Result<Vec<CaptureSentence>, LogError>, CaptureCounts) {
        let mut reader = CaptureReader::new(text, 19_200);
        let sentences = reader.by_ref().collect();
        (sentences, reader.counts)
    }

    fn gga(hhmmss: &str) -> String {
        // An RTK receiver's GGA: 10 decimals of minutes, the age and station: 97 bytes.
        let body = format!(
            "GPGGA,{hhmmss},3540.8720123456,N,13946.0260123456,E,4,12,0.6,40.0000,M,0.0000,M,1.2,0031"
        );
        format!(
            "${body}*{:02X}",
            controller::nmea::checksum(body.as_bytes())
        )
    }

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

    /// Lines are counted as editors count them: CRLF and LF end one, a lone CR only
    /// starts the next sentence on the same line.
    #[test]
    fn line_numbers_count_lf_and_crlf_and_a_lone_cr_starts_a_sentence() {
        let text = b"\r\n$GPGSV,1*00\r$GPGSV,2*00\n\n$GPGSV,3*00\r\n# x\r\n$GPGSV,4*00\r# y\r\n";
        let (_, counts) = read_all(text);
        assert_eq!(counts.skipped, 4);
        assert_eq!(counts.lines, 4, "lines 2, 4, 5 and 6 are not blank");
        let at: Vec<(usize, usize)> = counts
            .first_refusals
            .iter()
            .map(|r| (r.line, r.sentence))
            .collect();
        // "# x" is the fifth line as `wc -l` counts; "# y" the second sentence of the sixth.
        assert_eq!(at, [(5, 1), (6, 2)], "{:?}", counts.first_refusals);
    }

    #[test]
    fn a_byte_order_mark_is_dropped() {
        let text = format!("\u{feff}{}\r\n{}\r\n", gga("080000.00"), gga("080000.20"));
        let (sentences, counts) = read_all(text.as_bytes());
        assert_eq!(sentences.unwrap().len(), 2);
        assert_eq!(counts.refused, 0, "{:?}", counts.first_refusals);
        assert!(looks_like_capture(text.as_bytes()));
    }

    /// Glued sentences are split before the length limit: three RTK GGAs of about 100
    /// bytes on one line are three sentences, and the limit applies to each.
    #[test]
    fn glued_sentences_are_split_before_the_length_limit() {
        let line = format!(
            "{}{}{}\n",
            gga("080000.00"),
            gga("080000.10"),
            gga("080000.20")
        );
        assert!(line.len() > MAX_STAMPED_SENTENCE_BYTES);
        let (sentences, counts) = read_all(line.as_bytes());
        let sentences = sentences.unwrap();
        assert_eq!(sentences.len(), 3, "{:?}", counts.first_refusals);
        assert_eq!(
            sentences.iter().map(|s| s.at.sentence).collect::<Vec<_>>(),
            [1, 2, 3]
        );
        // One sentence of 300 bytes is still refused, and the next one read.
        let long = format!("$GPGSV,{}*00\n{}\n", "1".repeat(300), gga("080000.30"));
        let (sentences, counts) = read_all(long.as_bytes());
        assert_eq!(sentences.unwrap().len(), 1);
        assert_eq!(counts.refused, 1);
        assert!(counts.first_refusals[0]
            .reason
            .contains("more than the 256"));
    }

    /// One GGA an hour ahead is an outlier, refused alone; the capture goes on.
    #[test]
    fn an_outlier_in_time_is_refused_alone() {
        let text = [
            gga("080000.00"),
            gga("080000.20"),
            gga("090000.40"),
            "$GPVTG,30.0,T,,M,1.361,N,2.520,K,D*00".into(),
            gga("080000.60"),
            gga("080000.80"),
        ]
        .join("\n");
        let (sentences, counts) = read_all(text.as_bytes());
        let sentences = sentences.unwrap();
        assert_eq!(sentences.len(), 5, "{:?}", counts.first_refusals);
        assert_eq!(counts.refused, 1);
        let r = &counts.first_refusals[0];
        assert_eq!((r.line, r.sentence), (3, 1));
        assert!(r.reason.contains("outlier"), "{}", r.reason);
        // The VTG after it takes the time before it, and the times run on.
        assert!(sentences.windows(2).all(|w| w[0].t_s <= w[1].t_s));
        assert!(sentences[2].t_s < 28_800.3, "{:?}", sentences[2]);
        // A jump that the next sentence confirms is a gap: an error naming its line.
        let gap = [gga("080000.00"), gga("090000.00"), gga("090000.20")].join("\n");
        let (sentences, _) = read_all(gap.as_bytes());
        let e = sentences.unwrap_err();
        assert_eq!(e.line, 2);
        assert!(e.what.contains("gaps longer than 60 s"), "{e}");
    }

    /// A UTC time going backwards is refused as out of order and counted; the same
    /// epoch's RMC after its GGA is not.
    #[test]
    fn utc_going_backwards_is_refused() {
        let rmc = {
            let body = "GPRMC,080000.20,A,3540.8720,N,13946.0260,E,1.361,75.0,311226,,,R";
            format!(
                "${body}*{:02X}",
                controller::nmea::checksum(body.as_bytes())
            )
        };
        let text = [
            gga("080000.00"),
            gga("080000.20"),
            rmc,
            gga("075959.00"),
            gga("080000.40"),
        ]
        .join("\r\n");
        let (sentences, counts) = read_all(text.as_bytes());
        assert_eq!(sentences.unwrap().len(), 4);
        assert_eq!(counts.refused, 1);
        let r = &counts.first_refusals[0];
        assert_eq!(r.line, 4);
        assert!(r.reason.contains("out of order: UTC time"), "{}", r.reason);
    }

    /// A piece without a line ending is kept only up to the limit, however long it is.
    #[test]
    fn a_long_line_is_counted_not_kept() {
        let text = vec![b'x'; 1 << 20];
        let mut pieces = Pieces::new(&text[..]);
        let p = pieces.next_piece().unwrap().unwrap();
        assert_eq!(p.len, 1 << 20);
        assert_eq!(p.text.len(), MAX_STAMPED_SENTENCE_BYTES);
        assert!(pieces.next_piece().unwrap().is_none());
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
