//! Instruction-count benchmarks of the hot paths under Valgrind's callgrind (gungraun): the
//! soil–tyre force, one physics step, a controller cycle (attitude sample, GGA parse and
//! fix fusion, tick with the local filter, guidance and servo) and a whole 10-s paper row.
//!
//! Counts, unlike wall-clock times, are the same from one run to the next for one binary,
//! so `scripts/instructions-gate.sh` compares them with `benches/instructions-baseline.json`
//! in CI. Each benchmark's input is built in a `setup` function, which callgrind does not
//! count, and every input is fixed (no clock, no entropy). Each benchmark returns its input
//! with its result, so that dropping them is not counted either.
//!
//! Needs valgrind and `gungraun-runner` of the same version as the `gungraun` crate:
//! `cargo bench -p paddysim-benches --bench instructions`.
#![allow(missing_docs)] // library_benchmark_group! and main! generate undocumented items

use std::hint::black_box;

use controller::config::ControllerConfig;
use controller::controller::{AttitudeSample, Controller, Status};
use gungraun::{
    library_benchmark, library_benchmark_group, main, Callgrind, LibraryBenchmarkConfig,
};
use scenarios::Scenario;
use sim::world::physics::World;
use sim::world::run::RunOutput;
use vehicle_model::soil::Ground;
use vehicle_model::tyre::{Tyre, WheelContactState, WheelForces};

use paddysim_benches::driven_wheel_on_paddy;

#[library_benchmark]
#[bench::driven_wheel_on_paddy(setup = driven_wheel_on_paddy)]
fn soil_tyre_force(
    input: (Tyre, Ground, WheelContactState),
) -> (WheelForces, (Tyre, Ground, WheelContactState)) {
    let (tyre, ground, state) = &input;
    let forces = tyre.forces(black_box(ground), black_box(state));
    (forces, input)
}

use paddysim_benches::rolling_world;

#[library_benchmark]
#[bench::rolling_at_0_7(setup = rolling_world)]
fn physics_step(mut world: World) -> World {
    world.step(black_box(0.01), black_box(0.7));
    world
}

/// Fix rate of the controller cycle, Hz (the receiver's default).
const CYCLE_HZ: f64 = 5.0;

/// A controller in steady state on the first line of the default field: 20 cycles of an
/// attitude sample, an RTK-fixed GGA sentence 0.7 m/s further along the line and a tick,
/// and the next cycle's inputs (time, attitude, sentence).
struct SteadyController {
    ctl: Controller,
    t_s: f64,
    attitude: AttitudeSample,
    sentence: Vec<u8>,
}

/// The GGA sentence of an antenna `along_m` down the first line of `ctl`'s field at `t_s`.
fn gga_on_line(ctl: &Controller, cfg: &ControllerConfig, t_s: f64, along_m: f64) -> Vec<u8> {
    let line = cfg.field.pass_plan().line(0);
    let p = line.origin_m + line.direction() * along_m;
    paddysim_benches::rtk_gga(
        ctl.field_frame(),
        &nalgebra::Vector3::new(p.x, p.y, cfg.antenna.height_m),
        t_s,
    )
}

fn steady_controller() -> SteadyController {
    let cfg = ControllerConfig::default();
    let mut ctl = Controller::new(cfg.clone()).expect("default config");
    // Heading along the first line.
    let attitude = AttitudeSample {
        heading_rad: cfg.field.pass_plan().line(0).heading_rad,
        yaw_rate_radps: 0.0,
        roll_rad: 0.0,
        pitch_rad: 0.0,
    };
    let speed_mps = 0.7;
    let cycle = |ctl: &mut Controller, k: u32| -> (f64, Vec<u8>) {
        let t_s = 0.1 + f64::from(k) / CYCLE_HZ;
        (t_s, gga_on_line(ctl, &cfg, t_s, 1.0 + speed_mps * t_s))
    };
    for k in 0..20 {
        let (t_s, sentence) = cycle(&mut ctl, k);
        ctl.on_attitude(t_s, attitude).expect("finite");
        ctl.on_nmea(t_s, &sentence).expect("a valid sentence");
        ctl.tick(t_s + 0.01).expect("monotonic");
    }
    let (t_s, sentence) = cycle(&mut ctl, 20);
    SteadyController {
        ctl,
        t_s,
        attitude,
        sentence,
    }
}

#[library_benchmark]
#[bench::steady_on_line(setup = steady_controller)]
fn controller_tick(mut s: SteadyController) -> (Status, SteadyController) {
    let t = black_box(s.t_s);
    s.ctl.on_attitude(t, black_box(s.attitude)).expect("finite");
    s.ctl
        .on_nmea(t, black_box(&s.sentence))
        .expect("a valid sentence");
    let status = s.ctl.tick(t + 0.01).expect("monotonic");
    (status, s)
}

/// The built-in `paper-row-0.7` cut to 10 s.
fn ten_second_paper_row() -> Scenario {
    let mut s = scenarios::builtin::get("paper-row-0.7")
        .expect("built-in paper-row-0.7")
        .expect("parses");
    s.run.duration_s = 10.0;
    s
}

#[library_benchmark]
#[bench::paper_row_0_7(setup = ten_second_paper_row)]
fn row_10s(s: Scenario) -> (RunOutput, Scenario) {
    let out = sim::world::run::run(black_box(&s), 1, false).expect("runs");
    (out, s)
}

library_benchmark_group!(
    name = hot_paths,
    benchmarks = [soil_tyre_force, physics_step, controller_tick, row_10s]
);

main!(
    // Instructions are the gated figure: without the cache simulation callgrind runs about
    // twice as fast. The benchmarks run in `/`, not in the checkout: valgrind and the process
    // start up from the working directory's path, and its length moved malloc's later counts.
    config = LibraryBenchmarkConfig::default()
        .tool(Callgrind::with_args(["--cache-sim=no"]))
        .current_dir("/"),
    library_benchmark_groups = hot_paths
);
