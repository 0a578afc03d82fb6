//! From the stepper to the front wheel: reduction gear, steering box, backlash, end stops.
//!
//! The motor turns the steering-wheel shaft through a reduction gear (`gear_ratio` motor
//! revolutions per shaft revolution); the steering box turns the front wheel by
//! `shaft_to_wheel_ratio` radians per shaft radian. The total ratio, motor angle per wheel angle,
//! is `N = gear_ratio / shaft_to_wheel_ratio` (150 for the defaults). All the play of the chain is
//! lumped into one dead band of width `backlash_rad` at the wheel: the wheel follows the linkage's
//! input angle `θ` (the motor angle referred to the wheel, `θ_motor / N`) only once the play is
//! taken up, `w ← clamp(w, θ − b/2, θ + b/2)` (a "play" hysteresis operator), and it is held by
//! friction inside the band. The wheel stops at ±`max_wheel_angle_rad`; pulses that would push it
//! further are lost at the end stop.
//!
//! The load torque on the motor is the wheel's aligning/soil torque divided by the total ratio,
//! `T_motor = T_wheel / N` (ideal, lossless gearing: an assumption; friction would add to it), and
//! is zero while the play is not taken up (the wheel is then decoupled from the motor).

use serde::{Deserialize, Serialize};

use crate::error::{check_non_negative, check_positive, ParamError};
use crate::stepper::{StepReport, Stepper, StepperParams};

/// The mechanical chain between the stepper and the front wheel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct SteeringLinkage {
    /// Motor revolutions per steering-shaft revolution. Assumption: 10:1, a reduction that lets a
    /// ~1 N·m stepper turn a power-assisted steering wheel (the paper: "a stepping motor with a
    /// reduction gear set"; the ratio is not given).
    pub gear_ratio: f64,
    /// Front-wheel angle per steering-shaft angle. Assumption: 1/15, like a small vehicle's
    /// steering box (40° at the wheel = 600° = 1.7 turns of the steering wheel).
    pub shaft_to_wheel_ratio: f64,
    /// Total play of the chain, referred to the wheel, rad. Assumption: 0.5° (7.5° at the steering
    /// wheel), a worn but serviceable machine; AgOpenGPS users ask simulators to emulate this
    /// dead band (domain-notes).
    pub backlash_rad: f64,
    /// Mechanical end stop of the front wheel, rad (either side). Assumption: 40°, the same as
    /// [`crate::vehicle::VehicleParams::max_steer_rad`] (Nagasaka et al. 2004 steered 40° in
    /// headland turns).
    pub max_wheel_angle_rad: f64,
}

impl Default for SteeringLinkage {
    fn default() -> Self {
        Self {
            gear_ratio: 10.0,
            shaft_to_wheel_ratio: 1.0 / 15.0,
            backlash_rad: 0.5_f64.to_radians(),
            max_wheel_angle_rad: 40.0_f64.to_radians(),
        }
    }
}

impl SteeringLinkage {
    /// Check the parameters.
    pub fn validate(&self) -> Result<(), ParamError> {
        check_positive("gear_ratio", self.gear_ratio)?;
        check_positive("shaft_to_wheel_ratio", self.shaft_to_wheel_ratio)?;
        check_non_negative("backlash_rad", self.backlash_rad)?;
        check_positive("max_wheel_angle_rad", self.max_wheel_angle_rad)
    }

    /// Motor angle per wheel angle, `N = gear_ratio / shaft_to_wheel_ratio` (150 for the
    /// defaults); guarded to be positive.
    pub fn total_ratio(&self) -> f64 {
        let n = self.gear_ratio / self.shaft_to_wheel_ratio;
        if n.is_finite() && n > 0.0 {
            n
        } else {
            1.0
        }
    }

    /// Load torque on the motor for a torque `wheel_torque_nm` about the wheel's steering axis,
    /// `T / N`, N·m (ideal gearing).
    pub fn motor_load_torque_nm(&self, wheel_torque_nm: f64) -> f64 {
        wheel_torque_nm / self.total_ratio()
    }
}

