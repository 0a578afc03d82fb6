//! The one entry point: [`Controller`], with an event-style API.
//!
//! Sensors call in as their data arrives, each call with its own time stamp (seconds on the
//! machine's clock; the controller never reads a clock):
//!
//! - [`Controller::on_nmea`]: a line from the GPS receiver, as bytes (GGA drives the global
//!   filter; VTG/RMC speed is used where the receiver sends it);
//! - [`Controller::on_attitude`]: heading, yaw rate, roll and pitch from the attitude sensor;
//! - [`Controller::on_potentiometer`]: the front-wheel potentiometer, which runs the steering
//!   servo and returns a stepper command;
//! - [`Controller::on_wheel_speed`]: pulses of the transmission's wheel-speed pickup, for
//!   the ground-speed law's slip (kept only when `speed.enabled`);
//! - [`Controller::tick`]: the 5 Hz guidance step (a timer on the real machine): local
//!   filter, mode machine, steering law, servo. Returns the stepper command and the status.
//!
//! # What each kind of fix does
//! - RTK fixed (quality 4) with fresh corrections: fused with `gps.fixed_sigma_m`.
//! - RTK float (5), or a fixed solution whose corrections are older than
//!   `gps.max_correction_age_s`: fused with `gps.float_sigma_m`, so the filter leans on the
//!   gyro and the motion model.
//! - Autonomous, DGPS, PPS, dead reckoning (1, 2, 3, 6): fused with `gps.autonomous_sigma_m`.
//! - No fix (0, 7, 8 or no position), a missed or broken sentence: nothing is fused; the
//!   local filter coasts on the gyro and the last GPS speed, and its covariance grows. After
//!   `gps.max_coast_s` without a fused fix the status says `degraded`; guidance goes on (the
//!   machine's own supervisor decides whether to stop).
//! - Speed from consecutive fixes only when both are RTK fixed and at most
//!   `gps.max_speed_baseline_s` apart; a VTG/RMC speed, when sent, replaces it.

use crate::config::{AttitudeForFix, ConfigError, ControllerConfig, FixTime, Resolved};
use crate::estimator::{
    self, wrap_angle_rad, Estimate, LeverArm, Measurement, ProcessNoise, PvModel, StateCovariance,
    StateVector, ICRAB, IOMEGA, IPSI, IV, IX, IY, STATE_DIM,
};
use crate::geodesy::{FieldFrame, Llh};
use crate::guidance::{Geometry, GuidanceLaw, LawInput, PidTerms, RowLaw};
use crate::nmea::{self, FixQuality, NmeaError, Sentence};
use crate::servo::{SteeringServo, StepperCommand};
use crate::speed::{SpeedInputs, SpeedLaw, SpeedStatus};
use crate::uturn::{self, Event, Mode, PathErrors, Supervisor, TurnParams};
use nalgebra::Vector2;

/// How far back `timing.attitude_for_fix = "at_fix_epoch"` looks for a sample, seconds:
/// longer than any receiver latency worth compensating (CALIBRATION.md's prior ends at 1 s).
const ATTITUDE_HISTORY_S: f64 = 2.0;

/// One sample of the attitude sensor.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AttitudeSample {
    /// Heading from the integrated gyro, radians clockwise, from the sensor's own zero.
    pub heading_rad: f64,
    /// Yaw rate, rad/s, positive turning right.
    pub yaw_rate_radps: f64,
    /// Roll, radians, right side down positive.
    pub roll_rad: f64,
    /// Pitch, radians, nose up positive.
    pub pitch_rad: f64,
}

/// One reading of the front-wheel potentiometer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PotentiometerReading {
    /// ADC counts.
    pub counts: u16,
}

/// One reading of the transmission's wheel-speed pickup: the pulses counted since the
/// last reading (`speed.wheel_pulses_per_m` of rim travel each).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct WheelSpeedReading {
    /// Pulses since the last reading.
    pub pulses: u32,
}

