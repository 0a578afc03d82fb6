//! The controller over a raw capture, in a field frame taken from the user's own line, and
//! the cross-track error of the receiver's fixes against that line.
//!
//! # The line and the field frame
//! - [`LineSpec::AbLine`]: two points A and B in latitude and longitude (as AgOpenGPS
//!   users define an AB line). The field frame's origin is A, its `x` axis runs A→B, and the
//!   plan is one pass from A to B (heading 90° in the field frame).
//! - [`LineSpec::FirstFixHeading`]: A is the capture's first fix, the line runs at the
//!   given heading (degrees clockwise from north), as long as the capture's furthest fix
//!   along it (at least 1 m).
//! - [`LineSpec::FieldPlan`]: a field plan (the controller's `field` configuration) as
//!   written for a scenario.
//! - Without one, the configuration's own field plan.
//!
//! Whichever line, a capture is refused before the replay when its first fix is more than
//! [`MAX_FRAME_DISTANCE_M`] from the field frame's origin (a capture from elsewhere would
//! come out at millions of metres), or when half its fixes lie more than
//! [`MAX_MEDIAN_PASS_DISTANCE_M`] from every pass (the default plan lies in Korea, and the
//! bundled capture, recorded 80 m from it, gave an XTE RMS of 77 m): the message names the
//! line and the option to give or check.
//!
//! The heights of A and B are the first fix's ellipsoidal height (altitude plus geoid
//! separation), so the frame's plane passes through the antenna.
//!
//! # The metrics
//! `xte_gps`: the signed distance of each fix (GGA with a position and a quality other
//! than 0) from the nearest pass of the plan, positive right of the direction of travel,
//! counted where the fix lies between the pass's start and end. `est_offset`: the
//! controller's own offset at its ticks while it follows a row.

use super::attitude::TimedAttitude;
use super::capture::{CaptureCounts, CaptureReader, CaptureSentence, Refusal, TimeSource};
use super::LogError;
use controller::config::{ControllerConfig, FieldConfig, LatLonDeg};
use controller::controller::Status;
use controller::geodesy::{EnuFrame, FieldFrame, Llh};
use controller::nmea::{FixQuality, Sentence};
use controller::uturn::{Mode, PassPlan};
use controller::Controller;
use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};
use std::io::BufRead;

use crate::world::metrics::{Accumulator, OffsetStat};

/// The farthest a first fix may lie from the field frame's origin, m: a field is at most
/// a few kilometres across.
pub const MAX_FRAME_DISTANCE_M: f64 = 10_000.0;

/// Controller ticks per second of a replay (the machine's 5 Hz).
pub const TICK_PERIOD_S: f64 = 0.2;

/// The guidance line a replay measures against.
#[derive(Debug, Clone, PartialEq)]
pub enum LineSpec {
    /// Two points, `[lat_deg, lon_deg]`, A then B.
    AbLine {
        /// Point A, `[lat_deg, lon_deg]`.
        a: [f64; 2],
        /// Point B, `[lat_deg, lon_deg]`.
        b: [f64; 2],
    },
    /// The first fix and a heading, degrees clockwise from north.
    FirstFixHeading {
        /// The line's heading, degrees clockwise from north.
        heading_deg: f64,
    },
    /// A field plan.
    FieldPlan(FieldConfig),
}

/// Where the line came from, for the summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LineSummary {
    /// `ab_line`, `first_fix_heading`, `field_plan` or `config`.
    pub from: String,
    /// The first pass's start, `[lat_deg, lon_deg]`.
    pub a: [f64; 2],
    /// The first pass's end, `[lat_deg, lon_deg]`.
    pub b: [f64; 2],
    /// Length of a pass, m.
    pub length_m: f64,
    /// Passes in the plan.
    pub passes: u32,
}

