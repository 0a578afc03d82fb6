//! `paddysim validate`: experiments on the simulated machine, each a scenario built from the
//! library, a measurement over seeds and a band from a published measurement, the geometry
//! or a closed form. The `sanity` tier (geometry, closed forms, the actuator) must pass; the
//! `published` tier is what the paddy's physics is measured against.

use crate::lab::sweep::SeedStat;
use crate::world::run::run;
use crate::world::sensors::AttitudeSensor;
use crate::world::simulation::Simulation;
use reports::figures::compare::{Comparison, MeanCi, Panel, Series};
use scenarios::driver::{BrakeSpec, DriverSpec, OpenLoopSpec, RearWheel, SteerProgram, TowSpec};
use scenarios::terrain::Roughness;
use scenarios::Scenario;
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// Seeds per experiment unless told otherwise (`paddysim validate --seeds`, and the check
/// `paddysim calibrate` runs on its fit).
pub const DEFAULT_SEEDS: u32 = 8;

/// Which experiments: the checks that must hold now, or the published measurements.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Tier {
    /// Geometry, closed forms and the actuator's own parameters.
    Sanity,
    /// Published measurements of transplanters in paddy.
    Published,
}

/// What an experiment measures, per seed.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Measure {
    /// A tow at this speed on the puddled paddy: pull / weight.
    Towed { speed_mps: f64 },
    /// The paper's row at this speed: the rear axle's resistance / load.
    Driven { speed_mps: f64 },
    /// A fixed-steering circle: the radius (or its ratio to the geometric one).
    Circle {
        firm: bool,
        steer_deg: f64,
        speed_mps: f64,
        inner_brake: bool,
        ratio: bool,
    },
    /// The gyro standing for 10 min: 1 when its heading is within ±2°, else 0.
    GyroDrift,
    /// A 15° steering step: time to reach it over the servo's rate-limited time.
    SteeringStep,
    /// A straight row with every noise off: the largest true offset, mm.
    StraightNoNoise,
    /// The machine standing on a 3 % cross slope: the antenna's lateral offset over
    /// `h · sin(roll)`.
    LeverArm,
    /// The controller driving a row along a 3 % cross slope with every noise off: the mean
    /// of its tilt-corrected estimate's offset minus the true offset of the reference
    /// point over the row's second half, cm.
    TiltEstimate,
    /// The rear wheels' sinkage over the soft layer's depth along a row.
    Sinkage,
}

/// One experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct Experiment {
    /// Its name (`--only`).
    pub name: String,
    /// What is measured.
    pub quantity: &'static str,
    /// Its unit ("1" for a ratio).
    pub unit: &'static str,
    /// Its tier.
    pub tier: Tier,
    /// The band the mean over seeds must fall in.
    pub band: [f64; 2],
    /// Where the band comes from.
    pub source: &'static str,
    /// How the comparison is made.
    pub note: &'static str,
    measure: Measure,
}

/// An experiment's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// The experiment's name.
    pub name: String,
    /// What is measured.
    pub quantity: String,
    /// Its unit.
    pub unit: String,
    /// Mean and 95 % interval over seeds.
    pub measured: SeedStat,
    /// The band.
    pub band: [f64; 2],
    /// Where the band comes from.
    pub source: String,
    /// How the comparison is made.
    pub note: String,
    /// Its tier.
    pub tier: Tier,
    /// The mean lies in the band.
    pub pass: bool,
}

const ICHIKAWA: &str = "Ichikawa et al. 1972, J. JSAM 34(3):220-227";

/// The suite, in the order `paddysim validate` runs and prints it.
pub fn suite() -> Vec<Experiment> {
    let mut out = resistance_experiments();
    out.extend(turning_experiments());
    out.extend(sinkage_and_gyro_experiments());
    out.extend(geometry_and_actuator_experiments());
    out
}

