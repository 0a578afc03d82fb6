//! The axes between the field frame and rapier's, and the chassis as the force elements
//! see it in one step ([`BodyState`]).

use nalgebra::Vector3;
use rapier3d::prelude::*;
use vehicle_model::vehicle::{BodyPoint, VehicleParams};

/// Field-frame vector to rapier's axes (f64 to f32 at the boundary).
pub(super) fn to_rapier(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x as f32, v.z as f32, -v.y as f32)
}

/// Rapier's axes to a field-frame vector.
pub(super) fn from_rapier(v: Vector) -> Vector3<f64> {
    Vector3::new(f64::from(v.x), -f64::from(v.z), f64::from(v.y))
}

/// A point of the machine in the chassis' local rapier axes.
pub(super) fn local(p: &BodyPoint) -> Vector {
    Vector::new(
        p.right_of_centre_m as f32,
        p.above_ground_m as f32,
        -p.ahead_of_rear_axle_m as f32,
    )
}

/// The chassis at the start of a step: its pose, velocity field and axes, read once and
/// shared by every force element.
pub(super) struct BodyState<'a> {
    body: &'a RigidBody,
    pose: Pose,
    /// The chassis' forward axis in the field frame.
    pub forward: Vector3<f64>,
    /// The chassis' up axis in the field frame.
    pub up: Vector3<f64>,
    /// The mass a wheel's (or the floats') force accelerates: a third of the machine, kg.
    pub mass_share_kg: f64,
    /// The step, s.
    pub dt_s: f64,
}

impl<'a> BodyState<'a> {
    /// The state of `body`, a machine of `vehicle`, for a step of `dt_s`.
    pub fn of(body: &'a RigidBody, vehicle: &VehicleParams, dt_s: f64) -> Self {
        let pose = *body.position();
        let rot = pose.rotation;
        BodyState {
            body,
            pose,
            forward: from_rapier(rot * Vector::new(0.0, 0.0, -1.0)),
            up: from_rapier(rot * Vector::new(0.0, 1.0, 0.0)),
            mass_share_kg: vehicle.mass_kg / 3.0,
            dt_s,
        }
    }

    /// A point of the machine in the field frame.
    pub fn point_m(&self, p: &BodyPoint) -> Vector3<f64> {
        from_rapier(self.pose * local(p))
    }

    /// The velocity of the chassis' material point at `p` (field frame), m/s.
    pub fn velocity_at_mps(&self, p: &Vector3<f64>) -> Vector3<f64> {
        from_rapier(self.body.velocity_at_point(to_rapier(p)))
    }
}

/// A force on the chassis and the point where it acts, both in the field frame: what every
/// force element answers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct AppliedForce {
    /// The force, N.
    pub force_n: Vector3<f64>,
    /// Where it acts, metres.
    pub at_m: Vector3<f64>,
}
