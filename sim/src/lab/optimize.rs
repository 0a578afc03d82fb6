//! CMA-ES (Hansen's covariance matrix adaptation evolution strategy) on the unit box, in
//! ask/tell form so that a generation's candidates can be run as one parallel batch.
//!
//! Why CMA-ES: the tuning objective is a deterministic function of the gains once the seeds
//! are fixed (common random numbers), but rugged and with strongly coupled parameters
//! (L_T against Kp, Kp against Kd); CMA-ES learns that coupling and needs a few hundred
//! evaluations in five dimensions where a grid of comparable resolution needs thousands.
//! Parameters are searched in `[0, 1]^n`; a candidate outside is evaluated at its nearest
//! point inside plus a penalty on its distance (the usual repair), so the search can sit on
//! a bound. Follows the "purecma" reference formulation (Hansen 2016, arXiv:1604.00772).

use crate::world::rng;
use nalgebra::{DMatrix, DVector, SymmetricEigen};
use rand_distr::{Distribution, StandardNormal};

/// Penalty per squared unit of distance outside the box, in the objective's unit.
pub const BOX_PENALTY: f64 = 10.0;

/// The search's state.
#[derive(Debug, Clone)]
pub struct Cmaes {
    n: usize,
    lambda: usize,
    weights: Vec<f64>,
    mu_eff: f64,
    c_sigma: f64,
    d_sigma: f64,
    c_c: f64,
    c_1: f64,
    c_mu: f64,
    chi_n: f64,
    mean: DVector<f64>,
    sigma: f64,
    cov: DMatrix<f64>,
    p_sigma: DVector<f64>,
    p_c: DVector<f64>,
    b: DMatrix<f64>,
    d: DVector<f64>,
    generation: usize,
    rng: rng::Stream,
    pending: Vec<DVector<f64>>,
}

/// A candidate: the point CMA-ES sampled and the point in the box it is evaluated at.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// As sampled (may lie outside the box).
    pub raw: Vec<f64>,
    /// Clamped into `[0, 1]^n`: what to evaluate.
    pub x: Vec<f64>,
    /// `BOX_PENALTY` × squared distance from `raw` to `x`, to add to the objective.
    pub penalty: f64,
}

impl Cmaes {
    /// A search in `dim` dimensions from `x0` with step `sigma0` (in box units) and
    /// `lambda` candidates per generation (0: the default `4 + ⌊3 ln n⌋`); `seed` makes
    /// the sampling reproducible.
    pub fn new(x0: &[f64], sigma0: f64, lambda: usize, seed: u64) -> Cmaes {
        let n = x0.len().max(1);
        let nf = n as f64;
        let lambda = if lambda >= 2 {
            lambda
        } else {
            4 + (3.0 * nf.ln()).floor() as usize
        };
        let mu = lambda / 2;
        let raw: Vec<f64> = (0..mu)
            .map(|i| (lambda as f64 / 2.0 + 0.5).ln() - ((i + 1) as f64).ln())
            .collect();
        let sum: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / sum).collect();
        let mu_eff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let c_sigma = (mu_eff + 2.0) / (nf + mu_eff + 5.0);
        let d_sigma = 1.0 + 2.0 * (((mu_eff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + c_sigma;
        let c_c = (4.0 + mu_eff / nf) / (nf + 4.0 + 2.0 * mu_eff / nf);
        let c_1 = 2.0 / ((nf + 1.3).powi(2) + mu_eff);
        let c_mu =
            (1.0 - c_1).min(2.0 * (mu_eff - 2.0 + 1.0 / mu_eff) / ((nf + 2.0).powi(2) + mu_eff));
        Cmaes {
            n,
            lambda,
            weights,
            mu_eff,
            c_sigma,
            d_sigma,
            c_c,
            c_1,
            c_mu,
            chi_n: nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf)),
            mean: DVector::from_iterator(
                n,
                x0.iter().copied().chain(std::iter::repeat(0.5)).take(n),
            ),
            sigma: sigma0,
            cov: DMatrix::identity(n, n),
            p_sigma: DVector::zeros(n),
            p_c: DVector::zeros(n),
            b: DMatrix::identity(n, n),
            d: DVector::from_element(n, 1.0),
            generation: 0,
            rng: rng::stream(seed, "tune.cmaes"),
            pending: Vec::new(),
        }
    }

