//! The wheels over a run's window, for its summary: the motion-resistance coefficient per
//! axle (resistance over normal load, the figure Ichikawa et al. 1972 measured), the mean
//! slip of the driven wheels, a tow's pull over the weight, and, for a rig's run, the
//! reference point's circle: its path radius and least-squares circle.

use crate::world::physics::WheelReport;
use crate::world::truth_line::wrap_rad;
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// Below this normal load a wheel is off the ground and has no resistance coefficient, N.
const MIN_LOAD_N: f64 = 1.0;

/// Running sums over the window.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WheelStats {
    front_sum: f64,
    front_n: u64,
    rear_sum: f64,
    rear_n: u64,
    slip_sum: f64,
    slip_n: u64,
    tow_sum_n: f64,
    ticks: u64,
    points: Vec<[f64; 2]>,
}

/// The circle of a track: its least-squares circle and its path radius.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CircleFit {
    /// Radius, m.
    pub radius_m: f64,
    /// RMS distance of the points from the circle, m.
    pub residual_rms_m: f64,
    /// Points fitted (one per control tick).
    pub points: usize,
    /// Angle the points cover around the centre, degrees (360 is a full circle).
    pub arc_deg: f64,
    /// The track's length over the turn of its direction, m: its mean radius of curvature.
    /// Equal to `radius_m` on a steady circle, and still the turning radius where the
    /// circle's centre drifts (the field's patches move it from lap to lap), where the
    /// least-squares circle of a spiral is not.
    pub path_radius_m: f64,
    /// How far the track's direction turned, degrees (360 is a full lap).
    pub turn_deg: f64,
}

/// The wheels of a run over its window; `None` where the run gives no value.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct WheelSummary {
    /// Mean motion-resistance coefficient of the front wheel (resistance / normal load).
    pub resistance_coefficient_front: Option<f64>,
    /// Mean motion-resistance coefficient of the rear axle (both wheels' resistance over
    /// both wheels' load).
    pub resistance_coefficient_rear: Option<f64>,
    /// Mean longitudinal slip of the driven rear wheels.
    pub driven_slip: Option<f64>,
    /// A tow's mean pull over the machine's weight: the whole machine's motion-resistance
    /// coefficient, as a drawbar test measures it.
    pub tow_coefficient: Option<f64>,
    /// The least-squares circle and the path radius of the reference point (a rig's run
    /// whose track turned at least half a circle).
    pub circle: Option<CircleFit>,
}

impl WheelStats {
    /// Add one control tick of the window: the reference point, the wheels, the pull.
    pub fn push(&mut self, p: &Vector2<f64>, wheels: &[WheelReport; 3], tow_n: f64) {
        self.ticks += 1;
        let f = &wheels[0].forces;
        if f.normal_n > MIN_LOAD_N {
            self.front_sum += f.rolling_resistance_n / f.normal_n;
            self.front_n += 1;
        }
        let (l, r) = (&wheels[1].forces, &wheels[2].forces);
        let load = l.normal_n + r.normal_n;
        if load > MIN_LOAD_N {
            self.rear_sum += (l.rolling_resistance_n + r.rolling_resistance_n) / load;
            self.rear_n += 1;
            self.slip_sum += 0.5 * (l.slip + r.slip);
            self.slip_n += 1;
        }
        self.tow_sum_n += tow_n;
        self.points.push([p.x, p.y]);
    }

    /// The summary; `weight_n` is the machine's weight, `fit_circle` asks for the circle.
    pub fn summary(&self, weight_n: f64, fit_circle: bool) -> WheelSummary {
        let mean = |sum: f64, n: u64| (n > 0).then(|| sum / n as f64);
        let tow = mean(self.tow_sum_n, self.ticks).filter(|t| *t > 0.0);
        WheelSummary {
            resistance_coefficient_front: mean(self.front_sum, self.front_n),
            resistance_coefficient_rear: mean(self.rear_sum, self.rear_n),
            driven_slip: mean(self.slip_sum, self.slip_n).filter(|_| tow.is_none()),
            tow_coefficient: tow.map(|t| t / weight_n),
            circle: if fit_circle {
                fit(&self.points).filter(|c| c.turn_deg >= 180.0)
            } else {
                None
            },
        }
    }
}

