//! The closed loop as an object: the world, its sensors, a [`Driver`], the steering
//! actuator, the log and the metrics, advanced one physics step per [`Simulation::step`].
//! A library user (and an external controller) can step it, read the true state between
//! steps, and take the run's output at the end; [`crate::world::run::run`] is a loop over
//! it. The order of one step is written in [`crate::world::run`].

use crate::world::driver::{ControllerDriver, Driver, ProgramDriver, RigState};
use crate::world::events::EventTracker;
use crate::world::guard::{self, Divergence};
use crate::world::metrics::Accumulator;
use crate::world::physics::{ChassisState, WheelReport, World};
use crate::world::rng;
use crate::world::run::{
    terrain_of, Counts, Metrics, RunError, RunOutput, Summary, TickRecord, WheelTick,
};
use crate::world::sensors::{AttitudeSensor, GpsReceiver};
use crate::world::wheel_stats::WheelStats;
use controller::controller::{PotentiometerReading, Status};
use controller::guidance::GuidanceLine;
use controller::uturn::{Mode, PassPlan};
use nalgebra::Vector2;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use scenarios::driver::DriverSpec;
use scenarios::Scenario;
use std::collections::VecDeque;
use vehicle_model::potentiometer::PotentiometerParams;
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

/// A run in progress.
pub struct Simulation {
    s: Scenario,
    seed: u64,
    dt: f64,
    world: World,
    gps: GpsReceiver,
    attitude: AttitudeSensor,
    actuator: SteeringActuator,
    pot: PotentiometerParams,
    pot_noise: ChaCha8Rng,
    driver: Box<dyn Driver>,
    /// Whether the driver is the real controller (its mode and pass define the metrics'
    /// window; a rig's window starts at its `settle_s`).
    closed_loop: bool,
    rig_settle_s: f64,
    plan: PassPlan,
    antenna: BodyPoint,
    reference: BodyPoint,
    steps_total: u64,
    pot_every: u64,
    tick_every: u64,
    tick_phase: u64,
    queue: VecDeque<(f64, Vec<u8>)>,
    command_hz: f64,
    counts: Counts,
    xte: Accumulator,
    true_offset: Accumulator,
    events: EventTracker,
    wheel_stats: WheelStats,
    ticks: Option<Vec<TickRecord>>,
    last_gps: Option<(f64, f64)>,
    last_gyro: Option<f64>,
    last_status: Option<Status>,
    distance_m: f64,
    /// The ground-speed hold's slip allowance: the rims turn `1 + a` times the planned speed.
    slip_allowance: f64,
    finished: bool,
    prev_origin: nalgebra::Vector3<f64>,
    diverged: Option<Divergence>,
    stopped: bool,
    k: u64,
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
        let dt = 1.0 / s.run.physics_hz;
        let plan = s.controller.field.pass_plan();
        let frame = s.controller.field.frame()?;
        let (start_x_m, start_y_m) = s.start_m();
        let heading = plan.line(0).heading_rad + s.run.start.heading_error_deg.to_radians();
        let world = World::new(
            terrain_of(s, seed),
            s.vehicle.clone(),
            start_x_m,
            start_y_m,
            heading,
            dt,
        )?;
        let gps = GpsReceiver::new(s.sensors.gps.clone(), frame, seed)?;
        let attitude = AttitudeSensor::new(s.sensors.attitude.clone(), seed, heading)?;
        let actuator =
            SteeringActuator::new(s.actuator.stepper.clone(), s.actuator.linkage.clone());
        let antenna = s.vehicle.antenna();
        let reference = BodyPoint {
            above_ground_m: 0.0,
            ..antenna
        };
        let tick_every = (s.run.physics_hz / s.run.control_hz).round().max(1.0) as u64;
        let rig_settle_s = match &s.run.driver {
            DriverSpec::Controller => 0.0,
            DriverSpec::OpenLoop(o) => o.settle_s,
            DriverSpec::Tow(t) => t.settle_s,
        };
        let diverged = guard::check_state(0.0, &world.chassis_state(), world.wheels());
        let prev_origin = world.chassis_state().origin_m;
        Ok(Simulation {
            closed_loop: s.run.driver.is_controller(),
            rig_settle_s,
            seed,
            dt,
            gps,
            attitude,
            actuator,
            pot: s.actuator.potentiometer.clone(),
            pot_noise: rng::stream(seed, "potentiometer.noise"),
            driver,
            plan,
            antenna,
            reference,
            steps_total: (s.run.duration_s * s.run.physics_hz).round() as u64,
            pot_every: (s.run.physics_hz / s.run.pot_rate_hz).round().max(1.0) as u64,
            tick_every,
            tick_phase: (s.run.control_phase_s * s.run.physics_hz).round() as u64 % tick_every,
            queue: VecDeque::new(),
            command_hz: 0.0,
            counts: Counts::default(),
            xte: Accumulator::default(),
            true_offset: Accumulator::default(),
            events: EventTracker::new(s.controller.guidance.offset_limit_m),
            wheel_stats: WheelStats::default(),
            ticks: keep_ticks.then(Vec::new),
            last_gps: None,
            last_gyro: None,
            last_status: None,
            distance_m: 0.0,
            slip_allowance: 0.0,
            finished: false,
            prev_origin,
            stopped: diverged.is_some(),
            diverged,
            k: 0,
            world,
            s: s.clone(),
        })
    }

    /// Simulated time, s.
    pub fn time_s(&self) -> f64 {
        self.k as f64 * self.dt
    }

    /// Whether the run is over: its duration reached, its plan finished (when it stops
    /// then), or stopped by the divergence guard.
    pub fn done(&self) -> bool {
        self.stopped || self.k >= self.steps_total
    }

    /// The antenna's true position now, field x and y, m (roll and pitch move it).
    pub fn antenna_xy_m(&self) -> (f64, f64) {
        let a = self.world.point_m(&self.antenna);
        (a.x, a.y)
    }

    /// The true state now.
    pub fn state(&self) -> TrueState {
        let r = self.world.point_m(&self.reference);
        TrueState {
            t_s: self.time_s(),
            chassis: self.world.chassis_state(),
            reference_m: [r.x, r.y],
            wheel_angle_rad: self.actuator.wheel_angle_rad(),
            wheels: *self.world.wheels(),
            tow_n: self.world.tow_n(),
        }
    }

    /// The window of the metrics: for the controller, row following past the row's first
    /// `skip_row_start_m`; for a rig, from its `settle_s` on; for an external driver that
    /// reports no mode (a Python controller), the first row past its first
    /// `skip_row_start_m`, up to the row's end.
    fn in_metrics(
        &self,
        t_s: f64,
        status: Option<&Status>,
        p: &Vector2<f64>,
    ) -> Option<GuidanceLine> {
        if !self.closed_loop {
            return (t_s >= self.rig_settle_s).then(|| self.plan.line(0));
        }
        let Some(st) = status else {
            let line = self.plan.line(0);
            let along = line.along_m(p);
            let row_m = self.s.controller.field.row_length_m;
            return (along >= self.s.run.metrics.skip_row_start_m && along <= row_m)
                .then_some(line);
        };
        if st.mode != Mode::RowFollowing {
            return None;
        }
        let line = self.plan.line(st.pass);
        (line.along_m(p) >= self.s.run.metrics.skip_row_start_m).then_some(line)
    }

    /// Advance one physics step; `false` once the run is over (nothing is done then).
    pub fn step(&mut self) -> bool {
        if self.done() {
            return false;
        }
        let dt = self.dt;
        let k = self.k;
        let t = k as f64 * dt;
        let state = self.world.chassis_state();
        let antenna_m = self.world.point_m(&self.antenna);

        // 1. Sense.
        if let Some(fix) = self.gps.step(t, antenna_m) {
            self.counts.gps_fixes += 1;
            if let Some(m) = fix.measured_field_m {
                self.last_gps = Some((m.x, m.y));
                let p = Vector2::new(m.x, m.y);
                if self.closed_loop {
                    if let Some(line) = self.in_metrics(t, self.last_status.as_ref(), &p) {
                        self.xte.push(line.offset_m(&p));
                    }
                }
            }
            if fix.delivered {
                self.queue.push_back((fix.arrival_s, fix.sentence));
            }
        }
        let dt_since = if k == 0 { 0.0 } else { dt };
        let sample = self.attitude.step(
            t,
            dt_since,
            state.heading_rad,
            state.yaw_rate_radps,
            state.roll_rad,
            state.pitch_rad,
        );

        // 2. Deliver, in time order.
        while self.queue.front().is_some_and(|(arrival, _)| *arrival <= t) {
            if let Some((arrival, line)) = self.queue.pop_front() {
                self.counts.sentences_delivered += 1;
                if self.driver.on_nmea(arrival, &line).is_err() {
                    self.counts.inputs_refused += 1;
                }
            }
        }
        if let Some(a) = sample {
            self.last_gyro = Some(a.heading_rad);
            if self.driver.on_attitude(t, a).is_err() {
                self.counts.inputs_refused += 1;
            }
        }
        if k.is_multiple_of(self.pot_every) {
            let noise: f64 = StandardNormal.sample(&mut self.pot_noise);
            let counts_adc = self
                .pot
                .reading_counts(self.actuator.wheel_angle_rad(), noise);
            match self
                .driver
                .on_potentiometer(t, PotentiometerReading { counts: counts_adc })
            {
                Ok(rate_hz) => self.command_hz = rate_hz,
                Err(_) => self.counts.inputs_refused += 1,
            }
        }

        // 3. Control.
        if k % self.tick_every == self.tick_phase {
            if !self.control_tick(t, &state) {
                self.stopped = true;
                return false;
            }
            if self.finished && self.s.run.stop_when_finished {
                self.stopped = true;
                return false;
            }
        }

        // 4. Actuate.
        let torque_nm = self.world.steering_torque_nm();
        self.diverged = guard::non_finite(
            t,
            "the actuator's input",
            [("command_hz", self.command_hz), ("torque_nm", torque_nm)],
        );
        if self.diverged.is_some() {
            self.stopped = true;
            return false;
        }
        let report = self.actuator.step(self.command_hz, torque_nm, dt);
        self.counts.steps_lost += report.steps_lost;

        // 5. Step the world.
        let ramp = if self.s.run.speed_ramp_s > 0.0 {
            (t / self.s.run.speed_ramp_s).min(1.0)
        } else {
            1.0
        };
        let heading = nalgebra::Vector2::new(state.heading_rad.sin(), state.heading_rad.cos());
        let ground_mps = state.velocity_mps.xy().dot(&heading);
        let planned_mps = self.s.run.speed_mps * ramp;
        let hold_s = self.s.run.ground_speed_hold_s;
        if hold_s > 0.0 && planned_mps > 0.0 && !self.finished {
            // The slip allowance follows the relative speed deficit (an integrator with
            // time constant `hold_s`), between no allowance and a doubled rim speed.
            let deficit = (planned_mps - ground_mps) / planned_mps.max(0.05);
            self.slip_allowance = (self.slip_allowance + dt / hold_s * deficit).clamp(0.0, 1.0);
        }
        let planned_rim_mps = if self.finished {
            0.0
        } else {
            planned_mps * (1.0 + self.slip_allowance)
        };
        let rig = RigState {
            t_s: t,
            speed_mps: ground_mps,
            wheel_angle_rad: self.actuator.wheel_angle_rad(),
            planned_rim_mps,
        };
        let mut input = self.driver.drive_train(&rig);
        input.steer_rad = self.actuator.wheel_angle_rad();
        self.world.step_input(&input);
        self.counts.physics_steps += 1;
        self.k += 1;
        let after = self.world.chassis_state();
        self.diverged = guard::check_state(self.k as f64 * dt, &after, self.world.wheels());
        if self.diverged.is_some() {
            self.stopped = true;
            return false;
        }
        self.distance_m += (after.origin_m - self.prev_origin).xy().norm();
        self.prev_origin = after.origin_m;
        !self.done()
    }

    /// A control tick at `t`: the driver's tick, the log record and the metrics. `false`
    /// when the record is not finite (the run stops there).
    fn control_tick(&mut self, t: f64, state: &ChassisState) -> bool {
        let Ok(tick) = self.driver.tick(t) else {
            self.counts.inputs_refused += 1;
            return true;
        };
        self.counts.controller_ticks += 1;
        self.command_hz = tick.step_rate_hz;
        let ref_m = self.world.point_m(&self.reference);
        let p = Vector2::new(ref_m.x, ref_m.y);
        let status = tick.status.as_ref();
        let pass = status.map_or(0, |s| s.pass);
        let line = self.plan.line(pass);
        let offset = line.offset_m(&p);
        let wheels = *self.world.wheels();
        let tow_n = self.world.tow_n();
        let record = TickRecord {
            t_s: t,
            true_x_m: ref_m.x,
            true_y_m: ref_m.y,
            true_heading_rad: state.heading_rad,
            true_roll_rad: state.roll_rad,
            true_pitch_rad: state.pitch_rad,
            true_speed_mps: state.velocity_mps.xy().norm(),
            true_steer_rad: self.actuator.wheel_angle_rad(),
            sinkage_m: std::array::from_fn(|i| wheels[i].sinkage_m),
            slip: std::array::from_fn(|i| wheels[i].forces.slip),
            gps_x_m: self.last_gps.map(|g| g.0),
            gps_y_m: self.last_gps.map(|g| g.1),
            gyro_heading_rad: self.last_gyro,
            mode: status.map(|s| s.mode),
            pass,
            est_x_m: status.and_then(|s| s.estimate.map(|e| e[0])),
            est_y_m: status.and_then(|s| s.estimate.map(|e| e[1])),
            est_heading_rad: status.and_then(|s| s.estimate.map(|e| e[2])),
            est_offset_m: status.and_then(|s| s.offset_m),
            target_angle_rad: status.and_then(|s| s.target_angle_rad),
            steer_target_rad: tick.steer_target_rad,
            step_rate_hz: self.command_hz,
            true_offset_m: offset,
            wheels: Some(WheelTick::of(&wheels, tow_n)),
        };
        self.diverged = guard::non_finite(t, "the log record's", record.numbers());
        if self.diverged.is_some() {
            return false;
        }
        let window = self.in_metrics(t, status, &p).is_some();
        if window {
            self.true_offset.push(offset);
            self.wheel_stats.push(&p, &wheels, tow_n);
        }
        if let Some(st) = status {
            self.events.tick(t, st.mode, st.pass, offset, [p.x, p.y]);
            if st.mode == Mode::Finished {
                self.finished = true;
            }
        }
        if let Some(ticks) = self.ticks.as_mut() {
            ticks.push(record);
        }
        self.last_status = tick.status;
        true
    }

    /// Run to the end.
    pub fn run_to_end(mut self) -> RunOutput {
        while self.step() {}
        self.finish()
    }

    /// The run's output so far: its summary and, if kept, its ticks.
    pub fn finish(self) -> RunOutput {
        let mut events = self.events.finish();
        events.diverged = self.diverged;
        let weight_n = self.s.vehicle.mass_kg * vehicle_model::STANDARD_GRAVITY_MPS2;
        RunOutput {
            summary: Summary {
                scenario: self.s.name.clone(),
                seed: self.seed,
                sim_time_s: self.k as f64 * self.dt,
                finished: self.finished && events.diverged.is_none(),
                distance_m: self.distance_m,
                metrics: Metrics {
                    xte_gps: self.xte.stat(),
                    true_offset: self.true_offset.stat(),
                },
                counts: self.counts,
                events,
                wheels: self.wheel_stats.summary(weight_n, !self.closed_loop),
            },
            ticks: self.ticks,
        }
    }
}
