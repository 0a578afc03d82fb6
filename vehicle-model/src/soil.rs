//! Terramechanics of the paddy soil (Bekker pressure–sinkage, compaction resistance,
//! Janosi–Hanamoto shear) and the [`Ground`] a wheel stands on.
//!
//! All closed forms are for a **rigid wheel** of diameter `D` and width `b` (Bekker 1956/1969, as
//! given by Wong, *Theory of Ground Vehicles*, 4th ed. 2008, ch. 2):
//!
//! - pressure–sinkage `p = (k_c/b + k_φ) zⁿ`;
//! - load supported at sinkage `z`: `W(z) = (3−n)(k_c + b k_φ) √D z^((2n+1)/2) / 3`;
//! - static sinkage `z₀(W) = [3W / ((3−n)(k_c + b k_φ) √D)]^(2/(2n+1))`;
//! - compaction (motion) resistance `R_c(z) = (k_c + b k_φ) z^(n+1) / (n+1)`, the work of
//!   pressing a rut of depth `z` per metre travelled;
//! - contact length: the horizontal projection of the front contact arc (the soil does not
//!   spring back behind the lowest point), **exact chord**: `l = √(D z − z²)` for `0 ≤ z ≤ D/2`
//!   (`≈ √(D z)` for shallow sinkage);
//! - Mohr–Coulomb shear strength `τ_max = c + p tan φ`, and the Janosi–Hanamoto thrust of a
//!   contact of area `A` and length `l` at slip `i`:
//!   `F(i) = (A c + W tan φ) · [1 − K/(i l) · (1 − e^(−i l / K))]`.
//!
//! The soils are those of Wong's table as copied in `domain-notes.md`, converted to SI (kN → N).

use serde::{Deserialize, Serialize};

use crate::error::{check, check_non_negative, check_positive, ParamError};

/// Bekker–Wong parameters of a soil.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct BekkerSoil {
    /// Exponent of deformation `n` (dimensionless), `0 ≤ n < 3`.
    pub n: f64,
    /// Cohesive modulus of deformation `k_c`, N/m^(n+1).
    pub k_c: f64,
    /// Frictional modulus of deformation `k_φ`, N/m^(n+2).
    pub k_phi: f64,
    /// Cohesion `c`, Pa.
    pub cohesion_pa: f64,
    /// Angle of internal shearing resistance `φ`, rad.
    pub friction_angle_rad: f64,
    /// Janosi–Hanamoto shear deformation modulus `K`, m.
    pub shear_modulus_k_m: f64,
}

/// Janosi–Hanamoto `K` used for all the tabulated soils, m.
/// Assumption: 0.02 m, the middle of the 1–3 cm that domain-notes gives (itself an assumption)
/// for clays; Wong's table does not list `K` for these soils.
pub const DEFAULT_SHEAR_MODULUS_K_M: f64 = 0.02;

/// How much softer than Wong's 55 % clayey soil the puddled layer is (`k_c`, `k_φ`
/// divided by it). Calibrated on Table 1 of Zhang et al. (2013) together with the hardpan
/// roughness: 15, 20, 30 and 40 were tried with 1.0–1.5 cm of roughness; 40 with 1.25 cm
/// gave the smallest log error of the per-speed mean RMS (CALIBRATION.md).
pub const PUDDLING_SOFTENING: f64 = 40.0;

impl Default for BekkerSoil {
    /// [`BekkerSoil::puddled_paddy`]: the table's wettest clay, softened by puddling.
    fn default() -> Self {
        Self::puddled_paddy()
    }
}

impl BekkerSoil {
    /// Clayey soil (Thailand), 38 % moisture. Source: Wong (2008) table via domain-notes:
    /// n = 0.5, k_c = 13.19 kN/m^(n+1), k_φ = 692.15 kN/m^(n+2), c = 4.14 kPa, φ = 13°;
    /// `K` = [`DEFAULT_SHEAR_MODULUS_K_M`] (assumption).
    pub fn clayey_thailand_38pct() -> Self {
        Self::from_table(0.5, 13.19, 692.15, 4.14, 13.0)
    }

