//! The steering stepper motor (the paper: "a stepping motor with a reduction gear set was used to
//! rotate the shaft of steering wheel").
//!
//! A *step* here is one microstep, i.e. one STEP pulse of a microstepping driver, and every rate
//! is in microsteps per second (Hz). The driver ramps its pulse rate toward the commanded signed
//! rate within an acceleration limit; the motor follows each pulse unless the load torque exceeds
//! the torque available at the current rate, which falls about linearly from the holding torque at
//! standstill to zero at the maximum rate (domain-notes). A pulse that the rotor cannot follow is
//! a **lost step**: the position does not advance. Fractional pulses are carried from call to
//! call, so over many small `dt` the pulses emitted equal `∫ rate dt` (exactly, for the
//! piecewise-linear ramp).
//!
//! Not modelled: rotor/load inertia (lost steps under excess *acceleration*), resonance, and
//! back-driving: the steering gear is taken as irreversible enough that the aligning torque only
//! stalls the motor, it does not turn it backwards.

use serde::{Deserialize, Serialize};

use crate::error::{check, check_positive, ParamError};

/// Parameters of the stepper and its driver.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct StepperParams {
    /// Full-step angle, rad. Source: domain-notes, 1.8° per full step (200 per revolution).
    pub full_step_rad: f64,
    /// Microsteps per full step. Assumption: 8, inside the 1/2–1/32 range of common drivers
    /// (domain-notes).
    pub microsteps: u32,
    /// Pulse rate at which the available torque reaches zero, microsteps/s.
    /// Assumption: 16 000 Hz = 2 000 full steps/s = 10 rev/s (domain-notes: drivers reach
    /// thousands of steps per second; torque falls about linearly to zero at the maximum speed).
    pub max_step_rate_hz: f64,
    /// Largest change of the pulse rate, microsteps/s². Assumption: 40 000 Hz/s, full speed in
    /// 0.4 s, a conservative ramp that keeps a loaded stepper from stalling.
    pub max_accel_hz_per_s: f64,
    /// Holding torque (available torque at standstill), N·m. Assumption: 1.2 N·m, a typical
    /// NEMA-23 hybrid stepper.
    pub holding_torque_nm: f64,
}

impl Default for StepperParams {
    fn default() -> Self {
        Self {
            full_step_rad: 1.8_f64.to_radians(),
            microsteps: 8,
            max_step_rate_hz: 16_000.0,
            max_accel_hz_per_s: 40_000.0,
            holding_torque_nm: 1.2,
        }
    }
}

impl StepperParams {
    /// Check the parameters (all strictly positive).
    pub fn validate(&self) -> Result<(), ParamError> {
        check_positive("full_step_rad", self.full_step_rad)?;
        check(
            "microsteps",
            f64::from(self.microsteps),
            self.microsteps > 0,
            "must be >= 1",
        )?;
        check_positive("max_step_rate_hz", self.max_step_rate_hz)?;
        check_positive("max_accel_hz_per_s", self.max_accel_hz_per_s)?;
        check_positive("holding_torque_nm", self.holding_torque_nm)
    }

    /// Motor angle of one microstep, `full_step_rad / microsteps`, rad.
    pub fn step_angle_rad(&self) -> f64 {
        self.full_step_rad / f64::from(self.microsteps.max(1))
    }

    /// Torque available at pulse rate `rate_hz`: `T_hold · max(0, 1 − |f| / f_max)`, N·m; zero at
    /// and beyond the maximum rate.
    pub fn torque_available_nm(&self, rate_hz: f64) -> f64 {
        if self.max_step_rate_hz <= 0.0 || rate_hz.is_nan() {
            return 0.0;
        }
        self.holding_torque_nm.max(0.0) * (1.0 - rate_hz.abs() / self.max_step_rate_hz).max(0.0)
    }
}

/// What one call of [`Stepper::advance`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct StepReport {
    /// Pulses emitted by the driver in this call (signed).
    pub steps_commanded: i64,
    /// Microsteps the rotor actually moved (signed).
    pub steps_taken: i64,
    /// Pulses the rotor did not follow (load above the available torque, or an end stop).
    pub steps_lost: u64,
}

/// Snap tolerance of the pulse accumulator, microsteps: an accumulated `0.999 999 999 9` counts as
/// a whole pulse, so rounding in `rate · dt` never drops one.
const SNAP_STEPS: f64 = 1e-9;
/// Largest pulse count handled in one call (keeps the integer conversion exact).
const MAX_STEPS_PER_CALL: f64 = 1e15;

/// State of the stepper: integer microstep position, driver pulse rate, fractional pulse carry.
#[derive(Debug, Clone, PartialEq)]
pub struct Stepper {
    params: StepperParams,
    position_microsteps: i64,
    rate_hz: f64,
    fraction: f64,
    total_lost: u64,
}

