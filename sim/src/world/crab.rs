//! The machine's crab over the field (`terrain.crab_field`, issue 25): the course over
//! ground minus the heading, a random field `β(x, y)` that the gyro cannot see.
//!
//! # Why
//! The paper's filters move the position along the gyro's heading between fixes (its PV
//! model has no side slip), so a machine that crabs by `β` is dead-reckoned `v·T·β` off
//! per fix, and each fix takes back only part of it: the estimate's error grows with the
//! distance per fix, i.e. with speed (speed-mechanisms notes §2). The paper itself: "the
//! estimated position might deviate notably when the heading angles measured by the
//! gyroscope and the heading direction measured by the GPS were in opposite directions".
//! The physics' own side slip on the paper rows is about 0.2° (SD); Nagasaka et al. 2004
//! report a mean heading error of 0.3–2.4° per path on a transplanter in paddy.
//!
//! # How the world renders it
//! Not as a slip of the chassis (the tyre and soil forces are the physics' own), but in the
//! attitude sensor: the machine moves along its true heading, and the gyro reports the
//! heading less `β` at the rear axle's centre (and its yaw rate less `β`'s rate of change).
//! To the controller this is the same machine: in both its gyro's heading is the course
//! less `β`, and the antenna moves along the course. A run starts with its true heading
//! turned by `β` at the start (`world::start`), so that the row start's heading reset
//! (the gyro reads the line's heading there) leaves the whole of `β` in the gyro, as it
//! would on a crabbing machine that stands lined up with its row. What differs: the chassis
//! is not turned against its course, so a point off the rear axle (the antenna 0.5 m ahead)
//! is `a·β` closer to the rear axle's track than on a crabbing machine (0.9 cm at 1°); the
//! GPS XTE, measured at the antenna, is the same.
//!
//! The field is a [`RandomField`] like the terrain's (its `sigma` in degrees), drawn from
//! its own seed (stream `terrain.crab_field`, mixed with the run's seed when `per_run`), so
//! it draws nothing from the run's noise streams.

use scenarios::terrain::RandomField;

use super::rng;
use super::terrain::{field_waves, waves_at, Wave};

/// The stream the field's waves are drawn from (and the name its per-run seed is derived
/// with).
const STREAM: &str = "terrain.crab_field";

/// The crab field of a run: `β(x, y)` in radians.
#[derive(Debug, Clone, PartialEq)]
pub struct CrabField {
    waves: Vec<Wave>,
}

impl CrabField {
    /// The field of `spec` for a run of `run_seed`; `None` when its `sigma` is 0 (off).
    pub fn of(spec: &RandomField, run_seed: u64) -> Option<Self> {
        if spec.sigma <= 0.0 || spec.waves == 0 {
            return None;
        }
        let seed = if spec.per_run {
            rng::derive_seed(spec.seed, run_seed, STREAM)
        } else {
            spec.seed
        };
        let in_rad = RandomField {
            sigma: spec.sigma.to_radians(),
            seed,
            ..*spec
        };
        Some(CrabField {
            waves: field_waves(&in_rad, STREAM),
        })
    }

    /// `β` at the field-frame point `(x_m, y_m)`, radians (positive: the machine moves to
    /// the right of where it points).
    pub fn at_rad(&self, x_m: f64, y_m: f64) -> f64 {
        waves_at(&self.waves, x_m, y_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(sigma_deg: f64, per_run: bool) -> RandomField {
        RandomField {
            sigma: sigma_deg,
            correlation_m: 5.0,
            waves: 16,
            seed: 7,
            per_run,
        }
    }

    #[test]
    fn off_at_sigma_zero() {
        assert!(CrabField::of(&spec(0.0, false), 1).is_none());
    }

    /// The field's SD over many independent fields is its `sigma` (in radians), and its
    /// correlation at one `ℓ` along a line is the Gaussian covariance's `e^{−1/2}`.
    #[test]
    fn has_its_sigma_and_its_correlation() {
        let s = spec(1.5, true);
        let (mut s2, mut s11, mut n) = (0.0, 0.0, 0.0);
        for run in 0..400 {
            let f = CrabField::of(&s, run).unwrap();
            for k in 0..10 {
                let y = 12.0 * f64::from(k);
                let (a, b) = (f.at_rad(3.0, y), f.at_rad(3.0, y + s.correlation_m));
                s2 += 0.5 * (a * a + b * b);
                s11 += a * b;
                n += 1.0;
            }
        }
        let sd_deg = (s2 / n).sqrt().to_degrees();
        let rho = s11 / s2;
        assert!((sd_deg - 1.5).abs() < 0.1, "SD {sd_deg}°");
        assert!((rho - (-0.5f64).exp()).abs() < 0.06, "ρ(ℓ) {rho}");
    }

    #[test]
    fn per_run_draws_a_field_per_seed_and_fixed_does_not() {
        let a = CrabField::of(&spec(1.0, true), 1).unwrap();
        let b = CrabField::of(&spec(1.0, true), 2).unwrap();
        assert_ne!(a.at_rad(1.0, 2.0), b.at_rad(1.0, 2.0));
        let c = CrabField::of(&spec(1.0, false), 1).unwrap();
        let d = CrabField::of(&spec(1.0, false), 2).unwrap();
        assert_eq!(c, d);
    }
}