/// The motion resistance at the paper's three speeds, towed and driven (published).
fn resistance_experiments() -> Vec<Experiment> {
    let mut out = Vec::new();
    for v in [0.3, 0.7, 1.2] {
        out.push(Experiment {
            name: format!("resistance-towed-{v}"),
            quantity: "motion-resistance coefficient, towed (pull / weight)",
            unit: "1",
            tier: Tier::Published,
            band: [0.30, 0.68],
            source: ICHIKAWA,
            note: "wheels of a walking float-type transplanter in puddled fields (0.30-0.62 for 560 mm, 0.32-0.68 for 460 mm); compared as the whole machine's pull over its weight, floats not modelled",
            measure: Measure::Towed { speed_mps: v },
        });
        out.push(Experiment {
            name: format!("resistance-driven-{v}"),
            quantity: "motion-resistance coefficient of the driven rear axle (resistance / load)",
            unit: "1",
            tier: Tier::Published,
            band: [0.30, 0.68],
            source: ICHIKAWA,
            note: "the paper's row at this speed, the rear axle's resistance over its load over the metrics' window",
            measure: Measure::Driven { speed_mps: v },
        });
    }
    out
}

/// The turning circles: a braked turn and fixed steering on paddy (published), and
/// fixed steering on firm ground against the geometry (sanity).
fn turning_experiments() -> Vec<Experiment> {
    let mut out = Vec::new();
    out.push(Experiment {
        name: "brake-turn-40deg".into(),
        quantity: "turning radius, 40° steering, inner rear wheel braked, 0.3 m/s, paddy",
        unit: "m",
        tier: Tier::Published,
        band: [1.6, 2.5],
        source: "Nagasaka et al. 2004, Comput. Electron. Agric. 43:223-234 (about 2 m; as quoted in the domain notes, not seen in the excerpt read)",
        note: "path radius (track length over its turn) of the point under the antenna over the steady part; the geometry gives 1.3 m; the brake as the controller's U-turn applies it (uturn.inner_brake_fraction: half the wheel's rim speed taken; the source gives no strength)",
        measure: Measure::Circle {
            firm: false,
            steer_deg: 40.0,
            speed_mps: 0.3,
            inner_brake: true,
            ratio: false,
        },
    });
    for v in [0.3, 0.7, 1.2] {
        out.push(Experiment {
            name: format!("circle-20deg-paddy-{v}"),
            quantity: "turning radius at fixed 20° on paddy over the geometric radius",
            unit: "1",
            tier: Tier::Published,
            band: [1.5, 3.0],
            source: "Weise, Nagasaka, Taniwaki 2000, J. Agric. Eng. Res. 77(2):233-237 (\"much larger\" than geometric)",
            note: "the source gives no number: the band 1.5-3 is inferred (paddy-physics notes §3), not published",
            measure: Measure::Circle {
                firm: false,
                steer_deg: 20.0,
                speed_mps: v,
                inner_brake: false,
                ratio: true,
            },
        });
    }
    out.push(Experiment {
        name: "circle-20deg-firm".into(),
        quantity: "turning radius at fixed 20° on firm ground over the geometric radius",
        unit: "1",
        tier: Tier::Sanity,
        band: [0.98, 1.02],
        source: "geometry",
        note: "R = sqrt((L / tan δ)² + a²) for the point a ahead of the rear axle, at 0.3 m/s",
        measure: Measure::Circle {
            firm: true,
            steer_deg: 20.0,
            speed_mps: 0.3,
            inner_brake: false,
            ratio: true,
        },
    });
    out
}

/// The wheels on the hardpan and the gyro's drift (published).
fn sinkage_and_gyro_experiments() -> Vec<Experiment> {
    vec![
        Experiment {
            name: "sinkage-hardpan".into(),
            quantity: "rear wheels' sinkage over the soft layer's depth, paper row at 0.7 m/s",
            unit: "1",
            tier: Tier::Published,
            band: [0.9, 1.1],
            source: "domain notes: hardpan 15-20 cm down; riding machines' wheels run on the pan (Mori 1975)",
            note: "sampled every 0.2 s over the row after 5 s; 1 means the wheel rests on the hardpan wherever it lies",
            measure: Measure::Sinkage,
        },
        Experiment {
            name: "gyro-drift-10min".into(),
            quantity: "share of seeds whose gyro heading stays within ±2° over 10 min",
            unit: "1",
            tier: Tier::Published,
            band: [0.9, 1.0],
            source: "Zhang et al. 2013 (the paper): drift between -2° and +2° in 10 min",
            note: "the attitude sensor standing still for 600 s",
            measure: Measure::GyroDrift,
        },
    ]
}

