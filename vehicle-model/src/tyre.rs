//! The wheel–ground force element.
//!
//! Each physics step the simulator casts a ray per wheel, fills a [`WheelContactState`] (sinkage
//! below the soil surface, penetration below the hardpan, their rates, the contact-point velocity
//! in the wheel's heading frame and how the wheel is driven) and calls [`Tyre::forces`]. The
//! answer, [`WheelForces`], is in the wheel frame: `normal_n` along the ground normal (up),
//! `long_n` along the wheel's heading, `lat_n` along the same lateral axis as `v_lat_mps`.
//!
//! # Laws
//!
//! **Normal force.** On a [`Ground::Paddy`] the soft layer carries the Bekker load
//! `W(z)` ([`BekkerSoil::load_at_sinkage_n`]) at the soil sinkage `z = sinkage − max(0,
//! hardpan penetration)` — the soil can be compressed only down to the hardpan — times a
//! Hunt–Crossley damping factor `(1 + λ ż)` (clamped at ≥ 0, so the soil never pulls):
//! `N_soil = W(z) · max(0, 1 + λ ż)`. This damping is proportional to the load, so it vanishes
//! smoothly at touch-down and its damping ratio does not depend on the mass on the wheel:
//! linearised about the static sinkage `z₀`, `ζ = λ √(g z₀ / (2(2n+1)))`, ≈ 0.6 for the default
//! soil and rear wheel with `λ = 2 s/m` (see [`TyreModelParams::soil_damping_s_per_m`]). When
//! the wheel's lowest point goes below the hardpan, a stiff spring–damper
//! `N_hardpan = max(0, k p + c ṗ)` carries the rest: the hardpan is a firm floor. On
//! [`Ground::Firm`] the normal force is `max(0, k s + c ṡ)`.
//!
//! **Slip, regularised at low speed.** With `u` the rim speed (`ωr` of a driven wheel, `v_long`
//! of a free one) and `v = v_long`, the denominator `d = max(|u|, |v|, v_reg)` gives the
//! longitudinal slip `i = (u − v)/d` (Wong's driving slip `1 − v/ωr` when driving, the skid
//! `(ωr − v)/v` when braking, `−1` for a locked wheel sliding) and the lateral slip
//! `tan α = v_lat / d`. Below `v_reg` ([`TyreModelParams::low_speed_regularisation_mps`]) both
//! become stiff linear functions of the slip *velocity*, so at zero speed the forces are
//! continuous and zero, and a creep of `v_reg` already mobilises (nearly) the full shear strength:
//! a standing machine with `ωr = 0` on a slope is held by the soil (see the tests). That region is
//! stiff for an explicit integrator; the simulator limits such forces with
//! [`cap_force_to_stop`].
//!
//! **Shear forces on paddy** (Janosi–Hanamoto, combined slip). The soil element entering the
//! contact at the front is displaced by `x·(i, −tan α)` when it is `x` behind the entry point; at
//! the rear (`x = l`, contact length [`crate::soil::contact_length_m`] of the geometric sinkage)
//! the displacement is `j = l·|(i, tan α)|`. The resultant shear force is the Janosi–Hanamoto
//! `F = (A c + N tan φ) · [1 − K/j (1 − e^(−j/K))]` with `A = b l`, directed along `(i, −tan α)`.
//! For pure slip this is exactly the textbook `F(i)`, and for pure side slip the same form with
//! `tan α` in place of `i`; combined, the resultant can never exceed the shear strength (a
//! friction circle). The strength is the soft layer's `A c + N_soil tan φ` plus, where the
//! wheel stands on the hardpan, the pan's friction `μ_h N_hardpan` and the lugs' shear of the
//! pan `c_pan A` (while the pan carries load). Sideways the pan gives only its lateral
//! friction `μ_lat N_hardpan` and no lug term: the lateral force is scaled by the side limit
//! over the shear limit (a friction ellipse).
//!
//! **Rolling (motion) resistance.** On paddy, Bekker's compaction resistance `R_c(z)` of the soil
//! sinkage plus his bulldozing resistance `R_b(z)` of the slurry pushed ahead of the wheel
//! ([`BekkerSoil::bulldozing_resistance_n`], with the slurry's unit weight);
//! on firm ground `f_r N`. It opposes `v_long`, regularised as `R · clamp(v_long / v_reg, −1, 1)`,
//! and is included in `long_n` (it is also reported as a magnitude in `rolling_resistance_n`).
//! A free wheel gets rolling resistance only, longitudinally.
//!
//! **Firm ground.** Linear slip stiffnesses, `F_x = C_x N i`, `F_y = −C_α N tan α`, with the
//! resultant saturated at `μ N` (friction circle).
//!
//! # Why a transplanter turns wide in flooded paddy
//!
//! Weise, Nagasaka & Taniwaki (2000, J. Agric. Eng. Res. 77(2):233–237) measured turns much
//! wider than the geometric `L / tan δ` and put it down to the tyres' poor lateral support. In
//! this model the widening comes from the rear axle, locked in the field: in a turn its inner
//! wheel drives and its outer one skids, a yaw moment against the turn that the wheels' weak
//! side support on the slurry-covered pan (`μ_lat` against the lugs' longitudinal grip) lets
//! through as slip angles. With the differential open the 20° circle is within about 1 % of
//! the geometry (CALIBRATION.md).
//!
//! Not modelled: bulldozing of the rut wall by a side-slipping wheel, tyre self-aligning
//! moment, multi-pass soil hardening.

