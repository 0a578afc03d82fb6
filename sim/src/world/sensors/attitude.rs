//! The strapdown attitude sensor (RAH150, Right M&C, in the paper): heading from an
//! integrated yaw gyro, the yaw rate, roll and pitch.
//!
//! # Why the heading drifts
//! A strapdown sensor has no absolute heading reference: its heading is the integral of the
//! gyro's rate, so every gyro error accumulates. The model follows gnss-ins-sim
//! (`imu_model.py`): the rate error is
//! - white noise, whose integral is the angle random walk (ARW): after `t` seconds the
//!   heading error has variance `ARW² · t`;
//! - a bias wandering as a first-order Gauss–Markov process (the bias instability);
//! - a turn-on bias, constant during a run and drawn once per run: the residual of the
//!   sensor's start-up zeroing.
//!
//! The paper measured the result: the heading "waved between −2° and 2° when lasting for
//! 10 minutes", and the controller resets its heading at every row start because of it.
//! [`AttitudeParams::default`] is calibrated on that figure.
//!
//! # Heading zero
//! The output heading starts at the sensor's own zero (`heading_zero_rad`), whatever the
//! true heading, as an integrated gyro does: `heading = zero + (ψ_true − ψ_true,0) + error`,
//! wrapped to (−π, π]. Relating it to the field is the controller's job.
//!
//! # Time
//! The gyro error is integrated at every call of [`AttitudeSensor::step`] over the step it
//! is given (the ARW is scaled by `√dt`, so its variance is right whatever the step);
//! samples are emitted at the epochs `k / rate_hz`, the first at `t = 0`.
//!
//! # Lag and latency (issue 25, both off by default)
//! With `filter_tau_s > 0` the sensor sees the truth through a first-order low-pass of that
//! time constant ([`Lag`], exact for an input held over each step), updated every physics
//! step: roll, pitch, yaw rate and the heading change (a lag of the heading is the integral of
//! the lagged rate). Its `latency_s` is not applied here: the sample is stamped at its epoch and
//! [`crate::world::subsystems::DriverPort`] delivers it `latency_s` later.

use super::{normal, EpochClock, GaussMarkov};
use crate::world::rng::{self, Stream};
use controller::controller::AttitudeSample;
use controller::estimator::wrap_angle_rad;
use scenarios::sensors::{AttitudeParams, ParamError};

/// Seconds in an hour, for the gyro figures that datasheets give per hour.
const SECONDS_PER_HOUR: f64 = 3600.0;

/// The simulated attitude sensor. Build it with [`AttitudeSensor::new`], call
/// [`AttitudeSensor::step`] every physics step.
#[derive(Debug, Clone)]
pub struct AttitudeSensor {
    params: AttitudeParams,
    clock: EpochClock,
    initial_true_heading_rad: f64,
    /// ARW in rad/√s.
    arw_rad_per_sqrt_s: f64,
    gyro_rng: Stream,
    bias_rng: Stream,
    rate_rng: Stream,
    tilt_rng: Stream,
    /// Bias instability, rad/s.
    bias: GaussMarkov,
    /// Turn-on bias, rad/s.
    turn_on_bias_radps: f64,
    /// The integrated gyro error so far, rad (unwrapped).
    heading_error_rad: f64,
    /// The internal low-pass, `None` when `filter_tau_s` is 0.
    lag: Option<Lag>,
    /// The unseen crab at the last step, rad, for its rate (`None` before the first).
    last_crab_rad: Option<f64>,
}

/// The truth the attitude sensor senses at one physics step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrueMotion {
    /// Heading, rad, clockwise from field `+y`.
    pub heading_rad: f64,
    /// Yaw rate, rad/s, positive turning right.
    pub yaw_rate_radps: f64,
    /// Roll, rad, right side down positive.
    pub roll_rad: f64,
    /// Pitch, rad, nose up positive.
    pub pitch_rad: f64,
    /// Horizontal velocity (field x, y), m/s: its part along the heading with the yaw rate
    /// gives the lateral acceleration `v ω`.
    pub velocity_xy_mps: [f64; 2],
    /// The machine's crab where it stands, rad (`world::crab`): its course minus its
    /// heading as the gyro would see it. The sensor reports the heading less this (and the
    /// yaw rate less its rate of change); 0 without a crab field. Read only at the steps
    /// [`AttitudeSensor::reads_crab_at`] names; at the others any value gives the same
    /// samples.
    pub unseen_crab_rad: f64,
}

