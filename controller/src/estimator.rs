//! The paper's two Kalman filters on one position-velocity (PV) model, with a crab angle.
//!
//! State `X = [x, y, ψ, ω, v, β]` in the field frame (see the crate docs for signs): position
//! of the GPS reference point (m), heading from `+y` clockwise (rad), yaw rate (rad/s),
//! ground speed (m/s) and the crab (side-slip) angle `β` (rad): the course over ground minus
//! the heading, positive when the machine moves to the right of where it points.
//!
//! The motion model over `T` seconds (the paper's equation (2), whose printed matrix is
//! garbled; this is the placement the kinematics needs), for a point `a` ahead of the rear
//! axle:
//!
//! ```text
//! x ← x + T·(v·sin(ψ+β) + a·ω·cosψ)      y ← y + T·(v·cos(ψ+β) − a·ω·sinψ)
//! ψ ← ψ + T·ω      ω ← ω      v ← v      β ← β
//! ```
//!
//! It is nonlinear in `ψ` and `β`, so the covariance is propagated with its Jacobian (an
//! extended Kalman filter); the paper's matrix, which treats `T·sinψ` as a coefficient of
//! `v`, is the same mean propagation without the `∂/∂ψ` terms.
//!
//! Why `β`: on a cross slope the machine slips downhill, so it moves about 1° off its
//! heading (3 % slope, issue 11). A model that moves the point along `ψ` predicts
//! `v·T·sin β` (1.2 cm per second at 0.7 m/s) to the uphill side between fixes, and a small
//! position process noise keeps that as a steady bias of the estimate. `β` is observed only
//! through the positions (no sensor measures it). The paper's model is `β ≡ 0`: an estimate
//! that starts with `β = 0` and zero `β` variance, under zero `β` process noise, keeps them
//! and gives the 5-state filter's numbers (configuration `estimator.estimate_crab: false`).
//! What the fixes see is the course `ψ + β`; the gyro's heading error is not told apart
//! from a side slip, so `β` also takes up the heading's error (the course stays right).
//! Guidance steers on `ψ`, so on a slope it sees the crab as its relative heading.
//!
//! - The **global filter** runs at each GPS fix (`T ≈ 1 s`) from its own previous estimate,
//!   with `Z = [x_GPS, y_GPS, ψ_gyro, ω_gyro, v_GPS]`.
//! - The **local filter** restarts from each new global estimate and runs every 200 ms
//!   with `Z = [ψ_gyro, ω_gyro, v_GPS]` (four steps between fixes).
//!
//! Measurements are fused one scalar at a time (equivalent to the joint update for a
//! diagonal `R`), so a missing component is skipped rather than faked, and the Joseph form
//! keeps the covariance symmetric positive definite.

use nalgebra::{SMatrix, SVector, Vector3};

/// Number of states.
pub const STATE_DIM: usize = 6;
/// Index of `x` (m) in the state.
pub const IX: usize = 0;
/// Index of `y` (m) in the state.
pub const IY: usize = 1;
/// Index of the heading `ψ` (rad) in the state.
pub const IPSI: usize = 2;
/// Index of the yaw rate `ω` (rad/s) in the state.
pub const IOMEGA: usize = 3;
/// Index of the speed `v` (m/s) in the state.
pub const IV: usize = 4;
/// Index of the crab angle `β` (rad, course over ground minus heading) in the state.
pub const ICRAB: usize = 5;

/// A state vector `[x_m, y_m, ψ_rad, ω_radps, v_mps, β_rad]`.
pub type StateVector = SVector<f64, STATE_DIM>;
/// A 6×6 state covariance.
pub type StateCovariance = SMatrix<f64, STATE_DIM, STATE_DIM>;

/// Wrap an angle to (−π, π].
pub fn wrap_angle_rad(a: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let w = a - tau * ((a + std::f64::consts::PI) / tau).floor();
    // floor maps exactly −π to −π; keep the half-open interval (−π, π].
    if w <= -std::f64::consts::PI {
        w + tau
    } else {
        w
    }
}

