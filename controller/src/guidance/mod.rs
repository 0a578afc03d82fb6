//! Row following: the straight guidance lines and the laws that steer along them, selected
//! by `guidance.law` ([`LawKind`]) and run through one interface, [`GuidanceLaw`].
//!
//! Signs (see the crate docs): the offset `e` is positive to the right of the line, the
//! steering angle `δ` is positive to the right, a heading relative to the line is positive
//! when the machine points right of it. Every law steers a machine right of its line to
//! the left.
//!
//! The laws:
//! - [`target_angle`]: the paper's target-angle PID with the stationary steering angle
//!   beyond `offset_limit_m` (the default);
//! - [`pure_pursuit`]: the rear axle on the arc through a point a look-ahead distance
//!   away on the line;
//! - [`stanley`]: the front axle's cross-track error and the course error;
//! - [`lqr`]: a linear-quadratic regulator on the linearised lateral kinematics, its gains
//!   solved in the crate from the wheelbase, the speed and the weights.
//!
//! What every law shares: in a U-turn none of them steers (the turn's own pure pursuit on
//! the planned path does, [`crate::uturn::pure_pursuit_steer_rad`]); at acquisition each
//! steers with its row law (the target-angle PID without its stationary angle, as the
//! paper's); [`GuidanceLaw::reset`] is called at every row start, turn start and turn end.
//! No law allocates in a tick.

pub mod lqr;
pub mod pure_pursuit;
pub mod stanley;
pub mod target_angle;

pub use target_angle::{
    angle_error_rad, stationary_steer_rad, target_angle_rad, IntegralInput, Pid, PidGains,
    PidTerms, StationaryIntegral, TargetAnglePid,
};

use crate::config::GuidanceConfig;
use crate::estimator::wrap_angle_rad;
use nalgebra::Vector2;

/// A straight guidance line in the field frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuidanceLine {
    /// A point on the line (the start of the pass), field frame, metres.
    pub origin_m: Vector2<f64>,
    /// Direction of travel, radians clockwise from `+y`.
    pub heading_rad: f64,
}

impl GuidanceLine {
    /// Unit vector along the direction of travel.
    pub fn direction(&self) -> Vector2<f64> {
        let (s, c) = self.heading_rad.sin_cos();
        Vector2::new(s, c)
    }

    /// Unit vector pointing to the right of the direction of travel.
    pub fn right_normal(&self) -> Vector2<f64> {
        let (s, c) = self.heading_rad.sin_cos();
        Vector2::new(c, -s)
    }

    /// Signed offset of `p` from the line, positive to the right, metres.
    pub fn offset_m(&self, p: &Vector2<f64>) -> f64 {
        (p - self.origin_m).dot(&self.right_normal())
    }

    /// Distance of `p`'s foot point along the line from its origin, metres.
    pub fn along_m(&self, p: &Vector2<f64>) -> f64 {
        (p - self.origin_m).dot(&self.direction())
    }

    /// The target point: on the line, `lt_m` ahead of `p`'s foot point.
    pub fn target_point_m(&self, p: &Vector2<f64>, lt_m: f64) -> Vector2<f64> {
        self.origin_m + self.direction() * (self.along_m(p) + lt_m)
    }

    /// Heading relative to the line, wrapped to (−π, π].
    pub fn relative_heading_rad(&self, heading_rad: f64) -> f64 {
        wrap_angle_rad(heading_rad - self.heading_rad)
    }

    /// The same line shifted sideways by `right_m` (to the right when positive) and turned
    /// round when `reversed`; `along_m` moves its origin along the original direction.
    pub fn shifted(&self, right_m: f64, along_m: f64, reversed: bool) -> GuidanceLine {
        GuidanceLine {
            origin_m: self.origin_m + self.right_normal() * right_m + self.direction() * along_m,
            heading_rad: if reversed {
                wrap_angle_rad(self.heading_rad + std::f64::consts::PI)
            } else {
                self.heading_rad
            },
        }
    }
}

/// Which law follows the rows (`guidance.law`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
pub enum LawKind {
    /// The paper's target-angle PID with the stationary steering angle ([`target_angle`]).
    #[default]
    TargetAnglePid,
    /// Pure pursuit of a point on the line ([`pure_pursuit`]).
    PurePursuit,
    /// Stanley: front-axle cross-track error plus course error ([`stanley`]).
    Stanley,
    /// LQR on the linearised lateral kinematics with the actuator's lag ([`lqr`]).
    Lqr,
}

/// One parameter of a law's default search space: a path in the controller's
/// configuration (`guidance.stanley.cross_track_gain_per_s`) and its bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchParam {
    /// Dotted path in the controller configuration.
    pub path: &'static str,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

