//! Reading and checking scenarios, with the field path in every error.

use crate::scenario::Scenario;
use crate::terrain::{RandomField, Rect, Roughness, TerrainSpec};
use vehicle_model::soil::Ground;
use vehicle_model::vehicle::VehicleParams;
use vehicle_model::STANDARD_GRAVITY_MPS2;

/// A scenario that could not be read or is not valid.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// The text is not JSON of the scenario's shape (with the path where it failed).
    #[error("{}", crate::json::at_path(.path, .message))]
    Syntax {
        /// Path of the field, such as `run.speed_mps` (empty when no field is to blame:
        /// the file ends early, or text follows the value).
        path: String,
        /// What serde said.
        message: String,
    },
    /// A value out of range.
    #[error("{path} = {value}: {reason}")]
    Invalid {
        /// Path of the field.
        path: String,
        /// The offending value.
        value: String,
        /// What it should be.
        reason: String,
    },
}

/// Parse and validate a scenario from JSON text.
pub fn parse(text: &str) -> Result<Scenario, ScenarioError> {
    let scenario = read(text)?;
    validate(&scenario)?;
    Ok(scenario)
}

/// Read a scenario from JSON text without validating it: for a caller that changes fields
/// first (`paddysim run FILE --set …`) and validates what it runs.
pub fn read(text: &str) -> Result<Scenario, ScenarioError> {
    crate::json::from_str(text).map_err(|e| ScenarioError::Syntax {
        path: e.path,
        message: e.message,
    })
}

pub(crate) fn invalid(
    path: impl Into<String>,
    value: impl ToString,
    reason: &str,
) -> ScenarioError {
    ScenarioError::Invalid {
        path: path.into(),
        value: value.to_string(),
        reason: reason.into(),
    }
}

/// A vehicle-model parameter error under the path `prefix` (for a Ground the name may
/// belong to the soil inside it; the path still leads there).
fn param(prefix: &str, e: vehicle_model::ParamError) -> ScenarioError {
    let vehicle_model::ParamError::Invalid {
        name,
        value,
        reason,
    } = e;
    invalid(format!("{prefix}.{name}"), value, reason)
}

pub(crate) fn check_range(path: &str, value: f64, lo: f64, hi: f64) -> Result<(), ScenarioError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(invalid(
            path,
            value,
            &format!("must be a number in [{lo}, {hi}]"),
        ))
    }
}

fn check_rect(path: &str, r: &Rect) -> Result<(), ScenarioError> {
    for (name, v) in [
        ("x0_m", r.x0_m),
        ("y0_m", r.y0_m),
        ("x1_m", r.x1_m),
        ("y1_m", r.y1_m),
    ] {
        check_range(&format!("{path}.{name}"), v, -1e5, 1e5)?;
    }
    if r.x1_m <= r.x0_m {
        return Err(invalid(format!("{path}.x1_m"), r.x1_m, "must exceed x0_m"));
    }
    if r.y1_m <= r.y0_m {
        return Err(invalid(format!("{path}.y1_m"), r.y1_m, "must exceed y0_m"));
    }
    Ok(())
}

/// Check every field that serde cannot: ranges, and the consistency between parts.
///
/// The checks run in this order and the first error found is the one reported, so a file
/// with several mistakes is mended from the terrain down to the run's start: the ground
/// first (everything stands on it), then the machine, then the plan over the ground, then
/// the run that drives the machine along the plan.
pub fn validate(s: &Scenario) -> Result<(), ScenarioError> {
    check_terrain(&s.terrain)?;
    check_machine(s)?;
    check_plan_inside(s)?;
    check_run_rates(s)?;
    check_dead_time_steps(s)?;
    check_contact_stability(s)?;
    check_run_start(s)?;
    Ok(())
}

/// The terrain, part by part: its grid, its shape, its roughness, its random fields and
/// its soils.
fn check_terrain(t: &TerrainSpec) -> Result<(), ScenarioError> {
    check_terrain_grid(t)?;
    check_terrain_shape(t)?;
    check_ditches(t)?;
    check_roughness(&t.roughness)?;
    check_field(
        "terrain.hardpan_depth_field",
        &t.hardpan_depth_field,
        0.1,
        "a soft layer whose depth varies by more than 10 cm (SD) is not one layer over one pan",
    )?;
    check_field(
        "terrain.soil_strength_field",
        &t.soil_strength_field,
        1.0,
        "a log-normal SD of 1 already spans a factor of 7 between ±1 SD",
    )?;
    check_field(
        "terrain.crab_field",
        &t.crab_field,
        5.0,
        "a crab of more than 5° (SD) is a machine sliding sideways down its row, not one following it",
    )?;
    check_soils(t)?;
    check_range("terrain.water_depth_m", t.water_depth_m, 0.0, 1.0)
}

/// Cells along one side of the area the grid may have. The fields are made in tiles where
/// the wheels are, so neither memory nor set-up grows with the area; what bounds the grid is
/// the hardpan's height field, which finds a wheel's cell in rapier's `f32` coordinates
/// across the whole area: at a million cells a side a cell is about 16 of their steps wide, and
/// beyond it a ray would soon be cast against the wrong cell.
const MAX_CELLS_PER_SIDE: f64 = 1e6;

/// The area and its grid.
fn check_terrain_grid(t: &TerrainSpec) -> Result<(), ScenarioError> {
    check_rect("terrain.area", &t.area)?;
    check_range("terrain.grid_m", t.grid_m, 0.02, 5.0)?;
    let side_m = (t.area.x1_m - t.area.x0_m).max(t.area.y1_m - t.area.y0_m);
    if side_m / t.grid_m > MAX_CELLS_PER_SIDE {
        return Err(invalid(
            "terrain.grid_m",
            t.grid_m,
            "gives more than a million cells along a side of terrain.area: use a coarser grid",
        ));
    }
    Ok(())
}

