//! Tyre force element: normal force, hardpan, traction, lateral force, holding on a slope.

use vehicle_model::soil::contact_length_m;
use vehicle_model::{
    cap_force_to_stop, BekkerSoil, Drive, Ground, Tyre, VehicleParams, WheelContactState,
    WheelForces, WheelId, STANDARD_GRAVITY_MPS2,
};

const G: f64 = STANDARD_GRAVITY_MPS2;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

/// The Janosi–Hanamoto bracket, written out independently of the crate.
fn jh(x: f64) -> f64 {
    1.0 - (1.0 - (-x).exp()) / x
}

fn soils() -> [BekkerSoil; 4] {
    [
        BekkerSoil::clayey_thailand_38pct(),
        BekkerSoil::clayey_thailand_55pct(),
        BekkerSoil::heavy_clay_40pct(),
        BekkerSoil::lean_clay_32pct(),
    ]
}

fn soil_of(g: &Ground) -> &BekkerSoil {
    match g {
        Ground::Paddy { soil, .. } => soil,
        Ground::Firm { .. } => panic!("paddy expected"),
    }
}

/// A wheel resting at its static sinkage under `load`, moving at the given velocities.
fn moving(
    tyre: &Tyre,
    ground: &Ground,
    load: f64,
    v_long: f64,
    v_lat: f64,
    drive: Drive,
) -> WheelContactState {
    let mut s = tyre.static_contact_state(ground, load, drive);
    s.v_long_mps = v_long;
    s.v_lat_mps = v_lat;
    s
}

fn rear_tyre_and_load() -> (Tyre, f64) {
    let p = VehicleParams::default();
    (
        p.tyre(WheelId::RearLeft),
        p.static_wheel_loads_n(G).rear_each_n,
    )
}

#[test]
fn static_state_carries_the_load() {
    let p = VehicleParams::default();
    let loads = p.static_wheel_loads_n(G);
    let mut grounds: Vec<Ground> = soils().into_iter().map(Ground::paddy).collect();
    grounds.push(Ground::asphalt());
    for g in &grounds {
        for (wheel, w) in [
            (WheelId::Front, loads.front_n),
            (WheelId::RearLeft, loads.rear_each_n),
        ] {
            let t = p.tyre(wheel);
            let st = t.static_contact_state(g, w, Drive::Free);
            let f = t.forces(g, &st);
            assert!(close(f.normal_n, w, 1e-9), "{g:?} {wheel:?}: {f:?}");
            assert_eq!(f.long_n, 0.0);
            assert_eq!(f.lat_n, 0.0);
        }
    }
}

#[test]
fn sinkage_is_capped_by_the_hardpan() {
    let (t, _) = rear_tyre_and_load();
    for soil in soils() {
        let g = Ground::paddy(soil.clone());
        let (h, k) = match &g {
            Ground::Paddy {
                soft_layer_depth_m,
                hardpan_stiffness_n_per_m,
                ..
            } => (*soft_layer_depth_m, *hardpan_stiffness_n_per_m),
            Ground::Firm { .. } => unreachable!(),
        };
        let d = 2.0 * t.radius_m;
        let w_h = soil.load_at_sinkage_n(h, d, t.width_m);
        // A load the soft layer alone cannot carry.
        let w = 1.5 * w_h;
        let s = t.static_sinkage_m(&g, w);
        assert!(close(s, h + (w - w_h) / k, 1e-12));
        assert!(
            soil.sinkage_at_load_m(w, d, t.width_m) > s,
            "Bekker alone sinks deeper"
        );
        let st = t.static_contact_state(&g, w, Drive::Free);
        assert!(close(st.hardpan_penetration_m, s - h, 1e-12));
        let f = t.forces(&g, &st);
        assert!(
            close(f.soil_sinkage_m, h, 1e-12),
            "soil sinkage capped at h"
        );
        assert!(close(f.normal_n, w, 1e-9));
        // Deeper: the soil part stays W(h), the hardpan spring takes the rest.
        let mut deeper = st;
        deeper.sinkage_m += 0.01;
        deeper.hardpan_penetration_m += 0.01;
        let f2 = t.forces(&g, &deeper);
        assert!(close(f2.soil_sinkage_m, h, 1e-12));
        assert!(close(f2.normal_n - f.normal_n, k * 0.01, 1e-9));
        // A light load stays above the hardpan.
        let light = 0.5 * w_h;
        let sl = t.static_sinkage_m(&g, light);
        assert!(sl < h && close(sl, soil.sinkage_at_load_m(light, d, t.width_m), 1e-12));
    }
}

