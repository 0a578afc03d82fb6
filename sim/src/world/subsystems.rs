//! The parts of the loop and their one step signature each, after Project Chrono::Vehicle:
//! at every physics step each part first **synchronises** to the step's time (reads the
//! true state at `t` and exchanges its inputs and outputs with the others), then the parts
//! with dynamics of their own **advance** over `dt`. [`crate::world::simulation`] calls
//! them, in the order its module doc gives.
//!
//! - [`Sensors`] synchronise: the GPS receiver, the attitude sensor, the potentiometer and
//!   the wheel-speed pickup sample the truth at `t` ([`Sensed`]);
//! - [`DriverPort`] synchronises: what reached the machine's computer by `t` (the GGA
//!   sentences, and the attitude samples `latency_s` after their epochs, [`InFlight`])
//!   is delivered to the [`Driver`], and at its control ticks the driver ticks;
//! - the steering actuator advances: the stepper runs the last command for `dt` against
//!   the steering load ([`ActuatorInput`]);
//! - the [`World`] advances: one physics step with the wheel angle the actuator reached
//!   and the drive train the driver and the [`SpeedHold`] give (the pickup counts the rim
//!   travel of the step).

use crate::world::crab::CrabField;
use crate::world::driver::{Driver, DriverTick, RigState};
use crate::world::physics::{ChassisState, StepInput, World};
use crate::world::run::Counts;
use crate::world::sensors::attitude::TrueMotion;
use crate::world::sensors::{AttitudeSensor, GpsFix, GpsReceiver, WheelSpeedSensor};
use controller::controller::{AttitudeSample, PotentiometerReading, WheelSpeedReading};
use nalgebra::Vector3;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use std::collections::VecDeque;
use vehicle_model::potentiometer::PotentiometerParams;
use vehicle_model::steering::SteeringActuator;

/// The time of one physics step and the true state every part synchronises to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Now {
    /// The step's index, from 0.
    pub k: u64,
    /// Its time, `k · dt`, s.
    pub t_s: f64,
    /// The physics step, s.
    pub dt_s: f64,
    /// The chassis at `t`.
    pub chassis: ChassisState,
    /// The antenna's true position at `t`, field frame, m.
    pub antenna_m: Vector3<f64>,
    /// The front-wheel angle at `t`, rad.
    pub wheel_angle_rad: f64,
}

/// A part that synchronises to the step's time: it reads the truth in `now`, takes its
/// `Input` and gives what the others need from it (Chrono's `Synchronize`).
pub trait Synchronize {
    /// What it is given at the step's time.
    type Input<'a>;
    /// What it gives.
    type Output;
    /// Synchronise to `now`.
    fn synchronize(&mut self, now: &Now, input: Self::Input<'_>) -> Self::Output;
}

/// A part with dynamics of its own, moved from `now.t_s` over `now.dt_s` (Chrono's
/// `Advance`).
pub trait Advance {
    /// What drives it over the step.
    type Input;
    /// What it reports of the step.
    type Output;
    /// Advance over the step.
    fn advance(&mut self, now: &Now, input: Self::Input) -> Self::Output;
}

/// The front-wheel potentiometer: read at its rate, with ADC noise.
pub struct Potentiometer {
    /// Its transfer function.
    pub params: PotentiometerParams,
    /// Its noise stream.
    pub noise: ChaCha8Rng,
    /// Read every this many physics steps.
    pub every: u64,
}

/// The machine's sensors.
pub struct Sensors {
    /// The RTK-GPS receiver.
    pub gps: GpsReceiver,
    /// The attitude sensor.
    pub attitude: AttitudeSensor,
    /// The potentiometer on the steering.
    pub pot: Potentiometer,
    /// The transmission's wheel-speed pickup.
    pub wheel_speed: WheelSpeedSensor,
    /// The crab the gyro does not see (`terrain.crab_field`; `None`: off).
    pub crab: Option<CrabField>,
}

/// What the sensors gave at one step (each `None` between its epochs).
pub struct Sensed {
    /// A GPS fix, with its sentence.
    pub fix: Option<GpsFix>,
    /// An attitude sample.
    pub attitude: Option<AttitudeSample>,
    /// A potentiometer reading.
    pub pot: Option<PotentiometerReading>,
    /// A wheel-speed reading.
    pub wheel_speed: Option<WheelSpeedReading>,
}

impl Synchronize for Sensors {
    type Input<'a> = ();
    type Output = Sensed;