    /// Clayey soil (Thailand), 55 % moisture. Source: Wong (2008) table via domain-notes:
    /// n = 0.7, k_c = 16.03 kN/m^(n+1), k_φ = 1262.53 kN/m^(n+2), c = 2.07 kPa, φ = 10°;
    /// `K` = [`DEFAULT_SHEAR_MODULUS_K_M`] (assumption).
    pub fn clayey_thailand_55pct() -> Self {
        Self::from_table(0.7, 16.03, 1262.53, 2.07, 10.0)
    }

    /// Puddled paddy topsoil: Wong's 55 % clayey soil with `k_c` and `k_φ` divided by
    /// [`PUDDLING_SOFTENING`] (40), cohesion and friction angle kept. Puddling turns the
    /// topsoil into a slurry far softer than any in-situ soil of the table, so that — as
    /// observed in transplanting — the wheels sink through it to the hardpan 15–20 cm
    /// down; the shear strength (2.07 kPa, 10°) is the table's, which matches the
    /// 1.9–2.4 kPa, 10–11° reported for saturated paddy (domain-notes). The divisor is
    /// calibrated against the paper's Table 1 (see CALIBRATION.md). The default paddy soil.
    pub fn puddled_paddy() -> Self {
        Self::from_table(
            0.7,
            16.03 / PUDDLING_SOFTENING,
            1262.53 / PUDDLING_SOFTENING,
            2.07,
            10.0,
        )
    }

    /// Heavy clay, 40 % moisture. Source: Wong (2008) table via domain-notes:
    /// n = 0.11, k_c = 1.84 kN/m^(n+1), k_φ = 103.27 kN/m^(n+2), c = 20.69 kPa, φ = 6°;
    /// `K` = [`DEFAULT_SHEAR_MODULUS_K_M`] (assumption).
    pub fn heavy_clay_40pct() -> Self {
        Self::from_table(0.11, 1.84, 103.27, 20.69, 6.0)
    }

    /// Lean clay, 32 % moisture. Source: Wong (2008) table via domain-notes:
    /// n = 0.15, k_c = 1.52 kN/m^(n+1), k_φ = 119.61 kN/m^(n+2), c = 13.79 kPa, φ = 11°;
    /// `K` = [`DEFAULT_SHEAR_MODULUS_K_M`] (assumption).
    pub fn lean_clay_32pct() -> Self {
        Self::from_table(0.15, 1.52, 119.61, 13.79, 11.0)
    }

    /// Build from the table's units: `k_c` in kN/m^(n+1), `k_φ` in kN/m^(n+2), `c` in kPa, `φ` in
    /// degrees; `K` = [`DEFAULT_SHEAR_MODULUS_K_M`].
    pub fn from_table(n: f64, k_c_kn: f64, k_phi_kn: f64, c_kpa: f64, phi_deg: f64) -> Self {
        Self {
            n,
            k_c: k_c_kn * 1e3,
            k_phi: k_phi_kn * 1e3,
            cohesion_pa: c_kpa * 1e3,
            friction_angle_rad: phi_deg.to_radians(),
            shear_modulus_k_m: DEFAULT_SHEAR_MODULUS_K_M,
        }
    }

    /// Check the parameters: `0 ≤ n < 3`, moduli ≥ 0 with `k_c + k_φ > 0`, `c ≥ 0`,
    /// `0 ≤ φ < 90°`, `K > 0`.
    pub fn validate(&self) -> Result<(), ParamError> {
        check(
            "n",
            self.n,
            self.n.is_finite() && (0.0..3.0).contains(&self.n),
            "must be in [0, 3)",
        )?;
        check_non_negative("k_c", self.k_c)?;
        check_non_negative("k_phi", self.k_phi)?;
        check(
            "k_phi",
            self.k_phi,
            self.k_c + self.k_phi > 0.0,
            "k_c + k_phi must be > 0",
        )?;
        check_non_negative("cohesion_pa", self.cohesion_pa)?;
        check(
            "friction_angle_rad",
            self.friction_angle_rad,
            self.friction_angle_rad.is_finite()
                && (0.0..std::f64::consts::FRAC_PI_2).contains(&self.friction_angle_rad),
            "must be in [0, π/2)",
        )?;
        check_positive("shear_modulus_k_m", self.shear_modulus_k_m)
    }

