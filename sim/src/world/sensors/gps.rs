//! The RTK-GPS receiver: `$GPGGA` sentences as the paper's South S82E sends them, at 1 Hz on
//! a 19 200 baud serial line.
//!
//! # Error model
//! The measured antenna position is the true one plus, per axis of the field frame:
//! - white noise (`white_sigma_m`), independent from fix to fix;
//! - a bias that wanders slowly (first-order Gauss–Markov, `bias_sigma_m`, `bias_tau_s`):
//!   RTK errors are correlated over minutes (multipath, the base-line residuals), which is
//!   what makes a guidance line drift rather than jitter;
//! - during an RTK float period, a larger error of its own (Gauss–Markov, `float_sigma_m`,
//!   `float_tau_s`): float solutions are decimetres off and wander over tens of seconds.
//!
//! The vertical axis gets the same model with every standard deviation multiplied by
//! `vertical_factor` (receiver specs: 1.5 cm vertical against 1 cm horizontal).
//!
//! # What a fix is
//! Fix epochs are at `k / rate_hz`, the first at `t = 0`. [`GpsReceiver::step`] is called
//! every physics step with the true antenna position; on the first call at or after an epoch
//! (within a microsecond, see [`crate::world::sensors`]) it samples that position, stamps it with
//! the epoch time and returns a [`GpsFix`]. A physics step that divides the fix period
//! therefore samples the truth exactly at the epoch; a step that does not samples it up to
//! one step late. Over the half-open interval `[0, T)` a 1 Hz receiver gives exactly
//! `⌈T⌉` fixes (10 over 10 s) whatever the physics step.
//!
//! All random draws are made per fix, in epoch order, from their own streams
//! (`"gps.white"`, `"gps.bias"`, `"gps.float"`, `"gps.dropout"`), even for fixes whose
//! sentence is lost or carries no position: the noise of fix `k` depends only on the seed
//! and the epochs made before it, not on the windows or the dropout probability. Validation
//! keeps `rate_hz` at or below the physics rate, so in a run every epoch is made and the
//! noise of fix `k` depends on the seed and `k` alone.
//!
//! A call that jumps over epochs (a caller stepping coarser than the fix period) makes only
//! the last one, in constant time: the bias and float processes advance over the whole gap
//! in one exact Gauss–Markov step, so that fix has the right statistics, but its draws are
//! not those a receiver stepped at every epoch would have made.

use super::gga::{self, ClockTime, GgaDecimals, GgaEpoch, Solution};
use super::vtg::{self, VtgEpoch};
use super::{normal, EpochClock, GaussMarkov};
use crate::world::rng::{self, Stream};
use controller::geodesy::FieldFrame;
use controller::nmea::FixQuality;
use nalgebra::Vector3;
use rand::Rng;
use scenarios::sensors::{talker_bytes, GpsParams, ParamError, TimeWindow};

/// Bits on the wire per byte: 8 data bits, a start and a stop bit (8N1).
const BITS_PER_BYTE: f64 = 10.0;
/// The line ending sent after every sentence; its bytes take time on the wire too.
const LINE_ENDING_BYTES: usize = 2;

/// One fix epoch of the receiver: the sentence and what went into it.
#[derive(Debug, Clone, PartialEq)]
pub struct GpsFix {
    /// Time of validity of the fix (its epoch), seconds of simulation time.
    pub t_fix_s: f64,
    /// When the last byte (the line ending) has arrived at the controller, seconds:
    /// `t_fix_s + latency_s + (sentence bytes + CR LF) × 10 bits / baud`. The controller is
    /// handed the sentence at this time, as the machine's serial port would.
    pub arrival_s: f64,
    /// The line as sent, without CR LF.
    pub sentence: Vec<u8>,
    /// The noisy antenna position that was printed in the sentence (before the sentence's
    /// rounding), field frame, metres; `None` when the sentence carries no position.
    pub measured_field_m: Option<Vector3<f64>>,
    /// The true antenna position the fix was made from, field frame, metres (for the log and
    /// the metrics: the controller never sees it).
    pub true_field_m: Vector3<f64>,
    /// The quality written in the sentence.
    pub quality: FixQuality,
    /// `false` when the sentence was lost on the way: the caller must not hand it to the
    /// controller. It is returned anyway so the log can record the loss.
    pub delivered: bool,
    /// With `vtg` set: the epoch's `VTG` line (without CR LF) and when its last byte
    /// arrives, seconds. It follows the `GGA` on the line, so it arrives after it by its
    /// own bytes' time, and it is lost with it.
    pub vtg: Option<(f64, Vec<u8>)>,
}

