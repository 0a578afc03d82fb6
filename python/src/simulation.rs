//! The steppable closed loop from Python: `paddysim._paddysim.Simulation`, a `#[pyclass]`
//! owning the Rust [`Simulation`], and [`PyDriver`], a Python callable as the machine's
//! controller.
//!
//! # A Python driver
//! A [`PyDriver`] receives the events the real controller receives, buffered in Rust
//! between control ticks: GGA sentences (the bytes, stamped with their arrival time),
//! attitude samples and potentiometer readings. At each control tick (the controller's
//! 5 Hz, at the same instants) the callable is called once, with the GIL, with a dict of
//! the events since the last tick:
//!
//! ```text
//! {"t_s": t,
//!  "nmea": [(arrival_s, b"$GPGGA,..."), ...],
//!  "attitude": [(t_s, heading_rad, yaw_rate_radps, roll_rad, pitch_rad), ...],
//!  "pot": [(t_s, counts), ...]}
//! ```
//!
//! It returns one of
//! - `{"steer_target_rad": x}`: the front-wheel angle to drive to; the machine's own
//!   steering servo (`controller::servo::SteeringServo` with the scenario's
//!   `controller.servo`, as the real controller and the open-loop rigs use it) turns it
//!   into stepper commands at once from the last potentiometer reading and then at every
//!   reading until the next tick;
//! - `{"steer_rate_radps": w}`: a front-wheel angle rate, converted with
//!   `controller.servo.steps_per_wheel_rad` into a step rate (limited to the servo's
//!   `max_rate_hz`, as the servo never commands more) held until the next tick.
//!
//! Until the first tick the stepper rests. Anything else returned raises: `TypeError` for
//! a value that is not a dict or a number, `PaddysimError` for a missing, unknown or
//! doubled key or a value that is not finite, the message naming the key and the value.
//! An exception in the callable (or a bad return) stops the simulation: the step it
//! happened in completes with the previous command, `step` raises the exception, and every
//! later `step` raises `PaddysimError`. The callable is all the driver knows, so the run is
//! as deterministic as it is.
//!
//! A Python driver has no mode, pass or estimate: the log's `mode` is empty and its `pass`
//! 0, and the summary's metrics are taken along the first row (past its first
//! `run.metrics.skip_row_start_m`, up to the row's end, `MetricsWindow::Rows`); the log's
//! `true_offset_m` (from pass 0's line) covers the rest of the run.

use crate::{columns, columns_dict, json_error, paddysim_error, scenario_error, summary_json};
use controller::controller::{AttitudeSample, PotentiometerReading};
use controller::servo::SteeringServo;
use pyo3::exceptions::{PyRuntimeError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyList};
use scenarios::Scenario;
use sim::world::driver::{Driver, DriverTick};
use sim::world::run::RunError;
use sim::world::simulation::Simulation;
use std::sync::{Arc, Mutex, MutexGuard};

/// Physics steps run between two looks for Ctrl-C (and, with no Python driver, between
/// two releases of the GIL).
const CHUNK: u64 = 1000;

/// The key of a target angle in a driver's return value.
const TARGET_KEY: &str = "steer_target_rad";
/// The key of an angle rate in a driver's return value.
const RATE_KEY: &str = "steer_rate_radps";

/// What the Python driver last asked for.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Command {
    /// Nothing yet: the stepper rests.
    None,
    /// A front-wheel angle for the servo, rad.
    Target(f64),
    /// A step rate, signed steps/s.
    Rate(f64),
}

/// Where the driver leaves the exception that stopped it, for `step` to raise.
type Raised = Arc<Mutex<Option<PyErr>>>;

fn lock(slot: &Raised) -> MutexGuard<'_, Option<PyErr>> {
    slot.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// A Python callable as the machine's controller (see the module's documentation).