/// The base plane and the sloped regions on it.
fn check_terrain_shape(t: &TerrainSpec) -> Result<(), ScenarioError> {
    check_range("terrain.base_height_m", t.base_height_m, -1e4, 1e4)?;
    check_range("terrain.base_grade_x", t.base_grade_x, -0.5, 0.5)?;
    check_range("terrain.base_grade_y", t.base_grade_y, -0.5, 0.5)?;
    for (i, sl) in t.slopes.iter().enumerate() {
        let p = format!("terrain.slopes[{i}]");
        check_rect(&format!("{p}.region"), &sl.region)?;
        check_range(&format!("{p}.grade_x"), sl.grade_x, -0.5, 0.5)?;
        check_range(&format!("{p}.grade_y"), sl.grade_y, -0.5, 0.5)?;
        check_range(&format!("{p}.blend_m"), sl.blend_m, 0.0, 100.0)?;
    }
    Ok(())
}

/// Each ditch: its size, then its centre line inside the area.
fn check_ditches(t: &TerrainSpec) -> Result<(), ScenarioError> {
    for (i, d) in t.ditches.iter().enumerate() {
        let p = format!("terrain.ditches[{i}]");
        for (name, v) in [
            ("x0_m", d.x0_m),
            ("y0_m", d.y0_m),
            ("x1_m", d.x1_m),
            ("y1_m", d.y1_m),
        ] {
            check_range(&format!("{p}.{name}"), v, -1e5, 1e5)?;
        }
        check_range(&format!("{p}.depth_m"), d.depth_m, 1e-4, 2.0)?;
        check_range(&format!("{p}.width_m"), d.width_m, 0.05, 20.0)?;
        // The hardpan exists only over the area: a ditch beyond it would be drawn in the
        // field figure and change nothing under the wheels.
        for (name, v, lo, hi) in [
            ("x0_m", d.x0_m, t.area.x0_m, t.area.x1_m),
            ("y0_m", d.y0_m, t.area.y0_m, t.area.y1_m),
            ("x1_m", d.x1_m, t.area.x0_m, t.area.x1_m),
            ("y1_m", d.y1_m, t.area.y0_m, t.area.y1_m),
        ] {
            if !(lo..=hi).contains(&v) {
                return Err(invalid(
                    format!("{p}.{name}"),
                    v,
                    &format!(
                        "the ditch's centre line must lie inside terrain.area, {}",
                        extent(&t.area)
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The roughness, given either as one sigma or as a spectrum (never both).
fn check_roughness(r: &Roughness) -> Result<(), ScenarioError> {
    check_range("terrain.roughness.sigma_m", r.sigma_m, 0.0, 0.5)?;
    check_range(
        "terrain.roughness.wavelength_m",
        r.wavelength_m,
        0.1,
        1000.0,
    )?;
    if r.waves > 64 {
        return Err(invalid(
            "terrain.roughness.waves",
            r.waves,
            "must be at most 64",
        ));
    }
    if let Some(sp) = &r.spectrum {
        if r.sigma_m != 0.0 {
            return Err(invalid(
                "terrain.roughness.sigma_m",
                r.sigma_m,
                "must be 0 with terrain.roughness.spectrum (give one or the other)",
            ));
        }
        if r.waves == 0 {
            return Err(invalid(
                "terrain.roughness.waves",
                r.waves,
                "must be at least 1 with terrain.roughness.spectrum",
            ));
        }
        // ISO 8608's roughest class, H, ends at 131 072×10⁻⁶ m³.
        check_range("terrain.roughness.spectrum.psd_m3", sp.psd_m3, 0.0, 0.2)?;
        check_range("terrain.roughness.spectrum.waviness", sp.waviness, 0.5, 4.0)?;
        check_range(
            "terrain.roughness.spectrum.min_wavelength_m",
            sp.min_wavelength_m,
            0.05,
            1000.0,
        )?;
        check_range(
            "terrain.roughness.spectrum.max_wavelength_m",
            sp.max_wavelength_m,
            sp.min_wavelength_m,
            1000.0,
        )?;
        check_range(
            "terrain.roughness.spectrum (the height's standard deviation, m)",
            r.sigma_of_height_m(),
            0.0,
            0.5,
        )?;
    }
    Ok(())
}

/// The ground, then each soil region: the vehicle model's own checks first, then those
/// that need the scenario's view of it.
fn check_soils(t: &TerrainSpec) -> Result<(), ScenarioError> {
    t.ground
        .validate()
        .map_err(|e| param("terrain.ground", e))?;
    check_ground("terrain.ground", &t.ground)?;
    for (i, sr) in t.soil_regions.iter().enumerate() {
        let p = format!("terrain.soil_regions[{i}]");
        check_rect(&format!("{p}.region"), &sr.region)?;
        sr.ground
            .validate()
            .map_err(|e| param(&format!("{p}.ground"), e))?;
        check_ground(&format!("{p}.ground"), &sr.ground)?;
    }
    Ok(())
}

/// The machine: the vehicle, the actuator's three parts, the sensors and the controller,
/// each by its own crate's checks under its path in the file.
fn check_machine(s: &Scenario) -> Result<(), ScenarioError> {
    s.vehicle.validate().map_err(|e| param("vehicle", e))?;
    check_vehicle(&s.vehicle)?;
    s.actuator
        .stepper
        .validate()
        .map_err(|e| param("actuator.stepper", e))?;
    s.actuator
        .linkage
        .validate()
        .map_err(|e| param("actuator.linkage", e))?;
    s.actuator
        .potentiometer
        .validate()
        .map_err(|e| param("actuator.potentiometer", e))?;
    s.sensors.validate()?;
    s.controller
        .validate()
        .map_err(|e| invalid(format!("controller.{}", e.field), e.value, &e.reason))
}

/// The linkage's dead time runs in whole physics steps, the nearest number of them: a
/// nonzero dead time under half a step would round to none, and the wheel would follow at
/// once with no word, so it is refused, naming the step (after the rates: the step is
/// known to be valid).
fn check_dead_time_steps(s: &Scenario) -> Result<(), ScenarioError> {
    let linkage = &s.actuator.linkage;
    let dt_s = 1.0 / s.run.physics_hz;
    if !linkage.dead_time_rounds_to_none(dt_s) {
        return Ok(());
    }
    Err(invalid(
        "actuator.linkage.dead_time_s",
        linkage.dead_time_s,
        &format!(
            "is shorter than half a physics step (1 / run.physics_hz = {} s), so it would \
             round to 0 steps, no dead time at all: give 0, or at least {} s (the dead time is \
             rounded to the nearest whole number of steps)",
            short(dt_s),
            short(dt_s / 2.0)
        ),
    ))
}

/// The run's speed and duration, and its rates: the control and the potentiometer tick on
/// whole physics steps, and no sensor is asked for more than one output a step.
fn check_run_rates(s: &Scenario) -> Result<(), ScenarioError> {
    let run = &s.run;
    check_range("run.speed_mps", run.speed_mps, 0.01, 5.0)?;
    check_range("run.speed_ramp_s", run.speed_ramp_s, 0.0, 60.0)?;
    let hst = &s.actuator.speed;
    check_range(
        "actuator.speed.time_constant_s",
        hst.time_constant_s,
        0.0,
        60.0,
    )?;
    check_range(
        "actuator.speed.max_accel_mps2",
        hst.max_accel_mps2,
        0.001,
        100.0,
    )?;
    check_range(
        "actuator.speed.max_decel_mps2",
        hst.max_decel_mps2,
        0.001,
        100.0,
    )?;
    check_range(
        "run.ground_speed_hold_s",
        run.ground_speed_hold_s,
        0.0,
        600.0,
    )?;
    check_range("run.duration_s", run.duration_s, 0.1, 86_400.0)?;
    check_range("run.physics_hz", run.physics_hz, 20.0, 5000.0)?;
    check_range("run.control_hz", run.control_hz, 0.5, run.physics_hz)?;
    check_divides("run.control_hz", run.control_hz, 0.5, run.physics_hz)?;
    if let Some(phase_s) = run.control_phase_s {
        check_range("run.control_phase_s", phase_s, 0.0, 1.0 / run.control_hz)?;
        check_whole_steps("run.control_phase_s", phase_s, run.physics_hz)?;
    }
    check_range("run.pot_rate_hz", run.pot_rate_hz, 1.0, run.physics_hz)?;
    check_divides("run.pot_rate_hz", run.pot_rate_hz, 1.0, run.physics_hz)?;
    // The sensors are sampled once a physics step: a faster rate cannot give more outputs,
    // only the work of epochs that are never delivered.
    for (path, rate_hz) in [
        ("sensors.gps.rate_hz", s.sensors.gps.rate_hz),
        ("sensors.attitude.rate_hz", s.sensors.attitude.rate_hz),
        ("sensors.wheel_speed.rate_hz", s.sensors.wheel_speed.rate_hz),
    ] {
        if rate_hz > run.physics_hz {
            return Err(invalid(
                path,
                rate_hz,
                &format!(
                    "must be at most run.physics_hz = {}: the sensor is sampled once a \
                     physics step, so a faster rate delivers no more outputs",
                    run.physics_hz
                ),
            ));
        }
    }
    Ok(())
}

/// The driver's script, where the run starts (inside the area) and what the metrics skip.
fn check_run_start(s: &Scenario) -> Result<(), ScenarioError> {
    let run = &s.run;
    crate::driver::validate_driver(
        &run.driver,
        run.duration_s,
        s.vehicle.max_steer_rad.to_degrees(),
    )?;
    check_range("run.start.offset_m", run.start.offset_m, -50.0, 50.0)?;
    check_range("run.start.along_m", run.start.along_m, -1e4, 1e4)?;
    check_range(
        "run.start.heading_error_deg",
        run.start.heading_error_deg,
        -180.0,
        180.0,
    )?;
    check_range("run.start.offset_sd_m", run.start.offset_sd_m, 0.0, 1.0)?;
    check_range(
        "run.start.heading_error_sd_deg",
        run.start.heading_error_sd_deg,
        0.0,
        10.0,
    )?;
    check_start_inside(s)?;
    check_range(
        "run.metrics.skip_row_start_m",
        run.metrics.skip_row_start_m,
        0.0,
        1e4,
    )
}

/// `v` with at most six decimals and no trailing zeros, for the numbers an error suggests
/// (`0.055`, not `0.055000000000000004`).
fn short(v: f64) -> String {
    let text = format!("{v:.6}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "-0" {
        "0".into()
    } else {
        text.into()
    }
}

/// `value` in `[lo, hi]`, else an error that says where the range comes from (`why`).
fn check_within(path: &str, value: f64, lo: f64, hi: f64, why: &str) -> Result<(), ScenarioError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(invalid(
            path,
            value,
            &format!("must be a number in [{}, {}]: {why}", short(lo), short(hi)),
        ))
    }
}

/// The extent of `area` as an error shows it.
fn extent(area: &Rect) -> String {
    format!(
        "x in [{}, {}], y in [{}, {}]",
        area.x0_m, area.x1_m, area.y0_m, area.y1_m
    )
}

/// Whether `x` is a whole number, to the rounding of the products and quotients of rates
/// (`0.05 × 200` is 10 within 1e-15, never within 1e-9 of 10.5).
fn is_whole(x: f64) -> bool {
    (x - x.round()).abs() <= 1e-9 * x.abs().max(1.0)
}

/// A rate `rate_hz` (already within `[lo_hz, physics_hz]`) must divide the physics rate:
/// the loop runs it every `physics_hz / rate_hz` steps, and a fraction would be rounded to
/// another rate without a word (7 Hz at 200 Hz became 200 / 29 = 6.90 Hz). The error
/// names the rates that work near it.
fn check_divides(
    path: &str,
    rate_hz: f64,
    lo_hz: f64,
    physics_hz: f64,
) -> Result<(), ScenarioError> {
    let steps = physics_hz / rate_hz;
    if is_whole(steps) {
        return Ok(());
    }
    let (more, fewer) = (steps.ceil(), steps.floor().max(1.0));
    let mut near = Vec::new();
    if physics_hz / more >= lo_hz {
        near.push(format!("{:.3} Hz ({more} steps)", physics_hz / more));
    }
    near.push(format!("{:.3} Hz ({fewer} steps)", physics_hz / fewer));
    if is_whole(physics_hz) {
        // Whole-hertz rates that divide it, the nearest below and above (the physics rate
        // is at most 5000 Hz, so these searches are short).
        let p = physics_hz.round() as u64;
        let divides = |d: &u64| *d > 0 && p.is_multiple_of(*d);
        let below = (lo_hz.ceil() as u64..=rate_hz.floor() as u64)
            .rev()
            .find(divides);
        let above = (rate_hz.ceil() as u64..=p).find(divides);
        let whole: Vec<String> = below
            .into_iter()
            .chain(above)
            .map(|d| format!("{d} Hz"))
            .collect();
        if !whole.is_empty() {
            near.push(format!("or the whole rates {}", whole.join(" and ")));
        }
    }
    Err(invalid(
        path,
        rate_hz,
        &format!(
            "must divide run.physics_hz = {physics_hz} into a whole number of physics \
             steps: {physics_hz} / {rate_hz} = {steps:.2} steps would be rounded to {}, a \
             rate of {:.3} Hz; rates that work near it: {}",
            steps.round().max(1.0),
            physics_hz / steps.round().max(1.0),
            near.join(", ")
        ),
    ))
}

/// A time `value_s` must be a whole number of physics steps (the loop counts in steps and
/// would round it).
fn check_whole_steps(path: &str, value_s: f64, physics_hz: f64) -> Result<(), ScenarioError> {
    let steps = value_s * physics_hz;
    if is_whole(steps) {
        return Ok(());
    }
    let dt = 1.0 / physics_hz;
    Err(invalid(
        path,
        value_s,
        &format!(
            "must be a whole number of physics steps (1 / run.physics_hz = {} s): it is \
             {steps:.3} steps, which would be rounded to {}; {} s or {} s would work",
            short(dt),
            steps.round(),
            short(steps.floor() * dt),
            short(steps.ceil() * dt)
        ),
    ))
}

/// Physical ranges of a ground's parameters (beyond vehicle-model's "finite and ≥ 0"),
/// under `prefix` (`terrain.ground`, `terrain.soil_regions[1].ground`).
fn check_ground(prefix: &str, g: &Ground) -> Result<(), ScenarioError> {
    // The contact spring stands for the wheel's own vertical compliance once it is on a
    // firm floor (vehicle-model's default is 200 kN/m): from a soft low-pressure tyre,
    // about 10 kN/m, to a steel lug wheel on a hard pan, about 10 MN/m (assumption).
    const STIFFNESS: (f64, f64, &str) = (
        1e4,
        1e7,
        "a wheel's vertical stiffness, from a soft tyre (10 kN/m) to a steel lug wheel (10 MN/m)",
    );
    // Up to 200 times the default 5 kN·s/m, far beyond critical damping of a wheel's share
    // of any machine these ranges allow (assumption).
    const DAMPING: (f64, f64, &str) = (0.0, 1e6, "up to 200 times the default 5 kN·s/m");
    // No tyre–ground pair exceeds a friction coefficient of about 1.2 (rubber on dry
    // asphalt); 2 leaves room (assumption).
    const FRICTION: (f64, f64, &str) = (0.0, 2.0, "no tyre-ground pair grips beyond about 1.2");
    let within = |name: &str, v: f64, (lo, hi, why): (f64, f64, &str)| {
        check_within(&format!("{prefix}.{name}"), v, lo, hi, why)
    };
    match g {
        Ground::Firm {
            friction_coeff,
            rolling_resistance_coeff,
            stiffness_n_per_m,
            damping_n_s_per_m,
            ..
        } => {
            within("friction_coeff", *friction_coeff, FRICTION)?;
            within(
                "rolling_resistance_coeff",
                *rolling_resistance_coeff,
                (0.0, 0.5, "0.5 is a wheel ploughing through deep mud"),
            )?;
            within("stiffness_n_per_m", *stiffness_n_per_m, STIFFNESS)?;
            within("damping_n_s_per_m", *damping_n_s_per_m, DAMPING)
        }
        Ground::Paddy {
            soft_layer_depth_m,
            hardpan_stiffness_n_per_m,
            hardpan_damping_n_s_per_m,
            hardpan_friction_coeff,
            hardpan_lateral_friction_coeff,
            slurry_unit_weight_n_per_m3,
            hardpan_lug_cohesion_pa,
            ..
        } => {
            within(
                "hardpan_lug_cohesion_pa",
                *hardpan_lug_cohesion_pa,
                (
                    0.0,
                    200_000.0,
                    "a hard clay's undrained strength is at most about 200 kPa",
                ),
            )?;
            within(
                "slurry_unit_weight_n_per_m3",
                *slurry_unit_weight_n_per_m3,
                (
                    9_000.0,
                    25_000.0,
                    "a slurry weighs at least as much as water (9.8 kN/m³) and no soil more than about 25 kN/m³",
                ),
            )?;
            within(
                "soft_layer_depth_m",
                *soft_layer_depth_m,
                (
                    0.0,
                    1.0,
                    "the hardpan lies 15-20 cm down (domain-notes); a metre is beyond any paddy",
                ),
            )?;
            within(
                "hardpan_stiffness_n_per_m",
                *hardpan_stiffness_n_per_m,
                STIFFNESS,
            )?;
            within(
                "hardpan_damping_n_s_per_m",
                *hardpan_damping_n_s_per_m,
                DAMPING,
            )?;
            within("hardpan_friction_coeff", *hardpan_friction_coeff, FRICTION)?;
            within(
                "hardpan_lateral_friction_coeff",
                *hardpan_lateral_friction_coeff,
                FRICTION,
            )
        }
    }
}

/// A random field's parameters: `sigma` within `[0, max_sigma]` (`why` says why),
/// a correlation length of 0.5–1000 m, at most 64 waves.
fn check_field(
    path: &str,
    f: &RandomField,
    max_sigma: f64,
    why: &str,
) -> Result<(), ScenarioError> {
    check_within(&format!("{path}.sigma"), f.sigma, 0.0, max_sigma, why)?;
    check_within(
        &format!("{path}.correlation_m"),
        f.correlation_m,
        0.5,
        1000.0,
        "below half a metre the field varies within a wheel's contact; above a kilometre it is a constant",
    )?;
    if f.waves == 0 || f.waves > 64 {
        return Err(invalid(format!("{path}.waves"), f.waves, "must be 1 to 64"));
    }
    Ok(())
}

/// Physical ranges of the machine (vehicle-model checks only "finite and > 0").
fn check_vehicle(v: &VehicleParams) -> Result<(), ScenarioError> {
    let within = |name: &str, value: f64, lo: f64, hi: f64, why: &str| {
        check_within(&format!("vehicle.{name}"), value, lo, hi, why)
    };
    within(
        "mass_kg",
        v.mass_kg,
        50.0,
        5000.0,
        "walking transplanters weigh from about 100 kg, riding ones 600-1500 kg; 5 t holds \
         any machine that carries a planting unit (assumption)",
    )?;
    let trailer = "a transplanter fits on a road trailer (assumption)";
    within("body_length_m", v.body_length_m, 0.5, 10.0, trailer)?;
    within("body_width_m", v.body_width_m, 0.3, 5.0, trailer)?;
    within("body_height_m", v.body_height_m, 0.3, 4.0, trailer)?;
    let boxed = vehicle_model::vehicle::box_inertias_kgm2(
        v.mass_kg,
        v.body_length_m,
        v.body_width_m,
        v.body_height_m,
    );
    for (name, value, uniform) in [
        ("yaw_inertia_kgm2", v.yaw_inertia_kgm2, boxed[0]),
        ("roll_inertia_kgm2", v.roll_inertia_kgm2, boxed[1]),
        ("pitch_inertia_kgm2", v.pitch_inertia_kgm2, boxed[2]),
    ] {
        within(
            name,
            value,
            0.1 * uniform,
            3.0 * uniform,
            &format!(
                "0.1 to 3 times that of a uniform box of vehicle.mass_kg and the body's size \
                 ({} kg·m²): all the mass at the box's corners gives 3 times, less than a \
                 tenth would put nearly all of it in a point (assumption)",
                short(uniform)
            ),
        )?;
    }
    let under = "the wheels stand under the body";
    within("wheelbase_m", v.wheelbase_m, 0.3, v.body_length_m, under)?;
    within("rear_track_m", v.rear_track_m, 0.3, v.body_width_m, under)?;
    let wheels = "transplanter lug wheels are 0.5-1.1 m across and 5-20 cm wide; the range \
                  doubles that (assumption)";
    within(
        "front_wheel_radius_m",
        v.front_wheel_radius_m,
        0.1,
        1.0,
        wheels,
    )?;
    within(
        "rear_wheel_radius_m",
        v.rear_wheel_radius_m,
        0.1,
        1.0,
        wheels,
    )?;
    within(
        "front_wheel_width_m",
        v.front_wheel_width_m,
        0.02,
        0.6,
        wheels,
    )?;
    within(
        "rear_wheel_width_m",
        v.rear_wheel_width_m,
        0.02,
        0.6,
        wheels,
    )?;
    within(
        "cg_height_m",
        v.cg_height_m,
        0.05,
        v.body_height_m,
        "the CG lies within the body: at most vehicle.body_height_m above the ground",
    )?;
    let on_board = "the antenna is on the machine (the paper's mast is 2.5 m high)";
    within("antenna_height_m", v.antenna_height_m, 0.0, 5.0, on_board)?;
    within(
        "antenna_ahead_of_rear_axle_m",
        v.antenna_ahead_of_rear_axle_m,
        -v.body_length_m,
        v.body_length_m,
        on_board,
    )?;
    within(
        "antenna_right_of_centre_m",
        v.antenna_right_of_centre_m,
        -v.body_width_m,
        v.body_width_m,
        on_board,
    )
}

/// The start ([`Scenario::start_m`]) must lie inside `terrain.area`: the world cannot be
/// built outside its height field, and `paddysim run` refused such a file that
/// `scenarios validate` called valid. The first pass's origin is inside (checked before),
/// so the field to blame is `run.start.along_m` when the point along the pass is already
/// outside, else `run.start.offset_m`.
fn check_start_inside(s: &Scenario) -> Result<(), ScenarioError> {
    let a = &s.terrain.area;
    let (x, y) = s.start_m();
    // A spread start may lie up to 3 SD to either side (the draw's cut).
    let spread_m = 3.0 * s.run.start.offset_sd_m;
    let (lx, ly) = s.on_first_pass_m(s.run.start.along_m, s.run.start.offset_m - spread_m);
    let (rx, ry) = s.on_first_pass_m(s.run.start.along_m, s.run.start.offset_m + spread_m);
    if a.contains(x, y) && a.contains(lx, ly) && a.contains(rx, ry) {
        return Ok(());
    }
    if a.contains(x, y) {
        return Err(invalid(
            "run.start.offset_sd_m",
            s.run.start.offset_sd_m,
            &format!(
                "lets the start lie 3 SD = {spread_m:.2} m to a side, outside terrain.area, {}",
                extent(a)
            ),
        ));
    }
    let (ax, ay) = s.on_first_pass_m(s.run.start.along_m, 0.0);
    let (path, value) = if a.contains(ax, ay) {
        ("run.start.offset_m", s.run.start.offset_m)
    } else {
        ("run.start.along_m", s.run.start.along_m)
    };
    Err(invalid(
        path,
        value,
        &format!(
            "puts the start at ({x:.2}, {y:.2}) m, outside terrain.area, {}",
            extent(a)
        ),
    ))
}

/// The passes of `controller.field` must lie inside `terrain.area`: the hardpan height
/// field covers only the area, and a plan beyond it was accepted without a word. The area
/// is a rectangle, so the first and the last pass inside means every pass inside; the
/// error names the first pass that is not.
fn check_plan_inside(s: &Scenario) -> Result<(), ScenarioError> {
    let (f, a) = (&s.controller.field, &s.terrain.area);
    let plan = f.pass_plan();
    let ends = |i: u32| {
        let (from, to) = (plan.line(i).origin_m, plan.row_end_m(i));
        ((from.x, from.y), (to.x, to.y))
    };
    let inside = |(x, y): (f64, f64)| a.contains(x, y);
    let runs = |i: u32| {
        let ((x0, y0), (x1, y1)) = ends(i);
        format!(
            "pass {i} runs from ({x0:.2}, {y0:.2}) to ({x1:.2}, {y1:.2}), outside terrain.area, {}",
            extent(a)
        )
    };
    let (start, end) = ends(0);
    if !inside(start) {
        let (path, value) = if (a.x0_m..=a.x1_m).contains(&start.0) {
            ("controller.field.first_line_y_m", start.1)
        } else {
            ("controller.field.first_line_x_m", start.0)
        };
        return Err(invalid(path, value, &runs(0)));
    }
    if !inside(end) {
        return Err(invalid(
            "controller.field.row_length_m",
            f.row_length_m,
            &format!("{} (heading {}°)", runs(0), f.first_line_heading_deg),
        ));
    }
    let last = f.passes.saturating_sub(1);
    let (from, to) = ends(last);
    if inside(from) && inside(to) {
        return Ok(());
    }
    // passes ≤ 10 000 (the controller's own check), so this search is short.
    let first_out = (1..=last)
        .find(|&i| {
            let (from, to) = ends(i);
            !(inside(from) && inside(to))
        })
        .unwrap_or(last);
    Err(invalid(
        "controller.field.passes",
        f.passes,
        &format!(
            "{}: {first_out} passes of pass_spacing_m = {} fit",
            runs(first_out),
            f.pass_spacing_m
        ),
    ))
}

/// How far the explicit integration may be pushed: `ω·dt` of the stiffest contact mode and
/// `γ·dt` of its damping (per-step rates, dimensionless). Symplectic Euler, rapier's
/// integrator, is stable for an undamped oscillator up to `ω·dt < 2`; damping and the
/// nonlinear soil eat into that, so a quarter of it (assumption). The defaults give 0.15
/// and 0.11 at 200 Hz.
const MAX_RATE_PER_STEP: f64 = 0.5;

/// The stiffest and the most damped contact of every ground must be resolved by the
/// physics step: a hardpan 1e12 N/m stiff at 20 Hz sent the machine 79 m underground.
///
/// Linearised about standing still: each wheel carries a third of the weight (the share
/// the physics' force caps use); on a paddy the soil's tangent stiffness at the static
/// sinkage, `(2n+1)/2 · W / z₀`, and the hardpan's spring both count, as the wheel may
/// meet either; damping is the hardpan's, or the soil's Hunt–Crossley `λ W`. The modes are
/// the chassis' heave (three springs on the mass), roll (the rear pair on the roll
/// inertia) and pitch (the front and the rear axle about the CG).
fn check_contact_stability(s: &Scenario) -> Result<(), ScenarioError> {
    let v = &s.vehicle;
    let physics_hz = s.run.physics_hz;
    let dt = 1.0 / physics_hz;
    let load_n = v.mass_kg * STANDARD_GRAVITY_MPS2 / 3.0;
    let (half_track, a) = (0.5 * v.rear_track_m, v.cg_ahead_of_rear_axle_m);
    // Modal "spring per unit of inertia" factors: ω² = k · factor, γ = c · factor.
    let factor = (3.0 / v.mass_kg)
        .max(2.0 * half_track * half_track / v.roll_inertia_kgm2)
        .max(((v.wheelbase_m - a).powi(2) + 2.0 * a * a) / v.pitch_inertia_kgm2);
    let tyres = vehicle_model::vehicle::WheelId::ALL.map(|w| v.tyre(w));
    let grounds = std::iter::once(("terrain.ground".to_string(), &s.terrain.ground)).chain(
        s.terrain
            .soil_regions
            .iter()
            .enumerate()
            .map(|(i, r)| (format!("terrain.soil_regions[{i}].ground"), &r.ground)),
    );
    for (path, ground) in grounds {
        let (stiffness, damping, what) = match ground {
            Ground::Firm {
                stiffness_n_per_m,
                damping_n_s_per_m,
                ..
            } => (
                *stiffness_n_per_m,
                *damping_n_s_per_m,
                "its stiffness_n_per_m",
            ),
            Ground::Paddy {
                soil,
                hardpan_stiffness_n_per_m,
                hardpan_damping_n_s_per_m,
                ..
            } => {
                let soil_n_per_m = tyres
                    .iter()
                    .map(|t| {
                        let z0 = soil.sinkage_at_load_m(load_n, t.diameter_m(), t.width_m);
                        if z0 > 0.0 {
                            0.5 * (2.0 * soil.n + 1.0) * load_n / z0
                        } else {
                            0.0
                        }
                    })
                    .fold(0.0, f64::max);
                let soil_damping = v.tyre.soil_damping_s_per_m * load_n;
                if soil_n_per_m > *hardpan_stiffness_n_per_m {
                    (
                        soil_n_per_m,
                        soil_damping.max(*hardpan_damping_n_s_per_m),
                        "the soil under a wheel (from k_c, k_phi and n)",
                    )
                } else {
                    (
                        *hardpan_stiffness_n_per_m,
                        soil_damping.max(*hardpan_damping_n_s_per_m),
                        "its hardpan_stiffness_n_per_m",
                    )
                }
            }
        };
        let omega_radps = (stiffness * factor).sqrt();
        let gamma_per_s = damping * factor;
        let worst = omega_radps.max(gamma_per_s);
        if worst * dt > MAX_RATE_PER_STEP {
            let (kind, figure) = if omega_radps >= gamma_per_s {
                (
                    format!(
                        "{what}, {} N/m, makes the machine bounce at",
                        short(stiffness)
                    ),
                    format!("ω = {} rad/s", short(omega_radps)),
                )
            } else {
                (
                    format!("its damping, {} N·s/m, decays at", short(damping)),
                    format!("γ = {} /s", short(gamma_per_s)),
                )
            };
            return Err(invalid(
                "run.physics_hz",
                physics_hz,
                &format!(
                    "too slow for {path}: {kind} {figure} (vehicle.mass_kg = {}), {} per \
                     step; the explicit integration needs at most {MAX_RATE_PER_STEP}: use \
                     at least {} Hz, or a softer ground",
                    v.mass_kg,
                    short(worst * dt),
                    (worst / MAX_RATE_PER_STEP).ceil()
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row() -> Scenario {
        crate::builtin::get("paper-row-0.7").unwrap().unwrap()
    }

    /// The path and the message of the first error of `s`.
    fn refusal(s: &Scenario) -> (String, String) {
        let e = validate(s).unwrap_err();
        let msg = e.to_string();
        match e {
            ScenarioError::Invalid { path, .. } => (path, msg),
            e => panic!("not a range error: {e}"),
        }
    }

    #[test]
    fn control_rate_that_does_not_divide_the_physics_rate_names_the_rates_that_do() {
        let mut s = row();
        s.run.control_hz = 7.0;
        let (path, msg) = refusal(&s);
        assert_eq!(path, "run.control_hz");
        assert!(msg.contains("6.897 Hz (29 steps)"), "{msg}");
        assert!(msg.contains("7.143 Hz (28 steps)"), "{msg}");
        assert!(msg.contains("whole rates 5 Hz and 8 Hz"), "{msg}");
        s.run.control_hz = 8.0;
        s.run.control_phase_s = Some(0.05);
        validate(&s).unwrap();
    }

    #[test]
    fn potentiometer_rate_that_does_not_divide_the_physics_rate_is_refused() {
        let mut s = row();
        s.run.pot_rate_hz = 30.0;
        let (path, msg) = refusal(&s);
        assert_eq!(path, "run.pot_rate_hz");
        assert!(msg.contains("28.571 Hz (7 steps)"), "{msg}");
        assert!(msg.contains("whole rates 25 Hz and 40 Hz"), "{msg}");
    }

    #[test]
    fn control_phase_between_steps_is_refused_with_its_neighbours() {
        let mut s = row();
        s.run.control_phase_s = Some(0.0525);
        let (path, msg) = refusal(&s);
        assert_eq!(path, "run.control_phase_s");
        assert!(msg.contains("10.500 steps"), "{msg}");
        assert!(msg.contains("0.05 s or 0.055 s"), "{msg}");
    }

    /// A field's path, and the edit that puts a bad value in it.
    type BadValue = (&'static str, fn(&mut Scenario));

    #[test]
    fn the_machine_timing_elements_are_refused_out_of_range_by_their_path() {
        let cases: [BadValue; 8] = [
            ("sensors.attitude.latency_s", |s| {
                s.sensors.attitude.latency_s = -0.1;
            }),
            ("sensors.attitude.filter_tau_s", |s| {
                s.sensors.attitude.filter_tau_s = f64::NAN;
            }),
            ("sensors.attitude.lateral_accel_roll_gain", |s| {
                s.sensors.attitude.lateral_accel_roll_gain = 1.5;
            }),
            ("actuator.linkage.dead_time_s", |s| {
                s.actuator.linkage.dead_time_s = 3.0;
            }),
            ("actuator.linkage.valve_deadband_rad", |s| {
                s.actuator.linkage.valve_deadband_rad = -0.01;
            }),
            ("actuator.linkage.compliance_rad_per_nm", |s| {
                s.actuator.linkage.compliance_rad_per_nm = f64::INFINITY;
            }),
            ("actuator.linkage.max_wheel_rate_dps", |s| {
                s.actuator.linkage.max_wheel_rate_dps = Some(0.0);
            }),
            ("actuator.linkage.shaft_torque_nm", |s| {
                s.actuator.linkage.shaft_torque_nm = -1.0;
            }),
        ];
        for (path, edit) in cases {
            let mut s = row();
            edit(&mut s);
            let (got, msg) = refusal(&s);
            assert_eq!(got, path, "{msg}");
        }
        let mut s = row();
        s.sensors.attitude.latency_s = 0.1;
        s.sensors.attitude.filter_tau_s = 0.05;
        s.sensors.attitude.lateral_accel_roll_gain = 0.5;
        s.actuator.linkage.dead_time_s = 0.1;
        s.actuator.linkage.valve_deadband_rad = 0.01;
        s.actuator.linkage.compliance_rad_per_nm = 0.001;
        s.actuator.linkage.max_wheel_rate_dps = Some(15.0);
        s.actuator.linkage.shaft_torque_nm = 3.0;
        validate(&s).unwrap();
    }

    /// Caught: a dead time under half a physics step rounded to none without a word.
    #[test]
    fn a_dead_time_under_half_a_physics_step_is_refused_with_the_step() {
        let mut s = row();
        let dt_s = 1.0 / s.run.physics_hz;
        s.actuator.linkage.dead_time_s = 0.4 * dt_s;
        let (path, msg) = refusal(&s);
        assert_eq!(path, "actuator.linkage.dead_time_s");
        assert!(
            msg.contains(&format!("1 / run.physics_hz = {} s", short(dt_s))),
            "{msg}"
        );
        assert!(
            msg.contains(&format!("at least {} s", short(dt_s / 2.0))),
            "{msg}"
        );
        // Half a step rounds to one step, and 0 is no dead time: both accepted.
        s.actuator.linkage.dead_time_s = 0.5 * dt_s;
        assert_eq!(s.actuator.linkage.dead_time_steps(dt_s), 1);
        validate(&s).unwrap();
        s.actuator.linkage.dead_time_s = 0.0;
        validate(&s).unwrap();
    }

    #[test]
    fn sensor_rates_above_the_physics_rate_are_refused() {
        let mut s = row();
        s.sensors.gps.rate_hz = 1e9;
        assert_eq!(refusal(&s).0, "sensors.gps.rate_hz");
        let mut s = row();
        s.sensors.attitude.rate_hz = 200.5;
        assert_eq!(refusal(&s).0, "sensors.attitude.rate_hz");
        // Up to the physics rate, and any rate below it, whether it divides it or not: the
        // receiver samples the truth at the first step after each epoch.
        let mut s = row();
        s.sensors.gps.rate_hz = 200.0;
        s.sensors.attitude.rate_hz = 7.0;
        validate(&s).unwrap();
    }

    #[test]
    fn a_roughness_with_both_sigma_and_spectrum_or_a_wild_spectrum_is_refused() {
        let mut s = row();
        s.terrain.roughness.spectrum = Some(crate::terrain::RoughnessSpectrum {
            psd_m3: 645e-6,
            waviness: 1.24,
            min_wavelength_m: 0.5,
            max_wavelength_m: 5.0,
        });
        s.terrain.roughness.sigma_m = 0.01;
        assert_eq!(refusal(&s).0, "terrain.roughness.sigma_m");
        s.terrain.roughness.sigma_m = 0.0;
        validate(&s).unwrap();
        let mut wild = s.clone();
        wild.terrain
            .roughness
            .spectrum
            .as_mut()
            .unwrap()
            .max_wavelength_m = 0.4;
        assert_eq!(
            refusal(&wild).0,
            "terrain.roughness.spectrum.max_wavelength_m"
        );
        let mut wild = s.clone();
        wild.terrain.roughness.spectrum.as_mut().unwrap().psd_m3 = f64::NAN;
        assert_eq!(refusal(&wild).0, "terrain.roughness.spectrum.psd_m3");
        let mut none = s;
        none.terrain.roughness.waves = 0;
        assert_eq!(refusal(&none).0, "terrain.roughness.waves");
    }

    #[test]
    fn ditch_outside_the_terrain_is_refused() {
        let mut s = row();
        s.terrain.ditches.push(crate::terrain::Ditch {
            x0_m: 0.0,
            y0_m: 10.0,
            x1_m: 20.0,
            y1_m: 10.0,
            depth_m: 0.1,
            width_m: 0.5,
        });
        let (path, msg) = refusal(&s);
        assert_eq!(path, "terrain.ditches[0].x1_m");
        assert!(msg.contains("x in [-5, 15], y in [-5, 45]"), "{msg}");
    }

    #[test]
    fn field_plan_beyond_the_terrain_names_the_field_that_takes_it_out() {
        let mut s = row();
        s.controller.field.first_line_y_m = -20.0;
        assert_eq!(refusal(&s).0, "controller.field.first_line_y_m");
        let mut s = row();
        s.controller.field.row_length_m = 45.0;
        assert_eq!(refusal(&s).0, "controller.field.row_length_m");
        let mut s = row();
        s.controller.field.passes = 10;
        let (path, msg) = refusal(&s);
        assert_eq!(path, "controller.field.passes");
        // Passes 1.8 m apart to the right (east) of x = 5, the area ends at x = 15.
        assert!(msg.contains("pass 6 runs from (15.80"), "{msg}");
        assert!(
            msg.contains("6 passes of pass_spacing_m = 1.8 fit"),
            "{msg}"
        );
    }

    #[test]
    fn non_physical_machines_are_refused() {
        for (set, path) in [
            (
                (|s: &mut Scenario| s.vehicle.cg_height_m = 100.0) as fn(&mut Scenario),
                "vehicle.cg_height_m",
            ),
            (|s| s.vehicle.mass_kg = 1e-6, "vehicle.mass_kg"),
            (
                |s| s.vehicle.roll_inertia_kgm2 = 1.0,
                "vehicle.roll_inertia_kgm2",
            ),
            (|s| s.vehicle.wheelbase_m = 3.5, "vehicle.wheelbase_m"),
        ] {
            let mut s = row();
            set(&mut s);
            assert_eq!(refusal(&s).0, path);
        }
    }

    #[test]
    fn a_hardpan_too_stiff_for_the_physics_rate_is_refused() {
        let mut s = row();
        if let Ground::Paddy {
            hardpan_stiffness_n_per_m,
            ..
        } = &mut s.terrain.ground
        {
            *hardpan_stiffness_n_per_m = 1e12;
        }
        assert_eq!(refusal(&s).0, "terrain.ground.hardpan_stiffness_n_per_m");
        // Within its range, a stiff floor needs a fast enough physics step.
        if let Ground::Paddy {
            hardpan_stiffness_n_per_m,
            ..
        } = &mut s.terrain.ground
        {
            *hardpan_stiffness_n_per_m = 1e7;
        }
        let (path, msg) = refusal(&s);
        assert_eq!(path, "run.physics_hz");
        assert!(msg.contains("use at least 415 Hz"), "{msg}");
        s.run.physics_hz = 420.0;
        s.run.pot_rate_hz = 60.0;
        validate(&s).unwrap();
    }

    #[test]
    fn the_default_machine_needs_59_hz() {
        let mut s = row();
        s.run.physics_hz = 50.0;
        s.run.pot_rate_hz = 50.0;
        s.run.control_phase_s = Some(0.04);
        let (path, msg) = refusal(&s);
        assert_eq!(path, "run.physics_hz");
        assert!(msg.contains("use at least 59 Hz"), "{msg}");
        s.run.physics_hz = 100.0;
        validate(&s).unwrap();
    }
}
