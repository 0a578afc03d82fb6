//! What drives the machine in a run (`run.driver`): the real controller (the default), or
//! an open-loop program of a test rig: a front-wheel angle program, a brake on one rear
//! wheel, a rim-speed program, or a tow at the hitch with the rear wheels free-rolling.
//!
//! ```json
//! "driver": {"kind": "open_loop", "steer": {"kind": "constant", "deg": 20.0}}
//! "driver": {"kind": "open_loop", "steer": {"kind": "constant", "deg": 40.0},
//!            "brake": {"wheel": "rear_right", "fraction": 1.0}}
//! "driver": {"kind": "tow", "speed_mps": 0.7}
//! ```

use crate::validate::{check_range, invalid};
use crate::ScenarioError;
use serde::{Deserialize, Serialize};

/// What drives the machine.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
#[derive(schemars::JsonSchema)]
pub enum DriverSpec {
    /// The real controller crate, fed by the simulated sensors.
    #[default]
    Controller,
    /// An open-loop program: the steering, a brake and the rim speed follow the clock.
    OpenLoop(OpenLoopSpec),
    /// A drawbar test: a horizontal pull at the hitch holds the machine at `speed_mps`
    /// with every wheel free-rolling; the pull needed is the motion resistance.
    Tow(TowSpec),
}

impl DriverSpec {
    /// Whether this is the default (the controller), which a scenario file leaves out.
    pub fn is_controller(&self) -> bool {
        matches!(self, DriverSpec::Controller)
    }
}

/// An open-loop program.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[derive(schemars::JsonSchema)]
pub struct OpenLoopSpec {
    /// The front-wheel angle against time (default straight ahead).
    pub steer: SteerProgram,
    /// A brake on one rear wheel, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub brake: Option<BrakeSpec>,
    /// The driven wheels' rim speed against time, m/s (default `run.speed_mps` after
    /// `run.speed_ramp_s`, as the controller's runs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rim_speed: Option<SpeedProgram>,
    /// When the summary's window starts, s: what the rig measures is the steady part.
    pub settle_s: f64,
}

/// Default [`OpenLoopSpec::settle_s`] and [`TowSpec::settle_s`]. Assumption: 5 s, about
/// two time constants of the tow's speed hold and more than the stepper needs to reach
/// any angle (40° at 15°/s).
pub const DEFAULT_SETTLE_S: f64 = 5.0;

fn default_settle_s() -> f64 {
    DEFAULT_SETTLE_S
}

impl Default for OpenLoopSpec {
    fn default() -> Self {
        OpenLoopSpec {
            steer: SteerProgram::default(),
            brake: None,
            rim_speed: None,
            settle_s: DEFAULT_SETTLE_S,
        }
    }
}

/// A front-wheel angle program, degrees (positive steers right). The steering stepper
/// follows it at its own rate, as it follows the controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
#[derive(schemars::JsonSchema)]
pub enum SteerProgram {
    /// A fixed angle from the start.
    Constant {
        /// The angle, degrees.
        deg: f64,
    },
    /// `from_deg` until `at_s`, then `to_deg`.
    Step {
        /// Before the step, degrees.
        from_deg: f64,
        /// After the step, degrees.
        to_deg: f64,
        /// When, s.
        at_s: f64,
    },
    /// `from_deg` until `start_s`, linearly to `to_deg` at `end_s`, then held.
    Ramp {
        /// Before the ramp, degrees.
        from_deg: f64,
        /// After it, degrees.
        to_deg: f64,
        /// Its start, s.
        start_s: f64,
        /// Its end, s.
        end_s: f64,
    },
    /// A sine sweep from `start_s`: amplitude `amplitude_deg`, frequency rising linearly
    /// from `f0_hz` to `f1_hz` over `sweep_s` (a chirp), then held at `f1_hz`.
    Sine {
        /// Amplitude, degrees.
        amplitude_deg: f64,
        /// Starting frequency, Hz.
        f0_hz: f64,
        /// Final frequency, Hz.
        f1_hz: f64,
        /// When the sweep starts, s.
        start_s: f64,
        /// How long the frequency rises, s.
        sweep_s: f64,
    },
}

impl Default for SteerProgram {
    fn default() -> Self {
        SteerProgram::Constant { deg: 0.0 }
    }
}

