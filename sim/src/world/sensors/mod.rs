//! The simulated sensors: what the machine's RTK-GPS receiver and strapdown attitude sensor
//! would send, made from the true state of the simulated world.
//!
//! - [`gps`]: the RTK-GPS receiver (South S82E in the paper): `$GPGGA` at 1 Hz on a 19 200
//!   baud line, with white noise, a slowly wandering bias, RTK float and no-fix periods,
//!   lost sentences and the serial transmission delay.
//! - [`gga`]: the receiver's own `GGA` printer (ddmm.mmmm with its rounding and carry, the
//!   time with its carry, the checksum), written apart from the controller's formatter so
//!   that a bug in either shows as a disagreement (`sim/tests/gga_oracle.rs`).
//! - [`vtg`]: the receiver's `VTG` printer (course from true north, knots and km/h, the
//!   mode letter), for a receiver set to send one after each `GGA` (`gps.vtg`).
//! - [`attitude`]: the strapdown attitude sensor (RAH150 in the paper): a heading integrated
//!   from a gyro that drifts (angle random walk, bias instability, turn-on bias), the yaw
//!   rate, roll and pitch.
//! - [`wheel_speed`]: the transmission's wheel-speed pickup, pulses of rim travel (no
//!   noise, no random number).
//!
//! # Time and randomness
//! Both sensors are called every physics step with the time and the truth, and decide
//! themselves when they have something to send: at their own epochs `k / rate_hz`
//! (`k = 0, 1, …`), so the number of outputs does not depend on the physics step. Every
//! random number comes from [`crate::world::rng::stream`] with a stream per noise source
//! (`"gps.white"`, `"gps.bias"`, `"attitude.gyro"`, …), so switching one source off or
//! changing its parameters leaves the draws of every other source unchanged.
//!
//! Parameters are plain serde data with their sources in their docs; each has a
//! `validate()` that names the offending field and value ([`ParamError`]), and the sensor
//! constructors validate before building anything.

pub mod attitude;
pub mod gga;
pub mod gps;
pub mod vtg;
pub mod wheel_speed;

pub use attitude::AttitudeSensor;
pub use gps::{GpsFix, GpsReceiver};
pub use scenarios::sensors::{AttitudeParams, GpsParams, ParamError, TimeWindow};
pub use wheel_speed::WheelSpeedSensor;

use crate::world::rng::Stream;
use rand_distr::{Distribution, StandardNormal};

/// One standard normal draw.
pub(crate) fn normal(rng: &mut Stream) -> f64 {
    StandardNormal.sample(rng)
}

/// A first-order Gauss–Markov process (an Ornstein–Uhlenbeck process sampled exactly):
/// the model of every slowly wandering sensor error here.
///
/// It starts from its stationary distribution, so a run does not begin with an
/// unrealistically perfect sensor, and it advances with the exact discrete form
/// `b ← φ·b + σ·√(1 − φ²)·w`, `φ = exp(−Δt/τ)`, which keeps the stationary standard
/// deviation `σ` and the autocorrelation `exp(−|Δt|/τ)` whatever the step `Δt`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct GaussMarkov {
    sigma: f64,
    tau_s: f64,
    value: f64,
}

impl GaussMarkov {
    /// A process of stationary standard deviation `sigma` and correlation time `tau_s`
    /// (`> 0`), its first value drawn from `rng`.
    pub(crate) fn new(sigma: f64, tau_s: f64, rng: &mut Stream) -> Self {
        GaussMarkov {
            sigma,
            tau_s,
            value: sigma * normal(rng),
        }
    }

    /// The current value.
    pub(crate) fn value(&self) -> f64 {
        self.value
    }

    /// Advances by `dt_s` (`≥ 0`), drawing one normal number from `rng` whatever `dt_s`,
    /// so the stream stays aligned with the calls.
    pub(crate) fn advance(&mut self, dt_s: f64, rng: &mut Stream) {
        let w = normal(rng);
        if dt_s.is_nan() || dt_s <= 0.0 {
            return;
        }
        let phi = (-dt_s / self.tau_s).exp();
        self.value = phi * self.value + self.sigma * (1.0 - phi * phi).max(0.0).sqrt() * w;
    }
}

/// A sensor's output schedule: epochs at `k / rate_hz`, `k = 0, 1, …`.
///
/// Epoch times are computed from `k` (never accumulated), and an epoch counts as reached
/// when the physics time is within [`EpochClock::TOLERANCE_S`] of it, so a physics time
/// built as `n·dt` that lands a rounding error short of a whole second still fires on that
/// step. Hence the number of outputs over a run is the same for every physics step that
/// divides the output period.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct EpochClock {
    rate_hz: f64,
    next_k: u64,
}

