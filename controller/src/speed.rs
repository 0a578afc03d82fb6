//! The ground-speed law: slow the machine down when the signs of trouble the machine
//! measures say it is being pulled off its line, and bring it back up after. The paper's last
//! sentence asks for it: on "ditch and slope … the system should be able to control the
//! vehicle speed in order to prevent it from deviating too much" (Zhang et al. 2013); the
//! Kubota SPU-68C's "speed self-adjusting" path tracking slows the machine when the
//! deviation is large (speed-mechanisms notes, §5).
//!
//! The output is a share of the operator's set speed (the HST lever's setting), in
//! `[min_fraction, 1]`: the law only ever slows the machine below what the operator set, so
//! it needs no knowledge of the set speed itself, and the machine's speed actuator turns the
//! share into lever travel.
//!
//! # The law
//! Each sign of trouble `x` gives a severity `s = clamp((x − start) / (full − start), 0, 1)`:
//! - the offset from the line, `|e|` (the estimate's);
//! - its rate away from the line, `ė · sign(e)` with `ė = v · sin(ψ_rel + β)` from the
//!   estimate (only moving away counts: coming back is no trouble);
//! - the drive wheels' slip, `1 − v_GPS / v_wheel`: the GPS speed from two consecutive
//!   fixes against the wheel speed from the transmission's pulses counted over the same
//!   second (the readings nearest the fix's time and one `slip_window_s` before it), so
//!   that neither lags the other while the machine speeds up or slows down (see
//!   [`SpeedLaw::on_wheel_speed`]);
//! - the roll, `|φ|`, from the attitude sensor.
//!
//! The demand is `d = 1 − max(s) · (1 − min_fraction)`. A demand below the output takes
//! over at once (the actuator's own lag and rate limit slow the machine); once the demand
//! has stayed at or above the output for `hold_s`, the output rises towards it by at most
//! `recovery_per_s` a second (rate-limited recovery), so the machine stays slow until the
//! trouble has passed, not only its worst instant.
//!
//! Firmware-grade like the rest of the crate: plain numbers in, one number out, no clock (the
//! time comes with each call), no allocation.

use crate::config::SpeedConfig;

/// What the machine measures at a tick, for the speed law; `None` where it has no value
/// (no estimate yet, no line in this mode, no attitude sample).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SpeedInputs {
    /// Offset from the line or path, m (positive right).
    pub offset_m: Option<f64>,
    /// Its rate of change, m/s (positive moving right).
    pub offset_rate_mps: Option<f64>,
    /// The last GPS speed over ground from consecutive fixes: the later fix's time, s, and
    /// the speed, m/s.
    pub gps_speed: Option<(f64, f64)>,
    /// Roll from the attitude sensor, rad.
    pub roll_rad: Option<f64>,
}

/// What the law's output is doing at a tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum SpeedPhase {
    /// The output is the demand (no trouble, or trouble that has not grown).
    Steady,
    /// A lower demand took over at this tick.
    Slowing,
    /// The demand is above the output, which waits `hold_s` from the last trouble.
    Holding,
    /// The output rises towards the demand at `recovery_per_s`.
    Recovering,
}

impl SpeedPhase {
    /// Its name in logs and in Python (`steady`, `slowing`, `holding`, `recovering`).
    pub fn as_str(self) -> &'static str {
        match self {
            SpeedPhase::Steady => "steady",
            SpeedPhase::Slowing => "slowing",
            SpeedPhase::Holding => "holding",
            SpeedPhase::Recovering => "recovering",
        }
    }
}

/// The ground-speed law at a tick, for the controller's status: what it commands and why.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct SpeedStatus {
    /// The share of the operator's set speed commanded from this tick on, in
    /// `[min_fraction, 1]`: the commanded speed is this times the set speed.
    pub fraction: f64,
    /// This tick's demand, `1 − severity · (1 − min_fraction)`.
    pub demand: f64,
    /// The worst sign of trouble's severity at this tick, in [0, 1].
    pub severity: f64,
    /// The drive wheels' slip last judged, if it was.
    pub slip: Option<f64>,
    /// What the output is doing.
    pub phase: SpeedPhase,
}

/// The severity of one sign of trouble: 0 at or below `start`, 1 at or beyond `full`,
/// linear between (`full > start`, as validated).
pub fn severity(x: f64, start: f64, full: f64) -> f64 {
    ((x - start) / (full - start)).clamp(0.0, 1.0)
}

/// The speed law's state between ticks.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedLaw {
    cfg: SpeedConfig,
    /// The share of the set speed given at the last tick.
    fraction: f64,
    /// The time of the last tick, s.
    last_tick_s: Option<f64>,
    /// The last time the demand was below the output (the hold counts from it), s.
    trouble_s: Option<f64>,
    /// The last [`WHEEL_HISTORY`] wheel readings: (time, pulses counted since the start),
    /// a ring written at `next_reading`.
    readings: [(f64, u64); WHEEL_HISTORY],
    /// How many readings were ever taken.
    taken: usize,
    /// Pulses counted since the start.
    pulses_total: u64,
    /// The time of the GPS speed the slip was last judged at, s.
    slip_fix_s: Option<f64>,
    /// The slip last judged, while the wheels turned faster than `min_wheel_speed_mps`.
    slip: Option<f64>,
    /// The last tick's demand, severity and phase (`None` before the first tick).
    last: Option<(f64, f64, SpeedPhase)>,
}