#[test]
fn normal_damping_is_hunt_crossley_and_never_pulls() {
    let (t, w) = rear_tyre_and_load();
    // A soil on which the wheel stays above the hardpan.
    let g = Ground::paddy(BekkerSoil::clayey_thailand_55pct());
    let lambda = t.model.soil_damping_s_per_m;
    let mut st = t.static_contact_state(&g, w, Drive::Free);
    st.sinkage_rate_mps = 0.05;
    let f = t.forces(&g, &st);
    assert!(close(f.normal_n, w * (1.0 + lambda * 0.05), 1e-9));
    st.sinkage_rate_mps = -10.0;
    assert_eq!(t.forces(&g, &st).normal_n, 0.0);
    // Firm ground: k s + c ṡ, clamped at 0.
    let a = Ground::asphalt();
    let (k, c) = match a {
        Ground::Firm {
            stiffness_n_per_m,
            damping_n_s_per_m,
            ..
        } => (stiffness_n_per_m, damping_n_s_per_m),
        Ground::Paddy { .. } => unreachable!(),
    };
    let mut st = t.static_contact_state(&a, w, Drive::Free);
    st.sinkage_rate_mps = 0.02;
    assert!(close(
        t.forces(&a, &st).normal_n,
        k * st.sinkage_m + c * 0.02,
        1e-12
    ));
    st.sinkage_rate_mps = -5.0;
    assert_eq!(t.forces(&a, &st).normal_n, 0.0);
}

/// Drop a wheel carrying `load` (mass load/g) onto the ground and integrate its vertical motion
/// with semi-implicit Euler at 200 Hz; return (final sinkage, final speed, peak |speed|).
fn settle(t: &Tyre, g: &Ground, load: f64, seconds: f64) -> (f64, f64, f64) {
    let m = load / G;
    let dt = 1.0 / 200.0;
    let h = g.hardpan_depth_m().unwrap_or(0.0);
    let (mut s, mut v, mut peak) = (0.0_f64, 0.0_f64, 0.0_f64);
    for _ in 0..(seconds / dt) as usize {
        let st = WheelContactState {
            sinkage_m: s,
            sinkage_rate_mps: v,
            hardpan_penetration_m: s - h,
            hardpan_penetration_rate_mps: v,
            v_long_mps: 0.0,
            v_lat_mps: 0.0,
            drive: Drive::Free,
        };
        let n = t.forces(g, &st).normal_n;
        v += (G - n / m) * dt;
        s += v * dt;
        peak = peak.max(v.abs());
    }
    (s, v, peak)
}

#[test]
fn vertical_contact_is_stable_at_200_hz() {
    let p = VehicleParams::default();
    let loads = p.static_wheel_loads_n(G);
    let mut grounds: Vec<Ground> = soils().into_iter().map(Ground::paddy).collect();
    grounds.push(Ground::asphalt());
    for g in &grounds {
        for (wheel, w) in [
            (WheelId::Front, loads.front_n),
            (WheelId::RearRight, loads.rear_each_n),
            // Heavy enough to reach the hardpan on the soft clays.
            (WheelId::RearRight, 4.0 * loads.rear_each_n),
        ] {
            let t = p.tyre(wheel);
            let (s, v, peak) = settle(&t, g, w, 4.0);
            let target = t.static_sinkage_m(g, w);
            assert!(
                (s - target).abs() < 1e-5,
                "{g:?} {w}: settled at {s}, static {target}"
            );
            assert!(v.abs() < 1e-4 && peak < 2.0, "v {v}, peak {peak}");
        }
    }
}

#[test]
fn airborne_wheel_has_no_force() {
    let (t, _) = rear_tyre_and_load();
    for g in [Ground::default(), Ground::asphalt()] {
        let st = WheelContactState {
            sinkage_m: -0.01,
            sinkage_rate_mps: 1.0,
            hardpan_penetration_m: -0.2,
            hardpan_penetration_rate_mps: 1.0,
            v_long_mps: 1.0,
            v_lat_mps: 0.3,
            drive: Drive::Speed { rim_speed_mps: 2.0 },
        };
        let f = t.forces(&g, &st);
        assert_eq!((f.normal_n, f.long_n, f.lat_n), (0.0, 0.0, 0.0));
    }
}

