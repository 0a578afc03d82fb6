//! An LQR on the row (`guidance.law = "lqr"`): state feedback `u = −K x` on the
//! linearised lateral kinematics of the machine with its steering actuator, the gain `K`
//! solved in the crate from the wheelbase, the speed and the weights.
//!
//! **The model** (small angles, the kinematic bicycle, the tracked point `a` ahead of the
//! rear axle), state `x = [e, ψ, δ]`: the tracked point's offset `e` (m, positive right),
//! the course relative to the line `ψ` (rad: heading plus crab, so a machine crabbing
//! down a slope holds its course along the line), the front wheel's angle `δ` (rad, the
//! potentiometer's), and the servo's target `u` as input:
//!
//! ```text
//! ė = v ψ + (a v / L) δ,   ψ̇ = (v / L) δ,   δ̇ = (u − δ) / τ
//! ```
//!
//! The actuator is modelled as **first order** with time constant `τ`
//! (`actuator_time_constant_s`), not as a rate limit: the servo is a proportional loop
//! (gain 8 /s) behind a 15 °/s rate limit, and a first-order lag slower than the servo's
//! own, 0.3 s by default, stands for both at the small steps of row following (the
//! choice is the model's, an assumption). The model is discretised exactly (zero-order
//! hold over the tick, the matrix exponential by scaling and squaring) and the discrete
//! algebraic Riccati equation solved by iteration, on fixed-size matrices.
//!
//! **Weights** by Bryson's rule: `Q = diag(1/e_s², 1/ψ_s², 1/δ_s²)`, `R = 1/u_s²`, with
//! the scales the offset, course error, wheel angle and command one would accept.
//!
//! **When the gain is computed**: at the first row tick after every [`GuidanceLaw::reset`]
//! (each row start, turn start and turn end, so at the start of every acquisition and
//! row), and whenever the design speed or the tick's period has moved by more than
//! [`RECOMPUTE_SPEED_RATIO`] or [`RECOMPUTE_PERIOD_RATIO`] since the last design. The
//! design speed is `max(|v|, MIN_DESIGN_SPEED_MPS)`: at standstill the lateral model is
//! uncontrollable, and the floor keeps the gain finite (the wheel saturates instead).
//!
//! - **At acquisition**: the same law, from the turn's end to the line.
//! - **In a U-turn**: not called (the turn's own pure pursuit on its path steers).

use super::{Geometry, GuidanceLaw, LawInput, LawOutput};
use nalgebra::{Matrix3, Matrix4, RowVector3, Vector3};

/// The LQR's parameters (`guidance.lqr`). The defaults were chosen on the
/// `paper-row-0.3/0.7/1.2` rows (an assumption, not a measurement of the machine).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields, default)
)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct LqrConfig {
    /// Offset scale `e_s` (Bryson), metres: smaller holds the line harder.
    pub offset_scale_m: f64,
    /// Course-error scale `ψ_s` (Bryson), degrees: smaller damps the approach more.
    pub heading_scale_deg: f64,
    /// Wheel-angle scale `δ_s` (Bryson), degrees: smaller keeps the wheel straighter.
    pub steer_scale_deg: f64,
    /// Command scale `u_s` (Bryson), degrees: smaller asks the servo for less.
    pub command_scale_deg: f64,
    /// Time constant `τ` of the first-order actuator model, seconds.
    pub actuator_time_constant_s: f64,
}

impl Default for LqrConfig {
    fn default() -> Self {
        LqrConfig {
            offset_scale_m: 0.05,
            heading_scale_deg: 3.0,
            steer_scale_deg: 20.0,
            command_scale_deg: 8.0,
            actuator_time_constant_s: 0.3,
        }
    }
}

/// The lowest speed the gain is designed for, m/s.
pub const MIN_DESIGN_SPEED_MPS: f64 = 0.1;
/// The design period when the tick's is unknown (the first tick) or beyond 2 s: the
/// paper's 5 Hz, seconds.
pub const DEFAULT_PERIOD_S: f64 = 0.2;
/// A design speed that moved by more than this share of the last one is designed anew.
pub const RECOMPUTE_SPEED_RATIO: f64 = 0.05;
/// A tick period that moved by more than this share of the last one is designed anew.
pub const RECOMPUTE_PERIOD_RATIO: f64 = 0.01;
/// Most Riccati iterations (a bound for a tick's time; the default design converges in
/// some hundreds).
pub const MAX_RICCATI_ITERATIONS: usize = 20_000;

