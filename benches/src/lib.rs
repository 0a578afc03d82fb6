//! What the benchmarks in `benches/` share: the inputs they build (outside what they
//! measure), so that the criterion benches and the instruction-count benches measure the
//! same thing.

use controller::geodesy::FieldFrame;
use controller::nmea;
use sim::world::physics::World;
use sim::world::terrain::Terrain;
use vehicle_model::soil::{BekkerSoil, Ground};
use vehicle_model::tyre::{Drive, Tyre, WheelContactState};
use vehicle_model::vehicle::{VehicleParams, WheelId};

/// The rapier world on the 60-s bench row, rolling at 0.7 m/s after 400 steps (2 s), so
/// that the step measured is one of driving, not of standing.
pub fn rolling_world() -> World {
    let s = sim::lab::bench::sixty_second_row(0.7).expect("bench row");
    let plan = s.controller.field.pass_plan();
    let line = plan.line(0);
    let start = line.origin_m + line.direction() * 2.0;
    let mut world = World::new(
        Terrain::new(&s.terrain),
        s.vehicle.clone(),
        start.x,
        start.y,
        line.heading_rad,
        1.0 / s.run.physics_hz,
    )
    .expect("world");
    for _ in 0..400 {
        world.step(0.0, 0.7);
    }
    world
}

/// An RTK-fixed `$GPGGA` sentence of an antenna at `field_m` (x, y, height) at `t_s`
/// seconds past 01:00 UTC (within the first minute).
pub fn rtk_gga(frame: &FieldFrame, field_m: &nalgebra::Vector3<f64>, t_s: f64) -> Vec<u8> {
    let llh = frame.llh_from_field(field_m);
    let gga = nmea::Gga {
        talker: *b"GP",
        time_utc: Some(nmea::UtcTime {
            hour: 1,
            minute: 0,
            second: t_s,
        }),
        lat_deg: Some(llh.lat_deg()),
        lon_deg: Some(llh.lon_deg()),
        quality: nmea::FixQuality::RtkFixed,
        satellites: Some(12),
        hdop: Some(0.8),
        altitude_m: Some(llh.height_m),
        geoid_separation_m: Some(0.0),
        age_of_corrections_s: Some(1.0),
        station_id: None,
    };
    nmea::format_gga(&gga, &nmea::GgaFormat::default()).into_bytes()
}

/// A driven rear wheel rolling on puddled paddy at 0.7 m/s with a little side slip: the
/// soil–tyre force's input.
pub fn driven_wheel_on_paddy() -> (Tyre, Ground, WheelContactState) {
    let vehicle = VehicleParams::default();
    let tyre = vehicle.tyre(WheelId::RearLeft);
    let ground = Ground::paddy(BekkerSoil::puddled_paddy());
    let loads = vehicle.static_wheel_loads_n(9.81);
    let mut state = tyre.static_contact_state(
        &ground,
        loads.rear_each_n,
        Drive::Speed {
            rim_speed_mps: 0.75,
        },
    );
    state.v_long_mps = 0.7;
    state.v_lat_mps = 0.01;
    (tyre, ground, state)
}
