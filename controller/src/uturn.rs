//! Passes, headland turns and the mode state machine.
//!
//! The field plan gives the passes and their row ends; the machine never turns on a timer.
//! At the end of a row the controller plans a turn into the next pass and tracks it:
//!
//! - where the pass spacing `W` is at least twice the turn radius `R`: a quarter arc, a
//!   straight of `W − 2R` and another quarter arc;
//! - where `W < 2R` (the usual case: 1.8 m passes, a machine that cannot turn that tight in
//!   wet soil): a bulb ("omega") turn of three arcs of radius `R`: away from the next pass by
//!   `α`, towards it by `π + 2α`, away again by `α`, with `cos α = (W + 2R) / 4R`.
//!
//! Every turn ends with a short lead-out straight on the new line, then the controller
//! acquires the line and starts the next row, resetting the gyro heading (paper). The line
//! counts as acquired once offset and heading error have stayed within their tolerances
//! over a hold distance along it: the reset takes the line's heading for the machine's, so
//! it must come when the machine runs along the line, not while it swings onto it.
//!
//! The turn is tracked by pure pursuit ([`pure_pursuit_steer_rad`]): the machine steers
//! onto the circle through the point a look-ahead distance further along the path. The arcs'
//! curvature jumps at their joins, which a machine whose steering turns at a finite rate
//! cannot follow exactly; looking ahead starts the change of steering before the join.
//!
//! The modes ([`Mode`]) and the events that change them ([`Event`]):
//!
//! ```text
//! WaitingForFix --first estimate--> RowFollowing(0)          [RowStarted, heading reset]
//! RowFollowing(i) --row end, i+1 < passes--> UTurn(i → i+1)  [RowEnded, TurnStarted]
//! RowFollowing(last) --row end--> Finished                   [RowEnded, Finished]
//! UTurn --path done--> Acquire(i+1)                          [TurnDone]
//! Acquire(j) --|e|, |ψ_rel| small over the hold--> RowFollowing(j) [RowStarted, heading reset]
//! Acquire(j) --row end--> as RowFollowing(j) at its row end
//! ```

use crate::estimator::wrap_angle_rad;
use crate::guidance::GuidanceLine;
use nalgebra::Vector2;
use std::f64::consts::{FRAC_PI_2, PI};

/// A piece of a planned path: a straight (`curvature_per_m == 0`) or a circular arc.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Start point, field frame, metres.
    pub start_m: Vector2<f64>,
    /// Heading at the start, radians clockwise from `+y`.
    pub start_heading_rad: f64,
    /// Signed curvature, 1/m, positive turning right.
    pub curvature_per_m: f64,
    /// Length along the path, metres.
    pub length_m: f64,
}

impl Segment {
    /// Heading after `s_m` metres.
    pub fn heading_at_rad(&self, s_m: f64) -> f64 {
        wrap_angle_rad(self.start_heading_rad + self.curvature_per_m * s_m)
    }

    /// Position after `s_m` metres (closed form of `dx/ds = sinψ`, `dy/ds = cosψ`).
    pub fn point_at_m(&self, s_m: f64) -> Vector2<f64> {
        let h0 = self.start_heading_rad;
        let k = self.curvature_per_m;
        if k == 0.0 {
            self.start_m + Vector2::new(h0.sin(), h0.cos()) * s_m
        } else {
            let h = h0 + k * s_m;
            self.start_m + Vector2::new(h0.cos() - h.cos(), h.sin() - h0.sin()) / k
        }
    }

    /// End point.
    pub fn end_m(&self) -> Vector2<f64> {
        self.point_at_m(self.length_m)
    }

    /// Distance along the segment of `p`'s foot point, continued from `s_prev_m` (so an arc
    /// of more than half a turn is followed without jumping), clamped to the segment.
    pub fn project_m(&self, p: &Vector2<f64>, s_prev_m: f64) -> f64 {
        let k = self.curvature_per_m;
        let s = if k == 0.0 {
            let h0 = self.start_heading_rad;
            (p - self.start_m).dot(&Vector2::new(h0.sin(), h0.cos()))
        } else {
            // Centre of the arc: to the right of the start for a right turn.
            let h0 = self.start_heading_rad;
            let centre = self.start_m + Vector2::new(h0.cos(), -h0.sin()) / k;
            let r = p - centre;
            if r.norm() < 1e-9 {
                return s_prev_m.clamp(0.0, self.length_m);
            }
            let h = if k > 0.0 {
                r.y.atan2(-r.x)
            } else {
                (-r.y).atan2(r.x)
            };
            let dh = wrap_angle_rad(h - self.heading_at_rad(s_prev_m));
            s_prev_m + dh / k
        };
        s.clamp(0.0, self.length_m)
    }
}

