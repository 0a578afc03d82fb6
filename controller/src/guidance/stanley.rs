//! Stanley on the row (`guidance.law = "stanley"`, Hoffmann et al. 2007): the front wheels
//! are turned along the line by the course error and towards it by the front axle's
//! cross-track error, `δ = ψ_e + atan(k e_f / (|v| + v_soft))`, with `ψ_e` the line's
//! direction minus the course (heading plus crab) and `e_f` the front axle's offset
//! (positive right, hence the minus signs in this crate's convention:
//! `δ = −ψ_rel − atan(k e_f / (|v| + v_soft))`).
//!
//! - **On a circle**: with the front axle on a circle of radius `R` and no cross-track
//!   error, the course term alone is `asin(L / R)`, the steady-state steer of a rear axle
//!   on the concentric circle of radius `√(R² − L²)` (tested).
//! - **At acquisition**: the same law, from the turn's end to the line.
//! - **In a U-turn**: not called (the turn's own pure pursuit on its path steers).
//! - **At zero speed**: `v_soft > 0` keeps the gain finite (`atan(k e / v_soft)`).

use super::{Geometry, GuidanceLaw, LawInput, LawOutput};

/// Stanley's parameters (`guidance.stanley`). The defaults were chosen on the
/// `paper-row-0.3/0.7/1.2` rows (an assumption, not a measurement of the machine).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields, default)
)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct StanleyConfig {
    /// Cross-track gain `k`, 1/s: the offset closes at about `k` per second once the wheel
    /// follows; higher oscillates against the steering servo's lag.
    pub cross_track_gain_per_s: f64,
    /// Softening speed `v_soft` added to the ground speed, m/s: bounds the gain at low
    /// speed.
    pub softening_speed_mps: f64,
}

impl Default for StanleyConfig {
    fn default() -> Self {
        StanleyConfig {
            cross_track_gain_per_s: 1.2,
            softening_speed_mps: 0.3,
        }
    }
}

/// Stanley's front-wheel angle from the course error relative to the path (`ψ_rel`,
/// positive when the course points right of it), the front axle's cross-track error
/// (positive right) and the ground speed, unclamped.
pub fn stanley_steer_rad(
    relative_course_rad: f64,
    cross_track_m: f64,
    speed_mps: f64,
    cfg: &StanleyConfig,
) -> f64 {
    let k = cfg.cross_track_gain_per_s;
    -relative_course_rad - (k * cross_track_m / (speed_mps.abs() + cfg.softening_speed_mps)).atan()
}

/// The law (stateless between ticks).
#[derive(Debug, Clone)]
pub struct Stanley {
    cfg: StanleyConfig,
    geometry: Geometry,
}

impl Stanley {
    /// The law with its parameters and the machine's geometry.
    pub fn new(cfg: StanleyConfig, geometry: Geometry) -> Self {
        Stanley { cfg, geometry }
    }
}

impl GuidanceLaw for Stanley {
    fn at_speed(&mut self, _speed_mps: f64, _dt_s: f64) {}

    fn steer(&mut self, input: &LawInput) -> LawOutput {
        let line = input.line;
        let g = self.geometry;
        let front =
            input.position_m + input.heading_direction() * (g.wheelbase_m - g.ahead_of_rear_axle_m);
        let steer = stanley_steer_rad(
            input.relative_course_rad(),
            line.offset_m(&front),
            input.speed_mps,
            &self.cfg,
        );
        LawOutput::steering(steer, input, &g)
    }

    fn reset(&mut self) {}
}

#[cfg(test)]
mod tests {
    use super::super::testing::{geometry, input};
    use super::*;
    use nalgebra::Vector2;

    /// On a right-hand circle of radius R (centre at (R, 0)) with the rear axle on the
    /// concentric circle of radius `√(R² − L²)` heading along it, the front axle lies on
    /// the circle of radius R; its tangent there points `asin(L / R)` right of the
    /// heading, and Stanley (no cross-track error) steers exactly that: the steady state.
    #[test]
    fn on_a_circle_the_steady_state_steer() {
        let l: f64 = 1.1;
        let cfg = StanleyConfig::default();
        for r in [2.5f64, 5.0, 30.0] {
            let rr = (r * r - l * l).sqrt();
            let centre = Vector2::new(r, 0.0);
            let rear = Vector2::new(r - rr, 0.0);
            let front = rear + Vector2::new(0.0, l);
            let radial = front - centre;
            assert!((radial.norm() - r).abs() < 1e-12);
            // The clockwise tangent at the front axle, as a heading clockwise from +y.
            let tangent = Vector2::new(radial.y, -radial.x);
            let tangent_heading = tangent.x.atan2(tangent.y);
            let rel = 0.0 - tangent_heading;
            let d = stanley_steer_rad(rel, 0.0, 0.7, &cfg);
            assert!((d - (l / r).asin()).abs() < 1e-12, "R {r}: {d}");
            assert!((d - (l / rr).atan()).abs() < 1e-12);
        }
    }

    #[test]
    fn closed_form_on_the_line() {
        let mut law = Stanley::new(StanleyConfig::default(), geometry());
        let k = StanleyConfig::default().cross_track_gain_per_s;
        // Parallel, 10 cm right: the front axle is 10 cm right too.
        let want = -(k * 0.1 / (0.7 + 0.3)).atan();
        let got = law.steer(&input(0.1, 0.0, 0.7)).steer_rad;
        assert!((got - want).abs() < 1e-12, "{got} {want}");
        // On the line heading 2° right: the heading term, plus the front axle's offset
        // L·sin 2° to the right.
        let psi = 2f64.to_radians();
        let want = -psi - (k * 1.1 * psi.sin() / 1.0).atan();
        let got = law.steer(&input(0.0, psi, 0.7)).steer_rad;
        assert!((got - want).abs() < 1e-12, "{got} {want}");
        // At zero speed the softening speed bounds the gain.
        let got = law.steer(&input(0.1, 0.0, 0.0)).steer_rad;
        assert!((got + (k * 0.1 / 0.3).atan()).abs() < 1e-12);
    }

    #[test]
    fn far_off_the_line_it_saturates() {
        let mut law = Stanley::new(StanleyConfig::default(), geometry());
        let s = law.steer(&input(-3.0, -0.5, 0.7)).steer_rad;
        assert_eq!(s, 40f64.to_radians());
    }
}