const fn param(path: &'static str, lo: f64, hi: f64) -> SearchParam {
    SearchParam { path, lo, hi }
}

impl LawKind {
    /// Every law, in the order the docs list them.
    pub const ALL: [LawKind; 4] = [
        LawKind::TargetAnglePid,
        LawKind::PurePursuit,
        LawKind::Stanley,
        LawKind::Lqr,
    ];

    /// The name in a configuration file.
    pub fn as_str(self) -> &'static str {
        match self {
            LawKind::TargetAnglePid => "target_angle_pid",
            LawKind::PurePursuit => "pure_pursuit",
            LawKind::Stanley => "stanley",
            LawKind::Lqr => "lqr",
        }
    }

    /// The parameters `paddysim tune` searches for this law when a tune file names none,
    /// each inside the range its validation accepts. The target-angle PID's are the
    /// built-in tune file's (L_T, Kp, Ki, Kd, stationary angle).
    pub fn search_space(self) -> &'static [SearchParam] {
        match self {
            LawKind::TargetAnglePid => &TARGET_ANGLE_SPACE,
            LawKind::PurePursuit => &PURE_PURSUIT_SPACE,
            LawKind::Stanley => &STANLEY_SPACE,
            LawKind::Lqr => &LQR_SPACE,
        }
    }
}

const TARGET_ANGLE_SPACE: [SearchParam; 5] = [
    param("guidance.lt_m", 0.4, 1.6),
    param("guidance.kp", 0.0, 2.0),
    param("guidance.ki", 0.0, 0.5),
    param("guidance.kd", 0.0, 2.0),
    param("guidance.stationary_angle_deg", 5.0, 15.0),
];
const PURE_PURSUIT_SPACE: [SearchParam; 2] = [
    param("guidance.pure_pursuit.lookahead_m", 0.5, 4.0),
    param("guidance.pure_pursuit.lookahead_per_speed_s", 0.0, 3.0),
];
const STANLEY_SPACE: [SearchParam; 2] = [
    param("guidance.stanley.cross_track_gain_per_s", 0.1, 3.0),
    param("guidance.stanley.softening_speed_mps", 0.05, 2.0),
];
const LQR_SPACE: [SearchParam; 5] = [
    param("guidance.lqr.offset_scale_m", 0.01, 0.5),
    param("guidance.lqr.heading_scale_deg", 0.5, 20.0),
    param("guidance.lqr.steer_scale_deg", 1.0, 40.0),
    param("guidance.lqr.command_scale_deg", 1.0, 40.0),
    param("guidance.lqr.actuator_time_constant_s", 0.05, 1.0),
];

/// What a law must know of the machine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geometry {
    /// Front axle to rear axle, metres.
    pub wheelbase_m: f64,
    /// How far the estimated (tracked) point lies ahead of the rear axle, metres (the
    /// estimator's `gps_ahead_of_rear_axle_m`).
    pub ahead_of_rear_axle_m: f64,
    /// The largest front-wheel angle either way, radians.
    pub max_steer_rad: f64,
}

/// What a law is given at a tick: the line, the estimate, the wheel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawInput {
    /// The line being followed or acquired.
    pub line: GuidanceLine,
    /// The estimated (tracked) point, field frame, metres.
    pub position_m: Vector2<f64>,
    /// Estimated heading, radians clockwise from `+y`.
    pub heading_rad: f64,
    /// Estimated crab angle (course minus heading), radians; 0 with the paper's model.
    pub crab_rad: f64,
    /// Estimated ground speed, m/s (its magnitude is used).
    pub speed_mps: f64,
    /// The front wheel's angle: the potentiometer's, else the last target, radians.
    pub steer_rad: f64,
    /// Following the row (`true`) or acquiring it after a turn (`false`).
    pub row_following: bool,
    /// Time since the last tick, seconds (0 at the first).
    pub dt_s: f64,
}

impl LawInput {
    /// Unit vector along the estimated heading.
    pub fn heading_direction(&self) -> Vector2<f64> {
        let (s, c) = self.heading_rad.sin_cos();
        Vector2::new(s, c)
    }

    /// The course (heading plus crab) relative to the line, wrapped to (−π, π]: the
    /// direction the machine moves in, which the geometric laws and the LQR steer, so that
    /// a machine crabbing down a cross slope holds its course along the line.
    pub fn relative_course_rad(&self) -> f64 {
        self.line
            .relative_heading_rad(self.heading_rad + self.crab_rad)
    }
}