/// A planned turn: its segments in driving order.
#[derive(Debug, Clone, PartialEq)]
pub struct TurnPath {
    /// The segments.
    pub segments: Vec<Segment>,
}

impl TurnPath {
    /// Total length, metres.
    pub fn length_m(&self) -> f64 {
        self.segments.iter().map(|s| s.length_m).sum()
    }

    /// End point of the last segment.
    pub fn end_m(&self) -> Option<Vector2<f64>> {
        self.segments.last().map(Segment::end_m)
    }
}

/// Chains segments, each starting where the previous one ended.
struct PathBuilder {
    at_m: Vector2<f64>,
    heading_rad: f64,
    segments: Vec<Segment>,
}

impl PathBuilder {
    fn push(&mut self, curvature_per_m: f64, length_m: f64) {
        if length_m <= 0.0 {
            return;
        }
        let seg = Segment {
            start_m: self.at_m,
            start_heading_rad: self.heading_rad,
            curvature_per_m,
            length_m,
        };
        self.at_m = seg.end_m();
        self.heading_rad = seg.heading_at_rad(length_m);
        self.segments.push(seg);
    }
}

/// Plan the turn from the end of `from` (a point on it, `row_end_m`) into `to`, which runs
/// the opposite way `spacing_m` to the side `side_sign` (+1 right, −1 left).
pub fn plan_uturn(
    row_end_m: Vector2<f64>,
    from_heading_rad: f64,
    side_sign: f64,
    spacing_m: f64,
    radius_m: f64,
    lead_out_m: f64,
) -> TurnPath {
    let mut b = PathBuilder {
        at_m: row_end_m,
        heading_rad: from_heading_rad,
        segments: Vec::with_capacity(4),
    };
    let toward = side_sign / radius_m;
    if spacing_m >= 2.0 * radius_m {
        b.push(toward, radius_m * FRAC_PI_2);
        b.push(0.0, spacing_m - 2.0 * radius_m);
        b.push(toward, radius_m * FRAC_PI_2);
    } else {
        let alpha = ((spacing_m + 2.0 * radius_m) / (4.0 * radius_m))
            .clamp(-1.0, 1.0)
            .acos();
        b.push(-toward, radius_m * alpha);
        b.push(toward, radius_m * (PI + 2.0 * alpha));
        b.push(-toward, radius_m * alpha);
    }
    b.push(0.0, lead_out_m);
    TurnPath {
        segments: b.segments,
    }
}

/// Follows a [`TurnPath`]: which segment, how far along, and the errors to it.
#[derive(Debug, Clone, PartialEq)]
pub struct PathTracker {
    path: TurnPath,
    segment: usize,
    s_m: f64,
}

/// Where the vehicle is relative to the path being tracked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathErrors {
    /// Offset from the path, positive right, metres.
    pub offset_m: f64,
    /// Heading minus the path's heading at the foot point, radians.
    pub relative_heading_rad: f64,
    /// The path's curvature at the foot point, 1/m.
    pub curvature_per_m: f64,
}

impl PathTracker {
    /// Start at the beginning of `path`.
    pub fn new(path: TurnPath) -> Self {
        PathTracker {
            path,
            segment: 0,
            s_m: 0.0,
        }
    }

    /// The path being tracked.
    pub fn path(&self) -> &TurnPath {
        &self.path
    }

    /// Index of the current segment.
    pub fn segment_index(&self) -> usize {
        self.segment
    }

    /// True once the foot point has reached the end of the last segment.
    pub fn done(&self) -> bool {
        match self.path.segments.last() {
            None => true,
            Some(last) => {
                self.segment + 1 >= self.path.segments.len() && self.s_m >= last.length_m - 1e-6
            }
        }
    }

