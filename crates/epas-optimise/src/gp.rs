//! Ordinary kriging surrogate for EGO.
//!
//! Owns the Gaussian-process model: constant (profiled) mean, anisotropic squared-exponential or
//! Matérn 5/2 correlation on unit-cube inputs, standardised outputs, the concentrated
//! log-likelihood in log θ with its analytic gradient, the bounded hyper-parameter fit, and
//! prediction (mean, standard deviation and their x-gradients for infill refinement).
//!
//! Parametrisation: with `h² = Σ_k θ_k (x_k − x'_k)²` the correlation is `exp(−h²)` (SE) or
//! `(1 + √5 h + 5/3 h²) exp(−√5 h)` (Matérn 5/2); `θ ∈ [1e-2, 1e2]`.

// Index loops mirror the matrix formulas they implement.
#![allow(clippy::needless_range_loop)]

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Lower bound of every θ_k (unit-scaled inputs).
pub const THETA_MIN: f64 = 1e-2;
/// Upper bound of every θ_k (unit-scaled inputs).
pub const THETA_MAX: f64 = 1e2;
/// Added to the profiled process variance (standardised units) so constant data stays finite.
const SIGMA2_FLOOR: f64 = 1e-12;
/// Steps of the jitter ladder: nugget 1e-10·n, then ×10 each step.
const JITTER_STEPS: usize = 8;

/// Correlation family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Kernel {
    /// `exp(−h²)`: very smooth; ill-conditioned for long length scales.
    SquaredExponential,
    /// Matérn ν = 5/2: twice differentiable, better conditioned; the default.
    #[default]
    Matern52,
}

const SQRT5: f64 = 2.236_067_977_499_79;

impl Kernel {
    /// Correlation `r(h²)` and `c = −dr/dh²`; `c` gives both the θ- and the x-gradients
    /// (`∂r/∂θ_k = −c d_k²`, `∂r/∂x_k = −2 c θ_k d_k`), and stays finite at h = 0.
    #[inline]
    fn corr(self, h2: f64) -> (f64, f64) {
        match self {
            Kernel::SquaredExponential => {
                let r = (-h2).exp();
                (r, r)
            }
            Kernel::Matern52 => {
                let s5h = SQRT5 * h2.sqrt();
                let e = (-s5h).exp();
                (
                    (1.0 + s5h + 5.0 / 3.0 * h2) * e,
                    5.0 / 6.0 * (1.0 + s5h) * e,
                )
            }
        }
    }
}

/// Errors of fitting or using the GP.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GpError {
    #[error("no data to fit")]
    Empty,
    #[error("dimension mismatch: expected {expected}, got {got}")]
    Dimension { expected: usize, got: usize },
    #[error("non-finite value in the GP data or query")]
    NonFinite,
    #[error("θ must have one finite positive entry per dimension")]
    InvalidTheta,
    #[error("correlation matrix not positive definite even with nugget {nugget:e}")]
    NotPositiveDefinite { nugget: f64 },
}

/// Training data prepared once per fit: standardised y and pairwise squared differences, so a
/// likelihood evaluation only combines them with θ.
#[derive(Debug, Clone)]
pub struct LikelihoodData {
    kernel: Kernel,
    n: usize,
    d: usize,
    x: Vec<f64>,
    y_raw: Vec<f64>,
    ys: DVector<f64>,
    y_mean: f64,
    y_scale: f64,
    /// For pair p = (i < j) in row order, `d` squared coordinate differences.
    pair_d2: Vec<f64>,
}

/// Everything a likelihood evaluation computes; kept to build the predictor without repeating it.
struct Factored {
    l: DMatrix<f64>,
    nugget: f64,
    alpha: DVector<f64>,
    q: DVector<f64>,
    sum_q: f64,
    mu: f64,
    sigma2: f64,
    log_lik: f64,
    /// `c_ij` per pair (for the gradient).
    c_pairs: Vec<f64>,
}