    /// `k_c + b k_φ`, N/m^(n+1), for a contact of width `width_m`: the sinkage modulus times `b`.
    pub fn width_modulus(&self, width_m: f64) -> f64 {
        (self.k_c + width_m.max(0.0) * self.k_phi).max(0.0)
    }

    /// Bekker pressure under a plate of width `width_m` at sinkage `sinkage_m`,
    /// `p = (k_c/b + k_φ) zⁿ`, Pa (0 for `z ≤ 0`).
    pub fn pressure_pa(&self, sinkage_m: f64, width_m: f64) -> f64 {
        if sinkage_m <= 0.0 || !sinkage_m.is_finite() {
            return 0.0;
        }
        let b = width_m.max(1e-9);
        (self.k_c / b + self.k_phi) * sinkage_m.powf(self.n)
    }

    fn wheel_coefficient(&self, diameter_m: f64, width_m: f64) -> f64 {
        (3.0 - self.n).max(0.0) * self.width_modulus(width_m) * diameter_m.max(0.0).sqrt() / 3.0
    }

    /// Load carried by a rigid wheel at sinkage `sinkage_m`:
    /// `W(z) = (3−n)(k_c + b k_φ) √D z^((2n+1)/2) / 3`, N (0 for `z ≤ 0`).
    pub fn load_at_sinkage_n(&self, sinkage_m: f64, diameter_m: f64, width_m: f64) -> f64 {
        if sinkage_m <= 0.0 || !sinkage_m.is_finite() {
            return 0.0;
        }
        let w = self.wheel_coefficient(diameter_m, width_m)
            * sinkage_m.powf((2.0 * self.n + 1.0) / 2.0);
        w.min(f64::MAX)
    }

    /// Static sinkage of a rigid wheel carrying `load_n` (the inverse of
    /// [`Self::load_at_sinkage_n`]): `z₀ = [3W / ((3−n)(k_c + b k_φ)√D)]^(2/(2n+1))`, m. Ignores
    /// the hardpan; see [`crate::tyre::Tyre::static_sinkage_m`] for the capped value. 0 for
    /// `W ≤ 0`; saturates at `f64::MAX` for a soil without bearing capacity.
    pub fn sinkage_at_load_m(&self, load_n: f64, diameter_m: f64, width_m: f64) -> f64 {
        if load_n <= 0.0 || load_n.is_nan() {
            return 0.0;
        }
        let coef = self.wheel_coefficient(diameter_m, width_m);
        if coef <= 0.0 {
            return f64::MAX;
        }
        (load_n / coef)
            .powf(2.0 / (2.0 * self.n + 1.0))
            .min(f64::MAX)
    }

    /// Compaction resistance of a rigid wheel of width `width_m` running in a rut of depth
    /// `sinkage_m`: `R_c = (k_c + b k_φ) z^(n+1) / (n+1)`, N (0 for `z ≤ 0`).
    pub fn compaction_resistance_n(&self, sinkage_m: f64, width_m: f64) -> f64 {
        if sinkage_m <= 0.0 || !sinkage_m.is_finite() {
            return 0.0;
        }
        (self.width_modulus(width_m) * sinkage_m.powf(self.n + 1.0) / (self.n + 1.0)).min(f64::MAX)
    }

    /// The same soil with its strength scaled by `factor` (`k_c`, `k_φ` and `c`; `n`, `φ` and
    /// `K` kept): the soft layer's spatial variability is a field of such factors (the
    /// cone index of a puddled layer varies by 20–40 % across a field, paddy-physics notes
    /// §4). A non-finite or negative factor is taken as 1.
    pub fn scaled(&self, factor: f64) -> Self {
        let f = if factor.is_finite() && factor >= 0.0 {
            factor
        } else {
            1.0
        };
        BekkerSoil {
            k_c: self.k_c * f,
            k_phi: self.k_phi * f,
            cohesion_pa: self.cohesion_pa * f,
            ..self.clone()
        }
    }