impl Stepper {
    /// A stepper at position 0, at rest.
    pub fn new(params: StepperParams) -> Self {
        Self {
            params,
            position_microsteps: 0,
            rate_hz: 0.0,
            fraction: 0.0,
            total_lost: 0,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &StepperParams {
        &self.params
    }

    /// Rotor position, microsteps.
    pub fn position_microsteps(&self) -> i64 {
        self.position_microsteps
    }

    /// Rotor angle, `position · step_angle`, rad.
    pub fn angle_rad(&self) -> f64 {
        self.position_microsteps as f64 * self.params.step_angle_rad()
    }

    /// Current driver pulse rate, microsteps/s (signed).
    pub fn rate_hz(&self) -> f64 {
        self.rate_hz
    }

    /// Fractional pulse carried to the next call, microsteps (in (−1, 1)).
    pub fn pending_fraction(&self) -> f64 {
        self.fraction
    }

    /// Steps lost since creation.
    pub fn total_steps_lost(&self) -> u64 {
        self.total_lost
    }

    /// Advance by `dt_s`: ramp the pulse rate toward `commanded_rate_hz` (clamped to
    /// ±`max_step_rate_hz`) within `max_accel_hz_per_s`, emit the whole pulses of `∫ rate dt`
    /// (carrying the fraction), and move the rotor by them unless `|load_torque_nm|` exceeds the
    /// torque available at the highest rate reached in this call, in which case all of this
    /// call's pulses are lost. A non-positive or non-finite `dt_s` does nothing.
    pub fn advance(
        &mut self,
        commanded_rate_hz: f64,
        load_torque_nm: f64,
        dt_s: f64,
    ) -> StepReport {
        self.advance_within(commanded_rate_hz, load_torque_nm, dt_s, i64::MIN, i64::MAX)
    }

    /// As [`Self::advance`], with the rotor blocked outside `[min_position, max_position]`
    /// (an end stop): pulses that would take it beyond are lost.
    pub fn advance_within(
        &mut self,
        commanded_rate_hz: f64,
        load_torque_nm: f64,
        dt_s: f64,
        min_position: i64,
        max_position: i64,
    ) -> StepReport {
        if !dt_s.is_finite() || dt_s <= 0.0 {
            return StepReport::default();
        }
        let f_max = self.params.max_step_rate_hz.max(0.0);
        let target = if commanded_rate_hz.is_nan() {
            0.0
        } else {
            commanded_rate_hz.clamp(-f_max, f_max)
        };
        let accel = self.params.max_accel_hz_per_s.max(f64::MIN_POSITIVE);

        // Exact integral of the ramp: linear at `accel` until the target, then constant.
        let r0 = self.rate_hz;
        let dv = target - r0;
        let t_reach = dv.abs() / accel;
        let (r1, pulses) = if t_reach >= dt_s {
            let r1 = r0 + accel.copysign(dv) * dt_s;
            (r1, 0.5 * (r0 + r1) * dt_s)
        } else {
            (
                target,
                0.5 * (r0 + target) * t_reach + target * (dt_s - t_reach),
            )
        };
        self.rate_hz = r1;

        let acc = (self.fraction + pulses).clamp(-MAX_STEPS_PER_CALL, MAX_STEPS_PER_CALL);
        let whole = if acc >= 0.0 {
            (acc + SNAP_STEPS).floor()
        } else {
            (acc - SNAP_STEPS).ceil()
        };
        self.fraction = acc - whole;
        let n = whole as i64;
        if n == 0 {
            return StepReport::default();
        }

        let load = if load_torque_nm.is_nan() {
            0.0
        } else {
            load_torque_nm.abs()
        };
        let available = self.params.torque_available_nm(r0.abs().max(r1.abs()));
        let report = if load > available {
            StepReport {
                steps_commanded: n,
                steps_taken: 0,
                steps_lost: n.unsigned_abs(),
            }
        } else {
            let (lo, hi) = if min_position <= max_position {
                (min_position, max_position)
            } else {
                (max_position, min_position)
            };
            let old = i128::from(self.position_microsteps);
            let wanted = old + i128::from(n);
            // Clamp to the stops; if already beyond one (the limits moved), do not move further
            // out, but allow moving back. `lo.min(old) <= hi.max(old)`, so `clamp` cannot panic.
            let new = wanted.clamp(i128::from(lo).min(old), i128::from(hi).max(old));
            let taken = (new - old) as i64;
            self.position_microsteps = new as i64;
            StepReport {
                steps_commanded: n,
                steps_taken: taken,
                steps_lost: (n - taken).unsigned_abs(),
            }
        };
        self.total_lost = self.total_lost.saturating_add(report.steps_lost);
        report
    }
}
