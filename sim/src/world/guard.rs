//! The divergence guard: a run whose physics has left anything the machine can do stops
//! there, with the reason, instead of running on and reporting a finished run (a CG 100 m
//! high flung the machine at 582 m/s and the run said `finished: true`).
//!
//! The limits are physical and generous: far beyond what a transplanter does in a working
//! run, so that they never act on a sound one, yet well before numbers stop meaning
//! anything. Validation keeps the parameters physical; the guard catches what still goes
//! wrong (a machine overturned on a steep slope, an integration that broke down).

use crate::world::physics::{ChassisState, WheelReport};
use serde::{Deserialize, Serialize};

/// Fastest the machine may move, m/s. A transplanter's hydrostatic drive tops out near
/// 2 m/s on the road, `run.speed_mps` is at most 5 m/s, and a free fall from the antenna's
/// 2.5 m reaches 7 m/s: 20 m/s (72 km/h) is nothing the machine can do.
pub const MAX_SPEED_MPS: f64 = 20.0;

/// Deepest a wheel's lowest point may be below the hardpan (or firm ground), m. The
/// hardpan spring carries a wheel's load at about a centimetre of penetration (2.3 kN on
/// 200 kN/m); a metre, more than a wheel's diameter, means the wheel went through it.
pub const MAX_BELOW_HARDPAN_M: f64 = 1.0;

/// Highest a wheel's lowest point may be above the soil surface, m. Nothing in a field
/// throws a 700-kg machine up: a ditch or a bump lifts a wheel by centimetres, a
/// machine tipping over lifts its uphill wheels by about its track (1.2 m).
pub const MAX_ABOVE_SURFACE_M: f64 = 2.0;

/// Largest roll or pitch, degrees. The default three-wheeler tips over sideways at about
/// 31° (its CG 0.36 m from the line through a rear and the front wheel, 0.6 m up); at 60°
/// it has overturned, and the simulation (a chassis without a collider) no longer means
/// anything.
pub const MAX_TILT_DEG: f64 = 60.0;

/// Which limit a run crossed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DivergenceCheck {
    /// A NaN or an infinity in the state, the controller's command or a logged value.
    NonFinite,
    /// Faster than [`MAX_SPEED_MPS`].
    Speed,
    /// A wheel deeper than [`MAX_BELOW_HARDPAN_M`] below the hardpan.
    BelowHardpan,
    /// A wheel higher than [`MAX_ABOVE_SURFACE_M`] above the soil surface.
    AboveSurface,
    /// Rolled beyond [`MAX_TILT_DEG`].
    Roll,
    /// Pitched beyond [`MAX_TILT_DEG`].
    Pitch,
}

/// Where and why a run was stopped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Divergence {
    /// Simulated time of the state that crossed the limit, s.
    pub t_s: f64,
    /// The limit crossed.
    pub check: DivergenceCheck,
    /// What was seen, with the value and the limit (a value may be NaN, which JSON cannot
    /// hold as a number, hence text).
    pub reason: String,
}

impl std::fmt::Display for Divergence {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "at t = {:.3} s: {}", self.t_s, self.reason)
    }
}

const WHEEL_NAMES: [&str; 3] = ["front", "rear-left", "rear-right"];

/// The first of `values` that is not finite, as a divergence.
pub fn non_finite<'a>(
    t_s: f64,
    what: &str,
    values: impl IntoIterator<Item = (&'a str, f64)>,
) -> Option<Divergence> {
    let (name, v) = values.into_iter().find(|(_, v)| !v.is_finite())?;
    Some(Divergence {
        t_s,
        check: DivergenceCheck::NonFinite,
        reason: format!("{what} {name} = {v}: the integration broke down"),
    })
}

