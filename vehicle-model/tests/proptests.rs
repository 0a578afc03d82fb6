//! Property tests: the models never panic and stay finite for any finite input.

use proptest::prelude::*;
use vehicle_model::{
    cap_force_to_stop, BekkerSoil, Drive, Ground, PotentiometerParams, SteeringActuator, Tyre,
    VehicleParams, WheelContactState, WheelForces, WheelId,
};

fn finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -2.0..2.0_f64,
        1 => -1e3..1e3_f64,
        1 => proptest::num::f64::NORMAL | proptest::num::f64::ZERO | proptest::num::f64::SUBNORMAL,
        1 => Just(0.0),
    ]
}

fn ground() -> impl Strategy<Value = Ground> {
    prop_oneof![
        Just(Ground::asphalt()),
        Just(Ground::paddy(BekkerSoil::clayey_thailand_38pct())),
        Just(Ground::paddy(BekkerSoil::clayey_thailand_55pct())),
        Just(Ground::paddy(BekkerSoil::heavy_clay_40pct())),
        Just(Ground::paddy(BekkerSoil::lean_clay_32pct())),
        Just(Ground::default()),
    ]
}

fn tyre() -> impl Strategy<Value = Tyre> {
    let p = VehicleParams::default();
    prop_oneof![
        Just(p.tyre(WheelId::Front)),
        Just(p.tyre(WheelId::RearLeft))
    ]
}

/// Every field of `f`, as bits.
fn bits(f: &WheelForces) -> [u64; 11] {
    [
        f.normal_n,
        f.long_n,
        f.lat_n,
        f.slip,
        f.slip_angle_rad,
        f.rolling_resistance_n,
        f.thrust_n,
        f.shear_limit_n,
        f.side_limit_n,
        f.contact_length_m,
        f.soil_sinkage_m,
    ]
    .map(f64::to_bits)
}

proptest! {
    #[test]
    fn tyre_forces_are_finite(
        t in tyre(),
        g in ground(),
        s in finite(), sr in finite(), p in finite(), pr in finite(),
        vx in finite(), vy in finite(), rim in finite(), driven in any::<bool>(),
    ) {
        let drive = if driven { Drive::Speed { rim_speed_mps: rim } } else { Drive::Free };
        let st = WheelContactState {
            sinkage_m: s,
            sinkage_rate_mps: sr,
            hardpan_penetration_m: p,
            hardpan_penetration_rate_mps: pr,
            v_long_mps: vx,
            v_lat_mps: vy,
            drive,
        };
        let f = t.forces(&g, &st);
        // The differential's second thrust is the full law's at that rim speed, bit for
        // bit, and the forces beside it are the plain law's.
        for strength in [1.0, 1.3] {
            let other_rim = rim + 1e-4;
            let (both, thrust) = t.forces_and_thrust_at(&g, &st, strength, other_rim);
            let other = WheelContactState { drive: Drive::Speed { rim_speed_mps: other_rim }, ..st };
            prop_assert_eq!(thrust.to_bits(), t.forces_in(&g, &other, strength).thrust_n.to_bits());
            prop_assert_eq!(bits(&both), bits(&t.forces_in(&g, &st, strength)));
        }
        for x in [f.normal_n, f.long_n, f.lat_n, f.slip, f.slip_angle_rad,
                  f.rolling_resistance_n, f.shear_limit_n, f.contact_length_m, f.soil_sinkage_m] {
            prop_assert!(x.is_finite(), "{f:?} for {st:?}");
        }
        prop_assert!(f.normal_n >= 0.0);
        prop_assert!(f.lat_n.abs() <= f.shear_limit_n * (1.0 + 1e-12));
    }

    #[test]
    fn cap_never_reverses_the_velocity(
        force in -1e6..1e6_f64, v in -10.0..10.0_f64, m in 1e-3..1e4_f64, dt in 1e-5..0.1_f64,
    ) {
        let f = cap_force_to_stop(force, v, m, dt);
        prop_assert!(f.is_finite());
        prop_assert!(f.abs() <= force.abs());
        prop_assert!(f * force >= 0.0, "sign kept");
        let v_new = v + f * dt / m;
        // Never reversed (up to rounding of the exact stop).
        prop_assert!(v_new * v >= -1e-12 * v * v, "{v} -> {v_new}");
        if force * v >= 0.0 {
            prop_assert_eq!(f, force);
        }
    }

    #[test]
    fn steering_and_pot_stay_finite(
        rate in finite(), torque in finite(), dt in 0.0..0.1_f64, angle in finite(), noise in finite(),
    ) {
        let mut a = SteeringActuator::default();
        for _ in 0..5 {
            a.step(rate, torque, dt);
        }
        let w = a.wheel_angle_rad();
        prop_assert!(w.is_finite());
        prop_assert!(w.abs() <= a.linkage().max_wheel_angle_rad);
        let pot = PotentiometerParams::default();
        let c = pot.reading_counts(angle, noise);
        prop_assert!(c <= pot.max_counts());
        prop_assert!(pot.angle_from_counts(c).is_finite());
    }
}
