//! EGO (Efficient Global Optimisation) as an ask/tell state machine.
//!
//! Owns the optimisation loop of docs/optimiser.md: box bounds mapped to the unit cube, the seeded initial
//! design, the kriging refit policy (warm start plus Latin-hypercube starts, periodic full
//! multistart), the infill criterion (LogEI by default, plain EI or a lower confidence bound),
//! its search (space-filling candidates, then projected-BFGS refinement), failure handling and
//! the stop rules, and batches of proposals (see [`Ego::ask_batch`]). The surrogate itself lives
//! in [`super::gp`].
//!
//! Determinism: the only randomness is one [`SplitMix64`] in the state, drawn on the calling
//! thread; parallel work (hyper-parameter restarts, candidate scoring, refinements) is collected
//! in index order, so a seed gives bit-identical traces for any rayon thread count.
//!
//! Units: everything public is in real units (the user's bounds) except where a name says
//! `unit`. [`InitialDesign::Given`] takes real units.
//!
//! This module owns the state machine (ask, tell, the design, the refit); where an infill
//! point goes is `infill`'s job.

// Index loops mirror the matrix formulas they implement.
#![allow(clippy::needless_range_loop)]

use std::collections::VecDeque;

use super::gp::{Gp, LikelihoodData, THETA_MAX, THETA_MIN};

pub use super::acquisition::*;
pub use super::design::SplitMix64;
use super::design::*;
pub use super::ego_types::*;
pub use super::surrogate::Surrogate;
use super::surrogate::YTransform;

mod infill;

// ---------------------------------------------------------------------------------------------
// The optimiser

/// Relative improvement (of the observed cost range) over the stall window below which the
/// search counts as stalled.
const STALL_FRACTION: f64 = 1e-3;

#[derive(Debug, Clone)]
struct Observation {
    unit: Vec<f64>,
    x: Vec<f64>,
    /// `None` for a failed evaluation.
    y: Option<f64>,
}

#[derive(Debug, Clone)]
struct Pending {
    suggestion: Suggestion,
    unit: Vec<f64>,
}

/// The EGO ask/tell state machine.
#[derive(Debug, Clone)]
pub struct Ego {
    config: EgoConfig,
    d: usize,
    rng: SplitMix64,
    design: VecDeque<Vec<f64>>,
    /// Asked but not yet told, in the order they were proposed.
    pending: Vec<Pending>,
    obs: Vec<Observation>,
    gp: Option<Gp>,
    transform: YTransform,
    model_dirty: bool,
    refits_since_full: usize,
    infills: usize,
    last_ll_per_point: Option<f64>,
    /// Whether the surrogate models the log of the shifted cost (see `refit`).
    use_log: bool,
    history: Vec<IterationReport>,
    stop: Option<StopReason>,
}