    /// Bekker's bulldozing resistance of a rigid wheel of diameter `diameter_m` and width
    /// `width_m` pushing the soil ahead of it at sinkage `sinkage_m`, in soil of unit weight
    /// `unit_weight_n_per_m3`, N (Bekker 1956/1969, as given by Wong, *Theory of Ground
    /// Vehicles*, 4th ed. 2008, §2.7; the same form in Li and Bingham, NASA terramechanics
    /// white paper 2022):
    ///
    /// `R_b = b sin(α+φ)/(2 sin α cos φ) · (2 z c K_c + γ z² K_γ) + γ l₀³ (π/2 − φ)/3
    ///        + π c l₀²/180 + c l₀² tan(π/4 + φ/2)`
    ///
    /// with the entry angle `α = arccos(1 − 2z/D)`, the rupture distance
    /// `l₀ = z tan²(π/4 − φ/2)`, `K_c = (N_c − tan φ) cos² φ`,
    /// `K_γ = (2 N_γ / tan φ + 1) cos² φ` and the bearing-capacity factors
    /// `N_q = e^(π tan φ) tan²(π/4 + φ/2)`, `N_c = (N_q − 1) cot φ`, `N_γ = 2 (N_q + 1) tan φ`
    /// (Vesić). At `φ → 0` the limits `N_c = 2 + π`, `K_γ = 4 (N_q + 1) + 1 = 9` are used.
    /// Why it matters here: in a puddled field the slurry ahead of a wheel that runs on the
    /// hardpan is as deep as the soft layer, and pushing it aside costs several times the
    /// compaction resistance — the term that brings the wheels' motion resistance to the
    /// 0.30–0.68 of its load measured by Ichikawa et al. (1972). 0 for `z ≤ 0`; `z` is
    /// clamped to `D/2`.
    pub fn bulldozing_resistance_n(
        &self,
        sinkage_m: f64,
        diameter_m: f64,
        width_m: f64,
        unit_weight_n_per_m3: f64,
    ) -> f64 {
        let d = diameter_m.max(1e-6);
        if sinkage_m <= 0.0 || !sinkage_m.is_finite() || !d.is_finite() {
            return 0.0;
        }
        let z = sinkage_m.min(d / 2.0);
        let b = width_m.max(0.0);
        let c = self.cohesion_pa.max(0.0);
        let gamma = unit_weight_n_per_m3.max(0.0);
        let phi = self.friction_angle_rad.clamp(0.0, 1.5);
        let f = BulldozingFactors::of(phi);
        let alpha = (1.0 - 2.0 * z / d).clamp(-1.0, 1.0).acos().max(1e-9);
        let l0 = z * f.rupture_per_m;
        let (sin_alpha, cos_alpha) = alpha.sin_cos();
        // sin(α + φ) / (2 sin α cos φ), with sin(α + φ) = sin α cos φ + cos α sin φ.
        let entry = (sin_alpha * f.cos_phi + cos_alpha * f.sin_phi) / (2.0 * sin_alpha * f.cos_phi);
        let front = b * entry * (2.0 * z * c * f.k_c + gamma * z * z * f.k_gamma);
        let wedge = gamma * l0.powi(3) * (std::f64::consts::FRAC_PI_2 - phi) / 3.0
            + std::f64::consts::PI * c * l0 * l0 / 180.0
            + c * l0 * l0 * f.tan_wedge;
        // NaN → 0 (`max` drops it), +∞ → the largest finite force.
        let r = (front + wedge).max(0.0);
        if r > f64::MAX {
            f64::MAX
        } else {
            r
        }
    }

    /// Mohr–Coulomb shear strength at normal pressure `p`: `τ_max = c + p tan φ`, Pa.
    pub fn shear_strength_pa(&self, normal_pressure_pa: f64) -> f64 {
        self.cohesion_pa + normal_pressure_pa.max(0.0) * tan_of(self.friction_angle_rad)
    }

    /// Largest thrust the soil can give a contact of area `area_m2` carrying `load_n`:
    /// `A c + W tan φ`, N.
    pub fn max_thrust_n(&self, area_m2: f64, load_n: f64) -> f64 {
        (area_m2.max(0.0) * self.cohesion_pa + load_n.max(0.0) * tan_of(self.friction_angle_rad))
            .min(f64::MAX)
    }