/// The geometry of the antenna on a slope, the servo's step and a noise-free row (sanity).
fn geometry_and_actuator_experiments() -> Vec<Experiment> {
    vec![
        Experiment {
            name: "antenna-lever-arm".into(),
            quantity: "antenna's lateral offset on a 3 % cross slope over h·sin(roll)",
            unit: "1",
            tier: Tier::Sanity,
            band: [0.95, 1.05],
            source: "geometry",
            note: "the machine standing on the slope",
            measure: Measure::LeverArm,
        },
        Experiment {
            name: "tilt-corrected-estimate".into(),
            quantity: "controller's tilt-corrected offset minus the reference point's true offset, 3 % cross slope",
            unit: "cm",
            tier: Tier::Sanity,
            band: [-1.0, 1.0],
            source: "geometry",
            note: "paper-row-0.7 on a 3 % slope across the row, every noise off; the mean over the row's second half (the uncorrected antenna is h·sin(roll) = 7.5 cm off)",
            measure: Measure::TiltEstimate,
        },
        Experiment {
            name: "steering-step".into(),
            quantity: "time to reach 14.5° of a 15° step over the servo's closed form, no step lost",
            unit: "1",
            tier: Tier::Sanity,
            band: [0.9, 1.1],
            source: "the actuator's own parameters (servo rate and acceleration limits, gain)",
            note: "closed form: ramp at the acceleration limit, the rate limit, then the proportional approach; the potentiometer's 50 Hz and the 5 Hz ticks add a little; a lost stepper step counts as a failure",
            measure: Measure::SteeringStep,
        },
        Experiment {
            name: "straight-no-noise".into(),
            quantity: "largest true offset of a straight row with every noise off",
            unit: "mm",
            tier: Tier::Sanity,
            band: [0.0, 0.1],
            source: "sanity",
            note: "paper-row-0.7 with GPS, gyro, potentiometer and roughness noise off",
            measure: Measure::StraightNoNoise,
        },
    ]
}

/// The fields set on every experiment's scenario (`paddysim validate --set`, `[path,
/// value]`): the suite run on another machine than the built-ins', for example a
/// calibration's fit. Empty: the built-ins as they are.
pub type Machine = [(String, Value)];

/// The built-in scenario `name` with the fields of `machine` set.
fn builtin(name: &str, machine: &Machine) -> Result<Scenario, String> {
    crate::lab::gate::scenario_with(name, machine).map_err(|e| e.to_string())
}

/// A flat field (no slopes, no ditches) of the paper's row, paddy or firm ground.
fn flat(firm: bool, machine: &Machine) -> Result<Scenario, String> {
    let mut s = builtin("paper-row-0.7", machine)?;
    s.terrain.slopes.clear();
    s.terrain.ditches.clear();
    if firm {
        s.terrain.ground = builtin("go-turn-back", machine)?.terrain.ground;
    }
    s.run.stop_when_finished = false;
    Ok(s)
}

/// A field whose soil is the same everywhere: no hardpan roughness, no depth or strength
/// field.
fn uniform_ground(s: &mut Scenario) {
    s.terrain.roughness = Roughness::default();
    s.terrain.hardpan_depth_field.sigma = 0.0;
    s.terrain.soil_strength_field.sigma = 0.0;
}

