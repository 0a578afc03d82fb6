//! The machine's timing elements (issue 25), each off by default: a short closed-loop run with
//! one element on differs from the run without it, so every field is actually used.
#![allow(clippy::unwrap_used)]

use scenarios::{builtin, Scenario};
use sim::world::run::{run, Summary};

/// A short row at 0.7 m/s: 8 s of a 6 m row, seed 1.
fn short_row() -> Scenario {
    let mut s = builtin::get("paper-row-0.7").unwrap().unwrap();
    s.controller.field.row_length_m = 6.0;
    s.run.duration_s = 8.0;
    s
}

/// One element switched on: its path, and the edit that does it.
type Edit = (&'static str, fn(&mut Scenario));

fn summary(s: &Scenario) -> Summary {
    scenarios::validate(s).unwrap();
    run(s, 1, false).unwrap().summary
}

#[test]
fn each_timing_element_changes_the_run() {
    let base = summary(&short_row());
    assert_eq!(base.counts.steps_lost, 0);
    let edits: [Edit; 7] = [
        ("sensors.attitude.latency_s", |s| {
            s.sensors.attitude.latency_s = 0.1;
        }),
        ("sensors.attitude.filter_tau_s", |s| {
            s.sensors.attitude.filter_tau_s = 0.2;
        }),
        ("sensors.attitude.lateral_accel_roll_gain", |s| {
            s.sensors.attitude.lateral_accel_roll_gain = 1.0;
        }),
        ("actuator.linkage.dead_time_s", |s| {
            s.actuator.linkage.dead_time_s = 0.1;
        }),
        ("actuator.linkage.valve_deadband_rad", |s| {
            s.actuator.linkage.valve_deadband_rad = 1.5_f64.to_radians();
        }),
        ("actuator.linkage.compliance_rad_per_nm", |s| {
            s.actuator.linkage.compliance_rad_per_nm = 0.001;
        }),
        ("actuator.linkage.max_wheel_rate_dps", |s| {
            s.actuator.linkage.max_wheel_rate_dps = Some(3.0);
        }),
    ];
    for (path, edit) in edits {
        let mut s = short_row();
        edit(&mut s);
        let got = summary(&s);
        assert_ne!(got.metrics, base.metrics, "{path} changed nothing");
    }
}

#[test]
fn a_heavy_steering_wheel_makes_the_stepper_lose_steps() {
    // 10 N·m at the shaft is 1 N·m at the motor: above 1.2 N·m · (1 − f/16 000), i.e. above
    // 2 667 Hz, every pulse is lost.
    let mut s = short_row();
    s.actuator.linkage.shaft_torque_nm = 10.0;
    let got = summary(&s);
    assert!(got.counts.steps_lost > 0, "{:?}", got.counts);
}

#[test]
fn a_null_control_phase_ticks_on_each_sentences_arrival() {
    // The receiver 0.3 s late: each GGA sentence arrives 0.3 s + its ~45 ms frame after
    // the second, and the 5 Hz ticks follow it (with the default they stay at 0.05 s).
    let phases = |phase_s: Option<f64>| -> Vec<f64> {
        let mut s = short_row();
        s.sensors.gps.latency_s = 0.3;
        s.run.control_phase_s = phase_s;
        scenarios::validate(&s).unwrap();
        let ticks = run(&s, 1, true).unwrap().ticks.unwrap();
        ticks
            .iter()
            .filter(|t| t.t_s > 1.5)
            .map(|t| (t.t_s % 0.2 * 1e3).round() / 1e3)
            .collect()
    };
    let fixed = phases(Some(0.05));
    assert!(fixed.iter().all(|&p| p == 0.05), "{fixed:?}");
    let follow = phases(None);
    assert!(!follow.is_empty());
    // 0.3 + 0.045 s mod 0.2 s = 0.145 s, rounded up to the 5 ms step the sentence lands in.
    assert!(
        follow.iter().all(|&p| (0.14..=0.155).contains(&p)),
        "{follow:?}"
    );
}