    /// The GPS fix at the antenna's true position, the gyro integrated since the last
    /// step (nothing at the first), the potentiometer at the wheel angle.
    fn synchronize(&mut self, now: &Now, (): ()) -> Sensed {
        let fix = self.gps.step(now.t_s, now.antenna_m);
        let dt_since = if now.k == 0 { 0.0 } else { now.dt_s };
        let c = &now.chassis;
        let truth = TrueMotion {
            heading_rad: c.heading_rad,
            yaw_rate_radps: c.yaw_rate_radps,
            roll_rad: c.roll_rad,
            pitch_rad: c.pitch_rad,
            velocity_xy_mps: [c.velocity_mps.x, c.velocity_mps.y],
            unseen_crab_rad: self
                .crab
                .as_ref()
                .filter(|_| self.attitude.reads_crab_at(now.t_s, dt_since))
                .map_or(0.0, |f| f.at_rad(c.origin_m.x, c.origin_m.y)),
        };
        let attitude = self.attitude.step_motion(now.t_s, dt_since, &truth);
        let pot = now.k.is_multiple_of(self.pot.every).then(|| {
            let noise: f64 = StandardNormal.sample(&mut self.pot.noise);
            let counts = self.pot.params.reading_counts(now.wheel_angle_rad, noise);
            PotentiometerReading { counts }
        });
        let wheel_speed = self.wheel_speed.step(now.t_s);
        Sensed {
            fix,
            attitude,
            pot,
            wheel_speed,
        }
    }
}

/// What is on its way to the machine's computer over a serial line: each item arrives
/// `latency_s` after it is sent, in the order sent. The attitude sensor's line has its
/// output latency (at once for 0, the default); the receiver's has none of its own, as the
/// receiver sends each sentence stamped with its arrival (its latency and serial time). The
/// queue's capacity is set at construction to the most items in flight, so a step
/// allocates nothing.
pub struct InFlight<T> {
    /// The line's latency, s.
    latency_s: f64,
    /// Items sent and not yet arrived: (arrival time, item), in time order.
    in_flight: VecDeque<(f64, T)>,
}

impl<T> InFlight<T> {
    /// A line with `latency_s` that holds up to `capacity` items without reallocating.
    pub fn new(latency_s: f64, capacity: usize) -> Self {
        InFlight {
            latency_s,
            in_flight: VecDeque::with_capacity(capacity),
        }
    }

    /// Send `item` at `t_s`.
    fn send(&mut self, t_s: f64, item: T) {
        self.in_flight.push_back((t_s + self.latency_s, item));
    }

    /// The next item that has arrived by `t_s`, with its arrival time.
    fn arrived(&mut self, t_s: f64) -> Option<(f64, T)> {
        if self.in_flight.front()?.0 <= t_s {
            self.in_flight.pop_front()
        } else {
            None
        }
    }
}

/// The machine's computer's side of the loop: the serial lines' queues of sentences and
/// attitude samples in flight, the [`Driver`] and the stepper command it gave last.
pub struct DriverPort {
    /// What drives the machine.
    pub driver: Box<dyn Driver>,
    /// Sentences sent and not yet arrived, each sent at its arrival time.
    pub sentences: InFlight<Vec<u8>>,
    /// Attitude samples sent and not yet arrived.
    pub attitude: InFlight<AttitudeSample>,
    /// The stepper command from the last reading or tick, signed steps/s.
    pub command_hz: f64,
    /// The driver ticks every this many physics steps…
    pub tick_every: u64,
    /// … at steps `k` with `k mod tick_every` this.
    pub tick_phase: u64,
    /// Whether the phase moves to each GGA sentence's arrival step (`run.control_phase_s`
    /// null), so the driver ticks on the step a sentence arrives in.
    pub ticks_follow_sentences: bool,
}

impl Synchronize for DriverPort {
    /// The sensors' outputs, and the run's counters (deliveries, refusals, ticks).
    type Input<'a> = (Sensed, &'a mut Counts);
    type Output = Option<DriverTick>;

