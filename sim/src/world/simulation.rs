//! The closed loop as an object: the world, its sensors, a [`Driver`], the steering
//! actuator and the observers that record the run, advanced one physics step per
//! [`Simulation::step`]. A library user (and an external controller) can step it, read the
//! true state between steps, and take the run's output at the end;
//! [`crate::world::run::run`] is a loop over it.
//!
//! # The order of one physics step
//! Run by [`Simulation::step`], below, and only there. At step `k`, time `t = k · dt`, for
//! `k = 0 … N − 1` with `N = duration_s · physics_hz` (rounded): the last step ends at
//! `t = duration_s`, which is the run's `sim_time_s`. The parts have one step signature
//! each ([`crate::world::subsystems`]): first every part **synchronises** to `t`, then
//! the parts with dynamics **advance** over `dt`.
//! 1. **Sensors synchronise** to the true state at `t`: the GPS receiver takes a fix at its
//!    epochs (the antenna's true position, so roll and pitch move it) and sends its
//!    sentence, which arrives one frame-transmission time later; the attitude sensor
//!    integrates its gyro and samples at its rate; the potentiometer is read at its rate.
//!    The observers hear of the measured fix.
//! 2. **The driver synchronises**: every sentence whose arrival is at or before `t`
//!    (stamped with its arrival time), every attitude sample that arrived by `t` (its
//!    sensor's `latency_s` after its epoch: at once by default), the potentiometer reading
//!    (which returns a stepper command). At the control ticks (`control_phase_s` after
//!    each whole second, or after each sentence's arrival when it is `null`, and every
//!    `1 / control_hz` from there) the driver ticks: the
//!    stepper command and the status; the tick's record goes to the observers.
//! 3. **The actuator advances**: the stepper runs the last command for `dt` against the
//!    steering load; the linkage gives the front-wheel angle.
//! 4. **The world advances** one physics step with that front-wheel angle and the drive
//!    train the driver gives (the run's speed program, moved by the speed actuator to the
//!    share the driver's speed law commands, if it has one, and the ground-speed hold for
//!    the rim speed of the rear wheels); the wheel-speed pickup counts the step's rim
//!    travel.
//!
//! # The divergence guard
//! The state the world starts in and the state after every step go through
//! [`guard::check_state`] (speed, depth below the hardpan, height above the surface, roll,
//! pitch, NaN or infinity); the actuator's inputs are checked before it advances and every
//! tick's record before the observers see it. The first failure stops the run: its
//! summary says where and why (`events.diverged`) and `finished` is false. No non-finite
//! number reaches the actuator, the metrics or the log.

use crate::world::crab::CrabField;
use crate::world::driver::{ControllerDriver, Driver, DriverTick, ProgramDriver, RigState};
use crate::world::events::{EventTracker, Events};
use crate::world::guard::{self, Divergence};
use crate::world::iso::{self, IsoReport, StationTrack};
use crate::world::metrics::MetricsWindow;
use crate::world::observers::{
    EventLog, FixEvent, IsoLog, OffsetMetrics, StepEvent, StepObserver, TickEvent, TickLog,
    WheelLog,
};
use crate::world::physics::{ChassisState, WheelReport, World};
use crate::world::planting::{PlantingLog, PlantingSummary};
use crate::world::rng;
use crate::world::run::{
    terrain_of, Counts, Metrics, RunError, RunOutput, Summary, TickRecord, WheelTick,
};
use crate::world::sensors::{AttitudeSensor, GpsReceiver, WheelSpeedSensor};
use crate::world::subsystems::{
    ActuatorInput, Advance, DriverPort, InFlight, Now, Potentiometer, Sensed, Sensors, SpeedHold,
    SpeedLever, Synchronize,
};
use crate::world::truth_line::TrueLines;
use crate::world::wheel_stats::{WheelStats, WheelSummary};
use controller::controller::Status;
use controller::uturn::Mode;
use nalgebra::Vector3;
use scenarios::driver::DriverSpec;
use scenarios::Scenario;
use vehicle_model::steering::SteeringActuator;
use vehicle_model::vehicle::BodyPoint;

