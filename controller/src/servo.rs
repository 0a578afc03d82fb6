//! The steering servo: the paper's third ECU, which turns the target front-wheel angle and
//! the potentiometer reading into stepper commands.
//!
//! A proportional law on the angle error in steps, with a deadband (so the motor rests when
//! the wheel is close enough instead of hunting over the potentiometer's noise), a rate
//! limit, an acceleration limit, and a braking limit `|rate| ≤ √(2·a·|error|)` so the motor
//! can always stop at the target without overshoot.

/// Which way the stepper turns. `Positive` steps increase the front-wheel angle (right).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Direction {
    /// Towards larger (right) angles.
    Positive,
    /// Towards smaller (left) angles.
    Negative,
}

/// A command to the stepper driver, held until the next one.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct StepperCommand {
    /// Direction pin.
    pub direction: Direction,
    /// Step pulse rate, steps per second, never negative.
    pub step_rate_hz: f64,
}

impl StepperCommand {
    /// The motor at rest.
    pub const STOP: StepperCommand = StepperCommand {
        direction: Direction::Positive,
        step_rate_hz: 0.0,
    };

    /// The signed rate: positive for [`Direction::Positive`].
    pub fn signed_rate_hz(&self) -> f64 {
        match self.direction {
            Direction::Positive => self.step_rate_hz,
            Direction::Negative => -self.step_rate_hz,
        }
    }

    /// A command from a signed rate.
    pub fn from_signed_rate_hz(rate_hz: f64) -> Self {
        StepperCommand {
            direction: if rate_hz < 0.0 {
                Direction::Negative
            } else {
                Direction::Positive
            },
            step_rate_hz: rate_hz.abs(),
        }
    }
}

/// Servo parameters, in SI units (converted from [`crate::config::ServoConfig`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoParams {
    /// Stepper steps per radian of front-wheel angle.
    pub steps_per_wheel_rad: f64,
    /// Deadband, radians.
    pub deadband_rad: f64,
    /// Proportional gain, 1/s.
    pub gain_per_s: f64,
    /// Rate limit, steps/s.
    pub max_rate_hz: f64,
    /// Acceleration limit, steps/s².
    pub max_accel_hz_per_s: f64,
}

/// The servo's state: the rate last commanded and when.
#[derive(Debug, Clone, PartialEq)]
pub struct SteeringServo {
    params: ServoParams,
    rate_hz: f64,
    last_t_s: Option<f64>,
}

impl SteeringServo {
    /// At rest.
    pub fn new(params: ServoParams) -> Self {
        SteeringServo {
            params,
            rate_hz: 0.0,
            last_t_s: None,
        }
    }

    /// The rate last commanded, signed, steps/s.
    pub fn rate_hz(&self) -> f64 {
        self.rate_hz
    }

    /// New command at `t_s` for a target and a measured front-wheel angle.
    pub fn update(&mut self, t_s: f64, target_rad: f64, measured_rad: f64) -> StepperCommand {
        let p = self.params;
        let dt = match self.last_t_s {
            Some(last) if t_s > last => t_s - last,
            _ => 0.0,
        };
        self.last_t_s = Some(t_s);
        let error_rad = target_rad - measured_rad;
        let desired_hz = if !error_rad.is_finite() || error_rad.abs() <= p.deadband_rad {
            0.0
        } else {
            let error_steps = error_rad * p.steps_per_wheel_rad;
            let braking_hz = (2.0 * p.max_accel_hz_per_s * error_steps.abs()).sqrt();
            let limit = p.max_rate_hz.min(braking_hz);
            (p.gain_per_s * error_steps).clamp(-limit, limit)
        };
        // The acceleration limit: the first command after start may only step off to
        // the rate reached within one nominal ECU period (10 ms).
        let dv_max = p.max_accel_hz_per_s * if dt > 0.0 { dt } else { 0.01 };
        self.rate_hz += (desired_hz - self.rate_hz).clamp(-dv_max, dv_max);
        StepperCommand::from_signed_rate_hz(self.rate_hz)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn params() -> ServoParams {
        ServoParams {
            steps_per_wheel_rad: 38_197.0,
            deadband_rad: 0.3f64.to_radians(),
            gain_per_s: 8.0,
            max_rate_hz: 8_000.0,
            max_accel_hz_per_s: 40_000.0,
        }
    }

    #[test]
    fn inside_the_deadband_the_motor_rests() {
        let mut s = SteeringServo::new(params());
        let c = s.update(0.0, 0.1, 0.1 + 0.2f64.to_radians());
        assert_eq!(c.step_rate_hz, 0.0);
    }

    #[test]
    fn direction_follows_the_error() {
        let mut s = SteeringServo::new(params());
        assert_eq!(s.update(0.0, 0.1, 0.0).direction, Direction::Positive);
        let mut s = SteeringServo::new(params());
        assert_eq!(s.update(0.0, -0.1, 0.0).direction, Direction::Negative);
    }

    #[test]
    fn rate_and_acceleration_limits_hold() {
        let mut s = SteeringServo::new(params());
        let mut last = 0.0;
        for k in 0..200 {
            let t = f64::from(k) * 0.01;
            let c = s.update(t, 0.5, 0.0);
            assert!(c.step_rate_hz <= 8_000.0 + 1e-9);
            assert!((c.signed_rate_hz() - last).abs() <= 40_000.0 * 0.01 + 1e-9);
            last = c.signed_rate_hz();
        }
        assert!(
            (last - 8_000.0).abs() < 1e-9,
            "reaches the rate limit on a big error"
        );
    }

    #[test]
    fn closes_on_a_simulated_wheel_without_overshoot() {
        // An ideal stepper: the wheel moves by exactly the commanded steps.
        let p = params();
        let mut s = SteeringServo::new(p);
        let mut wheel_rad = 0.0f64;
        let target = 10f64.to_radians();
        let dt = 0.01;
        let mut max_wheel: f64 = 0.0;
        for k in 0..300 {
            let c = s.update(f64::from(k) * dt, target, wheel_rad);
            wheel_rad += c.signed_rate_hz() * dt / p.steps_per_wheel_rad;
            max_wheel = max_wheel.max(wheel_rad);
        }
        assert!((wheel_rad - target).abs() <= p.deadband_rad + 1e-3);
        assert!(
            max_wheel <= target + p.deadband_rad + 1e-3,
            "overshoot {max_wheel}"
        );
    }

    proptest! {
        #[test]
        fn never_exceeds_the_rate_limit(
            inputs in proptest::collection::vec((-1.0f64..1.0, -1.0f64..1.0), 1..100)
        ) {
            let mut s = SteeringServo::new(params());
            for (k, (target, measured)) in inputs.into_iter().enumerate() {
                let c = s.update(k as f64 * 0.02, target, measured);
                prop_assert!(c.step_rate_hz >= 0.0 && c.step_rate_hz <= 8_000.0 + 1e-9);
            }
        }
    }
}