impl SteerProgram {
    /// The commanded front-wheel angle at `t_s`, degrees.
    pub fn deg_at(&self, t_s: f64) -> f64 {
        match *self {
            SteerProgram::Constant { deg } => deg,
            SteerProgram::Step {
                from_deg,
                to_deg,
                at_s,
            } => {
                if t_s < at_s {
                    from_deg
                } else {
                    to_deg
                }
            }
            SteerProgram::Ramp {
                from_deg,
                to_deg,
                start_s,
                end_s,
            } => {
                let u = ((t_s - start_s) / (end_s - start_s)).clamp(0.0, 1.0);
                from_deg + (to_deg - from_deg) * u
            }
            SteerProgram::Sine {
                amplitude_deg,
                f0_hz,
                f1_hz,
                start_s,
                sweep_s,
            } => {
                let tau = t_s - start_s;
                if tau <= 0.0 {
                    return 0.0;
                }
                // Phase of a linear chirp: 2π (f0 τ + (f1 − f0) τ² / (2 T)) while it rises.
                let rising = tau.min(sweep_s);
                let phase_cycles = f0_hz * rising
                    + 0.5 * (f1_hz - f0_hz) * rising * rising / sweep_s
                    + f1_hz * (tau - rising);
                amplitude_deg * (std::f64::consts::TAU * phase_cycles).sin()
            }
        }
    }

    /// The largest magnitude the program commands, degrees.
    pub fn max_abs_deg(&self) -> f64 {
        match *self {
            SteerProgram::Constant { deg } => deg.abs(),
            SteerProgram::Step {
                from_deg, to_deg, ..
            }
            | SteerProgram::Ramp {
                from_deg, to_deg, ..
            } => from_deg.abs().max(to_deg.abs()),
            SteerProgram::Sine { amplitude_deg, .. } => amplitude_deg.abs(),
        }
    }
}

/// Which rear wheel a brake acts on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[derive(schemars::JsonSchema)]
pub enum RearWheel {
    /// The left rear wheel.
    RearLeft,
    /// The right rear wheel.
    RearRight,
}

/// A brake on one driven rear wheel: its rim speed is cut by `fraction` of what the
/// transmission gives it (1 holds the wheel still, as a one-side brake lever does).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[derive(schemars::JsonSchema)]
pub struct BrakeSpec {
    /// The braked wheel.
    pub wheel: RearWheel,
    /// Share of the rim speed taken away, in [0, 1].
    pub fraction: f64,
    /// When the brake goes on, s.
    #[serde(default)]
    pub from_s: f64,
}

/// A rim-speed program of the driven wheels, m/s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
#[derive(schemars::JsonSchema)]
pub enum SpeedProgram {
    /// A fixed rim speed from the start.
    Constant {
        /// The rim speed, m/s.
        mps: f64,
    },
    /// Rim speed held at each step's value from its time on (times increasing).
    Steps {
        /// `[time s, rim speed m/s]` pairs.
        steps: Vec<[f64; 2]>,
    },
}

impl SpeedProgram {
    /// The rim speed at `t_s`, m/s.
    pub fn mps_at(&self, t_s: f64) -> f64 {
        match self {
            SpeedProgram::Constant { mps } => *mps,
            SpeedProgram::Steps { steps } => steps
                .iter()
                .take_while(|[t, _]| *t <= t_s)
                .last()
                .map_or(0.0, |[_, v]| *v),
        }
    }
}

/// A drawbar (tow) test.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[derive(schemars::JsonSchema)]
pub struct TowSpec {
    /// The speed the pull holds, m/s.
    pub speed_mps: f64,
    /// The front wheel's fixed angle during the tow, degrees.
    #[serde(default)]
    pub steer_deg: f64,
    /// When the summary's window starts, s.
    #[serde(default = "default_settle_s")]
    pub settle_s: f64,
}