impl LikelihoodData {
    /// `x`: points in the unit cube (each of length `d`), `y`: finite outputs.
    pub fn new(kernel: Kernel, x: &[Vec<f64>], y: &[f64]) -> Result<Self, GpError> {
        let n = x.len();
        if n == 0 {
            return Err(GpError::Empty);
        }
        if y.len() != n {
            return Err(GpError::Dimension {
                expected: n,
                got: y.len(),
            });
        }
        let d = x[0].len();
        if d == 0 {
            return Err(GpError::Dimension {
                expected: 1,
                got: 0,
            });
        }
        let mut flat = Vec::with_capacity(n * d);
        for p in x {
            if p.len() != d {
                return Err(GpError::Dimension {
                    expected: d,
                    got: p.len(),
                });
            }
            if p.iter().any(|v| !v.is_finite()) {
                return Err(GpError::NonFinite);
            }
            flat.extend_from_slice(p);
        }
        if y.iter().any(|v| !v.is_finite()) {
            return Err(GpError::NonFinite);
        }
        let y_mean = y.iter().sum::<f64>() / n as f64;
        let var = y.iter().map(|v| (v - y_mean).powi(2)).sum::<f64>() / n as f64;
        let sd = var.sqrt();
        // Constant data: keep unit scale so the standardised y are exactly zero, not 0/0.
        let y_scale = if sd > 1e-12 * y_mean.abs().max(1e-300) && sd > 0.0 {
            sd
        } else {
            1.0
        };
        let ys = DVector::from_iterator(n, y.iter().map(|v| (v - y_mean) / y_scale));
        let mut pair_d2 = Vec::with_capacity(n * (n - 1) / 2 * d);
        for i in 0..n {
            for j in (i + 1)..n {
                for k in 0..d {
                    let dk = flat[i * d + k] - flat[j * d + k];
                    pair_d2.push(dk * dk);
                }
            }
        }
        Ok(Self {
            kernel,
            n,
            d,
            x: flat,
            y_raw: y.to_vec(),
            ys,
            y_mean,
            y_scale,
            pair_d2,
        })
    }

    pub fn n(&self) -> usize {
        self.n
    }

    pub fn dim(&self) -> usize {
        self.d
    }

    fn factor(&self, theta: &[f64]) -> Result<Factored, GpError> {
        let (n, d) = (self.n, self.d);
        if theta.len() != d || theta.iter().any(|t| !t.is_finite() || *t <= 0.0) {
            return Err(GpError::InvalidTheta);
        }
        let mut r = DMatrix::<f64>::identity(n, n);
        let mut c_pairs = Vec::with_capacity(n * (n - 1) / 2);
        let mut p = 0;
        for i in 0..n {
            for j in (i + 1)..n {
                let d2 = &self.pair_d2[p * d..(p + 1) * d];
                let h2: f64 = d2.iter().zip(theta).map(|(a, t)| a * t).sum();
                let (rij, cij) = self.kernel.corr(h2);
                r[(i, j)] = rij;
                r[(j, i)] = rij;
                c_pairs.push(cij);
                p += 1;
            }
        }
        let mut nugget = 1e-10 * n as f64;
        let mut chol = None;
        for _ in 0..JITTER_STEPS {
            let mut m = r.clone();
            for i in 0..n {
                m[(i, i)] += nugget;
            }
            if let Some(c) = m.cholesky() {
                chol = Some(c);
                break;
            }
            nugget *= 10.0;
        }
        let chol = chol.ok_or(GpError::NotPositiveDefinite { nugget })?;
        let l = chol.l();
        let ones = DVector::from_element(n, 1.0);
        let q = chol.solve(&ones);
        let sum_q = q.sum();
        let ry = chol.solve(&self.ys);
        let mu = q.dot(&self.ys) / sum_q;
        let alpha = &ry - &q * mu;
        let resid = self.ys.add_scalar(-mu);
        let sigma2 = resid.dot(&alpha).max(0.0) / n as f64 + SIGMA2_FLOOR;
        let log_det: f64 = (0..n).map(|i| l[(i, i)].ln()).sum::<f64>() * 2.0;
        let log_lik = -0.5 * (n as f64 * sigma2.ln() + log_det);
        if !log_lik.is_finite() || !sum_q.is_finite() || sum_q <= 0.0 {
            return Err(GpError::NotPositiveDefinite { nugget });
        }
        Ok(Factored {
            l,
            nugget,
            alpha,
            q,
            sum_q,
            mu,
            sigma2,
            log_lik,
            c_pairs,
        })
    }