    /// Candidates per generation.
    pub fn lambda(&self) -> usize {
        self.lambda
    }

    /// Generations told so far.
    pub fn generation(&self) -> usize {
        self.generation
    }

    /// The overall step size, box units.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// The distribution's mean, clamped into the box.
    pub fn mean(&self) -> Vec<f64> {
        self.mean.iter().map(|v| v.clamp(0.0, 1.0)).collect()
    }

    /// The next generation's candidates (the same ones again until [`Cmaes::tell`]).
    pub fn ask(&mut self) -> Vec<Candidate> {
        if self.pending.is_empty() {
            for _ in 0..self.lambda {
                let z = DVector::from_fn(self.n, |_, _| StandardNormal.sample(&mut self.rng));
                let y = &self.b * z.component_mul(&self.d);
                self.pending.push(&self.mean + y * self.sigma);
            }
        }
        self.pending
            .iter()
            .map(|raw| {
                let x: Vec<f64> = raw.iter().map(|v| v.clamp(0.0, 1.0)).collect();
                let dist2: f64 = raw.iter().zip(&x).map(|(r, c)| (r - c).powi(2)).sum();
                Candidate {
                    raw: raw.iter().copied().collect(),
                    x,
                    penalty: BOX_PENALTY * dist2,
                }
            })
            .collect()
    }