/// An input the controller refused. Its state is unchanged by a refused input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InputError {
    /// A time stamp that is not a finite number.
    #[error("time stamp {t_s} is not finite")]
    NonFiniteTime {
        /// The time stamp.
        t_s: f64,
    },
    /// A time stamp earlier than one already seen.
    #[error("time stamp {t_s} s is before the last input at {last_s} s")]
    TimeWentBackwards {
        /// The time stamp.
        t_s: f64,
        /// The latest time stamp seen before it.
        last_s: f64,
    },
    /// A sentence that does not parse.
    #[error("NMEA: {0}")]
    Nmea(#[from] NmeaError),
    /// An attitude value that is not finite.
    #[error("attitude.{field} = {value} is not finite")]
    NonFiniteAttitude {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
}

/// What the controller reports at each tick.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Status {
    /// Time of this status, seconds.
    pub t_s: f64,
    /// Operating mode.
    pub mode: Mode,
    /// Pass being followed (or turned into).
    pub pass: u32,
    /// Estimate `[x_m, y_m, ψ_rad, ω_radps, v_mps, β_rad]`, if there is one.
    pub estimate: Option<[f64; STATE_DIM]>,
    /// Its covariance, row by row.
    pub covariance: Option<[[f64; STATE_DIM]; STATE_DIM]>,
    /// Offset from the current line (row, acquire) or turn path (U-turn), metres.
    pub offset_m: Option<f64>,
    /// Heading relative to the line or path, radians.
    pub relative_heading_rad: Option<f64>,
    /// Target angle `θ`, radians.
    pub target_angle_rad: Option<f64>,
    /// The PID's terms at this tick (zero when it did not run).
    pub pid: PidTerms,
    /// The stationary steering angle replaced the PID at this tick.
    pub stationary_active: bool,
    /// Front-wheel angle the servo is driving to, radians.
    pub steer_target_rad: f64,
    /// Front-wheel angle from the potentiometer, radians.
    pub steer_measured_rad: Option<f64>,
    /// The command given to the stepper.
    pub command: StepperCommand,
    /// The brake on the inner rear wheel in a U-turn, if applied at this tick (see
    /// [`crate::config::UTurnConfig::inner_brake_fraction`]).
    pub brake: Option<BrakeCommand>,
    /// GGA quality digit of the last fix received, if any.
    pub fix_quality: Option<u8>,
    /// Seconds since the last fused fix.
    pub fix_age_s: Option<f64>,
    /// No fix fused for longer than `gps.max_coast_s`.
    pub degraded: bool,
    /// Gyro heading offset applied by the heading reset, radians.
    pub heading_offset_rad: f64,
    /// Sentences refused so far (bad checksum, truncated, …).
    pub nmea_errors: u64,
    /// Fixes fused so far.
    pub fixes_used: u64,
    /// The ground-speed law at this tick: the share of the set speed it commands, its
    /// demand, severity, slip and phase (`None` when `speed.enabled` is false, or before
    /// its first tick).
    pub speed: Option<SpeedStatus>,
}

/// How close to full lock the U-turn's steering demand must come for the inner rear wheel's
/// brake, radians (1°): a demand at the lock means the arc is at least as tight as the
/// machine can steer, and pure pursuit asks for no more than the lock however far the
/// machine has drifted outside the arc.
pub const INNER_BRAKE_LOCK_MARGIN_RAD: f64 = 0.017_453_292_519_943_295;

/// Which rear wheel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum RearWheel {
    /// The left rear wheel.
    Left,
    /// The right rear wheel.
    Right,
}

/// A brake on one rear wheel: the share of its rim speed taken away (1 holds it still).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct BrakeCommand {
    /// The braked wheel: the inner one of the turn.
    pub wheel: RearWheel,
    /// Share of the wheel's rim speed taken away, 0–1.
    pub fraction: f64,
}

/// What one tick's steering law found, for the status: the errors to the line or the
/// turn's path, the PID terms, whether the stationary angle steered, the inner brake.
#[derive(Debug, Clone, Copy, Default)]
struct SteeringLaw {
    offset_m: Option<f64>,
    relative_heading_rad: Option<f64>,
    target_angle_rad: Option<f64>,
    pid_terms: PidTerms,
    stationary_active: bool,
    brake: Option<BrakeCommand>,
    path_errors: Option<PathErrors>,
}

/// The last fused fix.
#[derive(Debug, Clone, Copy, PartialEq)]
struct FixRecord {
    t_s: f64,
    pos_m: Vector2<f64>,
    rtk_fixed: bool,
}

/// The guidance controller.
#[derive(Debug, Clone)]
pub struct Controller {
    cfg: ControllerConfig,
    /// The preset-governed fields of `cfg`, decided once (read only these, not `cfg`'s).
    resolved: Resolved,
    frame: FieldFrame,
    model: PvModel,
    arm: LeverArm,
    supervisor: Supervisor,
    /// The row-following law (`guidance.law`).
    law: RowLaw,
    servo: SteeringServo,
    max_steer_rad: f64,