impl Ego {
    pub fn new(config: EgoConfig) -> Result<Self, EgoError> {
        let d = config.bounds.len();
        if d == 0 {
            return Err(EgoError::InvalidBounds("no parameters".into()));
        }
        for (i, (lo, hi)) in config.bounds.iter().enumerate() {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(EgoError::InvalidBounds(format!(
                    "parameter {i}: need finite lo < hi, got ({lo}, {hi})"
                )));
            }
        }
        if let Infill::Lcb { kappa } = config.infill
            && !(kappa.is_finite() && kappa >= 0.0)
        {
            return Err(EgoError::InvalidConfig(format!(
                "LCB kappa must be finite and ≥ 0, got {kappa}"
            )));
        }
        if !(config.min_distance.is_finite() && config.min_distance >= 0.0) {
            return Err(EgoError::InvalidConfig("min_distance must be ≥ 0".into()));
        }
        if config.candidates_per_dim == 0 {
            return Err(EgoError::InvalidConfig(
                "candidates_per_dim must be ≥ 1".into(),
            ));
        }
        let mut rng = SplitMix64::new(config.seed);
        let to_unit = |p: &[f64], what: &str| -> Result<Vec<f64>, EgoError> {
            if p.len() != d {
                return Err(EgoError::InvalidDesign(format!(
                    "{what} has {} coordinates, expected {d}",
                    p.len()
                )));
            }
            unit_of(&config.bounds, p).map_err(|e| EgoError::InvalidDesign(format!("{what}: {e}")))
        };
        let design: Vec<Vec<f64>> = match &config.initial_design {
            InitialDesign::Given(pts) => {
                if pts.is_empty() {
                    return Err(EgoError::InvalidDesign("no points".into()));
                }
                pts.iter()
                    .enumerate()
                    .map(|(i, p)| to_unit(p, &format!("point {i}")))
                    .collect::<Result<_, _>>()?
            }
            InitialDesign::StartPlusLhs { start, n } => {
                let mut pts = Vec::new();
                if let Some(s) = start {
                    pts.push(to_unit(s, "start point")?);
                }
                let m = n.saturating_sub(pts.len());
                let lhs = maximin_lhs(&mut rng, m, d, &pts);
                pts.extend(lhs);
                if pts.is_empty() {
                    return Err(EgoError::InvalidDesign("n = 0 and no start point".into()));
                }
                pts
            }
        };
        Ok(Self {
            config,
            d,
            rng,
            design: design.into(),
            pending: Vec::new(),
            obs: Vec::new(),
            gp: None,
            transform: YTransform::Identity,
            model_dirty: false,
            refits_since_full: 0,
            infills: 0,
            last_ll_per_point: None,
            use_log: false,
            history: Vec::new(),
            stop: None,
        })
    }

    pub fn config(&self) -> &EgoConfig {
        &self.config
    }

    pub fn dim(&self) -> usize {
        self.d
    }

    /// Initial-design points not yet asked for. They do not depend on any result, so a caller
    /// may ask for all of them at once and evaluate them side by side: telling them in order
    /// gives the same state as asking and telling them one by one.
    pub fn design_remaining(&self) -> usize {
        self.design.len()
    }

    /// Number of told evaluations (failed included).
    pub fn evaluations(&self) -> usize {
        self.obs.len()
    }

    pub fn history(&self) -> &[IterationReport] {
        &self.history
    }

    pub fn stop_reason(&self) -> Option<&StopReason> {
        self.stop.as_ref()
    }

    /// Best successful evaluation (real units, cost).
    pub fn best(&self) -> Option<(Vec<f64>, f64)> {
        self.best_index().and_then(|i| {
            let o = &self.obs[i];
            o.y.map(|y| (o.x.clone(), y))
        })
    }

    /// The current surrogate, once one has been fitted.
    pub fn model(&self) -> Option<Surrogate<'_>> {
        self.gp.as_ref().map(|gp| Surrogate {
            gp,
            bounds: &self.config.bounds,
            transform: self.transform,
        })
    }

    /// Whether the last `window` evaluations improved the best successful cost by less than
    /// `STALL_FRACTION` of the observed cost range.
    fn stalled(&self, window: usize) -> bool {
        let n = self.obs.len();
        if n < window + 1 {
            return false;
        }
        let best_of =
            |obs: &[Observation]| obs.iter().filter_map(|o| o.y).fold(f64::INFINITY, f64::min);
        let (before, now) = (best_of(&self.obs[..n - window]), best_of(&self.obs));
        let ys = self.obs.iter().filter_map(|o| o.y);
        let range = ys.clone().fold(f64::NEG_INFINITY, f64::max) - ys.fold(f64::INFINITY, f64::min);
        before.is_finite() && before - now <= STALL_FRACTION * range
    }

    fn best_index(&self) -> Option<usize> {
        let mut best: Option<(usize, f64)> = None;
        for (i, o) in self.obs.iter().enumerate() {
            if let Some(y) = o.y
                && best.is_none_or(|(_, b)| y < b)
            {
                best = Some((i, y));
            }
        }
        best.map(|b| b.0)
    }

    fn to_real(&self, u: &[f64]) -> Vec<f64> {
        u.iter()
            .zip(&self.config.bounds)
            .map(|(v, (lo, hi))| lo + v * (hi - lo))
            .collect()
    }

    /// The next point to evaluate. Asking again before telling returns the same suggestion
    /// (the first outstanding one, when a batch is pending).
    pub fn ask(&mut self) -> Result<Suggestion, EgoError> {
        let mut batch = self.ask_batch(1)?;
        // ask_batch(1) returns exactly one suggestion or an error.
        batch.pop().ok_or_else(|| {
            EgoError::InvalidConfig("internal: ask_batch(1) returned no suggestion".into())
        })
    }

    /// Up to `q` points to evaluate together (e.g. in parallel), then [`Self::tell`] (or
    /// [`Self::tell_failed`]) each, in any order.
    ///
    /// The points still outstanding (asked, not told) come first and count towards `q`; new ones
    /// are proposed until `q` are outstanding, so asking again before telling returns the same
    /// batch. Fewer than `q` come back when `max_evaluations` leaves less room, or when the EI
    /// stop rule fires after the first (the rule then stops the next ask). With `q = 1` this is
    /// exactly [`Self::ask`].
    ///
    /// The points of a batch are proposed one after another by the usual rules, each seeing the
    /// earlier outstanding points as fantasy observations (see [`BatchFantasy`]: by default the
    /// Kriging believer, y = the surrogate mean there) in a surrogate that keeps the fitted θ and
    /// redoes only its data part: the fantasies collapse σ around the points already chosen, so
    /// the next is chosen elsewhere. The minimum distance holds to the outstanding points too.
    /// The initial design fills a batch first; a batch that outruns the design continues with
    /// infills on a surrogate of the points told so far. The local/global alternation
    /// (`local_every`) counts proposals, not batches: with the default `local_every = 2`, a batch
    /// of 2 is one global and one local step. The stall test reads only told evaluations, so
    /// every point of a batch sees the same stall state; when stalled, its global points are the
    /// tabu ones and its local points keep refining the incumbent.
    pub fn ask_batch(&mut self, q: usize) -> Result<Vec<Suggestion>, EgoError> {
        if q == 0 {
            return Err(EgoError::InvalidConfig(
                "batch size must be ≥ 1, got 0".into(),
            ));
        }
        if let Some(s) = &self.stop {
            return Err(EgoError::Stopped(s.clone()));
        }
        let mut want = q;
        if let Some(max) = self.config.max_evaluations {
            if self.obs.len() >= max {
                let reason = StopReason::MaxEvaluations(max);
                self.stop = Some(reason.clone());
                return Err(EgoError::Stopped(reason));
            }
            want = want.min(max - self.obs.len());
        }
        while self.pending.len() < want {
            match self.propose_next() {
                Ok(p) => self.pending.push(p),
                // The batch so far is still worth evaluating; the stop holds for the next ask.
                Err(EgoError::Stopped(_)) if !self.pending.is_empty() => break,
                Err(e) => return Err(e),
            }
        }
        Ok(self
            .pending
            .iter()
            .take(want)
            .map(|p| p.suggestion.clone())
            .collect())
    }

    /// One new suggestion: the next design point, or an infill.
    fn propose_next(&mut self) -> Result<Pending, EgoError> {
        if let Some(u) = self.design.pop_front() {
            let suggestion = Suggestion {
                x: self.to_real(&u),
                kind: SuggestionKind::Initial,
                mean: None,
                sigma: None,
                log_ei: None,
            };
            return Ok(Pending {
                suggestion,
                unit: u,
            });
        }
        if self.model_dirty || self.gp.is_none() {
            self.refit()?;
        }
        let (unit, mean, sigma, log_ei) = self.propose()?;
        let suggestion = Suggestion {
            x: self.to_real(&unit),
            kind: SuggestionKind::Infill,
            mean,
            sigma,
            log_ei,
        };
        Ok(Pending { suggestion, unit })
    }

    /// The pending points as fantasy observations (unit point, y in surrogate units) for the
    /// next proposal of a batch; empty when nothing is pending or no surrogate exists.
    fn fantasies(&self) -> Vec<(Vec<f64>, f64)> {
        let Some(gp) = self.gp.as_ref() else {
            return Vec::new();
        };
        self.pending
            .iter()
            .filter_map(|p| {
                let y = match self.config.batch_fantasy {
                    BatchFantasy::KrigingBeliever => gp.predict(&p.unit).ok()?.0,
                    BatchFantasy::ConstantLiarMin => gp.y_min(),
                };
                y.is_finite().then(|| (p.unit.clone(), y))
            })
            .collect()
    }

    /// Record an evaluation. A non-finite `y` is recorded as a failure (see [`Self::tell_failed`]).
    pub fn tell(&mut self, x: &[f64], y: f64) -> Result<IterationReport, EgoError> {
        self.record(x, if y.is_finite() { Some(y) } else { None })
    }

    /// Record a failed evaluation: the point is kept, marked, and modelled with the worst
    /// successful cost so the search moves away from it.
    pub fn tell_failed(&mut self, x: &[f64]) -> Result<IterationReport, EgoError> {
        self.record(x, None)
    }

    fn record(&mut self, x: &[f64], y: Option<f64>) -> Result<IterationReport, EgoError> {
        if x.len() != self.d {
            return Err(EgoError::Dimension {
                expected: self.d,
                got: x.len(),
            });
        }
        let mut suggested = None;
        let unit = match self
            .pending
            .iter()
            .position(|p| p.suggestion.x.as_slice() == x)
        {
            Some(i) => {
                let p = self.pending.remove(i);
                suggested = Some(p.suggestion.kind);
                p.unit
            }
            None => unit_of(&self.config.bounds, x)?,
        };
        self.obs.push(Observation {
            unit,
            x: x.to_vec(),
            y,
        });
        self.model_dirty = true;
        // Refit as soon as the design (or a batch) is done, so the report and `model()` show the
        // new surrogate; within a batch the refit waits for its last point.
        let mut full_refit = false;
        if self.design.is_empty() && self.pending.is_empty() {
            full_refit = self.refit()?;
        }
        let best = self.best();
        let report = IterationReport {
            iteration: self.obs.len() - 1,
            x: x.to_vec(),
            y: y.unwrap_or(f64::NAN),
            failed: y.is_none(),
            suggested,
            best_x: best.as_ref().map(|b| b.0.clone()),
            best_y: best.map(|b| b.1),
            theta: self
                .gp
                .as_ref()
                .map(|g| g.theta().to_vec())
                .unwrap_or_default(),
            log_likelihood: self.gp.as_ref().map(|g| g.log_likelihood()),
            full_refit,
        };
        self.history.push(report.clone());
        Ok(report)
    }

    /// Training set: failed points get the worst successful cost, near-duplicates are merged
    /// (mean y) so the correlation matrix stays factorable.
    fn training_set(&self, log: bool) -> Option<(Vec<Vec<f64>>, Vec<f64>, YTransform)> {
        let ys: Vec<f64> = self.obs.iter().filter_map(|o| o.y).collect();
        if ys.is_empty() {
            return None;
        }
        let y_max = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let transform = if log {
            YTransform::log_of(&ys)
        } else {
            YTransform::Identity
        };
        let mut xs: Vec<Vec<f64>> = Vec::with_capacity(self.obs.len());
        let mut sums: Vec<(f64, usize)> = Vec::with_capacity(self.obs.len());
        for o in &self.obs {
            let t = transform.forward(o.y.unwrap_or(y_max));
            match xs.iter().position(|p| dist2(p, &o.unit) < 1e-20) {
                Some(i) => {
                    sums[i].0 += t;
                    sums[i].1 += 1;
                }
                None => {
                    xs.push(o.unit.clone());
                    sums.push((t, 1));
                }
            }
        }
        let y = sums.iter().map(|(s, c)| s / *c as f64).collect();
        Some((xs, y, transform))
    }

    fn theta_starts(&mut self, k: usize) -> Vec<Vec<f64>> {
        let (lo, hi) = (THETA_MIN.ln(), THETA_MAX.ln());
        latin_hypercube(&mut self.rng, k, self.d)
            .into_iter()
            .map(|p| p.iter().map(|u| (lo + u * (hi - lo)).exp()).collect())
            .collect()
    }

    /// Refit the surrogate; returns whether a full multistart was run.
    ///
    /// With `auto_transform`, every full refit fits both the identity and the log of the shifted
    /// cost and keeps the one of higher likelihood of the original costs (kriging likelihood
    /// plus the standardisation scale and the transform's Jacobian); the refits in between keep
    /// that choice.
    fn refit(&mut self) -> Result<bool, EgoError> {
        self.model_dirty = false;
        if self.obs.iter().all(|o| o.y.is_none()) {
            self.gp = None;
            return Ok(false);
        }
        let warm = self.gp.as_ref().map(|g| g.theta().to_vec());
        let mut full = warm.is_none() || self.refits_since_full + 1 >= self.config.full_refit_every;
        let mut starts: Vec<Vec<f64>> = Vec::new();
        if let Some(w) = &warm {
            starts.push(w.clone());
        } else {
            // A mid-range isotropic start besides the Latin hypercube ones.
            starts.push(vec![1.0; self.d]);
        }
        let k = if full {
            self.config.full_refit_starts
        } else {
            self.config.fit_starts
        };
        starts.extend(self.theta_starts(k));
        let kinds: Vec<bool> = if self.config.log_transform {
            vec![true]
        } else if !self.config.auto_transform {
            vec![false]
        } else if full {
            vec![false, true]
        } else {
            vec![self.use_log]
        };
        let max_iter = self.config.fit_max_iter;
        let prior = self.config.theta_prior;
        let mut chosen: Option<(f64, bool, LikelihoodData, super::gp::FitOutcome, YTransform)> =
            None;
        for &log in &kinds {
            let Some((xs, ys, transform)) = self.training_set(log) else {
                continue;
            };
            let data = LikelihoodData::new(self.config.kernel, &xs, &ys)?;
            // The challenger transform gets the warm start and one Latin-hypercube start only,
            // which keeps the comparison cheap; a switch then gets its own full refits.
            let these = if kinds.len() > 1 && log != self.use_log && warm.is_some() {
                &starts[..starts.len().min(2)]
            } else {
                &starts[..]
            };
            let outcome = match Gp::fit(data.clone(), these, max_iter, prior) {
                Ok(o) => o,
                // The challenger failing to fit leaves the first kind's model.
                Err(_) if chosen.is_some() => continue,
                Err(e) => return Err(e.into()),
            };
            let n = ys.len() as f64;
            let jacobian = if log { -ys.iter().sum::<f64>() } else { 0.0 };
            let score = outcome.gp.log_likelihood() - n * outcome.gp.y_scale().ln() + jacobian;
            if chosen.as_ref().is_none_or(|c| score > c.0) {
                chosen = Some((score, log, data, outcome, transform));
            }
        }
        let Some((_, log, data, mut outcome, transform)) = chosen else {
            self.gp = None;
            return Ok(false);
        };
        let n = data.n();
        let ll = outcome.gp.log_likelihood() / n as f64;
        if !full
            && let Some(prev) = self.last_ll_per_point
            && ll < prev - 0.5
        {
            // The warm-started optimum got much worse: the landscape changed, search widely.
            let more = self.theta_starts(self.config.full_refit_starts);
            let extra = Gp::fit(data, &more, max_iter, prior)?;
            if extra.gp.log_likelihood() > outcome.gp.log_likelihood() {
                outcome = extra;
            }
            full = true;
        }
        self.use_log = log;
        self.transform = transform;
        self.refits_since_full = if full { 0 } else { self.refits_since_full + 1 };
        self.last_ll_per_point = Some(outcome.gp.log_likelihood() / n as f64);
        self.gp = Some(outcome.gp);
        Ok(full)
    }
}

/// Real → unit cube, rejecting non-finite or out-of-bounds coordinates (1e-9 relative slack,
/// then clamped).
fn unit_of(bounds: &[(f64, f64)], x: &[f64]) -> Result<Vec<f64>, EgoError> {
    x.iter()
        .zip(bounds)
        .enumerate()
        .map(|(i, (v, (lo, hi)))| {
            if !v.is_finite() {
                return Err(EgoError::NonFiniteX);
            }
            let u = (v - lo) / (hi - lo);
            if !(-1e-9..=1.0 + 1e-9).contains(&u) {
                return Err(EgoError::OutOfBounds {
                    index: i,
                    value: *v,
                });
            }
            Ok(u.clamp(0.0, 1.0))
        })
        .collect()
}
