//! The infill search of [`Ego`]: where the next point goes once the initial design is spent
//! (docs/optimiser.md). One proposal runs in stages: the step's kind and box
//! ([`Ego::infill_step`]), space-filling candidates ([`Ego::candidates`]), the surrogates of
//! a batch's later points and of a tabu step ([`Ego::infill_models`]), the global search (the
//! criterion over every candidate, [`score`]), the local search (projected BFGS from the best
//! candidates and the anchor, [`refinement_starts`], [`refine`]), the choice of a point far
//! enough from the data ([`choose`]), and the EI stop rule.
//!
//! Bit-identical traces depend on the order of the random draws (candidates, then the
//! anchor's nudged starts) and on collecting parallel work in index order; both are kept here.

use rayon::prelude::*;

use super::{Ego, EgoError, Infill, StopReason};
use crate::acquisition::{
    d_log_h, expected_improvement, log_expected_improvement, log_h, norm_cdf, norm_pdf,
};
use crate::design::{Basin, SplitMix64, first_primes, min_dist2, radical_inverse};
use crate::gp::{Gp, LikelihoodData, minimize_box};
use crate::surrogate::YTransform;

/// A proposed point (unit cube) with its mean, sigma (original units) and log EI; the three are
/// `None` when no surrogate chose it.
pub(super) type Proposal = (Vec<f64>, Option<f64>, Option<f64>, Option<f64>);

/// Where one infill step searches.
struct InfillStep {
    /// The incumbent's basin, barred to a tabu step (`None` for every other step).
    basin: Option<Basin>,
    /// The point local candidates and refinement starts centre on: the incumbent, or for a
    /// tabu step the best point outside the basin; `None` before any success.
    anchor: Option<Vec<f64>>,
    /// The search box: the unit cube, or for a local step the box of `local_radius` around
    /// the anchor.
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl InfillStep {
    fn in_basin(&self, p: &[f64]) -> bool {
        self.basin.as_ref().is_some_and(|b| b.contains(p))
    }
}

/// The criterion a step maximises, on one surrogate against its best value.
#[derive(Clone, Copy)]
struct Criterion<'g> {
    infill: Infill,
    gp: &'g Gp,
    f_best: f64,
}

impl Criterion<'_> {
    /// The acquisition value (−∞ where undefined).
    fn value(&self, u: &[f64]) -> f64 {
        let Ok((m, s)) = self.gp.predict(u) else {
            return f64::NEG_INFINITY;
        };
        match self.infill {
            Infill::LogEi => log_expected_improvement(m, s, self.f_best),
            Infill::Ei => expected_improvement(m, s, self.f_best),
            Infill::Lcb { kappa } => -(m - kappa * s),
        }
    }

    /// The acquisition value and its x-gradient.
    fn value_grad(&self, u: &[f64]) -> Option<(f64, Vec<f64>)> {
        // A point the model cannot predict at is no candidate: the search moves on.
        let p = self.gp.predict_grad(u).ok()?;
        let d = u.len();
        match self.infill {
            Infill::Lcb { kappa } => Some((
                -(p.mean - kappa * p.sd),
                (0..d).map(|k| -(p.d_mean[k] - kappa * p.d_sd[k])).collect(),
            )),
            Infill::LogEi | Infill::Ei => {
                if p.sd <= 0.0 || !p.sd.is_finite() {
                    return None;
                }
                let z = (self.f_best - p.mean) / p.sd;
                // dz/dx = −(dm + z ds)/s
                let dz: Vec<f64> = (0..d)
                    .map(|k| -(p.d_mean[k] + z * p.d_sd[k]) / p.sd)
                    .collect();
                if self.infill == Infill::LogEi {
                    let v = p.sd.ln() + log_h(z);
                    let r = d_log_h(z);
                    Some((v, (0..d).map(|k| p.d_sd[k] / p.sd + r * dz[k]).collect()))
                } else {
                    let h = norm_pdf(z) + z * norm_cdf(z);
                    let cdf = norm_cdf(z);
                    Some((
                        p.sd * h,
                        (0..d).map(|k| p.d_sd[k] * h + p.sd * cdf * dz[k]).collect(),
                    ))
                }
            }
        }
    }
}

/// The candidates with their criterion values, and their order best first.
struct Scored {
    cands: Vec<Vec<f64>>,
    values: Vec<f64>,
    order: Vec<usize>,
}

