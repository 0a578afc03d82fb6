//! The planting unit's floats as a force element: on paddy ground the lowered unit's floats
//! carry their share of the weight at the soil surface behind the rear axle, and drag on the
//! mud against their horizontal velocity (vehicle-model's `float`); on firm ground the unit
//! is lifted.

use super::body::{AppliedForce, BodyState};
use crate::world::terrain::TerrainQuery;
use nalgebra::Vector3;
use vehicle_model::float::FloatParams;
use vehicle_model::tyre::cap_force_to_stop;
use vehicle_model::vehicle::{BodyPoint, VehicleParams};
use vehicle_model::STANDARD_GRAVITY_MPS2;

/// The floats and what their law takes from the machine.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Floats {
    params: FloatParams,
    /// Their centre of pressure on the chassis.
    point: BodyPoint,
    /// The machine's weight, N.
    weight_n: f64,
    /// The tyre law's low-speed regularisation, also the floats' drag's, m/s.
    v_reg_mps: f64,
}

impl Floats {
    /// The floats of `vehicle`.
    pub fn new(vehicle: &VehicleParams) -> Self {
        let params = vehicle.floats.clone();
        Floats {
            point: BodyPoint {
                ahead_of_rear_axle_m: -params.behind_rear_axle_m,
                right_of_centre_m: 0.0,
                above_ground_m: 0.0,
            },
            params,
            weight_n: vehicle.mass_kg * STANDARD_GRAVITY_MPS2,
            v_reg_mps: vehicle.tyre.low_speed_regularisation_mps,
        }
    }

    /// The floats' force and where it acts (`None` while lifted).
    pub fn forces(&self, body: &BodyState, terrain: &impl TerrainQuery) -> Option<AppliedForce> {
        let floats = &self.params;
        if floats.load_share <= 0.0 {
            return None;
        }
        let at = body.point_m(&self.point);
        if !terrain.ground_at(at.x, at.y).is_paddy() {
            return None;
        }
        let surface = terrain.surface_at(at.x, at.y);
        let contact = Vector3::new(at.x, at.y, surface.height_m);
        let v = body.velocity_at_mps(&contact);
        let load = floats.load_n(self.weight_n);
        let (fx, fy) = floats.drag_n(load, v.x, v.y, self.v_reg_mps);
        let (mass_share_kg, dt) = (body.mass_share_kg, body.dt_s);
        // Along and across the heading, each capped so it cannot reverse the sliding.
        let ahead = Vector3::new(body.forward.x, body.forward.y, 0.0).normalize();
        let across = Vector3::new(ahead.y, -ahead.x, 0.0);
        let drag = Vector3::new(fx, fy, 0.0);
        let f_long = cap_force_to_stop(drag.dot(&ahead), v.dot(&ahead), mass_share_kg, dt);
        let f_lat = cap_force_to_stop(drag.dot(&across), v.dot(&across), mass_share_kg, dt);
        // The mud carries the floats normal to its surface: a vertical support would push a
        // machine standing on a slope uphill with `load · sin(slope)`.
        let normal = surface.normal();
        Some(AppliedForce {
            force_n: ahead * f_long + across * f_lat + normal * (load / normal.z),
            at_m: contact,
        })
    }
}