/// What the attitude sensor's internal low-pass acts on, the truth at one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeTruth {
    /// Heading change since the start, rad (continuous: a lagged angle must not jump by 2π).
    pub heading_change_rad: f64,
    /// Yaw rate, rad/s.
    pub yaw_rate_radps: f64,
    /// Roll, rad.
    pub roll_rad: f64,
    /// Pitch, rad.
    pub pitch_rad: f64,
}

/// A first-order low-pass `τ ẏ = x − y`, in its exact discrete form for an input held over
/// the step: `y ← y + (1 − e^{−dt/τ}) (x − y)`, so a unit step reaches `1 − e^{−t/τ}` at every
/// step whatever `dt`. It starts at its first input (the sensor at rest in its state).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lag {
    tau_s: f64,
    state: Option<AttitudeTruth>,
}

impl Lag {
    /// A lag of time constant `tau_s` (> 0), not yet started.
    pub fn new(tau_s: f64) -> Self {
        Lag { tau_s, state: None }
    }

    /// The output after a step `dt_s` toward `x`; the first call returns `x` itself.
    pub fn step(&mut self, dt_s: f64, x: AttitudeTruth) -> AttitudeTruth {
        let Some(y) = self.state else {
            self.state = Some(x);
            return x;
        };
        let alpha = if dt_s.is_finite() && dt_s > 0.0 {
            1.0 - (-dt_s / self.tau_s).exp()
        } else {
            0.0
        };
        let toward = |y: f64, x: f64| y + alpha * (x - y);
        // The heading change follows the shortest way round, so a wrapped truth does not jump.
        let heading_target =
            y.heading_change_rad + wrap_angle_rad(x.heading_change_rad - y.heading_change_rad);
        let out = AttitudeTruth {
            heading_change_rad: toward(y.heading_change_rad, heading_target),
            yaw_rate_radps: toward(y.yaw_rate_radps, x.yaw_rate_radps),
            roll_rad: toward(y.roll_rad, x.roll_rad),
            pitch_rad: toward(y.pitch_rad, x.pitch_rad),
        };
        self.state = Some(out);
        out
    }
}

impl AttitudeSensor {
    /// A sensor whose heading output starts at `params.heading_zero_rad` while the vehicle's
    /// true heading is `initial_true_heading_rad`, its noise drawn from the streams of `seed`.
    ///
    /// # Errors
    /// The [`ParamError`] of [`AttitudeParams::validate`], or one naming
    /// `initial_true_heading_rad` if it is not finite.
    pub fn new(
        params: AttitudeParams,
        seed: u64,
        initial_true_heading_rad: f64,
    ) -> Result<Self, ParamError> {
        params.validate()?;
        if !initial_true_heading_rad.is_finite() {
            return Err(ParamError {
                field: "attitude.initial_true_heading_rad".into(),
                value: initial_true_heading_rad.to_string(),
                reason: "must be finite".into(),
            });
        }
        let dph = |v: f64| v.to_radians() / SECONDS_PER_HOUR;
        let mut bias_rng = rng::stream(seed, "attitude.bias");
        let bias = GaussMarkov::new(dph(params.bias_sigma_dph), params.bias_tau_s, &mut bias_rng);
        let turn_on_bias_radps =
            dph(params.turn_on_bias_dph) * normal(&mut rng::stream(seed, "attitude.turn_on"));
        Ok(AttitudeSensor {
            clock: EpochClock::new(params.rate_hz),
            initial_true_heading_rad,
            arw_rad_per_sqrt_s: params.arw_deg_per_sqrt_h.to_radians() / SECONDS_PER_HOUR.sqrt(),
            gyro_rng: rng::stream(seed, "attitude.gyro"),
            bias_rng,
            rate_rng: rng::stream(seed, "attitude.rate"),
            tilt_rng: rng::stream(seed, "attitude.tilt"),
            bias,
            turn_on_bias_radps,
            heading_error_rad: 0.0,
            lag: (params.filter_tau_s > 0.0).then(|| Lag::new(params.filter_tau_s)),
            last_crab_rad: None,
            params,
        })
    }