/// The discrete model `x⁺ = A x + B u` over one period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiscreteModel {
    /// State transition.
    pub a: Matrix3<f64>,
    /// Input.
    pub b: Vector3<f64>,
}

/// The model at ground speed `speed_mps` over `period_s` (see the module docs).
pub fn discrete_model(
    geometry: &Geometry,
    tau_s: f64,
    speed_mps: f64,
    period_s: f64,
) -> DiscreteModel {
    let (v, l, a) = (
        speed_mps,
        geometry.wheelbase_m,
        geometry.ahead_of_rear_axle_m,
    );
    // The augmented matrix [[A, B], [0, 0]]·T: its exponential holds Φ and Γ.
    let mut m = Matrix4::<f64>::zeros();
    m[(0, 1)] = v;
    m[(0, 2)] = a * v / l;
    m[(1, 2)] = v / l;
    m[(2, 2)] = -1.0 / tau_s;
    m[(2, 3)] = 1.0 / tau_s;
    let e = expm(&(m * period_s));
    DiscreteModel {
        a: e.fixed_view::<3, 3>(0, 0).into_owned(),
        b: e.fixed_view::<3, 1>(0, 3).into_owned(),
    }
}

/// The matrix exponential by scaling and squaring with a Taylor series: the matrix is
/// halved until its norm is below 1/2, where 18 terms are exact to double precision.
fn expm(m: &Matrix4<f64>) -> Matrix4<f64> {
    let norm = m.abs().row_sum().max();
    let mut squarings = 0;
    let mut scaled = *m;
    while norm / f64::from(1u32 << squarings.min(30)) > 0.5 && squarings < 30 {
        squarings += 1;
    }
    scaled /= f64::from(1u32 << squarings);
    let mut sum = Matrix4::identity();
    let mut term = Matrix4::identity();
    for k in 1..=18 {
        term = term * scaled / f64::from(k);
        sum += term;
    }
    for _ in 0..squarings {
        sum = sum * sum;
    }
    sum
}

/// A solved design: the gain, the Riccati solution, how it was reached.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LqrDesign {
    /// The gain: `u = −K x`.
    pub k: RowVector3<f64>,
    /// The Riccati equation's solution.
    pub p: Matrix3<f64>,
    /// Iterations run.
    pub iterations: usize,
    /// The iteration met its tolerance within [`MAX_RICCATI_ITERATIONS`].
    pub converged: bool,
    /// The speed designed for, m/s.
    pub speed_mps: f64,
    /// The period designed for, s.
    pub period_s: f64,
}

/// The weights of `cfg` (Bryson's rule): `Q` and `R`.
pub fn weights(cfg: &LqrConfig) -> (Matrix3<f64>, f64) {
    let inv_sq = |s: f64| 1.0 / (s * s);
    let q = Matrix3::from_diagonal(&Vector3::new(
        inv_sq(cfg.offset_scale_m),
        inv_sq(cfg.heading_scale_deg.to_radians()),
        inv_sq(cfg.steer_scale_deg.to_radians()),
    ));
    (q, inv_sq(cfg.command_scale_deg.to_radians()))
}

/// The right-hand side of the discrete Riccati equation at `p`, and the gain there:
/// `Q + AᵀPA − AᵀPB (R + BᵀPB)⁻¹ BᵀPA`, `K = (R + BᵀPB)⁻¹ BᵀPA`.
pub fn riccati_step(
    model: &DiscreteModel,
    q: &Matrix3<f64>,
    r: f64,
    p: &Matrix3<f64>,
) -> (Matrix3<f64>, RowVector3<f64>) {
    let (a, b) = (&model.a, &model.b);
    let pb = p * b;
    let s = r + b.dot(&pb);
    let bpa = pb.transpose() * a;
    let k = bpa / s;
    let next = q + a.transpose() * p * a - bpa.transpose() * k;
    (0.5 * (next + next.transpose()), k)
}