/// The guard on the world's state at `t_s`: the chassis and what each wheel felt in the
/// last step. `None` while everything is within its limit.
pub fn check_state(
    t_s: f64,
    state: &ChassisState,
    wheels: &[WheelReport; 3],
) -> Option<Divergence> {
    let (o, v) = (state.origin_m, state.velocity_mps);
    let chassis = [
        ("origin_x_m", o.x),
        ("origin_y_m", o.y),
        ("origin_z_m", o.z),
        ("velocity_x_mps", v.x),
        ("velocity_y_mps", v.y),
        ("velocity_z_mps", v.z),
        ("heading_rad", state.heading_rad),
        ("roll_rad", state.roll_rad),
        ("pitch_rad", state.pitch_rad),
        ("yaw_rate_radps", state.yaw_rate_radps),
    ];
    if let Some(d) = non_finite(t_s, "the chassis'", chassis) {
        return Some(d);
    }
    for (w, name) in wheels.iter().zip(WHEEL_NAMES) {
        let f = &w.forces;
        let values = [
            ("sinkage_m", w.sinkage_m),
            ("hardpan_penetration_m", w.hardpan_penetration_m),
            ("normal_n", f.normal_n),
            ("long_n", f.long_n),
            ("lat_n", f.lat_n),
            ("slip", f.slip),
        ];
        // The label is made only when a value is bad: formatting it every step cost
        // 2.5 M instructions a 10-s row (the instruction-count gate's row_10s, +3.5 %).
        if values.iter().any(|(_, v)| !v.is_finite()) {
            return non_finite(t_s, &format!("the {name} wheel's"), values);
        }
    }
    let diverged = |check, reason: String| Some(Divergence { t_s, check, reason });
    let speed_mps = v.norm();
    if speed_mps > MAX_SPEED_MPS {
        return diverged(
            DivergenceCheck::Speed,
            format!(
                "speed {speed_mps:.3} m/s, beyond the {MAX_SPEED_MPS} m/s no transplanter \
                 reaches"
            ),
        );
    }
    for (w, name) in wheels.iter().zip(WHEEL_NAMES) {
        if w.hardpan_penetration_m > MAX_BELOW_HARDPAN_M {
            return diverged(
                DivergenceCheck::BelowHardpan,
                format!(
                    "the {name} wheel is {:.3} m below the hardpan, beyond the \
                     {MAX_BELOW_HARDPAN_M} m limit: it went through the floor",
                    w.hardpan_penetration_m
                ),
            );
        }
        if -w.sinkage_m > MAX_ABOVE_SURFACE_M {
            return diverged(
                DivergenceCheck::AboveSurface,
                format!(
                    "the {name} wheel is {:.3} m above the soil surface, beyond the \
                     {MAX_ABOVE_SURFACE_M} m limit: the machine was thrown",
                    -w.sinkage_m
                ),
            );
        }
    }
    for (check, what, angle_rad) in [
        (DivergenceCheck::Roll, "roll", state.roll_rad),
        (DivergenceCheck::Pitch, "pitch", state.pitch_rad),
    ] {
        let deg = angle_rad.to_degrees();
        if deg.abs() > MAX_TILT_DEG {
            return diverged(
                check,
                format!(
                    "{what} {deg:.1}°, beyond the {MAX_TILT_DEG}° limit: the machine \
                     overturned"
                ),
            );
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn level() -> ChassisState {
        ChassisState {
            origin_m: Vector3::new(5.0, 5.0, -0.17),
            heading_rad: 0.0,
            roll_rad: 0.01,
            pitch_rad: -0.02,
            velocity_mps: Vector3::new(0.0, 0.7, 0.0),
            yaw_rate_radps: 0.0,
        }
    }

    fn on_the_hardpan() -> [WheelReport; 3] {
        [WheelReport {
            sinkage_m: 0.18,
            hardpan_penetration_m: 0.01,
            ..WheelReport::default()
        }; 3]
    }

    #[test]
    fn a_working_machine_passes() {
        assert_eq!(check_state(1.0, &level(), &on_the_hardpan()), None);
    }

    #[test]
    fn each_limit_is_named() {
        let check = |state: ChassisState, wheels: [WheelReport; 3]| {
            check_state(2.5, &state, &wheels).map(|d| (d.check, d.reason))
        };
        let fast = ChassisState {
            velocity_mps: Vector3::new(582.0, 0.0, 0.0),
            ..level()
        };
        let (c, r) = check(fast, on_the_hardpan()).unwrap();
        assert_eq!(c, DivergenceCheck::Speed);
        assert!(r.contains("582.000 m/s") && r.contains("20 m/s"), "{r}");

        let mut deep = on_the_hardpan();
        deep[2].hardpan_penetration_m = 79.0;
        let (c, r) = check(level(), deep).unwrap();
        assert_eq!(c, DivergenceCheck::BelowHardpan);
        assert!(r.contains("rear-right") && r.contains("79.000 m"), "{r}");

        let mut thrown = on_the_hardpan();
        thrown[0].sinkage_m = -817.0;
        assert_eq!(
            check(level(), thrown).unwrap().0,
            DivergenceCheck::AboveSurface
        );

        let rolled = ChassisState {
            roll_rad: 61f64.to_radians(),
            ..level()
        };
        let (c, r) = check(rolled, on_the_hardpan()).unwrap();
        assert_eq!(c, DivergenceCheck::Roll);
        assert!(r.contains("61.0°") && r.contains("60°"), "{r}");
        let pitched = ChassisState {
            pitch_rad: -1.2,
            ..level()
        };
        assert_eq!(
            check(pitched, on_the_hardpan()).unwrap().0,
            DivergenceCheck::Pitch
        );
    }

    #[test]
    fn a_nan_anywhere_in_the_state_is_named() {
        let nan = ChassisState {
            velocity_mps: Vector3::new(0.0, f64::NAN, 0.0),
            ..level()
        };
        let d = check_state(3.0, &nan, &on_the_hardpan()).unwrap();
        assert_eq!(d.check, DivergenceCheck::NonFinite);
        assert!(d.reason.contains("velocity_y_mps = NaN"), "{}", d.reason);
        let mut wheels = on_the_hardpan();
        wheels[1].forces.lat_n = f64::INFINITY;
        let d = check_state(3.0, &level(), &wheels).unwrap();
        assert!(
            d.reason.contains("rear-left wheel's lat_n = inf"),
            "{}",
            d.reason
        );
        assert_eq!(d.to_string(), format!("at t = 3.000 s: {}", d.reason));
    }
}