impl EpochClock {
    /// How early (seconds) a physics time may be and still count as reaching an epoch:
    /// far above the rounding of `n·dt` and far below any physics step.
    pub(crate) const TOLERANCE_S: f64 = 1e-6;

    /// A clock of `rate_hz` (`> 0`) whose first epoch is `t = 0`.
    pub(crate) fn new(rate_hz: f64) -> Self {
        EpochClock { rate_hz, next_k: 0 }
    }

    /// The time of epoch `k`, seconds.
    pub(crate) fn epoch_s(&self, k: u64) -> f64 {
        k as f64 / self.rate_hz
    }

    /// The time of the next epoch not yet reached, seconds.
    pub(crate) fn next_epoch_s(&self) -> f64 {
        self.epoch_s(self.next_k)
    }

    /// The epochs reached by `t_s` that were not reached before, as the half-open range of
    /// their indices (empty when none is due). After this call they count as done.
    ///
    /// In constant time whatever the number of epochs due: the end comes from
    /// `⌊(t + tolerance)·rate⌋`, corrected by one either way for the rounding of that
    /// product against `epoch_s` (a gigahertz rate over a 5-s run once counted its five
    /// billion epochs one by one). Past `2⁶⁴` epochs the count saturates.
    pub(crate) fn due(&mut self, t_s: f64) -> std::ops::Range<u64> {
        let first = self.next_k;
        if !t_s.is_finite() {
            return first..first;
        }
        let limit_s = t_s + Self::TOLERANCE_S;
        // `as` saturates: a negative product gives 0, a huge one u64::MAX.
        let mut end = ((limit_s * self.rate_hz).floor() as u64).saturating_add(1);
        if end > 0 && self.epoch_s(end - 1) > limit_s {
            end -= 1;
        } else if end < u64::MAX && self.epoch_s(end) <= limit_s {
            end += 1;
        }
        let end = end.max(first);
        self.next_k = end;
        first..end
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::rng;

    #[test]
    fn gauss_markov_keeps_its_variance_and_correlation() {
        let mut r = rng::stream(3, "test.gm");
        let mut gm = GaussMarkov::new(2.0, 10.0, &mut r);
        let n = 20_000;
        let (mut s2, mut s11) = (0.0, 0.0);
        let mut prev = gm.value();
        for _ in 0..n {
            gm.advance(1.0, &mut r);
            s2 += gm.value() * gm.value();
            s11 += gm.value() * prev;
            prev = gm.value();
        }
        let var = s2 / f64::from(n);
        let rho = s11 / s2;
        assert!((var.sqrt() - 2.0).abs() < 0.15, "std {}", var.sqrt());
        assert!((rho - (-0.1f64).exp()).abs() < 0.02, "rho {rho}");
    }

    #[test]
    fn epoch_clock_fires_once_per_epoch_with_rounding() {
        let mut c = EpochClock::new(1.0);
        assert_eq!(c.due(0.0), 0..1);
        assert_eq!(c.due(0.5), 1..1);
        assert_eq!(c.due(1.0 - 1e-12), 1..2);
        assert_eq!(c.due(1.0), 2..2);
        assert_eq!(c.due(3.2), 2..4);
        assert_eq!(c.due(f64::NAN), 4..4);
        assert_eq!(c.due(-1.0), 4..4);
        // Epochs counted from k / rate, never accumulated, at awkward rates too.
        let mut c = EpochClock::new(3.0);
        let mut fired = 0;
        for n in 0..=3000u32 {
            fired += c.due(f64::from(n) * 0.001).count();
        }
        assert_eq!(fired, 10, "0, 1/3, …, 3 s");
    }

    /// A gigahertz clock asked about t = 1000 s: 10¹² epochs due at once, counted in
    /// constant time. Counted one by one (the hang of issue 14: `sensors.gps.rate_hz = 1e9`
    /// took hours), this would not return within the limit.
    #[test]
    fn epoch_clock_counts_a_trillion_due_epochs_at_once() {
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let mut c = EpochClock::new(1e9);
            let first = c.due(0.0);
            let jump = c.due(1000.0);
            let next = c.due(1000.0 + 0.5e-9);
            let _ = tx.send((first, jump, next));
        });
        let (first, jump, next) = rx
            .recv_timeout(std::time::Duration::from_secs(10))
            .expect("due() returns at once");
        // Epochs up to t + the microsecond tolerance: k ≤ 1000 at t = 0, k ≤ 10¹² + 1000
        // at t = 1000 s.
        assert_eq!(first, 0..1001);
        assert_eq!(jump, 1001..1_000_000_001_001);
        assert!(next.is_empty(), "{next:?}");
    }
}
