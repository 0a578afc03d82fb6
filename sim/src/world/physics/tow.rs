//! The tow hook as a force element: a horizontal pull along the heading at the hitch, the
//! front wheel's centre (assumption: a drawbar at axle height, so the pull neither lifts nor
//! presses the front).

use super::body::{AppliedForce, BodyState};
use nalgebra::Vector3;
use vehicle_model::vehicle::{BodyPoint, VehicleParams, WheelId};

/// Where the machine is pulled.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct TowHook {
    hitch: BodyPoint,
}

impl TowHook {
    /// The hook of `vehicle`.
    pub fn new(vehicle: &VehicleParams) -> Self {
        TowHook {
            hitch: vehicle.wheel_centre(WheelId::Front),
        }
    }

    /// The pull of `tow_n` (≥ 0; `None` without one).
    pub fn forces(&self, body: &BodyState, tow_n: f64) -> Option<AppliedForce> {
        (tow_n > 0.0).then(|| {
            let ahead = Vector3::new(body.forward.x, body.forward.y, 0.0);
            AppliedForce {
                force_n: ahead.normalize() * tow_n,
                at_m: body.point_m(&self.hitch),
            }
        })
    }
}