/// Solve the discrete algebraic Riccati equation by iterating [`riccati_step`] from `Q`
/// until the largest change is below 10⁻¹³ of the largest entry.
pub fn solve(
    model: &DiscreteModel,
    q: &Matrix3<f64>,
    r: f64,
) -> (Matrix3<f64>, RowVector3<f64>, usize, bool) {
    let mut p = *q;
    for i in 1..=MAX_RICCATI_ITERATIONS {
        let (next, k) = riccati_step(model, q, r, &p);
        let change = (next - p).abs().max();
        p = next;
        if change <= 1e-13 * p.abs().max() {
            return (p, k, i, true);
        }
    }
    let (_, k) = riccati_step(model, q, r, &p);
    (p, k, MAX_RICCATI_ITERATIONS, false)
}

/// The design of `cfg` for `geometry` at `speed_mps` (floored at
/// [`MIN_DESIGN_SPEED_MPS`]) over `period_s`.
pub fn design(cfg: &LqrConfig, geometry: &Geometry, speed_mps: f64, period_s: f64) -> LqrDesign {
    let v = speed_mps.abs().max(MIN_DESIGN_SPEED_MPS);
    let model = discrete_model(geometry, cfg.actuator_time_constant_s, v, period_s);
    let (q, r) = weights(cfg);
    let (p, k, iterations, converged) = solve(&model, &q, r);
    LqrDesign {
        k,
        p,
        iterations,
        converged,
        speed_mps: v,
        period_s,
    }
}

/// The law: its parameters and the design in force.
#[derive(Debug, Clone)]
pub struct Lqr {
    cfg: LqrConfig,
    geometry: Geometry,
    design: Option<LqrDesign>,
}

impl Lqr {
    /// The law with its parameters and the machine's geometry; the gain is designed at
    /// its first row tick.
    pub fn new(cfg: LqrConfig, geometry: Geometry) -> Self {
        Lqr {
            cfg,
            geometry,
            design: None,
        }
    }

    /// The design in force, if one was made since the last reset.
    pub fn design(&self) -> Option<&LqrDesign> {
        self.design.as_ref()
    }

    /// The design for this tick: the one in force unless the speed or period moved.
    fn design_for(&mut self, speed_mps: f64, dt_s: f64) -> LqrDesign {
        let v = speed_mps.abs().max(MIN_DESIGN_SPEED_MPS);
        let period_s = if dt_s > 0.0 && dt_s <= 2.0 {
            dt_s
        } else {
            DEFAULT_PERIOD_S
        };
        match self.design {
            Some(d)
                if (v - d.speed_mps).abs() <= RECOMPUTE_SPEED_RATIO * d.speed_mps
                    && (period_s - d.period_s).abs() <= RECOMPUTE_PERIOD_RATIO * d.period_s =>
            {
                d
            }
            _ => {
                let d = design(&self.cfg, &self.geometry, v, period_s);
                self.design = Some(d);
                d
            }
        }
    }
}

impl GuidanceLaw for Lqr {
    fn at_speed(&mut self, _speed_mps: f64, _dt_s: f64) {}

    fn steer(&mut self, input: &LawInput) -> LawOutput {
        let g = self.geometry;
        let d = self.design_for(input.speed_mps, input.dt_s);
        let e = input.line.offset_m(&input.position_m);
        let x = Vector3::new(e, input.relative_course_rad(), input.steer_rad);
        LawOutput::steering(-(d.k * x)[0], input, &g)
    }

    fn reset(&mut self) {
        self.design = None;
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{geometry, input};
    use super::*;

    fn residual(d: &LqrDesign, cfg: &LqrConfig, g: &Geometry) -> f64 {
        let model = discrete_model(g, cfg.actuator_time_constant_s, d.speed_mps, d.period_s);
        let (q, r) = weights(cfg);
        let (rhs, k) = riccati_step(&model, &q, r, &d.p);
        assert!((k - d.k).abs().max() <= 1e-9 * d.k.abs().max());
        (rhs - d.p).abs().max() / d.p.abs().max()
    }

    fn spectral_radius(d: &LqrDesign, cfg: &LqrConfig, g: &Geometry) -> f64 {
        let model = discrete_model(g, cfg.actuator_time_constant_s, d.speed_mps, d.period_s);
        let closed = model.a - model.b * d.k;
        closed
            .complex_eigenvalues()
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max)
    }