    last_input_s: Option<f64>,
    attitude: Option<AttitudeSample>,
    /// The last [`ATTITUDE_HISTORY_S`] of samples with their times, kept only for
    /// `timing.attitude_for_fix = "at_fix_epoch"`.
    attitude_history: std::collections::VecDeque<(f64, AttitudeSample)>,
    heading_offset_rad: f64,
    pot_angle_rad: Option<f64>,
    last_fix: Option<FixRecord>,
    fix_quality: Option<u8>,
    speed: Option<(f64, f64)>,
    doppler_speed: Option<(f64, f64)>,
    global: Option<Estimate>,
    local: Option<Estimate>,
    fresh_global: bool,
    last_tick_s: Option<f64>,
    steer_target_rad: f64,
    command: StepperCommand,
    nmea_errors: u64,
    fixes_used: u64,
    last_status: Option<Status>,
    /// The ground-speed law, when `speed.enabled`.
    speed_law: Option<SpeedLaw>,
}

impl Controller {
    /// Build a controller; the configuration is validated first.
    pub fn new(cfg: ControllerConfig) -> Result<Self, ConfigError> {
        cfg.validate()?;
        let resolved = cfg.resolved();
        let frame = cfg.field.frame()?;
        let plan = cfg.field.pass_plan();
        let u = &cfg.uturn;
        let turn = TurnParams {
            radius_m: u.turn_radius_m,
            lead_out_m: u.lead_out_m,
            acquire_offset_m: u.acquire_offset_m,
            acquire_heading_rad: u.acquire_heading_deg.to_radians(),
            acquire_hold_m: u.acquire_hold_m,
        };
        let max_steer_rad = cfg.vehicle.max_steer_deg.to_radians();
        let law = RowLaw::new(
            &cfg.guidance,
            Geometry {
                wheelbase_m: cfg.vehicle.wheelbase_m,
                ahead_of_rear_axle_m: resolved.gps_ahead_of_rear_axle_m,
                max_steer_rad,
            },
        );
        let servo = SteeringServo::new(cfg.servo.params());
        let cfg_speed = cfg.speed.clone();
        let e = &cfg.estimator;
        let model = PvModel {
            noise: ProcessNoise {
                pos: e.q_pos_m_per_sqrt_s,
                heading: e.q_heading_rad_per_sqrt_s,
                yaw_rate: e.q_yaw_rate_radps_per_sqrt_s,
                speed: e.q_speed_mps_per_sqrt_s,
                // The paper's model: β held at 0 (its variance starts at 0 too).
                crab: if resolved.estimate_crab {
                    e.q_crab_rad_per_sqrt_s
                } else {
                    0.0
                },
            },
            covariance: resolved.model,
            ahead_of_rear_axle_m: resolved.gps_ahead_of_rear_axle_m,
        };
        let arm = LeverArm {
            forward_m: cfg.antenna.forward_m,
            right_m: cfg.antenna.right_m,
            height_m: cfg.antenna.height_m,
        };
        Ok(Controller {
            frame,
            model,
            arm,
            supervisor: Supervisor::new(plan, turn),
            law,
            servo,
            max_steer_rad,
            cfg,
            resolved,
            last_input_s: None,
            attitude: None,
            attitude_history: std::collections::VecDeque::new(),
            heading_offset_rad: 0.0,
            pot_angle_rad: None,
            last_fix: None,
            fix_quality: None,
            speed: None,
            doppler_speed: None,
            global: None,
            local: None,
            fresh_global: false,
            last_tick_s: None,
            steer_target_rad: 0.0,
            command: StepperCommand::STOP,
            nmea_errors: 0,
            fixes_used: 0,
            last_status: None,
            speed_law: cfg_speed.enabled.then(|| SpeedLaw::new(cfg_speed)),
        })
    }

    /// The configuration in force.
    pub fn config(&self) -> &ControllerConfig {
        &self.cfg
    }

    /// The field frame built from the configured corners.
    pub fn field_frame(&self) -> &FieldFrame {
        &self.frame
    }

    /// The PID gains in use (the schedule's at the last tick's speed, when there is one);
    /// `None` when the row law is not the target-angle PID.
    pub fn pid_gains(&self) -> Option<crate::guidance::PidGains> {
        self.law.pid_gains()
    }

    /// The row-following law in force.
    pub fn law(&self) -> &RowLaw {
        &self.law
    }

    /// The share of the operator's set speed the ground-speed law asks for since the last
    /// tick (`None` when `speed.enabled` is false: the set speed throughout).
    pub fn speed_fraction(&self) -> Option<f64> {
        self.speed_law.as_ref().map(SpeedLaw::fraction)
    }

    /// The ground-speed law, when `speed.enabled`.
    pub fn speed_law(&self) -> Option<&SpeedLaw> {
        self.speed_law.as_ref()
    }

    /// The mode machine and its pass plan.
    pub fn supervisor(&self) -> &Supervisor {
        &self.supervisor
    }

    /// The status of the last tick, if one ran.
    pub fn status(&self) -> Option<&Status> {
        self.last_status.as_ref()
    }