use serde::{Deserialize, Serialize};

use crate::error::{check_positive, sanitize, ParamError};
use crate::soil::{contact_length_m, janosi_hanamoto_factor, BekkerSoil, Ground};

/// Speed envelope applied to every velocity input, m/s: values beyond ±100 m/s are clamped.
/// Assumption: far above anything a transplanter does, so it never acts in normal use; it only
/// guarantees finite outputs for absurd (but finite) inputs.
pub const SPEED_ENVELOPE_MPS: f64 = 100.0;

/// How a wheel's rotation is set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Drive {
    /// Free rolling (the front wheel): its rim speed equals the ground speed, no slip.
    Free,
    /// Driven by the hydrostatic transmission to a rim speed `ωr` (the rear wheels); `0` holds
    /// the wheel still.
    Speed {
        /// Rim speed `ω r`, m/s, positive forward.
        rim_speed_mps: f64,
    },
}

/// The state of one wheel's contact, filled by the simulator each step.
///
/// From a ray cast giving the wheel centre's heights above the soil surface `h_s` and above the
/// hardpan `h_p` (measured along the ground normal): `sinkage_m = r − h_s`,
/// `hardpan_penetration_m = r − h_p`, and the rates are `−dh_s/dt`, `−dh_p/dt`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelContactState {
    /// Depth of the wheel's lowest point below the soil surface, m; `< 0` when airborne.
    pub sinkage_m: f64,
    /// Rate of `sinkage_m`, m/s, positive sinking deeper.
    pub sinkage_rate_mps: f64,
    /// How far the wheel's lowest point is below the hardpan surface, m; `≤ 0` when above it.
    /// Ignored on firm ground.
    pub hardpan_penetration_m: f64,
    /// Rate of `hardpan_penetration_m`, m/s, positive going deeper. Ignored on firm ground.
    pub hardpan_penetration_rate_mps: f64,
    /// Contact-point velocity along the wheel's heading, m/s.
    pub v_long_mps: f64,
    /// Contact-point velocity across the wheel's heading, m/s (either lateral axis; `lat_n` is
    /// reported on the same axis).
    pub v_lat_mps: f64,
    /// How the wheel is driven.
    pub drive: Drive,
}

/// Forces on the wheel from the ground, in the wheel frame, and diagnostics.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct WheelForces {
    /// Normal force along the ground normal, up, N (≥ 0).
    pub normal_n: f64,
    /// Net longitudinal force along the wheel's heading, N: traction minus rolling resistance.
    pub long_n: f64,
    /// Lateral force on the same axis as `v_lat_mps`, N (opposes side slip).
    pub lat_n: f64,
    /// Regularised longitudinal slip `i = (u − v)/max(|u|, |v|, v_reg)` (0 for a free wheel).
    pub slip: f64,
    /// Regularised slip angle `atan(v_lat / max(|u|, |v|, v_reg))`, rad.
    pub slip_angle_rad: f64,
    /// Magnitude of the rolling resistance (compaction and bulldozing on paddy), N; its
    /// signed value is in `long_n`.
    pub rolling_resistance_n: f64,
    /// Gross thrust along the heading, N: the shear (traction) part of `long_n`, before the
    /// rolling resistance. The drive torque is `thrust_n · r`, so an open differential
    /// shares it equally between the rear wheels.
    pub thrust_n: f64,
    /// Shear-force limit used: `A c + N_soil tan φ + μ_h N_hardpan` on paddy, `μ N` on
    /// firm ground, N.
    pub shear_limit_n: f64,
    /// Side-force limit: on paddy the pan's share uses its lateral friction instead, N.
    pub side_limit_n: f64,
    /// Contact length used for the shear law, m (0 on firm ground).
    pub contact_length_m: f64,
    /// Sinkage into the soft layer used for the Bekker terms, m (0 on firm ground).
    pub soil_sinkage_m: f64,
}

