//! One EGO step of a study ([`Runner::optimise`]): its checks, its EGO configuration, its
//! rounds (a round's points evaluated side by side, then told one by one in index order, each
//! checked against the guards), and its result: the best guard-feasible point, which
//! parameters sit on the box's edge, and the surrogate grid the GUI draws.

use rayon::prelude::*;

use super::cost::{CandidateFailure, candidate_cost, outcome, target_middle};
use super::guard::StepGuards;
use super::{
    IterationRecord, MetricWeight, RobustObjective, Runner, StepResult, StudyError, StudyEvent,
    SurrogateGrid, check_batch, step_started,
};
use crate::ego::{Ego, EgoConfig, EgoError, InitialDesign, Suggestion};
use crate::space::{ParamSpec, apply, start_point};
use epas_core::evaluation::{EvalOptions, Evaluation};
use epas_core::setup::Setup;
use epas_core::setup::load::get_param;

/// One evaluated point of a round: x, the setup at x (or why it could not be built) and
/// its cost with the evaluation (or why there is none).
type RoundPoint = (
    Vec<f64>,
    Result<Setup, String>,
    Result<(f64, Evaluation), CandidateFailure>,
);

/// What a step is run on, and its best point so far.
struct Step<'s> {
    name: &'s str,
    setup: &'s Setup,
    params: &'s [ParamSpec],
    metrics: &'s [MetricWeight],
    /// The ids of `metrics`.
    ids: Vec<String>,
    /// The step's start point (the setup's values, clamped into the box).
    start: Vec<f64>,
    /// Whether `start` is the step's start setup itself (see `optimise`).
    start_is_setup: bool,
    guards: StepGuards,
    /// The step's evaluation options: the groups of its own metrics.
    options: EvalOptions,
    /// The best guard-feasible point: x, cost, evaluation.
    best: Option<(Vec<f64>, f64, Evaluation)>,
    /// Points that lost a guard.
    guard_rejected: usize,
}

/// The evaluation of a round was cut short by a cancel: the step stops.
struct Cancelled;