    /// The fix's sentence goes on the line; every sentence that arrived by `t` is
    /// delivered (stamped with its arrival), then every attitude sample that arrived by `t`
    /// (likewise; with no latency, the one taken at `t`), then the potentiometer reading (which returns a stepper command), then the wheel-speed reading. At a control tick, the
    /// driver's tick (`None` otherwise, or when the driver refused it).
    fn synchronize(&mut self, now: &Now, input: (Sensed, &mut Counts)) -> Option<DriverTick> {
        let (sensed, counts) = input;
        let t = now.t_s;
        if let Some(fix) = sensed.fix.filter(|f| f.delivered) {
            self.sentences.send(fix.arrival_s, fix.sentence);
            if let Some((arrival_s, line)) = fix.vtg {
                self.sentences.send(arrival_s, line);
            }
        }
        while let Some((arrival, line)) = self.sentences.arrived(t) {
            counts.sentences_delivered += 1;
            // The ticks follow the position's sentence, not a VTG after it.
            if self.ticks_follow_sentences && line.get(3..6) == Some(b"GGA".as_slice()) {
                self.tick_phase = now.k % self.tick_every;
            }
            if self.driver.on_nmea(arrival, &line).is_err() {
                counts.inputs_refused += 1;
            }
        }
        if let Some(a) = sensed.attitude {
            self.attitude.send(t, a);
        }
        while let Some((arrival, a)) = self.attitude.arrived(t) {
            if self.driver.on_attitude(arrival, a).is_err() {
                counts.inputs_refused += 1;
            }
        }
        if let Some(reading) = sensed.pot {
            match self.driver.on_potentiometer(t, reading) {
                Ok(rate_hz) => self.command_hz = rate_hz,
                Err(_) => counts.inputs_refused += 1,
            }
        }
        if let Some(reading) = sensed.wheel_speed {
            if self.driver.on_wheel_speed(t, reading).is_err() {
                counts.inputs_refused += 1;
            }
        }
        if now.k % self.tick_every != self.tick_phase {
            return None;
        }
        let Ok(tick) = self.driver.tick(t) else {
            counts.inputs_refused += 1;
            return None;
        };
        counts.controller_ticks += 1;
        self.command_hz = tick.step_rate_hz;
        Some(tick)
    }
}

impl DriverPort {
    /// The drive train for the step about to run, from the rig's view of it; the steering
    /// is the actuator's angle `steer_rad`.
    pub fn drive_train(&mut self, rig: &RigState, steer_rad: f64) -> StepInput {
        let mut input = self.driver.drive_train(rig);
        input.steer_rad = steer_rad;
        input
    }
}

/// What drives the steering actuator over a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorInput {
    /// The stepper command, signed steps/s.
    pub command_hz: f64,
    /// The steering load from the world, N·m.
    pub torque_nm: f64,
}

impl ActuatorInput {
    /// Its numbers by name, for the divergence guard.
    pub fn numbers(&self) -> [(&'static str, f64); 2] {
        [
            ("command_hz", self.command_hz),
            ("torque_nm", self.torque_nm),
        ]
    }
}

impl Advance for SteeringActuator {
    type Input = ActuatorInput;
    /// Stepper steps lost over the step.
    type Output = u64;

    fn advance(&mut self, now: &Now, input: ActuatorInput) -> u64 {
        self.step(input.command_hz, input.torque_nm, now.dt_s)
            .steps_lost
    }
}

impl Advance for World {
    type Input = StepInput;
    /// The chassis after the step.
    type Output = ChassisState;

    /// One physics step of the `dt` the world was built with (the run's `now.dt_s`).
    fn advance(&mut self, _now: &Now, input: StepInput) -> ChassisState {
        self.step_input(&input);
        self.chassis_state()
    }
}

/// The run's speed program: `run.speed_mps` after its ramp (the operator's setting of the
/// HST lever), moved by the speed actuator ([`SpeedLever`]) while the controller's speed
/// law commands a share of it, and below both the ground-speed hold that lets the rims turn
/// faster when the wheels slip (the low level: the law sets the ground speed, the hold
/// makes the machine go it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedHold {
    /// The planned ground speed, m/s.
    pub speed_mps: f64,
    /// Its ramp from standstill, s (0: none).
    pub ramp_s: f64,
    /// The hold's time constant, s (0: no hold).
    pub hold_s: f64,
    /// The slip allowance: the rims turn `1 + a` times the planned speed.
    pub slip_allowance: f64,
    /// The speed actuator on the lever.
    pub lever: SpeedLever,
}

/// The speed actuator on the HST lever (`actuator.speed`): the set ground speed follows the
/// command as a first-order lag, its change limited to the fastest rise and fall. It holds
/// no state until the first command, and starts from the speed the lever is at then.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedLever {
    /// The lag's time constant, s (0 follows at once, within the rate limits).
    pub time_constant_s: f64,
    /// Fastest rise, m/s².
    pub max_accel_mps2: f64,
    /// Fastest fall, m/s².
    pub max_decel_mps2: f64,
    /// The set speed now, m/s (`None` before the first command).
    pub set_mps: Option<f64>,
}

