//! Macro-benchmarks: a whole closed-loop run, the figure behind "1,000× faster than real
//! time on one core", and the table sweep on all cores.
//! `cargo bench -p paddysim-benches --bench run`.
#![allow(missing_docs)] // criterion_group! generates undocumented items

use criterion::{criterion_group, criterion_main, Criterion};

fn run_60s(c: &mut Criterion) {
    let s = sim::lab::bench::sixty_second_row(0.7).expect("bench row");
    let mut group = c.benchmark_group("closed loop");
    group.sample_size(20);
    group.bench_function("60 s row at 0.7 m/s, 200 Hz (one core)", |b| {
        b.iter(|| sim::world::run::run(&s, 1, false).expect("runs"))
    });
    group.finish();
}

/// The paper's Table 1 with one seed per cell (27 runs) on all cores.
fn table_sweep(c: &mut Criterion) {
    let plan = sim::lab::bench::table_sweep_plan().expect("table sweep");
    let jobs: Vec<usize> = (0..plan.jobs()).collect();
    let mut group = c.benchmark_group("sweep");
    group.sample_size(10);
    group.bench_function("table sweep, 27 runs, all cores", |b| {
        b.iter(|| {
            sim::lab::sweep::run_jobs(&plan, &jobs, None, |r| assert!(r.is_ok())).expect("pool")
        })
    });
    group.finish();
}

criterion_group!(benches, run_60s, table_sweep);
criterion_main!(benches);