    /// The point `distance_m` further along the path than the current foot point. Past the
    /// end the path is continued straight along its final heading, so a pursuer never
    /// chases a target that is about to be under its wheels.
    pub fn point_ahead_m(&self, distance_m: f64) -> Option<Vector2<f64>> {
        let mut remaining = distance_m.max(0.0) + self.s_m;
        for seg in self.path.segments.iter().skip(self.segment) {
            if remaining <= seg.length_m {
                return Some(seg.point_at_m(remaining));
            }
            remaining -= seg.length_m;
        }
        let last = self.path.segments.last()?;
        let h = last.heading_at_rad(last.length_m);
        Some(last.end_m() + Vector2::new(h.sin(), h.cos()) * remaining)
    }

    /// Move the foot point with the vehicle's position and return the errors.
    pub fn update(&mut self, p: &Vector2<f64>, heading_rad: f64) -> Option<PathErrors> {
        loop {
            let seg = self.path.segments.get(self.segment)?;
            self.s_m = seg.project_m(p, self.s_m);
            let at_end = self.s_m >= seg.length_m - 1e-6;
            if at_end && self.segment + 1 < self.path.segments.len() {
                self.segment += 1;
                self.s_m = 0.0;
                continue;
            }
            let foot = seg.point_at_m(self.s_m);
            let h = seg.heading_at_rad(self.s_m);
            let line = GuidanceLine {
                origin_m: foot,
                heading_rad: h,
            };
            return Some(PathErrors {
                offset_m: line.offset_m(p),
                relative_heading_rad: line.relative_heading_rad(heading_rad),
                curvature_per_m: seg.curvature_per_m,
            });
        }
    }
}

/// Pure pursuit: the front-wheel angle that puts a rear-axle reference point with heading
/// `heading_rad` on the circle through `target_m`: `δ = atan(2·L·sin α / d)`, with `α` the
/// bearing of the target relative to the heading (positive right) and `d` its distance.
pub fn pure_pursuit_steer_rad(
    p: &Vector2<f64>,
    heading_rad: f64,
    target_m: &Vector2<f64>,
    wheelbase_m: f64,
) -> f64 {
    let d = target_m - p;
    let dist = d.norm();
    if dist < 1e-6 {
        return 0.0;
    }
    // Bearing clockwise from +y, as every heading here.
    let alpha = wrap_angle_rad(d.x.atan2(d.y) - heading_rad);
    (2.0 * wheelbase_m * alpha.sin() / dist).atan()
}

/// The passes of the field plan.
#[derive(Debug, Clone, PartialEq)]
pub struct PassPlan {
    /// The first pass.
    pub first: GuidanceLine,
    /// Row length, metres.
    pub row_length_m: f64,
    /// Distance between passes, metres.
    pub spacing_m: f64,
    /// Number of passes.
    pub passes: u32,
    /// +1 when the second pass lies right of the first, −1 when left.
    pub first_side_sign: f64,
}

impl PassPlan {
    /// Pass `i`: the first line shifted by `i` spacings, reversed on odd passes, with its
    /// origin at the row's start.
    pub fn line(&self, i: u32) -> GuidanceLine {
        let odd = i % 2 == 1;
        self.first.shifted(
            f64::from(i) * self.spacing_m * self.first_side_sign,
            if odd { self.row_length_m } else { 0.0 },
            odd,
        )
    }

    /// Side of pass `i + 1` seen from pass `i` in its direction: +1 right, −1 left.
    pub fn side_sign(&self, i: u32) -> f64 {
        if i.is_multiple_of(2) {
            self.first_side_sign
        } else {
            -self.first_side_sign
        }
    }

    /// The end point of pass `i`.
    pub fn row_end_m(&self, i: u32) -> Vector2<f64> {
        let l = self.line(i);
        l.origin_m + l.direction() * self.row_length_m
    }
}

/// The controller's operating mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Mode {
    /// No position yet: steering held straight.
    WaitingForFix,
    /// Following a row with the target-angle PID and the stationary steering angle.
    RowFollowing,
    /// Driving the planned headland turn.
    UTurn,
    /// Settling onto the new pass before the row starts.
    Acquire,
    /// The last row is done: steering held straight.
    Finished,
}