/// The true state between two steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrueState {
    /// Time, s.
    pub t_s: f64,
    /// The chassis.
    pub chassis: ChassisState,
    /// The reference point (the ground point under a level antenna), field x and y, m.
    pub reference_m: [f64; 2],
    /// The front-wheel angle, rad.
    pub wheel_angle_rad: f64,
    /// The three wheels (front, rear left, rear right): sinkage and forces.
    pub wheels: [WheelReport; 3],
    /// The pull at the hitch, N.
    pub tow_n: f64,
}

/// What a run is, fixed when it starts.
struct Params {
    /// The scenario's name, for the summary.
    scenario: String,
    seed: u64,
    /// The physics step, s.
    dt_s: f64,
    /// Steps in the run's duration.
    steps_total: u64,
    /// Whether the run stops once the driver reports the plan finished.
    stop_when_finished: bool,
    /// Where the GPS antenna sits on the machine.
    antenna: BodyPoint,
    /// The ground point under a level antenna: the point whose offset is true.
    reference: BodyPoint,
    /// The ISO report's representative point (`run.metrics.reference_point`).
    iso_point: BodyPoint,
    /// The passes, as the truth measures offsets from them.
    lines: TrueLines,
    /// Which fixes and ticks the metrics are taken over.
    window: MetricsWindow,
}

/// The parts of the loop, each with its own state ([`crate::world::subsystems`]).
struct Parts {
    world: World,
    sensors: Sensors,
    driver: DriverPort,
    actuator: SteeringActuator,
    speed: SpeedHold,
}

/// The loop's own state between steps.
struct LoopState {
    /// The next step's index.
    k: u64,
    counts: Counts,
    /// The last measured antenna position, field x and y, m, for the log.
    last_gps_m: Option<(f64, f64)>,
    /// The last attitude sample's heading, rad, for the log.
    last_gyro_rad: Option<f64>,
    /// The driver's last status: which row a fix is measured against.
    last_status: Option<Status>,
    /// The driver reported the plan finished.
    finished: bool,
    /// The run stopped before its duration (finished, or diverged).
    stopped: bool,
    /// Why the guard stopped the run, if it did.
    diverged: Option<Divergence>,
    /// Distance driven, m, and where the chassis was after the last step.
    distance_m: f64,
    prev_origin_m: Vector3<f64>,
}

/// A run in progress.
pub struct Simulation {
    params: Params,
    parts: Parts,
    state: LoopState,
    /// What records the run, told of every measured fix and kept tick.
    observers: Vec<Box<dyn StepObserver>>,
}

impl Simulation {
    /// A run of `s` with `seed`, driven as `s.run.driver` says; `keep_ticks` keeps every
    /// tick for the log.
    pub fn new(s: &Scenario, seed: u64, keep_ticks: bool) -> Result<Self, RunError> {
        scenarios::validate(s)?;
        let driver: Box<dyn Driver> = match s.run.driver {
            DriverSpec::Controller => Box::new(ControllerDriver::new(s.controller.clone())?),
            _ => {
                s.controller.validate()?;
                Box::new(ProgramDriver::new(s))
            }
        };
        Self::with_driver(s, seed, keep_ticks, driver)
    }

