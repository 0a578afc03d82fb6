//! The ground-speed law's state in the controller's status (issue 30): on a step of
//! offset the phases run slowing → holding (for `hold_s`) → recovering (at
//! `recovery_per_s`) → steady, and the status reports the share commanded, the demand and
//! the severity that gave it; a controller without the law reports none.

#![allow(clippy::unwrap_used)] // test helpers may panic: a panic is a failed test

use controller::config::{ControllerConfig, SpeedConfig};
use controller::controller::Controller;
use controller::speed::{SpeedInputs, SpeedLaw, SpeedPhase};

/// A tick of 0.25 s, exact in binary, so the hold's end falls on a tick.
const TICK_S: f64 = 0.25;

fn offset(e_m: f64) -> SpeedInputs {
    SpeedInputs {
        offset_m: Some(e_m),
        ..SpeedInputs::default()
    }
}

#[test]
fn a_step_of_offset_runs_the_phases_in_order() {
    let c = SpeedConfig {
        enabled: true,
        ..SpeedConfig::default()
    };
    let mut l = SpeedLaw::new(c.clone());
    assert_eq!(l.status(), None, "no tick yet");
    l.tick(0.0, &offset(0.0));
    let s = l.status().unwrap();
    assert_eq!(
        (s.phase, s.fraction, s.demand, s.severity),
        (SpeedPhase::Steady, 1.0, 1.0, 0.0)
    );
    // Halfway up the offset's ramp: severity 0.5, demand 0.75, taken at once.
    let mid = 0.5 * (c.offset_start_m + c.offset_full_m);
    l.tick(TICK_S, &offset(mid));
    let s = l.status().unwrap();
    assert_eq!(s.phase, SpeedPhase::Slowing);
    assert!(
        (s.severity - 0.5).abs() < 1e-9 && (s.demand - 0.75).abs() < 1e-9,
        "{s:?}"
    );
    assert_eq!(s.fraction, s.demand);
    let mut phases = Vec::new();
    let mut t = 2.0 * TICK_S;
    while t < 8.0 {
        l.tick(t, &offset(0.0));
        let s = l.status().unwrap();
        assert_eq!((s.demand, s.severity), (1.0, 0.0));
        assert_eq!(s.fraction, l.fraction());
        if phases.last().is_none_or(|&(p, _)| p != s.phase) {
            phases.push((s.phase, t));
        }
        t += TICK_S;
    }
    // Held until hold_s after the trouble (t = 0.25 s), then up at 0.1 a second: from
    // 0.75 to 1 in 2.5 s.
    let hold_end_s = TICK_S + c.hold_s;
    let rise_s = 0.25 / c.recovery_per_s;
    assert_eq!(
        phases[..2],
        [
            (SpeedPhase::Holding, 2.0 * TICK_S),
            (SpeedPhase::Recovering, hold_end_s),
        ]
    );
    // Steady once at full speed: the tenth rise (or the eleventh, the rises' rounding).
    assert_eq!(phases.len(), 3, "{phases:?}");
    let (phase, at_s) = phases[2];
    let full_s = hold_end_s + rise_s - TICK_S;
    assert!(
        phase == SpeedPhase::Steady && (at_s - full_s).abs() <= TICK_S + 1e-9,
        "{phases:?}"
    );
}

#[test]
fn the_controllers_status_carries_the_law_only_when_it_is_on() {
    let mut off = Controller::new(ControllerConfig::default()).unwrap();
    assert_eq!(off.tick(0.2).unwrap().speed, None);
    let mut cfg = ControllerConfig::default();
    cfg.speed.enabled = true;
    let mut on = Controller::new(cfg).unwrap();
    // No estimate yet: the law has not ticked, and the status says so.
    assert_eq!(on.tick(0.2).unwrap().speed, None);
    assert_eq!(on.speed_fraction(), Some(1.0));
}
