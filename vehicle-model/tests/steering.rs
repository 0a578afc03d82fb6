//! Steering linkage: ratio, backlash hysteresis, end stops, load on the motor.

use vehicle_model::{SteeringActuator, SteeringLinkage, StepperParams};

const DT: f64 = 1.0 / 200.0;

#[test]
fn steps_per_wheel_rad_is_ratio_over_step_angle() {
    let a = SteeringActuator::default();
    let l = SteeringLinkage::default();
    let p = StepperParams::default();
    let n = l.gear_ratio / l.shaft_to_wheel_ratio;
    assert!((l.total_ratio() - n).abs() < 1e-12);
    let expect = n * f64::from(p.microsteps) / p.full_step_rad;
    assert!((a.steps_per_wheel_rad() - expect).abs() < 1e-9);
    // 150 × 1600 microsteps per motor rev / 2π.
    assert!((a.steps_per_wheel_rad() - 150.0 * 1600.0 / std::f64::consts::TAU).abs() < 1e-9);
    // Load on the motor is the wheel torque over the total ratio.
    assert!((l.motor_load_torque_nm(150.0) - 150.0 / n).abs() < 1e-12);
}

#[test]
fn backlash_is_a_play_hysteresis() {
    let mut a = SteeringActuator::default();
    let b = a.linkage().backlash_rad;
    let rate = 2_000.0;
    // Forward: the wheel stays until the play is taken up, then lags the input by b/2.
    for _ in 0..400 {
        a.step(rate, 0.0, DT);
        let th = a.input_angle_rad();
        let expect = if th <= b / 2.0 { 0.0 } else { th - b / 2.0 };
        assert!((a.wheel_angle_rad() - expect).abs() < 1e-12, "{th}");
    }
    let w1 = a.wheel_angle_rad();
    assert!(a.input_angle_rad() > 2.0 * b);
    assert!((w1 - (a.input_angle_rad() - b / 2.0)).abs() < 1e-12);
    // Reverse: the pulse rate ramps down through zero (the input still creeps forward a little),
    // then the wheel holds at the turning point until the input has crossed the play b, and then
    // leads it by b/2: w = min(θ_peak − b/2, θ + b/2).
    let mut th_peak = a.input_angle_rad();
    let mut held = 0;
    for _ in 0..800 {
        a.step(-rate, 0.0, DT);
        let th = a.input_angle_rad();
        th_peak = th_peak.max(th);
        let expect = (th_peak - b / 2.0).min(th + b / 2.0);
        assert!((a.wheel_angle_rad() - expect).abs() < 1e-12, "{th}");
        if th < th_peak && th > th_peak - b {
            held += 1;
            assert_eq!(a.wheel_angle_rad(), th_peak - b / 2.0);
        }
    }
    assert!(held > 0, "the dead band was crossed");
    // Width of the loop: the same wheel angle is reached at inputs b apart going up and down.
    let th = a.input_angle_rad();
    assert!((a.wheel_angle_rad() - (th + b / 2.0)).abs() < 1e-12);
}

#[test]
fn end_stop_loses_steps() {
    let mut a = SteeringActuator::default();
    let max = a.linkage().max_wheel_angle_rad;
    let b = a.linkage().backlash_rad;
    let f_max = a.stepper().params().max_step_rate_hz;
    let mut lost = 0;
    for _ in 0..(20.0 / DT) as usize {
        lost += a.step(f_max, 0.0, DT).steps_lost;
    }
    assert!(lost > 0);
    assert_eq!(
        a.stepper().position_microsteps(),
        a.max_motor_position_microsteps()
    );
    assert!((a.wheel_angle_rad() - max).abs() <= 1.0 / a.steps_per_wheel_rad());
    assert!(a.wheel_angle_rad() <= max);
    assert!(a.input_angle_rad() <= max + b / 2.0);
    // And the other side.
    for _ in 0..(20.0 / DT) as usize {
        a.step(-f_max, 0.0, DT);
    }
    assert!((a.wheel_angle_rad() + max).abs() <= 1.0 / a.steps_per_wheel_rad());
}

#[test]
fn aligning_torque_stalls_the_motor_once_the_play_is_taken_up() {
    let mut a = SteeringActuator::default();
    let n = a.linkage().total_ratio();
    let hold = a.stepper().params().holding_torque_nm;
    let b = a.linkage().backlash_rad;
    let rate = 1_000.0;
    let mut lost = 0;
    for _ in 0..200 {
        lost += a.step(rate, 1.01 * hold * n, DT).steps_lost;
    }
    // Inside the play the motor is unloaded and moves; after that every pulse is lost.
    let th = a.input_angle_rad();
    let per_call = rate * DT / a.steps_per_wheel_rad();
    assert!(
        th >= b / 2.0 - 1e-12 && th <= b / 2.0 + per_call + 1e-12,
        "{th}"
    );
    assert!(a.wheel_angle_rad().abs() <= per_call);
    assert!(lost > 0);
    // A torque the motor can hold does not stall it.
    let mut a = SteeringActuator::default();
    for _ in 0..200 {
        assert_eq!(a.step(rate, 0.5 * hold * n, DT).steps_lost, 0);
    }
}
