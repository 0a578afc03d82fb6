//! The front-wheel angle potentiometer (the paper: an N35, Copal Electronics, "installed beside
//! one front-wheel to measure the turning angle", read by the steering ECU).
//!
//! Model: the wiper voltage is linear in the wheel angle over the electrical travel `range_rad`,
//! which spans the ADC's full scale of `2^bits` counts; `counts = round(zero + δ/LSB + σ·ξ)`
//! clamped to `0 ..= 2^bits − 1`, with `LSB = range_rad / 2^bits` and `ξ` a standard normal sample
//! supplied by the caller (this crate has no random number generator).

use serde::{Deserialize, Serialize};

use crate::error::{check, check_finite, check_non_negative, check_positive, ParamError};

/// Parameters of the potentiometer and its ADC.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct PotentiometerParams {
    /// ADC resolution, bits (1..=16). Assumption: 10 bits, a typical microcontroller ADC on the
    /// paper's ECU (its resolution is not given).
    pub adc_bits: u8,
    /// Wheel-angle travel mapped onto the ADC's full scale, rad. Assumption: 340°, the pot coupled
    /// 1:1 to the wheel's steering axis with a common single-turn electrical travel (not checked
    /// for the N35); gives 0.33° per count at 10 bits.
    pub range_rad: f64,
    /// Reading with the wheel straight, counts (may be fractional: calibration offset).
    /// Assumption: 512, mid-scale.
    pub zero_counts: f64,
    /// Standard deviation of the electrical noise, counts. Assumption: 0.5 count (half an LSB).
    pub noise_std_counts: f64,
}

impl Default for PotentiometerParams {
    fn default() -> Self {
        Self {
            adc_bits: 10,
            range_rad: 340.0_f64.to_radians(),
            zero_counts: 512.0,
            noise_std_counts: 0.5,
        }
    }
}

impl PotentiometerParams {
    /// Check the parameters.
    pub fn validate(&self) -> Result<(), ParamError> {
        check(
            "adc_bits",
            f64::from(self.adc_bits),
            (1..=16).contains(&self.adc_bits),
            "must be in 1..=16",
        )?;
        check_positive("range_rad", self.range_rad)?;
        check_finite("zero_counts", self.zero_counts)?;
        check_non_negative("noise_std_counts", self.noise_std_counts)
    }

    fn bits(&self) -> u32 {
        u32::from(self.adc_bits.clamp(1, 16))
    }

    /// Largest reading, `2^bits − 1` counts.
    pub fn max_counts(&self) -> u16 {
        ((1_u32 << self.bits()) - 1) as u16
    }

    /// Wheel angle per count (one LSB), `range_rad / 2^bits`, rad.
    pub fn rad_per_count(&self) -> f64 {
        self.range_rad / f64::from(1_u32 << self.bits())
    }

    /// ADC reading for a wheel angle `wheel_angle_rad`, with `noise_sample_std_normal` a standard
    /// normal sample (pass 0 for a noise-free reading): quantised to the nearest count, clamped to
    /// `0 ..= max_counts()`.
    pub fn reading_counts(&self, wheel_angle_rad: f64, noise_sample_std_normal: f64) -> u16 {
        let lsb = self.rad_per_count();
        let lsb = if lsb.is_finite() && lsb > 0.0 {
            lsb
        } else {
            1.0
        };
        let noise = if noise_sample_std_normal.is_finite() {
            noise_sample_std_normal * self.noise_std_counts.max(0.0)
        } else {
            0.0
        };
        let value = (self.zero_counts + wheel_angle_rad / lsb + noise).round();
        if value.is_nan() {
            return 0;
        }
        // Float-to-int `as` saturates; the clamp keeps it within the ADC range.
        value.clamp(0.0, f64::from(self.max_counts())) as u16
    }

    /// Wheel angle for a reading: `(counts − zero) · LSB`, rad (the inverse of
    /// [`Self::reading_counts`] within half a count inside the range).
    pub fn angle_from_counts(&self, counts: u16) -> f64 {
        (f64::from(counts) - self.zero_counts) * self.rad_per_count()
    }
}
