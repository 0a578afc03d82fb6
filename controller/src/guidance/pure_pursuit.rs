//! Pure pursuit on the row (`guidance.law = "pure_pursuit"`): the rear axle is steered onto
//! the arc through a goal point on the line, `l_d` from the rear axle, with the
//! rear-axle bicycle model's `δ = atan(2 L sin α / l_d)` (Coulter 1992), `α` the goal's
//! bearing from the course.
//!
//! - **Look-ahead**: `l_d = lookahead_m + lookahead_per_speed_s · |v|`, longer at speed so
//!   that the arc's curvature, and so the lateral acceleration, stays bounded.
//! - **Goal point**: where the circle of radius `l_d` round the rear axle meets the line
//!   ahead; a rear axle farther than `l_d` from the line aims at its foot point (`α` near
//!   ±90°, and `l_d` in the formula: the lock for the default geometry, towards the
//!   line).
//! - **On a circle**: with the rear axle on a circle of radius `R` and the goal on it, the
//!   law gives `atan(L / R)`, the steady-state steer of that circle (tested).
//! - **At acquisition**: the same law, from the turn's end to the line.
//! - **In a U-turn**: not called (the turn's own pure pursuit on its path steers).
//! - **At zero speed**: `l_d = lookahead_m > 0`, so the demand stays finite.

use super::{Geometry, GuidanceLaw, LawInput, LawOutput};
use crate::estimator::wrap_angle_rad;

/// Pure pursuit's front-wheel angle for a goal at bearing `alpha_rad` from the course
/// (positive right) on the circle of radius `lookahead_m` round the rear axle:
/// `atan(2 L sin α / l_d)`, unclamped.
pub fn pure_pursuit_rad(alpha_rad: f64, wheelbase_m: f64, lookahead_m: f64) -> f64 {
    (2.0 * wheelbase_m * alpha_rad.sin() / lookahead_m).atan()
}

/// Pure pursuit's parameters (`guidance.pure_pursuit`). The defaults were chosen on the
/// `paper-row-0.3/0.7/1.2` rows (an assumption, not a measurement of the machine).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields, default)
)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct PurePursuitConfig {
    /// Look-ahead distance at standstill, metres: shorter tracks tighter and oscillates
    /// sooner.
    pub lookahead_m: f64,
    /// Look-ahead added per m/s of ground speed, seconds.
    pub lookahead_per_speed_s: f64,
}

impl Default for PurePursuitConfig {
    fn default() -> Self {
        PurePursuitConfig {
            lookahead_m: 1.0,
            lookahead_per_speed_s: 0.3,
        }
    }
}

/// The law (stateless between ticks).
#[derive(Debug, Clone)]
pub struct PurePursuit {
    cfg: PurePursuitConfig,
    geometry: Geometry,
}

impl PurePursuit {
    /// The law with its parameters and the machine's geometry.
    pub fn new(cfg: PurePursuitConfig, geometry: Geometry) -> Self {
        PurePursuit { cfg, geometry }
    }

    /// The look-ahead distance at `speed_mps`, metres.
    pub fn lookahead_m(&self, speed_mps: f64) -> f64 {
        self.cfg.lookahead_m + self.cfg.lookahead_per_speed_s * speed_mps.abs()
    }
}

impl GuidanceLaw for PurePursuit {
    fn at_speed(&mut self, _speed_mps: f64, _dt_s: f64) {}

    fn steer(&mut self, input: &LawInput) -> LawOutput {
        let line = input.line;
        let g = self.geometry;
        let rear = input.position_m - input.heading_direction() * g.ahead_of_rear_axle_m;
        let e_rear = line.offset_m(&rear);
        let ld = self.lookahead_m(input.speed_mps);
        let ahead = if e_rear.abs() < ld {
            (ld * ld - e_rear * e_rear).sqrt()
        } else {
            0.0
        };
        let goal = line.origin_m + line.direction() * (line.along_m(&rear) + ahead);
        let to_goal = goal - rear;
        // Bearing clockwise from +y, as every heading here, relative to the course.
        let alpha =
            wrap_angle_rad(to_goal.x.atan2(to_goal.y) - (input.heading_rad + input.crab_rad));
        let steer = pure_pursuit_rad(alpha, g.wheelbase_m, ld);
        LawOutput::steering(steer, input, &g)
    }

