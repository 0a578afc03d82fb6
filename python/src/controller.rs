//! The real guidance controller from Python: `paddysim._paddysim.Controller`, a
//! `#[pyclass]` owning a [`controller::Controller`] built from a scenario's `controller`
//! section, so that a Python program (a `paddysim serve` client, a test bench) can run the
//! very controller `paddysim run` runs, call for call.
//!
//! Its methods are the Rust controller's, one for one: `on_nmea`, `on_attitude`,
//! `on_potentiometer` and `tick`. What they return is what the native protocol's
//! `command` carries (docs/serve-protocol.md): `on_potentiometer` the `stepper` value
//! (`{"rate_hz", "direction"}`) and `tick` the command's `stepper` and `status`, so a
//! client with servo `client` sends them as they are. With the ground-speed law on
//! (`speed.enabled`), `on_wheel_speed` feeds it the wheel-speed pickup's pulses and
//! `speed()` gives its state (the share of the set speed it commands, what the client
//! sends as `speed_mps` times the set speed), apart from `tick`'s command. They are built exactly as
//! `sim/tests/serve_native.rs`'s client builds them, the client that gives `paddysim run`'s
//! bytes over the link. Numbers cross as Python floats (the same `f64`).
//!
//! Errors: a configuration that does not parse or validate, or an input the controller
//! refuses (a sentence that does not parse, a time stamp going backwards, a value that is
//! not finite), raises `ValueError` with the controller's message. A refused input changes
//! nothing, as in Rust; the simulation counts refused sentences and goes on, so a client
//! mirroring it catches the `ValueError` of `on_nmea` and `on_attitude`.

use controller::controller::{
    AttitudeSample, PotentiometerReading, RearWheel, Status, WheelSpeedReading,
};
use controller::servo::{Direction, StepperCommand};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

/// The guidance controller, configured as a scenario's `controller` section says.
#[pyclass(name = "Controller", module = "paddysim._paddysim")]
pub struct PyController {
    ctl: controller::Controller,
}

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The protocol's `stepper` value of a command: `{"rate_hz": r ≥ 0, "direction":
/// "positive" | "negative"}`, from the command's signed rate (as the link's Rust client
/// sends it: a rest is `positive`, whichever way the pin was).
fn stepper_dict<'py>(py: Python<'py>, c: &StepperCommand) -> PyResult<Bound<'py, PyDict>> {
    let c = StepperCommand::from_signed_rate_hz(c.signed_rate_hz());
    let d = PyDict::new(py);
    d.set_item("rate_hz", c.step_rate_hz)?;
    let direction = match c.direction {
        Direction::Positive => "positive",
        Direction::Negative => "negative",
    };
    d.set_item("direction", direction)?;
    Ok(d)
}

/// The protocol's `status` of a command: the fields the machine reads (mode, pass,
/// estimate, offset, target angle, steering target, brake), nothing more, since the
/// machine refuses a field it does not know.
fn status_dict<'py>(py: Python<'py>, st: &Status) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("mode", st.mode.as_str())?;
    d.set_item("pass", st.pass)?;
    d.set_item("estimate", st.estimate.map(|e| e.to_vec()))?;
    d.set_item("offset_m", st.offset_m)?;
    d.set_item("target_angle_rad", st.target_angle_rad)?;
    d.set_item("steer_target_rad", st.steer_target_rad)?;
    let brake = match st.brake {
        Some(b) => {
            let bd = PyDict::new(py);
            let wheel = match b.wheel {
                RearWheel::Left => "left",
                RearWheel::Right => "right",
            };
            bd.set_item("wheel", wheel)?;
            bd.set_item("fraction", b.fraction)?;
            Some(bd)
        }
        None => None,
    };
    d.set_item("brake", brake)?;
    Ok(d)
}

/// The ground-speed law's state at the last tick (`controller::speed::SpeedStatus`) as a
/// dict: `fraction` (the share of the set speed commanded), `demand`, `severity`, `slip`
/// (or `None`) and `phase` (`steady`, `slowing`, `holding`, `recovering`).
fn speed_dict<'py>(
    py: Python<'py>,
    s: &controller::speed::SpeedStatus,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("fraction", s.fraction)?;
    d.set_item("demand", s.demand)?;
    d.set_item("severity", s.severity)?;
    d.set_item("slip", s.slip)?;
    d.set_item("phase", s.phase.as_str())?;
    Ok(d)
}