pub struct PyDriver {
    callable: Py<PyAny>,
    nmea: Vec<(f64, Vec<u8>)>,
    attitude: Vec<(f64, AttitudeSample)>,
    pot: Vec<(f64, u16)>,
    servo: SteeringServo,
    pot_zero_counts: f64,
    pot_rad_per_count: f64,
    steps_per_wheel_rad: f64,
    max_rate_hz: f64,
    command: Command,
    command_hz: f64,
    measured_rad: Option<f64>,
    raised: Raised,
}

impl PyDriver {
    /// `callable` driving a machine of scenario `s`; an exception it raises is left in
    /// `raised`.
    pub fn new(s: &Scenario, callable: Py<PyAny>, raised: Raised) -> Self {
        let servo = &s.controller.servo;
        PyDriver {
            callable,
            nmea: Vec::new(),
            attitude: Vec::new(),
            pot: Vec::new(),
            servo: SteeringServo::new(servo.params()),
            pot_zero_counts: servo.pot_zero_counts,
            pot_rad_per_count: servo.pot_rad_per_count,
            steps_per_wheel_rad: servo.steps_per_wheel_rad,
            max_rate_hz: servo.max_rate_hz,
            command: Command::None,
            command_hz: 0.0,
            measured_rad: None,
            raised,
        }
    }

    /// The servo's command towards the target, from the last potentiometer reading.
    fn servo_hz(&mut self, t_s: f64) -> f64 {
        match (self.command, self.measured_rad) {
            (Command::Target(target), Some(angle)) => {
                self.servo.update(t_s, target, angle).signed_rate_hz()
            }
            (Command::Rate(hz), _) => hz,
            _ => self.command_hz,
        }
    }

    /// The events since the last tick as the callable's argument (the buffers emptied).
    fn events<'py>(&mut self, py: Python<'py>, t_s: f64) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("t_s", t_s)?;
        let nmea = PyList::new(
            py,
            self.nmea.drain(..).map(|(t, s)| (t, PyBytes::new(py, &s))),
        )?;
        d.set_item("nmea", nmea)?;
        let attitude = PyList::new(
            py,
            self.attitude
                .drain(..)
                .map(|(t, a)| (t, a.heading_rad, a.yaw_rate_radps, a.roll_rad, a.pitch_rad)),
        )?;
        d.set_item("attitude", attitude)?;
        d.set_item("pot", PyList::new(py, self.pot.drain(..))?)?;
        Ok(d)
    }

    /// Call the callable and read its answer.
    fn call(&mut self, py: Python<'_>, t_s: f64) -> PyResult<Command> {
        let events = self.events(py, t_s)?;
        let answer = self.callable.bind(py).call1((events,))?;
        parse_command(py, &answer, self.steps_per_wheel_rad, self.max_rate_hz)
    }
}

