//! Sensor parameters of a scenario: the RTK-GPS receiver and the attitude sensor.
//!
//! Plain serde data with their sources in their docs; the sensor models themselves live in
//! the simulator (`sim::sensors`). Each `validate()` names the offending field and value.

use controller::nmea::GgaFormat;
use serde::{Deserialize, Serialize};

/// Seconds in a day (the GGA time of day wraps).
const SECONDS_PER_DAY: f64 = 86_400.0;

/// A sensor parameter that is out of range: which field, its value and why it is refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid sensor parameter: {field} = {value}: {reason}")]
pub struct ParamError {
    /// Path of the field, for example `gps.float_periods[1].end_s`.
    pub field: String,
    /// The refused value, as text.
    pub value: String,
    /// What the value must be.
    pub reason: String,
}

/// Builds [`ParamError`]s with the sensor's name in front of the field, so a scenario author
/// sees `gps.rate_hz` rather than a bare `rate_hz`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Checker {
    /// `"gps"` or `"attitude"`.
    pub(crate) prefix: &'static str,
}

impl Checker {
    /// The error for `field` holding `value`.
    pub(crate) fn err(
        self,
        field: &str,
        value: impl std::fmt::Display,
        reason: &str,
    ) -> ParamError {
        ParamError {
            field: format!("{}.{}", self.prefix, field),
            value: value.to_string(),
            reason: reason.to_owned(),
        }
    }

    /// `value` must be finite and `≥ 0` (a standard deviation, a delay).
    pub(crate) fn non_negative(self, field: &str, value: f64) -> Result<(), ParamError> {
        if value.is_finite() && value >= 0.0 {
            Ok(())
        } else {
            Err(self.err(field, value, "must be finite and >= 0"))
        }
    }

    /// `value` must be finite and `> 0` (a rate, a correlation time).
    pub(crate) fn positive(self, field: &str, value: f64) -> Result<(), ParamError> {
        if value.is_finite() && value > 0.0 {
            Ok(())
        } else {
            Err(self.err(field, value, "must be finite and > 0"))
        }
    }

    /// `value` must be finite and in `[0, max]` (a delay or time constant with a bounded
    /// buffer or a sane range).
    pub(crate) fn at_most(self, field: &str, value: f64, max: f64) -> Result<(), ParamError> {
        if (0.0..=max).contains(&value) {
            Ok(())
        } else {
            Err(self.err(field, value, &format!("must be in [0, {max}]")))
        }
    }
}

/// A time interval `[start_s, end_s)` of simulation time, seconds.
///
/// Used for the scheduled receiver events of a scenario (RTK float, no fix): a fix whose
/// epoch lies in the interval is affected.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[derive(schemars::JsonSchema)]
pub struct TimeWindow {
    /// First affected time, seconds (inclusive).
    pub start_s: f64,
    /// End of the window, seconds (exclusive); may be `+∞` in code (JSON has no infinity).
    pub end_s: f64,
}

impl TimeWindow {
    /// Whether `t_s` lies in `[start_s, end_s)`.
    pub fn contains(&self, t_s: f64) -> bool {
        t_s >= self.start_s && t_s < self.end_s
    }
}