/// An estimate: the state, its covariance and the time it is valid for.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// The state `[x, y, ψ, ω, v, β]`.
    pub x: StateVector,
    /// Its covariance.
    pub p: StateCovariance,
    /// Time of validity, seconds on the controller's clock.
    pub t_s: f64,
}

impl Estimate {
    /// Diagonal of the covariance (variances), in state order.
    pub fn variances(&self) -> [f64; STATE_DIM] {
        std::array::from_fn(|i| self.p[(i, i)])
    }
}

/// Process-noise densities of the PV model (see [`crate::config::EstimatorConfig`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProcessNoise {
    /// Position, m/√s.
    pub pos: f64,
    /// Heading, rad/√s.
    pub heading: f64,
    /// Yaw rate, rad/s/√s.
    pub yaw_rate: f64,
    /// Speed, m/s/√s.
    pub speed: f64,
    /// Crab angle, rad/√s (0 for the paper's model, with `β` held at 0).
    pub crab: f64,
}

/// One scalar measurement: which state it observes, its value and its standard deviation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// State index observed (`H` is a row of the identity).
    pub index: usize,
    /// Measured value, in that state's unit.
    pub value: f64,
    /// Standard deviation of the measurement noise.
    pub sigma: f64,
}

/// The result of fusing one measurement: its innovation and normalised test ratio.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Innovation {
    /// State index observed.
    pub index: usize,
    /// Measurement minus prediction (wrapped for the heading).
    pub innovation: f64,
    /// innovation² / innovation variance: about 1 on average when the noise model is right.
    pub test_ratio: f64,
}

/// The innovations of one [`update`], in the order fused (a slice through `Deref`): up to
/// [`STATE_DIM`] are held inline, more on the heap. The controller fuses a few measurements
/// at every tick and fix; a `Vec` for them was an allocation per tick.
#[derive(Debug, Clone, PartialEq)]
pub struct Innovations {
    inline: [Innovation; STATE_DIM],
    len: usize,
    /// All of them once there are more than `STATE_DIM` (empty until then).
    spilled: Vec<Innovation>,
}

impl Innovations {
    fn new() -> Self {
        let none = Innovation {
            index: 0,
            innovation: 0.0,
            test_ratio: 0.0,
        };
        Innovations {
            inline: [none; STATE_DIM],
            len: 0,
            spilled: Vec::new(),
        }
    }

    fn push(&mut self, innovation: Innovation) {
        if self.len < STATE_DIM {
            self.inline[self.len] = innovation;
        } else {
            if self.spilled.is_empty() {
                self.spilled.extend_from_slice(&self.inline);
            }
            self.spilled.push(innovation);
        }
        self.len += 1;
    }
}

impl std::ops::Deref for Innovations {
    type Target = [Innovation];

    fn deref(&self) -> &[Innovation] {
        if self.len <= STATE_DIM {
            &self.inline[..self.len]
        } else {
            &self.spilled
        }
    }
}

/// How the covariance is carried through the PV model.
///
/// The mean moves the same way in both; they differ in what a position fix may correct.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
pub enum EstimatorModel {
    /// An extended Kalman filter: the covariance goes through the full Jacobian, so the
    /// position's error is correlated with the heading's (and the crab's), and a fix
    /// corrects the heading too.
    #[default]
    Ekf,
    /// The paper's linear matrix (its equation (2)): `T·sinψ` and `T·cosψ` are taken as
    /// coefficients of `v`, so the `∂/∂ψ` (and `∂/∂β`) terms are 0. With no lever arm
    /// (`a = 0`) and no crab, the heading and yaw rate never correlate with the position:
    /// a fix moves `x`, `y`, `v` and never `ψ`, which comes from the gyro alone, as in the
    /// paper.
    PaperLinear,
}