    /// Janosi–Hanamoto thrust at slip `slip` (signed) of a contact of length `contact_length_m`,
    /// area `area_m2` and load `load_n`:
    /// `F(i) = (A c + W tan φ) [1 − K/(i l)(1 − e^(−i l/K))]`, N, odd in `i`.
    pub fn janosi_hanamoto_thrust_n(
        &self,
        slip: f64,
        contact_length_m: f64,
        area_m2: f64,
        load_n: f64,
    ) -> f64 {
        self.max_thrust_n(area_m2, load_n)
            * janosi_hanamoto_factor(slip * contact_length_m.max(0.0), self.shear_modulus_k_m)
    }
}

/// `angle_rad.tan()`, from this thread's last computation when the angle is the same: the
/// shear strength asks for its friction angle's tangent at every wheel and physics step (a
/// pure function of the angle's bits: the memo changes no result, only the time).
fn tan_of(angle_rad: f64) -> f64 {
    thread_local! {
        static LAST: std::cell::Cell<Option<(u64, f64)>> = const { std::cell::Cell::new(None) };
    }
    LAST.with(|last| match last.get() {
        Some((bits, tan)) if bits == angle_rad.to_bits() => tan,
        _ => {
            let tan = angle_rad.tan();
            last.set(Some((angle_rad.to_bits(), tan)));
            tan
        }
    })
}

/// The terms of [`BekkerSoil::bulldozing_resistance_n`] that depend on the friction angle
/// alone (bearing-capacity factors, the rupture distance's ratio, the wedge's tangent): one
/// soil's are computed once and reused, since the force law asks for them every physics
/// step of every wheel.
#[derive(Debug, Clone, Copy, PartialEq)]
struct BulldozingFactors {
    phi_bits: u64,
    sin_phi: f64,
    cos_phi: f64,
    k_c: f64,
    k_gamma: f64,
    rupture_per_m: f64,
    tan_wedge: f64,
}

impl BulldozingFactors {
    fn compute(phi: f64) -> Self {
        let (quarter, half_phi) = (std::f64::consts::FRAC_PI_4, phi / 2.0);
        let tan_phi = phi.tan();
        let (sin_phi, cos_phi) = phi.sin_cos();
        let cos2 = cos_phi * cos_phi;
        let n_q = (std::f64::consts::PI * tan_phi).exp() * (quarter + half_phi).tan().powi(2);
        let (n_c, k_gamma) = if tan_phi < 1e-9 {
            (2.0 + std::f64::consts::PI, 4.0 * (n_q + 1.0) + 1.0)
        } else {
            let n_gamma = 2.0 * (n_q + 1.0) * tan_phi;
            (
                (n_q - 1.0) / tan_phi,
                (2.0 * n_gamma / tan_phi + 1.0) * cos2,
            )
        };
        BulldozingFactors {
            phi_bits: phi.to_bits(),
            sin_phi,
            cos_phi,
            k_c: (n_c - tan_phi) * cos2,
            k_gamma,
            rupture_per_m: (quarter - half_phi).tan().powi(2),
            tan_wedge: (quarter + half_phi).tan(),
        }
    }

    /// The factors of `phi`, from this thread's last computation when the angle is the
    /// same (a pure function of `phi`: the memo changes no result, only the time).
    fn of(phi: f64) -> Self {
        thread_local! {
            static LAST: std::cell::Cell<Option<BulldozingFactors>> =
                const { std::cell::Cell::new(None) };
        }
        LAST.with(|last| match last.get() {
            Some(f) if f.phi_bits == phi.to_bits() => f,
            _ => {
                let f = Self::compute(phi);
                last.set(Some(f));
                f
            }
        })
    }
}

/// The Janosi–Hanamoto bracket for a contact whose shear displacement grows linearly from 0 at
/// the front to `j` at the rear: the mean of `1 − e^(−x/K)` over `0..j`,
/// `1 − K/j · (1 − e^(−j/K))`; odd in `j`, 0 at `j = 0` (series `j/2K − j²/6K²` near 0), tends
/// to 1 as `j → ∞`. `K` is guarded to at least 1 nm.
pub fn janosi_hanamoto_factor(shear_displacement_m: f64, k_m: f64) -> f64 {
    if !shear_displacement_m.is_finite() {
        return if shear_displacement_m.is_nan() {
            0.0
        } else {
            shear_displacement_m.signum()
        };
    }
    let k = if k_m.is_finite() { k_m.max(1e-9) } else { 1e-9 };
    let x = (shear_displacement_m / k).abs();
    let f = if x < 1e-4 {
        x / 2.0 - x * x / 6.0 + x * x * x / 24.0
    } else {
        // 1 − e^(−x) = −expm1(−x), accurate for small x.
        1.0 - (-(-x).exp_m1()) / x
    };
    f.clamp(0.0, 1.0).copysign(shear_displacement_m)
}

