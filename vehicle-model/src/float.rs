//! The planting unit's floats: skids behind the rear axle that slide on the mud.
//!
//! A riding transplanter carries its planting unit on a hydraulic lift; in the field the
//! unit is lowered until its floats rest on the puddled surface, and the lift's float
//! control keeps their contact pressure. The floats therefore carry a share of the machine's
//! weight at a point behind the rear axle and drag on the mud with the sliding law
//! `F = −μ_f N v/|v|` (Coulomb sliding, the same in every direction; regularised below
//! `v_reg` like the tyres: `F = −μ_f N v / max(|v|, v_reg)`). Sideways this drag resists the
//! yaw of a turning machine, as the tail of the unit swings out.

use serde::{Deserialize, Serialize};

use crate::error::{check, check_non_negative, ParamError};

/// The floats of the planting unit.
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FloatParams {
    /// Share of the machine's weight the floats carry while lowered (0 lifts the unit).
    /// Assumption: 0.07 (about 50 kg of a 700 kg machine). A riding machine hangs its
    /// planting unit on the hydraulic lift, so its floats carry far less than the 50–65 %
    /// Ichikawa et al. (1972, J. JSAM 34(3):220–227) measured on a walking machine, where the
    /// float is the main support; no measurement for a riding machine was found.
    pub load_share: f64,
    /// Distance of the floats' centre of pressure behind the rear axle, m.
    /// Assumption: 0.8 m, the planting unit of a 6-row riding machine hangs behind the rear
    /// wheels; the float pressure peaks 40–50 cm from the float's rear (the Korean
    /// float-pressure study in the paddy-physics notes §0).
    pub behind_rear_axle_m: f64,
    /// Sliding-resistance coefficient of the floats on puddled mud (drag / float load).
    /// Source: Ichikawa et al. (1972) measured 0.15–0.42 in puddled fields; the middle,
    /// 0.28, is taken (they did not report how it depends on speed).
    pub sliding_coeff: f64,
}

impl Default for FloatParams {
    fn default() -> Self {
        FloatParams {
            load_share: 0.07,
            behind_rear_axle_m: 0.8,
            sliding_coeff: 0.28,
        }
    }
}

impl FloatParams {
    /// Check the parameters (`0 ≤ share < 1`, distance and coefficient ≥ 0).
    pub fn validate(&self) -> Result<(), ParamError> {
        check(
            "floats.load_share",
            self.load_share,
            self.load_share.is_finite() && (0.0..1.0).contains(&self.load_share),
            "must be in [0, 1)",
        )?;
        check_non_negative("floats.behind_rear_axle_m", self.behind_rear_axle_m)?;
        check_non_negative("floats.sliding_coeff", self.sliding_coeff)
    }

    /// The floats' load for a machine of weight `weight_n`, N.
    pub fn load_n(&self, weight_n: f64) -> f64 {
        (self.load_share * weight_n).max(0.0)
    }

    /// The drag on floats carrying `load_n` that slide with the horizontal velocity
    /// `(vx, vy)`, N, `−μ_f N v / max(|v|, v_reg)`: opposite to the motion, of magnitude
    /// `μ_f N` above `v_reg` and linear in the velocity below it.
    pub fn drag_n(&self, load_n: f64, vx_mps: f64, vy_mps: f64, v_reg_mps: f64) -> (f64, f64) {
        let speed = vx_mps.hypot(vy_mps);
        if !speed.is_finite() || speed == 0.0 {
            return (0.0, 0.0);
        }
        let k = -self.sliding_coeff.max(0.0) * load_n.max(0.0) / speed.max(v_reg_mps.max(1e-9));
        (k * vx_mps, k * vy_mps)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drag_is_mu_n_against_the_motion_above_the_regularisation() {
        let f = FloatParams::default();
        let (fx, fy) = f.drag_n(500.0, 0.3, -0.4, 0.01);
        assert!((fx.hypot(fy) - 0.28 * 500.0).abs() < 1e-9);
        assert!((fx / fy - 0.3 / -0.4).abs() < 1e-12 && fx < 0.0);
    }

    #[test]
    fn drag_is_linear_below_the_regularisation_and_zero_at_rest() {
        let f = FloatParams::default();
        let (fx, _) = f.drag_n(500.0, 0.005, 0.0, 0.01);
        assert!((fx + 0.28 * 500.0 * 0.5).abs() < 1e-9);
        assert_eq!(f.drag_n(500.0, 0.0, 0.0, 0.01), (0.0, 0.0));
    }

    #[test]
    fn a_share_of_one_is_refused() {
        let f = FloatParams {
            load_share: 1.0,
            ..FloatParams::default()
        };
        assert!(f.validate().is_err());
    }
}
