//! The closed loop: the world, its sensors, the real controller and the steering actuator,
//! stepped together, with the log and the metrics.
//!
//! # The order of one physics step (written down here, and only here)
//! At step `k`, time `t = k · dt`, for `k = 0 … N − 1` with `N = duration_s · physics_hz`
//! (rounded): the last step ends at `t = duration_s`, which is the run's `sim_time_s`.
//! 1. **Sense.** The true state at `t`: the GPS receiver takes a fix at its epochs (the
//!    antenna's true position, so roll and pitch move it) and queues the sentence for its
//!    arrival one frame-transmission time later; the attitude sensor integrates its gyro and
//!    samples at its rate; the potentiometer is read at its rate.
//! 2. **Deliver** to the controller, in time order: every queued sentence whose arrival is
//!    at or before `t` (stamped with its arrival time), the attitude sample, the
//!    potentiometer reading (which returns a stepper command).
//! 3. **Control.** At the controller's 5 Hz ticks (`control_phase_s` after each whole
//!    second and every 200 ms from there): `Controller::tick(t)`, which returns the
//!    stepper command and the status; the tick is logged and the metrics updated.
//! 4. **Actuate.** The stepper runs the last command for `dt` against the steering load;
//!    the linkage gives the front-wheel angle.
//! 5. **Step the world** with that front-wheel angle and the rim speed of the rear wheels.
//!
//! # The divergence guard
//! The state the world starts in and the state after every step go through
//! [`guard::check_state`] (speed, depth below the hardpan, height above the surface, roll,
//! pitch, NaN or infinity); the controller's stepper command is checked before it reaches
//! the actuator and every log record before it is kept. The first failure stops the run:
//! its summary says where and why (`events.diverged`) and `finished` is false. No
//! non-finite number reaches the actuator, the metrics or the log.

use crate::world::events::{EventTracker, Events};
use crate::world::guard::{self, Divergence};
use crate::world::metrics::{Accumulator, OffsetStat};
use crate::world::physics::{World, WorldError};
use crate::world::rng;
use crate::world::sensors::{AttitudeSensor, GpsReceiver, ParamError};
use crate::world::terrain::Terrain;
use controller::config::ConfigError;
use controller::controller::{PotentiometerReading, Status};
use controller::guidance::GuidanceLine;
use controller::uturn::Mode;
use controller::Controller;
use nalgebra::Vector2;
use rand_distr::{Distribution, StandardNormal};
use scenarios::Scenario;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use vehicle_model::steering::SteeringActuator;
use vehicle_model::vehicle::BodyPoint;

/// Why a run could not start.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunError {
    /// The scenario is not valid.
    #[error("scenario: {0}")]
    Scenario(#[from] scenarios::ScenarioError),
    /// The controller refused its configuration.
    #[error("controller: {0}")]
    Config(#[from] ConfigError),
    /// A sensor refused its parameters.
    #[error("{0}")]
    Sensor(#[from] ParamError),
    /// The world could not be built.
    #[error("world: {0}")]
    World(#[from] WorldError),
}

/// One controller tick of the log: the truth, what the sensors said, what the controller
/// did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TickRecord {
    /// Time, s.
    pub t_s: f64,
    /// True reference point (ground point under a level antenna), field x, m.
    pub true_x_m: f64,
    /// True reference point, field y, m.
    pub true_y_m: f64,
    /// True heading, rad.
    pub true_heading_rad: f64,
    /// True roll, rad.
    pub true_roll_rad: f64,
    /// True pitch, rad.
    pub true_pitch_rad: f64,
    /// True ground speed, m/s.
    pub true_speed_mps: f64,
    /// True front-wheel angle, rad.
    pub true_steer_rad: f64,
    /// Sinkage of the front, rear-left and rear-right wheels, m.
    pub sinkage_m: [f64; 3],
    /// Longitudinal slip of the three wheels.
    pub slip: [f64; 3],
    /// The last GPS measurement of the antenna, field x, m (empty without a fix).
    pub gps_x_m: Option<f64>,
    /// The last GPS measurement of the antenna, field y, m.
    pub gps_y_m: Option<f64>,
    /// Heading the attitude sensor reports, rad.
    pub gyro_heading_rad: Option<f64>,
    /// Controller mode.
    pub mode: Mode,
    /// Pass.
    pub pass: u32,
    /// Estimated x, m.
    pub est_x_m: Option<f64>,
    /// Estimated y, m.
    pub est_y_m: Option<f64>,
    /// Estimated heading, rad.
    pub est_heading_rad: Option<f64>,
    /// The controller's offset, m.
    pub est_offset_m: Option<f64>,
    /// Target angle, rad.
    pub target_angle_rad: Option<f64>,
    /// Front-wheel angle commanded, rad.
    pub steer_target_rad: f64,
    /// Stepper command, signed steps/s.
    pub step_rate_hz: f64,
    /// True offset of the reference point from the current pass, m.
    pub true_offset_m: f64,
}

/// Counters of a run.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Counts {
    /// Physics steps.
    pub physics_steps: u64,
    /// Controller ticks.
    pub controller_ticks: u64,
    /// GPS fixes taken.
    pub gps_fixes: u64,
    /// Sentences delivered to the controller.
    pub sentences_delivered: u64,
    /// Inputs the controller refused.
    pub inputs_refused: u64,
    /// Stepper steps lost.
    pub steps_lost: u64,
}

/// The metrics of a run, over the row-following parts (turns and acquisition left out,
/// and the first `run.metrics.skip_row_start_m` of each row).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Metrics {
    /// Cross-track error as the paper defines it: the GPS-measured antenna position to the
    /// desired track, at each fix.
    pub xte_gps: OffsetStat,
    /// The true offset of the reference point, at each controller tick.
    pub true_offset: OffsetStat,
}