/// The steering actuator: stepper, linkage and the front-wheel angle.
#[derive(Debug, Clone, PartialEq)]
pub struct SteeringActuator {
    stepper: Stepper,
    linkage: SteeringLinkage,
    wheel_angle_rad: f64,
}

impl Default for SteeringActuator {
    fn default() -> Self {
        Self::new(StepperParams::default(), SteeringLinkage::default())
    }
}

impl SteeringActuator {
    /// An actuator with the wheel straight, the motor at 0 and the play centred.
    pub fn new(stepper: StepperParams, linkage: SteeringLinkage) -> Self {
        Self {
            stepper: Stepper::new(stepper),
            linkage,
            wheel_angle_rad: 0.0,
        }
    }

    /// The stepper (position, rate, lost steps).
    pub fn stepper(&self) -> &Stepper {
        &self.stepper
    }

    /// The linkage parameters.
    pub fn linkage(&self) -> &SteeringLinkage {
        &self.linkage
    }

    /// Front-wheel angle, rad.
    pub fn wheel_angle_rad(&self) -> f64 {
        self.wheel_angle_rad
    }

    /// The linkage's input angle referred to the wheel, `θ_motor / N`, rad: where the wheel would
    /// be without backlash.
    pub fn input_angle_rad(&self) -> f64 {
        self.stepper.angle_rad() / self.linkage.total_ratio()
    }

    /// Microsteps per radian of front-wheel angle, `N / step_angle`. For the defaults:
    /// `150 / (1.8°/8) = 150 · 1600 / 2π ≈ 38 197` microsteps/rad (≈ 667 per degree). The
    /// controller's servo converts a wheel-rate demand to a pulse rate with it.
    pub fn steps_per_wheel_rad(&self) -> f64 {
        self.linkage.total_ratio() / self.stepper.params().step_angle_rad()
    }

    /// Whether the play is taken up (the wheel touches the linkage on one side).
    pub fn play_taken_up(&self) -> bool {
        let half = 0.5 * self.linkage.backlash_rad.max(0.0);
        (self.input_angle_rad() - self.wheel_angle_rad).abs() >= half - 1e-12
    }

    /// Motor position at the end stop, microsteps: the largest position whose input angle does
    /// not exceed `max_wheel_angle + backlash/2` (the wheel then sits on the stop).
    pub fn max_motor_position_microsteps(&self) -> i64 {
        let limit = self.linkage.max_wheel_angle_rad.max(0.0) + 0.5 * self.linkage.backlash_rad;
        let p = (limit * self.steps_per_wheel_rad()).floor();
        if p.is_finite() {
            p as i64
        } else {
            0
        }
    }

    /// Advance by `dt_s` with the stepper commanded at `commanded_rate_hz` (microsteps/s, signed)
    /// and `aligning_torque_nm` about the wheel's steering axis. The motor load is
    /// `aligning_torque / N` when the play is taken up, else 0; the wheel follows through the
    /// backlash; pulses driving into an end stop are lost.
    pub fn step(
        &mut self,
        commanded_rate_hz: f64,
        aligning_torque_nm: f64,
        dt_s: f64,
    ) -> StepReport {
        let load = if self.play_taken_up() {
            self.linkage.motor_load_torque_nm(aligning_torque_nm)
        } else {
            0.0
        };
        let max_pos = self.max_motor_position_microsteps();
        let report = self
            .stepper
            .advance_within(commanded_rate_hz, load, dt_s, -max_pos, max_pos);
        let theta = self.input_angle_rad();
        let half = 0.5 * self.linkage.backlash_rad.max(0.0);
        let max_w = self.linkage.max_wheel_angle_rad.max(0.0);
        self.wheel_angle_rad = self
            .wheel_angle_rad
            .clamp(theta - half, theta + half)
            .clamp(-max_w, max_w);
        report
    }
}