/// The counts of a capture's replay.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplayCounts {
    /// Lines that were not blank.
    pub lines: u64,
    /// Sentences the controller read (GGA, VTG, RMC it accepted).
    pub read: u64,
    /// Sentences skipped: proprietary or of a type the controller does not read.
    pub skipped: u64,
    /// Lines and sentences refused: by the reader (no sentence, a bad time stamp, too
    /// long) and by the controller (a bad checksum, a malformed field, too long).
    pub refused: u64,
    /// GGA fixes with a position.
    pub fixes: u64,
    /// Attitude samples given to the controller.
    pub attitude_samples: u64,
    /// Attitude samples the controller refused.
    pub attitude_refused: u64,
    /// Controller ticks.
    pub ticks: u64,
    /// The reader's counts in detail: skipped by kind, the first refusals.
    pub capture: CaptureCounts,
}

/// The metrics of a replay.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ReplayMetrics {
    /// The fixes' cross-track error against the line.
    pub xte_gps: OffsetStat,
    /// The controller's offset at its ticks while following a row.
    pub est_offset: OffsetStat,
}

/// What a capture's replay gives, as `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplaySummary {
    /// The capture (its file name, set by the caller).
    pub capture: String,
    /// Where the times came from.
    pub time_source: Option<TimeSource>,
    /// The line measured against.
    pub line: LineSummary,
    /// From the first to the last sentence, s.
    pub duration_s: f64,
    /// Distance between successive fixes, summed, m.
    pub distance_m: f64,
    /// What was read, skipped and refused.
    pub counts: ReplayCounts,
    /// The metrics.
    pub metrics: ReplayMetrics,
}

/// One controller tick of a replay, with the last fix in the field frame.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayTick {
    /// The controller's status.
    pub status: Status,
    /// The last fix, field frame, m.
    pub gps_xy_m: Option<[f64; 2]>,
    /// Its cross-track error against the nearest pass, m (`None` off the passes).
    pub xte_m: Option<f64>,
}

/// A replay that could not be set up: a bad line, a frame far from the data, a
/// configuration the controller refuses, a capture with nothing to replay.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct CaptureReplayError(pub String);

/// How many of the sentences the controller cannot read a refusal to replay names.
const UNREADABLE_NAMED: usize = 3;

/// What a first reading of a capture finds: the reader's counts, the first fix, the span
/// of times, whether the controller can read any of it, and an even sample of the fixes to
/// judge the line by. A capture is read twice, so that this is known before the replay
/// starts or writes anything, and neither reading holds the capture in memory.
#[derive(Debug, Clone)]
pub struct CaptureSurvey {
    /// The reader's counts (the replay adds the controller's refusals).
    pub counts: CaptureCounts,
    /// Where the times came from.
    pub time_source: Option<TimeSource>,
    /// With ISO-8601 prefixes: the first day, the zero of the clock (for the attitude CSV).
    pub first_day: Option<i64>,
    first_fix: Option<LatLonDeg>,
    /// The first and the last sentence's time, s.
    span_s: Option<(f64, f64)>,
    /// Sentences the controller can read.
    readable: u64,
    /// Those it cannot: how many, and the first few.
    unreadable: u64,
    first_unreadable: Vec<Refusal>,
    /// With [`LineSpec::FirstFixHeading`]: the furthest fix along the heading from the
    /// first fix, m (at least 1).
    furthest_m: f64,
    fixes: FixSample,
}

/// An even sample of the fixes, at most [`FIX_SAMPLE_MAX`]: every `every`-th, `every`
/// doubling (and every other one kept) when the sample is full.
#[derive(Debug, Clone, Default)]
struct FixSample {
    every: u64,
    seen: u64,
    fixes: Vec<Llh>,
}

/// The most fixes `FixSample` keeps.
pub const FIX_SAMPLE_MAX: usize = 4096;

/// The farthest the capture's median fix may lie from every pass of the line, m: a
/// machine on its line is within centimetres of it, and a fix between two passes or in a
/// headland within a few metres of one; a line or a field plan from elsewhere (the
/// configuration's default field, a mistyped point) leaves the fixes tens of metres to
/// thousands of kilometres from it.
pub const MAX_MEDIAN_PASS_DISTANCE_M: f64 = 10.0;