/// Every noise off: GPS, gyro, potentiometer, and the soil's variability.
fn every_noise_off(s: &mut Scenario) {
    s.sensors.gps.noise_enabled = false;
    s.sensors.attitude.noise_enabled = false;
    s.actuator.potentiometer.noise_std_counts = 0.0;
    uniform_ground(s);
}

/// The whole field on a plane rising by `grade` to the left of the first row (its right
/// normal is `(cos ψ, −sin ψ)`), with no slopes or ditches of its own.
fn cross_slope(s: &mut Scenario, grade: f64) {
    let psi = s.controller.field.pass_plan().line(0).heading_rad;
    s.terrain.slopes.clear();
    s.terrain.ditches.clear();
    s.terrain.base_grade_x = grade * psi.cos();
    s.terrain.base_grade_y = -grade * psi.sin();
}

fn geometric_radius_m(s: &Scenario, steer_deg: f64) -> f64 {
    (s.vehicle.wheelbase_m / steer_deg.to_radians().tan())
        .hypot(s.vehicle.antenna_ahead_of_rear_axle_m)
}

fn circle_radius(
    firm: bool,
    steer_deg: f64,
    v: f64,
    brake: bool,
    seed: u64,
    machine: &Machine,
) -> Result<(f64, f64), String> {
    let mut s = flat(firm, machine)?;
    let geo = geometric_radius_m(&s, steer_deg);
    let settle_s = 10.0;
    s.run.speed_mps = v;
    s.run.duration_s = (settle_s + 1.2 * std::f64::consts::TAU * geo.max(1.0) * 2.0 / v).min(600.0);
    s.run.driver = DriverSpec::OpenLoop(OpenLoopSpec {
        steer: SteerProgram::Constant { deg: steer_deg },
        brake: brake.then_some(BrakeSpec {
            wheel: RearWheel::RearRight,
            fraction: s.controller.uturn.inner_brake_fraction,
            from_s: 0.0,
        }),
        rim_speed: None,
        settle_s,
    });
    let out = run(&s, seed, false).map_err(|e| e.to_string())?;
    let c = out
        .summary
        .wheels
        .circle
        .ok_or("the track turned less than half a circle")?;
    Ok((c.path_radius_m, geo))
}

/// The closed-form time for the steering servo to bring the wheel from 0 to `reach_deg` of
/// a `step_deg` step: the rate ramps up at the acceleration limit, runs at the rate limit
/// until the error falls to `max_rate / gain`, then closes exponentially with the time
/// constant `1 / gain` (the servo's proportional law), s.
fn servo_step_time_s(
    servo: &controller::config::ServoConfig,
    step_deg: f64,
    reach_deg: f64,
) -> f64 {
    let per_deg = servo.steps_per_wheel_rad * std::f64::consts::PI / 180.0;
    let rate_deg_s = servo.max_rate_hz / per_deg;
    let accel_s = servo.max_rate_hz / servo.max_accel_hz_per_s;
    let band_deg = servo.max_rate_hz / servo.gain_per_s / per_deg;
    let cruise_deg = (step_deg - band_deg).max(0.0);
    let approach_s = (band_deg.min(step_deg) / (step_deg - reach_deg))
        .ln()
        .max(0.0)
        / servo.gain_per_s;
    cruise_deg / rate_deg_s + 0.5 * accel_s + approach_s
}

/// One seed's value of a measure, on `machine`.
fn measure(m: Measure, seed: u64, machine: &Machine) -> Result<f64, String> {
    match m {
        Measure::Towed { speed_mps } => towed_coefficient(speed_mps, seed, machine),
        Measure::Driven { speed_mps } => driven_coefficient(speed_mps, seed, machine),
        Measure::Circle {
            firm,
            steer_deg,
            speed_mps,
            inner_brake,
            ratio,
        } => {
            let (r, geo) = circle_radius(firm, steer_deg, speed_mps, inner_brake, seed, machine)?;
            Ok(if ratio { r / geo } else { r })
        }
        Measure::GyroDrift => gyro_within_2deg(seed, machine),
        Measure::SteeringStep => steering_step_ratio(seed, machine),
        Measure::StraightNoNoise => straight_max_offset_mm(seed, machine),
        Measure::LeverArm => lever_arm_ratio(seed, machine),
        Measure::TiltEstimate => tilt_estimate_error_cm(seed, machine),
        Measure::Sinkage => sinkage_over_depth(seed, machine),
    }
}