/// The simulated RTK-GPS receiver. Build it with [`GpsReceiver::new`], call
/// [`GpsReceiver::step`] every physics step.
#[derive(Debug, Clone)]
pub struct GpsReceiver {
    params: GpsParams,
    frame: FieldFrame,
    decimals: GgaDecimals,
    talker: [u8; 2],
    clock: EpochClock,
    white_rng: Stream,
    bias_rng: Stream,
    float_rng: Stream,
    dropout_rng: Stream,
    /// The slowly wandering RTK bias per field axis (x, y, z).
    bias: [GaussMarkov; 3],
    /// The RTK float error per field axis (x, y, z), running all the time so that a float
    /// window starts with an error drawn from its stationary distribution.
    float_error: [GaussMarkov; 3],
    /// The epoch of the last fix made, which the error processes stand at.
    last_k: Option<u64>,
    /// The velocity's white noise (`"gps.velocity"`), drawn only when `vtg` is set.
    velocity_rng: Stream,
    /// With `vtg` set, the last call's time and true antenna position: the velocity a
    /// `VTG` reports is the antenna's over the last physics step, as the receiver's
    /// Doppler sees the antenna move (its sway on the mast included).
    last_truth: Option<(f64, Vector3<f64>)>,
}

impl GpsReceiver {
    /// A receiver reporting in the geodetic coordinates of `frame`, its noise drawn from the
    /// streams of `seed`.
    ///
    /// # Errors
    /// The [`ParamError`] of [`GpsParams::validate`].
    pub fn new(params: GpsParams, frame: FieldFrame, seed: u64) -> Result<Self, ParamError> {
        params.validate()?;
        let talker = talker_bytes(&params.talker).unwrap_or(*b"GP");
        let mut bias_rng = rng::stream(seed, "gps.bias");
        let mut float_rng = rng::stream(seed, "gps.float");
        let vf = params.vertical_factor;
        let (bs, bt) = (params.bias_sigma_m, params.bias_tau_s);
        let (fs, ft) = (params.float_sigma_m, params.float_tau_s);
        let bias = [
            GaussMarkov::new(bs, bt, &mut bias_rng),
            GaussMarkov::new(bs, bt, &mut bias_rng),
            GaussMarkov::new(bs * vf, bt, &mut bias_rng),
        ];
        let float_error = [
            GaussMarkov::new(fs, ft, &mut float_rng),
            GaussMarkov::new(fs, ft, &mut float_rng),
            GaussMarkov::new(fs * vf, ft, &mut float_rng),
        ];
        Ok(GpsReceiver {
            decimals: GgaDecimals {
                minutes: params.decimals_minutes,
                seconds: params.decimals_seconds,
            },
            talker,
            clock: EpochClock::new(params.rate_hz),
            white_rng: rng::stream(seed, "gps.white"),
            bias_rng,
            float_rng,
            dropout_rng: rng::stream(seed, "gps.dropout"),
            bias,
            float_error,
            last_k: None,
            velocity_rng: rng::stream(seed, "gps.velocity"),
            last_truth: None,
            params,
            frame,
        })
    }

    /// The parameters the receiver was built with.
    pub fn params(&self) -> &GpsParams {
        &self.params
    }