impl Ego {
    /// Choose the next infill point (unit cube) with its mean, sigma (original units) and log EI.
    ///
    /// Three kinds of step:
    /// - global: LogEI over the whole cube;
    /// - local (every `local_every`-th infill): LogEI within `local_radius` of an anchor, the
    ///   incumbent, which closes the last digits of the optimum;
    /// - once the search stalls, the incumbent's basin (see [`Basin`]) becomes tabu for the
    ///   global steps, which then model only the points outside it and seek improvement over
    ///   the best of those; the local steps keep refining the incumbent.
    pub(super) fn propose(&mut self) -> Result<Proposal, EgoError> {
        // Outstanding points of a batch count as data for the distance rule: no duplicates.
        let existing: Vec<Vec<f64>> = self
            .obs
            .iter()
            .map(|o| o.unit.clone())
            .chain(self.pending.iter().map(|p| p.unit.clone()))
            .collect();
        let min_d2 = self.config.min_distance * self.config.min_distance;
        let m = self.config.candidates_per_dim * self.d;
        let step = self.infill_step();
        let mut cands = self.candidates(&step, m);
        let Some(fitted_gp) = self.gp.as_ref() else {
            // No successful evaluation yet: fill space.
            let pick = cands
                .iter()
                .map(|c| min_dist2(c, &existing))
                .enumerate()
                .fold(
                    (0, f64::NEG_INFINITY),
                    |a, (i, v)| if v > a.1 { (i, v) } else { a },
                )
                .0;
            return Ok((cands.swap_remove(pick), None, None, None));
        };
        let tabu = step.basin.is_some();
        let (batch_gp, outside_gp) = self.infill_models(fitted_gp, &step);
        let full_gp = batch_gp.as_ref().unwrap_or(fitted_gp);
        let gp = outside_gp.as_ref().unwrap_or(full_gp);
        let crit = Criterion {
            infill: self.config.infill,
            gp,
            f_best: gp.y_min(),
        };
        let scored = score(&crit, &step, cands);
        let starts = refinement_starts(&mut self.rng, &scored, &step, self.config.refine_starts);
        let refined = refine(&crit, &starts, &step, self.config.refine_max_iter);
        let chosen = choose(&crit, &scored, refined, &step, &existing, min_d2, full_gp);
        let Some(unit) = chosen else {
            return Err(EgoError::InvalidConfig(
                "no candidate respects min_distance".into(),
            ));
        };
        let f_best = crit.f_best;
        let (m_t, s_t) = gp.predict(&unit)?;
        let log_ei = log_expected_improvement(m_t, s_t, f_best);
        if let Some(frac) = self.config.ei_stop_fraction
            && !tabu
        {
            let max_ei = log_ei.exp();
            let threshold = frac * f_best.abs();
            if max_ei < threshold {
                let reason = StopReason::ExpectedImprovementBelow { max_ei, threshold };
                self.stop = Some(reason.clone());
                return Err(EgoError::Stopped(reason));
            }
        }
        let (mean, sigma) = match self.transform {
            YTransform::Identity => (m_t, s_t),
            YTransform::Log { offset } => (m_t.exp() + offset, m_t.exp() * s_t),
        };
        Ok((unit, Some(mean), Some(sigma), Some(log_ei)))
    }

    /// This step's kind (global, local, tabu) as its basin, anchor and box; counts the infill.
    fn infill_step(&mut self) -> InfillStep {
        let d = self.d;
        let best_unit = self.best_index().map(|i| self.obs[i].unit.clone());
        let every = self.config.local_every;
        let local = every > 0
            && self.gp.is_some()
            && best_unit.is_some()
            && self.infills % every == every - 1;
        self.infills += 1;
        // Stall: the last `stall_window` evaluations improved the best by less than
        // STALL_FRACTION of the observed range. EI then piles points into the incumbent's basin
        // (a local optimum looks like the only hope once its neighbourhood is dense, and the
        // fit, dominated by that basin, calls the directions it is flat in irrelevant), so the
        // global steps set the basin aside.
        let stalled = self.config.escape_stall && self.stalled(self.config.stall_window);
        let basin = match (&best_unit, &self.gp) {
            (Some(b), Some(gp)) if !local && stalled && self.config.basin_extent_per_dim > 0.0 => {
                Some(Basin {
                    centre: b.clone(),
                    theta: gp.theta().to_vec(),
                    h2_max: self.config.basin_extent_per_dim * d as f64,
                })
            }
            _ => None,
        };
        let outside_best: Option<Vec<f64>> = basin.as_ref().and_then(|bs| {
            self.obs
                .iter()
                .filter_map(|o| o.y.map(|y| (y, &o.unit)))
                .filter(|(_, u)| !bs.contains(u))
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .map(|b| b.1.clone())
        });
        // A tabu step ignores the incumbent's basin; it needs a point outside to aim from.
        let basin = basin.filter(|_| outside_best.is_some());
        // Tabu steps search from the best point outside the basin, all others from the incumbent.
        let anchor = outside_best.or_else(|| best_unit.clone());
        let (lo, hi): (Vec<f64>, Vec<f64>) = match (&anchor, local) {
            (Some(b), true) => {
                let r = self.config.local_radius;
                (
                    b.iter().map(|v| (v - r).max(0.0)).collect(),
                    b.iter().map(|v| (v + r).min(1.0)).collect(),
                )
            }
            _ => (vec![0.0; d], vec![1.0; d]),
        };
        InfillStep {
            basin,
            anchor,
            lo,
            hi,
        }
    }