#[test]
fn free_wheel_has_compaction_and_bulldozing_resistance_only() {
    let (t, w) = rear_tyre_and_load();
    for soil in soils() {
        let g = Ground::paddy(soil.clone());
        let z0 = soil.sinkage_at_load_m(w, 2.0 * t.radius_m, t.width_m);
        let gamma = match &g {
            Ground::Paddy {
                slurry_unit_weight_n_per_m3,
                ..
            } => *slurry_unit_weight_n_per_m3,
            Ground::Firm { .. } => unreachable!(),
        };
        let rc = (soil.k_c + t.width_m * soil.k_phi) * z0.powf(soil.n + 1.0) / (soil.n + 1.0)
            + soil.bulldozing_resistance_n(z0, 2.0 * t.radius_m, t.width_m, gamma);
        let f = t.forces(&g, &moving(&t, &g, w, 0.7, 0.0, Drive::Free));
        assert!(close(f.long_n, -rc, 1e-9), "{f:?} vs {rc}");
        assert!(close(f.rolling_resistance_n, rc, 1e-9));
        assert_eq!(f.lat_n, 0.0);
        assert_eq!(f.slip, 0.0);
        let back = t.forces(&g, &moving(&t, &g, w, -0.7, 0.0, Drive::Free));
        assert!(close(back.long_n, rc, 1e-9));
        // Linear below the regularisation speed.
        let v_reg = t.model.low_speed_regularisation_mps;
        let slow = t.forces(&g, &moving(&t, &g, w, 0.5 * v_reg, 0.0, Drive::Free));
        assert!(close(slow.long_n, -0.5 * rc, 1e-9));
    }
    // Firm: f_r N.
    let a = Ground::asphalt();
    let fr = match a {
        Ground::Firm {
            rolling_resistance_coeff,
            ..
        } => rolling_resistance_coeff,
        Ground::Paddy { .. } => unreachable!(),
    };
    let f = t.forces(&a, &moving(&t, &a, w, 1.2, 0.0, Drive::Free));
    assert!(close(f.long_n, -fr * w, 1e-9));
}

/// Shear part of the longitudinal force (traction without the rolling resistance).
fn shear_long(f: &WheelForces, v_long: f64, v_reg: f64) -> f64 {
    f.long_n + f.rolling_resistance_n * (v_long / v_reg).clamp(-1.0, 1.0)
}

#[test]
fn driven_wheel_traction_is_janosi_hanamoto() {
    let (t, w) = rear_tyre_and_load();
    let v_reg = t.model.low_speed_regularisation_mps;
    for soil in soils() {
        let g = Ground::paddy(soil.clone());
        let z0 = soil.sinkage_at_load_m(w, 2.0 * t.radius_m, t.width_m);
        let l = contact_length_m(z0, 2.0 * t.radius_m);
        let strength = t.width_m * l * soil.cohesion_pa + w * soil.friction_angle_rad.tan();
        for (v, rim) in [(0.5, 0.6), (0.3, 0.31), (0.7, 1.4), (1.0, 0.9), (0.5, 0.0)] {
            let f = t.forces(
                &g,
                &moving(&t, &g, w, v, 0.0, Drive::Speed { rim_speed_mps: rim }),
            );
            let i: f64 = (rim - v) / f64::max(rim, v);
            assert!(close(f.slip, i, 1e-12));
            let expect = strength * jh(i.abs() * l / soil.shear_modulus_k_m) * i.signum();
            assert!(close(shear_long(&f, v, v_reg), expect, 1e-9), "{f:?}");
            assert!(close(f.shear_limit_n, strength, 1e-9));
        }
    }
}

