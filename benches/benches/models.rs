//! Micro-benchmarks of the models: one soil–tyre force evaluation and one physics step of
//! the rapier world. `cargo bench -p paddysim-benches --bench models`.
#![allow(missing_docs)] // criterion_group! generates undocumented items

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use vehicle_model::soil::{BekkerSoil, Ground};
use vehicle_model::tyre::Drive;
use vehicle_model::vehicle::{VehicleParams, WheelId};

fn soil_tyre_force(c: &mut Criterion) {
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
    c.bench_function("soil-tyre force (driven wheel on puddled paddy)", |b| {
        b.iter(|| tyre.forces(black_box(&ground), black_box(&state)))
    });
}

fn physics_step(c: &mut Criterion) {
    let mut world = paddysim_benches::rolling_world();
    c.bench_function("physics step (rapier world, 3 ray wheels, 200 Hz)", |b| {
        b.iter(|| world.step(black_box(0.01), 0.7))
    });
}

criterion_group!(benches, soil_tyre_force, physics_step);
criterion_main!(benches);