    /// A run of `s` with `seed` driven by `driver` instead of `s.run.driver` (an external
    /// controller, say).
    pub fn with_driver(
        s: &Scenario,
        seed: u64,
        keep_ticks: bool,
        driver: Box<dyn Driver>,
    ) -> Result<Self, RunError> {
        scenarios::validate(s)?;
        let antenna = s.vehicle.antenna();
        let params = Params {
            scenario: s.name.clone(),
            seed,
            dt_s: 1.0 / s.run.physics_hz,
            steps_total: (s.run.duration_s * s.run.physics_hz).round() as u64,
            stop_when_finished: s.run.stop_when_finished,
            antenna,
            reference: BodyPoint {
                above_ground_m: 0.0,
                ..antenna
            },
            iso_point: iso::body_point(s.run.metrics.reference_point, &s.vehicle),
            lines: TrueLines::new(&s.controller.field),
            window: MetricsWindow::of(s),
        };
        let parts = Parts::new(s, seed, &params, driver)?;
        let world = &parts.world;
        let diverged = guard::check_state(0.0, &world.chassis_state(), world.wheels());
        let state = LoopState {
            k: 0,
            counts: Counts::default(),
            last_gps_m: None,
            last_gyro_rad: None,
            last_status: None,
            finished: false,
            stopped: diverged.is_some(),
            diverged,
            distance_m: 0.0,
            prev_origin_m: world.chassis_state().origin_m,
        };
        Ok(Simulation {
            observers: observers(s, keep_ticks),
            params,
            parts,
            state,
        })
    }

    /// Simulated time, s.
    pub fn time_s(&self) -> f64 {
        self.state.k as f64 * self.params.dt_s
    }

    /// Whether the run is over: its duration reached, its plan finished (when it stops
    /// then), or stopped by the divergence guard.
    pub fn done(&self) -> bool {
        self.state.stopped || self.state.k >= self.params.steps_total
    }

    /// The antenna's true position now, field x and y, m (roll and pitch move it).
    pub fn antenna_xy_m(&self) -> (f64, f64) {
        let a = self.parts.world.point_m(&self.params.antenna);
        (a.x, a.y)
    }

    /// The true state now.
    pub fn state(&self) -> TrueState {
        let world = &self.parts.world;
        let r = world.point_m(&self.params.reference);
        TrueState {
            t_s: self.time_s(),
            chassis: world.chassis_state(),
            reference_m: [r.x, r.y],
            wheel_angle_rad: self.parts.actuator.wheel_angle_rad(),
            wheels: *world.wheels(),
            tow_n: world.tow_n(),
        }
    }

    /// Advance one physics step, in the order the module doc gives; `false` once the run
    /// is over (nothing is done then).
    pub fn step(&mut self) -> bool {
        if self.done() {
            return false;
        }
        let now = self.now();
        // Synchronise to t: the sensors, then the driver (and, at a tick, its record).
        let sensed = self.parts.sensors.synchronize(&now, ());
        self.sensed(&now, &sensed);
        let tick = (self.parts.driver).synchronize(&now, (sensed, &mut self.state.counts));
        if let Some(tick) = tick {
            if !self.ticked(&now, tick) {
                return self.stop();
            }
        }
        // Advance over dt: the actuator against the steering load, then the world.
        let load = ActuatorInput {
            command_hz: self.parts.driver.command_hz,
            torque_nm: self.parts.world.steering_torque_nm(),
        };
        let bad_load = guard::non_finite(now.t_s, "the actuator's input", load.numbers());
        if self.diverges(bad_load) {
            return self.stop();
        }
        self.state.counts.steps_lost += self.parts.actuator.advance(&now, load);
        let input = self.drive_train(&now);
        let rim_speed_mps = if input.free_rolling {
            0.0
        } else {
            input.rim_speed_mps
        };
        (self.parts.sensors.wheel_speed).advance(input.rim_speed_mps, now.dt_s);
        let after = self.parts.world.advance(&now, input);
        self.state.counts.physics_steps += 1;
        self.state.k += 1;
        let bad_state = guard::check_state(self.time_s(), &after, self.parts.world.wheels());
        if self.diverges(bad_state) {
            return self.stop();
        }
        self.stepped(now.dt_s, rim_speed_mps);
        self.state.distance_m += (after.origin_m - self.state.prev_origin_m).xy().norm();
        self.state.prev_origin_m = after.origin_m;
        !self.done()
    }

