//! The world checked against physics: closed forms and limits.
#![allow(clippy::unwrap_used)]

use scenarios::terrain::{Ditch, Rect, Slope, TerrainSpec};
use sim::world::physics::World;
use sim::world::terrain::Terrain;
use vehicle_model::soil::{BekkerSoil, Ground};
use vehicle_model::vehicle::{VehicleParams, WheelId};
use vehicle_model::STANDARD_GRAVITY_MPS2;

const DT: f64 = 1.0 / 200.0;

fn area() -> Rect {
    Rect {
        x0_m: -30.0,
        y0_m: -30.0,
        x1_m: 30.0,
        y1_m: 60.0,
    }
}

fn terrain(ground: Ground) -> TerrainSpec {
    TerrainSpec {
        area: area(),
        grid_m: 0.5,
        ground,
        ..TerrainSpec::default()
    }
}

fn world(spec: &TerrainSpec, x: f64, y: f64, heading: f64) -> World {
    World::new(
        Terrain::new(spec),
        VehicleParams::default(),
        x,
        y,
        heading,
        DT,
    )
    .unwrap()
}

fn run(w: &mut World, seconds: f64, steer: f64, speed: f64) {
    for _ in 0..(seconds / DT).round() as u32 {
        w.step(steer, speed);
    }
}

/// Ramp the speed up from rest over one second, as the runs do.
fn start(w: &mut World, steer: f64, speed: f64) {
    for k in 0..(1.0 / DT).round() as u32 {
        w.step(steer, speed * f64::from(k) * DT);
    }
}

/// Least-squares circle (Kåsa) through points: returns the radius (the summary's fit).
fn fit_radius(points: &[(f64, f64)]) -> f64 {
    let pts: Vec<[f64; 2]> = points.iter().map(|&(x, y)| [x, y]).collect();
    sim::world::wheel_stats::fit(&pts).unwrap().radius_m
}

fn circle_radius(ground: Ground, steer_deg: f64, speed: f64) -> f64 {
    let spec = terrain(ground);
    let mut w = world(&spec, 0.0, 0.0, 0.0);
    start(&mut w, steer_deg.to_radians(), speed);
    run(&mut w, 4.0, steer_deg.to_radians(), speed);
    let mut pts = Vec::new();
    for _ in 0..60 {
        run(&mut w, 1.0, steer_deg.to_radians(), speed);
        let o = w.chassis_state().origin_m;
        pts.push((o.x, o.y));
    }
    fit_radius(&pts)
}

#[test]
fn on_firm_ground_a_fixed_steering_angle_drives_the_kinematic_circle() {
    let v = VehicleParams::default();
    let r = circle_radius(Ground::asphalt(), 20.0, 0.3);
    let kinematic = v.kinematic_turn_radius_m(20f64.to_radians());
    eprintln!("firm ground, 20°: radius {r:.3} m, kinematic {kinematic:.3} m");
    assert!(
        (r / kinematic - 1.0).abs() < 0.03,
        "radius {r} vs {kinematic}"
    );
}

#[test]
fn on_paddy_soil_the_circle_is_wider() {
    let v = VehicleParams::default();
    let kinematic = v.kinematic_turn_radius_m(20f64.to_radians());
    let firm = circle_radius(Ground::asphalt(), 20.0, 0.3);
    let paddy = circle_radius(Ground::default(), 20.0, 0.3);
    eprintln!(
        "20° steering at 0.3 m/s: firm {firm:.3} m, paddy {paddy:.3} m, kinematic {kinematic:.3} m"
    );
    // In the field the rear differential is locked: the locked axle's wheels scrub in the
    // turn, and turning against that couple asks the front wheel for a side force the
    // slurry over the pan gives poorly (its lateral friction 0.45, fitted on the 20°
    // circle), so the machine runs at large slip angles on a circle much wider than the
    // geometry (Weise et al. 2000): 2.6 × on the uniform default paddy (7.84 m).
    assert!(paddy > 1.5 * firm, "paddy {paddy} vs firm {firm}");
}

#[test]
fn at_rest_on_a_slope_the_vehicle_holds() {
    // A 10 % slope rising along +y, the machine facing up it, rear wheels held (rim 0).
    let mut spec = terrain(Ground::default());
    spec.base_grade_y = 0.10;
    // The machine is built level and settles onto the slope in its first seconds.
    let mut w = world(&spec, 0.0, 0.0, 0.0);
    run(&mut w, 3.0, 0.0, 0.0);
    let before = w.chassis_state().origin_m;
    run(&mut w, 10.0, 0.0, 0.0);
    let after = w.chassis_state().origin_m;
    let moved = (after - before).xy().norm();
    eprintln!("10 % slope, 10 s at rest: moved {:.3} mm", moved * 1e3);
    assert!(moved < 1e-3, "slid {moved} m");
    // Across the slope too.
    let mut w = world(&spec, 0.0, 0.0, std::f64::consts::FRAC_PI_2);
    run(&mut w, 3.0, 0.0, 0.0);
    let before = w.chassis_state().origin_m;
    run(&mut w, 10.0, 0.0, 0.0);
    let moved = (w.chassis_state().origin_m - before).xy().norm();
    assert!(moved < 1e-3, "slid sideways {moved} m");
}