    /// The latest estimate (local filter), if there is one.
    pub fn estimate(&self) -> Option<&Estimate> {
        self.local.as_ref()
    }

    /// The global filter's latest estimate (at the time of the last fused fix).
    pub fn global_estimate(&self) -> Option<&Estimate> {
        self.global.as_ref()
    }

    /// The PV model in use (process noise and the tracked point's position).
    pub fn pv_model(&self) -> &PvModel {
        &self.model
    }

    fn accept_time(&mut self, t_s: f64) -> Result<(), InputError> {
        if !t_s.is_finite() {
            return Err(InputError::NonFiniteTime { t_s });
        }
        if let Some(last_s) = self.last_input_s {
            if t_s < last_s {
                return Err(InputError::TimeWentBackwards { t_s, last_s });
            }
        }
        self.last_input_s = Some(t_s);
        Ok(())
    }

    /// A line from the GPS receiver, received completely at `t_s`.
    ///
    /// A sentence that does not parse is counted, returned as an error, and changes nothing
    /// else. Sentences other than GGA, VTG and RMC are refused as unsupported.
    pub fn on_nmea(&mut self, t_s: f64, line: &[u8]) -> Result<(), InputError> {
        if !t_s.is_finite() {
            return Err(InputError::NonFiniteTime { t_s });
        }
        let sentence = match nmea::parse(line) {
            Ok(s) => s,
            Err(e) => {
                self.nmea_errors += 1;
                return Err(e.into());
            }
        };
        self.accept_time(t_s)?;
        match sentence {
            Sentence::Gga(gga) => {
                self.fix_quality = Some(gga.quality.as_digit());
                // One frame transmission (10 bits a byte: start, 8 data, stop).
                let frame_s = line.len() as f64 * 10.0 / f64::from(self.cfg.gps.baud);
                let t_fix_s = match self.resolved.fix_time {
                    FixTime::Arrival => t_s,
                    FixTime::FrameStart => t_s - frame_s,
                    FixTime::Compensated => t_s - frame_s - self.cfg.gps.assumed_latency_s,
                };
                self.fuse_fix(t_fix_s, &gga);
            }
            Sentence::Vtg(vtg) => {
                if let Some(v) = vtg.speed_mps() {
                    self.doppler_speed = Some((t_s, v));
                }
            }
            Sentence::Rmc(rmc) => {
                if let (true, Some(v)) = (rmc.valid, rmc.speed_mps()) {
                    self.doppler_speed = Some((t_s, v));
                }
            }
        }
        Ok(())
    }

    /// An attitude sample taken at `t_s`.
    pub fn on_attitude(&mut self, t_s: f64, sample: AttitudeSample) -> Result<(), InputError> {
        for (field, value) in [
            ("heading_rad", sample.heading_rad),
            ("yaw_rate_radps", sample.yaw_rate_radps),
            ("roll_rad", sample.roll_rad),
            ("pitch_rad", sample.pitch_rad),
        ] {
            if !value.is_finite() {
                return Err(InputError::NonFiniteAttitude { field, value });
            }
        }
        self.accept_time(t_s)?;
        self.attitude = Some(sample);
        if self.resolved.attitude_for_fix == AttitudeForFix::AtFixEpoch {
            while self
                .attitude_history
                .front()
                .is_some_and(|(t, _)| t_s - t > ATTITUDE_HISTORY_S)
            {
                self.attitude_history.pop_front();
            }
            self.attitude_history.push_back((t_s, sample));
        }
        Ok(())
    }

    /// A potentiometer reading at `t_s`: the servo runs and returns the stepper command.
    pub fn on_potentiometer(
        &mut self,
        t_s: f64,
        reading: PotentiometerReading,
    ) -> Result<StepperCommand, InputError> {
        self.accept_time(t_s)?;
        let s = &self.cfg.servo;
        let angle = (f64::from(reading.counts) - s.pot_zero_counts) * s.pot_rad_per_count;
        self.pot_angle_rad = Some(angle);
        self.command = self.servo.update(t_s, self.steer_target_rad, angle);
        Ok(self.command)
    }

    /// A reading of the wheel-speed pickup at `t_s`; it feeds the ground-speed law's slip
    /// (nothing else reads it).
    pub fn on_wheel_speed(
        &mut self,
        t_s: f64,
        reading: WheelSpeedReading,
    ) -> Result<(), InputError> {
        self.accept_time(t_s)?;
        if let Some(law) = self.speed_law.as_mut() {
            law.on_wheel_speed(t_s, reading.pulses);
        }
        Ok(())
    }

    /// The heading a sample reports, with the row-start reset applied.
    fn measured_heading_rad(&self, sample: Option<AttitudeSample>) -> Option<f64> {
        sample.map(|a| wrap_angle_rad(a.heading_rad + self.heading_offset_rad))
    }