/// A driver's return value as a command (see the module's documentation).
fn parse_command(
    py: Python<'_>,
    answer: &Bound<'_, PyAny>,
    steps_per_wheel_rad: f64,
    max_rate_hz: f64,
) -> PyResult<Command> {
    let expected = format!("{{'{TARGET_KEY}': x}} or {{'{RATE_KEY}': w}}");
    let Ok(d) = answer.cast::<PyDict>() else {
        return Err(PyTypeError::new_err(format!(
            "the driver must return {expected}, not {} {}",
            answer.get_type().name()?,
            answer.repr()?
        )));
    };
    let mut found: Option<(String, Bound<'_, PyAny>)> = None;
    for (key, value) in d.iter() {
        let name: String = match key.extract() {
            Ok(k) if k == TARGET_KEY || k == RATE_KEY => k,
            _ => {
                return Err(paddysim_error(
                    py,
                    format!(
                        "the driver returned the key {}: it must return {expected}",
                        key.repr()?
                    ),
                ))
            }
        };
        if let Some((first, _)) = &found {
            return Err(paddysim_error(
                py,
                format!("the driver returned both {first} and {name}: give one, {expected}"),
            ));
        }
        found = Some((name, value));
    }
    let Some((key, value)) = found else {
        return Err(paddysim_error(
            py,
            format!("the driver returned an empty dict: it must return {expected}"),
        ));
    };
    let number = if value.is_instance_of::<PyBool>() {
        None
    } else {
        value.extract::<f64>().ok()
    };
    let Some(x) = number else {
        return Err(PyTypeError::new_err(format!(
            "the driver returned {key} = {} ({}): it must be a number",
            value.repr()?,
            value.get_type().name()?
        )));
    };
    if !x.is_finite() {
        return Err(paddysim_error(
            py,
            format!(
                "the driver returned {key} = {}: it must be finite",
                value.repr()?
            ),
        ));
    }
    Ok(if key == TARGET_KEY {
        Command::Target(x)
    } else {
        Command::Rate((x * steps_per_wheel_rad).clamp(-max_rate_hz, max_rate_hz))
    })
}

impl Driver for PyDriver {
    fn on_nmea(&mut self, t_s: f64, sentence: &[u8]) -> Result<(), String> {
        self.nmea.push((t_s, sentence.to_vec()));
        Ok(())
    }

    fn on_attitude(&mut self, t_s: f64, sample: AttitudeSample) -> Result<(), String> {
        self.attitude.push((t_s, sample));
        Ok(())
    }

    fn on_potentiometer(&mut self, t_s: f64, reading: PotentiometerReading) -> Result<f64, String> {
        self.pot.push((t_s, reading.counts));
        self.measured_rad =
            Some((f64::from(reading.counts) - self.pot_zero_counts) * self.pot_rad_per_count);
        self.command_hz = self.servo_hz(t_s);
        Ok(self.command_hz)
    }

    fn tick(&mut self, t_s: f64) -> Result<DriverTick, String> {
        if lock(&self.raised).is_some() {
            return Err("the driver raised".into());
        }
        match Python::attach(|py| self.call(py, t_s)) {
            Ok(command) => self.command = command,
            Err(e) => {
                *lock(&self.raised) = Some(e);
                return Err("the driver raised".into());
            }
        }
        self.command_hz = self.servo_hz(t_s);
        let measured = self.measured_rad.unwrap_or(0.0);
        Ok(DriverTick {
            status: None,
            steer_target_rad: match self.command {
                Command::Target(x) => x,
                Command::Rate(_) | Command::None => measured,
            },
            step_rate_hz: self.command_hz,
        })
    }
}

/// The native `Simulation` (`paddysim.Simulation` wraps it): a run stepped from Python.
#[pyclass(name = "Simulation", module = "paddysim._paddysim")]
pub struct PySimulation {
    /// The run; `None` once finished. (A `Mutex` makes the class `Sync`, as a `pyclass`
    /// must be; the driver trait is `Send` only. It is never contended: `&mut self`.)
    sim: Mutex<Option<Simulation>>,
    /// The scenario in full, as JSON.
    scenario_json: String,
    /// With a Python driver, where it leaves an exception.
    raised: Option<Raised>,
    /// Why the run stopped early (its driver raised), for every later call.
    failed: Option<String>,
    /// The physics rate, Hz: the steps done are told by the time.
    physics_hz: f64,
}

impl PySimulation {
    fn sim(&mut self, py: Python<'_>) -> PyResult<&mut Simulation> {
        self.sim
            .get_mut()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
            .as_mut()
            .ok_or_else(|| paddysim_error(py, "this simulation is finished"))
    }

    /// Up to `n` steps (fewer when the run ends): the physics steps done (the last call
    /// of a run that ends at a control tick, its plan finished, does none).
    fn advance(&mut self, py: Python<'_>, n: u64) -> PyResult<u64> {
        if let Some(why) = &self.failed {
            return Err(paddysim_error(py, why.clone()));
        }
        let raised = self.raised.clone();
        let hz = self.physics_hz;
        let sim = self.sim(py)?;
        // `time_s` is `k · (1 / physics_hz)`: it gives back `k` exactly once rounded.
        let k = |sim: &Simulation| (sim.time_s() * hz).round() as u64;
        let k0 = k(sim);
        let mut calls = 0u64;
        while calls < n && !sim.done() {
            let chunk = CHUNK.min(n - calls);
            let result = match &raised {
                None => crate::detached(py, || steps(sim, chunk, None)),
                Some(slot) => catch(|| steps(sim, chunk, Some(slot))),
            };
            match result {
                Ok(c) => calls += c,
                Err(panic) => {
                    let why = format!("the run panicked: {panic}");
                    self.failed = Some(why.clone());
                    return Err(paddysim_error(py, why));
                }
            }
            if let Some(slot) = &raised {
                if let Some(e) = lock(slot).take() {
                    self.failed = Some(format!(
                        "the simulation stopped at t = {:.3} s: its driver raised {e}",
                        sim.time_s()
                    ));
                    return Err(e);
                }
            }
            py.check_signals()?;
        }
        Ok(k(sim) - k0)
    }
}

/// `slf` borrowed for one of its methods. While it steps with a Python driver, `step`
/// holds the borrow, so a driver that calls back into the same Simulation (its `state`,
/// `step`, `finish`…) cannot have it: say so, rather than PyO3's "Already borrowed".
fn borrowed<'py>(slf: &Bound<'py, PySimulation>) -> PyResult<PyRefMut<'py, PySimulation>> {
    slf.try_borrow_mut().map_err(|_| {
        PyRuntimeError::new_err(
            "a driver callback cannot call into its own Simulation (it is in the middle of \
             a step): use the events the driver is given, and read the Simulation's state \
             between steps",
        )
    })
}