    /// Concentrated log-likelihood (constants dropped) at `log_theta`.
    pub fn log_likelihood(&self, log_theta: &[f64]) -> Result<f64, GpError> {
        let theta: Vec<f64> = log_theta.iter().map(|v| v.exp()).collect();
        Ok(self.factor(&theta)?.log_lik)
    }

    /// Concentrated log-likelihood and its analytic gradient w.r.t. `log θ`.
    ///
    /// `∂ℓ/∂φ = ½ tr((ααᵀ/σ̂² − R⁻¹) ∂R/∂φ)`; the μ̂ and σ̂² derivative terms vanish because
    /// they are the optimum of the profiled quantities.
    pub fn log_likelihood_grad(&self, log_theta: &[f64]) -> Result<(f64, Vec<f64>), GpError> {
        let theta: Vec<f64> = log_theta.iter().map(|v| v.exp()).collect();
        let f = self.factor(&theta)?;
        let (n, d) = (self.n, self.d);
        let rinv = inverse_from_cholesky(&f.l);
        let mut grad = vec![0.0; d];
        let mut p = 0;
        for i in 0..n {
            for j in (i + 1)..n {
                // rinv is column-major; (i, j) with i < j is in the upper triangle it fills.
                let w = f.alpha[i] * f.alpha[j] / f.sigma2 - rinv[i + j * n];
                let wc = w * f.c_pairs[p];
                let d2 = &self.pair_d2[p * d..(p + 1) * d];
                for k in 0..d {
                    grad[k] -= wc * d2[k];
                }
                p += 1;
            }
        }
        for k in 0..d {
            grad[k] *= theta[k];
        }
        Ok((f.log_lik, grad))
    }
}

/// `R⁻¹` from its Cholesky factor `L`, upper triangle only (column-major, `n × n`).
/// `M = L⁻¹` is built column by column exploiting its triangular shape, then
/// `(R⁻¹)_ij = Σ_{k ≥ j} M_ki M_kj`: about n³/3 flops instead of a general solve and product,
/// with contiguous inner loops — this is the hot spot of the likelihood gradient.
fn inverse_from_cholesky(l: &DMatrix<f64>) -> Vec<f64> {
    let n = l.nrows();
    let ls = l.as_slice();
    let mut m = vec![0.0; n * n];
    for j in 0..n {
        let col = &mut m[j * n..(j + 1) * n];
        col[j] = 1.0;
        for k in j..n {
            let xk = col[k] / ls[k + k * n];
            col[k] = xk;
            if xk != 0.0 {
                let lk = &ls[k * n..(k + 1) * n];
                for i in (k + 1)..n {
                    col[i] -= lk[i] * xk;
                }
            }
        }
    }
    let mut rinv = vec![0.0; n * n];
    for j in 0..n {
        let mj = &m[j * n + j..(j + 1) * n];
        for i in 0..=j {
            let mi = &m[i * n + j..(i + 1) * n];
            rinv[i + j * n] = mi.iter().zip(mj).map(|(a, b)| a * b).sum();
        }
    }
    rinv
}

/// Independent Gaussian prior on every `ln θ_k`. It keeps a basin crowded with points from
/// declaring whole dimensions irrelevant (θ_k → 1e-2), which on Hartmann-6 hid the global
/// minimum from EI.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LogThetaPrior {
    pub mean: f64,
    pub sd: f64,
}

