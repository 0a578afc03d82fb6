//! The terrain of a scenario: the hardpan built from primitives, the soil over it, the water.
//!
//! Heights are in the field frame (metres, `z` up). The soil surface is the field's levelled
//! surface: a base plane plus the slope patches. The hardpan lies `soft_layer_depth_m` below
//! it (the depth of the ground at that point), lowered further by the ditches and the random
//! roughness: ditches are grooves in the hardpan hidden under the soft layer, like the one
//! the paper's machine slid into.

use serde::{Deserialize, Serialize};
use vehicle_model::soil::Ground;

/// A rectangle of the field, field frame, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[derive(schemars::JsonSchema)]
pub struct Rect {
    /// Smallest `x`.
    pub x0_m: f64,
    /// Smallest `y`.
    pub y0_m: f64,
    /// Largest `x`.
    pub x1_m: f64,
    /// Largest `y`.
    pub y1_m: f64,
}

impl Rect {
    /// Whether `(x, y)` lies inside (edges included).
    pub fn contains(&self, x_m: f64, y_m: f64) -> bool {
        x_m >= self.x0_m && x_m <= self.x1_m && y_m >= self.y0_m && y_m <= self.y1_m
    }
}

/// A patch where the field surface (soil and hardpan alike) tilts: inside `region` the height
/// rises by `grade_x` per metre of `x` and `grade_y` per metre of `y` from the region's SW
/// corner; outside it the rise reached at the nearest edge is held, and over `blend_m` beyond
/// the edges the tilt fades out smoothly, so the surface stays continuous.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[derive(schemars::JsonSchema)]
pub struct Slope {
    /// Where the surface tilts.
    pub region: Rect,
    /// Rise per metre along `x` (0.02 is a 2 % cross slope for a machine driving along `y`).
    pub grade_x: f64,
    /// Rise per metre along `y`.
    pub grade_y: f64,
    /// Width of the smooth fade at the region's edges, metres.
    #[serde(default = "default_blend_m")]
    pub blend_m: f64,
}

fn default_blend_m() -> f64 {
    1.0
}

/// A groove in the hardpan along a straight centre line, with a cosine-squared cross
/// section: `depth · cos²(π d / width)` for a distance `d < width / 2` from the line.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[derive(schemars::JsonSchema)]
pub struct Ditch {
    /// Start of the centre line, field `x`, metres.
    pub x0_m: f64,
    /// Start of the centre line, field `y`, metres.
    pub y0_m: f64,
    /// End of the centre line, field `x`, metres.
    pub x1_m: f64,
    /// End of the centre line, field `y`, metres.
    pub y1_m: f64,
    /// Depth below the hardpan at the centre line, metres.
    pub depth_m: f64,
    /// Full width of the groove, metres.
    pub width_m: f64,
}

/// Random micro-relief of the hardpan: a sum of a few plane waves of random direction and
/// phase, drawn from the scenario's own terrain seed. Either one band of wavelengths
/// (`sigma_m` and `wavelength_m`) or a measured displacement spectrum (`spectrum`), not both.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[derive(schemars::JsonSchema)]
pub struct Roughness {
    /// Standard deviation of the hardpan height, metres (0: none), with waves of
    /// `wavelength_m` ± 30 %. Must be 0 when `spectrum` is given.
    pub sigma_m: f64,
    /// Wavelength of the waves, metres (with `sigma_m`).
    pub wavelength_m: f64,
    /// A displacement spectrum instead of `sigma_m`: the waves split its band into `waves`
    /// bands of equal width in log wave number, each carrying that band's variance.
    pub spectrum: Option<RoughnessSpectrum>,
    /// Number of waves summed.
    pub waves: u32,
    /// Seed of the roughness (part of the terrain, not of the run's noise).
    pub seed: u64,
    /// Draw a new stretch of field for every run seed: the roughness seed is then mixed
    /// with the run's seed, so run seed `k` still gives every cell of a sweep the same
    /// ground (common random numbers) while different seeds sample different ground, as
    /// the paper's trials ran on different parts of its fields.
    pub per_run: bool,
}

impl Default for Roughness {
    fn default() -> Self {
        Roughness {
            sigma_m: 0.0,
            wavelength_m: 4.0,
            spectrum: None,
            waves: 8,
            seed: 0,
            per_run: false,
        }
    }
}

impl Roughness {
    /// The standard deviation of the hardpan height it gives, metres: `sigma_m`, or the
    /// square root of the spectrum's variance over its band.
    pub fn sigma_of_height_m(&self) -> f64 {
        match &self.spectrum {
            Some(sp) => sp
                .variance_m2(sp.min_wavelength_m, sp.max_wavelength_m)
                .sqrt(),
            None => self.sigma_m,
        }
    }
}

