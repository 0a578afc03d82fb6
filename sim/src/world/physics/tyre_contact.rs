//! The tyre–soil contact of one wheel as a force element: its centre from the chassis pose,
//! the hardpan below it by a ray, the soil surface from the terrain; sinkage, hardpan
//! penetration and their rates; the contact-point velocity in the wheel's heading frame;
//! then vehicle-model's tyre forces (Bekker–Wong normal force, Janosi–Hanamoto traction and
//! side force, compaction resistance), the stiff tangential parts capped so they cannot
//! reverse the contact's sliding velocity within the step. A wheel at rest does not get its
//! tangential force here but a demand for static friction ([`Contact::stick`]), which
//! `static_friction` resolves over all wheels together.

use super::body::{AppliedForce, BodyState};
use super::drive_train::DIFF_EPS_MPS;
use super::hardpan::Underfoot;
use super::WheelReport;
use crate::world::terrain::TerrainQuery;
use nalgebra::Vector3;
use vehicle_model::tyre::{cap_force_to_stop, Drive, Tyre, WheelContactState, WheelForces};
use vehicle_model::vehicle::{BodyPoint, VehicleParams, WheelId};
use vehicle_model::STANDARD_GRAVITY_MPS2;

/// One wheel: which it is, its tyre and its centre on the chassis.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct TyreContact {
    wheel: WheelId,
    tyre: Tyre,
    centre: BodyPoint,
}

/// The axes of a wheel's contact and its point, field frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct ContactFrame {
    normal: Vector3<f64>,
    long_dir: Vector3<f64>,
    lat_dir: Vector3<f64>,
    point_m: Vector3<f64>,
}

impl ContactFrame {
    /// The wheel's forces `f` as a force on the chassis at the contact point.
    pub fn applied(&self, f: &WheelForces) -> AppliedForce {
        AppliedForce {
            force_n: self.normal * f.normal_n + self.long_dir * f.long_n + self.lat_dir * f.lat_n,
            at_m: self.point_m,
        }
    }
}

/// One wheel's answer for the step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Contact {
    /// What the wheel felt; for a wheel at rest, its tangential forces are still the force
    /// law's (static friction replaces them).
    pub report: WheelReport,
    /// Where and along which axes its forces act.
    pub frame: ContactFrame,
    /// The gross thrust and its slope in the rim speed, for the differentials (`(0, 0)` for
    /// a free wheel).
    pub thrust: (f64, f64),
    /// A wheel at rest: per axis (longitudinal, lateral) the force that stops its share of
    /// the machine within the step, and the most the soil holds.
    pub stick: Option<[(f64, f64); 2]>,
}

impl TyreContact {
    /// `wheel` of `vehicle`.
    pub fn new(vehicle: &VehicleParams, wheel: WheelId) -> Self {
        TyreContact {
            wheel,
            tyre: vehicle.tyre(wheel),
            centre: vehicle.wheel_centre(wheel),
        }
    }

