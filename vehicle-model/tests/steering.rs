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

// The power steering's timing elements (issue 25), each against its closed form.

/// An actuator stepped every `DT` with `linkage`, no backlash unless the edit sets one.
fn actuator(edit: impl FnOnce(&mut SteeringLinkage)) -> SteeringActuator {
    let mut l = SteeringLinkage {
        backlash_rad: 0.0,
        ..SteeringLinkage::default()
    };
    edit(&mut l);
    assert_eq!(l.validate(), Ok(()));
    SteeringActuator::new(StepperParams::default(), l, DT)
}

#[test]
fn dead_time_shifts_the_wheel_by_whole_physics_steps() {
    // 0.052 s at 5 ms: round(10.4) = 10 steps.
    for (dead_s, steps) in [
        (0.05, 10usize),
        (0.052, 10),
        (0.0, 0),
        (0.0024, 0),
        (0.0026, 1),
    ] {
        let mut a = actuator(|l| l.dead_time_s = dead_s);
        assert_eq!(a.linkage().dead_time_steps(DT), steps);
        let mut inputs = Vec::new();
        for k in 0..300 {
            // A step of the command at k = 20, then a reversal: the input's whole shape.
            let rate = match k {
                0..20 => 0.0,
                20..150 => 3_000.0,
                _ => -3_000.0,
            };
            a.step(rate, 0.0, DT);
            inputs.push(a.input_angle_rad());
            let expect = if k >= steps { inputs[k - steps] } else { 0.0 };
            assert_eq!(a.wheel_angle_rad(), expect, "dead {dead_s} s, step {k}");
        }
    }
}

#[test]
fn dead_time_with_backlash_delays_the_wheel_of_the_machine_without_it() {
    let b = 0.5_f64.to_radians();
    let mut delayed = actuator(|l| {
        l.backlash_rad = b;
        l.dead_time_s = 0.1;
    });
    let mut prompt = actuator(|l| l.backlash_rad = b);
    let mut wheel = Vec::new();
    for k in 0..600usize {
        let rate = if (k / 150) % 2 == 0 {
            4_000.0
        } else {
            -4_000.0
        };
        delayed.step(rate, 0.0, DT);
        prompt.step(rate, 0.0, DT);
        wheel.push(prompt.wheel_angle_rad());
        let expect = if k >= 20 { wheel[k - 20] } else { 0.0 };
        assert_eq!(delayed.wheel_angle_rad(), expect, "step {k}");
    }
}

#[test]
fn valve_dead_band_is_a_play_hysteresis_after_the_dead_time() {
    let d = 1.0_f64.to_radians();
    let mut a = actuator(|l| l.valve_deadband_rad = d);
    let mut th_peak = f64::NEG_INFINITY;
    for k in 0..1200 {
        let rate = if k < 400 { 2_000.0 } else { -2_000.0 };
        a.step(rate, 0.0, DT);
        let th = a.input_angle_rad();
        if k < 400 {
            // Forward: still until the play is taken up, then b/2 behind.
            assert_eq!(a.wheel_angle_rad(), (th - d / 2.0).max(0.0), "{k}");
        } else {
            // Back: held at the turning point until the input crossed the band, then ahead.
            th_peak = th_peak.max(th);
            let expect = (th_peak - d / 2.0).min(th + d / 2.0);
            assert!((a.wheel_angle_rad() - expect).abs() < 1e-15, "{k}");
        }
    }
    // Without dead time the two plays add: the same loop as one play of b + d.
    let b = 0.5_f64.to_radians();
    let mut both = actuator(|l| {
        l.backlash_rad = b;
        l.valve_deadband_rad = d;
    });
    for _ in 0..400 {
        both.step(2_000.0, 0.0, DT);
    }
    let th = both.input_angle_rad();
    assert!((both.wheel_angle_rad() - (th - (b + d) / 2.0)).abs() < 1e-12);
}

