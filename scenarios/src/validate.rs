//! Reading and checking scenarios, with the field path in every error.

use crate::scenario::Scenario;
use crate::terrain::Rect;

/// A scenario that could not be read or is not valid.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// The text is not JSON of the scenario's shape (with the path where it failed).
    #[error("{path}: {message}")]
    Syntax {
        /// Path of the field, such as `run.speed_mps` (`.` for the top level).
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
    let de = &mut serde_json::Deserializer::from_str(text);
    let scenario: Scenario =
        serde_path_to_error::deserialize(de).map_err(|e| ScenarioError::Syntax {
            path: e.path().to_string(),
            message: e.inner().to_string(),
        })?;
    validate(&scenario)?;
    Ok(scenario)
}

fn invalid(path: impl Into<String>, value: impl ToString, reason: &str) -> ScenarioError {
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

fn check_range(path: &str, value: f64, lo: f64, hi: f64) -> Result<(), ScenarioError> {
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
pub fn validate(s: &Scenario) -> Result<(), ScenarioError> {
    let t = &s.terrain;
    check_rect("terrain.area", &t.area)?;
    check_range("terrain.grid_m", t.grid_m, 0.02, 5.0)?;
    let cells = ((t.area.x1_m - t.area.x0_m) / t.grid_m) * ((t.area.y1_m - t.area.y0_m) / t.grid_m);
    if cells > 4e6 {
        return Err(invalid(
            "terrain.grid_m",
            t.grid_m,
            "gives more than 4 million cells over terrain.area: use a coarser grid",
        ));
    }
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
    }
    let r = &t.roughness;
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
    t.ground
        .validate()
        .map_err(|e| param("terrain.ground", e))?;
    for (i, sr) in t.soil_regions.iter().enumerate() {
        let p = format!("terrain.soil_regions[{i}]");
        check_rect(&format!("{p}.region"), &sr.region)?;
        sr.ground
            .validate()
            .map_err(|e| param(&format!("{p}.ground"), e))?;
    }
    check_range("terrain.water_depth_m", t.water_depth_m, 0.0, 1.0)?;

    s.vehicle.validate().map_err(|e| param("vehicle", e))?;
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
        .map_err(|e| invalid(format!("controller.{}", e.field), e.value, &e.reason))?;

    let run = &s.run;
    check_range("run.speed_mps", run.speed_mps, 0.01, 5.0)?;
    check_range("run.speed_ramp_s", run.speed_ramp_s, 0.0, 60.0)?;
    check_range("run.duration_s", run.duration_s, 0.1, 86_400.0)?;
    check_range("run.physics_hz", run.physics_hz, 20.0, 5000.0)?;
    check_range("run.control_hz", run.control_hz, 0.5, run.physics_hz)?;
    check_range(
        "run.control_phase_s",
        run.control_phase_s,
        0.0,
        1.0 / run.control_hz,
    )?;
    check_range("run.pot_rate_hz", run.pot_rate_hz, 1.0, run.physics_hz)?;
    check_range("run.start.offset_m", run.start.offset_m, -50.0, 50.0)?;
    check_range("run.start.along_m", run.start.along_m, -1e4, 1e4)?;
    check_range(
        "run.start.heading_error_deg",
        run.start.heading_error_deg,
        -180.0,
        180.0,
    )?;
    check_range(
        "run.metrics.skip_row_start_m",
        run.metrics.skip_row_start_m,
        0.0,
        1e4,
    )?;
    Ok(())
}