/// `f` with a panic caught and returned as its message.
fn catch<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f))
        .map_err(|p| crate::panic_message(p.as_ref()))
}

/// Up to `n` calls of [`Simulation::step`], stopping early at the run's end or when the
/// driver left an exception in `raised`: the calls made.
fn steps(sim: &mut Simulation, n: u64, raised: Option<&Raised>) -> u64 {
    let mut done = 0;
    while done < n && !sim.done() {
        sim.step();
        done += 1;
        if raised.is_some_and(|slot| lock(slot).is_some()) {
            break;
        }
    }
    done
}

#[pymethods]
impl PySimulation {
    /// A run of `scenario` (a built-in name or a file, or its JSON text when `is_json`)
    /// with `seed`, driven by the scenario's `run.driver` (the real controller) when
    /// `driver` is `None`, else by the callable `driver`; `log` keeps every tick.
    #[new]
    #[pyo3(signature = (scenario, is_json, seed, driver=None, log=false))]
    fn new(
        py: Python<'_>,
        scenario: &str,
        is_json: bool,
        seed: u64,
        driver: Option<Py<PyAny>>,
        log: bool,
    ) -> PyResult<Self> {
        let s = if is_json {
            crate::scenario_from_json(py, scenario)?
        } else {
            crate::resolve(py, scenario)?
        };
        let (built, raised) = match driver {
            None => (Simulation::new(&s, seed, log), None),
            Some(callable) => {
                if !callable.bind(py).is_callable() {
                    return Err(PyTypeError::new_err(format!(
                        "driver must be a callable or None, not {}",
                        callable.bind(py).get_type().name()?
                    )));
                }
                let raised: Raised = Arc::new(Mutex::new(None));
                let d = PyDriver::new(&s, callable, raised.clone());
                (
                    Simulation::with_driver(&s, seed, log, Box::new(d)),
                    Some(raised),
                )
            }
        };
        let sim = match built {
            Ok(sim) => sim,
            Err(RunError::Scenario(e)) => return Err(scenario_error(py, &e, None)),
            Err(e) => return Err(paddysim_error(py, e.to_string())),
        };
        Ok(PySimulation {
            sim: Mutex::new(Some(sim)),
            scenario_json: serde_json::to_string(&s).map_err(|e| json_error(py, e))?,
            raised,
            failed: None,
            physics_hz: s.run.physics_hz,
        })
    }