    /// The parameters the sensor was built with.
    pub fn params(&self) -> &AttitudeParams {
        &self.params
    }

    /// The heading error accumulated so far (output minus the true heading change), rad,
    /// unwrapped: for the log and the metrics, the controller never sees it.
    pub fn heading_error_rad(&self) -> f64 {
        self.heading_error_rad
    }

    /// The gyro's current total bias (turn-on plus bias instability), rad/s.
    pub fn gyro_bias_radps(&self) -> f64 {
        if self.params.noise_enabled {
            self.turn_on_bias_radps + self.bias.value()
        } else {
            0.0
        }
    }

    /// The roll the sensor levels to: the true roll, less `gain · atan(a_y / g)` for the
    /// lateral acceleration `a_y = v ω` (positive to the right): an accelerometer-levelled
    /// sensor takes the outward pull of a turn for a roll with its outer side down. The true
    /// roll itself at gain 0 (the default).
    fn levelled_roll_rad(&self, truth: &TrueMotion) -> f64 {
        let gain = self.params.lateral_accel_roll_gain;
        if gain > 0.0 {
            let (sin_psi, cos_psi) = truth.heading_rad.sin_cos();
            let [vx, vy] = truth.velocity_xy_mps;
            let a_y_mps2 = (vx * sin_psi + vy * cos_psi) * truth.yaw_rate_radps;
            truth.roll_rad - gain * (a_y_mps2 / vehicle_model::STANDARD_GRAVITY_MPS2).atan()
        } else {
            truth.roll_rad
        }
    }

    /// [`Self::step_motion`] for a sensor at rest (no lateral acceleration): the
    /// heading (rad, clockwise from field `+y`), yaw rate (rad/s, positive turning right),
    /// roll (rad, right side down positive) and pitch (rad, nose up positive) at `t_s`.
    pub fn step(
        &mut self,
        t_s: f64,
        dt_s: f64,
        true_heading_rad: f64,
        true_yaw_rate_radps: f64,
        true_roll_rad: f64,
        true_pitch_rad: f64,
    ) -> Option<AttitudeSample> {
        let truth = TrueMotion {
            heading_rad: true_heading_rad,
            yaw_rate_radps: true_yaw_rate_radps,
            roll_rad: true_roll_rad,
            pitch_rad: true_pitch_rad,
            velocity_xy_mps: [0.0, 0.0],
            unseen_crab_rad: 0.0,
        };
        self.step_motion(t_s, dt_s, &truth)
    }

    /// Whether the step of `dt_s` ending at `t_s` must be given the machine's true crab
    /// ([`TrueMotion::unseen_crab_rad`]): every step under the output filter (it filters
    /// the crab with the rest), else only the step at an output epoch and the one before,
    /// where a sample's heading and its rate's one-step difference read it (the window
    /// reaches half a step further, far beyond any rounding of the step times, so none can
    /// be skipped; the test below checks it at a rate the output's is no multiple of).
    /// Elsewhere the crab given is not read, so a caller may leave the field unevaluated
    /// there: the paper machine's 64-wave crab at every 200 Hz step cost a third of a run.
    pub fn reads_crab_at(&self, t_s: f64, dt_s: f64) -> bool {
        self.lag.is_some()
            || !dt_s.is_finite()
            || dt_s <= 0.0
            || t_s + 1.5 * dt_s + EpochClock::TOLERANCE_S >= self.clock.next_epoch_s()
    }