/// Spatial frequency at which ISO 8608 states a displacement spectrum, cycles/m.
pub const ISO_8608_REFERENCE_PER_M: f64 = 0.1;

/// A road-style displacement power spectral density of the hardpan's relief (ISO 8608's
/// form): `G_d(n) = G_d(n₀) (n / n₀)^(−w)` in m³ (m² per cycle/m), `n₀` = 0.1 cycles/m, over
/// the wavelengths `min_wavelength_m`–`max_wavelength_m`. The paddy-physics notes (§4) give a
/// measured paddy-field profile in this form: `G_d(n₀)` = 645×10⁻⁶ m³, `w` = 1.24, ISO 8608
/// class D.
///
/// The spectrum is that of a profile along a line; the simulator lays its waves in random
/// directions, so a wheel's track sees each at its wave number times |cos| of the angle
/// between them: the height's variance is the spectrum's, its along-track spectrum shifts to
/// longer wavelengths (an approximation of an isotropic 2-D field).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[derive(schemars::JsonSchema)]
pub struct RoughnessSpectrum {
    /// `G_d(n₀)` at `n₀` = 0.1 cycles/m, m³.
    pub psd_m3: f64,
    /// Waviness `w`, the spectrum's log-log slope (ISO 8608's default is 2).
    pub waviness: f64,
    /// Shortest wavelength laid, metres.
    pub min_wavelength_m: f64,
    /// Longest wavelength laid, metres.
    pub max_wavelength_m: f64,
}

impl RoughnessSpectrum {
    /// The profile's variance from the wavelengths `from_m` down to `to_m` (`from_m ≥
    /// to_m` or the other way round), m²: `∫ G_d(n) dn` over `n` = 1/λ, in closed form.
    pub fn variance_m2(&self, from_m: f64, to_m: f64) -> f64 {
        let (n_lo, n_hi) = {
            let (a, b) = (1.0 / from_m, 1.0 / to_m);
            (a.min(b), a.max(b))
        };
        let (g0, n0, w) = (self.psd_m3, ISO_8608_REFERENCE_PER_M, self.waviness);
        if (w - 1.0).abs() < 1e-12 {
            g0 * n0 * (n_hi / n_lo).ln()
        } else {
            g0 * n0.powf(w) * (n_hi.powf(1.0 - w) - n_lo.powf(1.0 - w)) / (1.0 - w)
        }
    }
}

/// A seeded two-dimensional Gaussian random field over the field, for the spatial
/// variability of the paddy: the sum of `waves` plane waves of amplitude
/// `sigma·√(2/waves)` and random phase whose wave vectors are drawn from a normal
/// distribution of standard deviation `1/correlation_m` per axis (random Fourier
/// features), so that its covariance is `sigma² exp(−r²/(2 ℓ²))` with `ℓ = correlation_m`.
#[derive(schemars::JsonSchema, Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RandomField {
    /// Standard deviation of the field (its unit is the quantity's; 0: no field).
    pub sigma: f64,
    /// Correlation length `ℓ` of the Gaussian covariance, metres.
    pub correlation_m: f64,
    /// Number of plane waves summed.
    pub waves: u32,
    /// Seed of the field (part of the terrain, not of the run's noise).
    pub seed: u64,
    /// Draw a new field for every run seed (mixed with the run's seed, as the roughness).
    pub per_run: bool,
}

impl Default for RandomField {
    fn default() -> Self {
        RandomField {
            sigma: 0.0,
            correlation_m: 8.0,
            waves: 16,
            seed: 0,
            per_run: false,
        }
    }
}

/// Soil that differs from the default inside a region.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[derive(schemars::JsonSchema)]
pub struct SoilRegion {
    /// Where.
    pub region: Rect,
    /// The ground there.
    pub ground: Ground,
}

