//! Stepper: pulse bookkeeping, ramp, torque curve, lost steps.

use vehicle_model::{Stepper, StepperParams};

fn run(s: &mut Stepper, rate: f64, load: f64, dt: f64, calls: usize) -> (i64, u64) {
    let (mut taken, mut lost) = (0, 0);
    for _ in 0..calls {
        let r = s.advance(rate, load, dt);
        assert_eq!(
            r.steps_taken + r.steps_lost as i64 * r.steps_commanded.signum(),
            r.steps_commanded
        );
        taken += r.steps_taken;
        lost += r.steps_lost;
    }
    (taken, lost)
}

#[test]
fn total_steps_equal_the_rate_integral_exactly() {
    let p = StepperParams::default();
    let a = p.max_accel_hz_per_s;
    // From rest at a constant command R for T: ∫ rate dt = R T − R²/(2a).
    let (r, t, dt) = (4_000.0, 2.0, 1.0 / 200.0);
    let mut s = Stepper::new(p.clone());
    let (taken, lost) = run(&mut s, r, 0.0, dt, (t / dt).round() as usize);
    let expect = r * t - r * r / (2.0 * a);
    assert_eq!(expect, 7_800.0);
    assert_eq!(taken as f64, expect);
    assert_eq!(s.position_microsteps() as f64, expect);
    assert_eq!(lost, 0);
    assert!(s.pending_fraction().abs() < 1e-9);

    // A rate that does not divide the step: whole pulses = floor of the integral, the fraction
    // is carried.
    let (r, t, dt) = (777.0, 3.0, 1e-3);
    let mut s = Stepper::new(p.clone());
    run(&mut s, r, 0.0, dt, (t / dt).round() as usize);
    let expect = r * t - r * r / (2.0 * a);
    assert_eq!(s.position_microsteps() as f64, expect.floor());
    assert!((s.pending_fraction() - expect.fract()).abs() < 1e-6);

    // Many tiny steps give the same as a few big ones.
    let mut fine = Stepper::new(p.clone());
    let mut coarse = Stepper::new(p);
    run(&mut fine, -3_333.3, 0.0, 1e-4, 20_000);
    run(&mut coarse, -3_333.3, 0.0, 0.1, 20);
    assert_eq!(fine.position_microsteps(), coarse.position_microsteps());
    let exact = -3_333.3 * 2.0 + 3_333.3 * 3_333.3 / (2.0 * 40_000.0);
    assert!(
        (fine.position_microsteps() as f64 + fine.pending_fraction() - exact).abs() < 1e-6,
        "{} vs {exact}",
        fine.position_microsteps()
    );
}

#[test]
fn acceleration_limit_is_respected() {
    let p = StepperParams::default();
    let (a, f_max) = (p.max_accel_hz_per_s, p.max_step_rate_hz);
    let dt = 1.0 / 200.0;
    let mut s = Stepper::new(p);
    let mut last = 0.0;
    for (cmd, calls) in [(1e9, 200), (-f_max, 400), (500.0, 300)] {
        for _ in 0..calls {
            s.advance(cmd, 0.0, dt);
            let r = s.rate_hz();
            assert!((r - last).abs() <= a * dt * (1.0 + 1e-12), "{last} -> {r}");
            assert!(r.abs() <= f_max);
            last = r;
        }
        // Each phase is long enough to reach its (clamped) target.
        assert_eq!(s.rate_hz(), cmd.clamp(-f_max, f_max));
    }
}

#[test]
fn torque_curve_is_linear_to_zero_at_max_rate() {
    let p = StepperParams::default();
    let (t0, f) = (p.holding_torque_nm, p.max_step_rate_hz);
    assert_eq!(p.torque_available_nm(0.0), t0);
    assert_eq!(p.torque_available_nm(f), 0.0);
    assert_eq!(p.torque_available_nm(-f), 0.0);
    assert_eq!(p.torque_available_nm(2.0 * f), 0.0);
    assert!((p.torque_available_nm(0.5 * f) - 0.5 * t0).abs() < 1e-12);
    assert!((p.torque_available_nm(-0.25 * f) - 0.75 * t0).abs() < 1e-12);
    assert!((p.step_angle_rad() - 1.8_f64.to_radians() / 8.0).abs() < 1e-15);
}

#[test]
fn steps_are_lost_when_the_load_exceeds_the_torque() {
    let p = StepperParams::default();
    let r = 0.5 * p.max_step_rate_hz;
    let available = p.torque_available_nm(r);
    let dt = 1.0 / 200.0;
    let mut s = Stepper::new(p);
    run(&mut s, r, 0.0, dt, 200); // reach the rate
    assert_eq!(s.rate_hz(), r);
    let before = s.position_microsteps();
    let (taken, lost) = run(&mut s, r, 1.01 * available, dt, 100);
    assert_eq!(taken, 0);
    assert_eq!(s.position_microsteps(), before);
    assert_eq!(lost as f64, r * dt * 100.0);
    assert_eq!(s.total_steps_lost(), lost);
    // Below the available torque nothing is lost, in either direction of the load.
    let (taken, lost) = run(&mut s, r, -0.99 * available, dt, 100);
    assert_eq!((taken as f64, lost), (r * dt * 100.0, 0));
    // Slower, the motor has the torque again.
    let slow = 0.1 * s.params().max_step_rate_hz;
    run(&mut s, slow, 0.0, dt, 200);
    let (taken, lost) = run(&mut s, slow, 1.01 * available, dt, 10);
    assert!(taken > 0 && lost == 0);
}

#[test]
fn end_stop_and_degenerate_calls() {
    let mut s = Stepper::new(StepperParams::default());
    let r = s.advance(1_000.0, 0.0, 0.0);
    assert_eq!(r, Default::default());
    let r = s.advance(1_000.0, 0.0, f64::NAN);
    assert_eq!(r, Default::default());
    for _ in 0..100 {
        s.advance_within(2_000.0, 0.0, 0.01, -50, 50);
    }
    assert_eq!(s.position_microsteps(), 50);
    assert!(s.total_steps_lost() > 0);
    let r = s.advance_within(-2_000.0, 0.0, 0.5, -50, 50);
    assert_eq!(s.position_microsteps(), -50);
    assert!(r.steps_taken == -100 && r.steps_lost > 0);
}