/// Numerical parameters of the contact model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct TyreModelParams {
    /// Speed below which slips become linear in the slip velocity, m/s.
    /// Assumption: 0.01 m/s, a thirtieth of the paper's slowest working speed (0.3 m/s), so it
    /// never changes the forces at working speeds, yet a 1 cm/s creep of a held wheel mobilises
    /// ~90 % of the soil's shear strength.
    pub low_speed_regularisation_mps: f64,
    /// Hunt–Crossley damping factor `λ` of the soft soil, s/m (`N = W(z)(1 + λ ż)`).
    /// Assumption: 2 s/m, chosen for a damping ratio `ζ = λ √(g z₀/(2(2n+1)))` of about 0.6 for
    /// the default soil and rear wheel (z₀ ≈ 4 cm), ≈ 1 for the softer clays, and an explicit
    /// damping term `λ g dt ≈ 0.1` at 200 Hz: stable.
    pub soil_damping_s_per_m: f64,
}

impl Default for TyreModelParams {
    fn default() -> Self {
        Self {
            low_speed_regularisation_mps: 0.01,
            soil_damping_s_per_m: 2.0,
        }
    }
}

impl TyreModelParams {
    /// Check the parameters (`v_reg > 0`, `λ ≥ 0`).
    pub fn validate(&self) -> Result<(), ParamError> {
        check_positive(
            "low_speed_regularisation_mps",
            self.low_speed_regularisation_mps,
        )?;
        crate::error::check_non_negative("soil_damping_s_per_m", self.soil_damping_s_per_m)
    }
}

/// One wheel's force element: its size and the contact model parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tyre {
    /// Wheel radius, m.
    pub radius_m: f64,
    /// Wheel width in contact with the soil, m.
    pub width_m: f64,
    /// Contact model parameters.
    pub model: TyreModelParams,
}

fn speed(x: f64) -> f64 {
    sanitize(x, -SPEED_ENVELOPE_MPS, SPEED_ENVELOPE_MPS)
}

impl Tyre {
    /// A tyre of the given size with default contact parameters.
    pub fn new(radius_m: f64, width_m: f64) -> Self {
        Self {
            radius_m,
            width_m,
            model: TyreModelParams::default(),
        }
    }

    /// Wheel diameter `D = 2r`, m (guarded to ≥ 1 mm).
    pub fn diameter_m(&self) -> f64 {
        let r = if self.radius_m.is_finite() {
            self.radius_m
        } else {
            0.0
        };
        (2.0 * r).max(1e-3)
    }

    fn width(&self) -> f64 {
        if self.width_m.is_finite() {
            self.width_m.max(1e-4)
        } else {
            1e-4
        }
    }

    /// Forces from the ground `ground` on a wheel in contact state `state` (see the module
    /// documentation for the laws). Never panics; finite for any finite input.
    pub fn forces(&self, ground: &Ground, state: &WheelContactState) -> WheelForces {
        self.forces_in(ground, state, 1.0)
    }

    /// [`Self::forces`] where the soft layer's strength is `soil_strength` times the
    /// ground's (the field's spatial variability at the wheel's contact point; see
    /// [`BekkerSoil::scaled`]). Ignored on firm ground.
    pub fn forces_in(
        &self,
        ground: &Ground,
        state: &WheelContactState,
        soil_strength: f64,
    ) -> WheelForces {
        self.forces_of(ground, state, soil_strength, None).0
    }