#[test]
fn compliance_deflects_the_wheel_by_c_times_the_torque() {
    let c = 0.001;
    for torque_nm in [15.0, -7.5, 0.0] {
        let mut a = actuator(|l| l.compliance_rad_per_nm = c);
        for _ in 0..10 {
            a.step(0.0, torque_nm, DT);
            assert_eq!(a.wheel_angle_rad(), c * torque_nm);
        }
        // Steered: the deflection rides on the gears' output.
        for _ in 0..100 {
            a.step(2_000.0, torque_nm, DT);
            let g = a.gear_angle_rad();
            assert!((a.wheel_angle_rad() - (g + c * torque_nm)).abs() < 1e-15);
        }
    }
}

#[test]
fn slew_limit_makes_the_wheel_a_ramp() {
    let rate_dps: f64 = 5.0;
    let step_rad = rate_dps.to_radians() * DT;
    let mut a = actuator(|l| l.max_wheel_rate_dps = Some(rate_dps));
    let mut w_prev = 0.0;
    let mut ramp_steps = 0;
    for _ in 0..1000 {
        a.step(8_000.0, 0.0, DT);
        let (w, th) = (a.wheel_angle_rad(), a.input_angle_rad());
        let dw = w - w_prev;
        assert!(dw <= step_rad * (1.0 + 1e-12), "{dw} > {step_rad}");
        if w < th {
            // Behind the input: at the full rate, a ramp of slope 5°/s.
            assert!((dw - step_rad).abs() < 1e-15, "{dw}");
            ramp_steps += 1;
        } else {
            assert_eq!(w, th);
        }
        w_prev = w;
    }
    // 8 000 Hz is 12°/s at the wheel: after the first ~0.1 s the wheel only ramps.
    assert!(ramp_steps > 900, "{ramp_steps}");
}

#[test]
fn shaft_torque_loses_steps_once_the_load_exceeds_the_falling_torque() {
    let shaft_nm = 6.0;
    let mut a = actuator(|l| l.shaft_torque_nm = shaft_nm);
    let p = a.stepper().params().clone();
    let load_nm = shaft_nm / a.linkage().gear_ratio;
    // T_hold (1 − f*/f_max) = load: f* = 8 000 Hz for 0.6 N·m against 1.2 N·m.
    let f_star = p.max_step_rate_hz * (1.0 - load_nm / p.holding_torque_nm);
    assert!((f_star - 8_000.0).abs() < 1e-9);
    assert_eq!(a.motor_load_nm(1.0, 0.0), -load_nm);
    assert_eq!(a.motor_load_nm(-1.0, 0.0), load_nm);
    assert_eq!(a.motor_load_nm(0.0, 0.0), 0.0);
    let mut lost_total = 0;
    // 3 s at 7 000 Hz (31.5° at the wheel, inside the stop), then back at 9 000 Hz.
    for k in 0..1200 {
        let rate = if k < 600 { 7_000.0 } else { -9_000.0 };
        let r0 = a.stepper().rate_hz();
        let report = a.step(rate, 0.0, DT);
        let r_max = r0.abs().max(a.stepper().rate_hz().abs());
        let expect_lost = load_nm > p.torque_available_nm(r_max);
        assert_eq!(report.steps_lost > 0, expect_lost, "step {k} at {r_max} Hz");
        assert_eq!(expect_lost, r_max > f_star);
        lost_total += report.steps_lost;
    }
    assert!(lost_total > 0);
    // Without the shaft torque the same command loses nothing.
    let mut free = actuator(|_| {});
    for k in 0..1200 {
        let rate = if k < 600 { 7_000.0 } else { -9_000.0 };
        assert_eq!(free.step(rate, 0.0, DT).steps_lost, 0);
    }
}

#[test]
fn the_new_elements_off_give_the_single_play_of_before() {
    // Defaults: the wheel is the gears' output at every step, whatever the load.
    let mut a = SteeringActuator::new(StepperParams::default(), SteeringLinkage::default(), DT);
    for k in 0..600 {
        let rate = if k < 300 { 5_000.0 } else { -5_000.0 };
        a.step(rate, 10.0 * (k as f64 * 0.01).sin(), DT);
        assert_eq!(a.wheel_angle_rad(), a.gear_angle_rad());
    }
}
