//! Vehicle geometry, static loads, turning radius, parameter (de)serialisation.

use vehicle_model::vehicle::box_inertias_kgm2;
use vehicle_model::{VehicleParams, WheelId, STANDARD_GRAVITY_MPS2};

const G: f64 = STANDARD_GRAVITY_MPS2;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

#[test]
fn static_loads_sum_to_weight_and_balance_moments() {
    let p = VehicleParams::default();
    let loads = p.static_wheel_loads_n(G);
    let w = p.mass_kg * G;
    assert!(close(loads.total_n(), w, 1e-12), "{loads:?}");
    // Moment about the rear axle: front load × wheelbase = weight × CG lever.
    assert!(close(
        loads.front_n * p.wheelbase_m,
        w * p.cg_ahead_of_rear_axle_m,
        1e-12
    ));
    // Moment about the front contact: rear loads × wheelbase = weight × (L − a).
    assert!(close(
        2.0 * loads.rear_each_n * p.wheelbase_m,
        w * (p.wheelbase_m - p.cg_ahead_of_rear_axle_m),
        1e-12
    ));
    // Rear-heavy by assumption.
    assert!(loads.rear_each_n * 2.0 > loads.front_n);
}

#[test]
fn static_loads_follow_the_cg() {
    let mut p = VehicleParams::default();
    p.cg_ahead_of_rear_axle_m = p.wheelbase_m;
    let l = p.static_wheel_loads_n(G);
    assert!(close(l.front_n, p.mass_kg * G, 1e-12) && l.rear_each_n.abs() < 1e-9);
    p.cg_ahead_of_rear_axle_m = 0.0;
    let l = p.static_wheel_loads_n(G);
    assert!(l.front_n.abs() < 1e-9 && close(l.rear_each_n, 0.5 * p.mass_kg * G, 1e-12));
}

#[test]
fn slope_loads_balance_forces_and_moments() {
    let p = VehicleParams::default();
    for deg in [-15.0_f64, -10.0, -5.0, 0.0, 5.0, 10.0, 15.0] {
        let th = deg.to_radians();
        let l = p.static_wheel_loads_on_slope_n(G, th);
        let w = p.mass_kg * G;
        assert!(close(l.total_n(), w * th.cos(), 1e-12));
        // Moments about the rear contact line (in the slope plane): the normal weight component
        // acts at lever a, the along-slope component (nose up pulls back) at height h.
        let moment = l.front_n * p.wheelbase_m - w * th.cos() * p.cg_ahead_of_rear_axle_m
            + w * th.sin() * p.cg_height_m;
        assert!(moment.abs() < 1e-9 * w, "{deg}: {moment}");
    }
    // Nose up moves load to the rear.
    let up = p.static_wheel_loads_on_slope_n(G, 10f64.to_radians());
    let flat = p.static_wheel_loads_n(G);
    assert!(up.rear_each_n > flat.rear_each_n * 10f64.to_radians().cos());
}

#[test]
fn kinematic_turn_radius() {
    let p = VehicleParams::default();
    for deg in [1.0_f64, 5.0, 7.0, 20.0, 40.0] {
        let d = deg.to_radians();
        assert!(close(
            p.kinematic_turn_radius_m(d) * d.tan(),
            p.wheelbase_m,
            1e-12
        ));
        assert!(close(
            p.kinematic_turn_radius_m(-d),
            -p.kinematic_turn_radius_m(d),
            1e-12
        ));
        // Yaw rate = v / R.
        let v = 0.7;
        assert!(close(
            p.kinematic_yaw_rate_radps(v, d),
            v / p.kinematic_turn_radius_m(d),
            1e-12
        ));
    }
    assert_eq!(p.kinematic_turn_radius_m(0.0), f64::INFINITY);
    assert!(p.kinematic_turn_radius_m(0.0).is_infinite());
    assert_eq!(p.kinematic_yaw_rate_radps(1.0, 0.0), 0.0);
    assert!(close(
        p.min_turn_radius_m(),
        p.wheelbase_m / p.max_steer_rad.tan(),
        1e-12
    ));
    // A larger steering angle gives a tighter turn.
    assert!(p.kinematic_turn_radius_m(0.2) < p.kinematic_turn_radius_m(0.1));
}

#[test]
fn default_inertias_are_those_of_the_box() {
    let p = VehicleParams::default();
    let [yaw, roll, pitch] =
        box_inertias_kgm2(p.mass_kg, p.body_length_m, p.body_width_m, p.body_height_m);
    assert_eq!(p.yaw_inertia_kgm2, yaw);
    assert_eq!(p.roll_inertia_kgm2, roll);
    assert_eq!(p.pitch_inertia_kgm2, pitch);
    let m = p.mass_kg;
    let (l, w, h) = (p.body_length_m, p.body_width_m, p.body_height_m);
    assert!(close(yaw, m * (l * l + w * w) / 12.0, 1e-12));
    assert!(close(roll, m * (w * w + h * h) / 12.0, 1e-12));
    assert!(close(pitch, m * (l * l + h * h) / 12.0, 1e-12));
    // Yaw is the largest inertia of a long, flat body.
    assert!(yaw > pitch && pitch > roll);
}

#[test]
fn geometry_points() {
    let p = VehicleParams::default();
    let f = p.wheel_centre(WheelId::Front);
    assert_eq!(f.ahead_of_rear_axle_m, p.wheelbase_m);
    assert_eq!(f.right_of_centre_m, 0.0);
    assert_eq!(f.above_ground_m, p.front_wheel_radius_m);
    let rl = p.wheel_centre(WheelId::RearLeft);
    let rr = p.wheel_centre(WheelId::RearRight);
    assert_eq!(rr.right_of_centre_m - rl.right_of_centre_m, p.rear_track_m);
    assert_eq!(rl.ahead_of_rear_axle_m, 0.0);
    assert_eq!(p.antenna().above_ground_m, 2.5);
    assert!(!WheelId::Front.is_driven());
    assert!(WheelId::RearLeft.is_driven() && WheelId::RearRight.is_driven());
    assert_eq!(p.tyre(WheelId::RearLeft).radius_m, p.rear_wheel_radius_m);
    assert_eq!(p.tyre(WheelId::Front).width_m, p.front_wheel_width_m);
}

#[test]
fn validate_and_serde() {
    let p = VehicleParams::default();
    p.validate().unwrap();
    let json = serde_json::to_string(&p).unwrap();
    let back: VehicleParams = serde_json::from_str(&json).unwrap();
    assert_eq!(back, p);
    // A scenario may override a subset of the fields.
    let part: VehicleParams = serde_json::from_str(r#"{"mass_kg": 650.0}"#).unwrap();
    assert_eq!(part.mass_kg, 650.0);
    assert_eq!(part.wheelbase_m, p.wheelbase_m);
    // Unknown fields are rejected.
    assert!(serde_json::from_str::<VehicleParams>(r#"{"mass": 650.0}"#).is_err());
    let mut bad = p.clone();
    bad.cg_ahead_of_rear_axle_m = 2.0 * bad.wheelbase_m;
    assert!(bad.validate().is_err());
    let mut bad = p;
    bad.mass_kg = -1.0;
    assert!(bad.validate().is_err());
}