impl FixSample {
    fn push(&mut self, fix: Llh) {
        self.every = self.every.max(1);
        if self.seen.is_multiple_of(self.every) {
            if self.fixes.len() == FIX_SAMPLE_MAX {
                let mut i = 0;
                self.fixes.retain(|_| {
                    i += 1;
                    i % 2 == 1
                });
                self.every *= 2;
            }
            if self.seen.is_multiple_of(self.every) {
                self.fixes.push(fix);
            }
        }
        self.seen += 1;
    }
}

/// The first reading of a capture (see [`CaptureSurvey`]); errors for a gap in its times
/// or a read error, naming the line.
pub fn survey<R: BufRead>(
    mut reader: CaptureReader<R>,
    line: Option<&LineSpec>,
) -> Result<CaptureSurvey, LogError> {
    let heading = match line {
        Some(LineSpec::FirstFixHeading { heading_deg }) => Some(Vector2::new(
            heading_deg.to_radians().sin(),
            heading_deg.to_radians().cos(),
        )),
        _ => None,
    };
    let mut survey = CaptureSurvey {
        counts: CaptureCounts::default(),
        time_source: None,
        first_day: None,
        first_fix: None,
        span_s: None,
        readable: 0,
        unreadable: 0,
        first_unreadable: Vec::new(),
        furthest_m: 1.0,
        fixes: FixSample::default(),
    };
    let mut first_enu: Option<EnuFrame> = None;
    for sentence in reader.by_ref() {
        let s = sentence?;
        survey.span_s = Some(survey.span_s.map_or((s.t_s, s.t_s), |(a, _)| (a, s.t_s)));
        let parsed = match controller::nmea::parse(&s.bytes) {
            Ok(parsed) => parsed,
            Err(e) => {
                survey.unreadable += 1;
                if survey.first_unreadable.len() < UNREADABLE_NAMED {
                    survey.first_unreadable.push(Refusal {
                        line: s.at.line,
                        sentence: s.at.sentence,
                        reason: format!("controller: {e}"),
                    });
                }
                continue;
            }
        };
        survey.readable += 1;
        let Some((lat, lon, h)) = fix_of_parsed(&parsed) else {
            continue;
        };
        let llh = Llh::from_deg(lat, lon, h);
        if survey.first_fix.is_none() {
            let first = LatLonDeg {
                lat_deg: lat,
                lon_deg: lon,
                height_m: h,
            };
            survey.first_fix = Some(first);
            first_enu = heading.and_then(|_| EnuFrame::try_new(first.to_llh()).ok());
        }
        if let (Some(enu), Some(dir)) = (&first_enu, heading) {
            let p = enu.enu_from_llh(&llh);
            survey.furthest_m = survey.furthest_m.max(p.x * dir.x + p.y * dir.y);
        }
        survey.fixes.push(llh);
    }
    survey.counts = reader.counts;
    survey.time_source = reader.time_source;
    survey.first_day = reader.first_day;
    Ok(survey)
}

/// A GGA's position with its ellipsoidal height, when it has one and a fix.
fn fix_of(bytes: &[u8]) -> Option<(f64, f64, f64)> {
    fix_of_parsed(&controller::nmea::parse(bytes).ok()?)
}

fn fix_of_parsed(sentence: &Sentence) -> Option<(f64, f64, f64)> {
    match sentence {
        Sentence::Gga(g) if g.quality != FixQuality::Invalid => {
            let h = g.altitude_m.unwrap_or(0.0) + g.geoid_separation_m.unwrap_or(0.0);
            Some((g.lat_deg?, g.lon_deg?, h))
        }
        _ => None,
    }
}

fn check_lat_lon(what: &str, p: [f64; 2]) -> Result<(), CaptureReplayError> {
    if !(p[0].is_finite() && p[0].abs() <= 90.0 && p[1].is_finite() && p[1].abs() <= 180.0) {
        return Err(CaptureReplayError(format!(
            "{what} = {},{}: latitude must be within ±90° and longitude within ±180°",
            p[0], p[1]
        )));
    }
    Ok(())
}

/// The largest heading accepted, degrees either way from north.
pub const MAX_HEADING_DEG: f64 = 360.0;