impl Runner<'_> {
    /// One EGO optimisation from `setup`; returns the step result and the setup at its best.
    // Each argument is one field of the study spec, passed as the three-step process varies it.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn optimise(
        &mut self,
        step: &str,
        setup: &Setup,
        params: &[ParamSpec],
        metrics: &[MetricWeight],
        budget: usize,
        seed: u64,
        batch: usize,
    ) -> Result<(StepResult, Setup), StudyError> {
        let batch = check_batch(batch)?;
        check_step(step, setup, params, metrics, budget)?;
        let ids: Vec<String> = metrics.iter().map(|m| m.id.clone()).collect();
        let start = start_point(setup, params)?;
        let guards = StepGuards::for_step(&self.guards, &ids);
        // The step's start point is guard-feasible by construction when it is the step's start
        // setup itself (the study start, or a previous step's feasible best): no re-check.
        let start_is_setup = apply(setup, params, &start).is_ok_and(|s| s == *setup);
        let mut ego = step_ego(params, &start, seed, budget)?;
        if !self.announced {
            (self.on_event)(step_started(step, params));
        }
        let options = self.options_for(&ids);
        let mut run = Step {
            name: step,
            setup,
            params,
            metrics,
            ids,
            start,
            start_is_setup,
            guards,
            options,
            best: None,
            guard_rejected: 0,
        };
        let mut round = 0usize;
        while ego.evaluations() < budget {
            if self.cancel.is_cancelled() {
                self.stopped = true;
                break;
            }
            // The initial design's points do not depend on any result: a round takes all that
            // are left, evaluated side by side, whatever the batch size. Told in order, they
            // give the history of asking them one by one (only `round` tells them apart).
            let suggestions = match ego.ask_batch(batch.max(ego.design_remaining())) {
                Ok(s) => s,
                Err(EgoError::Stopped(_)) => break,
                Err(e) => return Err(e.into()),
            };
            let evaluated = self.evaluate_round(&run, suggestions);
            if let Err(Cancelled) = self.tell_round(&mut run, &mut ego, round, evaluated)? {
                self.stopped = true;
                break;
            }
            round += 1;
        }
        self.finish_step(run)
    }

    /// The round's points, evaluated in parallel and collected in index order (each
    /// evaluation is deterministic, so the order of completion does not matter).
    fn evaluate_round(&mut self, run: &Step<'_>, suggestions: Vec<Suggestion>) -> Vec<RoundPoint> {
        let (setup, params, metrics) = (run.setup, run.params, run.metrics);
        let options = &run.options;
        let evaluator = self.evaluator;
        let robust = self.robust.as_ref();
        let evaluated: Vec<RoundPoint> = suggestions
            .into_par_iter()
            .map(|suggestion| {
                let x = suggestion.x;
                let candidate = apply(setup, params, &x).map_err(|e| e.to_string());
                let evaluated = match &candidate {
                    // A cancelled evaluation comes back as `CandidateFailure::Cancelled`:
                    // `tell_round` stops there, before EGO is told.
                    Ok(s) => candidate_cost(evaluator, robust, s, setup, options, metrics),
                    Err(e) => Err(CandidateFailure::Failed(e.clone())),
                };
                (x, candidate, evaluated)
            })
            .collect();
        // With robust tuning each candidate is also evaluated on every variant.
        self.evaluations += evaluated
            .iter()
            .filter(|(_, candidate, _)| candidate.is_ok())
            .count()
            * (1 + robust.map_or(0, RobustObjective::variants));
        evaluated
    }

    /// Tells EGO a round's points one by one in index order, as a round of one would: the
    /// guard re-check depends on the best so far, which the earlier points of the round may
    /// have moved. Each point is checked, told, recorded and reported.
    fn tell_round(
        &mut self,
        run: &mut Step<'_>,
        ego: &mut Ego,
        round: usize,
        evaluated: Vec<RoundPoint>,
    ) -> Result<Result<(), Cancelled>, StudyError> {
        for (x, candidate, evaluated) in evaluated {
            // A point whose evaluation the cancel cut short has nothing to tell, and neither
            // have the ones after it. The points before it finished: they are told, so a
            // study stopped in a round keeps them, as one stopped between rounds does.
            let evaluated = match evaluated {
                Ok(done) => Ok(done),
                Err(CandidateFailure::Failed(why)) => Err(why),
                Err(CandidateFailure::Cancelled) => return Ok(Err(Cancelled)),
            };
            // Guards: free ones always, the others only where the point would be the new
            // best.
            let point = match (&evaluated, &candidate) {
                (Ok((c, e)), Ok(s)) => Some((*c, e, s)),
                _ => None,
            };
            let best = run.best.as_ref().map(|(_, b, _)| *b);
            let known_feasible = run.start_is_setup && x == run.start;
            let Some(guards) = self.point_guards(&run.guards, point, best, known_feasible) else {
                // A cancelled re-check decides nothing: the point is not told.
                return Ok(Err(Cancelled));
            };
            let (report, cost, failure, eval) = match evaluated {
                Ok((c, e)) => {
                    let told = c + guards.penalty;
                    (ego.tell(&x, told)?, Some(told), None, Some(e))
                }
                Err(why) => (ego.tell_failed(&x)?, None, Some(why), None),
            };
            if !guards.lost.is_empty() {
                run.guard_rejected += 1;
                self.guard.rejected += 1;
            } else if let (Some(c), Some(e)) = (cost, &eval)
                && run.best.as_ref().is_none_or(|(_, b, _)| c < *b)
            {
                run.best = Some((x.clone(), c, e.clone()));
            }
            let record = IterationRecord {
                step: run.name.to_string(),
                iteration: report.iteration,
                round,
                x,
                cost,
                best_cost: run.best.as_ref().map(|(_, c, _)| *c),
                guard_lost: guards.lost,
                guard_penalty: guards.penalty,
                guard_checked: guards.checked,
                metrics: metrics_at(&run.ids, eval.as_ref()),
                theta: report.theta.clone(),
                failure,
            };
            let surrogate = surrogate_grid(ego, run.params);
            self.history.push(record.clone());
            (self.on_event)(StudyEvent::Iteration { record, surrogate });
        }
        Ok(Ok(()))
    }

    /// The step's result and the setup at its best, announced as finished.
    fn finish_step(&mut self, run: Step<'_>) -> Result<(StepResult, Setup), StudyError> {
        let Step {
            name: step,
            setup,
            params,
            metrics,
            ids,
            best,
            guard_rejected,
            ..
        } = run;
        // Without a (guard-feasible) best the step changes nothing: the setup is kept as it
        // was, not moved to the unproven start point of the box.
        let (best_x, best_cost, best_eval, tuned) = match best {
            Some((x, c, e)) => {
                let tuned = apply(setup, params, &x)?;
                (x, Some(c), Some(e), tuned)
            }
            None => {
                let current = params
                    .iter()
                    .map(|p| get_param(setup, &p.path))
                    .collect::<Result<Vec<f64>, _>>()?;
                (current, None, None, setup.clone())
            }
        };
        (self.on_event)(StudyEvent::StepFinished {
            step: step.to_string(),
            best_x: best_x.clone(),
            best_cost,
        });
        let result = StepResult {
            step: step.to_string(),
            params: params.to_vec(),
            metrics: metrics.to_vec(),
            best_metrics: ids
                .iter()
                .map(|id| outcome(best_eval.as_ref(), setup, id))
                .collect(),
            on_edge: if best_cost.is_some() {
                on_box_edge(params, &best_x)
            } else {
                Vec::new()
            },
            best_x,
            best_cost,
            guard_rejected,
        };
        Ok((result, tuned))
    }
}