/// The algebraic (Kåsa) least-squares circle of `points`, with the RMS of the geometric
/// residuals and the angle covered. `None` below 3 points or for points on a line.
pub fn fit(points: &[[f64; 2]]) -> Option<CircleFit> {
    if points.len() < 3 {
        return None;
    }
    // Centred on the mean, for conditioning.
    let n = points.len() as f64;
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |(x, y), p| (x + p[0] / n, y + p[1] / n));
    let (mut suu, mut svv, mut suv, mut suuu, mut svvv, mut suvv, mut svuu) =
        (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for p in points {
        let (u, v) = (p[0] - mx, p[1] - my);
        suu += u * u;
        svv += v * v;
        suv += u * v;
        suuu += u * u * u;
        svvv += v * v * v;
        suvv += u * v * v;
        svuu += v * u * u;
    }
    // Solve [suu suv; suv svv] [uc; vc] = ½ [suuu + suvv; svvv + svuu].
    let det = suu * svv - suv * suv;
    if det.abs() < 1e-12 * (suu * svv).max(1e-300) {
        return None;
    }
    let b1 = 0.5 * (suuu + suvv);
    let b2 = 0.5 * (svvv + svuu);
    let uc = (b1 * svv - b2 * suv) / det;
    let vc = (suu * b2 - suv * b1) / det;
    let radius = (uc * uc + vc * vc + (suu + svv) / n).sqrt();
    let (cx, cy) = (uc + mx, vc + my);
    let mut sq = 0.0;
    let mut arc = 0.0;
    let mut prev: Option<f64> = None;
    for p in points {
        let (dx, dy) = (p[0] - cx, p[1] - cy);
        let d = dx.hypot(dy) - radius;
        sq += d * d;
        let a = dy.atan2(dx);
        if let Some(b) = prev {
            arc += wrap_rad(a - b);
        }
        prev = Some(a);
    }
    let (length_m, turn_rad) = path_length_and_turn(points);
    let fit = CircleFit {
        radius_m: radius,
        residual_rms_m: (sq / n).sqrt(),
        points: points.len(),
        arc_deg: arc.abs().to_degrees(),
        path_radius_m: length_m / turn_rad.abs().max(f64::MIN_POSITIVE),
        turn_deg: turn_rad.abs().to_degrees(),
    };
    fit.radius_m.is_finite().then_some(fit)
}

/// The length of the polyline `points` between the middles of its first and last steps,
/// m, and how far its direction turned over it (signed, unwrapped), rad: each turn is
/// taken between two steps' directions, so the length that goes with the turns runs from
/// the first step's middle to the last one's. Repeated points carry no direction and are
/// skipped.
fn path_length_and_turn(points: &[[f64; 2]]) -> (f64, f64) {
    let (mut length_m, mut turn_rad) = (0.0, 0.0);
    let (mut first_step, mut last_step) = (None, 0.0);
    let mut prev_dir: Option<f64> = None;
    for w in points.windows(2) {
        let (dx, dy) = (w[1][0] - w[0][0], w[1][1] - w[0][1]);
        let step = dx.hypot(dy);
        if step == 0.0 {
            continue;
        }
        length_m += step;
        first_step.get_or_insert(step);
        last_step = step;
        let dir = dy.atan2(dx);
        if let Some(p) = prev_dir {
            turn_rad += wrap_rad(dir - p);
        }
        prev_dir = Some(dir);
    }
    let ends = 0.5 * (first_step.unwrap_or(0.0) + last_step);
    ((length_m - ends).max(0.0), turn_rad)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_circle_is_fitted_to_its_closed_form() {
        let pts: Vec<[f64; 2]> = (0..200)
            .map(|i| {
                let a = f64::from(i) * 0.02;
                [3.0 + 2.5 * a.cos(), -1.0 + 2.5 * a.sin()]
            })
            .collect();
        let c = fit(&pts).unwrap();
        assert!((c.radius_m - 2.5).abs() < 1e-9, "{c:?}");
        assert!(c.residual_rms_m < 1e-9);
        assert!((c.arc_deg - 199.0 * 0.02_f64.to_degrees()).abs() < 1e-6);
        // The chords of a circle: length 2R sin(Δ/2) each, turning by Δ between them.
        let chord = 2.0 * 2.5 * 0.01_f64.sin();
        assert!((c.path_radius_m - chord / 0.02).abs() < 1e-9, "{c:?}");
        assert!((c.path_radius_m / 2.5 - 1.0).abs() < 1e-4, "{c:?}");
        assert!((c.turn_deg - 198.0 * 0.02_f64.to_degrees()).abs() < 1e-6);
        let line: Vec<[f64; 2]> = (0..10)
            .map(|i| [f64::from(i), 2.0 * f64::from(i)])
            .collect();
        assert!(fit(&line).is_none());
        assert!(fit(&pts[..2]).is_none());
    }

    /// A circle whose centre drifts sideways by half its radius per lap: the least-squares
    /// circle of two laps is no longer the turning radius, the path radius still is.
    #[test]
    fn a_drifting_circle_keeps_its_path_radius() {
        let pts: Vec<[f64; 2]> = (0..2000)
            .map(|i| {
                let a = f64::from(i) * std::f64::consts::TAU / 1000.0;
                let drift = 1.25 * a / std::f64::consts::TAU;
                [drift + 2.5 * a.cos(), 2.5 * a.sin()]
            })
            .collect();
        let c = fit(&pts).unwrap();
        assert!((c.turn_deg - 720.0).abs() < 1.0, "{c:?}");
        // The drift lengthens the path by less than 1 %.
        assert!((c.path_radius_m / 2.5 - 1.0).abs() < 0.01, "{c:?}");
        assert!(c.residual_rms_m > 0.1, "{c:?}");
    }
}