/// Wheel readings kept for the slip's window: 32, 6.4 s at 5 Hz (a window is at most 5 s,
/// as validated, so a reading at its start is kept at rates up to 6 Hz; beyond, the oldest
/// kept one is used).
pub const WHEEL_HISTORY: usize = 32;

impl SpeedLaw {
    /// The law of a (validated) configuration, at full speed.
    pub fn new(cfg: SpeedConfig) -> Self {
        SpeedLaw {
            cfg,
            fraction: 1.0,
            last_tick_s: None,
            trouble_s: None,
            readings: [(0.0, 0); WHEEL_HISTORY],
            taken: 0,
            pulses_total: 0,
            slip_fix_s: None,
            slip: None,
            last: None,
        }
    }

    /// The law at the last tick, for the controller's status (`None` before the first).
    pub fn status(&self) -> Option<SpeedStatus> {
        self.last.map(|(demand, severity, phase)| SpeedStatus {
            fraction: self.fraction,
            demand,
            severity,
            slip: self.slip,
            phase,
        })
    }

    /// The share of the set speed given at the last tick (1 before the first).
    pub fn fraction(&self) -> f64 {
        self.fraction
    }

    /// The drive wheels' slip judged at the last tick, if it was (the wheels turn faster
    /// than `min_wheel_speed_mps`).
    pub fn slip(&self) -> Option<f64> {
        self.slip
    }

    /// A wheel-speed reading at `t_s`: `pulses` counted since the last reading, at
    /// `wheel_pulses_per_m` of rim travel, kept with its time for the slip's window.
    pub fn on_wheel_speed(&mut self, t_s: f64, pulses: u32) {
        self.pulses_total += u64::from(pulses);
        self.readings[self.taken % WHEEL_HISTORY] = (t_s, self.pulses_total);
        self.taken += 1;
    }

    /// The kept reading nearest `t_s`.
    fn reading_near(&self, t_s: f64) -> Option<(f64, u64)> {
        let kept = self.taken.min(WHEEL_HISTORY);
        self.readings[..kept]
            .iter()
            .copied()
            .min_by(|a, b| (a.0 - t_s).abs().total_cmp(&(b.0 - t_s).abs()))
    }

    /// The wheel speed over the window that ends nearest `t_s`, m/s, if two readings span
    /// it.
    fn wheel_speed_mps(&self, t_s: f64) -> Option<f64> {
        let (t1, n1) = self.reading_near(t_s)?;
        let (t0, n0) = self.reading_near(t_s - self.cfg.slip_window_s)?;
        (t1 > t0).then(|| (n1 - n0.min(n1)) as f64 / self.cfg.wheel_pulses_per_m / (t1 - t0))
    }

    /// The slip judged at a new GPS speed `(t_fix_s, v)`: `1 − v / v_wheel` over the same
    /// window, while the wheels turn faster than `min_wheel_speed_mps` (`None` otherwise).
    fn judge_slip(&mut self, gps_speed: Option<(f64, f64)>) {
        let Some((t_fix_s, v)) = gps_speed else {
            return;
        };
        if self.slip_fix_s == Some(t_fix_s) {
            return;
        }
        self.slip_fix_s = Some(t_fix_s);
        self.slip = self
            .wheel_speed_mps(t_fix_s)
            .filter(|&w| w > self.cfg.min_wheel_speed_mps)
            .map(|w| 1.0 - v.abs() / w);
    }

    /// The severity of the tick's worst sign of trouble, in [0, 1], and the slip judged.
    fn worst(&self, inputs: &SpeedInputs) -> f64 {
        let c = &self.cfg;
        let offset = inputs.offset_m.map_or(0.0, |e| {
            severity(e.abs(), c.offset_start_m, c.offset_full_m)
        });
        let rate = match (inputs.offset_m, inputs.offset_rate_mps) {
            (Some(e), Some(rate)) => severity(
                rate * e.signum(),
                c.offset_rate_start_mps,
                c.offset_rate_full_mps,
            ),
            _ => 0.0,
        };
        let slip = self
            .slip
            .map_or(0.0, |s| severity(s, c.slip_start, c.slip_full));
        let roll = inputs.roll_rad.map_or(0.0, |r| {
            severity(
                r.abs(),
                c.roll_start_deg.to_radians(),
                c.roll_full_deg.to_radians(),
            )
        });
        offset.max(rate).max(slip).max(roll)
    }

    /// The tick at `t_s` with what the machine measures now: the share of the set speed
    /// from now on.
    pub fn tick(&mut self, t_s: f64, inputs: &SpeedInputs) -> f64 {
        let dt_s = self.last_tick_s.map_or(0.0, |last| (t_s - last).max(0.0));
        self.last_tick_s = Some(t_s);
        self.judge_slip(inputs.gps_speed);
        let c = &self.cfg;
        let severity = self.worst(inputs);
        let demand = 1.0 - severity * (1.0 - c.min_fraction);
        let phase = if demand < self.fraction {
            self.fraction = demand;
            self.trouble_s = Some(t_s);
            SpeedPhase::Slowing
        } else if self.trouble_s.is_none_or(|since| t_s - since >= c.hold_s) {
            self.fraction = demand.min(self.fraction + c.recovery_per_s * dt_s);
            if self.fraction < demand {
                SpeedPhase::Recovering
            } else {
                SpeedPhase::Steady
            }
        } else if demand > self.fraction {
            SpeedPhase::Holding
        } else {
            SpeedPhase::Steady
        };
        self.last = Some((demand, severity, phase));
        self.fraction
    }
}