    /// The attitude sample that goes with a fix dated `t_fix_s` (`timing.attitude_for_fix`).
    fn attitude_for_fix(&self, t_fix_s: f64) -> Option<AttitudeSample> {
        match self.resolved.attitude_for_fix {
            AttitudeForFix::Latest => self.attitude,
            AttitudeForFix::AtFixEpoch => self
                .attitude_history
                .iter()
                .min_by(|(a, _), (b, _)| (a - t_fix_s).abs().total_cmp(&(b - t_fix_s).abs()))
                .map(|&(_, sample)| sample)
                .or(self.attitude),
        }
    }

    /// How much a fix is trusted: its position sigma, and whether it is a fresh RTK fixed
    /// solution (only those give the speed from consecutive fixes). `None`: not fused.
    fn position_sigma_m(&self, gga: &nmea::Gga) -> Option<(f64, bool)> {
        let g = &self.cfg.gps;
        let stale = gga
            .age_of_corrections_s
            .is_some_and(|age| age > g.max_correction_age_s);
        match gga.quality {
            FixQuality::RtkFixed if !stale => Some((g.fixed_sigma_m, true)),
            FixQuality::RtkFixed | FixQuality::RtkFloat => Some((g.float_sigma_m, false)),
            FixQuality::Gps | FixQuality::Dgps | FixQuality::Pps | FixQuality::DeadReckoning => {
                Some((g.autonomous_sigma_m, false))
            }
            FixQuality::Invalid | FixQuality::Manual | FixQuality::Simulation => None,
        }
    }

    fn fuse_fix(&mut self, t_fix_s: f64, gga: &nmea::Gga) {
        let (Some(lat), Some(lon), Some((sigma, rtk_fixed))) =
            (gga.lat_deg, gga.lon_deg, self.position_sigma_m(gga))
        else {
            return;
        };
        let height_m = gga.altitude_m.unwrap_or(0.0) + gga.geoid_separation_m.unwrap_or(0.0);
        let antenna = self
            .frame
            .field_from_llh(&Llh::from_deg(lat, lon, height_m));
        let attitude = self.attitude_for_fix(t_fix_s);
        let heading_meas = self.measured_heading_rad(attitude);
        let heading_for_tilt = self
            .local
            .as_ref()
            .map(|e| e.x[IPSI])
            .or(heading_meas)
            .unwrap_or(0.0);
        let reference = match (self.cfg.antenna.tilt_correction, attitude) {
            (true, Some(a)) => estimator::reference_from_antenna(
                &antenna,
                &self.arm,
                a.roll_rad,
                a.pitch_rad,
                heading_for_tilt,
            ),
            _ => antenna - estimator::antenna_offset_field_m(&self.arm, 0.0, 0.0, heading_for_tilt),
        };
        let pos = Vector2::new(reference.x, reference.y);

        // Speed from the last two fixes, where both are good and close in time.
        if let Some(prev) = self.last_fix {
            let dt = t_fix_s - prev.t_s;
            if rtk_fixed && prev.rtk_fixed && dt > 0.0 && dt <= self.cfg.gps.max_speed_baseline_s {
                self.speed = Some((t_fix_s, (pos - prev.pos_m).norm() / dt));
            } else {
                self.speed = None;
            }
        }
        if let Some((t_d, v)) = self.doppler_speed {
            if (t_fix_s - t_d).abs() <= 0.5 {
                self.speed = Some((t_fix_s, v));
            }
        }
        self.last_fix = Some(FixRecord {
            t_s: t_fix_s,
            pos_m: pos,
            rtk_fixed,
        });

        let e = &self.cfg.estimator;
        let omega_meas = attitude.map(|a| a.yaw_rate_radps);
        let speed_meas = self.speed.map(|(_, v)| v);
        let prior = match &self.global {
            Some(g) => estimator::predict(g, (t_fix_s - g.t_s).max(0.0), &self.model),
            None => Estimate {
                x: StateVector::from([
                    pos.x,
                    pos.y,
                    heading_meas.unwrap_or(0.0),
                    omega_meas.unwrap_or(0.0),
                    speed_meas.unwrap_or(0.0),
                    0.0,
                ]),
                p: StateCovariance::from_diagonal(&StateVector::from([
                    e.p0_pos_m.powi(2),
                    e.p0_pos_m.powi(2),
                    e.p0_heading_deg.to_radians().powi(2),
                    e.p0_yaw_rate_dps.to_radians().powi(2),
                    e.p0_speed_mps.powi(2),
                    if self.resolved.estimate_crab {
                        e.p0_crab_deg.to_radians().powi(2)
                    } else {
                        0.0
                    },
                ])),
                t_s: t_fix_s,
            },
        };
        // The order of the scalar updates is the filter's: position, heading, yaw rate, speed.
        let mut z = Batch::default();
        for (index, value) in [(IX, pos.x), (IY, pos.y)] {
            z.push(Measurement {
                index,
                value,
                sigma,
            });
        }
        self.rate_and_heading_measurements(attitude, &mut z);
        if let Some(v) = speed_meas {
            z.push(Measurement {
                index: IV,
                value: v,
                sigma: e.r_speed_mps,
            });
        }
        let (posterior, _) = estimator::update(&prior, z.as_slice());
        self.local = Some(posterior.clone());
        self.global = Some(posterior);
        self.fresh_global = true;
        self.fixes_used += 1;
    }