/// Result of a hyper-parameter fit.
#[derive(Debug, Clone)]
pub struct FitOutcome {
    pub gp: Gp,
    /// Best concentrated log-likelihood per start, in start order.
    pub start_log_lik: Vec<f64>,
    /// Total likelihood evaluations.
    pub evaluations: usize,
}

/// A fitted ordinary-kriging model.
#[derive(Debug, Clone)]
pub struct Gp {
    data: LikelihoodData,
    theta: Vec<f64>,
    nugget: f64,
    l: DMatrix<f64>,
    alpha: DVector<f64>,
    q: DVector<f64>,
    sum_q: f64,
    mu: f64,
    sigma2: f64,
    log_lik: f64,
}

/// Prediction with x-gradients, in the units of the y the GP was fitted to.
#[derive(Debug, Clone, PartialEq)]
pub struct PredictionGrad {
    pub mean: f64,
    pub sd: f64,
    pub d_mean: Vec<f64>,
    pub d_sd: Vec<f64>,
}

impl Gp {
    /// GP at fixed θ.
    pub fn with_theta(data: LikelihoodData, theta: &[f64]) -> Result<Self, GpError> {
        let f = data.factor(theta)?;
        Ok(Self {
            theta: theta.to_vec(),
            nugget: f.nugget,
            l: f.l,
            alpha: f.alpha,
            q: f.q,
            sum_q: f.sum_q,
            mu: f.mu,
            sigma2: f.sigma2,
            log_lik: f.log_lik,
            data,
        })
    }

    /// Fit of log θ by bounded quasi-Newton from each start (θ values, not logs; clamped into
    /// bounds): maximum likelihood, or maximum a posteriori with a Gaussian `prior` on each
    /// log θ_k. Starts run in parallel and are reduced in index order, so the result does not
    /// depend on the number of threads. `start_log_lik` holds the objective (log-likelihood plus
    /// log-prior) reached from each start.
    pub fn fit(
        data: LikelihoodData,
        starts: &[Vec<f64>],
        max_iter: usize,
        prior: Option<LogThetaPrior>,
    ) -> Result<FitOutcome, GpError> {
        let d = data.d;
        if starts.is_empty() {
            return Err(GpError::InvalidTheta);
        }
        if let Some(p) = prior
            && !(p.mean.is_finite() && p.sd.is_finite() && p.sd > 0.0)
        {
            return Err(GpError::InvalidTheta);
        }
        let lo = vec![THETA_MIN.ln(); d];
        let hi = vec![THETA_MAX.ln(); d];
        let results: Vec<Option<BoxMinResult>> = starts
            .par_iter()
            .map(|s| {
                if s.len() != d || s.iter().any(|v| !v.is_finite() || *v <= 0.0) {
                    return None;
                }
                let x0: Vec<f64> = s.iter().map(|v| v.ln()).collect();
                minimize_box(
                    |lt| {
                        // An infeasible θ (singular kernel) is no step for the line search.
                        data.log_likelihood_grad(lt).ok().map(|(f, g)| match prior {
                            Some(LogThetaPrior { mean, sd }) => {
                                let w = 1.0 / (sd * sd);
                                let pen: f64 =
                                    lt.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>()
                                        * 0.5
                                        * w;
                                (
                                    -f + pen,
                                    g.into_iter()
                                        .zip(lt)
                                        .map(|(v, l)| -v + (l - mean) * w)
                                        .collect(),
                                )
                            }
                            None => (-f, g.into_iter().map(|v| -v).collect()),
                        })
                    },
                    &x0,
                    &lo,
                    &hi,
                    max_iter,
                    2.0,
                )
            })
            .collect();
        let mut best: Option<&BoxMinResult> = None;
        let mut evaluations = 0;
        let mut start_log_lik = Vec::with_capacity(results.len());
        for r in results.iter() {
            match r {
                Some(r) => {
                    evaluations += r.evals;
                    start_log_lik.push(-r.f);
                    if best.is_none_or(|b| r.f < b.f) {
                        best = Some(r);
                    }
                }
                None => start_log_lik.push(f64::NEG_INFINITY),
            }
        }
        let best = best.ok_or(GpError::NotPositiveDefinite {
            nugget: 1e-10 * data.n as f64 * 10f64.powi(JITTER_STEPS as i32),
        })?;
        let theta: Vec<f64> = best.x.iter().map(|v| v.exp()).collect();
        let gp = Gp::with_theta(data, &theta)?;
        Ok(FitOutcome {
            gp,
            start_log_lik,
            evaluations,
        })
    }