/// The PV model: its process noise, and where the tracked point sits on the machine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PvModel {
    /// Process-noise densities.
    pub noise: ProcessNoise,
    /// How the covariance is propagated.
    pub covariance: EstimatorModel,
    /// Distance of the tracked point (the GPS point) ahead of the rear axle, metres. With 0
    /// (the paper's model) the point moves along the heading; a point ahead of the rear
    /// axle also swings sideways by `a·ω` in a turn, which the paper's model misses (its
    /// estimate lags in U-turns).
    pub ahead_of_rear_axle_m: f64,
}

/// The state transition over `dt` and its Jacobian: `x += dt·(v sin(ψ+β) + a ω cosψ)`,
/// `y += dt·(v cos(ψ+β) − a ω sinψ)`, `ψ += dt·ω`, `β` held. With
/// [`EstimatorModel::PaperLinear`] the returned matrix lacks the `∂/∂ψ` and `∂/∂β` terms.
fn transition(
    s: &StateVector,
    dt: f64,
    a: f64,
    covariance: EstimatorModel,
) -> (StateVector, StateCovariance) {
    let (sin_psi, cos_psi) = s[IPSI].sin_cos();
    // The course over ground: where the speed moves the point.
    let (sin_course, cos_course) = (s[IPSI] + s[ICRAB]).sin_cos();
    let (v, omega) = (s[IV], s[IOMEGA]);
    let mut x = *s;
    x[IX] += dt * (v * sin_course + a * omega * cos_psi);
    x[IY] += dt * (v * cos_course - a * omega * sin_psi);
    x[IPSI] = wrap_angle_rad(s[IPSI] + dt * omega);
    let mut f = StateCovariance::identity();
    f[(IX, IPSI)] = dt * (v * cos_course - a * omega * sin_psi);
    f[(IX, IOMEGA)] = dt * a * cos_psi;
    f[(IX, IV)] = dt * sin_course;
    f[(IX, ICRAB)] = dt * v * cos_course;
    f[(IY, IPSI)] = -dt * (v * sin_course + a * omega * cos_psi);
    f[(IY, IOMEGA)] = -dt * a * sin_psi;
    f[(IY, IV)] = dt * cos_course;
    f[(IY, ICRAB)] = -dt * v * sin_course;
    f[(IPSI, IOMEGA)] = dt;
    if covariance == EstimatorModel::PaperLinear {
        for i in [IX, IY] {
            f[(i, IPSI)] = 0.0;
            f[(i, ICRAB)] = 0.0;
        }
    }
    (x, f)
}

/// Propagate an estimate by `dt_s` through the PV model.
pub fn predict(est: &Estimate, dt_s: f64, model: &PvModel) -> Estimate {
    let dt = dt_s.max(0.0);
    let q = &model.noise;
    let (x, f) = transition(&est.x, dt, model.ahead_of_rear_axle_m, model.covariance);

    let qd = StateCovariance::from_diagonal(&StateVector::from([
        q.pos * q.pos * dt,
        q.pos * q.pos * dt,
        q.heading * q.heading * dt,
        q.yaw_rate * q.yaw_rate * dt,
        q.speed * q.speed * dt,
        q.crab * q.crab * dt,
    ]));
    let p = f * est.p * f.transpose() + qd;
    Estimate {
        x,
        p: symmetrise(&p),
        t_s: est.t_s + dt,
    }
}