/// Contact length of a rigid wheel of diameter `diameter_m` sunk `sinkage_m` into soil that does
/// not spring back: the horizontal projection of the front arc, exact chord
/// `l = √(D z − z²)` with `z` clamped to `[0, D/2]` (so `l ≤ D/2`), m.
pub fn contact_length_m(sinkage_m: f64, diameter_m: f64) -> f64 {
    let d = if diameter_m.is_finite() {
        diameter_m.max(0.0)
    } else {
        0.0
    };
    let z = crate::error::sanitize(sinkage_m, 0.0, d / 2.0);
    (d * z - z * z).max(0.0).sqrt()
}

fn default_firm_friction_coeff() -> f64 {
    0.8
}
fn default_firm_rolling_resistance_coeff() -> f64 {
    0.03
}
fn default_firm_cornering_stiffness_per_rad() -> f64 {
    5.0
}
fn default_firm_longitudinal_stiffness() -> f64 {
    8.0
}
fn default_contact_stiffness_n_per_m() -> f64 {
    200_000.0
}
fn default_contact_damping_n_s_per_m() -> f64 {
    5_000.0
}
fn default_soft_layer_depth_m() -> f64 {
    0.175
}

/// What a wheel stands on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub enum Ground {
    /// Firm ground such as the asphalt the paper's preliminary tests ran on: a stiff
    /// spring–damper normal contact and a linear-then-saturating (at `μN`) tyre.
    Firm {
        /// Peak coefficient of adhesion `μ`. Source: Wong (2008), peak adhesion of tyres on
        /// dry asphalt 0.8–0.9; lower end taken for lugged rubber wheels.
        #[serde(default = "default_firm_friction_coeff")]
        friction_coeff: f64,
        /// Rolling resistance coefficient (resistance / load). Assumption: 0.03, of the order of
        /// rubber tyres on a hard surface, taken a little high for small lugged wheels; not
        /// measured for the PZ60.
        #[serde(default = "default_firm_rolling_resistance_coeff")]
        rolling_resistance_coeff: f64,
        /// Cornering stiffness per unit load, 1/rad (lateral force = this × N × tan α before
        /// saturation). Assumption: 5 /rad; no measured value for transplanter lug wheels
        /// (domain-notes: "not found"); with it the firm-ground lateral force saturates at
        /// `μ N` near 9° of slip angle.
        #[serde(default = "default_firm_cornering_stiffness_per_rad")]
        cornering_stiffness_per_rad: f64,
        /// Longitudinal slip stiffness per unit load (force = this × N × slip before
        /// saturation). Assumption: 8, i.e. `μ` reached near 10 % slip.
        #[serde(default = "default_firm_longitudinal_stiffness")]
        longitudinal_stiffness: f64,
        /// Vertical contact stiffness, N/m. Assumption: 200 kN/m, of the order of a small
        /// agricultural tyre's vertical stiffness; with ~240 kg per rear wheel the contact
        /// frequency is ≈ 4.6 Hz, `ω·dt ≈ 0.14` at 200 Hz (stable).
        #[serde(default = "default_contact_stiffness_n_per_m")]
        stiffness_n_per_m: f64,
        /// Vertical contact damping, N·s/m. Assumption: 5 kN·s/m, a damping ratio ≈ 0.36 for a
        /// 240 kg wheel share on 200 kN/m; `c·dt/m ≈ 0.1` at 200 Hz.
        #[serde(default = "default_contact_damping_n_s_per_m")]
        damping_n_s_per_m: f64,
    },
    /// A puddled paddy: soft soil of Bekker parameters `soil` over a firm hardpan.
    Paddy {
        /// The soft (puddled) layer's soil.
        #[serde(default)]
        soil: BekkerSoil,
        /// Depth of the hardpan (plough pan) below the soil surface, m. Source: domain-notes,
        /// hardpan 15–20 cm down (IRRI glossary; Kukal et al.); the middle, 0.175 m, by default.
        #[serde(default = "default_soft_layer_depth_m")]
        soft_layer_depth_m: f64,
        /// Stiffness of the hardpan floor, N/m. Assumption: 200 kN/m, the same as firm ground
        /// (the wheel's own compliance dominates once it stands on the hardpan).
        #[serde(default = "default_contact_stiffness_n_per_m")]
        hardpan_stiffness_n_per_m: f64,
        /// Damping of the hardpan floor, N·s/m. Assumption: 5 kN·s/m, as firm ground.
        #[serde(default = "default_contact_damping_n_s_per_m")]
        hardpan_damping_n_s_per_m: f64,
        /// Friction coefficient of the lugged wheel on the hardpan: the share of the load
        /// the hardpan carries gives shear strength `μ_h · N_hardpan` (the lugs bite into
        /// the plough pan), the soft layer's share `A c + N_soil tan φ`. Assumption: 0.6, a
        /// friction angle of about 31° for a compacted clay pan; transplanters get their
        /// traction from the pan, not from the slurry over it.
        #[serde(default = "default_hardpan_friction_coeff")]
        hardpan_friction_coeff: f64,
        /// The same sideways: the lugs are transverse bars, which bite into the pan when
        /// the wheel drives but slide over it, lubricated by the slurry, when the wheel is
        /// pushed sideways. This weak side support is what makes a transplanter turn wide in
        /// flooded paddy (Weise, Nagasaka and Taniwaki 2000). Fitted: 0.45, on the 20° circle
        /// at 0.7 m/s (8 seeds), to the middle of the inferred band 1.5–3 × the geometric
        /// radius (the source says only "much larger"): 0.25 gave 3.6 ×, 0.35 about 3 ×, 0.45
        /// 2.45 × (with the lugs' 30 kPa; CALIBRATION.md).
        #[serde(default = "default_hardpan_lateral_friction_coeff")]
        hardpan_lateral_friction_coeff: f64,
        /// Unit weight `γ` of the puddled slurry, N/m³, for the bulldozing resistance
        /// ([`BekkerSoil::bulldozing_resistance_n`]). Assumption: 15 kN/m³, a saturated
        /// puddled clay of bulk density ≈ 1.5 t/m³ (water content near the liquid limit;
        /// not measured for a particular field).
        #[serde(default = "default_slurry_unit_weight_n_per_m3")]
        slurry_unit_weight_n_per_m3: f64,
        /// Cohesion of the hardpan that the lugs shear when they bite into it, Pa: the
        /// driving wheel's thrust gains `c_pan · b · l` while the pan carries load (the lugs'
        /// action on the hardpan; sideways the transverse lugs slide and gain nothing).
        /// Fitted: 30 kPa, within the 25–50 kPa of a stiff intact clay (no measurement for a
        /// plough pan was found). Fitted on one observation: machines finish their rows in
        /// working fields. At 10 and 20 kPa the paper's rows stall in deep or strong patches
        /// of the soil fields (7 and 1 of 16 seeds at every speed, where the slurry's
        /// bulldozing resistance outgrows the pan's friction); at 30 kPa none of 48 does
        /// (CALIBRATION.md).
        #[serde(default = "default_hardpan_lug_cohesion_pa")]
        hardpan_lug_cohesion_pa: f64,
    },
}