impl LineSpec {
    /// Refuse a line that names no place or direction: a latitude or longitude out of
    /// range, a heading that is not a finite angle within ±[`MAX_HEADING_DEG`].
    pub fn check(&self) -> Result<(), CaptureReplayError> {
        match self {
            LineSpec::AbLine { a, b } => {
                check_lat_lon("--ab-line A", *a)?;
                check_lat_lon("--ab-line B", *b)
            }
            LineSpec::FirstFixHeading { heading_deg } => {
                if !(heading_deg.is_finite() && heading_deg.abs() <= MAX_HEADING_DEG) {
                    return Err(CaptureReplayError(format!(
                        "--heading = {heading_deg:?}: must be a finite angle in degrees \
                         clockwise from north, from -{MAX_HEADING_DEG} to {MAX_HEADING_DEG}"
                    )));
                }
                Ok(())
            }
            LineSpec::FieldPlan(_) => Ok(()),
        }
    }
}

/// The one-pass field plan of the line from `a` to `b` (heights: `height_m`).
fn ab_plan(a: [f64; 2], b: [f64; 2], height_m: f64) -> Result<FieldConfig, CaptureReplayError> {
    let sw = LatLonDeg {
        lat_deg: a[0],
        lon_deg: a[1],
        height_m,
    };
    let se = LatLonDeg {
        lat_deg: b[0],
        lon_deg: b[1],
        height_m,
    };
    let enu =
        EnuFrame::try_new(sw.to_llh()).map_err(|e| CaptureReplayError(format!("point A: {e}")))?;
    let ab = enu.enu_from_llh(&se.to_llh());
    let length_m = ab.x.hypot(ab.y);
    if !(1.0..=MAX_FRAME_DISTANCE_M).contains(&length_m) {
        return Err(CaptureReplayError(format!(
            "the AB line is {length_m:.3} m long: it must be 1 m to {MAX_FRAME_DISTANCE_M} m"
        )));
    }
    // The frame's y axis: 10 m to the left of A→B.
    let left = Vector3::new(-ab.y, ab.x, 0.0) * (10.0 / length_m);
    let nw = enu.llh_from_enu(&left);
    Ok(FieldConfig {
        sw,
        se,
        nw: LatLonDeg {
            lat_deg: nw.lat_deg(),
            lon_deg: nw.lon_deg(),
            height_m,
        },
        first_line_x_m: 0.0,
        first_line_y_m: 0.0,
        first_line_heading_deg: 90.0,
        row_length_m: length_m,
        passes: 1,
        ..FieldConfig::default()
    })
}

/// The field plan of `spec` for this capture, and where it came from.
fn field_plan(
    spec: Option<&LineSpec>,
    cfg: &ControllerConfig,
    survey: &CaptureSurvey,
) -> Result<(FieldConfig, &'static str), CaptureReplayError> {
    if let Some(spec) = spec {
        spec.check()?;
    }
    let first = survey.first_fix;
    let height_m = first.map_or(0.0, |f| f.height_m);
    match spec {
        Some(LineSpec::AbLine { a, b }) => Ok((ab_plan(*a, *b, height_m)?, "ab_line")),
        Some(LineSpec::FirstFixHeading { heading_deg }) => {
            let first = first.ok_or_else(|| {
                CaptureReplayError("the capture has no GGA fix to start the line at".into())
            })?;
            let enu = EnuFrame::try_new(first.to_llh())
                .map_err(|e| CaptureReplayError(format!("the first fix: {e}")))?;
            let dir = Vector2::new(
                heading_deg.to_radians().sin(),
                heading_deg.to_radians().cos(),
            );
            if survey.furthest_m <= 1.0 {
                return Err(CaptureReplayError(format!(
                    "no fix lies more than 1 m ahead of the first along --heading = \
                     {heading_deg:?}: check --heading (degrees clockwise from north)"
                )));
            }
            let furthest_m = survey.furthest_m.min(MAX_FRAME_DISTANCE_M);
            let end = enu.llh_from_enu(&(Vector3::new(dir.x, dir.y, 0.0) * furthest_m));
            Ok((
                ab_plan(
                    [first.lat_deg, first.lon_deg],
                    [end.lat_deg(), end.lon_deg()],
                    height_m,
                )?,
                "first_fix_heading",
            ))
        }
        Some(LineSpec::FieldPlan(f)) => Ok((f.clone(), "field_plan")),
        None => Ok((cfg.field.clone(), "config")),
    }
}