/// The summary of a run: no wall-clock figure, so one seed gives one byte string.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Seed of the noise streams.
    pub seed: u64,
    /// Simulated time, s.
    pub sim_time_s: f64,
    /// The controller reported the last row finished.
    pub finished: bool,
    /// Distance driven, m.
    pub distance_m: f64,
    /// The metrics.
    pub metrics: Metrics,
    /// Counters.
    pub counts: Counts,
    /// Rows and turns (absent in results written before it was added), and the divergence
    /// that stopped the run, if one did.
    #[serde(default)]
    pub events: Events,
}

impl Summary {
    /// Where and why the divergence guard stopped the run, if it did.
    pub fn diverged(&self) -> Option<&Divergence> {
        self.events.diverged.as_ref()
    }
}

impl TickRecord {
    /// The record's numbers by column name, for the guard: a record is kept only when all
    /// of them are finite.
    fn numbers(&self) -> impl Iterator<Item = (&'static str, f64)> + '_ {
        let given = [
            ("t_s", self.t_s),
            ("true_x_m", self.true_x_m),
            ("true_y_m", self.true_y_m),
            ("true_heading_rad", self.true_heading_rad),
            ("true_roll_rad", self.true_roll_rad),
            ("true_pitch_rad", self.true_pitch_rad),
            ("true_speed_mps", self.true_speed_mps),
            ("true_steer_rad", self.true_steer_rad),
            ("sinkage_front_m", self.sinkage_m[0]),
            ("sinkage_rear_left_m", self.sinkage_m[1]),
            ("sinkage_rear_right_m", self.sinkage_m[2]),
            ("slip_front", self.slip[0]),
            ("slip_rear_left", self.slip[1]),
            ("slip_rear_right", self.slip[2]),
            ("steer_target_rad", self.steer_target_rad),
            ("step_rate_hz", self.step_rate_hz),
            ("true_offset_m", self.true_offset_m),
        ];
        let optional = [
            ("gps_x_m", self.gps_x_m),
            ("gps_y_m", self.gps_y_m),
            ("gyro_heading_rad", self.gyro_heading_rad),
            ("est_x_m", self.est_x_m),
            ("est_y_m", self.est_y_m),
            ("est_heading_rad", self.est_heading_rad),
            ("est_offset_m", self.est_offset_m),
            ("target_angle_rad", self.target_angle_rad),
        ];
        given.into_iter().chain(
            optional
                .into_iter()
                .filter_map(|(name, v)| v.map(|v| (name, v))),
        )
    }
}

/// A run's results: the summary and, when asked, every tick.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOutput {
    /// The summary.
    pub summary: Summary,
    /// Every controller tick, if `keep_ticks` was asked.
    pub ticks: Option<Vec<TickRecord>>,
}

/// The terrain a run of `s` with `seed` drives on: the scenario's, with the roughness
/// drawn afresh for each seed where the scenario asks for it.
pub fn terrain_of(s: &Scenario, seed: u64) -> Terrain {
    if s.terrain.roughness.per_run {
        let mut spec = s.terrain.clone();
        spec.roughness.seed = rng::derive_seed(spec.roughness.seed, seed, "terrain.roughness");
        Terrain::new(&spec)
    } else {
        Terrain::new(&s.terrain)
    }
}