    pub fn theta(&self) -> &[f64] {
        &self.theta
    }

    pub fn kernel(&self) -> Kernel {
        self.data.kernel
    }

    pub fn dim(&self) -> usize {
        self.data.d
    }

    pub fn n(&self) -> usize {
        self.data.n
    }

    /// Nugget actually used (after the jitter ladder).
    pub fn nugget(&self) -> f64 {
        self.nugget
    }

    pub fn log_likelihood(&self) -> f64 {
        self.log_lik
    }

    /// Standard deviation used to standardise the fitted outputs (1 for constant data).
    pub fn y_scale(&self) -> f64 {
        self.data.y_scale
    }

    /// Profiled process variance in the fitted y units.
    pub fn process_variance(&self) -> f64 {
        self.sigma2 * self.data.y_scale * self.data.y_scale
    }

    /// The fitted outputs, in the units given to the fit.
    pub fn y(&self) -> &[f64] {
        &self.data.y_raw
    }

    /// Smallest fitted output.
    pub fn y_min(&self) -> f64 {
        self.data
            .y_raw
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
    }

    fn check_query(&self, x: &[f64]) -> Result<(), GpError> {
        if x.len() != self.data.d {
            return Err(GpError::Dimension {
                expected: self.data.d,
                got: x.len(),
            });
        }
        if x.iter().any(|v| !v.is_finite()) {
            return Err(GpError::NonFinite);
        }
        Ok(())
    }

    /// Correlations to the data, and the `c` factors for gradients.
    fn corr_vec(&self, x: &[f64], with_c: bool) -> (DVector<f64>, Vec<f64>) {
        let (n, d) = (self.data.n, self.data.d);
        let mut r = DVector::zeros(n);
        let mut c = if with_c { vec![0.0; n] } else { Vec::new() };
        for i in 0..n {
            let xi = &self.data.x[i * d..(i + 1) * d];
            let mut h2 = 0.0;
            for k in 0..d {
                let dk = x[k] - xi[k];
                h2 += self.theta[k] * dk * dk;
            }
            let (ri, ci) = self.data.kernel.corr(h2);
            r[i] = ri;
            if with_c {
                c[i] = ci;
            }
        }
        (r, c)
    }

    /// Mean and standard deviation (ordinary-kriging MSE, including the uncertainty of the
    /// constant mean) at a unit-cube point, in the fitted y units.
    pub fn predict(&self, x: &[f64]) -> Result<(f64, f64), GpError> {
        self.check_query(x)?;
        let (r, _) = self.corr_vec(x, false);
        let mean_s = self.mu + r.dot(&self.alpha);
        let mut v = r.clone();
        self.l.solve_lower_triangular_unchecked_mut(&mut v);
        let u = 1.0 - self.q.dot(&r);
        let mse = (self.sigma2 * (1.0 - v.norm_squared() + u * u / self.sum_q)).max(0.0);
        Ok((
            self.data.y_mean + self.data.y_scale * mean_s,
            self.data.y_scale * mse.sqrt(),
        ))
    }