    /// The tyre's forces with the wheel turning as `drive` and, for the front wheel, steered
    /// at `steer_rad`.
    pub fn forces(
        &self,
        body: &BodyState,
        under: &Underfoot,
        drive: Drive,
        steer_rad: f64,
    ) -> Contact {
        let tyre = &self.tyre;
        let centre = body.point_m(&self.centre);
        let v_centre = body.velocity_at_mps(&centre);
        let bottom_z = centre.z - tyre.radius_m;
        let surface = under.terrain.surface_at(centre.x, centre.y);
        let (soil_h, (gx, gy)) = (surface.height_m, surface.gradient);
        let (pan_h, pan_n) = under.hardpan_below(&centre);
        let soil = under.terrain.soil_at(centre.x, centre.y);
        let sinkage = soil_h - bottom_z;
        let pen = pan_h - bottom_z;
        let sink_rate = gx * v_centre.x + gy * v_centre.y - v_centre.z;
        let pan_grad = (-pan_n.x / pan_n.z, -pan_n.y / pan_n.z);
        let pen_rate = pan_grad.0 * v_centre.x + pan_grad.1 * v_centre.y - v_centre.z;
        // The contact plane: the hardpan's where it carries load, else the soil's.
        let normal = if pen > 0.0 { pan_n } else { surface.normal() };
        // The wheel's heading: the chassis' forward, turned by the steering angle about the
        // chassis' up axis (positive right = clockwise seen from above).
        let heading_dir = if self.wheel == WheelId::Front {
            let (s, c) = steer_rad.sin_cos();
            let right_body = body.forward.cross(&body.up);
            body.forward * c + right_body * s
        } else {
            body.forward
        };
        let long_dir = (heading_dir - normal * heading_dir.dot(&normal)).normalize();
        let lat_dir = long_dir.cross(&normal);
        let contact = Vector3::new(centre.x, centre.y, bottom_z.max(pan_h.min(soil_h)));
        let v_contact = body.velocity_at_mps(&contact);
        let v_long = v_contact.dot(&long_dir);
        let v_lat = v_contact.dot(&lat_dir);
        // On firm ground the surface the wheel presses into is the hardpan itself.
        let (sink_m, sink_rate_mps) = if soil.ground.is_paddy() {
            (sinkage, sink_rate)
        } else {
            (pen, pen_rate)
        };
        let state = WheelContactState {
            sinkage_m: sink_m,
            sinkage_rate_mps: sink_rate_mps,
            hardpan_penetration_m: pen,
            hardpan_penetration_rate_mps: pen_rate,
            v_long_mps: v_long,
            v_lat_mps: v_lat,
            drive,
        };
        // A driven wheel's thrust slope for the differentials: its thrust at a nudged rim
        // speed, computed with its forces.
        let (mut f, thrust) = if let Drive::Speed { rim_speed_mps } = drive {
            let nudged_mps = rim_speed_mps + DIFF_EPS_MPS;
            let (f, up) = tyre.forces_and_thrust_at(soil.ground, &state, soil.strength, nudged_mps);
            (f, (f.thrust_n, (up - f.thrust_n) / DIFF_EPS_MPS))
        } else {
            (
                tyre.forces_in(soil.ground, &state, soil.strength),
                (0.0, 0.0),
            )
        };
        let frame = ContactFrame {
            normal,
            long_dir,
            lat_dir,
            point_m: contact,
        };
        let stick = self.stick_or_cap(&mut f, &frame, (v_long, v_lat), drive, body);
        Contact {
            report: WheelReport {
                sinkage_m: sinkage,
                hardpan_penetration_m: pen,
                forces: f,
            },
            frame,
            thrust,
            stick,
        }
    }

    /// The tangential forces of a sliding wheel capped so they cannot reverse its sliding
    /// within the step; for a wheel at rest (`v` = `(v_long, v_lat)` and its rim speed below
    /// the regularisation speed) its demand for static friction instead.
    fn stick_or_cap(
        &self,
        f: &mut WheelForces,
        frame: &ContactFrame,
        (v_long, v_lat): (f64, f64),
        drive: Drive,
        body: &BodyState,
    ) -> Option<[(f64, f64); 2]> {
        let (mass_share_kg, dt) = (body.mass_share_kg, body.dt_s);
        let (long_dir, lat_dir) = (frame.long_dir, frame.lat_dir);
        let gravity = Vector3::new(0.0, 0.0, -STANDARD_GRAVITY_MPS2);
        let g_long = gravity.dot(&long_dir) * dt;
        let g_lat = gravity.dot(&lat_dir) * dt;
        let (slide_long, rim) = match drive {
            Drive::Free => (v_long + g_long, None),
            Drive::Speed { rim_speed_mps } => {
                (v_long + g_long - rim_speed_mps, Some(rim_speed_mps))
            }
        };
        let slide_lat = v_lat + g_lat;
        let v_stick = self.tyre.model.low_speed_regularisation_mps;
        // The rim first: a driven wheel at working speed is not standing, and needs no hypot.
        let standing = rim.is_none_or(|r| r.abs() < v_stick) && v_long.hypot(v_lat) < v_stick;
        if standing {
            // Static friction, resolved for all wheels together.
            let long_limit = match drive {
                Drive::Free => f.rolling_resistance_n,
                Drive::Speed { .. } => f.shear_limit_n + f.rolling_resistance_n,
            };
            Some([
                (-mass_share_kg * slide_long / dt, long_limit),
                (-mass_share_kg * slide_lat / dt, f.side_limit_n),
            ])
        } else {
            // Stiff tangential forces may not reverse the contact's sliding within the
            // step (gravity's pull over the step included).
            f.long_n = cap_force_to_stop(f.long_n, slide_long, mass_share_kg, dt);
            f.lat_n = cap_force_to_stop(f.lat_n, slide_lat, mass_share_kg, dt);
            None
        }
    }
}
