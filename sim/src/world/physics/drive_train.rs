//! The drive train: four-wheel drive through two differentials, a brake on a rear wheel and
//! free-rolling wheels under a tow. It sets each wheel's [`Drive`] for the step
//! ([`DriveTrain::drives`]) and, from the thrusts the tyres answered, carries the
//! differentials' state to the next step ([`DriveTrain::advance`]).
//!
//! The centre differential turns the front rim at `u + ε` and the rear axle's carrier at
//! `u − ε` (`u` the commanded rim speed) with `ε` such that the front wheel gets the drive
//! torque of one rear wheel (a split of a third, about its share of the load); the rear
//! differential turns them at `u_r ± δ` with `δ` such that both get the same torque. `ε` and
//! `δ` are found by a Newton step per physics step. A brake takes its share of its rear
//! wheel's rim speed and the rear differential gives the difference to the other wheel (one
//! held still, the other turns at twice the carrier).

use super::body::BodyState;
use super::StepInput;
use crate::world::terrain::TerrainQuery;
use vehicle_model::tyre::Drive;
use vehicle_model::vehicle::{BodyPoint, VehicleParams, WheelId};

/// A wheel's rotating mass referred to its rim, `I / r²`, kg, with its share of the drive
/// line. Assumption: 20 kg, a lugged 0.9 m wheel of about 30 kg (`I ≈ m r²/2`) plus the
/// final drive; it only sets how fast the differentials follow a torque difference.
const WHEEL_RIM_MASS_KG: f64 = 20.0;

/// Rim-speed perturbation for the differential's slip stiffness, m/s (a finite difference;
/// assumption: small against working speeds, large against rounding).
pub(super) const DIFF_EPS_MPS: f64 = 1e-4;

/// The differentials and what they carry from step to step.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct DriveTrain {
    /// The rear axle's centre on the chassis: where the ground decides the lock.
    axle: BodyPoint,
    /// The rear differential is locked on paddy ground.
    locked_in_field: bool,
    /// The rear differential's state: half the rim-speed difference of the rear wheels
    /// (left minus right), m/s.
    diff_half_mps: f64,
    /// The centre differential's state: how much faster than the carrier the front rim
    /// turns (the rear axle's mean as much slower), m/s.
    centre_diff_mps: f64,
}

/// The drive train's answer for one step: each wheel's drive, in [`WheelId::ALL`] order,
/// and which differentials are free.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct WheelDrives {
    /// How each wheel turns.
    pub drives: [Drive; 3],
    /// The commanded mean rim speed, m/s.
    rim_speed_mps: f64,
    /// The wheels are driven (no tow).
    driven: bool,
    /// The rear differential is open (driven, no brake, not locked).
    open_diff: bool,
}

impl DriveTrain {
    /// The drive train of `vehicle`, at rest.
    pub fn new(vehicle: &VehicleParams) -> Self {
        DriveTrain {
            axle: BodyPoint {
                right_of_centre_m: 0.0,
                ..vehicle.wheel_centre(WheelId::RearLeft)
            },
            locked_in_field: vehicle.rear_diff_locked_in_field,
            diff_half_mps: 0.0,
            centre_diff_mps: 0.0,
        }
    }

    /// Each wheel's drive for the step with `input`. In the field the rear differential is
    /// locked (both rims at the carrier's speed); a brake then declutches its wheel and the
    /// other keeps the carrier's speed.
    pub fn drives(
        &self,
        input: &StepInput,
        body: &BodyState,
        terrain: &impl TerrainQuery,
    ) -> WheelDrives {
        let rim_speed_mps = input.rim_speed_mps;
        let u_front = rim_speed_mps + self.centre_diff_mps;
        let u_rear = rim_speed_mps - self.centre_diff_mps;
        let braked = input.brake[0] > 0.0 || input.brake[1] > 0.0;
        let axle_at = body.point_m(&self.axle);
        let locked = self.locked_in_field && terrain.ground_at(axle_at.x, axle_at.y).is_paddy();
        let rims = if braked {
            let left = u_rear * (1.0 - input.brake[0]);
            let right = u_rear * (1.0 - input.brake[1]);
            let other = |braked_rim: f64| {
                if locked {
                    u_rear
                } else {
                    2.0 * u_rear - braked_rim
                }
            };
            if input.brake[0] >= input.brake[1] {
                [left, other(left)]
            } else {
                [other(right), right]
            }
        } else if locked {
            [u_rear, u_rear]
        } else {
            let d = self.diff_half_mps;
            [u_rear + d, u_rear - d]
        };
        let driven = !input.free_rolling;
        // A tow lets every wheel roll free.
        let speed = |rim_speed_mps: f64| {
            if driven {
                Drive::Speed { rim_speed_mps }
            } else {
                Drive::Free
            }
        };
        WheelDrives {
            drives: [speed(u_front), speed(rims[0]), speed(rims[1])],
            rim_speed_mps,
            driven,
            open_diff: !braked && !locked && driven,
        }
    }

    /// The differentials' Newton step for the next physics step, from each wheel's gross
    /// thrust and its slope in the rim speed (`(0, 0)` for a free wheel): the torque
    /// difference `T_L − T_R` over its slope in `δ` (`u_L = u + δ`, `u_R = u − δ`); `δ`
    /// stays within the carrier's speed (neither wheel turns backwards against a forward
    /// carrier). A backward-Euler step of the wheels' spin: the rim-equivalent mass of a
    /// wheel `m_w` over the step adds `m_w / dt` to each slope, so a saturated tyre (slope
    /// 0) spins up at the rate its torque surplus gives instead of jumping.
    pub fn advance(&mut self, set: &WheelDrives, thrust: [(f64, f64); 3], dt_s: f64) {
        let [(t_f, k_f), (t_l, k_l), (t_r, k_r)] = thrust;
        let limit = set.rim_speed_mps.abs();
        let inertia = WHEEL_RIM_MASS_KG / dt_s;
        let newton = |x: f64, residual: f64, slope: f64| {
            (x - residual / (slope.max(0.0) + inertia)).clamp(-limit, limit)
        };
        self.diff_half_mps = if set.open_diff {
            newton(self.diff_half_mps, t_l - t_r, k_l + k_r)
        } else {
            0.0
        };
        self.centre_diff_mps = if set.driven {
            newton(
                self.centre_diff_mps,
                t_f - 0.5 * (t_l + t_r),
                k_f + 0.5 * (k_l + k_r),
            )
        } else {
            0.0
        };
    }
}