impl Mode {
    /// A short stable name for logs.
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::WaitingForFix => "waiting",
            Mode::RowFollowing => "row",
            Mode::UTurn => "uturn",
            Mode::Acquire => "acquire",
            Mode::Finished => "finished",
        }
    }

    /// The mode of a name [`Mode::as_str`] gives, for reading logs back.
    pub fn parse(name: &str) -> Option<Mode> {
        [
            Mode::WaitingForFix,
            Mode::RowFollowing,
            Mode::UTurn,
            Mode::Acquire,
            Mode::Finished,
        ]
        .into_iter()
        .find(|m| m.as_str() == name)
    }
}

/// A change of mode, for the controller to act on (heading reset, PID reset) and to log.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event {
    /// A row starts on `pass`: reset the heading to the line's.
    RowStarted {
        /// The pass.
        pass: u32,
    },
    /// The end of `pass` was reached and a turn into the next one planned.
    TurnStarted {
        /// The pass just finished.
        pass: u32,
    },
    /// The turn path is done; acquiring `pass`.
    TurnDone {
        /// The pass being acquired.
        pass: u32,
    },
    /// The last row is done.
    Finished,
}

/// Parameters of the supervisor (converted from [`crate::config::UTurnConfig`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurnParams {
    /// Turn radius, metres.
    pub radius_m: f64,
    /// Lead-out straight at the end of the turn, metres.
    pub lead_out_m: f64,
    /// Acquisition offset tolerance, metres.
    pub acquire_offset_m: f64,
    /// Acquisition heading tolerance, radians.
    pub acquire_heading_rad: f64,
    /// Travel along the line over which both tolerances must hold without a break before
    /// the row starts, metres (0: at the first aligned update).
    pub acquire_hold_m: f64,
}

/// The mode state machine over the pass plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Supervisor {
    plan: PassPlan,
    params: TurnParams,
    mode: Mode,
    pass: u32,
    tracker: Option<PathTracker>,
    /// In acquisition: where along the line the machine last became aligned.
    aligned_since_m: Option<f64>,
}

impl Supervisor {
    /// Waiting for the first fix, on pass 0.
    pub fn new(plan: PassPlan, params: TurnParams) -> Self {
        Supervisor {
            plan,
            params,
            mode: Mode::WaitingForFix,
            pass: 0,
            tracker: None,
            aligned_since_m: None,
        }
    }

    /// The current mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The pass being followed, turned into or acquired.
    pub fn pass(&self) -> u32 {
        self.pass
    }

    /// The plan.
    pub fn plan(&self) -> &PassPlan {
        &self.plan
    }

    /// The line of the current pass.
    pub fn line(&self) -> GuidanceLine {
        self.plan.line(self.pass)
    }

    /// The turn being driven, in UTurn mode.
    pub fn tracker_mut(&mut self) -> Option<&mut PathTracker> {
        self.tracker.as_mut()
    }

    /// The turn being driven, in UTurn mode.
    pub fn tracker(&self) -> Option<&PathTracker> {
        self.tracker.as_ref()
    }

    /// Advance the state machine with the estimated reference point and heading. Returns
    /// the event of a transition, if one happened.
    pub fn update(&mut self, p: &Vector2<f64>, heading_rad: f64) -> Option<Event> {
        match self.mode {
            Mode::WaitingForFix => {
                self.mode = Mode::RowFollowing;
                Some(Event::RowStarted { pass: self.pass })
            }
            Mode::RowFollowing => self.check_row_end(p),
            Mode::Acquire => {
                let line = self.line();
                if line.along_m(p) >= self.plan.row_length_m {
                    return self.check_row_end(p);
                }
                let aligned = line.offset_m(p).abs() < self.params.acquire_offset_m
                    && line.relative_heading_rad(heading_rad).abs()
                        < self.params.acquire_heading_rad;
                if !aligned {
                    self.aligned_since_m = None;
                    return None;
                }
                let along_m = line.along_m(p);
                let since_m = *self.aligned_since_m.get_or_insert(along_m);
                if along_m - since_m >= self.params.acquire_hold_m {
                    self.aligned_since_m = None;
                    self.mode = Mode::RowFollowing;
                    Some(Event::RowStarted { pass: self.pass })
                } else {
                    None
                }
            }
            Mode::UTurn => {
                let done = match self.tracker.as_mut() {
                    Some(t) => {
                        t.update(p, heading_rad);
                        t.done()
                    }
                    None => true,
                };
                if done {
                    self.tracker = None;
                    self.aligned_since_m = None;
                    self.mode = Mode::Acquire;
                    Some(Event::TurnDone { pass: self.pass })
                } else {
                    None
                }
            }
            Mode::Finished => None,
        }
    }

