//! Macro-benchmarks: a whole closed-loop run, the figure behind "1,000× faster than real
//! time on one core". `cargo bench -p paddysim-benches --bench run`.
#![allow(missing_docs)] // criterion_group! generates undocumented items

use criterion::{criterion_group, criterion_main, Criterion};
use scenarios::Scenario;

/// A 60-second row at 0.7 m/s in the paddy at the default 200 Hz, run to the end.
fn sixty_second_row() -> Scenario {
    let mut s = scenarios::builtin::get("paper-row-0.7")
        .expect("built-in")
        .expect("valid");
    s.controller.field.row_length_m = 60.0;
    s.terrain.area.y1_m = 80.0;
    s.run.duration_s = 60.0;
    s.run.stop_when_finished = false;
    s
}

fn run_60s(c: &mut Criterion) {
    let s = sixty_second_row();
    let mut group = c.benchmark_group("closed loop");
    group.sample_size(20);
    group.bench_function("60 s row, 200 Hz (one core)", |b| {
        b.iter(|| sim::run::run(&s, 1, false).expect("runs"))
    });
    group.finish();
}

criterion_group!(benches, run_60s);
criterion_main!(benches);