/// The receiver's parameters, with their sources.
///
/// Defaults: a South S82E-like RTK receiver in fixed mode, as in the paper, with no float
/// periods, no outages and no lost sentences; the noise figures make the per-axis horizontal
/// standard deviation `√(0.01² + 0.01²) ≈ 1.4 cm`, the 1.43 cm Carballido et al. (2014)
/// measured in the field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[derive(schemars::JsonSchema)]
pub struct GpsParams {
    /// Fix rate, Hz. Paper: 1 Hz.
    pub rate_hz: f64,
    /// White noise per horizontal axis, metres (1σ). Receiver specs give 1 cm + 1 ppm for
    /// RTK fixed; the white and bias parts share that, see [`GpsParams`].
    pub white_sigma_m: f64,
    /// Stationary standard deviation of the slowly wandering bias per horizontal axis,
    /// metres. About 1 cm, so white and bias together match the measured 1.43 cm.
    pub bias_sigma_m: f64,
    /// Correlation time of that bias, seconds. 120 s is an assumption (RTK multipath
    /// decorrelates over minutes); increase it for a slower drift of the guidance line.
    pub bias_tau_s: f64,
    /// Vertical standard deviations as a multiple of the horizontal ones. 1.5: receiver
    /// specs give 1.5 cm + 1 ppm vertical against 1 cm + 1 ppm horizontal.
    pub vertical_factor: f64,
    /// Windows of RTK float (GGA quality 5): the extra float error is added.
    pub float_periods: Vec<TimeWindow>,
    /// Standard deviation of the extra float error per horizontal axis, metres. Float is
    /// 0.2–1 m (receiver specs); 0.3 m, the controller's default belief.
    pub float_sigma_m: f64,
    /// Correlation time of the float error, seconds. 30 s is an assumption.
    pub float_tau_s: f64,
    /// Windows with no fix: the receiver still sends GGA, with quality 0 and empty position
    /// fields, as receivers do when they lose the solution.
    pub no_fix_periods: Vec<TimeWindow>,
    /// Probability that a sentence is lost entirely (a corrupted or missed serial frame),
    /// `0..=1`. The fix is still returned, with `delivered = false`, so the log can show it.
    pub dropout_prob: f64,
    /// Serial rate, bits per second. Paper: 19 200 baud. Sets the transmission delay.
    pub baud: u32,
    /// Receiver processing delay before the first byte is sent, seconds. 0 by default: the
    /// paper gives none (Nagasaka et al. 2004 report about 70 ms of total GPS latency).
    pub latency_s: f64,
    /// Decimals of the minutes of latitude and longitude. 7 (`ddmm.mmmmmmm`, 0.2 mm), as RTK
    /// receivers print; fewer decimals quantise the position.
    pub decimals_minutes: usize,
    /// Decimals of the seconds of the time field (`hhmmss.ss` → 2).
    pub decimals_seconds: usize,
    /// Talker id: two uppercase letters, not starting with `P`. Paper: `GP` (`$GPGGA`).
    pub talker: String,
    /// Number of satellites reported in a fix. 12: a typical open-sky count (assumption).
    pub satellites: u8,
    /// HDOP reported in a fix. 0.8: a typical open-sky value (assumption).
    pub hdop: f64,
    /// Age of the RTK corrections reported, seconds. 1.0: a base station sending at 1 Hz.
    pub age_of_corrections_s: f64,
    /// Reference station id reported, if any. None by default (an empty field).
    pub station_id: Option<u16>,
    /// UTC seconds of day at simulation `t = 0`; the GGA time is this plus the fix time,
    /// wrapped at midnight. 3 h = 12:00 in Korea (UTC+9), a working morning (assumption).
    pub utc_start_s: f64,
    /// `false` turns every random effect off: positions are exact (no white, bias or float
    /// error) and no sentence is dropped at random. The scheduled float and no-fix windows
    /// still set the quality, as they are scenario events, not noise.
    pub noise_enabled: bool,
    /// Send a `VTG` (course and speed over ground) after each `GGA`, as receivers set up
    /// for AgOpenGPS do. `false` by default: the paper's receiver sent `$GPGGA` alone. The
    /// `VTG` takes its own time on the serial line after the `GGA`'s, so the `GGA`
    /// arrives when it did without it.
    pub vtg: bool,
    /// White noise of the velocity a `VTG` reports, per horizontal axis, m/s (1σ).
    /// 0.02 m/s is an assumption: between the 0.007 m/s survey receivers quote and the
    /// 0.05 m/s of a low-cost RTK module (datasheet figures not read here).
    pub velocity_sigma_mps: f64,
}

impl Default for GpsParams {
    fn default() -> Self {
        GpsParams {
            rate_hz: 1.0,
            white_sigma_m: 0.01,
            bias_sigma_m: 0.01,
            bias_tau_s: 120.0,
            vertical_factor: 1.5,
            float_periods: Vec::new(),
            float_sigma_m: 0.3,
            float_tau_s: 30.0,
            no_fix_periods: Vec::new(),
            dropout_prob: 0.0,
            baud: 19_200,
            latency_s: 0.0,
            decimals_minutes: 7,
            decimals_seconds: 2,
            talker: "GP".to_owned(),
            satellites: 12,
            hdop: 0.8,
            age_of_corrections_s: 1.0,
            station_id: None,
            utc_start_s: 3.0 * 3600.0,
            noise_enabled: true,
            vtg: false,
            velocity_sigma_mps: 0.02,
        }
    }
}