    /// Called every physics step with the time and the true antenna position (field frame,
    /// metres); returns the fix of the epoch reached at this step, if any.
    ///
    /// If a step jumps over several epochs (a step longer than the fix period), only the
    /// latest epoch's fix is made and returned, in constant time (see the module's
    /// documentation): work follows the fixes delivered, not the epochs passed.
    pub fn step(&mut self, t_s: f64, antenna_true_field_m: Vector3<f64>) -> Option<GpsFix> {
        let due = self.clock.due(t_s);
        let before = if self.params.vtg {
            self.last_truth.replace((t_s, antenna_true_field_m))
        } else {
            None
        };
        let k = due.end.checked_sub(1).filter(|_| !due.is_empty())?;
        let mut fix = self.fix(k, antenna_true_field_m);
        if self.params.vtg {
            let velocity = match before {
                Some((t0, p0)) if t_s > t0 => (antenna_true_field_m - p0) / (t_s - t0),
                _ => Vector3::zeros(),
            };
            fix.vtg = Some(self.vtg_line(&fix, velocity));
        }
        Some(fix)
    }

    /// The `VTG` of `fix`: the antenna's true horizontal velocity plus white noise, as a
    /// course from true north and a speed, sent after the `GGA`.
    fn vtg_line(&mut self, fix: &GpsFix, velocity_field_mps: Vector3<f64>) -> (f64, Vec<u8>) {
        let p = &self.params;
        let sigma = if p.noise_enabled {
            p.velocity_sigma_mps
        } else {
            0.0
        };
        let vx = velocity_field_mps.x + sigma * normal(&mut self.velocity_rng);
        let vy = velocity_field_mps.y + sigma * normal(&mut self.velocity_rng);
        // A field heading is clockwise from +y; the frame turns it to an azimuth.
        let course_rad = self.frame.azimuth_from_field_heading(vx.atan2(vy));
        let line = vtg::sentence(&VtgEpoch {
            talker: self.talker,
            quality: fix.quality,
            course_rad,
            speed_mps: vx.hypot(vy),
        });
        let transmission_s =
            (line.len() + LINE_ENDING_BYTES) as f64 * BITS_PER_BYTE / f64::from(p.baud);
        (fix.arrival_s + transmission_s, line)
    }