/// The tow's pull over the weight: the machine towed at `speed_mps` on the puddled paddy
/// for 25 s, the first 10 s settling.
fn towed_coefficient(speed_mps: f64, seed: u64, machine: &Machine) -> Result<f64, String> {
    let mut s = flat(false, machine)?;
    s.run.duration_s = 25.0;
    s.run.driver = DriverSpec::Tow(TowSpec {
        speed_mps,
        steer_deg: 0.0,
        settle_s: 10.0,
    });
    let out = run(&s, seed, false).map_err(|e| e.to_string())?;
    out.summary
        .wheels
        .tow_coefficient
        .ok_or_else(|| "no pull".into())
}

/// The rear axle's resistance over its load on the paper's row at `speed_mps`, over the
/// metrics' window.
fn driven_coefficient(speed_mps: f64, seed: u64, machine: &Machine) -> Result<f64, String> {
    let s = builtin(&format!("paper-row-{speed_mps}"), machine)?;
    let out = run(&s, seed, false).map_err(|e| e.to_string())?;
    out.summary
        .wheels
        .resistance_coefficient_rear
        .ok_or_else(|| "no window".into())
}

/// 1 when the attitude sensor standing still for 600 s ends within ±2° of its start, else 0
/// (a share over seeds, the paper's drift figure).
fn gyro_within_2deg(seed: u64, machine: &Machine) -> Result<f64, String> {
    let s = builtin("paper-row-0.7", machine)?;
    let mut gyro =
        AttitudeSensor::new(s.sensors.attitude.clone(), seed, 0.0).map_err(|e| e.to_string())?;
    let dt = 1.0 / s.run.physics_hz;
    let steps = (600.0 * s.run.physics_hz).round() as u64;
    let mut last = None;
    for k in 0..=steps {
        let sample = gyro.step(
            k as f64 * dt,
            if k == 0 { 0.0 } else { dt },
            0.0,
            0.0,
            0.0,
            0.0,
        );
        if let Some(a) = sample {
            last = Some(a.heading_rad);
        }
    }
    let err_deg = last.ok_or("no attitude sample")?.to_degrees();
    Ok(if err_deg.abs() <= 2.0 { 1.0 } else { 0.0 })
}

/// The time the wheel takes to reach 14.5° of a 15° step over [`servo_step_time_s`]; an
/// error when a stepper step is lost.
fn steering_step_ratio(seed: u64, machine: &Machine) -> Result<f64, String> {
    let mut s = builtin("paper-row-0.7", machine)?;
    s.run.duration_s = 6.0;
    s.run.stop_when_finished = false;
    s.run.driver = DriverSpec::OpenLoop(OpenLoopSpec {
        steer: SteerProgram::Step {
            from_deg: 0.0,
            to_deg: 15.0,
            at_s: 1.0,
        },
        ..OpenLoopSpec::default()
    });
    let out = run(&s, seed, true).map_err(|e| e.to_string())?;
    if out.summary.counts.steps_lost > 0 {
        return Err(format!("{} steps lost", out.summary.counts.steps_lost));
    }
    let ticks = out.ticks.unwrap_or_default();
    let reached = ticks
        .iter()
        .find(|t| t.true_steer_rad.to_degrees() >= 14.5)
        .ok_or("the wheel never reached the step")?;
    Ok((reached.t_s - 1.0) / servo_step_time_s(&s.controller.servo, 15.0, 14.5))
}

/// The largest true offset of the paper's row at 0.7 m/s with every noise off, mm.
fn straight_max_offset_mm(seed: u64, machine: &Machine) -> Result<f64, String> {
    let mut s = builtin("paper-row-0.7", machine)?;
    every_noise_off(&mut s);
    let out = run(&s, seed, false).map_err(|e| e.to_string())?;
    let m = out
        .summary
        .metrics
        .true_offset
        .max_abs_m
        .ok_or("no sample")?;
    Ok(m * 1e3)
}