impl GpsParams {
    /// Checks every field; the first bad one is reported with its name and value.
    ///
    /// # Errors
    /// A [`ParamError`] naming the field (`gps.<field>`) for a non-finite or out-of-range
    /// value, a window whose end is not after its start, or a talker that `format_gga`
    /// would not print as given.
    pub fn validate(&self) -> Result<(), ParamError> {
        let c = Checker { prefix: "gps" };
        c.positive("rate_hz", self.rate_hz)?;
        c.non_negative("white_sigma_m", self.white_sigma_m)?;
        c.non_negative("bias_sigma_m", self.bias_sigma_m)?;
        c.positive("bias_tau_s", self.bias_tau_s)?;
        c.non_negative("vertical_factor", self.vertical_factor)?;
        c.non_negative("float_sigma_m", self.float_sigma_m)?;
        c.positive("float_tau_s", self.float_tau_s)?;
        for (name, windows) in [
            ("float_periods", &self.float_periods),
            ("no_fix_periods", &self.no_fix_periods),
        ] {
            for (i, w) in windows.iter().enumerate() {
                if !w.start_s.is_finite() {
                    return Err(c.err(
                        &format!("{name}[{i}].start_s"),
                        w.start_s,
                        "must be finite",
                    ));
                }
                if w.end_s.is_nan() || w.end_s <= w.start_s {
                    return Err(c.err(
                        &format!("{name}[{i}].end_s"),
                        w.end_s,
                        "must be greater than start_s",
                    ));
                }
            }
        }
        if !(0.0..=1.0).contains(&self.dropout_prob) {
            return Err(c.err("dropout_prob", self.dropout_prob, "must be within 0..=1"));
        }
        if self.baud == 0 {
            return Err(c.err("baud", self.baud, "must be > 0"));
        }
        c.non_negative("latency_s", self.latency_s)?;
        c.non_negative("velocity_sigma_mps", self.velocity_sigma_mps)?;
        if self.decimals_minutes > GgaFormat::MAX_DECIMALS_MINUTES {
            return Err(c.err(
                "decimals_minutes",
                self.decimals_minutes,
                &format!("must be <= {}", GgaFormat::MAX_DECIMALS_MINUTES),
            ));
        }
        if self.decimals_seconds > GgaFormat::MAX_DECIMALS_SECONDS {
            return Err(c.err(
                "decimals_seconds",
                self.decimals_seconds,
                &format!("must be <= {}", GgaFormat::MAX_DECIMALS_SECONDS),
            ));
        }
        talker_bytes(&self.talker).ok_or_else(|| {
            c.err(
                "talker",
                format!("{:?}", self.talker),
                "must be two uppercase ASCII letters, not starting with P",
            )
        })?;
        if !(self.hdop.is_finite() && (0.0..=99.99).contains(&self.hdop)) {
            return Err(c.err("hdop", self.hdop, "must be within 0..=99.99"));
        }
        if !(self.age_of_corrections_s.is_finite()
            && (0.0..=9_999.9).contains(&self.age_of_corrections_s))
        {
            return Err(c.err(
                "age_of_corrections_s",
                self.age_of_corrections_s,
                "must be within 0..=9999.9",
            ));
        }
        if !(self.utc_start_s.is_finite() && (0.0..SECONDS_PER_DAY).contains(&self.utc_start_s)) {
            return Err(c.err("utc_start_s", self.utc_start_s, "must be within 0..86400"));
        }
        Ok(())
    }
}

/// The talker as the two bytes of the address, if it is one `format_gga` prints unchanged.
pub fn talker_bytes(talker: &str) -> Option<[u8; 2]> {
    match talker.as_bytes() {
        [a, b] if a.is_ascii_uppercase() && b.is_ascii_uppercase() && *a != b'P' => Some([*a, *b]),
        _ => None,
    }
}