    /// A sample's heading and yaw rate as measurements, where a sample exists, added to `z`.
    fn rate_and_heading_measurements(&self, sample: Option<AttitudeSample>, z: &mut Batch) {
        let e = &self.cfg.estimator;
        if let Some(h) = self.measured_heading_rad(sample) {
            z.push(Measurement {
                index: IPSI,
                value: h,
                sigma: e.r_heading_deg.to_radians(),
            });
        }
        if let Some(a) = sample {
            z.push(Measurement {
                index: IOMEGA,
                value: a.yaw_rate_radps,
                sigma: e.r_yaw_rate_dps.to_radians(),
            });
        }
    }

    /// The 5 Hz guidance step at `t_s`.
    pub fn tick(&mut self, t_s: f64) -> Result<Status, InputError> {
        self.accept_time(t_s)?;
        let dt_s = self.last_tick_s.map_or(0.0, |last| t_s - last);
        self.last_tick_s = Some(t_s);
        self.step_local_filter(t_s);

        let mut law = SteeringLaw::default();
        if let Some(est) = self.local.clone() {
            let p = Vector2::new(est.x[IX], est.x[IY]);
            let heading = est.x[IPSI];
            if let Some(event) = self.supervisor.update(&p, heading) {
                self.on_event(event);
            }
            let est = self.local.clone().unwrap_or(est);
            let heading = est.x[IPSI];
            // The gains of this tick: fixed, or the law's at the estimated speed.
            self.law.at_speed(est.x[IV], dt_s);
            let demand_rad = match self.supervisor.mode() {
                mode @ (Mode::RowFollowing | Mode::Acquire) => {
                    let input = LawInput {
                        line: self.supervisor.line(),
                        position_m: p,
                        heading_rad: heading,
                        crab_rad: est.x[ICRAB],
                        speed_mps: est.x[IV],
                        steer_rad: self.pot_angle_rad.unwrap_or(self.steer_target_rad),
                        row_following: mode == Mode::RowFollowing,
                        dt_s,
                    };
                    let out = self.law.steer(&input);
                    law.offset_m = Some(out.offset_m);
                    law.relative_heading_rad = Some(out.relative_heading_rad);
                    law.target_angle_rad = out.target_angle_rad;
                    law.pid_terms = out.pid;
                    law.stationary_active = out.stationary_active;
                    out.steer_rad
                }
                Mode::WaitingForFix | Mode::Finished => 0.0,
                Mode::UTurn => self.uturn_demand_rad(&p, heading, &mut law),
            };
            law.brake = self.inner_brake(demand_rad, law.path_errors);
            self.steer_target_rad = demand_rad.clamp(-self.max_steer_rad, self.max_steer_rad);
            self.speed_tick(t_s, &est, &law);
        }

        if let Some(angle) = self.pot_angle_rad {
            self.command = self.servo.update(t_s, self.steer_target_rad, angle);
        }
        let status = self.tick_status(t_s, law);
        self.last_status = Some(status.clone());
        Ok(status)
    }

    /// The ground-speed law's tick (when on), from the estimate, this tick's line errors and
    /// the last attitude sample: the offset's rate is the estimate's speed along its course
    /// (`ψ_rel + β`) across the line.
    fn speed_tick(&mut self, t_s: f64, est: &Estimate, law: &SteeringLaw) {
        let Some(speed) = self.speed_law.as_mut() else {
            return;
        };
        let v = est.x[IV];
        let inputs = SpeedInputs {
            offset_m: law.offset_m,
            offset_rate_mps: law
                .relative_heading_rad
                .map(|rel| v * (rel + est.x[ICRAB]).sin()),
            gps_speed: self.speed,
            roll_rad: self.attitude.map(|a| a.roll_rad),
        };
        speed.tick(t_s, &inputs);
    }

