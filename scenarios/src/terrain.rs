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
/// phase, drawn from the scenario's own terrain seed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[derive(schemars::JsonSchema)]
pub struct Roughness {
    /// Standard deviation of the hardpan height, metres (0: none).
    pub sigma_m: f64,
    /// Wavelength of the waves, metres.
    pub wavelength_m: f64,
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
            waves: 8,
            seed: 0,
            per_run: false,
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
            ground: Ground::default(),
            soil_regions: Vec::new(),
            water_depth_m: 0.03,
        }
    }
}