    /// The gain solves the Riccati equation and the closed loop is stable, over the
    /// speeds, periods and tracked points a machine runs with.
    #[test]
    fn the_gain_solves_the_riccati_equation_and_the_loop_is_stable() {
        let cfg = LqrConfig::default();
        for a in [0.0, 0.5] {
            let g = Geometry {
                ahead_of_rear_axle_m: a,
                ..geometry()
            };
            for v in [0.0, 0.3, 0.7, 1.2, 2.5] {
                for period in [0.05, 0.2, 0.5] {
                    let d = design(&cfg, &g, v, period);
                    assert!(d.converged, "v {v} T {period}: {} iterations", d.iterations);
                    let res = residual(&d, &cfg, &g);
                    assert!(res < 1e-9, "v {v} T {period}: residual {res}");
                    let rho = spectral_radius(&d, &cfg, &g);
                    assert!(rho < 1.0, "v {v} T {period}: spectral radius {rho}");
                    // Right of the line, the wheel straight: steer left.
                    assert!(d.k[0] > 0.0 && d.k[1] > 0.0, "{:?}", d.k);
                }
            }
        }
    }

    /// The discretisation against its closed form at τ → the actuator's own: `Φ`'s
    /// kinematic block is exact for the integrator chain, `Γ` sums to `1 − e^{−T/τ}` on
    /// the wheel.
    #[test]
    fn the_discrete_model_has_its_closed_form() {
        let g = geometry();
        let (v, t, tau) = (0.7, 0.2, 0.3);
        let m = discrete_model(&g, tau, v, t);
        let decay = (-t / tau).exp();
        assert!((m.a[(2, 2)] - decay).abs() < 1e-14);
        assert!((m.b[2] - (1.0 - decay)).abs() < 1e-14);
        assert!((m.a[(0, 1)] - v * t).abs() < 1e-14);
        assert_eq!(m.a[(1, 0)], 0.0);
        // ψ from δ: (v/L)·∫ e^{−s/τ} ds over T = (v/L)·τ·(1 − e^{−T/τ}).
        let want = v / 1.1 * tau * (1.0 - decay);
        assert!((m.a[(1, 2)] - want).abs() < 1e-14, "{} {want}", m.a[(1, 2)]);
        // A fast actuator (τ = 10 ms over 0.2 s) stays exact with the squarings.
        let fast = discrete_model(&g, 0.01, v, t);
        assert!((fast.a[(2, 2)] - (-20f64).exp()).abs() < 1e-12);
    }

    #[test]
    fn gains_are_recomputed_at_a_reset_and_when_the_speed_moves() {
        let mut law = Lqr::new(LqrConfig::default(), geometry());
        assert!(law.design().is_none());
        law.steer(&input(0.0, 0.0, 0.7));
        let first = *law.design().unwrap();
        law.steer(&input(0.0, 0.0, 0.71));
        assert_eq!(
            law.design().unwrap().speed_mps,
            first.speed_mps,
            "1 % is no change"
        );
        law.steer(&input(0.0, 0.0, 0.8));
        assert_eq!(law.design().unwrap().speed_mps, 0.8);
        law.reset();
        assert!(law.design().is_none());
        law.steer(&input(0.0, 0.0, 0.0));
        assert_eq!(law.design().unwrap().speed_mps, MIN_DESIGN_SPEED_MPS);
    }

    /// The feedback is `−K x` with the wheel's angle in the state: a wheel already turned
    /// towards the line asks for less.
    #[test]
    fn the_wheel_angle_is_fed_back() {
        let mut law = Lqr::new(LqrConfig::default(), geometry());
        let plain = law.steer(&input(0.05, 0.0, 0.7)).steer_rad;
        let d = *law.design().unwrap();
        assert!((plain + d.k[0] * 0.05).abs() < 1e-15);
        let mut turned = input(0.05, 0.0, 0.7);
        turned.steer_rad = -0.05;
        let less = law.steer(&turned).steer_rad;
        assert!(less > plain, "{less} {plain}");
    }
}