/// What to do about a line far from the fixes, by where it came from.
fn line_advice(from: &str, field: &FieldConfig) -> String {
    match from {
        "ab_line" => "check the points given with --ab-line (A then B, each latitude then \
                      longitude, degrees)"
            .into(),
        "first_fix_heading" => "check --heading (degrees clockwise from north)".into(),
        "field_plan" => "check the plan given with --field".into(),
        _ => format!(
            "the configuration's field plan (field.sw = {:.7}, {:.7}) is not where the capture \
             was recorded: give the line with --ab-line LAT,LON,LAT,LON, --heading DEG or \
             --field FILE",
            field.sw.lat_deg, field.sw.lon_deg
        ),
    }
}

/// The line as `from` names it in a message.
fn line_named(from: &str) -> &'static str {
    match from {
        "ab_line" => "the line given with --ab-line",
        "first_fix_heading" => "the line given with --heading",
        "field_plan" => "the field plan given with --field",
        _ => "the configuration's field plan",
    }
}

/// The distance of `p` from the nearest pass of `plan`, its start and end included, m.
fn pass_distance_m(plan: &controller::uturn::PassPlan, p: &Vector2<f64>) -> f64 {
    (0..plan.passes)
        .map(|i| {
            let l = plan.line(i);
            let along_m = l.along_m(p);
            let beyond_m = (-along_m).max(along_m - plan.row_length_m).max(0.0);
            beyond_m.hypot(l.offset_m(p))
        })
        .fold(f64::INFINITY, f64::min)
}

/// The distance between two points along the Earth's surface (a sphere of the mean
/// radius, 6,371 km: the field frame's plane distorts distances of thousands of
/// kilometres), m.
fn great_circle_m(a: LatLonDeg, b: LatLonDeg) -> f64 {
    const MEAN_EARTH_RADIUS_M: f64 = 6_371_008.8;
    let (lat_a, lat_b) = (a.lat_deg.to_radians(), b.lat_deg.to_radians());
    let half_dlat = (lat_b - lat_a) / 2.0;
    let half_dlon = (b.lon_deg - a.lon_deg).to_radians() / 2.0;
    let h = half_dlat.sin().powi(2) + lat_a.cos() * lat_b.cos() * half_dlon.sin().powi(2);
    2.0 * MEAN_EARTH_RADIUS_M * h.sqrt().min(1.0).asin()
}

/// A replay set up: the configuration with the line's field plan, and where the line came
/// from.
#[derive(Debug, Clone)]
pub struct ReplayPlan {
    /// The configuration, with the field plan used.
    pub config: ControllerConfig,
    from: &'static str,
}

/// Nothing the controller can read: how many were refused, and the first refusals.
fn nothing_to_replay(survey: &CaptureSurvey) -> CaptureReplayError {
    let c = &survey.counts;
    let first: Vec<String> = c
        .first_refusals
        .iter()
        .chain(&survey.first_unreadable)
        .take(UNREADABLE_NAMED)
        .map(ToString::to_string)
        .collect();
    CaptureReplayError(format!(
        "nothing to replay: no GGA, VTG or RMC sentence could be read ({} lines, {} skipped, \
         {} refused: {} by the reader, {} by the controller){}",
        c.lines,
        c.skipped,
        c.refused + survey.unreadable,
        c.refused,
        survey.unreadable,
        if first.is_empty() {
            String::new()
        } else {
            format!("; the first: {}", first.join("; "))
        }
    ))
}