    /// `m` space-filling candidates in the step's box: a Halton sequence under a random shift
    /// (Cranley–Patterson), three quarters of them; the rest Gaussian around the anchor at
    /// log-uniform scales, which is what closes the last digits of the optimum.
    fn candidates(&mut self, step: &InfillStep, m: usize) -> Vec<Vec<f64>> {
        let d = self.d;
        let (blo, bhi) = (&step.lo, &step.hi);
        let primes = first_primes(d);
        let shift: Vec<f64> = (0..d).map(|_| self.rng.next_f64()).collect();
        let offset = self.rng.below(1 << 20) as u64;
        let n_local = if self.gp.is_some() { m / 4 } else { 0 };
        let mut cands: Vec<Vec<f64>> = (0..(m - n_local))
            .map(|i| {
                (0..d)
                    .map(|k| {
                        let u =
                            (radical_inverse(offset + i as u64 + 1, primes[k]) + shift[k]).fract();
                        blo[k] + u * (bhi[k] - blo[k])
                    })
                    .collect()
            })
            .collect();
        if let Some(b) = &step.anchor {
            for _ in 0..n_local {
                let scale = 10f64.powf(-3.0 + 2.3 * self.rng.next_f64());
                cands.push(
                    b.iter()
                        .enumerate()
                        .map(|(k, v)| (v + scale * self.rng.normal()).clamp(blo[k], bhi[k]))
                        .collect(),
                );
            }
        }
        cands
    }

    /// The surrogates a step may use instead of the fitted one: for the later points of a
    /// batch, and for a tabu step. Each is `None` where the fitted model (or the first)
    /// stands in.
    ///
    /// Later points of a batch: the training set plus the outstanding points at their fantasy
    /// values, at the fitted θ (only the data part is redone). Should that not factor, the
    /// fitted model proposes; the distance rule still keeps the points apart.
    ///
    /// A tabu step models only the points outside the basin (same θ), so the improvement it
    /// seeks is over the best of those. Should that reduced set not form a model (too few or
    /// coincident points), the step uses the full model with the basin still barred: that
    /// is a weaker escape, not an error.
    fn infill_models(&self, fitted_gp: &Gp, step: &InfillStep) -> (Option<Gp>, Option<Gp>) {
        let fantasies = self.fantasies();
        let training = self.training_set(self.use_log).map(|(mut xs, mut ys, _)| {
            for (u, y) in &fantasies {
                xs.push(u.clone());
                ys.push(*y);
            }
            (xs, ys)
        });
        let batch_gp = if fantasies.is_empty() {
            None
        } else {
            training.as_ref().and_then(|(xs, ys)| {
                LikelihoodData::new(self.config.kernel, xs, ys)
                    .and_then(|data| Gp::with_theta(data, fitted_gp.theta()))
                    .ok()
            })
        };
        let full_gp = batch_gp.as_ref().unwrap_or(fitted_gp);
        let outside_gp = if step.basin.is_some() {
            training.as_ref().and_then(|(xs, ys)| {
                let keep: Vec<usize> = (0..xs.len()).filter(|&i| !step.in_basin(&xs[i])).collect();
                let kx: Vec<Vec<f64>> = keep.iter().map(|&i| xs[i].clone()).collect();
                let ky: Vec<f64> = keep.iter().map(|&i| ys[i]).collect();
                // Too few points outside the basin for a model: the full model proposes.
                LikelihoodData::new(self.config.kernel, &kx, &ky)
                    .and_then(|data| Gp::with_theta(data, full_gp.theta()))
                    .ok()
            })
        } else {
            None
        };
        (batch_gp, outside_gp)
    }
}