/// What a law found at a tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LawOutput {
    /// The front-wheel angle asked for, radians, within the machine's limits.
    pub steer_rad: f64,
    /// Offset of the estimated point from the line, metres.
    pub offset_m: f64,
    /// Heading relative to the line, radians.
    pub relative_heading_rad: f64,
    /// The target angle `θ` (target-angle PID only).
    pub target_angle_rad: Option<f64>,
    /// The PID's terms (zero unless the target-angle PID ran).
    pub pid: PidTerms,
    /// The stationary steering angle replaced the PID (target-angle PID only).
    pub stationary_active: bool,
}

impl LawOutput {
    /// What a law without the PID's terms returns: its demand clamped to the machine's
    /// limit, with the estimated point's offset and heading for the status. A non-finite
    /// demand (a degenerate design or geometry) steers straight rather than hand NaN to
    /// the servo.
    pub fn steering(steer_rad: f64, input: &LawInput, g: &Geometry) -> LawOutput {
        LawOutput {
            steer_rad: if steer_rad.is_finite() {
                steer_rad.clamp(-g.max_steer_rad, g.max_steer_rad)
            } else {
                0.0
            },
            offset_m: input.line.offset_m(&input.position_m),
            relative_heading_rad: input.line.relative_heading_rad(input.heading_rad),
            ..LawOutput::default()
        }
    }
}

/// A row-following law. It is given the estimate at each tick of row following and
/// acquisition and returns the front-wheel demand; the controller clamps it and hands it
/// to the servo.
pub trait GuidanceLaw {
    /// Called at every tick that has an estimate, in every mode, before any steering: a
    /// law with speed-dependent gains updates them (the PID's schedule, the LQR's design).
    fn at_speed(&mut self, speed_mps: f64, dt_s: f64);

    /// The steering demand while following or acquiring a row.
    fn steer(&mut self, input: &LawInput) -> LawOutput;

    /// Forget what the law carried from the last row or turn (a row start, a turn start,
    /// a turn end).
    fn reset(&mut self);
}

/// The configured law: one of the four, dispatched without allocation.
#[derive(Debug, Clone)]
pub enum RowLaw {
    /// See [`target_angle`].
    TargetAnglePid(TargetAnglePid),
    /// See [`pure_pursuit`].
    PurePursuit(pure_pursuit::PurePursuit),
    /// See [`stanley`].
    Stanley(stanley::Stanley),
    /// See [`lqr`].
    Lqr(lqr::Lqr),
}

impl RowLaw {
    /// The law `cfg.law` with its parameters (a validated configuration).
    pub fn new(cfg: &GuidanceConfig, geometry: Geometry) -> Self {
        match cfg.law {
            LawKind::TargetAnglePid => RowLaw::TargetAnglePid(TargetAnglePid::new(cfg, geometry)),
            LawKind::PurePursuit => {
                RowLaw::PurePursuit(pure_pursuit::PurePursuit::new(cfg.pure_pursuit, geometry))
            }
            LawKind::Stanley => RowLaw::Stanley(stanley::Stanley::new(cfg.stanley, geometry)),
            LawKind::Lqr => RowLaw::Lqr(lqr::Lqr::new(cfg.lqr, geometry)),
        }
    }

    /// Which law this is.
    pub fn kind(&self) -> LawKind {
        match self {
            RowLaw::TargetAnglePid(_) => LawKind::TargetAnglePid,
            RowLaw::PurePursuit(_) => LawKind::PurePursuit,
            RowLaw::Stanley(_) => LawKind::Stanley,
            RowLaw::Lqr(_) => LawKind::Lqr,
        }
    }

    /// The PID gains in use, for the target-angle PID.
    pub fn pid_gains(&self) -> Option<PidGains> {
        match self {
            RowLaw::TargetAnglePid(law) => Some(law.pid_gains()),
            _ => None,
        }
    }

    fn law(&mut self) -> &mut dyn GuidanceLaw {
        match self {
            RowLaw::TargetAnglePid(law) => law,
            RowLaw::PurePursuit(law) => law,
            RowLaw::Stanley(law) => law,
            RowLaw::Lqr(law) => law,
        }
    }
}

impl GuidanceLaw for RowLaw {
    fn at_speed(&mut self, speed_mps: f64, dt_s: f64) {
        self.law().at_speed(speed_mps, dt_s);
    }

    fn steer(&mut self, input: &LawInput) -> LawOutput {
        self.law().steer(input)
    }

    fn reset(&mut self) {
        self.law().reset();
    }
}

/// Test helpers shared by the laws' tests: a machine on a line.
#[cfg(test)]
pub(crate) mod testing {
    use super::*;

    /// The PZ60's geometry as the defaults have it, tracking the rear axle.
    pub fn geometry() -> Geometry {
        Geometry {
            wheelbase_m: 1.1,
            ahead_of_rear_axle_m: 0.0,
            max_steer_rad: 40f64.to_radians(),
        }
    }