/// The attitude sensor's parameters, with their sources.
///
/// **Calibration.** Calibrated so that a stationary 10-minute run stays within the paper's
/// ±2° for most runs while still drifting visibly (Zhang et al. 2013: the gyro heading
/// "waved between −2° and 2° when lasting for 10 minutes"; one run, no statistics given).
/// The gyro figures are gnss-ins-sim's low-grade profile (ARW 0.75°/√h, bias instability
/// 10°/h, τ = 100 s), which alone gives a median max drift of 0.83° and P(within ±2°) =
/// 0.98 over 10 minutes; a turn-on bias residual of 5°/h (an assumption: what a start-up
/// zeroing leaves) is added so that the paper's ±2° is about the 90th percentile of a run
/// rather than an event one run in fifty reaches.
/// Measured (the `calibration_*` tests: 200 seeds, stationary, dt = 0.05 s, max over the
/// 20 Hz samples of |heading − zero| during 10 min): **median max drift 1.00°,
/// P(within ±2°) = 0.900**.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[derive(schemars::JsonSchema)]
pub struct AttitudeParams {
    /// Output rate, Hz. 20 Hz is an assumption (the paper gives no rate; the controller's
    /// local filter runs at 5 Hz, four times per fix).
    pub rate_hz: f64,
    /// Angle random walk of the yaw gyro, degrees per √hour. 0.75: gnss-ins-sim low grade.
    /// Sets the short-term wander of the heading (σ = 0.31° after 10 min).
    pub arw_deg_per_sqrt_h: f64,
    /// Stationary standard deviation of the Gauss–Markov bias (bias instability), degrees
    /// per hour. 10: gnss-ins-sim low grade. The main cause of the 10-minute drift.
    pub bias_sigma_dph: f64,
    /// Correlation time of that bias, seconds. 100: gnss-ins-sim.
    pub bias_tau_s: f64,
    /// Standard deviation of the turn-on bias, degrees per hour, drawn once per run.
    /// 5°/h is an assumption, calibrated (see [`AttitudeParams`]); increase it for a
    /// steadier, one-sided drift.
    pub turn_on_bias_dph: f64,
    /// The sensor's own heading zero: the heading output at `t = 0`, radians.
    pub heading_zero_rad: f64,
    /// White noise on the yaw-rate output, degrees per second (1σ, per sample). 0.056 is
    /// the ARW seen through one 20 Hz sample, `ARW / √(1/20 s)`.
    pub rate_noise_dps: f64,
    /// White noise on roll and pitch, degrees (1σ, per sample). 0.1°: a typical
    /// accelerometer-levelled tilt (assumption; the RAH150 datasheet was not found).
    pub roll_pitch_sigma_deg: f64,
    /// `false` makes the sensor exact: no gyro error, no rate or tilt noise.
    pub noise_enabled: bool,
    /// Output latency, s: a sample reaches the computer this long after its epoch, queued
    /// like the GGA sentence. Default 0 (delivered at its epoch). Prior 0–0.1 s, an
    /// assumption: the RAH150's latency was not found (speed-mechanisms notes §6); a serial
    /// frame at 20 Hz takes up to one sample period. At most 1 s.
    pub latency_s: f64,
    /// Time constant of the sensor's internal low-pass, s: a first-order lag on the true roll,
    /// pitch and yaw rate (and so on the heading, which integrates the rate), before the
    /// noise. Default 0 (no lag). Prior 0–0.2 s, an assumption (RAH150 bandwidth not found).
    /// At most 10 s.
    pub filter_tau_s: f64,
    /// Share of the lateral acceleration's tilt `atan(a_y / g)`, `a_y = v ω`, that the sensor
    /// takes for roll (1: levelled by its accelerometers alone; 0: ideal, the default). Prior
    /// 0–0.5, an assumption: no source in the notes; Bell 2000: "1° (1σ)" of roll is "up to
    /// 4 cm" of position at the antenna. At most 1.
    pub lateral_accel_roll_gain: f64,
}

/// Longest attitude latency accepted, s: it sizes the queue of samples in flight.
pub const MAX_ATTITUDE_LATENCY_S: f64 = 1.0;
/// Longest attitude filter time constant accepted, s.
pub const MAX_ATTITUDE_FILTER_TAU_S: f64 = 10.0;

impl Default for AttitudeParams {
    fn default() -> Self {
        AttitudeParams {
            rate_hz: 20.0,
            arw_deg_per_sqrt_h: 0.75,
            bias_sigma_dph: 10.0,
            bias_tau_s: 100.0,
            turn_on_bias_dph: 5.0,
            heading_zero_rad: 0.0,
            rate_noise_dps: 0.056,
            roll_pitch_sigma_deg: 0.1,
            noise_enabled: true,
            latency_s: 0.0,
            filter_tau_s: 0.0,
            lateral_accel_roll_gain: 0.0,
        }
    }
}