    /// The step's time and the true state at it.
    fn now(&self) -> Now {
        let k = self.state.k;
        let dt_s = self.params.dt_s;
        Now {
            k,
            t_s: k as f64 * dt_s,
            dt_s,
            chassis: self.parts.world.chassis_state(),
            antenna_m: self.parts.world.point_m(&self.params.antenna),
            wheel_angle_rad: self.parts.actuator.wheel_angle_rad(),
        }
    }

    /// Stop the run here; `false`, what [`Simulation::step`] returns then.
    fn stop(&mut self) -> bool {
        self.state.stopped = true;
        false
    }

    /// Whether the guard found `divergence` (kept for the summary).
    fn diverges(&mut self, divergence: Option<Divergence>) -> bool {
        let found = divergence.is_some();
        if found {
            self.state.diverged = divergence;
        }
        found
    }

    /// What the sensors gave: counted, kept for the log, and a measured fix told to the
    /// observers with its cross-track error when it lies in the metrics' window (measured
    /// against the pass of the driver's last status).
    fn sensed(&mut self, now: &Now, sensed: &Sensed) {
        if let Some(a) = &sensed.attitude {
            self.state.last_gyro_rad = Some(a.heading_rad);
        }
        let Some(fix) = &sensed.fix else {
            return;
        };
        self.state.counts.gps_fixes += 1;
        let Some(m) = fix.measured_field_m else {
            return;
        };
        self.state.last_gps_m = Some((m.x, m.y));
        let p_m = [m.x, m.y];
        let (lines, status) = (&self.params.lines, self.state.last_status.as_ref());
        let in_window = self.params.window.has_fix(lines, now.t_s, status, p_m);
        let event = FixEvent {
            t_s: now.t_s,
            measured_m: p_m,
            xte_m: in_window.then(|| lines.pass(status.map_or(0, |s| s.pass)).offset_m(p_m)),
        };
        for o in &mut self.observers {
            o.on_fix(&event);
        }
    }

    /// A physics step was taken: the world after it goes to the observers, with the rim
    /// speed, the representative point, the pass of the driver's last status and whether
    /// the point lies on a straight pass.
    fn stepped(&mut self, dt_s: f64, rim_speed_mps: f64) {
        let p = self.parts.world.point_m(&self.params.iso_point);
        let (p_m, status) = ([p.x, p.y], self.state.last_status.as_ref());
        let event = StepEvent {
            t_s: self.time_s(),
            dt_s,
            rim_speed_mps,
            world: &self.parts.world,
            iso_point_m: p_m,
            pass: status.map_or(0, |s| s.pass),
            on_pass: (self.params.window).has_straight(
                &self.params.lines,
                self.time_s(),
                status,
                p_m,
            ),
        };
        for o in &mut self.observers {
            o.on_step(&event);
        }
    }

    /// A control tick: its record, checked by the guard, goes to the observers. `false`
    /// when the run stops here: the record is not finite, or the plan is finished and the
    /// run stops then.
    fn ticked(&mut self, now: &Now, tick: DriverTick) -> bool {
        let r = self.parts.world.point_m(&self.params.reference);
        let p_m = [r.x, r.y];
        let status = tick.status.as_ref();
        let offset_m = self
            .params
            .lines
            .pass(status.map_or(0, |s| s.pass))
            .offset_m(p_m);
        let record = self.record(now, &tick, r, offset_m);
        if self.diverges(guard::non_finite(
            now.t_s,
            "the log record's",
            record.numbers(),
        )) {
            return false;
        }
        let world = &self.parts.world;
        let event = TickEvent {
            record: &record,
            status,
            reference_m: p_m,
            wheels: world.wheels(),
            tow_n: world.tow_n(),
            in_window: (self.params.window).has_tick(&self.params.lines, now.t_s, status, p_m),
        };
        for o in &mut self.observers {
            o.on_tick(&event);
        }
        self.state.finished |= status.is_some_and(|s| s.mode == Mode::Finished);
        self.state.last_status = tick.status;
        !(self.state.finished && self.params.stop_when_finished)
    }