#[test]
fn lateral_force_odd_bounded_and_weak_in_paddy() {
    let p = VehicleParams::default();
    let t = p.tyre(WheelId::Front);
    let w = p.static_wheel_loads_n(G).front_n;
    let asphalt = Ground::asphalt();
    let (mu, c_alpha) = match asphalt {
        Ground::Firm {
            friction_coeff,
            cornering_stiffness_per_rad,
            ..
        } => (friction_coeff, cornering_stiffness_per_rad),
        Ground::Paddy { .. } => unreachable!(),
    };
    let v = 0.7;
    for soil in soils() {
        let g = Ground::paddy(soil.clone());
        let z0 = soil.sinkage_at_load_m(w, 2.0 * t.radius_m, t.width_m);
        let l = contact_length_m(z0, 2.0 * t.radius_m);
        let strength = t.width_m * l * soil.cohesion_pa + w * soil.friction_angle_rad.tan();
        // The paddy soils' shear strength is far below asphalt's adhesion.
        assert!(strength < 0.5 * mu * w, "{strength} vs {}", mu * w);
        for deg in [0.5_f64, 1.0, 2.0, 5.0, 8.0, 10.0, 20.0, 45.0, 80.0] {
            let ta = deg.to_radians().tan();
            let f = t.forces(&g, &moving(&t, &g, w, v, v * ta, Drive::Free));
            let fm = t.forces(&g, &moving(&t, &g, w, v, -v * ta, Drive::Free));
            assert!(close(f.slip_angle_rad, deg.to_radians(), 1e-12));
            let expect = -strength * jh(l * ta / soil.shear_modulus_k_m);
            assert!(
                close(f.lat_n, expect, 1e-9),
                "{deg}°: {} vs {expect}",
                f.lat_n
            );
            assert_eq!(fm.lat_n, -f.lat_n, "odd in slip angle");
            assert!(f.lat_n.abs() < strength, "bounded by the shear strength");
            let firm = t.forces(&asphalt, &moving(&t, &asphalt, w, v, v * ta, Drive::Free));
            let firm_expect = -(c_alpha * w * ta).min(mu * w);
            assert!(close(firm.lat_n, firm_expect, 1e-9));
            // The wide-circle effect: much less lateral support at the same slip angle.
            assert!(
                f.lat_n.abs() < 0.5 * firm.lat_n.abs(),
                "{deg}°: paddy {} vs firm {}",
                f.lat_n,
                firm.lat_n
            );
        }
    }
}

#[test]
fn combined_slip_stays_inside_the_friction_circle() {
    let (t, w) = rear_tyre_and_load();
    let v_reg = t.model.low_speed_regularisation_mps;
    for g in [Ground::default(), Ground::asphalt()] {
        for v in [-1.0, -0.005, 0.0, 0.003, 0.3, 1.2] {
            for rim in [-1.0, 0.0, 0.2, 0.35, 1.5] {
                for v_lat in [-0.5, -0.01, 0.0, 0.002, 0.1, 0.6] {
                    let f = t.forces(
                        &g,
                        &moving(&t, &g, w, v, v_lat, Drive::Speed { rim_speed_mps: rim }),
                    );
                    let fx = shear_long(&f, v, v_reg);
                    assert!(
                        fx.hypot(f.lat_n) <= f.shear_limit_n * (1.0 + 1e-12),
                        "{g:?} {v} {rim} {v_lat}: {f:?}"
                    );
                    // Forces oppose the side slip and follow the slip's sign.
                    assert!(f.lat_n * v_lat <= 0.0);
                    assert!(fx * (rim - v) >= 0.0);
                }
            }
        }
    }
}

#[test]
fn forces_vanish_continuously_at_zero_speed() {
    let (t, w) = rear_tyre_and_load();
    for g in [Ground::default(), Ground::asphalt()] {
        let f = t.forces(
            &g,
            &moving(&t, &g, w, 0.0, 0.0, Drive::Speed { rim_speed_mps: 0.0 }),
        );
        assert_eq!((f.long_n, f.lat_n, f.slip), (0.0, 0.0, 0.0));
        // Near zero the forces are linear in the slip velocity (the stiff regularised region):
        // halving the velocity halves them, so they vanish continuously.
        let e = 1e-9;
        let at = |v: f64| {
            t.forces(
                &g,
                &moving(&t, &g, w, v, v, Drive::Speed { rim_speed_mps: 0.0 }),
            )
        };
        let (f1, f2) = (at(e), at(2.0 * e));
        assert!(close(f2.long_n, 2.0 * f1.long_n, 1e-6), "{f1:?} {f2:?}");
        assert!(close(f2.lat_n, 2.0 * f1.lat_n, 1e-6), "{f1:?} {f2:?}");
        assert!(
            f1.long_n.abs() < 1e7 * e && f1.lat_n.abs() < 1e7 * e,
            "{f1:?}"
        );
    }
}