#[test]
fn sinkage_on_flat_soil_matches_bekkers_closed_form() {
    // A soft layer deep enough that the hardpan is never reached.
    let soil = BekkerSoil::clayey_thailand_55pct();
    let ground = Ground::Paddy {
        soil: soil.clone(),
        soft_layer_depth_m: 0.5,
        hardpan_stiffness_n_per_m: 2e5,
        hardpan_damping_n_s_per_m: 5e3,
        hardpan_friction_coeff: 0.6,
        hardpan_lateral_friction_coeff: 0.25,
        slurry_unit_weight_n_per_m3: 15_000.0,
        hardpan_lug_cohesion_pa: 10_000.0,
    };
    let spec = terrain(ground);
    let mut w = world(&spec, 0.0, 0.0, 0.0);
    run(&mut w, 3.0, 0.0, 0.0);
    let v = VehicleParams::default();
    // The floats are lowered on paddy and carry their share.
    let loads = v.static_wheel_loads_with_floats_n(STANDARD_GRAVITY_MPS2);
    for (k, wheel) in WheelId::ALL.into_iter().enumerate() {
        let tyre = v.tyre(wheel);
        let load = if wheel == WheelId::Front {
            loads.front_n
        } else {
            loads.rear_each_n
        };
        // z0 = [3W / ((3 − n)(k_c + b k_φ) √D)]^(2/(2n+1)), written out here.
        let b = tyre.width_m;
        let d = 2.0 * tyre.radius_m;
        let z0 = (3.0 * load / ((3.0 - soil.n) * (soil.k_c + b * soil.k_phi) * d.sqrt()))
            .powf(2.0 / (2.0 * soil.n + 1.0));
        let z = w.wheels()[k].sinkage_m;
        eprintln!(
            "{wheel:?}: sinkage {:.2} mm, Bekker {:.2} mm",
            z * 1e3,
            z0 * 1e3
        );
        assert!((z / z0 - 1.0).abs() < 0.03, "{wheel:?}: {z} vs {z0}");
    }
}

#[test]
fn a_straight_run_on_flat_ground_stays_on_its_line() {
    let spec = terrain(Ground::default());
    let mut w = world(&spec, 0.0, 0.0, 0.0);
    let mut worst: f64 = 0.0;
    start(&mut w, 0.0, 0.7);
    for _ in 0..40 {
        run(&mut w, 0.5, 0.0, 0.7);
        worst = worst.max(w.chassis_state().origin_m.x.abs());
    }
    eprintln!(
        "straight: y {:.3} m, worst x {worst:e}",
        w.chassis_state().origin_m.y
    );
    assert!(worst < 1e-3, "drifted {worst} m sideways");
    assert!(w.chassis_state().origin_m.y > 10.0, "it drove");
}

#[test]
fn driving_along_a_ditch_rolls_the_chassis_and_pushes_it_sideways() {
    // A hidden groove whose left bank lies under the right rear wheel's track (x = 0.6 m,
    // the track is 1.2 m): the wheel sinks deeper and slides down the bank, towards +x.
    let mut spec = terrain(Ground::default());
    spec.ditches.push(Ditch {
        x0_m: 0.9,
        y0_m: 4.0,
        x1_m: 0.9,
        y1_m: 30.0,
        depth_m: 0.08,
        width_m: 1.0,
    });
    let mut w = world(&spec, 0.0, 0.0, 0.0);
    let mut max_roll: f64 = 0.0;
    start(&mut w, 0.0, 0.5);
    for _ in 0..30 {
        run(&mut w, 0.5, 0.0, 0.5);
        max_roll = max_roll.max(w.chassis_state().roll_rad);
    }
    let x = w.chassis_state().origin_m.x;
    eprintln!(
        "ditch: max roll {:.2}°, sideways {:.3} m",
        max_roll.to_degrees(),
        x
    );
    // The bank under the wheel lies cos²(0.3π) · 8 cm = 2.8 cm lower than the hardpan under
    // the left wheel: atan(0.028 / 1.2) = 1.3° of roll, if the wheel stays where it was.
    assert!(
        max_roll > 1f64.to_radians(),
        "roll {max_roll} rad towards the ditch"
    );
    assert!(x > 0.01, "pushed towards the ditch by {x} m");
}

#[test]
fn a_cross_slope_rolls_the_chassis() {
    let mut spec = terrain(Ground::asphalt());
    spec.slopes.push(Slope {
        region: area(),
        grade_x: -0.05,
        grade_y: 0.0,
        blend_m: 0.0,
    });
    let mut w = world(&spec, 0.0, 0.0, 0.0);
    run(&mut w, 2.0, 0.0, 0.0);
    // Falling to the right (−x is higher... grade_x < 0: lower towards +x, the right side).
    let roll = w.chassis_state().roll_rad;
    assert!((roll - 0.05f64.atan()).abs() < 0.005, "roll {roll}");
}

#[test]
fn the_height_field_is_the_terrains_hardpan() {
    let mut spec = terrain(Ground::default());
    spec.grid_m = 0.1;
    spec.ditches.push(Ditch {
        x0_m: 3.0,
        y0_m: 10.0,
        x1_m: 8.0,
        y1_m: 20.0,
        depth_m: 0.15,
        width_m: 0.8,
    });
    spec.base_grade_y = 0.01;
    let w = world(&spec, 0.0, 0.0, 0.0);
    let t = w.terrain();
    let mut worst: f64 = 0.0;
    for i in 0..50 {
        for j in 0..50 {
            let (x, y) = (2.0 + 0.1234 * f64::from(i), 9.0 + 0.2345 * f64::from(j));
            let (h, n) = w.hardpan_below(&nalgebra::Vector3::new(x, y, 0.5));
            worst = worst.max((h - t.hardpan_height_m(x, y)).abs());
            assert!(n.z > 0.5);
        }
    }
    // Linear interpolation of a 10 cm grid over a cos² groove of 0.8 m (curvature up to
    // 4.6 /m): h²·f″/8 ≈ 6 mm along a grid axis, a little more across the diagonals.
    assert!(worst < 0.01, "height field off by {worst} m");
}