    fn reset(&mut self) {}
}

#[cfg(test)]
mod tests {
    use super::super::testing::{geometry, input};
    use super::*;
    use nalgebra::Vector2;

    fn law() -> PurePursuit {
        PurePursuit::new(PurePursuitConfig::default(), geometry())
    }

    /// Parallel to the line at offset `e`: the goal is `√(l_d² − e²)` ahead on the line,
    /// `sin α = −e / l_d`, so `δ = atan(−2 L e / l_d²)`.
    #[test]
    fn parallel_to_the_line_closed_form() {
        let mut pp = law();
        for (e, v) in [(0.05, 0.7), (-0.2, 0.3), (0.5, 1.2)] {
            let ld = pp.lookahead_m(v);
            let want = (-2.0 * 1.1 * e / (ld * ld)).atan();
            let got = pp.steer(&input(e, 0.0, v)).steer_rad;
            assert!((got - want).abs() < 1e-12, "{e} {v}: {got} {want}");
        }
        // Heading along the line, on it: straight.
        assert_eq!(pp.steer(&input(0.0, 0.0, 0.7)).steer_rad, 0.0);
    }

    /// The rear axle on a circle of radius R, heading along it, the goal on it `l_d` away:
    /// the chord's bearing is `asin(l_d / 2R)`, and pure pursuit gives exactly the circle's
    /// steady-state steer `atan(L / R)` (mirrored on a left-hand circle).
    #[test]
    fn on_a_circle_the_steady_state_steer() {
        let l: f64 = 1.1;
        for (r, ld) in [(5.0f64, 1.5f64), (2.5, 2.2), (20.0, 3.0)] {
            // Centre at (R, 0), rear axle at the origin heading north: a right-hand circle.
            let phi = 2.0 * (ld / (2.0 * r)).asin();
            let goal = Vector2::new(r - r * phi.cos(), r * phi.sin());
            assert!((goal.norm() - ld).abs() < 1e-12);
            let alpha = goal.x.atan2(goal.y);
            let d = pure_pursuit_rad(alpha, l, ld);
            assert!((d - (l / r).atan()).abs() < 1e-12, "R {r}: {d}");
            // The turn's pure pursuit (`uturn`) is the same law.
            let turn = crate::uturn::pure_pursuit_steer_rad(&Vector2::zeros(), 0.0, &goal, l);
            assert!((turn - d).abs() < 1e-12);
            let m = pure_pursuit_rad(-alpha, l, ld);
            assert!((m + d).abs() < 1e-15, "R {r}: {m}");
        }
    }

    #[test]
    fn a_machine_beyond_the_lookahead_turns_to_the_lock_towards_the_line() {
        let mut pp = law();
        let s = pp.steer(&input(4.0, 0.0, 0.3)).steer_rad;
        assert_eq!(s, -40f64.to_radians());
        // Just inside the look-ahead the goal is near the foot point: near the lock too.
        let ld = pp.lookahead_m(0.3);
        let s = pp.steer(&input(ld * 0.999, 0.0, 0.3)).steer_rad;
        assert_eq!(s, -40f64.to_radians());
        let s = pp.steer(&input(-4.0, 0.0, 0.3)).steer_rad;
        assert_eq!(s, 40f64.to_radians());
    }

    /// The tracked point ahead of the rear axle: the law measures from the rear axle, so a
    /// machine parallel to the line at offset e steers as at the rear axle's offset (the
    /// same, parallel), and a crab angle turns the course the law steers.
    #[test]
    fn the_rear_axle_and_the_course_are_what_it_steers() {
        let g = Geometry {
            ahead_of_rear_axle_m: 0.5,
            ..geometry()
        };
        let mut pp = PurePursuit::new(PurePursuitConfig::default(), g);
        let mut base = PurePursuit::new(PurePursuitConfig::default(), geometry());
        let a = pp.steer(&input(0.1, 0.0, 0.7)).steer_rad;
        let b = base.steer(&input(0.1, 0.0, 0.7)).steer_rad;
        assert!((a - b).abs() < 1e-12);
        let mut crabbing = input(0.0, -0.02, 0.7);
        crabbing.crab_rad = 0.02;
        assert!(
            base.steer(&crabbing).steer_rad.abs() < 1e-12,
            "the course is along the line"
        );
    }
}