/// The configuration for replaying the surveyed capture against `line`: refused when the
/// controller can read none of it, when its first fix is more than
/// [`MAX_FRAME_DISTANCE_M`] from the field frame's origin, or when its median fix is more
/// than [`MAX_MEDIAN_PASS_DISTANCE_M`] from every pass (each message says which option
/// to give or check).
pub fn plan(
    cfg: &ControllerConfig,
    line: Option<&LineSpec>,
    survey: &CaptureSurvey,
) -> Result<ReplayPlan, CaptureReplayError> {
    if survey.readable == 0 {
        return Err(nothing_to_replay(survey));
    }
    let (field, from) = field_plan(line, cfg, survey)?;
    let mut cfg = cfg.clone();
    cfg.field = field;
    cfg.validate()
        .map_err(|e| CaptureReplayError(format!("the field plan of the line: {e}")))?;
    let frame: FieldFrame = cfg
        .field
        .frame()
        .map_err(|e| CaptureReplayError(e.to_string()))?;
    if let Some(f) = survey.first_fix {
        let p = frame.field_from_llh(&f.to_llh());
        if p.x.hypot(p.y) > MAX_FRAME_DISTANCE_M {
            return Err(CaptureReplayError(format!(
                "{} starts {:.1} km from the capture's first fix ({:.7}, {:.7}): {}",
                line_named(from),
                great_circle_m(cfg.field.sw, f) / 1000.0,
                f.lat_deg,
                f.lon_deg,
                line_advice(from, &cfg.field)
            )));
        }
    }
    let plan = cfg.field.pass_plan();
    let mut distances_m: Vec<f64> = survey
        .fixes
        .fixes
        .iter()
        .map(|llh| {
            let p = frame.field_from_llh(llh);
            pass_distance_m(&plan, &Vector2::new(p.x, p.y))
        })
        .collect();
    distances_m.sort_by(f64::total_cmp);
    if let Some(&median_m) = distances_m.get(distances_m.len() / 2) {
        if median_m > MAX_MEDIAN_PASS_DISTANCE_M {
            return Err(CaptureReplayError(format!(
                "the capture's fixes lie far from {}: half of them more than {median_m:.1} m \
                 from every pass (at most {MAX_MEDIAN_PASS_DISTANCE_M} m is taken for fixes \
                 of a drive along it); {}",
                line_named(from),
                line_advice(from, &cfg.field)
            )));
        }
    }
    Ok(ReplayPlan { config: cfg, from })
}

/// The signed cross-track error of a point against the nearest pass of `plan`, where the
/// point lies between that pass's start and end.
fn xte_m(plan: &PassPlan, p: &Vector2<f64>) -> Option<f64> {
    (0..plan.passes)
        .map(|i| plan.line(i))
        .filter(|l| (0.0..=plan.row_length_m).contains(&l.along_m(p)))
        .map(|l| l.offset_m(p))
        .min_by(|a, b| a.abs().total_cmp(&b.abs()))
}