    /// Mean, standard deviation and their gradients w.r.t. the unit-cube x.
    pub fn predict_grad(&self, x: &[f64]) -> Result<PredictionGrad, GpError> {
        self.check_query(x)?;
        let (n, d) = (self.data.n, self.data.d);
        let (r, c) = self.corr_vec(x, true);
        let mean_s = self.mu + r.dot(&self.alpha);
        let mut v = r.clone();
        self.l.solve_lower_triangular_unchecked_mut(&mut v);
        // w = R⁻¹ r = L⁻ᵀ v
        let mut w = v.clone();
        self.l.tr_solve_lower_triangular_unchecked_mut(&mut w);
        let u = 1.0 - self.q.dot(&r);
        let mse_raw = self.sigma2 * (1.0 - v.norm_squared() + u * u / self.sum_q);
        let mse = mse_raw.max(0.0);
        let sd_s = mse.sqrt();
        let mut d_mean = vec![0.0; d];
        let mut d_mse = vec![0.0; d];
        let uq = u / self.sum_q;
        for i in 0..n {
            let xi = &self.data.x[i * d..(i + 1) * d];
            let a = self.alpha[i];
            let b = w[i] + uq * self.q[i];
            for k in 0..d {
                // ∂r_i/∂x_k = −2 c_i θ_k (x_k − x_ik)
                let dr = -2.0 * c[i] * self.theta[k] * (x[k] - xi[k]);
                d_mean[k] += a * dr;
                d_mse[k] += b * dr;
            }
        }
        let scale = self.data.y_scale;
        let d_sd = if sd_s > 0.0 {
            d_mse
                .iter()
                .map(|g| scale * (-2.0 * self.sigma2 * g) / (2.0 * sd_s))
                .collect()
        } else {
            vec![0.0; d]
        };
        Ok(PredictionGrad {
            mean: self.data.y_mean + scale * mean_s,
            sd: scale * sd_s,
            d_mean: d_mean.into_iter().map(|g| g * scale).collect(),
            d_sd,
        })
    }
}

/// Outcome of [`minimize_box`].
#[derive(Debug, Clone)]
pub(crate) struct BoxMinResult {
    pub x: Vec<f64>,
    pub f: f64,
    pub evals: usize,
}