/// The antenna's offset across the row of the machine standing on a 3 % cross slope, over
/// `h · sin(roll)`.
fn lever_arm_ratio(seed: u64, machine: &Machine) -> Result<f64, String> {
    let mut s = flat(false, machine)?;
    cross_slope(&mut s, 0.03);
    uniform_ground(&mut s);
    s.run.duration_s = 3.0;
    s.run.driver = DriverSpec::OpenLoop(OpenLoopSpec {
        rim_speed: Some(scenarios::driver::SpeedProgram::Constant { mps: 0.0 }),
        settle_s: 0.0,
        ..OpenLoopSpec::default()
    });
    let mut sim = Simulation::new(&s, seed, false).map_err(|e| e.to_string())?;
    while sim.step() {}
    let st = sim.state();
    let antenna = s.vehicle.antenna();
    let h = antenna.above_ground_m;
    // The lever arm as the world gives it: the antenna's true position minus the
    // reference point's (the ground point under a level antenna), across the row.
    let heading = st.chassis.heading_rad;
    let across = nalgebra::Vector2::new(heading.cos(), -heading.sin());
    let (ax, ay) = sim.antenna_xy_m();
    let d = (nalgebra::Vector2::new(ax, ay)
        - nalgebra::Vector2::new(st.reference_m[0], st.reference_m[1]))
    .dot(&across);
    let expected = h * st.chassis.roll_rad.sin();
    Ok(d.abs() / expected.abs())
}

/// The mean of the controller's tilt-corrected offset minus the true offset over the
/// second half of a noise-free row along a 3 % cross slope, cm.
fn tilt_estimate_error_cm(seed: u64, machine: &Machine) -> Result<f64, String> {
    let mut s = builtin("paper-row-0.7", machine)?;
    cross_slope(&mut s, 0.03);
    every_noise_off(&mut s);
    let out = run(&s, seed, true).map_err(|e| e.to_string())?;
    let ticks = out.ticks.unwrap_or_default();
    let end_s = ticks.last().map_or(0.0, |t| t.t_s);
    let diffs: Vec<f64> = ticks
        .iter()
        .filter(|t| t.t_s >= 0.5 * end_s)
        .filter_map(|t| t.est_offset_m.map(|e| e - t.true_offset_m))
        .collect();
    (!diffs.is_empty())
        .then(|| 100.0 * diffs.iter().sum::<f64>() / diffs.len() as f64)
        .ok_or_else(|| "no estimate on the row".into())
}

/// The rear wheels' sinkage over the soft layer's depth on the paper's row at 0.7 m/s,
/// sampled every 0.2 s after 5 s where the layer is deeper than 1 cm.
fn sinkage_over_depth(seed: u64, machine: &Machine) -> Result<f64, String> {
    let s = builtin("paper-row-0.7", machine)?;
    let mut sim = Simulation::new(&s, seed, false).map_err(|e| e.to_string())?;
    let (mut sum, mut n) = (0.0, 0u64);
    let every = (s.run.physics_hz * 0.2).round().max(1.0) as u64;
    let mut k = 0u64;
    while sim.step() {
        k += 1;
        if !k.is_multiple_of(every) || sim.time_s() < 5.0 {
            continue;
        }
        for w in &sim.state().wheels[1..] {
            let depth = w.sinkage_m - w.hardpan_penetration_m;
            if depth > 0.01 {
                sum += w.sinkage_m / depth;
                n += 1;
            }
        }
    }
    (n > 0)
        .then(|| sum / n as f64)
        .ok_or_else(|| "no sample".into())
}