    /// [`Self::forces_in`] and the gross thrust the wheel would have driven at
    /// `rim_speed_mps` instead (the `thrust_n` of `forces_in` with that drive, bit for bit):
    /// what a differential needs for its thrust's slope in the rim speed. Only the slips
    /// depend on the rim speed, so the second thrust reuses the normal force, the contact
    /// length and the shear limits, and costs one shear law.
    pub fn forces_and_thrust_at(
        &self,
        ground: &Ground,
        state: &WheelContactState,
        soil_strength: f64,
        rim_speed_mps: f64,
    ) -> (WheelForces, f64) {
        let (f, thrust) = self.forces_of(ground, state, soil_strength, Some(rim_speed_mps));
        (f, thrust.unwrap_or(0.0))
    }

    /// The force laws; with `other_rim_mps`, also the gross thrust of the wheel driven at that
    /// rim speed.
    fn forces_of(
        &self,
        ground: &Ground,
        state: &WheelContactState,
        soil_strength: f64,
        other_rim_mps: Option<f64>,
    ) -> (WheelForces, Option<f64>) {
        let d = self.diameter_m();
        let b = self.width();
        let v_reg = if self.model.low_speed_regularisation_mps.is_finite() {
            self.model.low_speed_regularisation_mps.max(1e-6)
        } else {
            1e-6
        };

        let s = sanitize(state.sinkage_m, -d, d);
        let s_rate = speed(state.sinkage_rate_mps);
        let v_x = speed(state.v_long_mps);
        let v_y = speed(state.v_lat_mps);

        // The longitudinal slip and the slip angle's tangent of a wheel turning at `rim`.
        let slips = |rim: f64, driven: bool| {
            let denom = rim.abs().max(v_x.abs()).max(v_reg);
            let slip = if driven { (rim - v_x) / denom } else { 0.0 };
            (slip, v_y / denom)
        };
        let (rim, driven) = match state.drive {
            Drive::Free => (v_x, false),
            Drive::Speed { rim_speed_mps } => (speed(rim_speed_mps), true),
        };
        let (slip, tan_alpha) = slips(rim, driven);
        let slip_angle_rad = tan_alpha.atan();
        // Direction of motion for the rolling resistance, linear below v_reg.
        let motion = (v_x / v_reg).clamp(-1.0, 1.0);

        let mut out = WheelForces {
            slip,
            slip_angle_rad,
            ..WheelForces::default()
        };

        let c = ContactInputs {
            d,
            b,
            s,
            s_rate,
            slip,
            tan_alpha,
            motion,
            other_slips: other_rim_mps.map(|r| slips(speed(r), true)),
        };
        let other_thrust = match ground {
            Ground::Firm { .. } => firm_forces(ground, &c, &mut out),
            Ground::Paddy { .. } => self.paddy_forces(ground, state, &c, soil_strength, &mut out),
        };
        (out, other_thrust)
    }

    /// The paddy laws of [`Self::forces_of`] (see the module documentation) into `out`, and
    /// the gross thrust at `c.other_slips`; `ground` is the paddy one the caller matched
    /// (another leaves `out` as it is).
    fn paddy_forces(
        &self,
        ground: &Ground,
        state: &WheelContactState,
        c: &ContactInputs,
        soil_strength: f64,
        out: &mut WheelForces,
    ) -> Option<f64> {
        let Ground::Paddy {
            soil,
            hardpan_stiffness_n_per_m,
            hardpan_damping_n_s_per_m,
            hardpan_friction_coeff,
            hardpan_lateral_friction_coeff,
            slurry_unit_weight_n_per_m3,
            hardpan_lug_cohesion_pa,
            ..
        } = ground
        else {
            return None;
        };
        let &ContactInputs {
            d,
            b,
            s,
            s_rate,
            slip,
            tan_alpha,
            motion,
            other_slips,
        } = c;
        let scaled;
        let soil = if soil_strength == 1.0 {
            soil
        } else {
            scaled = soil.scaled(soil_strength);
            &scaled
        };
        let p = sanitize(state.hardpan_penetration_m, -d, d);
        let p_rate = speed(state.hardpan_penetration_rate_mps);
        let on_hardpan = p > 0.0;
        let z = (s - p.max(0.0)).clamp(0.0, d);
        let z_rate = if on_hardpan { s_rate - p_rate } else { s_rate };

        let lambda = self.model.soil_damping_s_per_m.max(0.0);
        let n_soil = if z > 0.0 {
            soil.load_at_sinkage_n(z, d, b) * (1.0 + lambda * z_rate).max(0.0)
        } else {
            0.0
        };
        let n_hardpan = if on_hardpan {
            (hardpan_stiffness_n_per_m * p + hardpan_damping_n_s_per_m * p_rate).max(0.0)
        } else {
            0.0
        };
        let normal = (n_soil + n_hardpan).min(f64::MAX);

        let l = contact_length_m(s, d);
        let soil_limit = soil.max_thrust_n(b * l, n_soil);
        // The lugs that reach the pan shear it over the contact: its cohesion on the
        // lug tips' plane, as long as the pan carries load.
        let lug = if n_hardpan > 0.0 {
            hardpan_lug_cohesion_pa.max(0.0) * b * l
        } else {
            0.0
        };
        let limit = soil_limit + hardpan_friction_coeff.max(0.0) * n_hardpan + lug;
        let side_limit = soil_limit + hardpan_lateral_friction_coeff.max(0.0) * n_hardpan;
        let (fx, fy) = paddy_shear(soil, limit, l, slip, tan_alpha);
        // A friction ellipse: sideways the weaker support of the pan bounds the force.
        let fy = if limit > 0.0 {
            fy * side_limit / limit
        } else {
            0.0
        };
        let rr = soil.compaction_resistance_n(z, b)
            + soil.bulldozing_resistance_n(z, d, b, *slurry_unit_weight_n_per_m3);
        out.normal_n = normal;
        out.long_n = fx - rr * motion;
        out.thrust_n = fx;
        out.lat_n = fy;
        out.rolling_resistance_n = rr;
        out.shear_limit_n = limit;
        out.side_limit_n = side_limit;
        out.contact_length_m = l;
        out.soil_sinkage_m = z;
        other_slips.map(|(slip, tan_alpha)| paddy_shear(soil, limit, l, slip, tan_alpha).0)
    }