impl AttitudeParams {
    /// Checks every field; the first bad one is reported with its name and value.
    ///
    /// # Errors
    /// A [`ParamError`] naming the field (`attitude.<field>`) for a non-finite or
    /// out-of-range value.
    pub fn validate(&self) -> Result<(), ParamError> {
        let c = Checker { prefix: "attitude" };
        c.positive("rate_hz", self.rate_hz)?;
        c.non_negative("arw_deg_per_sqrt_h", self.arw_deg_per_sqrt_h)?;
        c.non_negative("bias_sigma_dph", self.bias_sigma_dph)?;
        c.positive("bias_tau_s", self.bias_tau_s)?;
        c.non_negative("turn_on_bias_dph", self.turn_on_bias_dph)?;
        if !self.heading_zero_rad.is_finite() {
            return Err(c.err("heading_zero_rad", self.heading_zero_rad, "must be finite"));
        }
        c.non_negative("rate_noise_dps", self.rate_noise_dps)?;
        c.non_negative("roll_pitch_sigma_deg", self.roll_pitch_sigma_deg)?;
        c.at_most("latency_s", self.latency_s, MAX_ATTITUDE_LATENCY_S)?;
        c.at_most("filter_tau_s", self.filter_tau_s, MAX_ATTITUDE_FILTER_TAU_S)?;
        c.at_most("lateral_accel_roll_gain", self.lateral_accel_roll_gain, 1.0)
    }

    /// Most samples in flight at once with [`Self::latency_s`]: one per epoch within the
    /// latency, and the one just taken.
    pub fn samples_in_flight(&self) -> usize {
        let n = (self.latency_s * self.rate_hz).ceil();
        if n.is_finite() && n > 0.0 {
            // latency ≤ 1 s and rate ≤ the physics rate: a small number.
            n as usize + 1
        } else {
            1
        }
    }
}

/// The sensors of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
#[derive(schemars::JsonSchema)]
pub struct SensorsSpec {
    /// The RTK-GPS receiver.
    pub gps: GpsParams,
    /// The attitude sensor.
    pub attitude: AttitudeParams,
    /// The transmission's wheel-speed pickup.
    pub wheel_speed: WheelSpeedParams,
}

/// The transmission's wheel-speed pickup (issue 30): a toothed wheel on the drive line
/// counted by a Hall sensor, read out as the pulses since the last reading. It sees the
/// drive wheels' rim travel, not the ground's, so with the GPS speed it gives the slip.
/// No noise: its error is the pulse count's quantisation (one pulse in a reading period:
/// `1 / (pulses_per_m · period)` m/s, 0.04 m/s at the defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[derive(schemars::JsonSchema)]
pub struct WheelSpeedParams {
    /// Readings a second, Hz (assumption: 5, the control rate).
    pub rate_hz: f64,
    /// Pulses per metre of rim travel: 130, the wheel-based speed signal of ISO 11786
    /// (the tractor signal socket); the PZ60's own pickup is not documented.
    pub pulses_per_m: f64,
}

impl Default for WheelSpeedParams {
    fn default() -> Self {
        WheelSpeedParams {
            rate_hz: 5.0,
            pulses_per_m: 130.0,
        }
    }
}

impl WheelSpeedParams {
    /// Checks every field; the first bad one is reported with its name and value.
    ///
    /// # Errors
    /// A [`ParamError`] naming the field (`wheel_speed.<field>`).
    pub fn validate(&self) -> Result<(), ParamError> {
        let c = Checker {
            prefix: "wheel_speed",
        };
        c.positive("rate_hz", self.rate_hz)?;
        c.positive("pulses_per_m", self.pulses_per_m)?;
        if self.pulses_per_m > 1e6 {
            return Err(c.err("pulses_per_m", self.pulses_per_m, "must be at most 1e6"));
        }
        Ok(())
    }
}

impl SensorsSpec {
    /// Check the parameters; the error's path starts with `sensors.`.
    pub fn validate(&self) -> Result<(), crate::ScenarioError> {
        let to_err = |e: ParamError| crate::ScenarioError::Invalid {
            path: format!("sensors.{}", e.field),
            value: e.value,
            reason: e.reason,
        };
        self.gps.validate().map_err(to_err)?;
        self.attitude.validate().map_err(to_err)?;
        self.wheel_speed.validate().map_err(to_err)
    }
}