/// Check a driver for a run of `duration_s`; `max_steer_deg` is the machine's steering
/// limit.
pub fn validate_driver(
    d: &DriverSpec,
    duration_s: f64,
    max_steer_deg: f64,
) -> Result<(), ScenarioError> {
    let steer_limit = max_steer_deg;
    match d {
        DriverSpec::Controller => Ok(()),
        DriverSpec::Tow(t) => {
            check_range("run.driver.speed_mps", t.speed_mps, 0.05, 5.0)?;
            check_range("run.driver.settle_s", t.settle_s, 0.0, duration_s)?;
            check_range(
                "run.driver.steer_deg",
                t.steer_deg,
                -steer_limit,
                steer_limit,
            )
        }
        DriverSpec::OpenLoop(o) => {
            check_range("run.driver.settle_s", o.settle_s, 0.0, duration_s)?;
            let p = "run.driver.steer";
            let from_to = |from_deg: f64, to_deg: f64| {
                check_range(
                    &format!("{p}.from_deg"),
                    from_deg,
                    -steer_limit,
                    steer_limit,
                )?;
                check_range(&format!("{p}.to_deg"), to_deg, -steer_limit, steer_limit)
            };
            match o.steer {
                SteerProgram::Constant { deg } => {
                    check_range(&format!("{p}.deg"), deg, -steer_limit, steer_limit)?
                }
                SteerProgram::Step {
                    from_deg,
                    to_deg,
                    at_s,
                } => {
                    from_to(from_deg, to_deg)?;
                    check_range(&format!("{p}.at_s"), at_s, 0.0, duration_s)?;
                }
                SteerProgram::Ramp {
                    from_deg,
                    to_deg,
                    start_s,
                    end_s,
                } => {
                    from_to(from_deg, to_deg)?;
                    check_range(&format!("{p}.start_s"), start_s, 0.0, duration_s)?;
                    check_range(&format!("{p}.end_s"), end_s, start_s + 1e-3, 1e6)?;
                }
                SteerProgram::Sine {
                    amplitude_deg,
                    f0_hz,
                    f1_hz,
                    start_s,
                    sweep_s,
                } => {
                    check_range(
                        &format!("{p}.amplitude_deg"),
                        amplitude_deg,
                        0.0,
                        steer_limit,
                    )?;
                    // The stepper cannot follow much faster (a few Hz at most).
                    check_range(&format!("{p}.f0_hz"), f0_hz, 0.0, 5.0)?;
                    check_range(&format!("{p}.f1_hz"), f1_hz, 0.0, 5.0)?;
                    check_range(&format!("{p}.start_s"), start_s, 0.0, duration_s)?;
                    check_range(&format!("{p}.sweep_s"), sweep_s, 1e-3, 1e6)?;
                }
            }
            if let Some(b) = &o.brake {
                check_range("run.driver.brake.fraction", b.fraction, 0.0, 1.0)?;
                check_range("run.driver.brake.from_s", b.from_s, 0.0, duration_s)?;
            }
            match &o.rim_speed {
                None => {}
                Some(SpeedProgram::Constant { mps }) => {
                    check_range("run.driver.rim_speed.mps", *mps, -2.0, 5.0)?
                }
                Some(SpeedProgram::Steps { steps }) => {
                    if steps.is_empty() {
                        return Err(invalid(
                            "run.driver.rim_speed.steps",
                            "[]",
                            "must hold at least one [time, speed] pair",
                        ));
                    }
                    let mut last = f64::NEG_INFINITY;
                    for (i, [t, v]) in steps.iter().enumerate() {
                        check_range(
                            &format!("run.driver.rim_speed.steps[{i}][0]"),
                            *t,
                            last.max(0.0),
                            1e6,
                        )?;
                        check_range(
                            &format!("run.driver.rim_speed.steps[{i}][1]"),
                            *v,
                            -2.0,
                            5.0,
                        )?;
                        last = *t;
                    }
                }
            }
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn programs_give_their_closed_forms() {
        let s = SteerProgram::Step {
            from_deg: 0.0,
            to_deg: 10.0,
            at_s: 2.0,
        };
        assert_eq!((s.deg_at(1.999), s.deg_at(2.0)), (0.0, 10.0));
        let r = SteerProgram::Ramp {
            from_deg: -10.0,
            to_deg: 10.0,
            start_s: 1.0,
            end_s: 3.0,
        };
        assert_eq!(
            (r.deg_at(0.0), r.deg_at(2.0), r.deg_at(9.0)),
            (-10.0, 0.0, 10.0)
        );
        let c = SteerProgram::Sine {
            amplitude_deg: 5.0,
            f0_hz: 1.0,
            f1_hz: 1.0,
            start_s: 0.0,
            sweep_s: 10.0,
        };
        assert!(
            (c.deg_at(0.25) - 5.0).abs() < 1e-12,
            "a quarter period at 1 Hz"
        );
        let v = SpeedProgram::Steps {
            steps: vec![[0.0, 0.3], [5.0, 0.7]],
        };
        assert_eq!((v.mps_at(4.9), v.mps_at(5.0)), (0.3, 0.7));
    }

    #[test]
    fn a_driver_reads_from_json_and_bad_values_name_the_field() {
        let d: DriverSpec = serde_json::from_str(
            r#"{"kind": "open_loop", "steer": {"kind": "constant", "deg": 40.0},
                "brake": {"wheel": "rear_right", "fraction": 1.0}}"#,
        )
        .unwrap();
        validate_driver(&d, 60.0, 40.0).unwrap();
        let e = validate_driver(&d, 60.0, 30.0).unwrap_err().to_string();
        assert!(e.contains("run.driver.steer.deg = 40"), "{e}");
        let d: DriverSpec = serde_json::from_str(r#"{"kind": "tow", "speed_mps": 0.0}"#).unwrap();
        let e = validate_driver(&d, 60.0, 40.0).unwrap_err().to_string();
        assert!(e.contains("run.driver.speed_mps = 0"), "{e}");
        assert!(serde_json::from_str::<DriverSpec>(r#"{"kind": "tow", "sped": 1}"#).is_err());
    }
}