/// Run `experiments` over `seeds` on `machine`, on `threads` workers (all cores when
/// `None`), in a deterministic order. A seed whose measurement fails makes its experiment
/// fail; a field of `machine` that a scenario refuses is an error naming it.
pub fn run_suite(
    experiments: &[Experiment],
    seeds: &[u64],
    threads: Option<usize>,
    machine: &Machine,
) -> Result<Vec<Record>, String> {
    // A field the base row refuses is the caller's error, named once here, rather than a
    // failed seed in every experiment.
    builtin("paper-row-0.7", machine)?;
    use rayon::prelude::*;
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        builder = builder.num_threads(n.max(1));
    }
    let pool = builder.build().map_err(|e| e.to_string())?;
    let jobs: Vec<(usize, u64)> = (0..experiments.len())
        .flat_map(|e| seeds.iter().map(move |&s| (e, s)))
        .collect();
    let values: Vec<Result<f64, String>> = pool.install(|| {
        jobs.par_iter()
            .with_max_len(1)
            .map(|&(e, s)| measure(experiments[e].measure, s, machine))
            .collect()
    });
    Ok(experiments
        .iter()
        .enumerate()
        .map(|(i, e)| {
            let mine: Vec<&Result<f64, String>> = jobs
                .iter()
                .zip(&values)
                .filter(|((j, _), _)| *j == i)
                .map(|(_, v)| v)
                .collect();
            let ok: Vec<f64> = mine
                .iter()
                .filter_map(|v| v.as_ref().ok().copied())
                .collect();
            let failure = mine.iter().find_map(|v| v.as_ref().err());
            let measured = SeedStat::of(&ok);
            let pass = failure.is_none()
                && measured
                    .mean_m
                    .is_some_and(|m| m >= e.band[0] && m <= e.band[1]);
            Record {
                name: e.name.clone(),
                quantity: e.quantity.into(),
                unit: e.unit.into(),
                measured,
                band: e.band,
                source: e.source.into(),
                note: match failure {
                    Some(f) => format!("{} (a seed failed: {f})", e.note),
                    None => e.note.into(),
                },
                tier: e.tier,
                pass,
            }
        })
        .collect())
}

/// The records as a markdown table, after a line naming the fields of `machine` when it
/// sets any (without, the same bytes as [`markdown`]).
pub fn markdown_on(records: &[Record], machine: &Machine) -> String {
    if machine.is_empty() {
        return markdown(records);
    }
    let fields: Vec<String> = machine.iter().map(|(p, v)| format!("`{p}={v}`")).collect();
    format!(
        "On the built-ins with {} set on every experiment's scenario.\n\n{}",
        fields.join(", "),
        markdown(records)
    )
}

/// The records as a markdown table.
pub fn markdown(records: &[Record]) -> String {
    let mut s = String::from(
        "| experiment | tier | measured (mean ± 95 % CI) | band | unit | pass | source |\n|---|---|---|---|---|---|---|\n",
    );
    for r in records {
        let m = &r.measured;
        let measured = match (m.mean_m, m.ci95_m) {
            (Some(v), Some(ci)) => format!("{v:.3} ± {ci:.3}"),
            (Some(v), None) => format!("{v:.3} (n = {})", m.n),
            (None, _) => "—".into(),
        };
        s.push_str(&format!(
            "| {} | {} | {measured} | {}–{} | {} | {} | {} |\n",
            r.name,
            match r.tier {
                Tier::Sanity => "sanity",
                Tier::Published => "published",
            },
            r.band[0],
            r.band[1],
            r.unit,
            if r.pass { "yes" } else { "**no**" },
            r.source
        ));
    }
    s
}