    /// Advance up to `n` physics steps (fewer when the run ends); the steps done. With no
    /// Python driver the GIL is released while Rust steps (and taken back every 1000 steps
    /// to look for Ctrl-C).
    #[pyo3(signature = (n=1))]
    fn step(slf: &Bound<'_, Self>, n: u64) -> PyResult<u64> {
        borrowed(slf)?.advance(slf.py(), n)
    }

    /// Step to the end of the run; the steps done.
    fn run(slf: &Bound<'_, Self>) -> PyResult<u64> {
        borrowed(slf)?.advance(slf.py(), u64::MAX)
    }

    /// Whether the run is over (its duration, its plan finished, the divergence guard, or
    /// finished).
    #[getter]
    fn done(slf: &Bound<'_, Self>) -> PyResult<bool> {
        Ok(borrowed(slf)?
            .sim
            .get_mut()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
            .as_ref()
            .is_none_or(Simulation::done))
    }

    /// Simulated time, s.
    #[getter]
    fn time_s(slf: &Bound<'_, Self>) -> PyResult<f64> {
        Ok(borrowed(slf)?.sim(slf.py())?.time_s())
    }

    /// The scenario in full, as JSON.
    #[getter]
    fn scenario_json(slf: &Bound<'_, Self>) -> PyResult<String> {
        Ok(borrowed(slf)?.scenario_json.clone())
    }

    /// The true state now, as a dict (see `paddysim.Simulation.state`).
    #[getter]
    fn state<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyDict>> {
        let py = slf.py();
        let st = borrowed(slf)?.sim(py)?.state();
        let c = &st.chassis;
        let d = PyDict::new(py);
        d.set_item("t_s", st.t_s)?;
        d.set_item("x_m", st.reference_m[0])?;
        d.set_item("y_m", st.reference_m[1])?;
        d.set_item("heading_rad", c.heading_rad)?;
        d.set_item("roll_rad", c.roll_rad)?;
        d.set_item("pitch_rad", c.pitch_rad)?;
        d.set_item("speed_mps", c.velocity_mps.xy().norm())?;
        d.set_item("yaw_rate_radps", c.yaw_rate_radps)?;
        d.set_item("wheel_angle_rad", st.wheel_angle_rad)?;
        d.set_item("tow_n", st.tow_n)?;
        let wheels = PyList::empty(py);
        for w in &st.wheels {
            let wd = PyDict::new(py);
            wd.set_item("sinkage_m", w.sinkage_m)?;
            wd.set_item("normal_n", w.forces.normal_n)?;
            wd.set_item("long_n", w.forces.long_n)?;
            wd.set_item("lat_n", w.forces.lat_n)?;
            wd.set_item("resistance_n", w.forces.rolling_resistance_n)?;
            wd.set_item("slip", w.forces.slip)?;
            wd.set_item("slip_angle_rad", w.forces.slip_angle_rad)?;
            wheels.append(wd)?;
        }
        d.set_item("wheels", wheels)?;
        Ok(d)
    }

    /// End the run (at its end or before): the summary exactly as `summary.json` holds it
    /// (less the final newline) and, when it kept them, the ticks as a dict of columns.
    /// The simulation can do nothing more afterwards.
    fn finish<'py>(slf: &Bound<'py, Self>) -> PyResult<(String, Option<Bound<'py, PyDict>>)> {
        let py = slf.py();
        let sim = borrowed(slf)?
            .sim
            .get_mut()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
            .take()
            .ok_or_else(|| paddysim_error(py, "this simulation is finished"))?;
        let out = crate::detached(py, || {
            let out = sim.finish();
            let cols = out.ticks.as_deref().map(columns);
            (out.summary, cols)
        })
        .map_err(|p| paddysim_error(py, format!("finishing panicked: {p}")))?;
        let (summary, cols) = out;
        let summary = summary_json(&summary).map_err(|e| json_error(py, e))?;
        let log = cols.map(|cols| columns_dict(py, cols)).transpose()?;
        Ok((summary, log))
    }
}