/// Fuse scalar measurements one after another (Joseph form).
///
/// A measurement with a non-finite value or a non-positive sigma is skipped, not fused.
pub fn update(est: &Estimate, measurements: &[Measurement]) -> (Estimate, Innovations) {
    let mut x = est.x;
    let mut p = est.p;
    let mut innovations = Innovations::new();
    for m in measurements {
        if m.index >= STATE_DIM || !m.value.is_finite() || !(m.sigma > 0.0 && m.sigma.is_finite()) {
            continue;
        }
        let i = m.index;
        let r = m.sigma * m.sigma;
        let mut innov = m.value - x[i];
        if i == IPSI {
            innov = wrap_angle_rad(innov);
        }
        let s = p[(i, i)] + r;
        let k: StateVector = p.column(i) / s;
        x += k * innov;
        x[IPSI] = wrap_angle_rad(x[IPSI]);
        // Joseph form: P = (I − K H) P (I − K H)ᵀ + K R Kᵀ.
        let mut ikh = StateCovariance::identity();
        for row in 0..STATE_DIM {
            ikh[(row, i)] -= k[row];
        }
        p = symmetrise(&(ikh * p * ikh.transpose() + k * k.transpose() * r));
        innovations.push(Innovation {
            index: i,
            innovation: innov,
            test_ratio: innov * innov / s,
        });
    }
    (Estimate { x, p, t_s: est.t_s }, innovations)
}

fn symmetrise(p: &StateCovariance) -> StateCovariance {
    (p + p.transpose()) * 0.5
}

/// The antenna's mounting on the vehicle, relative to the reference point on the ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeverArm {
    /// Ahead of the reference point, metres.
    pub forward_m: f64,
    /// To the right of the reference point, metres.
    pub right_m: f64,
    /// Above the ground, metres (paper: 2.5 m).
    pub height_m: f64,
}

/// Offset from the reference point to the antenna in the field frame (x, y, z up), for the
/// given attitude. Rotation body(FRD) → NED is `Rz(ψ)·Ry(pitch)·Rx(roll)`; the field frame is
/// taken as ENU with `ψ` measured from `+y`.
pub fn antenna_offset_field_m(
    arm: &LeverArm,
    roll_rad: f64,
    pitch_rad: f64,
    heading_rad: f64,
) -> Vector3<f64> {
    let (sr, cr) = roll_rad.sin_cos();
    let (sp, cp) = pitch_rad.sin_cos();
    let (sy, cy) = heading_rad.sin_cos();
    // Lever arm in FRD: up is −z.
    let b = Vector3::new(arm.forward_m, arm.right_m, -arm.height_m);
    // R = Rz(ψ) Ry(θ) Rx(φ), written out.
    let r = nalgebra::Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    );
    let ned = r * b;
    Vector3::new(ned.y, ned.x, -ned.z)
}