    /// Static sinkage (depth of the lowest point below the soil surface) at which this wheel
    /// carries `load_n` at rest, m. Firm ground: `W/k`. Paddy: Bekker `z₀(W)` while that is above
    /// the hardpan at depth `h`; otherwise the soil carries `W(h)` and the hardpan spring the
    /// rest: `h + (W − W(h))/k_hardpan`.
    pub fn static_sinkage_m(&self, ground: &Ground, load_n: f64) -> f64 {
        let w = if load_n.is_finite() {
            load_n.max(0.0)
        } else {
            0.0
        };
        match ground {
            Ground::Firm {
                stiffness_n_per_m, ..
            } => w / stiffness_n_per_m.max(f64::MIN_POSITIVE),
            Ground::Paddy {
                soil,
                soft_layer_depth_m,
                hardpan_stiffness_n_per_m,
                ..
            } => {
                let (d, b) = (self.diameter_m(), self.width());
                let h = soft_layer_depth_m.max(0.0);
                let w_h = soil.load_at_sinkage_n(h, d, b);
                if w <= w_h {
                    soil.sinkage_at_load_m(w, d, b)
                } else {
                    h + (w - w_h) / hardpan_stiffness_n_per_m.max(f64::MIN_POSITIVE)
                }
            }
        }
    }

    /// The contact state of this wheel standing still under `load_n` (zero rates and
    /// velocities), e.g. to place the vehicle at the start of a run.
    pub fn static_contact_state(
        &self,
        ground: &Ground,
        load_n: f64,
        drive: Drive,
    ) -> WheelContactState {
        let s = self.static_sinkage_m(ground, load_n);
        let p = match ground.hardpan_depth_m() {
            Some(h) => s - h,
            None => s,
        };
        WheelContactState {
            sinkage_m: s,
            sinkage_rate_mps: 0.0,
            hardpan_penetration_m: p,
            hardpan_penetration_rate_mps: 0.0,
            v_long_mps: 0.0,
            v_lat_mps: 0.0,
            drive,
        }
    }
}

/// What the force laws share of a wheel's contact, sanitised and regularised (see
/// [`Tyre::forces`]).
#[derive(Debug, Clone, Copy)]
struct ContactInputs {
    /// Diameter, m.
    d: f64,
    /// Width, m.
    b: f64,
    /// Sinkage, m.
    s: f64,
    /// Its rate, m/s.
    s_rate: f64,
    /// Longitudinal slip.
    slip: f64,
    /// The slip angle's tangent.
    tan_alpha: f64,
    /// Direction of motion for the rolling resistance, linear below `v_reg`.
    motion: f64,
    /// `(slip, tan_alpha)` of the same wheel driven at another rim speed, whose gross thrust
    /// is asked too.
    other_slips: Option<(f64, f64)>,
}