/// Run a scenario with a seed.
pub fn run(s: &Scenario, seed: u64, keep_ticks: bool) -> Result<RunOutput, RunError> {
    scenarios::validate(s)?;
    let dt = 1.0 / s.run.physics_hz;
    let mut ctl = Controller::new(s.controller.clone())?;
    let plan = ctl.supervisor().plan().clone();
    let first = plan.line(0);
    let start = first.origin_m
        + first.direction() * s.run.start.along_m
        + first.right_normal() * s.run.start.offset_m;
    let heading = first.heading_rad + s.run.start.heading_error_deg.to_radians();
    let terrain = terrain_of(s, seed);
    let mut world = World::new(terrain, s.vehicle.clone(), start.x, start.y, heading, dt)?;
    let frame = *ctl.field_frame();
    let mut gps = GpsReceiver::new(s.sensors.gps.clone(), frame, seed)?;
    let mut attitude = AttitudeSensor::new(s.sensors.attitude.clone(), seed, heading)?;
    let mut actuator =
        SteeringActuator::new(s.actuator.stepper.clone(), s.actuator.linkage.clone());
    let pot = s.actuator.potentiometer.clone();
    let mut pot_noise = rng::stream(seed, "potentiometer.noise");

    let antenna = s.vehicle.antenna();
    let reference = BodyPoint {
        above_ground_m: 0.0,
        ..antenna
    };
    let steps_total = (s.run.duration_s * s.run.physics_hz).round() as u64;
    let pot_every = (s.run.physics_hz / s.run.pot_rate_hz).round().max(1.0) as u64;
    let tick_every = (s.run.physics_hz / s.run.control_hz).round().max(1.0) as u64;
    let tick_phase = (s.run.control_phase_s * s.run.physics_hz).round() as u64 % tick_every;

    let mut queue: VecDeque<(f64, Vec<u8>)> = VecDeque::new();
    let mut command_hz = 0.0;
    let mut counts = Counts::default();
    let mut xte = Accumulator::default();
    let mut true_offset = Accumulator::default();
    let mut events = EventTracker::new(s.controller.guidance.offset_limit_m);
    let mut ticks = keep_ticks.then(Vec::new);
    let mut last_gps: Option<(f64, f64)> = None;
    let mut last_gyro: Option<f64> = None;
    let mut last_status: Option<Status> = None;
    let mut distance_m = 0.0;
    let mut finished = false;
    let mut prev_origin = world.chassis_state().origin_m;

    let in_metrics = |status: Option<&Status>, p: &Vector2<f64>| -> Option<GuidanceLine> {
        let st = status?;
        if st.mode != Mode::RowFollowing {
            return None;
        }
        let line = plan.line(st.pass);
        (line.along_m(p) >= s.run.metrics.skip_row_start_m).then_some(line)
    };

    let mut diverged = guard::check_state(0.0, &world.chassis_state(), world.wheels());
    let mut k: u64 = 0;
    'steps: while diverged.is_none() && k < steps_total {
        let t = k as f64 * dt;
        let state = world.chassis_state();
        let antenna_m = world.point_m(&antenna);

        // 1. Sense.
        if let Some(fix) = gps.step(t, antenna_m) {
            counts.gps_fixes += 1;
            if let Some(m) = fix.measured_field_m {
                last_gps = Some((m.x, m.y));
                let p = Vector2::new(m.x, m.y);
                if let Some(line) = in_metrics(last_status.as_ref(), &p) {
                    xte.push(line.offset_m(&p));
                }
            }
            if fix.delivered {
                queue.push_back((fix.arrival_s, fix.sentence));
            }
        }
        let dt_since = if k == 0 { 0.0 } else { dt };
        let sample = attitude.step(
            t,
            dt_since,
            state.heading_rad,
            state.yaw_rate_radps,
            state.roll_rad,
            state.pitch_rad,
        );

        // 2. Deliver, in time order.
        while queue.front().is_some_and(|(arrival, _)| *arrival <= t) {
            if let Some((arrival, line)) = queue.pop_front() {
                counts.sentences_delivered += 1;
                if ctl.on_nmea(arrival, &line).is_err() {
                    counts.inputs_refused += 1;
                }
            }
        }
        if let Some(a) = sample {
            last_gyro = Some(a.heading_rad);
            if ctl.on_attitude(t, a).is_err() {
                counts.inputs_refused += 1;
            }
        }
        if k.is_multiple_of(pot_every) {
            let noise: f64 = StandardNormal.sample(&mut pot_noise);
            let counts_adc = pot.reading_counts(actuator.wheel_angle_rad(), noise);
            match ctl.on_potentiometer(t, PotentiometerReading { counts: counts_adc }) {
                Ok(cmd) => command_hz = cmd.signed_rate_hz(),
                Err(_) => counts.inputs_refused += 1,
            }
        }

        // 3. Control.
        if k % tick_every == tick_phase {
            match ctl.tick(t) {
                Ok(status) => {
                    counts.controller_ticks += 1;
                    command_hz = status.command.signed_rate_hz();
                    let ref_m = world.point_m(&reference);
                    let p = Vector2::new(ref_m.x, ref_m.y);
                    let line = plan.line(status.pass);
                    let offset = line.offset_m(&p);
                    let wheels = world.wheels();
                    let record = TickRecord {
                        t_s: t,
                        true_x_m: ref_m.x,
                        true_y_m: ref_m.y,
                        true_heading_rad: state.heading_rad,
                        true_roll_rad: state.roll_rad,
                        true_pitch_rad: state.pitch_rad,
                        true_speed_mps: state.velocity_mps.xy().norm(),
                        true_steer_rad: actuator.wheel_angle_rad(),
                        sinkage_m: std::array::from_fn(|i| wheels[i].sinkage_m),
                        slip: std::array::from_fn(|i| wheels[i].forces.slip),
                        gps_x_m: last_gps.map(|g| g.0),
                        gps_y_m: last_gps.map(|g| g.1),
                        gyro_heading_rad: last_gyro,
                        mode: status.mode,
                        pass: status.pass,
                        est_x_m: status.estimate.map(|e| e[0]),
                        est_y_m: status.estimate.map(|e| e[1]),
                        est_heading_rad: status.estimate.map(|e| e[2]),
                        est_offset_m: status.offset_m,
                        target_angle_rad: status.target_angle_rad,
                        steer_target_rad: status.steer_target_rad,
                        step_rate_hz: command_hz,
                        true_offset_m: offset,
                    };
                    diverged = guard::non_finite(t, "the log record's", record.numbers());
                    if diverged.is_some() {
                        break 'steps;
                    }
                    if in_metrics(Some(&status), &p).is_some() {
                        true_offset.push(offset);
                    }
                    events.tick(t, status.mode, status.pass, offset);
                    if let Some(ticks) = ticks.as_mut() {
                        ticks.push(record);
                    }
                    if status.mode == Mode::Finished {
                        finished = true;
                    }
                    last_status = Some(status);
                }
                Err(_) => counts.inputs_refused += 1,
            }
            if finished && s.run.stop_when_finished {
                break;
            }
        }

        // 4. Actuate.
        let torque_nm = world.steering_torque_nm();
        diverged = guard::non_finite(
            t,
            "the actuator's input",
            [("command_hz", command_hz), ("torque_nm", torque_nm)],
        );
        if diverged.is_some() {
            break;
        }
        let report = actuator.step(command_hz, torque_nm, dt);
        counts.steps_lost += report.steps_lost;

        // 5. Step the world.
        let ramp = if s.run.speed_ramp_s > 0.0 {
            (t / s.run.speed_ramp_s).min(1.0)
        } else {
            1.0
        };
        let rim = if finished {
            0.0
        } else {
            s.run.speed_mps * ramp
        };
        world.step(actuator.wheel_angle_rad(), rim);
        counts.physics_steps += 1;
        k += 1;
        let after = world.chassis_state();
        diverged = guard::check_state(k as f64 * dt, &after, world.wheels());
        if diverged.is_some() {
            break;
        }
        distance_m += (after.origin_m - prev_origin).xy().norm();
        prev_origin = after.origin_m;
    }
    let mut events = events.finish();
    events.diverged = diverged;
    Ok(RunOutput {
        summary: Summary {
            scenario: s.name.clone(),
            seed,
            sim_time_s: k as f64 * dt,
            finished: finished && events.diverged.is_none(),
            distance_m,
            metrics: Metrics {
                xte_gps: xte.stat(),
                true_offset: true_offset.stat(),
            },
            counts,
            events,
        },
        ticks,
    })
}
