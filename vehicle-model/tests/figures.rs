//! Figures of the default model, printed with `cargo test -p vehicle-model --test figures --
//! --nocapture`, plus the sanity bounds they must satisfy.

use vehicle_model::{
    BekkerSoil, Drive, Ground, SteeringActuator, VehicleParams, WheelId, STANDARD_GRAVITY_MPS2,
};

const G: f64 = STANDARD_GRAVITY_MPS2;

#[test]
fn default_figures() {
    let p = VehicleParams::default();
    let loads = p.static_wheel_loads_n(G);
    println!(
        "static loads: front {:.1} N, each rear {:.1} N",
        loads.front_n, loads.rear_each_n
    );
    println!("min kinematic turn radius {:.3} m", p.min_turn_radius_m());
    let soils = [
        ("clayey Thailand 38%", BekkerSoil::clayey_thailand_38pct()),
        ("clayey Thailand 55%", BekkerSoil::clayey_thailand_55pct()),
        ("heavy clay 40%", BekkerSoil::heavy_clay_40pct()),
        ("lean clay 32%", BekkerSoil::lean_clay_32pct()),
    ];
    let v_reg = p.tyre.low_speed_regularisation_mps;
    for (name, soil) in soils {
        let g = Ground::paddy(soil.clone());
        let h = g.hardpan_depth_m().unwrap_or(0.0);
        for (wheel, w) in [
            (WheelId::Front, loads.front_n),
            (WheelId::RearLeft, loads.rear_each_n),
        ] {
            let t = p.tyre(wheel);
            let z0 = t.static_sinkage_m(&g, w);
            assert!(z0 > 0.0 && z0 < h, "{name} {wheel:?}: {z0}");
            let rest = t.static_contact_state(&g, w, Drive::Free);
            let mut rolling = rest;
            rolling.v_long_mps = 0.7;
            let f = t.forces(&g, &rolling);
            // Damping ratio of the linearised soil spring with the Hunt–Crossley damping.
            let k = (2.0 * soil.n + 1.0) / 2.0 * w / z0;
            let zeta = t.model.soil_damping_s_per_m * w / (2.0 * (k * w / G).sqrt());
            let mut held = rest;
            held.v_long_mps = -v_reg;
            held.drive = Drive::Speed { rim_speed_mps: 0.0 };
            let fh = t.forces(&g, &held);
            println!(
                "{name:>20} {wheel:?}: z0 {:.1} mm, l {:.0} mm, R_c/W {:.3}, (Ac+W tanφ)/W {:.3}, \
                 zeta {:.2}, locked-creep shear {:.0} N + rolling {:.0} N",
                z0 * 1e3,
                f.contact_length_m * 1e3,
                f.rolling_resistance_n / w,
                f.shear_limit_n / w,
                zeta,
                fh.long_n - fh.rolling_resistance_n,
                fh.rolling_resistance_n,
            );
        }
    }
    // Whole vehicle on the default paddy, rear wheels held (ωr = 0), front free, creeping at
    // the regularisation speed: holding force against the slope component of the weight.
    let g = Ground::default();
    for deg in [5.0_f64, 10.0, 15.0] {
        let th = deg.to_radians();
        for (pitch, creep) in [(th, -v_reg), (-th, v_reg)] {
            let loads = p.static_wheel_loads_on_slope_n(G, pitch);
            let (mut total, mut shear) = (0.0, 0.0);
            for wheel in WheelId::ALL {
                let t = p.tyre(wheel);
                let load = if wheel == WheelId::Front {
                    loads.front_n
                } else {
                    loads.rear_each_n
                };
                let drive = if wheel.is_driven() {
                    Drive::Speed { rim_speed_mps: 0.0 }
                } else {
                    Drive::Free
                };
                let mut st = t.static_contact_state(&g, load, drive);
                st.v_long_mps = creep;
                let f = t.forces(&g, &st);
                total -= f.long_n * creep.signum();
                shear -= (f.long_n + f.rolling_resistance_n * creep.signum()) * creep.signum();
            }
            println!(
                "slope {deg}° pitch {:+.0}°: holding {total:.0} N (shear only {shear:.0} N) vs \
                 m g sinθ {:.0} N",
                pitch.to_degrees(),
                p.mass_kg * G * th.sin()
            );
            assert!(total.is_finite() && shear.is_finite());
        }
    }
    let a = SteeringActuator::default();
    let spwr = a.steps_per_wheel_rad();
    let max_wheel_rate = a.stepper().params().max_step_rate_hz / spwr;
    println!(
        "steps_per_wheel_rad {spwr:.2} ({:.1}/deg), max wheel rate {:.3} rad/s ({:.1} deg/s), \
         end stop at {} microsteps",
        spwr.to_radians(),
        max_wheel_rate,
        max_wheel_rate.to_degrees(),
        a.max_motor_position_microsteps()
    );
    assert!(spwr > 1.0);
}