fn default_hardpan_lug_cohesion_pa() -> f64 {
    30_000.0
}

fn default_slurry_unit_weight_n_per_m3() -> f64 {
    15_000.0
}

fn default_hardpan_friction_coeff() -> f64 {
    0.6
}

fn default_hardpan_lateral_friction_coeff() -> f64 {
    0.45
}

impl Default for Ground {
    /// [`Ground::paddy`] with the default soil (clayey soil, Thailand, 55 % moisture).
    fn default() -> Self {
        Self::paddy(BekkerSoil::default())
    }
}

impl Ground {
    /// Dry asphalt with the documented firm-ground defaults.
    pub fn asphalt() -> Self {
        Ground::Firm {
            friction_coeff: default_firm_friction_coeff(),
            rolling_resistance_coeff: default_firm_rolling_resistance_coeff(),
            cornering_stiffness_per_rad: default_firm_cornering_stiffness_per_rad(),
            longitudinal_stiffness: default_firm_longitudinal_stiffness(),
            stiffness_n_per_m: default_contact_stiffness_n_per_m(),
            damping_n_s_per_m: default_contact_damping_n_s_per_m(),
        }
    }

    /// A paddy of the given soil with the documented hardpan defaults (hardpan 0.175 m down).
    pub fn paddy(soil: BekkerSoil) -> Self {
        Ground::Paddy {
            soil,
            soft_layer_depth_m: default_soft_layer_depth_m(),
            hardpan_stiffness_n_per_m: default_contact_stiffness_n_per_m(),
            hardpan_damping_n_s_per_m: default_contact_damping_n_s_per_m(),
            hardpan_friction_coeff: default_hardpan_friction_coeff(),
            hardpan_lateral_friction_coeff: default_hardpan_lateral_friction_coeff(),
            slurry_unit_weight_n_per_m3: default_slurry_unit_weight_n_per_m3(),
            hardpan_lug_cohesion_pa: default_hardpan_lug_cohesion_pa(),
        }
    }