/// Tilt correction (after Noguchi et al. 2001, in the standard lever-arm form): the
/// vehicle's reference point on the ground, from the antenna's measured position and the
/// attitude. For an antenna 2.5 m up, one degree of roll moves the antenna 4.4 cm sideways.
/// With the default lever arm (no forward or sideways offset) the reference point is the
/// paper's GPS point `G`: the ground point below the antenna when the vehicle is level.
pub fn reference_from_antenna(
    antenna_field_m: &Vector3<f64>,
    arm: &LeverArm,
    roll_rad: f64,
    pitch_rad: f64,
    heading_rad: f64,
) -> Vector3<f64> {
    antenna_field_m - antenna_offset_field_m(arm, roll_rad, pitch_rad, heading_rad)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn noise() -> PvModel {
        PvModel {
            noise: ProcessNoise {
                pos: 0.01,
                heading: 0.005,
                yaw_rate: 0.05,
                speed: 0.05,
                crab: 0.002,
            },
            ahead_of_rear_axle_m: 0.0,
            covariance: EstimatorModel::Ekf,
        }
    }

    fn est(x: [f64; STATE_DIM], sd: [f64; STATE_DIM]) -> Estimate {
        Estimate {
            x: StateVector::from(x),
            p: StateCovariance::from_diagonal(&StateVector::from(sd.map(|s| s * s))),
            t_s: 0.0,
        }
    }

    fn is_spd(p: &StateCovariance) -> bool {
        (p - p.transpose()).abs().max() < 1e-12 && (*p).cholesky().is_some()
    }

    #[test]
    fn wrap_is_half_open() {
        use std::f64::consts::PI;
        assert_eq!(wrap_angle_rad(PI), PI);
        assert!((wrap_angle_rad(-PI) - PI).abs() < 1e-15);
        assert!((wrap_angle_rad(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
        assert!((wrap_angle_rad(0.1 + 4.0 * PI) - 0.1).abs() < 1e-12);
    }

    #[test]
    fn innovations_are_kept_in_order_inline_and_beyond() {
        let e = est([1.0, 2.0, 0.3, 0.0, 0.5, 0.0], [0.5; 6]);
        // Each measurement fused alone gives the innovation the batch's must equal in turn.
        for n in [0, 1, 6, 7, 13] {
            let zs: Vec<Measurement> = (0..n)
                .map(|k| Measurement {
                    index: k % STATE_DIM,
                    value: 0.1 * k as f64,
                    sigma: 0.2,
                })
                .collect();
            let (_, innovations) = update(&e, &zs);
            assert_eq!(innovations.len(), n, "{n} measurements");
            let mut one_by_one = e.clone();
            for (z, got) in zs.iter().zip(innovations.iter()) {
                let (next, single) = update(&one_by_one, std::slice::from_ref(z));
                assert_eq!(single.len(), 1);
                assert_eq!(*got, single[0], "measurement {z:?} of {n}");
                one_by_one = next;
            }
        }
    }

    #[test]
    fn prediction_moves_along_the_heading_convention() {
        // Heading 90° from +y clockwise is +x; 1 m/s for 2 s.
        let e = est(
            [0.0, 0.0, std::f64::consts::FRAC_PI_2, 0.0, 1.0, 0.0],
            [0.1; 6],
        );
        let p = predict(&e, 2.0, &noise());
        assert!((p.x[IX] - 2.0).abs() < 1e-12);
        assert!(p.x[IY].abs() < 1e-12);
        assert_eq!(p.t_s, 2.0);
        // Heading 0 is +y.
        let e = est([0.0, 0.0, 0.0, 0.1, 0.5, 0.0], [0.1; 6]);
        let p = predict(&e, 1.0, &noise());
        assert!((p.x[IY] - 0.5).abs() < 1e-12);
        assert!((p.x[IPSI] - 0.1).abs() < 1e-12);
    }

    #[test]
    fn prediction_moves_along_the_course() {
        // Heading 0 (+y), crab 0.1 rad to the right: the point moves along ψ + β.
        let e = est([0.0, 0.0, 0.0, 0.0, 1.0, 0.1], [0.1; 6]);
        let p = predict(&e, 2.0, &noise());
        assert!((p.x[IX] - 2.0 * 0.1f64.sin()).abs() < 1e-12);
        assert!((p.x[IY] - 2.0 * 0.1f64.cos()).abs() < 1e-12);
        assert_eq!(p.x[IPSI], 0.0, "the crab does not turn the heading");
        assert_eq!(p.x[ICRAB], 0.1);
    }

    /// The paper's 5-state filter written out on its own (x, y, ψ, ω, v), to check that a
    /// crab held at 0 with zero variance and zero process noise changes nothing.
    mod five_state {
        use nalgebra::{SMatrix, SVector};
        pub type X = SVector<f64, 5>;
        pub type P = SMatrix<f64, 5, 5>;

        pub fn predict(x: &X, p: &P, dt: f64, a: f64, q: [f64; 5]) -> (X, P) {
            let (s, c) = x[2].sin_cos();
            let (v, w) = (x[4], x[3]);
            let mut xn = *x;
            xn[0] += dt * (v * s + a * w * c);
            xn[1] += dt * (v * c - a * w * s);
            xn[2] = super::wrap_angle_rad(x[2] + dt * w);
            let mut f = P::identity();
            f[(0, 2)] = dt * (v * c - a * w * s);
            f[(0, 3)] = dt * a * c;
            f[(0, 4)] = dt * s;
            f[(1, 2)] = -dt * (v * s + a * w * c);
            f[(1, 3)] = -dt * a * s;
            f[(1, 4)] = dt * c;
            f[(2, 3)] = dt;
            let qd = P::from_diagonal(&X::from(q.map(|q| q * q * dt)));
            (xn, f * p * f.transpose() + qd)
        }

        pub fn update(x: &X, p: &P, i: usize, z: f64, sigma: f64) -> (X, P) {
            let r = sigma * sigma;
            let mut innov = z - x[i];
            if i == 2 {
                innov = super::wrap_angle_rad(innov);
            }
            let k: X = p.column(i) / (p[(i, i)] + r);
            let mut xn = x + k * innov;
            xn[2] = super::wrap_angle_rad(xn[2]);
            let mut ikh = P::identity();
            for row in 0..5 {
                ikh[(row, i)] -= k[row];
            }
            (xn, ikh * p * ikh.transpose() + k * k.transpose() * r)
        }
    }

    #[test]
    fn a_crab_held_at_zero_is_the_five_state_filter() {
        let model = PvModel {
            noise: ProcessNoise {
                crab: 0.0,
                ..noise().noise
            },
            ahead_of_rear_axle_m: 0.5,
            covariance: EstimatorModel::Ekf,
        };
        let q = model.noise;
        let q5 = [q.pos, q.pos, q.heading, q.yaw_rate, q.speed];
        let mut e = est(
            [1.0, 2.0, 0.3, 0.02, 0.7, 0.0],
            [0.05, 0.05, 0.03, 0.01, 0.2, 0.0],
        );
        let mut x5 = five_state::X::from([1.0, 2.0, 0.3, 0.02, 0.7]);
        let mut p5 = five_state::P::from_diagonal(&five_state::X::from(
            [0.05f64, 0.05, 0.03, 0.01, 0.2].map(|s| s * s),
        ));
        for k in 0..50 {
            let dt = if k % 5 == 0 { 1.0 } else { 0.2 };
            e = predict(&e, dt, &model);
            (x5, p5) = five_state::predict(&x5, &p5, dt, 0.5, q5);
            let z = 0.01 * f64::from(k);
            let meas = [
                (IX, 1.0 + z, 0.015),
                (IPSI, 0.3 + 0.1 * z, 0.005),
                (IV, 0.7, 0.03),
            ];
            for (i, value, sigma) in meas {
                e = update(
                    &e,
                    &[Measurement {
                        index: i,
                        value,
                        sigma,
                    }],
                )
                .0;
                (x5, p5) = five_state::update(&x5, &p5, i, value, sigma);
            }
        }
        assert_eq!(e.x[ICRAB], 0.0);
        assert_eq!(e.p.row(ICRAB).abs().max(), 0.0);
        for i in 0..5 {
            assert!((e.x[i] - x5[i]).abs() < 1e-12, "x[{i}]");
            for j in 0..5 {
                assert!((e.p[(i, j)] - p5[(i, j)]).abs() < 1e-15, "P[{i},{j}]");
            }
        }
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        for (a, crab) in [(0.0, 0.0), (0.5, 0.0), (0.5, 0.03), (0.0, -0.2)] {
            let s = StateVector::from([1.0, 2.0, 0.7, 0.05, 0.8, crab]);
            let (base, f) = transition(&s, 0.2, a, EstimatorModel::Ekf);
            for j in 0..STATE_DIM {
                let h = 1e-6;
                let mut sj = s;
                sj[j] += h;
                let col = (transition(&sj, 0.2, a, EstimatorModel::Ekf).0 - base) / h;
                for i in 0..STATE_DIM {
                    assert!(
                        (col[i] - f[(i, j)]).abs() < 1e-5,
                        "a {a}, crab {crab}: F[{i},{j}]"
                    );
                }
            }
        }
    }

    #[test]
    fn the_paper_linear_model_moves_the_mean_alike_and_never_lets_a_fix_touch_the_heading() {
        let linear = PvModel {
            covariance: EstimatorModel::PaperLinear,
            noise: ProcessNoise {
                crab: 0.0,
                ..noise().noise
            },
            ..noise()
        };
        let ekf = PvModel {
            covariance: EstimatorModel::Ekf,
            ..linear
        };
        let mut sd = [0.05, 0.05, 0.03, 0.01, 0.1, 0.0];
        sd[ICRAB] = 0.0;
        let start = est([1.0, 2.0, 0.3, 0.02, 0.7, 0.0], sd);
        let (mut lin, mut full) = (start.clone(), start);
        for _ in 0..5 {
            lin = predict(&lin, 0.2, &linear);
            full = predict(&full, 0.2, &ekf);
        }
        assert_eq!(lin.x, full.x, "the mean is the same propagation");
        assert!(
            full.p[(IX, IPSI)].abs() > 1e-6,
            "the EKF correlates x and ψ"
        );
        assert_eq!(lin.p[(IX, IPSI)], 0.0);
        assert_eq!(lin.p[(IY, IOMEGA)], 0.0);
        let fix = [
            Measurement {
                index: IX,
                value: lin.x[IX] + 0.04,
                sigma: 0.015,
            },
            Measurement {
                index: IY,
                value: lin.x[IY] - 0.03,
                sigma: 0.015,
            },
        ];
        let after = update(&lin, &fix).0;
        assert_eq!(after.x[IPSI], lin.x[IPSI]);
        assert_eq!(after.x[IOMEGA], lin.x[IOMEGA]);
        assert_ne!(after.x[IX], lin.x[IX]);
        let after_ekf = update(&full, &fix).0;
        assert_ne!(after_ekf.x[IPSI], full.x[IPSI]);
    }

    #[test]
    fn a_point_ahead_of_the_rear_axle_follows_its_own_circle() {
        // Rear axle on a right-hand circle of radius R at speed v; the point a ahead of it
        // runs on a circle of radius √(R² + a²) about the same centre.
        let (r, a, v) = (3.0, 0.5, 0.6);
        let omega = v / r;
        let model = PvModel {
            ahead_of_rear_axle_m: a,
            ..noise()
        };
        // Start: rear axle at the origin heading north, centre at (R, 0); the point ahead
        // is at (0, a).
        // 10 s in 1 ms steps: the Euler steps' own outward drift stays under 0.6 mm.
        let mut e = est([0.0, a, 0.0, omega, v, 0.0], [0.01; 6]);
        for _ in 0..10_000 {
            e = predict(&e, 0.001, &model);
        }
        let d = ((e.x[IX] - r).powi(2) + e.x[IY].powi(2)).sqrt();
        assert!((d - (r * r + a * a).sqrt()).abs() < 1e-3, "radius {d}");
        // The paper's model (a = 0) drifts outward for the same point: radius R about a
        // centre that is not the turn's.
        let mut e0 = est([0.0, a, 0.0, omega, v, 0.0], [0.01; 6]);
        for _ in 0..10_000 {
            e0 = predict(&e0, 0.001, &noise());
        }
        let d0 = ((e0.x[IX] - r).powi(2) + e0.x[IY].powi(2)).sqrt();
        assert!(
            (d0 - (r * r + a * a).sqrt()).abs() > 0.05,
            "paper model radius {d0}"
        );
    }

    #[test]
    fn scalar_update_is_the_textbook_gain() {
        // One state observed: K = P/(P+R), P' = P R /(P+R).
        let e = est([0.0; 6], [0.2, 1.0, 1.0, 1.0, 1.0, 1.0]);
        let (u, inn) = update(
            &e,
            &[Measurement {
                index: IX,
                value: 1.0,
                sigma: 0.1,
            }],
        );
        let (p, r) = (0.04, 0.01);
        assert!((u.x[IX] - p / (p + r)).abs() < 1e-12);
        assert!((u.p[(IX, IX)] - p * r / (p + r)).abs() < 1e-12);
        assert!((inn[0].test_ratio - 1.0 / (p + r)).abs() < 1e-9);
    }

    #[test]
    fn heading_innovation_wraps() {
        let e = est([0.0, 0.0, 3.1, 0.0, 0.0, 0.0], [1.0; 6]);
        let (u, inn) = update(
            &e,
            &[Measurement {
                index: IPSI,
                value: -3.1,
                sigma: 1.0,
            }],
        );
        assert!(inn[0].innovation > 0.0 && inn[0].innovation < 0.1);
        assert!(u.x[IPSI].abs() > 3.1 - 1e-9);
    }

    #[test]
    fn bad_measurements_are_skipped() {
        let e = est([0.0; 6], [1.0; 6]);
        let (u, inn) = update(
            &e,
            &[
                Measurement {
                    index: IX,
                    value: f64::NAN,
                    sigma: 1.0,
                },
                Measurement {
                    index: IY,
                    value: 1.0,
                    sigma: 0.0,
                },
                Measurement {
                    index: 9,
                    value: 1.0,
                    sigma: 1.0,
                },
            ],
        );
        assert!(inn.is_empty());
        assert_eq!(u, e);
    }

    #[test]
    fn level_antenna_needs_no_correction_and_roll_moves_it_right() {
        let arm = LeverArm {
            forward_m: 0.0,
            right_m: 0.0,
            height_m: 2.5,
        };
        let o = antenna_offset_field_m(&arm, 0.0, 0.0, 0.3);
        assert!((o - Vector3::new(0.0, 0.0, 2.5)).norm() < 1e-12);
        // Heading north (+y), roll 1° right side down: antenna moves east by h·sin(1°).
        let o = antenna_offset_field_m(&arm, 1f64.to_radians(), 0.0, 0.0);
        assert!((o.x - 2.5 * 1f64.to_radians().sin()).abs() < 1e-12);
        assert!((o.x - 0.0436).abs() < 1e-4, "4.4 cm per degree");
        // Heading east (+x), nose up: the antenna tilts backwards, to −x.
        let o = antenna_offset_field_m(&arm, 0.0, 2f64.to_radians(), std::f64::consts::FRAC_PI_2);
        assert!((o.x + 2.5 * 2f64.to_radians().sin()).abs() < 1e-12);
        assert!(o.y.abs() < 1e-12);
    }

    #[test]
    fn reference_point_is_recovered_from_a_tilted_antenna() {
        let arm = LeverArm {
            forward_m: 0.3,
            right_m: -0.1,
            height_m: 2.5,
        };
        let reference = Vector3::new(10.0, 20.0, 0.0);
        let (roll, pitch, yaw) = (0.05, -0.03, 1.1);
        let antenna = reference + antenna_offset_field_m(&arm, roll, pitch, yaw);
        let back = reference_from_antenna(&antenna, &arm, roll, pitch, yaw);
        assert!((back - reference).norm() < 1e-12);
        // Without the correction the error would be centimetres: 5 % roll is 12 cm.
        let uncorrected = reference_from_antenna(&antenna, &arm, 0.0, 0.0, yaw);
        assert!((uncorrected - reference).xy().norm() > 0.1);
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]
        #[test]
        fn covariance_stays_symmetric_positive_definite(
            psi in -3.2f64..3.2, v in 0.0f64..2.0, omega in -0.5f64..0.5,
            crab in -0.1f64..0.1,
            zs in proptest::collection::vec((-5.0f64..5.0, 0usize..5, 1e-3f64..2.0), 1..20),
        ) {
            let mut e = est([0.0, 0.0, psi, omega, v, crab], [0.5, 0.5, 0.2, 0.1, 0.3, 0.05]);
            for (k, (z, i, sigma)) in zs.into_iter().enumerate() {
                e = predict(&e, if k % 5 == 0 { 1.0 } else { 0.2 }, &noise());
                e = update(&e, &[Measurement { index: i, value: z, sigma }]).0;
                prop_assert!(is_spd(&e.p));
            }
        }
    }
}