    /// The objective of each candidate of the last [`Cmaes::ask`], penalty included, in
    /// the same order; lower is better. Updates the distribution.
    pub fn tell(&mut self, fitness: &[f64]) {
        let xs = std::mem::take(&mut self.pending);
        if xs.len() != fitness.len() || xs.is_empty() {
            return;
        }
        let mut order: Vec<usize> = (0..xs.len()).collect();
        order.sort_by(|&a, &b| fitness[a].total_cmp(&fitness[b]).then(a.cmp(&b)));
        let old_mean = self.mean.clone();
        let ys: Vec<DVector<f64>> = order
            .iter()
            .take(self.weights.len())
            .map(|&i| (&xs[i] - &old_mean) / self.sigma)
            .collect();
        let mut y_w = DVector::zeros(self.n);
        for (w, y) in self.weights.iter().zip(&ys) {
            y_w += y * *w;
        }
        self.mean = &old_mean + &y_w * self.sigma;
        // C^{-1/2} y_w = B D^{-1} Bᵀ y_w.
        let inv_sqrt_y = &self.b * (self.b.transpose() * &y_w).component_div(&self.d);
        self.p_sigma = &self.p_sigma * (1.0 - self.c_sigma)
            + inv_sqrt_y * (self.c_sigma * (2.0 - self.c_sigma) * self.mu_eff).sqrt();
        self.generation += 1;
        let norm_ps = self.p_sigma.norm();
        let decay = 1.0 - (1.0 - self.c_sigma).powi(2 * self.generation as i32);
        let h_sigma =
            norm_ps / decay.max(1e-300).sqrt() < (1.4 + 2.0 / (self.n as f64 + 1.0)) * self.chi_n;
        let h = if h_sigma { 1.0 } else { 0.0 };
        self.p_c = &self.p_c * (1.0 - self.c_c)
            + &y_w * (h * (self.c_c * (2.0 - self.c_c) * self.mu_eff).sqrt());
        let mut rank_mu = DMatrix::zeros(self.n, self.n);
        for (w, y) in self.weights.iter().zip(&ys) {
            rank_mu += y * y.transpose() * *w;
        }
        let c1a = self.c_1 * (1.0 - (1.0 - h) * self.c_c * (2.0 - self.c_c));
        self.cov = &self.cov * (1.0 - c1a - self.c_mu)
            + &self.p_c * self.p_c.transpose() * self.c_1
            + rank_mu * self.c_mu;
        self.sigma *= ((self.c_sigma / self.d_sigma) * (norm_ps / self.chi_n - 1.0)).exp();
        self.sigma = self.sigma.clamp(1e-12, 1.0);
        // Keep C symmetric and decompose it for the next generation.
        self.cov = (&self.cov + self.cov.transpose()) * 0.5;
        let eig = SymmetricEigen::new(self.cov.clone());
        self.b = eig.eigenvectors;
        self.d = eig.eigenvalues.map(|v| v.max(1e-20).sqrt());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Run `generations` of CMA-ES on `f`; the best point and value seen, and the
    /// evaluations spent.
    fn minimise(f: impl Fn(&[f64]) -> f64, n: usize, generations: usize) -> (Vec<f64>, f64, usize) {
        let mut es = Cmaes::new(&vec![0.5; n], 0.3, 0, 7);
        let mut best = (vec![], f64::INFINITY);
        let mut evals = 0;
        for _ in 0..generations {
            let cands = es.ask();
            let fit: Vec<f64> = cands.iter().map(|c| f(&c.x) + c.penalty).collect();
            evals += cands.len();
            for (c, v) in cands.iter().zip(&fit) {
                if *v < best.1 {
                    best = (c.x.clone(), *v);
                }
            }
            es.tell(&fit);
        }
        (best.0, best.1, evals)
    }

    #[test]
    fn finds_the_minimum_of_a_rotated_ill_conditioned_ellipsoid() {
        // Five coupled parameters with a 100:1 spread of curvatures, as L_T, Kp, Ki, Kd and
        // the stationary angle might be, minimum inside the box.
        let opt = [0.3, 0.7, 0.1, 0.85, 0.5];
        let f = |x: &[f64]| {
            let d: Vec<f64> = x.iter().zip(opt).map(|(a, b)| a - b).collect();
            let u = d[0] + d[1];
            let w = d[1] - d[3];
            100.0 * u * u + w * w + 10.0 * d[2] * d[2] + 30.0 * d[3] * d[3] + d[4] * d[4]
        };
        let (x, v, evals) = minimise(f, 5, 120);
        for (a, b) in x.iter().zip(opt) {
            assert!((a - b).abs() < 1e-3, "{x:?}");
        }
        assert!(v < 1e-6, "{v}");
        // A grid reaching 1e-3 in five dimensions would need 1000^5 points.
        assert!(evals <= 120 * 8);
    }

    #[test]
    fn an_optimum_on_a_bound_is_found() {
        // The best integral gain is often zero: the minimum sits on the box's face.
        let f = |x: &[f64]| (x[0] + 0.2).powi(2) + (x[1] - 0.6).powi(2) + (x[2] - 0.4).powi(2);
        let (x, _, _) = minimise(f, 3, 80);
        assert!(x[0] < 1e-3, "{x:?}");
        assert!(
            (x[1] - 0.6).abs() < 1e-3 && (x[2] - 0.4).abs() < 1e-3,
            "{x:?}"
        );
    }

    #[test]
    fn the_same_seed_gives_the_same_candidates() {
        let mut a = Cmaes::new(&[0.5, 0.5], 0.2, 6, 3);
        let mut b = Cmaes::new(&[0.5, 0.5], 0.2, 6, 3);
        for _ in 0..5 {
            let (ca, cb) = (a.ask(), b.ask());
            assert_eq!(ca, cb);
            assert_eq!(
                a.ask(),
                ca,
                "ask twice without tell gives the same generation"
            );
            let fit: Vec<f64> = ca.iter().map(|c| c.x[0] * c.x[0] + c.x[1]).collect();
            a.tell(&fit);
            b.tell(&fit);
        }
        assert_eq!(a.generation(), 5);
    }
}