    /// The log record of `tick` at `now`, the reference point at `ref_m`, `offset_m` from
    /// its pass.
    fn record(
        &self,
        now: &Now,
        tick: &DriverTick,
        ref_m: Vector3<f64>,
        offset_m: f64,
    ) -> TickRecord {
        let (c, status) = (&now.chassis, tick.status.as_ref());
        let wheels = self.parts.world.wheels();
        let estimate = |i: usize| status.and_then(|s| s.estimate.map(|e| e[i]));
        TickRecord {
            t_s: now.t_s,
            true_x_m: ref_m.x,
            true_y_m: ref_m.y,
            true_heading_rad: c.heading_rad,
            true_roll_rad: c.roll_rad,
            true_pitch_rad: c.pitch_rad,
            true_speed_mps: c.velocity_mps.xy().norm(),
            true_steer_rad: now.wheel_angle_rad,
            sinkage_m: std::array::from_fn(|i| wheels[i].sinkage_m),
            slip: std::array::from_fn(|i| wheels[i].forces.slip),
            gps_x_m: self.state.last_gps_m.map(|g| g.0),
            gps_y_m: self.state.last_gps_m.map(|g| g.1),
            gyro_heading_rad: self.state.last_gyro_rad,
            mode: status.map(|s| s.mode),
            pass: status.map_or(0, |s| s.pass),
            est_x_m: estimate(0),
            est_y_m: estimate(1),
            est_heading_rad: estimate(2),
            est_offset_m: status.and_then(|s| s.offset_m),
            target_angle_rad: status.and_then(|s| s.target_angle_rad),
            steer_target_rad: tick.steer_target_rad,
            step_rate_hz: tick.step_rate_hz,
            true_offset_m: offset_m,
            wheels: Some(WheelTick::of(wheels, self.parts.world.tow_n())),
        }
    }

    /// The world's input for the step at `now`: the drive train the driver gives (from the
    /// speed program and the ground speed along the heading) and the actuator's angle.
    fn drive_train(&mut self, now: &Now) -> crate::world::physics::StepInput {
        let c = &now.chassis;
        let heading = nalgebra::Vector2::new(c.heading_rad.sin(), c.heading_rad.cos());
        let ground_mps = c.velocity_mps.xy().dot(&heading);
        let fraction = self.parts.driver.driver.speed_fraction();
        let planned_rim_mps =
            (self.parts.speed).rim_mps(now, ground_mps, self.state.finished, fraction);
        let steer_rad = self.parts.actuator.wheel_angle_rad();
        let rig = RigState {
            t_s: now.t_s,
            speed_mps: ground_mps,
            wheel_angle_rad: steer_rad,
            planned_rim_mps,
        };
        self.parts.driver.drive_train(&rig, steer_rad)
    }

    /// Run to the end.
    pub fn run_to_end(mut self) -> RunOutput {
        while self.step() {}
        self.finish()
    }

    /// The run's output so far: its summary and, if kept, its ticks. Each observer writes
    /// its part.
    pub fn finish(self) -> RunOutput {
        let sim_time_s = self.time_s();
        let state = self.state;
        let mut out = RunOutput {
            summary: Summary {
                scenario: self.params.scenario,
                seed: self.params.seed,
                sim_time_s,
                finished: state.finished && state.diverged.is_none(),
                distance_m: state.distance_m,
                metrics: Metrics::default(),
                counts: state.counts,
                events: Events::default(),
                wheels: WheelSummary::default(),
                planting: PlantingSummary::default(),
                iso_12188: IsoReport::default(),
            },
            ticks: None,
            seedlings: None,
        };
        for o in self.observers {
            o.finish(&mut out);
        }
        out.summary.events.diverged = state.diverged;
        out
    }
}