/// Replay the capture's `sentences` (its second reading, after [`survey`] and [`plan`])
/// and `attitude` (on the capture's clock) through a controller of `plan`, ticking at 5 Hz
/// from the first input; each tick goes to `on_tick` as it is made (an error there stops
/// the replay), so no tick is kept here.
pub fn replay_capture(
    plan: &ReplayPlan,
    survey: &CaptureSurvey,
    sentences: impl Iterator<Item = Result<CaptureSentence, LogError>>,
    attitude: &[TimedAttitude],
    on_tick: &mut dyn FnMut(&ReplayTick) -> Result<(), String>,
) -> Result<ReplaySummary, CaptureReplayError> {
    let cfg = &plan.config;
    let frame: FieldFrame = cfg
        .field
        .frame()
        .map_err(|e| CaptureReplayError(e.to_string()))?;
    let passes = cfg.field.pass_plan();
    let mut ctl = Controller::new(cfg.clone()).map_err(|e| CaptureReplayError(e.to_string()))?;
    let mut counts = ReplayCounts::before_reading(&survey.counts);
    let mut est = Accumulator::default();
    let Some((t0, t_end)) = replay_span_s(survey, attitude) else {
        return Err(nothing_to_replay(survey));
    };
    let mut sentences = sentences.peekable();
    let mut ai = 0usize;
    let mut track = GpsTrack::default();
    let mut k = 1u64;
    loop {
        let tick_t = t0 + k as f64 * TICK_PERIOD_S;
        // Inputs at or before the tick, in time order (sentences first at a tie).
        loop {
            if let Some(Err(e)) = sentences.peek() {
                return Err(CaptureReplayError(e.to_string()));
            }
            let a = attitude.get(ai).filter(|a| a.t_s <= tick_t);
            let due = |r: &Result<CaptureSentence, LogError>| {
                r.as_ref()
                    .is_ok_and(|s| s.t_s <= tick_t && a.is_none_or(|a| s.t_s <= a.t_s))
            };
            if let Some(Ok(s)) = sentences.next_if(due) {
                match ctl.on_nmea(s.t_s, &s.bytes) {
                    Ok(()) => {
                        counts.read += 1;
                        if let Some((lat, lon, h)) = fix_of(&s.bytes) {
                            counts.fixes += 1;
                            let p = frame.field_from_llh(&Llh::from_deg(lat, lon, h));
                            track.push(&passes, Vector2::new(p.x, p.y));
                        }
                    }
                    Err(e) => {
                        counts.refused += 1;
                        counts.capture.refuse(s.at, format!("controller: {e}"));
                    }
                }
            } else if let Some(a) = a {
                ai += 1;
                counts.attitude_samples += 1;
                if ctl.on_attitude(a.t_s, a.sample).is_err() {
                    counts.attitude_refused += 1;
                }
            } else {
                break;
            }
        }
        if let Ok(status) = ctl.tick(tick_t) {
            counts.ticks += 1;
            if status.mode == Mode::RowFollowing {
                if let Some(o) = status.offset_m {
                    est.push(o);
                }
            }
            on_tick(&ReplayTick {
                status,
                gps_xy_m: track.last_fix.map(|f| f.0),
                xte_m: track.last_fix.and_then(|f| f.1),
            })
            .map_err(CaptureReplayError)?;
        }
        if tick_t >= t_end {
            break;
        }
        k += 1;
    }
    Ok(ReplaySummary {
        capture: String::new(),
        time_source: survey.time_source,
        line: line_summary(plan, &passes, &frame),
        duration_s: t_end - t0,
        distance_m: track.distance_m,
        counts,
        metrics: ReplayMetrics {
            xte_gps: track.xte.stat(),
            est_offset: est.stat(),
        },
    })
}

/// The replay's time span, seconds: from the first to the last input, sentence or
/// attitude sample; `None` with neither.
fn replay_span_s(survey: &CaptureSurvey, attitude: &[TimedAttitude]) -> Option<(f64, f64)> {
    let first_t = [survey.span_s.map(|s| s.0), attitude.first().map(|a| a.t_s)]
        .into_iter()
        .flatten()
        .reduce(f64::min);
    let last_t = [survey.span_s.map(|s| s.1), attitude.last().map(|a| a.t_s)]
        .into_iter()
        .flatten()
        .reduce(f64::max);
    first_t.zip(last_t)
}

/// The fixes' track in the field frame, as the second reading meets them: the distance
/// along it, the XTE of each fix against the line, the last fix with its XTE.
#[derive(Default)]
struct GpsTrack {
    xte: Accumulator,
    last_fix: Option<([f64; 2], Option<f64>)>,
    distance_m: f64,
}

impl GpsTrack {
    /// Adds the fix at `xy` (field frame, metres).
    fn push(&mut self, passes: &PassPlan, xy: Vector2<f64>) {
        if let Some((q, _)) = self.last_fix {
            self.distance_m += (xy.x - q[0]).hypot(xy.y - q[1]);
        }
        let e = xte_m(passes, &xy);
        if let Some(e) = e {
            self.xte.push(e);
        }
        self.last_fix = Some(([xy.x, xy.y], e));
    }
}