    /// Called every physics step: integrates the gyro error over the step `dt_s` that ended
    /// at `t_s`, and returns a sample if an output epoch was reached, from the truth at `t_s`.
    ///
    /// The first call is at `t_s = 0` with `dt_s = 0`; a non-finite or negative `dt_s`
    /// integrates nothing. A step that jumps over several epochs yields one sample.
    pub fn step_motion(
        &mut self,
        t_s: f64,
        dt_s: f64,
        truth_now: &TrueMotion,
    ) -> Option<AttitudeSample> {
        let TrueMotion {
            heading_rad: true_heading_rad,
            yaw_rate_radps: true_yaw_rate_radps,
            pitch_rad: true_pitch_rad,
            unseen_crab_rad: crab_rad,
            ..
        } = *truth_now;
        let true_roll_rad = self.levelled_roll_rad(truth_now);
        if self.params.noise_enabled && dt_s.is_finite() && dt_s > 0.0 {
            // Trapezoid over the bias path, exact Gauss–Markov step, ARW as √dt·N(0, 1).
            let bias_before = self.bias.value();
            self.bias.advance(dt_s, &mut self.bias_rng);
            let bias_mean = 0.5 * (bias_before + self.bias.value());
            self.heading_error_rad += (self.turn_on_bias_radps + bias_mean) * dt_s
                + self.arw_rad_per_sqrt_s * dt_s.sqrt() * normal(&mut self.gyro_rng);
        }
        // What the gyro senses of the crab: nothing, so its heading is the course less `β`
        // (with `β` = 0 both subtractions are exact no-ops).
        let crab_rate_radps = match self.last_crab_rad {
            Some(prev) if dt_s.is_finite() && dt_s > 0.0 => (crab_rad - prev) / dt_s,
            _ => 0.0,
        };
        self.last_crab_rad = Some(crab_rad);
        let mut truth = AttitudeTruth {
            heading_change_rad: true_heading_rad - self.initial_true_heading_rad - crab_rad,
            yaw_rate_radps: true_yaw_rate_radps - crab_rate_radps,
            roll_rad: true_roll_rad,
            pitch_rad: true_pitch_rad,
        };
        if let Some(lag) = &mut self.lag {
            truth = lag.step(dt_s, truth);
        }
        if self.clock.due(t_s).is_empty() {
            return None;
        }
        let p = &self.params;
        let heading_rad =
            wrap_angle_rad(p.heading_zero_rad + truth.heading_change_rad + self.heading_error_rad);
        let (rate_noise, roll_noise, pitch_noise) = if p.noise_enabled {
            let tilt = p.roll_pitch_sigma_deg.to_radians();
            (
                p.rate_noise_dps.to_radians() * normal(&mut self.rate_rng),
                tilt * normal(&mut self.tilt_rng),
                tilt * normal(&mut self.tilt_rng),
            )
        } else {
            (0.0, 0.0, 0.0)
        };
        Some(AttitudeSample {
            heading_rad,
            yaw_rate_radps: truth.yaw_rate_radps + self.gyro_bias_radps() + rate_noise,
            roll_rad: truth.roll_rad + roll_noise,
            pitch_rad: truth.pitch_rad + pitch_noise,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEN_MIN_S: f64 = 600.0;
    const DT_S: f64 = 0.05;
    const SEEDS: u64 = 200;

    /// Max |heading output − zero| of a stationary 10-minute run, degrees.
    fn max_drift_deg(params: &AttitudeParams, seed: u64, dt_s: f64) -> f64 {
        let mut s = AttitudeSensor::new(params.clone(), seed, 0.3).unwrap();
        let steps = (TEN_MIN_S / dt_s).round() as u64;
        let mut max = 0.0f64;
        for n in 0..=steps {
            let dt = if n == 0 { 0.0 } else { dt_s };
            if let Some(a) = s.step(n as f64 * dt_s, dt, 0.3, 0.0, 0.0, 0.0) {
                max = max.max(wrap_angle_rad(a.heading_rad - params.heading_zero_rad).abs());
            }
        }
        max.to_degrees()
    }

    /// (median of the max drift in degrees, fraction of seeds within ±2°).
    fn drift_figures(params: &AttitudeParams) -> (f64, f64) {
        let mut maxes: Vec<f64> = (0..SEEDS).map(|s| max_drift_deg(params, s, DT_S)).collect();
        maxes.sort_by(f64::total_cmp);
        let median = 0.5 * (maxes[maxes.len() / 2 - 1] + maxes[maxes.len() / 2]);
        let within = maxes.iter().filter(|&&m| m <= 2.0).count() as f64 / maxes.len() as f64;
        (median, within)
    }

    #[test]
    fn calibration_default_drift_matches_the_paper() {
        let (median, within) = drift_figures(&AttitudeParams::default());
        eprintln!(
            "attitude calibration over {SEEDS} seeds, 10 min stationary: \
             median max |heading error| = {median:.2}°, P(within ±2°) = {within:.3}"
        );
        // Paper: within ±2° over 10 minutes. Most runs inside (≥ 80 %), but not all but a
        // few (≤ 97 %, what the low-grade profile alone gives): the drift is there.
        assert!((0.8..=0.97).contains(&within), "P(within 2°) = {within}");
        assert!((0.5..=2.0).contains(&median), "median {median}");
    }

    #[test]
    fn calibration_reference_profiles_printed() {
        // For comparison: gnss-ins-sim's profiles without the turn-on bias.
        for (name, arw, bias) in [("low grade", 0.75, 10.0), ("mid grade", 0.25, 3.5)] {
            let p = AttitudeParams {
                arw_deg_per_sqrt_h: arw,
                bias_sigma_dph: bias,
                turn_on_bias_dph: 0.0,
                ..AttitudeParams::default()
            };
            let (median, within) = drift_figures(&p);
            eprintln!(
                "gnss-ins-sim {name} without turn-on bias, {SEEDS} seeds, 10 min: \
                 median max |heading error| = {median:.2}°, P(within ±2°) = {within:.3}"
            );
            assert!(median > 0.0);
        }
    }

    /// An unseen crab `β(t)` comes out of the heading and its rate out of the yaw rate:
    /// with noise off, heading = zero + Δψ − β and rate = ω − (β − β_prev)/dt, exactly.
    #[test]
    fn an_unseen_crab_is_taken_off_the_heading_and_its_rate_off_the_yaw_rate() {
        let p = AttitudeParams {
            noise_enabled: false,
            heading_zero_rad: 0.2,
            ..AttitudeParams::default()
        };
        let mut s = AttitudeSensor::new(p, 1, 1.0).unwrap();
        let beta = |t: f64| 0.02 * (0.5 * t).sin();
        let dt = 0.05;
        let mut n = 0;
        for k in 0..200u32 {
            let t = f64::from(k) * dt;
            let psi = 1.0 + 0.1 * t;
            let truth = TrueMotion {
                heading_rad: psi,
                yaw_rate_radps: 0.1,
                roll_rad: 0.0,
                pitch_rad: 0.0,
                velocity_xy_mps: [0.0, 0.7],
                unseen_crab_rad: beta(t),
            };
            let a = s
                .step_motion(t, if k == 0 { 0.0 } else { dt }, &truth)
                .unwrap();
            let expect = wrap_angle_rad(0.2 + 0.1 * t - beta(t));
            assert!((a.heading_rad - expect).abs() < 1e-12, "t {t}");
            let rate = if k == 0 {
                0.1
            } else {
                0.1 - (beta(t) - beta(t - dt)) / dt
            };
            assert!((a.yaw_rate_radps - rate).abs() < 1e-12, "t {t}");
            n += 1;
        }
        assert_eq!(n, 200);
    }

    /// The crab given only where `reads_crab_at` asks for it (garbage elsewhere) gives the
    /// same samples, bit for bit, as the crab given at every step, with noise on, at a
    /// physics rate that is not a multiple of the output rate; under the output filter it
    /// asks at every step.
    #[test]
    fn the_crab_is_read_only_where_a_sample_needs_it() {
        let p = AttitudeParams::default();
        let beta = |t: f64| 0.02 * (0.5 * t).sin() + 0.01 * (3.1 * t).cos();
        for physics_hz in [170.0, 200.0, 1000.0 / 3.0, 1000.0] {
            let (mut every, mut lazy) = (
                AttitudeSensor::new(p.clone(), 4, 1.0).unwrap(),
                AttitudeSensor::new(p.clone(), 4, 1.0).unwrap(),
            );
            let dt = 1.0 / physics_hz;
            let steps = (20.0 * physics_hz) as u32;
            let (mut samples, mut skipped) = (0, 0);
            for k in 0..steps {
                let t = f64::from(k) / physics_hz;
                let step = if k == 0 { 0.0 } else { dt };
                let truth = |crab: f64| TrueMotion {
                    heading_rad: 1.0 + 0.1 * t,
                    yaw_rate_radps: 0.1,
                    roll_rad: 0.01,
                    pitch_rad: 0.0,
                    velocity_xy_mps: [0.0, 0.7],
                    unseen_crab_rad: crab,
                };
                let read = lazy.reads_crab_at(t, step);
                skipped += u32::from(!read);
                let a = every.step_motion(t, step, &truth(beta(t)));
                let b = lazy.step_motion(t, step, &truth(if read { beta(t) } else { 7.0 }));
                assert_eq!(a, b, "{physics_hz} Hz, step {k}");
                samples += u32::from(a.is_some());
            }
            // 20 s of 20 Hz samples; all but about two steps in each sample period skipped.
            assert!(
                samples == 400 && f64::from(skipped) > 0.6 * f64::from(steps),
                "{physics_hz} Hz: {samples} samples, {skipped} of {steps} steps skipped"
            );
        }
        let lagged = AttitudeSensor::new(
            AttitudeParams {
                filter_tau_s: 0.1,
                ..p
            },
            4,
            1.0,
        )
        .unwrap();
        assert!(lagged.reads_crab_at(0.5 + 1.0 / 170.0, 1.0 / 170.0));
    }

    #[test]
    fn noise_off_gives_exact_outputs() {
        let p = AttitudeParams {
            noise_enabled: false,
            heading_zero_rad: 0.5,
            ..AttitudeParams::default()
        };
        let mut s = AttitudeSensor::new(p, 1, 1.0).unwrap();
        let mut t = 0.0;
        let mut n = 0;
        for k in 0..400 {
            let dt = if k == 0 { 0.0 } else { 0.01 };
            t += dt;
            let psi = 1.0 + 0.2 * t;
            if let Some(a) = s.step(t, dt, psi, 0.2, 0.01, -0.02) {
                assert!((a.heading_rad - wrap_angle_rad(0.5 + 0.2 * t)).abs() < 1e-12);
                assert_eq!(a.yaw_rate_radps, 0.2);
                assert_eq!((a.roll_rad, a.pitch_rad), (0.01, -0.02));
                n += 1;
            }
        }
        assert_eq!(n, 80);
        assert_eq!(s.heading_error_rad(), 0.0);
    }

    #[test]
    fn heading_output_starts_at_heading_zero_and_wraps() {
        for zero in [0.0, 1.0, -3.0] {
            let p = AttitudeParams {
                heading_zero_rad: zero,
                ..AttitudeParams::default()
            };
            let mut s = AttitudeSensor::new(p, 2, 2.5).unwrap();
            let a = s.step(0.0, 0.0, 2.5, 0.0, 0.0, 0.0).unwrap();
            assert_eq!(a.heading_rad, zero);
        }
        let p = AttitudeParams {
            noise_enabled: false,
            heading_zero_rad: 3.0,
            ..AttitudeParams::default()
        };
        let mut s = AttitudeSensor::new(p, 2, 0.0).unwrap();
        s.step(0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let a = s.step(0.05, 0.05, 0.5, 0.0, 0.0, 0.0).unwrap();
        let expect = 3.5 - std::f64::consts::TAU;
        assert!((a.heading_rad - expect).abs() < 1e-12);
    }

    #[test]
    fn arw_alone_gives_variance_arw2_t() {
        let p = AttitudeParams {
            bias_sigma_dph: 0.0,
            turn_on_bias_dph: 0.0,
            ..AttitudeParams::default()
        };
        let arw = p.arw_deg_per_sqrt_h.to_radians() / SECONDS_PER_HOUR.sqrt();
        let expect = arw * arw * TEN_MIN_S;
        // Two physics steps: the variance must not depend on dt.
        for dt_s in [0.05, 0.2] {
            let steps = (TEN_MIN_S / dt_s).round() as u64;
            let n = 400u64;
            let mut sum2 = 0.0;
            for seed in 0..n {
                let mut s = AttitudeSensor::new(p.clone(), seed, 0.0).unwrap();
                for k in 1..=steps {
                    s.step(k as f64 * dt_s, dt_s, 0.0, 0.0, 0.0, 0.0);
                }
                sum2 += s.heading_error_rad().powi(2);
            }
            let var = sum2 / n as f64;
            // 400 seeds: the variance estimate scatters by √(2/400) = 7 %.
            assert!(
                (var / expect - 1.0).abs() < 0.2,
                "dt {dt_s}: {var} vs {expect}"
            );
        }
    }

    #[test]
    fn sample_count_does_not_depend_on_dt() {
        for hz in [100u32, 200, 400] {
            let dt = 1.0 / f64::from(hz);
            let mut s = AttitudeSensor::new(AttitudeParams::default(), 1, 0.0).unwrap();
            let count = (0..10 * hz)
                .filter(|&n| {
                    let step_dt = if n == 0 { 0.0 } else { dt };
                    s.step(f64::from(n) * dt, step_dt, 0.0, 0.0, 0.0, 0.0)
                        .is_some()
                })
                .count();
            // 20 Hz over [0, 10 s): t = 0, 0.05, …, 9.95.
            assert_eq!(count, 200, "dt = 1/{hz}");
        }
    }

    #[test]
    fn same_seed_identical_different_seed_differs() {
        let run = |seed: u64| -> Vec<AttitudeSample> {
            let mut s = AttitudeSensor::new(AttitudeParams::default(), seed, 0.0).unwrap();
            (0..200)
                .filter_map(|n| {
                    let dt = if n == 0 { 0.0 } else { 0.01 };
                    s.step(f64::from(n) * 0.01, dt, 0.0, 0.1, 0.0, 0.0)
                })
                .collect()
        };
        let (a, b, c) = (run(5), run(5), run(6));
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    #[test]
    fn yaw_rate_carries_the_gyro_bias() {
        // Rate noise off: the yaw-rate output is truth plus the bias the heading integrates.
        let p = AttitudeParams {
            rate_noise_dps: 0.0,
            ..AttitudeParams::default()
        };
        let mut s = AttitudeSensor::new(p, 3, 0.0).unwrap();
        s.step(0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let a = s.step(0.05, 0.05, 0.0, 0.3, 0.0, 0.0).unwrap();
        assert_eq!(a.yaw_rate_radps, 0.3 + s.gyro_bias_radps());
        assert!(s.gyro_bias_radps() != 0.0);
    }

    #[test]
    fn filter_lag_reaches_one_minus_exp_of_minus_t_over_tau() {
        let tau_s = 0.2;
        let p = AttitudeParams {
            noise_enabled: false,
            filter_tau_s: tau_s,
            ..AttitudeParams::default()
        };
        // dt does not matter: the discrete form is exact for a held input.
        for dt_s in [0.005_f64, 0.01] {
            let mut s = AttitudeSensor::new(p.clone(), 1, 0.0).unwrap();
            s.step(0.0, 0.0, 0.0, 0.0, 0.0, 0.0).unwrap();
            let steps = (2.0 / dt_s).round() as u32;
            let mut seen = 0;
            for k in 1..=steps {
                let t = f64::from(k) * dt_s;
                // Unit steps of roll, pitch and yaw rate at t = 0+.
                if let Some(a) = s.step(t, dt_s, 0.0, 1.0, 1.0, -1.0) {
                    let expect = 1.0 - (-t / tau_s).exp();
                    assert!((a.roll_rad - expect).abs() < 1e-12, "t {t}: {}", a.roll_rad);
                    assert!((a.pitch_rad + expect).abs() < 1e-12);
                    assert!((a.yaw_rate_radps - expect).abs() < 1e-12);
                    seen += 1;
                }
            }
            assert_eq!(seen, 40);
        }
    }

    #[test]
    fn filter_lag_follows_the_heading_across_the_wrap() {
        let p = AttitudeParams {
            noise_enabled: false,
            filter_tau_s: 0.1,
            ..AttitudeParams::default()
        };
        let mut s = AttitudeSensor::new(p, 1, 3.0).unwrap();
        let rate = 0.5;
        let mut last = None;
        for k in 0..400 {
            let dt = if k == 0 { 0.0 } else { 0.01 };
            let t = f64::from(k) * 0.01;
            // The true heading wraps from +π to −π at t ≈ 0.28 s.
            let psi = wrap_angle_rad(3.0 + rate * t);
            if let Some(a) = s.step(t, dt, psi, rate, 0.0, 0.0) {
                if let Some(prev) = last {
                    let step = wrap_angle_rad(a.heading_rad - prev);
                    assert!((0.0..=rate * 0.05 + 1e-12).contains(&step), "t {t}: {step}");
                }
                last = Some(a.heading_rad);
            }
        }
        // After 4 s (40 τ) it lags the ramp by its steady lag, with the input held at its
        // value at the step's end: `a ω dt / (1 − a)`, `a = e^{−dt/τ}` (≈ τω − ω dt / 2).
        let behind = wrap_angle_rad(rate * 3.95 - last.unwrap());
        let a = (-0.01_f64 / 0.1).exp();
        assert!(
            (behind - a * rate * 0.01 / (1.0 - a)).abs() < 1e-9,
            "{behind}"
        );
    }

    #[test]
    fn the_lag_off_gives_the_truth_and_draws_nothing() {
        // filter_tau_s = 0: no lag state; the samples equal those of the default sensor.
        let on = AttitudeParams {
            filter_tau_s: 0.0,
            ..AttitudeParams::default()
        };
        let mut a = AttitudeSensor::new(on, 9, 0.0).unwrap();
        let mut b = AttitudeSensor::new(AttitudeParams::default(), 9, 0.0).unwrap();
        assert!(a.lag.is_none());
        for n in 0..100 {
            let dt = if n == 0 { 0.0 } else { 0.01 };
            let t = f64::from(n) * 0.01;
            assert_eq!(
                a.step(t, dt, 0.1 * t, 0.1, 0.02, 0.01),
                b.step(t, dt, 0.1 * t, 0.1, 0.02, 0.01)
            );
        }
    }

    #[test]
    fn lateral_acceleration_tilts_the_levelled_roll_outward() {
        let g = vehicle_model::STANDARD_GRAVITY_MPS2;
        for gain in [0.0, 0.5, 1.0] {
            let p = AttitudeParams {
                noise_enabled: false,
                lateral_accel_roll_gain: gain,
                ..AttitudeParams::default()
            };
            let mut s = AttitudeSensor::new(p, 1, 0.0).unwrap();
            // 1.2 m/s along heading 0.3 rad (clockwise from +y), turning right at 0.2 rad/s,
            // on a 0.01 rad roll: a_y = 0.24 m/s², the roll read 0.01 − gain·atan(a_y / g).
            let truth = TrueMotion {
                heading_rad: 0.3,
                yaw_rate_radps: 0.2,
                roll_rad: 0.01,
                pitch_rad: 0.0,
                velocity_xy_mps: [1.2 * 0.3_f64.sin(), 1.2 * 0.3_f64.cos()],
                unseen_crab_rad: 0.0,
            };
            let a = s.step_motion(0.0, 0.0, &truth).unwrap();
            let expect = 0.01 - gain * (1.2 * 0.2 / g).atan();
            assert!((a.roll_rad - expect).abs() < 1e-15, "gain {gain}");
            if gain == 0.0 {
                assert_eq!(a.roll_rad, 0.01);
            }
        }
    }

    #[test]
    fn validate_names_the_field() {
        let bad = |p: AttitudeParams| p.validate().unwrap_err().field;
        assert_eq!(
            bad(AttitudeParams {
                bias_tau_s: 0.0,
                ..AttitudeParams::default()
            }),
            "attitude.bias_tau_s"
        );
        assert_eq!(
            bad(AttitudeParams {
                arw_deg_per_sqrt_h: -1.0,
                ..AttitudeParams::default()
            }),
            "attitude.arw_deg_per_sqrt_h"
        );
        assert!(AttitudeParams::default().validate().is_ok());
        assert!(AttitudeSensor::new(AttitudeParams::default(), 0, f64::NAN).is_err());
        let text = serde_json::to_string(&AttitudeParams::default()).unwrap();
        assert_eq!(
            serde_json::from_str::<AttitudeParams>(&text).unwrap(),
            AttitudeParams::default()
        );
        assert!(serde_json::from_str::<AttitudeParams>(r#"{"arw": 1.0}"#).is_err());
    }
}