    fn check_row_end(&mut self, p: &Vector2<f64>) -> Option<Event> {
        let line = self.line();
        if line.along_m(p) < self.plan.row_length_m {
            return None;
        }
        let finished = self.pass;
        if finished + 1 >= self.plan.passes {
            self.mode = Mode::Finished;
            return Some(Event::Finished);
        }
        let path = plan_uturn(
            self.plan.row_end_m(finished),
            line.heading_rad,
            self.plan.side_sign(finished),
            self.plan.spacing_m,
            self.params.radius_m,
            self.params.lead_out_m,
        );
        self.tracker = Some(PathTracker::new(path));
        self.pass = finished + 1;
        self.mode = Mode::UTurn;
        Some(Event::TurnStarted { pass: finished })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mode_names_read_back() {
        for m in [
            Mode::WaitingForFix,
            Mode::RowFollowing,
            Mode::UTurn,
            Mode::Acquire,
            Mode::Finished,
        ] {
            assert_eq!(Mode::parse(m.as_str()), Some(m));
        }
        assert_eq!(Mode::parse("Row"), None);
    }

    fn plan(passes: u32) -> PassPlan {
        PassPlan {
            first: GuidanceLine {
                origin_m: Vector2::new(5.0, 5.0),
                heading_rad: 0.0,
            },
            row_length_m: 10.0,
            spacing_m: 1.8,
            passes,
            first_side_sign: 1.0,
        }
    }

    fn params() -> TurnParams {
        TurnParams {
            radius_m: 2.5,
            lead_out_m: 1.0,
            acquire_offset_m: 0.05,
            acquire_heading_rad: 3f64.to_radians(),
            acquire_hold_m: 0.0,
        }
    }

    /// Drive a path exactly: end pose and continuity of every joint.
    fn check_path(path: &TurnPath, end: Vector2<f64>, end_heading: f64) {
        for w in path.segments.windows(2) {
            assert!((w[0].end_m() - w[1].start_m).norm() < 1e-12);
            let h = w[0].heading_at_rad(w[0].length_m);
            assert!(wrap_angle_rad(h - w[1].start_heading_rad).abs() < 1e-12);
        }
        let last = path.segments.last().unwrap();
        assert!(
            (last.end_m() - end).norm() < 1e-9,
            "{:?} vs {end:?}",
            last.end_m()
        );
        assert!(wrap_angle_rad(last.heading_at_rad(last.length_m) - end_heading).abs() < 1e-9);
    }

    #[test]
    fn bulb_turn_ends_on_the_next_pass() {
        // W = 1.8 < 2R = 5: bulb turn, 10 m lead-out excluded to check the join point.
        let path = plan_uturn(Vector2::new(5.0, 15.0), 0.0, 1.0, 1.8, 2.5, 0.0);
        assert_eq!(path.segments.len(), 3);
        check_path(&path, Vector2::new(6.8, 15.0), PI);
        let alpha = ((1.8f64 + 5.0) / 10.0).acos();
        assert!((path.length_m() - 2.5 * (PI + 4.0 * alpha)).abs() < 1e-12);
        // The bulb first swings away from the next pass (left, x < 5).
        let first_end = path.segments[0].end_m();
        assert!(first_end.x < 5.0);
        // Left turns mirror right turns.
        let left = plan_uturn(Vector2::new(5.0, 15.0), 0.0, -1.0, 1.8, 2.5, 1.0);
        check_path(&left, Vector2::new(3.2, 14.0), PI);
    }

    #[test]
    fn wide_passes_get_arcs_and_a_straight() {
        let path = plan_uturn(Vector2::zeros(), FRAC_PI_2, 1.0, 6.0, 2.0, 0.0);
        assert_eq!(path.segments.len(), 3);
        assert_eq!(path.segments[1].curvature_per_m, 0.0);
        // Heading east, next pass to the right = south (−y).
        check_path(&path, Vector2::new(0.0, -6.0), -FRAC_PI_2);
    }

    #[test]
    fn arc_projection_follows_more_than_half_a_turn() {
        let path = plan_uturn(Vector2::zeros(), 0.0, 1.0, 1.8, 2.5, 0.0);
        let big = path.segments[1];
        let mut s = 0.0;
        for k in 1..=100 {
            let s_true = big.length_m * f64::from(k) / 100.0;
            let p = big.point_at_m(s_true);
            s = big.project_m(&p, s);
            assert!((s - s_true).abs() < 1e-9, "at {s_true}: {s}");
        }
    }

    #[test]
    fn tracker_reports_offset_to_the_right() {
        let path = plan_uturn(Vector2::zeros(), 0.0, 1.0, 6.0, 2.0, 0.0);
        let mut t = PathTracker::new(path);
        // Start of a right quarter arc, 10 cm right of it, heading along it.
        let e = t.update(&Vector2::new(0.1, 0.0), 0.0).unwrap();
        assert!((e.offset_m - 0.1).abs() < 1e-3);
        assert!(e.curvature_per_m > 0.0);
        assert!(!t.done());
        let end = t.path().end_m().unwrap();
        t.update(&end, PI);
        assert!(t.done());
    }

    #[test]
    fn pure_pursuit_closed_forms() {
        // A target straight ahead: no steering.
        let p = Vector2::new(1.0, 1.0);
        assert_eq!(
            pure_pursuit_steer_rad(&p, 0.0, &Vector2::new(1.0, 3.0), 1.2),
            0.0
        );
        // A target on the circle of radius R through p, tangent to the heading: the
        // kinematic steering angle atan(L/R). Heading north, right turn, centre at (R, 0).
        let r = 2.5;
        let phi: f64 = 0.6;
        let target = Vector2::new(r - r * phi.cos(), r * phi.sin());
        let delta = pure_pursuit_steer_rad(&Vector2::zeros(), 0.0, &target, 1.2);
        assert!((delta - (1.2f64 / r).atan()).abs() < 1e-12);
        // Mirror: a target to the left steers left by as much.
        let mirrored = Vector2::new(-target.x, target.y);
        let left = pure_pursuit_steer_rad(&Vector2::zeros(), 0.0, &mirrored, 1.2);
        assert!((left + delta).abs() < 1e-12);
    }

    #[test]
    fn point_ahead_walks_across_segments() {
        let path = plan_uturn(Vector2::zeros(), 0.0, 1.0, 6.0, 2.0, 1.0);
        let t = PathTracker::new(path.clone());
        let first = path.segments[0];
        let ahead = t.point_ahead_m(first.length_m + 0.5).unwrap();
        assert!((ahead - path.segments[1].point_at_m(0.5)).norm() < 1e-12);
        // Past the end: straight on along the final heading (south here).
        let beyond = t.point_ahead_m(path.length_m() + 2.0).unwrap();
        assert!((beyond - (path.end_m().unwrap() + Vector2::new(0.0, -2.0))).norm() < 1e-9);
    }

    #[test]
    fn passes_alternate_and_shift() {
        let p = plan(3);
        let l1 = p.line(1);
        assert!((l1.origin_m - Vector2::new(6.8, 15.0)).norm() < 1e-12);
        assert!((l1.heading_rad.abs() - PI).abs() < 1e-12);
        assert!((p.row_end_m(1) - Vector2::new(6.8, 5.0)).norm() < 1e-9);
        let l2 = p.line(2);
        assert!((l2.origin_m - Vector2::new(8.6, 5.0)).norm() < 1e-12);
        // From pass 1 (southbound), pass 2 is to the left (east of a southbound line).
        assert_eq!(p.side_sign(1), -1.0);
        assert!(l1.offset_m(&l2.origin_m) < 0.0);
    }

    /// Drive the planned turn exactly, point by point; return the events seen.
    fn drive_turn(s: &mut Supervisor) -> Vec<Event> {
        let path = s.tracker().unwrap().path().clone();
        let mut events = vec![];
        for seg in &path.segments {
            for k in 1..=50 {
                let d = seg.length_m * f64::from(k) / 50.0;
                if let Some(e) = s.update(&seg.point_at_m(d), seg.heading_at_rad(d)) {
                    events.push(e);
                }
            }
        }
        events
    }

    #[test]
    fn every_transition() {
        let mut s = Supervisor::new(plan(2), params());
        assert_eq!(s.mode(), Mode::WaitingForFix);
        let start = Vector2::new(5.0, 5.0);
        assert_eq!(s.update(&start, 0.0), Some(Event::RowStarted { pass: 0 }));
        assert_eq!(s.mode(), Mode::RowFollowing);
        assert_eq!(s.update(&Vector2::new(5.0, 14.9), 0.0), None);
        assert_eq!(
            s.update(&Vector2::new(5.0, 15.0), 0.0),
            Some(Event::TurnStarted { pass: 0 })
        );
        assert_eq!((s.mode(), s.pass()), (Mode::UTurn, 1));
        assert_eq!(drive_turn(&mut s), vec![Event::TurnDone { pass: 1 }]);
        assert_eq!(s.mode(), Mode::Acquire);
        // Off the line: still acquiring; then on it with the right heading: row starts.
        assert_eq!(s.update(&Vector2::new(6.9, 13.0), PI), None);
        assert_eq!(s.update(&Vector2::new(6.8, 13.0), PI - 0.1), None);
        assert_eq!(
            s.update(&Vector2::new(6.81, 12.9), PI),
            Some(Event::RowStarted { pass: 1 })
        );
        assert_eq!(s.mode(), Mode::RowFollowing);
        // The last row's end finishes.
        assert_eq!(s.update(&Vector2::new(6.8, 5.0), PI), Some(Event::Finished));
        assert_eq!(s.mode(), Mode::Finished);
        assert_eq!(s.update(&Vector2::new(6.8, 0.0), PI), None);
    }

    #[test]
    fn the_row_starts_only_after_the_hold_distance_aligned() {
        let mut s = Supervisor::new(
            plan(2),
            TurnParams {
                acquire_hold_m: 2.0,
                ..params()
            },
        );
        s.update(&Vector2::new(5.0, 5.0), 0.0);
        s.update(&Vector2::new(5.0, 15.0), 0.0);
        drive_turn(&mut s);
        assert_eq!(s.mode(), Mode::Acquire);
        // Pass 1 runs south along x = 6.8 from y = 15: along = 15 − y.
        let at = |y: f64| Vector2::new(6.8, y);
        assert_eq!(s.update(&at(13.0), PI), None, "aligned from 2 m along");
        assert_eq!(s.update(&at(11.5), PI), None, "1.5 m of the 2 m");
        // A break (10 cm off) restarts the hold.
        assert_eq!(s.update(&Vector2::new(6.9, 11.2), PI), None);
        assert_eq!(
            s.update(&at(11.0), PI),
            None,
            "aligned again from 4 m along"
        );
        assert_eq!(s.update(&at(9.1), PI), None, "1.9 m");
        assert_eq!(s.mode(), Mode::Acquire);
        assert_eq!(s.update(&at(9.0), PI), Some(Event::RowStarted { pass: 1 }));
        assert_eq!(s.mode(), Mode::RowFollowing);
    }

    #[test]
    fn acquisition_that_never_settles_still_ends_the_row() {
        let mut s = Supervisor::new(plan(3), params());
        s.update(&Vector2::new(5.0, 5.0), 0.0);
        s.update(&Vector2::new(5.0, 15.0), 0.0);
        drive_turn(&mut s);
        assert_eq!(s.mode(), Mode::Acquire);
        // Never aligned, but the row end of pass 1 comes: the next turn starts.
        assert_eq!(
            s.update(&Vector2::new(7.5, 5.0), PI + 0.3),
            Some(Event::TurnStarted { pass: 1 })
        );
        assert_eq!((s.mode(), s.pass()), (Mode::UTurn, 2));
    }
}