#[test]
fn firm_traction_saturates_at_mu_n() {
    let (t, w) = rear_tyre_and_load();
    let a = Ground::asphalt();
    let (mu, cx) = match a {
        Ground::Firm {
            friction_coeff,
            longitudinal_stiffness,
            ..
        } => (friction_coeff, longitudinal_stiffness),
        Ground::Paddy { .. } => unreachable!(),
    };
    let v_reg = t.model.low_speed_regularisation_mps;
    let f = t.forces(
        &a,
        &moving(
            &t,
            &a,
            w,
            0.5,
            0.0,
            Drive::Speed {
                rim_speed_mps: 0.51,
            },
        ),
    );
    assert!(close(
        shear_long(&f, 0.5, v_reg),
        cx * w * (0.01 / 0.51),
        1e-9
    ));
    let f = t.forces(
        &a,
        &moving(&t, &a, w, 0.5, 0.0, Drive::Speed { rim_speed_mps: 1.0 }),
    );
    assert!(close(shear_long(&f, 0.5, v_reg), mu * w, 1e-9));
}

/// "At rest" for a velocity-regularised law: creeping downhill at the regularisation speed,
/// where the law's stiff linear region has mobilised the soil's strength.
#[test]
fn held_wheel_holds_its_share_on_a_10_degree_slope() {
    let p = VehicleParams::default();
    let g = Ground::default();
    let th = 10f64.to_radians();
    let t = p.tyre(WheelId::RearLeft);
    let v_reg = t.model.low_speed_regularisation_mps;
    let w = p.static_wheel_loads_n(G).rear_each_n;
    // The wheel's mass share m = W/g: normal component m g cos θ, slope component m g sin θ.
    let normal = w * th.cos();
    let slope = w * th.sin();
    for creep in [v_reg, 2.0 * v_reg, 0.05, 0.3] {
        let held = Drive::Speed { rim_speed_mps: 0.0 };
        // Backwards (downhill) creep: the force must push forward (uphill).
        let f = t.forces(&g, &moving(&t, &g, normal, -creep, 0.0, held));
        assert!(close(f.normal_n, normal, 1e-9));
        assert!(
            f.long_n >= slope,
            "creep {creep}: holding {} < slope component {slope}",
            f.long_n
        );
        // And the mirror case.
        let f = t.forces(&g, &moving(&t, &g, normal, creep, 0.0, held));
        assert!(-f.long_n >= slope);
    }
}

#[test]
fn vehicle_with_held_rear_wheels_holds_on_a_10_degree_slope() {
    let p = VehicleParams::default();
    let g = Ground::default();
    let th = 10f64.to_radians();
    let weight_along_slope = p.mass_kg * G * th.sin();
    let v_reg = p.tyre.low_speed_regularisation_mps;
    // Facing uphill (nose up, rolling back) and facing downhill (nose down, rolling forward).
    for (pitch, creep) in [(th, -v_reg), (-th, v_reg)] {
        let loads = p.static_wheel_loads_on_slope_n(G, pitch);
        let mut total = 0.0;
        for wheel in WheelId::ALL {
            let t = p.tyre(wheel);
            let load = match wheel {
                WheelId::Front => loads.front_n,
                _ => loads.rear_each_n,
            };
            let drive = if wheel.is_driven() {
                Drive::Speed { rim_speed_mps: 0.0 }
            } else {
                Drive::Free
            };
            total += t
                .forces(&g, &moving(&t, &g, load, creep, 0.0, drive))
                .long_n;
        }
        // The force opposes the creep and exceeds the slope component of the weight.
        assert!(
            -total * creep.signum() >= weight_along_slope,
            "pitch {pitch}: {total} vs {weight_along_slope}"
        );
    }
}

#[test]
fn cap_force_to_stop_examples() {
    let (m, dt) = (240.0, 0.005);
    // Opposing and too large: capped to stop exactly.
    let f = cap_force_to_stop(-5_000.0, 0.01, m, dt);
    assert!(close(f, -m * 0.01 / dt, 1e-12));
    assert!((0.01 + f * dt / m).abs() < 1e-15);
    // Opposing and small: unchanged.
    assert_eq!(cap_force_to_stop(-100.0, 1.0, m, dt), -100.0);
    // Aiding the motion, or no motion: unchanged.
    assert_eq!(cap_force_to_stop(5_000.0, 0.01, m, dt), 5_000.0);
    assert_eq!(cap_force_to_stop(5_000.0, 0.0, m, dt), 5_000.0);
    assert_eq!(cap_force_to_stop(-5_000.0, -0.0, m, dt), -5_000.0);
    // No step: unchanged.
    assert_eq!(cap_force_to_stop(-5_000.0, 0.01, m, 0.0), -5_000.0);
}

#[test]
fn default_contact_parameters_validate() {
    VehicleParams::default().tyre.validate().unwrap();
    assert!(soil_of(&Ground::default()) == &BekkerSoil::puddled_paddy());
}
