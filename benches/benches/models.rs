//! Micro-benchmarks of the models: one soil–tyre force evaluation and one physics step of
//! the rapier world. `cargo bench -p paddysim-benches --bench models`.
#![allow(missing_docs)] // criterion_group! generates undocumented items

use criterion::{black_box, criterion_group, criterion_main, Criterion};

fn soil_tyre_force(c: &mut Criterion) {
    let (tyre, ground, state) = paddysim_benches::driven_wheel_on_paddy();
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