/// The global search: the criterion at every candidate (in parallel, in index order; −∞ in
/// the tabu basin), and the candidates best first (ties by index).
fn score(crit: &Criterion<'_>, step: &InfillStep, cands: Vec<Vec<f64>>) -> Scored {
    let values: Vec<f64> = cands
        .par_iter()
        .map(|c| {
            if step.in_basin(c) {
                f64::NEG_INFINITY
            } else {
                crit.value(c)
            }
        })
        .collect();
    let mut order: Vec<usize> = (0..cands.len()).collect();
    order.sort_by(|&a, &b| {
        let (va, vb) = (nan_low(values[a]), nan_low(values[b]));
        vb.total_cmp(&va).then(a.cmp(&b))
    });
    Scored {
        cands,
        values,
        order,
    }
}

/// Refinement starts: the best `n` mutually distinct candidates, and the anchor nudged twice
/// (two random scales, then a normal draw per coordinate).
fn refinement_starts(
    rng: &mut SplitMix64,
    scored: &Scored,
    step: &InfillStep,
    n: usize,
) -> Vec<Vec<f64>> {
    let (blo, bhi) = (&step.lo, &step.hi);
    let mut starts: Vec<Vec<f64>> = Vec::new();
    for &i in &scored.order {
        if starts.len() >= n {
            break;
        }
        if scored.values[i].is_finite() && min_dist2(&scored.cands[i], &starts) > 1e-4 {
            starts.push(scored.cands[i].clone());
        }
    }
    if let Some(b) = step.anchor.as_ref() {
        for _ in 0..2 {
            let scale = 10f64.powf(-4.0 + 2.0 * rng.next_f64());
            starts.push(
                b.iter()
                    .enumerate()
                    .map(|(k, v)| (v + scale * rng.normal()).clamp(blo[k], bhi[k]))
                    .collect(),
            );
        }
    }
    starts
}

/// The local search: projected BFGS on the criterion from every start within the step's box
/// (in parallel, in index order); each result's point and criterion value.
fn refine(
    crit: &Criterion<'_>,
    starts: &[Vec<f64>],
    step: &InfillStep,
    max_iter: usize,
) -> Vec<Option<(Vec<f64>, f64)>> {
    let (lo, hi) = (&step.lo, &step.hi);
    starts
        .par_iter()
        .map(|s| {
            minimize_box(
                |u| {
                    crit.value_grad(u)
                        .map(|(v, g)| (-v, g.into_iter().map(|x| -x).collect()))
                },
                s,
                lo,
                hi,
                max_iter,
                0.2,
            )
            .map(|r| (r.x, -r.f))
        })
        .collect()
}

/// The point to propose. Pool: refined points first, then candidates; the best value that is
/// neither in the tabu basin nor within `min_d2` of `existing`. When every scored point is
/// (numerically) on the data, or in the basin: the candidate of largest σ of `full_gp`.
fn choose(
    crit: &Criterion<'_>,
    scored: &Scored,
    refined: Vec<Option<(Vec<f64>, f64)>>,
    step: &InfillStep,
    existing: &[Vec<f64>],
    min_d2: f64,
    full_gp: &Gp,
) -> Option<Vec<f64>> {
    let Scored {
        cands,
        values,
        order,
    } = scored;
    let mut pool: Vec<(f64, Vec<f64>)> = refined
        .into_iter()
        .flatten()
        .map(|(x, v)| (crit.value(&x).max(nan_low(v)), x))
        .collect();
    pool.extend(
        order
            .iter()
            .map(|&i| (nan_low(values[i]), cands[i].clone())),
    );
    let mut idx: Vec<usize> = (0..pool.len()).collect();
    idx.sort_by(|&a, &b| pool[b].0.total_cmp(&pool[a].0).then(a.cmp(&b)));
    let far_enough = |p: &[f64]| min_dist2(p, existing) >= min_d2;
    idx.iter()
        .copied()
        .find(|&i| {
            pool[i].0 > f64::NEG_INFINITY && !step.in_basin(&pool[i].1) && far_enough(&pool[i].1)
        })
        .map(|i| pool[i].1.clone())
        .or_else(|| {
            cands
                .iter()
                .filter(|c| far_enough(c))
                .map(|c| (full_gp.predict(c).map(|p| p.1).unwrap_or(0.0), c))
                .fold(None, |a: Option<(f64, &Vec<f64>)>, b| match a {
                    Some(a) if a.0 >= b.0 => Some(a),
                    _ => Some(b),
                })
                .map(|b| b.1.clone())
        })
}

fn nan_low(v: f64) -> f64 {
    if v.is_nan() { f64::NEG_INFINITY } else { v }
}