/// The guidance line of the replay, its ends in degrees, and where it came from.
fn line_summary(plan: &ReplayPlan, passes: &PassPlan, frame: &FieldFrame) -> LineSummary {
    let (a, b) = (passes.line(0).origin_m, passes.row_end_m(0));
    let to_ll = |v: Vector2<f64>| {
        let llh = frame.llh_from_field(&Vector3::new(v.x, v.y, 0.0));
        [llh.lat_deg(), llh.lon_deg()]
    };
    LineSummary {
        from: plan.from.to_string(),
        a: to_ll(a),
        b: to_ll(b),
        length_m: passes.row_length_m,
        passes: passes.passes,
    }
}

impl ReplayCounts {
    /// The counts before the second reading: the survey's lines, skipped and refused
    /// sentences, nothing read yet.
    fn before_reading(capture: &CaptureCounts) -> Self {
        ReplayCounts {
            lines: capture.lines,
            read: 0,
            skipped: capture.skipped,
            refused: capture.refused,
            fixes: 0,
            attitude_samples: 0,
            attitude_refused: 0,
            ticks: 0,
            capture: capture.clone(),
        }
    }
}

/// The CSV header of [`tick_csv_row`]: the replay log's columns, the fix's and the
/// potentiometer's steering angle (empty without one).
pub fn ticks_csv_header() -> String {
    format!(
        "{},gps_x_m,gps_y_m,xte_m,steer_measured_rad",
        super::STATUS_CSV_HEADER
    )
}

/// One tick as a CSV row with its newline.
pub fn tick_csv_row(t: &ReplayTick) -> String {
    let row = super::status_csv_row(&t.status);
    let o = |v: Option<f64>| v.map_or_else(String::new, |v| format!("{v:.6}"));
    format!(
        "{},{},{},{},{}\n",
        row.trim_end(),
        o(t.gps_xy_m.map(|p| p[0])),
        o(t.gps_xy_m.map(|p| p[1])),
        o(t.xte_m),
        o(t.status.steer_measured_rad)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ab_frame_puts_a_at_the_origin_and_b_on_x() {
        let (a, b) = ([48.1, 11.5], [48.1009, 11.5002]);
        let f = ab_plan(a, b, 500.0).unwrap();
        let frame = f.frame().unwrap();
        let pb = frame.field_from_llh(&Llh::from_deg(b[0], b[1], 500.0));
        assert!((pb.x - f.row_length_m).abs() < 1e-6, "{pb:?}");
        assert!(pb.y.abs() < 1e-6, "{pb:?}");
        // A point 1 m to the right of A→B has XTE +1 m.
        let right = f.pass_plan().line(0).right_normal();
        let p = Vector2::new(10.0, 0.0) + right;
        assert!((xte_m(&f.pass_plan(), &p).unwrap() - 1.0).abs() < 1e-9);
        assert!(ab_plan(a, a, 0.0).is_err(), "A = B");
    }

    #[test]
    fn great_circle_distances() {
        let at = |lat_deg, lon_deg| LatLonDeg {
            lat_deg,
            lon_deg,
            height_m: 0.0,
        };
        // A quarter of a meridian, and Tokyo to Cape Town (14,700 km by any atlas).
        let quarter = great_circle_m(at(0.0, 10.0), at(90.0, 10.0));
        assert!((quarter - 6_371_008.8 * std::f64::consts::FRAC_PI_2).abs() < 1e-6);
        let d = great_circle_m(at(35.6812, 139.7671), at(-33.9, 18.4));
        assert!((14_600e3..14_800e3).contains(&d), "{d}");
    }

    #[test]
    fn an_even_sample_of_the_fixes() {
        let mut sample = FixSample::default();
        for i in 0..3 * FIX_SAMPLE_MAX {
            sample.push(Llh::from_deg(i as f64 * 1e-6, 0.0, 0.0));
        }
        assert!(sample.fixes.len() <= FIX_SAMPLE_MAX);
        assert!(
            sample.fixes.len() > FIX_SAMPLE_MAX / 2,
            "{}",
            sample.fixes.len()
        );
        // Evenly spaced: every fourth of the 3 × 4096.
        assert_eq!(sample.every, 4);
        let lat = |i: usize| sample.fixes[i].lat_deg();
        assert!((lat(1) - lat(0) - 4e-6).abs() < 1e-12);
    }
}