/// The firm-ground laws of [`Tyre::forces`] (see the module documentation) into `out`, and
/// the gross thrust at `c.other_slips`; `ground` is the firm one the caller matched (another
/// leaves `out` as it is).
fn firm_forces(ground: &Ground, c: &ContactInputs, out: &mut WheelForces) -> Option<f64> {
    let Ground::Firm {
        friction_coeff,
        rolling_resistance_coeff,
        cornering_stiffness_per_rad,
        longitudinal_stiffness,
        stiffness_n_per_m,
        damping_n_s_per_m,
    } = ground
    else {
        return None;
    };
    let &ContactInputs {
        s,
        s_rate,
        slip,
        tan_alpha,
        motion,
        other_slips,
        ..
    } = c;
    let normal = if s > 0.0 {
        (stiffness_n_per_m * s + damping_n_s_per_m * s_rate).max(0.0)
    } else {
        0.0
    };
    let limit = friction_coeff.max(0.0) * normal;
    let shear = |slip: f64, tan_alpha: f64| {
        let fx = longitudinal_stiffness * normal * slip;
        let fy = -cornering_stiffness_per_rad * normal * tan_alpha;
        limit_resultant(fx, fy, limit)
    };
    let (fx, fy) = shear(slip, tan_alpha);
    let rr = rolling_resistance_coeff.max(0.0) * normal;
    out.normal_n = normal;
    out.long_n = fx - rr * motion;
    out.thrust_n = fx;
    out.lat_n = fy;
    out.rolling_resistance_n = rr;
    out.shear_limit_n = limit;
    out.side_limit_n = limit;
    other_slips.map(|(slip, tan_alpha)| shear(slip, tan_alpha).0)
}

/// Janosi–Hanamoto combined-slip shear force `(F_x, F_y)` on paddy: resultant
/// `limit · factor(l·|(i, tan α)|, K)` along `(i, −tan α)`.
fn paddy_shear(soil: &BekkerSoil, limit: f64, l: f64, slip: f64, tan_alpha: f64) -> (f64, f64) {
    let sx = slip;
    let sy = -tan_alpha;
    let mag = sx.hypot(sy);
    if mag <= 0.0 || l <= 0.0 || limit <= 0.0 {
        return (0.0, 0.0);
    }
    let f = limit * janosi_hanamoto_factor(l * mag, soil.shear_modulus_k_m);
    (f * sx / mag, f * sy / mag)
}

/// Scale `(fx, fy)` so that its magnitude does not exceed `limit` (friction circle).
fn limit_resultant(fx: f64, fy: f64, limit: f64) -> (f64, f64) {
    let mag = fx.hypot(fy);
    if mag > limit && mag > 0.0 {
        let k = limit / mag;
        (fx * k, fy * k)
    } else {
        (fx, fy)
    }
}

/// Limit a force that opposes a sliding velocity to the one that stops the motion within one
/// explicit step: `|F| ≤ m |v| / dt` when `F·v < 0`; any other force (aiding the motion, or
/// `v = 0`) is returned unchanged, as is everything when `dt ≤ 0`.
///
/// Explicit tyre forces are stiff at low speed (see [`TyreModelParams::low_speed_regularisation_mps`]);
/// without this cap a force computed from this step's velocity overshoots and reverses it, and
/// the wheel chatters. `mass_kg` is the mass the force accelerates (e.g. the wheel's share of the
/// vehicle). To hold a vehicle standing on a slope exactly, pass as `velocity_mps` the velocity
/// predicted after this step's other forces (`v + F_other dt / m`): then the capped force brings
/// it exactly to rest instead of letting it creep at `g sin θ · dt`.
pub fn cap_force_to_stop(force_n: f64, velocity_mps: f64, mass_kg: f64, dt_s: f64) -> f64 {
    let f = if force_n.is_nan() { 0.0 } else { force_n };
    let v = if velocity_mps.is_nan() {
        0.0
    } else {
        velocity_mps
    };
    if f * v >= 0.0 || dt_s.is_nan() || dt_s <= 0.0 {
        return f;
    }
    let m = if mass_kg.is_nan() {
        0.0
    } else {
        mass_kg.max(0.0)
    };
    let limit = m * v.abs() / dt_s;
    f.signum() * f.abs().min(limit)
}