/// Projected BFGS on a box: the inverse-Hessian step is restricted to the variables not held at
/// a bound by the gradient, then projected, with Armijo backtracking along the projected path.
/// `f` returns value and gradient, or `None` where undefined (treated as +∞ by the search).
/// `max_step` caps the largest coordinate move of a trial step. Returns `None` if `f(x0)` fails.
pub(crate) fn minimize_box<F>(
    mut f: F,
    x0: &[f64],
    lo: &[f64],
    hi: &[f64],
    max_iter: usize,
    max_step: f64,
) -> Option<BoxMinResult>
where
    F: FnMut(&[f64]) -> Option<(f64, Vec<f64>)>,
{
    let d = x0.len();
    let project = |v: &mut [f64]| {
        for k in 0..d {
            v[k] = v[k].clamp(lo[k], hi[k]);
        }
    };
    let mut x = x0.to_vec();
    project(&mut x);
    let (mut fx, mut g) = f(&x)?;
    let mut evals = 1;
    if !fx.is_finite() || g.len() != d || g.iter().any(|v| !v.is_finite()) {
        return Some(BoxMinResult { x, f: fx, evals });
    }
    let mut h = identity(d);
    let mut first_update = true;
    for _ in 0..max_iter {
        let free: Vec<bool> = (0..d)
            .map(|k| !((x[k] <= lo[k] && g[k] > 0.0) || (x[k] >= hi[k] && g[k] < 0.0)))
            .collect();
        let pg = (0..d)
            .filter(|&k| free[k])
            .map(|k| g[k].abs())
            .fold(0.0, f64::max);
        if pg < 1e-10 {
            break;
        }
        let mut p = vec![0.0; d];
        for i in 0..d {
            if free[i] {
                p[i] = -(0..d)
                    .filter(|&j| free[j])
                    .map(|j| h[i * d + j] * g[j])
                    .sum::<f64>();
            }
        }
        let slope: f64 = p.iter().zip(&g).map(|(a, b)| a * b).sum();
        if slope >= 0.0 || !slope.is_finite() {
            h = identity(d);
            first_update = true;
            for k in 0..d {
                p[k] = if free[k] { -g[k] } else { 0.0 };
            }
        }
        let pmax = p.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if pmax > max_step {
            for v in p.iter_mut() {
                *v *= max_step / pmax;
            }
        }
        let mut t = 1.0;
        let mut accepted = None;
        for _ in 0..30 {
            let mut xn: Vec<f64> = (0..d).map(|k| x[k] + t * p[k]).collect();
            project(&mut xn);
            let s: Vec<f64> = (0..d).map(|k| xn[k] - x[k]).collect();
            if s.iter().all(|v| *v == 0.0) {
                break;
            }
            let gs: f64 = s.iter().zip(&g).map(|(a, b)| a * b).sum();
            evals += 1;
            if let Some((fnew, gnew)) = f(&xn)
                && fnew.is_finite()
                && gnew.len() == d
                && gnew.iter().all(|v| v.is_finite())
                && fnew <= fx + 1e-4 * gs.min(0.0)
                && fnew <= fx
            {
                accepted = Some((xn, s, fnew, gnew));
                break;
            }
            t *= 0.3;
        }
        let Some((xn, s, fnew, gnew)) = accepted else {
            break;
        };
        let yv: Vec<f64> = (0..d).map(|k| gnew[k] - g[k]).collect();
        let sy: f64 = s.iter().zip(&yv).map(|(a, b)| a * b).sum();
        let yy: f64 = yv.iter().map(|v| v * v).sum();
        if sy > 1e-12 * yy.sqrt() * s.iter().map(|v| v * v).sum::<f64>().sqrt() && sy > 0.0 {
            if first_update {
                // Shanno–Phua scaling of the initial inverse Hessian.
                h = identity(d);
                for k in 0..d {
                    h[k * d + k] = sy / yy;
                }
                first_update = false;
            }
            bfgs_update(&mut h, &s, &yv, sy);
        }
        let df = fx - fnew;
        x = xn;
        fx = fnew;
        g = gnew;
        if df <= 1e-10 * (1.0 + fx.abs()) {
            break;
        }
    }
    Some(BoxMinResult { x, f: fx, evals })
}

fn identity(d: usize) -> Vec<f64> {
    let mut h = vec![0.0; d * d];
    for k in 0..d {
        h[k * d + k] = 1.0;
    }
    h
}

/// Inverse-Hessian BFGS update `H ← (I − ρ s yᵀ) H (I − ρ y sᵀ) + ρ s sᵀ`.
fn bfgs_update(h: &mut [f64], s: &[f64], y: &[f64], sy: f64) {
    let d = s.len();
    let rho = 1.0 / sy;
    let hy: Vec<f64> = (0..d)
        .map(|i| (0..d).map(|j| h[i * d + j] * y[j]).sum())
        .collect();
    let yhy: f64 = y.iter().zip(&hy).map(|(a, b)| a * b).sum();
    for i in 0..d {
        for j in 0..d {
            h[i * d + j] +=
                -rho * (hy[i] * s[j] + s[i] * hy[j]) + (rho * rho * yhy + rho) * s[i] * s[j];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_minimiser_finds_bounded_quadratic_minimum() {
        let f = |x: &[f64]| {
            Some((
                (x[0] - 2.0).powi(2) + 10.0 * (x[1] + 0.5).powi(2),
                vec![2.0 * (x[0] - 2.0), 20.0 * (x[1] + 0.5)],
            ))
        };
        let r = minimize_box(f, &[0.0, 0.0], &[-1.0, -1.0], &[1.0, 1.0], 100, 1.0).unwrap();
        assert!((r.x[0] - 1.0).abs() < 1e-9, "{:?}", r.x);
        assert!((r.x[1] + 0.5).abs() < 1e-6, "{:?}", r.x);
    }
}