impl SpeedLever {
    /// The lever of `params`, not yet commanded.
    pub fn new(params: &scenarios::scenario::SpeedActuatorParams) -> Self {
        SpeedLever {
            time_constant_s: params.time_constant_s,
            max_accel_mps2: params.max_accel_mps2,
            max_decel_mps2: params.max_decel_mps2,
            set_mps: None,
        }
    }

    /// The set speed after `dt_s` of following `command_mps`, from `at_mps` if this is the
    /// first command: the exact step of the lag, `x + (u − x)(1 − e^(−dt/τ))`, then the
    /// rate limits (so it never overshoots the command).
    pub fn follow(&mut self, command_mps: f64, at_mps: f64, dt_s: f64) -> f64 {
        let x = self.set_mps.unwrap_or(at_mps);
        let share = if self.time_constant_s > 0.0 {
            1.0 - (-dt_s / self.time_constant_s).exp()
        } else {
            1.0
        };
        let change = ((command_mps - x) * share)
            .clamp(-self.max_decel_mps2 * dt_s, self.max_accel_mps2 * dt_s);
        let set = x + change;
        self.set_mps = Some(set);
        set
    }
}

impl SpeedHold {
    /// The rim speed for the step at `now`, with the machine at `ground_mps` along its
    /// heading and the speed law's share of the set speed `fraction` (`None`: no law, the
    /// set speed); 0 once the plan is `finished`.
    pub fn rim_mps(
        &mut self,
        now: &Now,
        ground_mps: f64,
        finished: bool,
        fraction: Option<f64>,
    ) -> f64 {
        let ramp = if self.ramp_s > 0.0 {
            (now.t_s / self.ramp_s).min(1.0)
        } else {
            1.0
        };
        let set_mps = self.speed_mps * ramp;
        let planned_mps = match fraction {
            Some(f) => self.lever.follow(set_mps * f, set_mps, now.dt_s),
            None => set_mps,
        };
        if self.hold_s > 0.0 && planned_mps > 0.0 && !finished {
            // The slip allowance follows the relative speed deficit (an integrator with
            // time constant `hold_s`), between no allowance and a doubled rim speed.
            let deficit = (planned_mps - ground_mps) / planned_mps.max(0.05);
            self.slip_allowance =
                (self.slip_allowance + now.dt_s / self.hold_s * deficit).clamp(0.0, 1.0);
        }
        if finished {
            0.0
        } else {
            planned_mps * (1.0 + self.slip_allowance)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(roll_rad: f64) -> AttitudeSample {
        AttitudeSample {
            heading_rad: 0.0,
            yaw_rate_radps: 0.0,
            roll_rad,
            pitch_rad: 0.0,
        }
    }

    #[test]
    fn attitude_samples_arrive_their_latency_after_their_epoch() {
        // 20 Hz samples, 200 Hz steps, 0.1 s latency: each arrives 20 steps after it was taken.
        let p = scenarios::sensors::AttitudeParams {
            latency_s: 0.1,
            ..Default::default()
        };
        let mut line = InFlight::new(p.latency_s, p.samples_in_flight());
        let capacity = line.in_flight.capacity();
        let dt_s = 0.005;
        let mut delivered = Vec::new();
        for k in 0..400u32 {
            let t = f64::from(k) * dt_s;
            if k % 10 == 0 {
                line.send(t, sample(f64::from(k)));
            }
            while let Some((arrival, a)) = line.arrived(t) {
                assert!(arrival <= t && t - arrival < dt_s, "{arrival} at {t}");
                delivered.push((k, a.roll_rad));
            }
            assert!(line.in_flight.len() <= p.samples_in_flight());
        }
        assert_eq!(line.in_flight.capacity(), capacity, "the queue reallocated");
        assert_eq!(delivered.len(), 38);
        for (k, taken) in delivered {
            // At the first step at or after `epoch + latency`: 20 steps, or 21 where the sum
            // rounds a hair above the 20th step's time.
            let arrival = taken * dt_s + 0.1;
            let first = (0..400u32)
                .find(|&j| f64::from(j) * dt_s >= arrival)
                .unwrap();
            assert_eq!(k, first);
            assert!((20.0..=21.0).contains(&(f64::from(k) - taken)));
        }
    }

    #[test]
    fn no_latency_delivers_the_sample_at_its_epoch() {
        let mut line = InFlight::new(0.0, 1);
        line.send(0.35, sample(1.0));
        assert_eq!(line.arrived(0.35), Some((0.35, sample(1.0))));
        assert_eq!(line.arrived(0.35), None);
    }
}