    /// A northbound line through the origin and a machine `offset_m` right of it,
    /// `heading_rad` right of north, at `speed_mps`, following the row.
    pub fn input(offset_m: f64, heading_rad: f64, speed_mps: f64) -> LawInput {
        LawInput {
            line: GuidanceLine {
                origin_m: Vector2::zeros(),
                heading_rad: 0.0,
            },
            position_m: Vector2::new(offset_m, 10.0),
            heading_rad,
            crab_rad: 0.0,
            speed_mps,
            steer_rad: 0.0,
            row_following: true,
            dt_s: 0.2,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn line_geometry_north_and_east() {
        let north = GuidanceLine {
            origin_m: Vector2::new(5.0, 5.0),
            heading_rad: 0.0,
        };
        let p = Vector2::new(5.3, 12.0);
        assert!(
            (north.offset_m(&p) - 0.3).abs() < 1e-12,
            "east of a northbound line is right"
        );
        assert!((north.along_m(&p) - 7.0).abs() < 1e-12);
        let t = north.target_point_m(&p, 1.1);
        assert!((t - Vector2::new(5.0, 13.1)).norm() < 1e-12);
        let east = GuidanceLine {
            origin_m: Vector2::zeros(),
            heading_rad: FRAC_PI_2,
        };
        assert!((east.offset_m(&Vector2::new(3.0, -0.2)) - 0.2).abs() < 1e-12);
        let back = north.shifted(1.8, 50.0, true);
        assert!((back.origin_m - Vector2::new(6.8, 55.0)).norm() < 1e-12);
        assert!((back.heading_rad.abs() - std::f64::consts::PI).abs() < 1e-12);
        // Seen from the reversed line, the original is on its right.
        assert!((back.offset_m(&Vector2::new(5.0, 30.0)) - 1.8).abs() < 1e-12);
    }

    #[test]
    fn law_names_round_trip_through_serde() {
        for kind in LawKind::ALL {
            let text = serde_json::to_string(&kind).unwrap();
            assert_eq!(text, format!("\"{}\"", kind.as_str()));
            assert_eq!(serde_json::from_str::<LawKind>(&text).unwrap(), kind);
        }
        assert_eq!(LawKind::default(), LawKind::TargetAnglePid);
    }

    /// Every law, at the line with no error, asks for a straight wheel; a mirrored error
    /// gives the mirrored steer, and a machine right of the line steers left.
    #[test]
    fn every_law_is_straight_on_the_line_and_mirrors_its_errors() {
        for kind in LawKind::ALL {
            let cfg = GuidanceConfig {
                law: kind,
                ..GuidanceConfig::default()
            };
            let mut law = RowLaw::new(&cfg, testing::geometry());
            assert_eq!(law.kind(), kind);
            law.at_speed(0.7, 0.2);
            let zero = law.steer(&testing::input(0.0, 0.0, 0.7)).steer_rad;
            assert!(zero.abs() < 1e-12, "{kind:?}: {zero}");
            for (e, psi) in [(0.03, 0.0), (0.0, 0.02), (0.02, -0.01), (0.2, 0.05)] {
                law.reset();
                let right = law.steer(&testing::input(e, psi, 0.7)).steer_rad;
                law.reset();
                let left = law.steer(&testing::input(-e, -psi, 0.7)).steer_rad;
                assert!(
                    (right + left).abs() < 1e-12,
                    "{kind:?} {e} {psi}: {right} {left}"
                );
            }
            law.reset();
            let s = law.steer(&testing::input(0.04, 0.0, 0.7)).steer_rad;
            assert!(s < 0.0, "{kind:?}: right of the line steers {s}");
        }
    }

    /// Every law stays within the wheel's limits far off the line, and at zero speed gives
    /// a finite demand.
    #[test]
    fn every_law_saturates_at_the_lock_and_survives_zero_speed() {
        let g = testing::geometry();
        for kind in LawKind::ALL {
            let cfg = GuidanceConfig {
                law: kind,
                ..GuidanceConfig::default()
            };
            let mut law = RowLaw::new(&cfg, g);
            for v in [0.0, 0.7, 2.0] {
                law.at_speed(v, 0.2);
                for (e, psi) in [(5.0, 0.0), (-5.0, 0.0), (0.0, 1.2), (0.3, -3.0), (0.0, 0.0)] {
                    let s = law.steer(&testing::input(e, psi, v)).steer_rad;
                    assert!(
                        s.is_finite() && s.abs() <= g.max_steer_rad + 1e-12,
                        "{kind:?} v {v} e {e} psi {psi}: {s}"
                    );
                }
            }
        }
    }
}