/// The terrain of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[derive(schemars::JsonSchema)]
pub struct TerrainSpec {
    /// The simulated area, field frame: the hardpan height field covers it.
    pub area: Rect,
    /// Grid spacing of the hardpan height field, metres.
    pub grid_m: f64,
    /// Height of the soil surface at the field origin, metres.
    pub base_height_m: f64,
    /// Rise of the whole field per metre along `x`.
    pub base_grade_x: f64,
    /// Rise of the whole field per metre along `y`.
    pub base_grade_y: f64,
    /// Tilted patches.
    pub slopes: Vec<Slope>,
    /// Hidden grooves in the hardpan.
    pub ditches: Vec<Ditch>,
    /// Micro-relief of the hardpan.
    pub roughness: Roughness,
    /// Variability of the hardpan's depth: a random field (metres) added to the hardpan's
    /// height, so the soft layer is shallower where it is positive. The paddy-physics
    /// notes' priors (§4): SD 2–4 cm, correlation 5–15 m (an inference from an upland
    /// field's plough pan and an EM38 survey of a paddy's compacted layer; no paired
    /// paddy variogram was found).
    pub hardpan_depth_field: RandomField,
    /// Variability of the soft layer's strength: a random field `g` (dimensionless) giving
    /// the factor `exp(g − sigma²/2)` (log-normal, mean 1) on the soil's `k_c`, `k_φ` and
    /// `c` at each wheel's contact point. The notes' prior: a cone-index CV of 20–40 % in
    /// the puddled layer (§4, an inference).
    pub soil_strength_field: RandomField,
    /// The machine's crab over the field: a random field `β(x, y)` in **degrees**, the
    /// course over ground minus the heading where the rear axle's centre stands, that no
    /// sensor on the machine sees (its gyro measures the heading, not the course). Default
    /// off (`sigma` 0). Prior: SD 0–2°, correlation 2–10 m, an inference of the
    /// speed-mechanisms notes (§2): Nagasaka et al. 2004 measured a mean heading error of
    /// 0.0044–0.0421 rad per path on a transplanter in paddy and saw the machine run
    /// straight with its steering at 0 and its yaw 0.04 rad off ("sideslip"); no
    /// correlation length was found. How the world renders it: see `sim::world::crab`.
    pub crab_field: RandomField,
    /// The ground (soil, or firm ground) everywhere outside the soil regions.
    pub ground: Ground,
    /// Regions with another ground.
    pub soil_regions: Vec<SoilRegion>,
    /// Depth of the flood water over the soil surface, metres. Logged and drawn; it does not
    /// act on the vehicle (its buoyancy and drag on the wheels are small at these speeds).
    pub water_depth_m: f64,
}

impl Default for TerrainSpec {
    fn default() -> Self {
        TerrainSpec {
            area: Rect {
                x0_m: -5.0,
                y0_m: -5.0,
                x1_m: 25.0,
                y1_m: 75.0,
            },
            grid_m: 0.25,
            base_height_m: 0.0,
            base_grade_x: 0.0,
            base_grade_y: 0.0,
            slopes: Vec::new(),
            ditches: Vec::new(),
            roughness: Roughness::default(),
            hardpan_depth_field: RandomField::default(),
            soil_strength_field: RandomField::default(),
            crab_field: RandomField::default(),
            ground: Ground::default(),
            soil_regions: Vec::new(),
            water_depth_m: 0.03,
        }
    }
}

#[cfg(test)]
mod spectrum_tests {
    use super::*;

    /// The closed form against a midpoint rule in wave number.
    fn numeric_variance_m2(sp: &RoughnessSpectrum, from_m: f64, to_m: f64) -> f64 {
        let (n_lo, n_hi) = (1.0 / from_m, 1.0 / to_m);
        let steps = 200_000;
        let dn = (n_hi - n_lo) / f64::from(steps);
        (0..steps)
            .map(|i| {
                let n = n_lo + (f64::from(i) + 0.5) * dn;
                sp.psd_m3 * (n / ISO_8608_REFERENCE_PER_M).powf(-sp.waviness) * dn
            })
            .sum()
    }

    #[test]
    fn the_spectrums_variance_is_its_integral() {
        for waviness in [1.24, 1.0, 2.0] {
            let sp = RoughnessSpectrum {
                psd_m3: 645e-6,
                waviness,
                min_wavelength_m: 0.5,
                max_wavelength_m: 5.0,
            };
            let (closed, numeric) = (sp.variance_m2(5.0, 0.5), numeric_variance_m2(&sp, 5.0, 0.5));
            assert!(
                (closed / numeric - 1.0).abs() < 1e-6,
                "w {waviness}: {closed} against {numeric}"
            );
            assert_eq!(sp.variance_m2(0.5, 5.0), closed);
            // Bands add up.
            let split = sp.variance_m2(5.0, 1.3) + sp.variance_m2(1.3, 0.5);
            assert!((split / closed - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn the_heights_sigma_comes_from_the_spectrum_when_there_is_one() {
        let sp = RoughnessSpectrum {
            psd_m3: 645e-6,
            waviness: 1.24,
            min_wavelength_m: 0.5,
            max_wavelength_m: 5.0,
        };
        let banded = Roughness {
            sigma_m: 0.02,
            ..Roughness::default()
        };
        assert_eq!(banded.sigma_of_height_m(), 0.02);
        let measured = Roughness {
            spectrum: Some(sp),
            ..Roughness::default()
        };
        assert_eq!(
            measured.sigma_of_height_m(),
            sp.variance_m2(5.0, 0.5).sqrt()
        );
    }
}