/// The figures of a suite's records, as plain numbers for `reports`: one per family of
/// experiments (the motion resistance against speed, the paddy circles against speed) and
/// one per other experiment: the measured mean ± 95 % CI beside the band's ends. Each comes
/// with a file stem and a caption.
pub fn figures(records: &[Record]) -> Vec<(String, String, Comparison)> {
    let mc = |r: &Record| {
        r.measured.mean_m.map(|mean| MeanCi {
            mean,
            ci95: r.measured.ci95_m.unwrap_or(0.0),
            note: None,
        })
    };
    let band = |r: &Record| Some((r.band[0], r.band[1]));
    let mut out = Vec::new();
    let mut done: Vec<&str> = Vec::new();
    // Families: records named PREFIX-SPEED, drawn against speed.
    for (prefix, stem, title, y_label, series_of) in [
        (
            "resistance-",
            "validate_resistance",
            "Motion resistance against speed",
            "resistance / load (coefficient)",
            &["towed", "driven"][..],
        ),
        (
            "circle-20deg-paddy-",
            "validate_circle_paddy",
            "20° circle on paddy against speed",
            "radius / geometric radius (ratio; 1: the geometry)",
            &[""][..],
        ),
    ] {
        let family: Vec<&Record> = records
            .iter()
            .filter(|r| {
                r.name.starts_with(prefix)
                    && r.name
                        .rsplit('-')
                        .next()
                        .is_some_and(|v| v.parse::<f64>().is_ok())
            })
            .collect();
        if family.is_empty() {
            continue;
        }
        let speed = |r: &Record| r.name.rsplit('-').next().unwrap_or_default().to_string();
        let mut groups: Vec<String> = family.iter().map(|r| speed(r)).collect();
        groups.sort_by(|a, b| {
            a.parse::<f64>()
                .unwrap_or(0.0)
                .total_cmp(&b.parse::<f64>().unwrap_or(0.0))
        });
        groups.dedup();
        let find = |kind: &str, g: &str| {
            family
                .iter()
                .copied()
                .find(|r| speed(r) == g && (kind.is_empty() || r.name.contains(kind)))
        };
        let series: Vec<Series> = series_of
            .iter()
            .map(|kind| Series {
                label: if kind.is_empty() {
                    "measured".into()
                } else {
                    (*kind).into()
                },
                values: groups.iter().map(|g| find(kind, g).and_then(mc)).collect(),
            })
            .collect();
        let band = groups
            .iter()
            .map(|g| find(series_of[0], g).and_then(band))
            .collect();
        out.push((
            stem.to_string(),
            format!(
                "{title}: measured (mean ± 95 % CI) against the band ({}).",
                family[0].source
            ),
            Comparison {
                title: title.into(),
                x_label: "speed (m/s)".into(),
                groups,
                panels: vec![Panel {
                    y_label: y_label.into(),
                    series,
                    band,
                }],
            },
        ));
        done.extend(family.iter().map(|r| r.name.as_str()));
    }
    for r in records.iter().filter(|r| !done.contains(&r.name.as_str())) {
        out.push((
            format!("validate_{}", r.name.replace('-', "_")),
            format!(
                "{}: {}, measured (mean ± 95 % CI) against the band ({}).",
                r.name, r.quantity, r.source
            ),
            Comparison {
                title: r.name.clone(),
                x_label: String::new(),
                groups: vec![r.name.clone()],
                panels: vec![Panel {
                    y_label: if r.unit == "1" {
                        "ratio (dimensionless)".into()
                    } else {
                        r.unit.clone()
                    },
                    series: vec![Series {
                        label: "measured".into(),
                        values: vec![mc(r)],
                    }],
                    band: vec![band(r)],
                }],
            },
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Caught: the circle's growth band (R(1.2)/R(0.3) ≥ 1.02) had as its source "issue 12's
    /// reading of Weise et al. 2000", whose abstract states no speed trend: a band that an
    /// issue made up, failing the published tier. A band comes from a publication, the paper
    /// or the geometry, never from an issue.
    #[test]
    fn every_band_has_a_source_and_none_is_an_issue() {
        for e in suite() {
            assert!(!e.source.trim().is_empty(), "{}: no source", e.name);
            assert!(
                !e.source.to_lowercase().contains("issue"),
                "{}: its band's source is an issue: {}",
                e.name,
                e.source
            );
            assert!(e.band[0] <= e.band[1], "{}: band {:?}", e.name, e.band);
        }
    }
}