impl Parts {
    /// The parts of a run of `s` with `seed`, driven by `driver`.
    fn new(
        s: &Scenario,
        seed: u64,
        params: &Params,
        driver: Box<dyn Driver>,
    ) -> Result<Self, RunError> {
        let (start_x_m, start_y_m, heading) =
            super::start::start_pose(s, params.lines.pass(0).heading_rad, seed);
        let world = World::new(
            terrain_of(s, seed),
            s.vehicle.clone(),
            start_x_m,
            start_y_m,
            heading,
            params.dt_s,
        )?;
        let frame = s.controller.field.frame()?;
        let sensors = Sensors {
            gps: GpsReceiver::new(s.sensors.gps.clone(), frame, seed)?,
            attitude: AttitudeSensor::new(s.sensors.attitude.clone(), seed, heading)?,
            pot: Potentiometer {
                params: s.actuator.potentiometer.clone(),
                noise: rng::stream(seed, "potentiometer.noise"),
                every: (s.run.physics_hz / s.run.pot_rate_hz).round().max(1.0) as u64,
            },
            wheel_speed: WheelSpeedSensor::new(&s.sensors.wheel_speed),
            crab: CrabField::of(&s.terrain.crab_field, seed),
        };
        let tick_every = (s.run.physics_hz / s.run.control_hz).round().max(1.0) as u64;
        Ok(Parts {
            world,
            sensors,
            driver: DriverPort {
                driver,
                // Room for two sentences in flight (a latency under one fix period, plus
                // the serial time); a longer latency grows the queue once.
                sentences: InFlight::new(0.0, 2),
                attitude: InFlight::new(
                    s.sensors.attitude.latency_s,
                    s.sensors.attitude.samples_in_flight(),
                ),
                command_hz: 0.0,
                tick_every,
                tick_phase: s.run.control_phase_s.map_or(0, |phase_s| {
                    (phase_s * s.run.physics_hz).round() as u64 % tick_every
                }),
                ticks_follow_sentences: s.run.control_phase_s.is_none(),
            },
            actuator: SteeringActuator::new(
                s.actuator.stepper.clone(),
                s.actuator.linkage.clone(),
                params.dt_s,
            ),
            speed: SpeedHold {
                speed_mps: s.run.speed_mps,
                ramp_s: s.run.speed_ramp_s,
                hold_s: s.run.ground_speed_hold_s,
                slip_allowance: 0.0,
                lever: SpeedLever::new(&s.actuator.speed),
            },
        })
    }
}

/// The observers of a run of `s`: its metrics, events, wheels and seedlings, and its log
/// (and every seedling) when `keep_ticks`.
fn observers(s: &Scenario, keep_ticks: bool) -> Vec<Box<dyn StepObserver>> {
    let mut observers: Vec<Box<dyn StepObserver>> = vec![
        Box::new(OffsetMetrics::default()),
        Box::new(EventLog(
            EventTracker::new(s.controller.guidance.offset_limit_m).with_passes(
                TrueLines::new(&s.controller.field),
                s.controller.field.row_length_m,
            ),
        )),
        Box::new(WheelLog {
            stats: WheelStats::default(),
            weight_n: s.vehicle.mass_kg * vehicle_model::STANDARD_GRAVITY_MPS2,
            fit_circle: !s.run.driver.is_controller(),
        }),
        Box::new(PlantingLog::new(s, keep_ticks)),
    ];
    observers.push(Box::new(iso_log(s)));
    if keep_ticks {
        observers.push(Box::new(TickLog::default()));
    }
    observers
}

/// The ISO report's observer of a run of `s`: stations along each planned pass, room for
/// every fix of the run's duration.
fn iso_log(s: &Scenario) -> IsoLog {
    let field = &s.controller.field;
    let fixes = (s.run.duration_s * s.sensors.gps.rate_hz).ceil().max(0.0) as usize + 1;
    IsoLog {
        report: IsoReport {
            reference_point: s.run.metrics.reference_point,
            ..IsoReport::default()
        },
        track: StationTrack::new(
            TrueLines::new(field),
            field.passes,
            field.row_length_m,
            iso::STATION_SPACING_M,
        ),
        planned_spacing_m: field.pass_spacing_m,
        gps_xte_m: Vec::with_capacity(fixes),
    }
}