/// The study file's errors a step finds before any evaluation: no parameters or metrics, no
/// budget, a metric without a two-sided target.
fn check_step(
    step: &str,
    setup: &Setup,
    params: &[ParamSpec],
    metrics: &[MetricWeight],
    budget: usize,
) -> Result<(), StudyError> {
    if params.is_empty() || metrics.is_empty() {
        return Err(StudyError::Invalid(format!(
            "{step}: needs parameters and metrics"
        )));
    }
    if budget == 0 {
        return Err(StudyError::Invalid(format!(
            "{step}: the budget is 0 evaluations"
        )));
    }
    for m in metrics {
        target_middle(setup, &m.id).map_err(|why| StudyError::Invalid(format!("{step}: {why}")))?;
    }
    Ok(())
}

/// The step's EGO: the box of `params`, a design of `start` plus 2·d + 1 Latin-hypercube
/// points, at most `budget` evaluations.
fn step_ego(
    params: &[ParamSpec],
    start: &[f64],
    seed: u64,
    budget: usize,
) -> Result<Ego, EgoError> {
    let mut config = EgoConfig::new(params.iter().map(|p| (p.min, p.max)).collect(), seed);
    config.initial_design = InitialDesign::StartPlusLhs {
        start: Some(start.to_vec()),
        n: 2 * params.len() + 1,
    };
    config.max_evaluations = Some(budget);
    // J is an RMS of relative deviations: bounded, never spanning decades, so the identity
    // model is right. With the automatic log switch the multi-metric step of the default
    // three-step study ended at J = 0.381 instead of 0.231 (same seed and budget).
    config.auto_transform = false;
    Ego::new(config)
}

/// The study metrics `ids` in `eval` (`None` = refused, or no evaluation).
fn metrics_at(ids: &[String], eval: Option<&Evaluation>) -> Vec<(String, Option<f64>)> {
    ids.iter()
        .map(|id| {
            (
                id.clone(),
                eval.and_then(|e| e.metrics.iter().find(|m| &m.id == id))
                    .and_then(|m| m.value),
            )
        })
        .collect()
}

/// Share of a parameter's range within which a best value counts as on the box's edge.
pub const EDGE_FRACTION: f64 = 1e-3;

/// Which edge of the box [min, max] `v` lies on (within [`EDGE_FRACTION`] of the range):
/// "lower", "upper", or `None` inside.
pub fn box_edge(min: f64, max: f64, v: f64) -> Option<&'static str> {
    let tol = EDGE_FRACTION * (max - min);
    if v <= min + tol {
        Some("lower")
    } else if v >= max - tol {
        Some("upper")
    } else {
        None
    }
}

/// The parameters of `x` that lie on an edge of their box, as "label = value (lower edge)".
fn on_box_edge(params: &[ParamSpec], x: &[f64]) -> Vec<String> {
    params
        .iter()
        .zip(x)
        .filter_map(|(p, &v)| {
            let edge = box_edge(p.min, p.max, v)?;
            Some(format!("{} = {v:.4} ({edge} edge)", p.display_name()))
        })
        .collect()
}

/// The surrogate mean on a 24×24 grid for 2-D spaces (the GUI heat map).
fn surrogate_grid(ego: &Ego, params: &[ParamSpec]) -> Option<SurrogateGrid> {
    if params.len() != 2 {
        return None;
    }
    let model = ego.model()?;
    let n = 24;
    let (x0, x1, y0, y1) = (params[0].min, params[0].max, params[1].min, params[1].max);
    let mut mean = Vec::with_capacity(n * n);
    for j in 0..n {
        for i in 0..n {
            let x = x0 + (x1 - x0) * i as f64 / (n - 1) as f64;
            let y = y0 + (y1 - y0) * j as f64 / (n - 1) as f64;
            mean.push(model.predict(&[x, y]).map_or(f64::NAN, |(m, _)| m));
        }
    }
    Some(SurrogateGrid {
        x_range: (x0, x1),
        y_range: (y0, y1),
        n,
        mean,
    })
}