    /// The steering demand in a U-turn: pure pursuit of the turn's path. Writes the path
    /// errors into `law`.
    fn uturn_demand_rad(&mut self, p: &Vector2<f64>, heading: f64, law: &mut SteeringLaw) -> f64 {
        let lookahead_m = self.cfg.uturn.lookahead_m;
        let wheelbase_m = self.cfg.vehicle.wheelbase_m;
        match self.supervisor.tracker_mut() {
            Some(tracker) => {
                if let Some(errs) = tracker.update(p, heading) {
                    law.offset_m = Some(errs.offset_m);
                    law.relative_heading_rad = Some(errs.relative_heading_rad);
                    law.path_errors = Some(errs);
                }
                tracker.point_ahead_m(lookahead_m).map_or(0.0, |target| {
                    uturn::pure_pursuit_steer_rad(p, heading, &target, wheelbase_m)
                })
            }
            None => 0.0,
        }
    }

    /// The status of the tick at `t_s`, from the controller's state and this tick's law.
    fn tick_status(&self, t_s: f64, law: SteeringLaw) -> Status {
        let fix_age_s = self.last_fix.map(|f| t_s - f.t_s);
        Status {
            t_s,
            mode: self.supervisor.mode(),
            pass: self.supervisor.pass(),
            estimate: self.local.as_ref().map(|e| e.x.into()),
            covariance: self
                .local
                .as_ref()
                .map(|e| std::array::from_fn(|i| std::array::from_fn(|j| e.p[(i, j)]))),
            offset_m: law.offset_m,
            relative_heading_rad: law.relative_heading_rad,
            target_angle_rad: law.target_angle_rad,
            pid: law.pid_terms,
            stationary_active: law.stationary_active,
            steer_target_rad: self.steer_target_rad,
            steer_measured_rad: self.pot_angle_rad,
            command: self.command,
            brake: law.brake,
            fix_quality: self.fix_quality,
            fix_age_s,
            degraded: fix_age_s.is_none_or(|age| age > self.cfg.gps.max_coast_s),
            heading_offset_rad: self.heading_offset_rad,
            nmea_errors: self.nmea_errors,
            fixes_used: self.fixes_used,
            speed: self.speed_law.as_ref().and_then(SpeedLaw::status),
        }
    }

    /// The local filter: restarted from each new global estimate (brought forward to now
    /// without a measurement: the global step's own output), otherwise a predict–update
    /// with `Z = [ψ_gyro, ω_gyro, v_GPS]`.
    fn step_local_filter(&mut self, t_s: f64) {
        let Some(local) = self.local.take() else {
            return;
        };
        let dt = (t_s - local.t_s).max(0.0);
        let predicted = estimator::predict(&local, dt, &self.model);
        if self.fresh_global {
            self.fresh_global = false;
            self.local = Some(predicted);
            return;
        }
        let mut z = Batch::default();
        self.rate_and_heading_measurements(self.attitude, &mut z);
        if let Some((t_v, v)) = self.speed {
            if t_s - t_v <= 2.0 * self.cfg.gps.max_speed_baseline_s {
                z.push(Measurement {
                    index: IV,
                    value: v,
                    sigma: self.cfg.estimator.r_speed_mps,
                });
            }
        }
        self.local = Some(estimator::update(&predicted, z.as_slice()).0);
    }

    fn on_event(&mut self, event: Event) {
        match event {
            Event::RowStarted { .. } => {
                self.law.reset();
                if self.cfg.uturn.heading_reset {
                    self.reset_heading();
                }
                self.reopen_crab();
            }
            Event::TurnStarted { .. } => {
                self.hold_crab();
                self.law.reset();
            }
            Event::TurnDone { .. } => {
                self.law.reset();
            }
            Event::Finished => {}
        }
    }

    /// The U-turn's brake on the inner rear wheel: while the path's demand is at full lock
    /// (within [`INNER_BRAKE_LOCK_MARGIN_RAD`]), or while the machine is outside an arc of
    /// the path by more than [`crate::config::UTurnConfig::inner_brake_outside_m`]. In
    /// flooded paddy the machine turns much wider than its geometry at full lock (Weise,
    /// Nagasaka and Taniwaki 2000), so steering alone cannot hold a turn arc, and pure
    /// pursuit asks for less steering the farther outside the arc the machine drifts (its
    /// target point recedes); braking the inner wheel is how riding transplanters turn at
    /// the headland (Nagasaka et al. 2004: 40° and the inner rear wheel braked). On firm
    /// ground the arc is within the geometry and the brake stays off.
    fn inner_brake(&self, demand_rad: f64, path: Option<PathErrors>) -> Option<BrakeCommand> {
        let u = &self.cfg.uturn;
        if self.supervisor.mode() != Mode::UTurn || u.inner_brake_fraction <= 0.0 {
            return None;
        }
        let at_lock = demand_rad.abs() >= self.max_steer_rad - INNER_BRAKE_LOCK_MARGIN_RAD;
        // Positive curvature turns right; outside a right-hand arc is to the left.
        let outside = path.filter(|e| {
            e.curvature_per_m != 0.0
                && -e.offset_m * e.curvature_per_m.signum() > u.inner_brake_outside_m
        });
        let turn_sign = match (outside, at_lock) {
            (Some(e), _) => e.curvature_per_m.signum(),
            (None, true) => demand_rad.signum(),
            (None, false) => return None,
        };
        Some(BrakeCommand {
            wheel: if turn_sign > 0.0 {
                RearWheel::Right
            } else {
                RearWheel::Left
            },
            fraction: u.inner_brake_fraction,
        })
    }

