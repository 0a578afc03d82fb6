//! A synthetic recorded drive for `paddysim replay`: a person driving the first pass of the
//! default field by hand, with a slow weave, logged as the machine's sensors would log it.
//!
//! This is a kinematic stand-in (no soil, no physics) used for the bundled example log and
//! the replay tests: it exercises the log format and the controller's estimator on data
//! whose truth is known. The physical simulator writes logs in the same format.

use crate::replay::Record;
use crate::world::rng;
use crate::world::sensors::gga::{self, ClockTime, GgaDecimals, GgaEpoch, Solution};
use controller::config::ControllerConfig;
use controller::controller::{AttitudeSample, PotentiometerReading};
use controller::geodesy::FieldFrame;
use controller::nmea::FixQuality;
use nalgebra::Vector3;
use rand_distr::{Distribution, StandardNormal};

/// What to synthesise.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveSpec {
    /// Ground speed, m/s.
    pub speed_mps: f64,
    /// Duration, seconds.
    pub duration_s: f64,
    /// Amplitude of the driver's weave of the steering angle, radians.
    pub weave_rad: f64,
    /// Period of the weave, seconds.
    pub weave_period_s: f64,
    /// Horizontal GPS noise, metres (white).
    pub gps_sigma_m: f64,
    /// Seed of the noise streams.
    pub seed: u64,
}

impl Default for DriveSpec {
    fn default() -> Self {
        DriveSpec {
            speed_mps: 0.7,
            duration_s: 40.0,
            weave_rad: 2f64.to_radians(),
            weave_period_s: 12.0,
            gps_sigma_m: 0.015,
            seed: 1,
        }
    }
}

/// The drive as log records, in time order, and the true track of the reference point
/// at each GPS fix (`t_s`, x, y in the field frame).
pub fn drive(cfg: &ControllerConfig, spec: &DriveSpec) -> (Vec<Record>, Vec<(f64, f64, f64)>) {
    let f = &cfg.field;
    let frame = match FieldFrame::from_corners(f.sw.to_llh(), f.se.to_llh(), f.nw.to_llh()) {
        Ok(frame) => frame,
        Err(_) => return (Vec::new(), Vec::new()),
    };
    let mut gps_noise = rng::stream(spec.seed, "synthetic.gps");
    let mut gyro_noise = rng::stream(spec.seed, "synthetic.gyro");
    let normal = |r: &mut rng::Stream| -> f64 { StandardNormal.sample(r) };
    let dt = 0.01;
    let steps = (spec.duration_s / dt).round() as u64;
    let (mut x, mut y) = (f.first_line_x_m, f.first_line_y_m);
    let mut heading = f.first_line_heading_deg.to_radians();
    let mut records = Vec::new();
    let mut truth = Vec::new();
    let wheelbase = cfg.vehicle.wheelbase_m;
    let decimals = GgaDecimals {
        minutes: 7,
        seconds: 2,
    };
    for k in 0..=steps {
        let t = k as f64 * dt;
        let steer = spec.weave_rad * (std::f64::consts::TAU * t / spec.weave_period_s).cos();
        let omega = spec.speed_mps * steer.tan() / wheelbase;
        if k % 100 == 0 {
            let antenna = Vector3::new(
                x + spec.gps_sigma_m * normal(&mut gps_noise),
                y + spec.gps_sigma_m * normal(&mut gps_noise),
                cfg.antenna.height_m,
            );
            let llh = frame.llh_from_field(&antenna);
            let seconds = 3600.0 * 2.0 + t;
            // Printed by the simulated receiver's own formatter, as a receiver would.
            let epoch = GgaEpoch {
                talker: *b"GP",
                time: ClockTime {
                    hour: (seconds / 3600.0) as u8,
                    minute: ((seconds % 3600.0) / 60.0) as u8,
                    second: seconds % 60.0,
                },
                quality: FixQuality::RtkFixed,
                satellites: 11,
                solution: Some(Solution {
                    lat_deg: llh.lat_deg(),
                    lon_deg: llh.lon_deg(),
                    hdop: 0.9,
                    altitude_m: llh.height_m,
                    geoid_separation_m: 0.0,
                    age_of_corrections_s: 1.0,
                    station_id: Some(1),
                }),
            };
            let line = gga::sentence(&epoch, decimals);
            // Received after its transmission at 19,200 baud (CR LF included).
            let arrival = t + (line.len() + 2) as f64 * 10.0 / f64::from(cfg.gps.baud);
            truth.push((t, x, y));
            records.push(Record::Nmea { t_s: arrival, line });
        }
        if k % 20 == 0 {
            let sample = AttitudeSample {
                heading_rad: heading + 0.05f64.to_radians() * normal(&mut gyro_noise),
                yaw_rate_radps: omega + 0.1f64.to_radians() * normal(&mut gyro_noise),
                roll_rad: 0.0,
                pitch_rad: 0.0,
            };
            records.push(Record::Attitude { t_s: t, sample });
        }
        if k % 5 == 0 {
            let s = &cfg.servo;
            let counts = (s.pot_zero_counts + steer / s.pot_rad_per_count)
                .round()
                .clamp(0.0, 65_535.0) as u16;
            records.push(Record::Pot {
                t_s: t,
                reading: PotentiometerReading { counts },
            });
        }
        x += spec.speed_mps * heading.sin() * dt;
        y += spec.speed_mps * heading.cos() * dt;
        heading += omega * dt;
    }
    records.sort_by(|a, b| a.t_s().total_cmp(&b.t_s()));
    (records, truth)
}

/// The drive as the text of a replay log.
pub fn log_text(records: &[Record]) -> String {
    let mut s = String::from(
        "# paddysim replay log v1\n# synthetic hand-driven pass of the default field (see sim::replay::synthetic)\n",
    );
    for r in records {
        s.push_str(&r.to_line());
        s.push('\n');
    }
    s
}