    /// Advances the error processes to epoch `k` and makes its fix.
    fn fix(&mut self, k: u64, truth_m: Vector3<f64>) -> GpsFix {
        let t_fix_s = self.clock.epoch_s(k);
        // The processes start at their initial (stationary) values at epoch 0 and move on
        // by the epochs since the last fix in one step: one fix period for consecutive
        // fixes (the exact form keeps the bits of stepping period by period).
        let epochs = k - self.last_k.unwrap_or(0);
        self.last_k = Some(k);
        if epochs > 0 {
            let gap_s = epochs as f64 / self.params.rate_hz;
            for b in &mut self.bias {
                b.advance(gap_s, &mut self.bias_rng);
            }
            for f in &mut self.float_error {
                f.advance(gap_s, &mut self.float_rng);
            }
        }
        let p = &self.params;
        let white = Vector3::new(
            p.white_sigma_m * normal(&mut self.white_rng),
            p.white_sigma_m * normal(&mut self.white_rng),
            p.white_sigma_m * p.vertical_factor * normal(&mut self.white_rng),
        );
        let lost = self.dropout_rng.random::<f64>() < p.dropout_prob;

        let in_window = |w: &[TimeWindow]| w.iter().any(|w| w.contains(t_fix_s));
        let quality = if in_window(&p.no_fix_periods) {
            FixQuality::Invalid
        } else if in_window(&p.float_periods) {
            FixQuality::RtkFloat
        } else {
            FixQuality::RtkFixed
        };

        let mut error = Vector3::zeros();
        if p.noise_enabled {
            error += white + Vector3::from_fn(|i, _| self.bias[i].value());
            if quality == FixQuality::RtkFloat {
                error += Vector3::from_fn(|i, _| self.float_error[i].value());
            }
        }
        let measured_field_m = (quality != FixQuality::Invalid).then(|| truth_m + error);

        let solution = measured_field_m.map(|m| {
            let llh = self.frame.llh_from_field(&m);
            Solution {
                lat_deg: llh.lat_deg(),
                lon_deg: llh.lon_deg(),
                hdop: p.hdop,
                // Ellipsoidal height as altitude with a zero geoid separation: the
                // controller's field frame works in ellipsoidal heights.
                altitude_m: llh.height_m,
                geoid_separation_m: 0.0,
                age_of_corrections_s: p.age_of_corrections_s,
                station_id: p.station_id,
            }
        });
        let epoch = GgaEpoch {
            talker: self.talker,
            time: ClockTime::of_day(p.utc_start_s + t_fix_s),
            quality,
            // What receivers send without a solution: the time, quality 0, no satellites
            // used, every other field empty.
            satellites: if solution.is_some() { p.satellites } else { 0 },
            solution,
        };
        let sentence = gga::sentence(&epoch, self.decimals);
        let wire_bytes = sentence.len() + LINE_ENDING_BYTES;
        let transmission_s = wire_bytes as f64 * BITS_PER_BYTE / f64::from(p.baud);
        GpsFix {
            t_fix_s,
            arrival_s: t_fix_s + p.latency_s + transmission_s,
            sentence,
            measured_field_m,
            true_field_m: truth_m,
            quality,
            delivered: !(p.noise_enabled && lost),
            vtg: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use controller::config::FieldConfig;
    use controller::geodesy::Llh;
    use controller::nmea::{parse, Gga, Sentence};

    fn frame() -> FieldFrame {
        let f = FieldConfig::default();
        FieldFrame::from_corners(f.sw.to_llh(), f.se.to_llh(), f.nw.to_llh()).unwrap()
    }

    fn truth() -> Vector3<f64> {
        Vector3::new(12.3, 45.6, 2.5)
    }

    /// Every fix of `n` epochs, stepping exactly at the epochs.
    fn run(params: GpsParams, seed: u64, n: u64) -> Vec<GpsFix> {
        let period = 1.0 / params.rate_hz;
        let mut rx = GpsReceiver::new(params, frame(), seed).unwrap();
        (0..n)
            .map(|k| rx.step(k as f64 * period, truth()).unwrap())
            .collect()
    }

    fn parse_gga(line: &[u8]) -> Gga {
        match parse(line).unwrap() {
            Sentence::Gga(g) => g,
            other => panic!("not GGA: {other:?}"),
        }
    }

    #[test]
    fn sentence_parses_back_to_the_measured_position() {
        let fr = frame();
        for fix in run(GpsParams::default(), 1, 50) {
            let g = parse_gga(&fix.sentence);
            assert_eq!(g.quality, FixQuality::RtkFixed);
            assert_eq!(&g.talker, b"GP");
            let back = fr.field_from_llh(&Llh::from_deg(
                g.lat_deg.unwrap(),
                g.lon_deg.unwrap(),
                g.altitude_m.unwrap(),
            ));
            let m = fix.measured_field_m.unwrap();
            // 7 decimals of minutes: half a unit is 0.09 mm of latitude.
            assert!((back - m).xy().norm() < 2e-4, "{}", (back - m).xy().norm());
            // Altitude printed in millimetres.
            assert!((back.z - m.z).abs() < 6e-4);
            // The time field is the UTC of the epoch.
            let sod = g.time_utc.unwrap().seconds_of_day();
            assert!((sod - (3.0 * 3600.0 + fix.t_fix_s)).abs() < 0.006);
        }
    }

    #[test]
    fn noise_off_gives_the_truth() {
        let p = GpsParams {
            noise_enabled: false,
            float_periods: vec![TimeWindow {
                start_s: 2.0,
                end_s: 4.0,
            }],
            dropout_prob: 0.5,
            ..GpsParams::default()
        };
        let fr = frame();
        for fix in run(p, 9, 10) {
            assert!(fix.delivered);
            assert_eq!(fix.measured_field_m, Some(truth()));
            let g = parse_gga(&fix.sentence);
            let back = fr.field_from_llh(&Llh::from_deg(
                g.lat_deg.unwrap(),
                g.lon_deg.unwrap(),
                g.altitude_m.unwrap(),
            ));
            assert!((back - truth()).norm() < 1e-3);
        }
    }

    /// The fixes of a receiver stepped at 200 Hz along a straight track at `speed_mps` and
    /// field heading `heading_rad` (clockwise from +y), the antenna 2.5 m up.
    fn moving(params: GpsParams, seed: u64, heading_rad: f64, speed_mps: f64) -> Vec<GpsFix> {
        let mut rx = GpsReceiver::new(params, frame(), seed).unwrap();
        let v = Vector3::new(heading_rad.sin(), heading_rad.cos(), 0.0) * speed_mps;
        (0..2_000)
            .filter_map(|k| {
                let t = f64::from(k) * 0.005;
                rx.step(t, truth() + v * t)
            })
            .collect()
    }

    fn parse_vtg(line: &[u8]) -> controller::nmea::Vtg {
        match parse(line).unwrap() {
            Sentence::Vtg(v) => v,
            other => panic!("not VTG: {other:?}"),
        }
    }

    #[test]
    fn without_vtg_set_no_vtg_is_made() {
        assert!(moving(GpsParams::default(), 1, 0.3, 0.7)
            .iter()
            .all(|f| f.vtg.is_none()));
    }

    #[test]
    fn a_vtg_reports_the_antennas_course_and_speed_after_the_gga() {
        let fr = frame();
        let exact = GpsParams {
            vtg: true,
            noise_enabled: false,
            ..GpsParams::default()
        };
        for (heading_rad, v) in [(0.3, 0.7), (-2.0, 0.3), (std::f64::consts::PI, 1.2)] {
            let fixes = moving(exact.clone(), 4, heading_rad, v);
            assert_eq!(fixes.len(), 10);
            // The first fix has no step before it to take a velocity from.
            for f in &fixes[1..] {
                let (arrival_s, line) = f.vtg.as_ref().unwrap();
                let g = parse_vtg(line);
                assert!((g.speed_mps().unwrap() - v).abs() < 1e-3, "{g:?}");
                let course = fr.field_heading_from_azimuth(g.course_true_deg.unwrap().to_radians());
                let diff = wrap(course - heading_rad);
                assert!(diff.abs() < 1e-4, "course {course} against {heading_rad}");
                assert_eq!(g.mode, Some('D'));
                let wire_s = (line.len() + 2) as f64 * 10.0 / 19_200.0;
                assert!((arrival_s - f.arrival_s - wire_s).abs() < 1e-12);
            }
        }
        // With noise, the speed scatters by about velocity_sigma_mps.
        let noisy = GpsParams {
            vtg: true,
            velocity_sigma_mps: 0.05,
            ..GpsParams::default()
        };
        let errors: Vec<f64> = (0..40)
            .flat_map(|seed| moving(noisy.clone(), seed, 0.3, 0.7).into_iter().skip(1))
            .map(|f| parse_vtg(&f.vtg.unwrap().1).speed_mps().unwrap() - 0.7)
            .collect();
        let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
        assert!((0.035..0.065).contains(&rms), "speed error RMS {rms}");
    }

    fn wrap(a: f64) -> f64 {
        use std::f64::consts::{PI, TAU};
        (a + PI).rem_euclid(TAU) - PI
    }

    #[test]
    fn arrival_is_the_serial_transmission_delay() {
        for fix in run(GpsParams::default(), 2, 5) {
            let bytes = fix.sentence.len() + 2;
            let expect_s = bytes as f64 * 10.0 / 19_200.0;
            assert!((fix.arrival_s - fix.t_fix_s - expect_s).abs() < 1e-12);
            // An RTK GGA line of this format is 82–90 bytes: about 45 ms at 19 200 baud.
            assert!((0.040..0.050).contains(&(fix.arrival_s - fix.t_fix_s)));
            assert!(!fix.sentence.ends_with(b"\n") && !fix.sentence.ends_with(b"\r"));
        }
    }

    #[test]
    fn error_statistics_match_the_model() {
        let p = GpsParams::default();
        let expect = (p.white_sigma_m.powi(2) + p.bias_sigma_m.powi(2)).sqrt();
        // 10 receivers × 2000 fixes: the bias decorrelates only every ~2τ = 240 s, so one
        // receiver's 2000 fixes hold just ~8 independent bias values.
        let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0);
        for seed in 0..10 {
            for fix in run(p.clone(), seed, 2000) {
                let e = fix.measured_field_m.unwrap() - fix.true_field_m;
                sx += e.x * e.x;
                sy += e.y * e.y;
                n += 1.0;
            }
        }
        let (std_x, std_y) = ((sx / n).sqrt(), (sy / n).sqrt());
        assert!((std_x / expect - 1.0).abs() < 0.15, "x {std_x} vs {expect}");
        assert!((std_y / expect - 1.0).abs() < 0.15, "y {std_y} vs {expect}");
    }

    #[test]
    fn bias_lag1_autocorrelation_is_exp_minus_period_over_tau() {
        // White noise off: the error is the bias alone.
        let p = GpsParams {
            white_sigma_m: 0.0,
            ..GpsParams::default()
        };
        let expect = (-1.0 / p.bias_tau_s).exp();
        let e: Vec<f64> = run(p, 4, 2000)
            .iter()
            .map(|f| (f.measured_field_m.unwrap() - f.true_field_m).x)
            .collect();
        let mean = e.iter().sum::<f64>() / e.len() as f64;
        let c0: f64 = e.iter().map(|v| (v - mean).powi(2)).sum();
        let c1: f64 = e.windows(2).map(|w| (w[0] - mean) * (w[1] - mean)).sum();
        let rho = c1 / c0;
        // The lag-1 estimate of an AR(1) this close to 1 from 2000 samples is about
        // 0.003 low and scatters by about 0.003.
        assert!((rho - expect).abs() < 0.01, "rho {rho} vs {expect}");
    }

    #[test]
    fn float_periods_give_quality_5_and_larger_errors() {
        let p = GpsParams {
            float_periods: vec![TimeWindow {
                start_s: 100.0,
                end_s: 400.0,
            }],
            ..GpsParams::default()
        };
        let fixes = run(p, 5, 500);
        let (mut fixed2, mut nf, mut float2, mut nfl) = (0.0, 0.0, 0.0, 0.0);
        for f in &fixes {
            let g = parse_gga(&f.sentence);
            assert_eq!(g.quality, f.quality);
            let e2 = (f.measured_field_m.unwrap() - f.true_field_m)
                .xy()
                .norm_squared();
            if (100.0..400.0).contains(&f.t_fix_s) {
                assert_eq!(f.quality, FixQuality::RtkFloat);
                float2 += e2;
                nfl += 1.0;
            } else {
                assert_eq!(f.quality, FixQuality::RtkFixed);
                fixed2 += e2;
                nf += 1.0;
            }
        }
        let (rms_fixed, rms_float) = ((fixed2 / nf).sqrt(), (float2 / nfl).sqrt());
        assert!(rms_fixed < 0.05, "fixed {rms_fixed}");
        assert!(rms_float > 0.1, "float {rms_float}");
    }

    #[test]
    fn no_fix_periods_give_quality_0_and_empty_position() {
        let p = GpsParams {
            no_fix_periods: vec![TimeWindow {
                start_s: 3.0,
                end_s: 6.0,
            }],
            // No fix wins over float.
            float_periods: vec![TimeWindow {
                start_s: 0.0,
                end_s: 5.0,
            }],
            ..GpsParams::default()
        };
        for f in run(p, 6, 10) {
            let g = parse_gga(&f.sentence);
            if (3.0..6.0).contains(&f.t_fix_s) {
                assert_eq!(f.quality, FixQuality::Invalid);
                assert_eq!(g.quality, FixQuality::Invalid);
                assert!(f.measured_field_m.is_none());
                assert!(g.lat_deg.is_none() && g.lon_deg.is_none() && g.altitude_m.is_none());
                assert!(g.time_utc.is_some());
            } else {
                assert!(f.measured_field_m.is_some());
                assert!(g.lat_deg.is_some());
            }
        }
    }

    #[test]
    fn dropout_loses_about_the_given_fraction() {
        let p = GpsParams {
            dropout_prob: 0.2,
            ..GpsParams::default()
        };
        let fixes = run(p, 7, 2000);
        let lost = fixes.iter().filter(|f| !f.delivered).count() as f64 / 2000.0;
        // Binomial scatter is 0.9 %.
        assert!((lost - 0.2).abs() < 0.03, "lost {lost}");
        // A lost sentence is still a complete, valid line for the log.
        assert!(fixes.iter().all(|f| parse(&f.sentence).is_ok()));
    }

    #[test]
    fn same_seed_same_bytes_different_seed_different_bytes() {
        let p = GpsParams {
            dropout_prob: 0.3,
            ..GpsParams::default()
        };
        let a = run(p.clone(), 11, 30);
        let b = run(p.clone(), 11, 30);
        let c = run(p, 12, 30);
        assert_eq!(a, b);
        let bytes = |v: &[GpsFix]| v.iter().map(|f| f.sentence.clone()).collect::<Vec<_>>();
        assert_ne!(bytes(&a), bytes(&c));
    }

    #[test]
    fn fix_count_and_noise_do_not_depend_on_the_physics_step() {
        // Fixes at t = 0, 1, …, 9 over [0, 10): exactly 10, for every step that divides 1 s.
        let mut reference: Option<Vec<Vec<u8>>> = None;
        for hz in [100u32, 200, 400] {
            let mut rx = GpsReceiver::new(GpsParams::default(), frame(), 3).unwrap();
            let dt = 1.0 / f64::from(hz);
            let mut sentences = Vec::new();
            let mut times = Vec::new();
            for n in 0..10 * hz {
                // Accumulated time, as a simulator's clock would: rounding must not matter.
                let t = f64::from(n) * dt;
                if let Some(f) = rx.step(t, truth()) {
                    times.push(f.t_fix_s);
                    sentences.push(f.sentence);
                }
            }
            assert_eq!(sentences.len(), 10, "dt = 1/{hz}");
            assert_eq!(times, (0..10).map(f64::from).collect::<Vec<_>>());
            match &reference {
                None => reference = Some(sentences),
                Some(r) => assert_eq!(r, &sentences, "dt = 1/{hz}"),
            }
        }
    }

    #[test]
    fn a_jump_makes_only_the_last_epochs_fix() {
        let mut a = GpsReceiver::new(GpsParams::default(), frame(), 8).unwrap();
        let mut b = a.clone();
        let every: Vec<_> = (0..6).map(|k| a.step(f64::from(k), truth())).collect();
        assert!(b.step(0.0, truth()).is_some());
        let jumped = b.step(5.0, truth()).unwrap();
        let stepped = every[5].as_ref().unwrap();
        assert_eq!(jumped.t_fix_s, 5.0);
        assert_eq!(jumped.quality, stepped.quality);
        // The bias moved over 4 s in one step (not four): another draw, the same law.
        let error = |f: &GpsFix| (f.measured_field_m.unwrap() - f.true_field_m).xy().norm();
        assert!(error(&jumped) < 0.1 && error(stepped) < 0.1);
        // After the jump it runs on epoch by epoch.
        assert_eq!(b.step(6.0, truth()).unwrap().t_fix_s, 6.0);
    }

    /// A receiver at a gigahertz stepped once after 1000 s: 10¹² epochs passed, one fix
    /// made, at once. Making every epoch's fix (the hang of issue 14) would not return
    /// within the limit.
    #[test]
    fn a_gigahertz_receiver_jumping_1000_s_makes_one_fix_at_once() {
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let p = GpsParams {
                rate_hz: 1e9,
                ..GpsParams::default()
            };
            let mut rx_ = GpsReceiver::new(p, frame(), 3).unwrap();
            let first = rx_.step(0.0, truth()).map(|f| f.t_fix_s);
            let jumped = rx_.step(1000.0, truth());
            let _ = tx.send((first, jumped));
        });
        let (first, jumped) = rx
            .recv_timeout(std::time::Duration::from_secs(10))
            .expect("one fix, at once");
        // The last epoch within the microsecond tolerance of t = 0.
        assert_eq!(first, Some(1e-6));
        let fix = jumped.unwrap();
        assert!((fix.t_fix_s - 1000.0).abs() < 1e-5, "{}", fix.t_fix_s);
        let e = (fix.measured_field_m.unwrap() - fix.true_field_m)
            .xy()
            .norm();
        assert!(e.is_finite() && e < 0.2, "{e}");
    }

    #[test]
    fn validate_names_the_field() {
        // One line per case: the edit of the defaults, the field the error names.
        type Edit = fn(&mut GpsParams);
        let cases: [(Edit, &str); 4] = [
            (|p| p.rate_hz = 0.0, "gps.rate_hz"),
            (|p| p.talker = "PX".into(), "gps.talker"),
            (
                |p| {
                    p.float_periods = vec![TimeWindow {
                        start_s: 5.0,
                        end_s: 5.0,
                    }]
                },
                "gps.float_periods[0].end_s",
            ),
            (|p| p.dropout_prob = f64::NAN, "gps.dropout_prob"),
        ];
        for (edit, field) in cases {
            let mut p = GpsParams::default();
            edit(&mut p);
            assert_eq!(p.validate().unwrap_err().field, field);
        }
        assert!(GpsParams::default().validate().is_ok());
        assert!(GpsReceiver::new(
            GpsParams {
                baud: 0,
                ..GpsParams::default()
            },
            frame(),
            0
        )
        .is_err());
    }

    #[test]
    fn params_round_trip_through_json_and_refuse_unknown_fields() {
        let p = GpsParams {
            float_periods: vec![TimeWindow {
                start_s: 1.0,
                end_s: 2.0,
            }],
            ..GpsParams::default()
        };
        let text = serde_json::to_string(&p).unwrap();
        assert_eq!(serde_json::from_str::<GpsParams>(&text).unwrap(), p);
        let partial: GpsParams = serde_json::from_str(r#"{"rate_hz": 5.0}"#).unwrap();
        assert_eq!(partial.baud, 19_200);
        assert!(serde_json::from_str::<GpsParams>(r#"{"rate": 5.0}"#).is_err());
    }

    #[test]
    fn utc_wraps_at_midnight() {
        let t = ClockTime::of_day(86_399.5 + 1.0);
        assert_eq!((t.hour, t.minute), (0, 0));
        assert!((t.second - 0.5).abs() < 1e-9);
        let t = ClockTime::of_day(3.0 * 3600.0 + 61.25);
        assert_eq!((t.hour, t.minute), (3, 1));
        assert!((t.second - 1.25).abs() < 1e-9);
    }
}