    /// The paper's heading reset at a row start: from now on the gyro heading reads the
    /// line's heading; the estimates are shifted by the same amount, so the filters see
    /// one consistent heading stream.
    fn reset_heading(&mut self) {
        let Some(a) = self.attitude else {
            return;
        };
        let line_heading = self.supervisor.line().heading_rad;
        let new_offset = wrap_angle_rad(line_heading - a.heading_rad);
        let shift = wrap_angle_rad(new_offset - self.heading_offset_rad);
        self.heading_offset_rad = new_offset;
        for est in [self.global.as_mut(), self.local.as_mut()]
            .into_iter()
            .flatten()
        {
            est.x[IPSI] = wrap_angle_rad(est.x[IPSI] + shift);
        }
    }

    /// A row start reopens the crab estimate, held at 0 through the turn and the
    /// acquisition: its variance back to the initial one, its process noise back on. The
    /// crab belongs to the heading against the slope, which the turn changed (on a cross
    /// slope the return row crabs the other way).
    ///
    /// The crab is not shifted with the heading reset: that shift re-zeroes the gyro (the
    /// first one by the whole angle between the sensor's zero and the field), not the
    /// machine's motion; shifting `β` with it sent `paddy-field` 14 cm RMS off its rows.
    fn reopen_crab(&mut self) {
        if !self.resolved.estimate_crab {
            return;
        }
        self.model.noise.crab = self.cfg.estimator.q_crab_rad_per_sqrt_s;
        let p0 = self.cfg.estimator.p0_crab_deg.to_radians().powi(2);
        for est in [self.global.as_mut(), self.local.as_mut()]
            .into_iter()
            .flatten()
        {
            // Adding to a diagonal element keeps the covariance positive definite.
            est.p[(ICRAB, ICRAB)] += (p0 - est.p[(ICRAB, ICRAB)]).max(0.0);
        }
    }

    /// A turn holds the crab at 0 (zero variance, no correlation, no process noise) until
    /// the next row starts: through the turn and the acquisition the filters are the
    /// paper's 5-state ones. A turn sweeps the heading through 180° against the slope and
    /// slips with its curvature, which a slowly wandering `β` follows late. Measured with
    /// `β` left free through the turn: `go-turn-back`'s estimate error in the turn fell to
    /// that on the rows (16 seeds paired, turn − row 0.15 ± 0.38 cm against 0.64 ± 0.40
    /// with the paper's model: the Fig. 4 lag of `paper_findings` gone), and on
    /// `paddy-field` (seed 22) `β` swung to −3° in a turn and the acquisition after it
    /// unlearnt it for 40 s. Held, that lag is 0.61 ± 0.39 cm; `paddy-field` over 48
    /// seeds: true RMS −0.31 ± 0.07 cm, 2 failed turns against the paper model's 4.
    fn hold_crab(&mut self) {
        self.model.noise.crab = 0.0;
        for est in [self.global.as_mut(), self.local.as_mut()]
            .into_iter()
            .flatten()
        {
            est.x[ICRAB] = 0.0;
            for k in 0..STATE_DIM {
                est.p[(ICRAB, k)] = 0.0;
                est.p[(k, ICRAB)] = 0.0;
            }
        }
    }
}
/// The measurements of one filter update, held on the stack: a tick or a fix has at most
/// five (heading, yaw rate, x, y, speed), and the 5 Hz loop should not allocate.
#[derive(Debug, Clone, Copy)]
struct Batch {
    z: [Measurement; 5],
    n: usize,
}

impl Default for Batch {
    fn default() -> Self {
        let unused = Measurement {
            index: 0,
            value: 0.0,
            sigma: 0.0,
        };
        Batch {
            z: [unused; 5],
            n: 0,
        }
    }
}

impl Batch {
    fn push(&mut self, m: Measurement) {
        self.z[self.n] = m;
        self.n += 1;
    }

    fn as_slice(&self) -> &[Measurement] {
        &self.z[..self.n]
    }
}