#[pymethods]
impl PyController {
    /// `Controller(config)`: `config` is a scenario's `controller` section, as a dict or
    /// its JSON text (a field it leaves out takes its default, as in a scenario file).
    #[new]
    fn new(py: Python<'_>, config: &Bound<'_, PyAny>) -> PyResult<Self> {
        let text: String = if config.cast::<PyString>().is_ok() {
            config.extract()?
        } else if config.cast::<PyDict>().is_ok() {
            let json = py.import("json")?;
            let kwargs = PyDict::new(py);
            kwargs.set_item("allow_nan", false)?;
            json.call_method("dumps", (config,), Some(&kwargs))?
                .extract()?
        } else {
            return Err(PyTypeError::new_err(format!(
                "config must be a dict or JSON text, not {}",
                config.get_type().name()?
            )));
        };
        let cfg: controller::config::ControllerConfig = serde_json::from_str(&text)
            .map_err(|e| value_error(format!("controller configuration: {e}")))?;
        let ctl = controller::Controller::new(cfg)
            .map_err(|e| value_error(format!("controller configuration: {e}")))?;
        Ok(PyController { ctl })
    }

    /// A line from the GPS receiver (its bytes, `$GPGGA,…*hh\r\n`), received completely at
    /// `t_s`. `ValueError` for a sentence that does not parse (counted, nothing else
    /// changes) or a time stamp before the last input's.
    fn on_nmea(&mut self, t_s: f64, line: &[u8]) -> PyResult<()> {
        self.ctl.on_nmea(t_s, line).map_err(value_error)
    }

    /// An attitude sample taken at `t_s`: heading (clockwise from the sensor's zero), yaw
    /// rate (positive turning right), roll (right side down positive) and pitch (nose up).
    fn on_attitude(
        &mut self,
        t_s: f64,
        heading_rad: f64,
        yaw_rate_radps: f64,
        roll_rad: f64,
        pitch_rad: f64,
    ) -> PyResult<()> {
        let sample = AttitudeSample {
            heading_rad,
            yaw_rate_radps,
            roll_rad,
            pitch_rad,
        };
        self.ctl.on_attitude(t_s, sample).map_err(value_error)
    }

    /// A potentiometer reading (ADC counts, 0–65535) at `t_s`: the servo runs and returns
    /// the stepper command, `{"rate_hz": r, "direction": "positive" | "negative"}`.
    fn on_potentiometer<'py>(
        &mut self,
        py: Python<'py>,
        t_s: f64,
        counts: i64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let counts = u16::try_from(counts).map_err(|_| {
            value_error(format!(
                "counts = {counts}: must be an ADC reading in 0..=65535"
            ))
        })?;
        let c = self
            .ctl
            .on_potentiometer(t_s, PotentiometerReading { counts })
            .map_err(value_error)?;
        stepper_dict(py, &c)
    }

    /// The 5 Hz guidance step at `t_s`: `{"stepper": {...}, "status": {"mode", "pass",
    /// "estimate", "offset_m", "target_angle_rad", "steer_target_rad", "brake"}}`, the
    /// fields of the native protocol's `command` (without `type` and `answers`).
    fn tick<'py>(&mut self, py: Python<'py>, t_s: f64) -> PyResult<Bound<'py, PyDict>> {
        let st = self.ctl.tick(t_s).map_err(value_error)?;
        let d = PyDict::new(py);
        d.set_item("stepper", stepper_dict(py, &st.command)?)?;
        d.set_item("status", status_dict(py, &st)?)?;
        Ok(d)
    }

    /// A reading of the transmission's wheel-speed pickup at `t_s`: the pulses counted
    /// since the last reading (`speed.wheel_pulses_per_m` of rim travel each), for the
    /// ground-speed law's slip (kept only when `speed.enabled`). `ValueError` for a time
    /// stamp before the last input's or a count past 2³² − 1.
    fn on_wheel_speed(&mut self, t_s: f64, pulses: i64) -> PyResult<()> {
        let pulses = u32::try_from(pulses).map_err(|_| {
            value_error(format!(
                "pulses = {pulses}: must be a count in 0..=4294967295"
            ))
        })?;
        self.ctl
            .on_wheel_speed(t_s, WheelSpeedReading { pulses })
            .map_err(value_error)
    }

    /// The ground-speed law at the last tick: `{"fraction", "demand", "severity", "slip",
    /// "phase"}` (`fraction` the share of the set speed it commands), or `None` when
    /// `speed.enabled` is false or before its first tick with an estimate.
    fn speed<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        (self.ctl.speed_law())
            .and_then(controller::speed::SpeedLaw::status)
            .map(|s| speed_dict(py, &s))
            .transpose()
    }
}