    /// Whether this is a flooded paddy (the floats are lowered, the rear differential
    /// locked) rather than firm ground.
    pub fn is_paddy(&self) -> bool {
        matches!(self, Ground::Paddy { .. })
    }

    /// Depth of the hardpan below the soil surface, m; `None` on firm ground.
    pub fn hardpan_depth_m(&self) -> Option<f64> {
        match self {
            Ground::Firm { .. } => None,
            Ground::Paddy {
                soft_layer_depth_m, ..
            } => Some(*soft_layer_depth_m),
        }
    }

    /// Check the parameters.
    pub fn validate(&self) -> Result<(), ParamError> {
        match self {
            Ground::Firm {
                friction_coeff,
                rolling_resistance_coeff,
                cornering_stiffness_per_rad,
                longitudinal_stiffness,
                stiffness_n_per_m,
                damping_n_s_per_m,
            } => {
                check_non_negative("friction_coeff", *friction_coeff)?;
                check_non_negative("rolling_resistance_coeff", *rolling_resistance_coeff)?;
                check_non_negative("cornering_stiffness_per_rad", *cornering_stiffness_per_rad)?;
                check_non_negative("longitudinal_stiffness", *longitudinal_stiffness)?;
                check_positive("stiffness_n_per_m", *stiffness_n_per_m)?;
                check_non_negative("damping_n_s_per_m", *damping_n_s_per_m)
            }
            Ground::Paddy {
                soil,
                soft_layer_depth_m,
                hardpan_stiffness_n_per_m,
                hardpan_damping_n_s_per_m,
                hardpan_friction_coeff,
                hardpan_lateral_friction_coeff,
                slurry_unit_weight_n_per_m3,
                hardpan_lug_cohesion_pa,
            } => {
                soil.validate()?;
                check_non_negative("hardpan_lug_cohesion_pa", *hardpan_lug_cohesion_pa)?;
                check_non_negative("slurry_unit_weight_n_per_m3", *slurry_unit_weight_n_per_m3)?;
                check_non_negative(
                    "hardpan_lateral_friction_coeff",
                    *hardpan_lateral_friction_coeff,
                )?;
                check_non_negative("soft_layer_depth_m", *soft_layer_depth_m)?;
                check_positive("hardpan_stiffness_n_per_m", *hardpan_stiffness_n_per_m)?;
                check_non_negative("hardpan_damping_n_s_per_m", *hardpan_damping_n_s_per_m)?;
                check_non_negative("hardpan_friction_coeff", *hardpan_friction_coeff)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tangent_memo_is_tan_bit_for_bit() {
        // Alternating angles: every call after the first of a run hits or replaces the memo.
        for phi in [
            0.1745,
            0.1745,
            0.3,
            0.1745,
            0.0,
            -0.0,
            1.5,
            1.5,
            f64::NAN,
            0.3,
        ] {
            assert_eq!(tan_of(phi).to_bits(), phi.tan().to_bits(), "{phi}");
        }
    }
}
