//! The seed paper's three-step process: i) one optimisation per metric over the BST
//! parameters, side by side where the pool has two threads or more; ii) the eq. 7 weights by
//! central differences at each single optimum, their points side by side; iii) the weighted
//! multi-metric optimisation (eq. 8); iv) the global step with the BST fixed, on the study's
//! own parameters or on those it chooses from candidates by a sensitivity table at the multi
//! optimum ([`GlobalChoice`]). Each step's initial design is one round, evaluated side by side
//! (see `optimise`). This module owns the process, its choice of the global parameters and the
//! checks of a three-step study file.

use serde::Serialize;

use super::{
    MetricOutcome, MetricWeight, Runner, StepResult, StudyError, StudyResult, ThreeStepSpec,
    step_started,
};
use crate::space::{ParamSpec, apply};
use epas_core::evaluation::EvalError;
use epas_core::setup::Setup;

/// The most parameters the global step chooses (the seed tuned one; three keep its EGO a
/// low-dimensional search within the budget).
pub const NEXT_MAX_RANGE: std::ops::RangeInclusive<usize> = 1..=3;

pub(super) fn default_next_max() -> usize {
    *NEXT_MAX_RANGE.end()
}

/// A candidate is chosen when its effect is at least this share of the largest candidate's
/// (and it is among the `next_max` largest): a parameter that moves the metrics still
/// outside by a small fraction of what the best one does only widens the search.
pub const CHOICE_SHARE: f64 = 0.25;

/// How the global step's parameters were chosen: each candidate evaluated at both ends of its
/// box at the multi step's optimum, its effect on each study metric still outside its target
/// as the span of M over the two ends and the optimum itself, over the target band's width.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GlobalChoice {
    /// The study metrics outside their target at the multi step's optimum (all of them when
    /// none is): the effects are summed over these.
    pub metrics: Vec<String>,
    pub rows: Vec<ChoiceRow>,
}

/// One candidate of [`GlobalChoice`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChoiceRow {
    pub param: ParamSpec,
    /// Per metric of [`GlobalChoice::metrics`]: the span of M over the box's ends and the
    /// multi optimum, over the band width; `None` when fewer than two of the three have it.
    pub effects: Vec<(String, Option<f64>)>,
    /// The sum of the effects (a refused one counts 0; 0 for a failed candidate).
    pub score: f64,
    pub chosen: bool,
    /// Why an evaluation at an end of the box failed: such a candidate is never chosen.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
}

/// The study file's own errors, found before any evaluation: the eq. 7 parameter, and the
/// global step's parameters or candidates (each box an interval, no path twice or shared
/// with the BST, not both given).
pub(super) fn check_three_step(t: &ThreeStepSpec) -> Result<(), StudyError> {
    let invalid = |why: String| Err(StudyError::Invalid(why));
    if t.weight_param >= t.bst.len() {
        return invalid(format!(
            "weight_param {} is not an index of bst",
            t.weight_param
        ));
    }
    match (t.next.is_empty(), t.next_candidates.is_empty()) {
        (true, true) => {
            return invalid(
                "next and next_candidates are both empty: the global step needs its \
                 parameters, or candidates to choose them from"
                    .into(),
            );
        }
        (false, false) => {
            return invalid(
                "next and next_candidates are both given: the global step takes either the \
                 study's own parameters (next) or chooses among candidates (next_candidates)"
                    .into(),
            );
        }
        _ => {}
    }
    if !NEXT_MAX_RANGE.contains(&t.next_max) {
        return invalid(format!(
            "next_max = {}: the global step chooses {}–{} parameters",
            t.next_max,
            NEXT_MAX_RANGE.start(),
            NEXT_MAX_RANGE.end()
        ));
    }
    let mut seen: Vec<&str> = t.bst.iter().map(|p| p.path.as_str()).collect();
    for p in t.next.iter().chain(&t.next_candidates) {
        if !(p.min.is_finite() && p.max.is_finite() && p.min < p.max) {
            return invalid(format!(
                "{}: bounds [{}, {}] are not an interval (finite min < max)",
                p.path, p.min, p.max
            ));
        }
        if seen.contains(&p.path.as_str()) {
            return invalid(format!(
                "{}: named twice among bst, next and next_candidates",
                p.path
            ));
        }
        seen.push(&p.path);
    }
    Ok(())
}

pub(super) fn three_step(
    runner: &mut Runner<'_>,
    setup: &Setup,
    t: &ThreeStepSpec,
) -> Result<StudyResult, StudyError> {
    // i) Single metric, one optimisation per metric from the same start.
    let Singles {
        mut steps,
        optima,
        stopped,
    } = single_steps(runner, setup, t)?;
    if stopped {
        return finish(runner, setup.clone(), steps, Vec::new());
    }
    // ii) Eq. 7 weights at each metric's optimum.
    let Some(weights) = eq7_weights(runner, setup, t, &optima)? else {
        return finish(runner, setup.clone(), steps, Vec::new());
    };
    // iii) Multiple metrics with those weights (eq. 8), from the original start.
    let (step, tuned_bst) = runner.optimise(
        "multi",
        setup,
        &t.bst,
        &weights,
        t.budget_multi,
        t.options.seed + 100,
        t.options.batch,
    )?;
    let multi_outcome = step.best_metrics.clone();
    steps.push(step);
    if runner.stopped {
        return finish(runner, tuned_bst, steps, weights);
    }
    // iv) Global: the optimised BST fixed, the next parameters optimised on the same cost:
    // the study's own, or those of the candidates with the largest effect on the metrics
    // still outside (the seed chose active damping from its Figure-12 sensitivity table).
    let (next, choice) = if t.next.is_empty() {
        let Some(choice) = choose_global(runner, &tuned_bst, t, &multi_outcome)? else {
            return finish(runner, tuned_bst, steps, weights);
        };
        let next: Vec<ParamSpec> = choice
            .rows
            .iter()
            .filter(|r| r.chosen)
            .map(|r| r.param.clone())
            .collect();
        (next, Some(choice))
    } else {
        (t.next.clone(), None)
    };
    runner.global_choice = choice;
    let (step, tuned) = runner.optimise(
        "global",
        &tuned_bst,
        &next,
        &weights,
        t.budget_global,
        t.options.seed + 200,
        t.options.batch,
    )?;
    steps.push(step);
    finish(runner, tuned, steps, weights)
}

/// What step i left.
struct Singles {
    /// One per metric, in metric order (up to the one the study was stopped in).
    steps: Vec<StepResult>,
    /// The best point of each of `steps`.
    optima: Vec<Vec<f64>>,
    /// Whether the study was stopped in step i: the process ends there.
    stopped: bool,
}

/// Step i: one optimisation per metric from the same start. They are independent, so
/// with two or more workers in the pool they run side by side (each on a forked runner,
/// merged in metric order: history and results are those of running them one after
/// another). They are announced together, in order, and their iterations go out live as they
/// come, each naming its step. With one worker they run in turn.
fn single_steps(
    runner: &mut Runner<'_>,
    setup: &Setup,
    t: &ThreeStepSpec,
) -> Result<Singles, StudyError> {
    let single = |runner: &mut Runner<'_>, k: usize, id: &String| {
        runner.optimise(
            &format!("single {id}"),
            setup,
            &t.bst,
            &[MetricWeight {
                id: id.clone(),
                weight: 1.0,
            }],
            t.budget_single,
            t.options.seed + k as u64,
            t.options.batch,
        )
    };
    let mut steps = Vec::new();
    let mut optima: Vec<Vec<f64>> = Vec::new();
    let mut stopped = false;
    if rayon::current_num_threads() >= 2 && t.metrics.len() >= 2 {
        for id in &t.metrics {
            (runner.on_event)(step_started(&format!("single {id}"), &t.bst));
        }
        let order: Vec<usize> = (0..t.metrics.len()).collect();
        let base = &*runner;
        let results = epas_core::manoeuvre::plan::queue_map(&order, &|&k: &usize| {
            let mut fork = base.fork();
            let result = single(&mut fork, k, &t.metrics[k]);
            (fork, result)
        });
        let mut first_error = None;
        for (fork, result) in results {
            runner.absorb(fork);
            match result {
                Ok((step, _)) => {
                    optima.push(step.best_x.clone());
                    steps.push(step);
                }
                Err(e) => {
                    first_error.get_or_insert(e);
                }
            }
        }
        if let Some(e) = first_error {
            return Err(e);
        }
        stopped = runner.stopped;
    } else {
        for (k, id) in t.metrics.iter().enumerate() {
            let (step, _) = single(runner, k, id)?;
            optima.push(step.best_x.clone());
            steps.push(step);
            if runner.stopped {
                stopped = true;
                break;
            }
        }
    }
    Ok(Singles {
        steps,
        optima,
        stopped,
    })
}

/// Step ii, eq. 7: ω = (dM/dA)_opt / M_opt, by central differences at each metric's optimum
/// (`optima`, in metric order). `None` when the study was cancelled meanwhile.
///
/// The 3 points of every metric are independent, so all of them are evaluated side by side;
/// their results are then read in the order they were once evaluated in turn (per metric:
/// A − h, A + h, A), so the first failure in that order is the one reported.
fn eq7_weights(
    runner: &mut Runner<'_>,
    setup: &Setup,
    t: &ThreeStepSpec,
    optima: &[Vec<f64>],
) -> Result<Option<Vec<MetricWeight>>, StudyError> {
    let p = &t.bst[t.weight_param];
    let h = t.weight_step * (p.max - p.min);
    let mut points = Vec::new();
    let mut jobs = Vec::new();
    for (id, x_opt) in t.metrics.iter().zip(optima) {
        let a0 = x_opt[t.weight_param];
        let (lo, hi) = ((a0 - h).max(p.min), (a0 + h).min(p.max));
        for a in [lo, hi, a0] {
            let mut x = x_opt.clone();
            x[t.weight_param] = a.clamp(p.min, p.max);
            let job = apply(setup, &t.bst, &x)
                .map(|s| (s, vec![id.clone()]))
                .map_err(|e| EvalError::Plan(format!("eq. 7 point A = {a}: {e}")));
            jobs.push(job);
        }
        points.push((lo, hi, a0));
    }
    let results = runner.evaluate_all(jobs);
    let mut weights = Vec::new();
    for ((id, &(lo, hi, a0)), samples) in t.metrics.iter().zip(&points).zip(results.chunks(3)) {
        // The metric at each point: None when it was refused there; a cancellation stops the
        // study like any step, and any other failure says what failed.
        let mut values = [None; 3];
        for ((value, result), a) in values.iter_mut().zip(samples).zip([lo, hi, a0]) {
            match result {
                Ok(e) => *value = e.metrics.iter().find(|m| &m.id == id).and_then(|m| m.value),
                Err(EvalError::Cancelled) => {
                    runner.stopped = true;
                    return Ok(None);
                }
                Err(e) => {
                    return Err(StudyError::Invalid(format!(
                        "eq. 7 weight of {id}: the evaluation at A = {a} failed: {e}"
                    )));
                }
            }
        }
        let weight = match values {
            [Some(m_lo), Some(m_hi), Some(m0)] if m0.abs() > 1e-12 && hi > lo => {
                ((m_hi - m_lo) / (hi - lo) / m0).abs()
            }
            _ => {
                return Err(StudyError::Invalid(format!(
                    "eq. 7 weight of {id}: the metric was refused (or is 0) near its optimum"
                )));
            }
        };
        weights.push(MetricWeight {
            id: id.clone(),
            weight,
        });
    }
    Ok(Some(weights))
}

fn finish(
    runner: &mut Runner<'_>,
    tuned: Setup,
    steps: Vec<StepResult>,
    weights: Vec<MetricWeight>,
) -> Result<StudyResult, StudyError> {
    Ok(StudyResult {
        tuned,
        steps,
        weights,
        history: std::mem::take(&mut runner.history),
        stopped: runner.stopped,
        evaluations: runner.evaluations,
        guard: runner.guard.clone(),
        global_choice: runner.global_choice.take(),
    })
}

/// The global step's parameters: every candidate evaluated at both ends of its box at the
/// multi step's optimum `tuned` (side by side), scored by its effect on the study metrics
/// still outside their target, and the largest chosen ([`GlobalChoice`], [`CHOICE_SHARE`]).
/// The multi optimum itself (`multi`, the candidate at its current value) is the third point
/// of each span, so a metric refused at one end still shows the effect of the other. A
/// candidate whose evaluation fails at an end is kept in the table with why, and never
/// chosen; only when every candidate fails is the study's error. `None` when the study was
/// cancelled meanwhile.
fn choose_global(
    runner: &mut Runner<'_>,
    tuned: &Setup,
    t: &ThreeStepSpec,
    multi: &[MetricOutcome],
) -> Result<Option<GlobalChoice>, StudyError> {
    let outside: Vec<String> = multi
        .iter()
        .filter(|m| m.within != Some(true))
        .map(|m| m.id.clone())
        .collect();
    let metrics = if outside.is_empty() {
        t.metrics.clone()
    } else {
        outside
    };
    let mut jobs = Vec::new();
    for p in &t.next_candidates {
        for v in [p.min, p.max] {
            let job = apply(tuned, std::slice::from_ref(p), &[v])
                .map(|s| (s, metrics.clone()))
                .map_err(|e| EvalError::Plan(format!("{} = {v}: {e}", p.path)));
            jobs.push(job);
        }
    }
    let results = runner.evaluate_all(jobs);
    if results
        .iter()
        .any(|r| matches!(r, Err(EvalError::Cancelled)))
    {
        runner.stopped = true;
        return Ok(None);
    }
    let at_multi = |id: &str| multi.iter().find(|m| m.id == id).and_then(|m| m.value);
    let mut rows = Vec::new();
    for (p, ends) in t.next_candidates.iter().zip(results.chunks(2)) {
        let failure = ends.iter().zip([p.min, p.max]).find_map(|(end, v)| {
            end.as_ref()
                .err()
                .map(|e| format!("the evaluation at {} = {v} failed: {e}", p.path))
        });
        let effects: Vec<(String, Option<f64>)> = metrics
            .iter()
            .map(|id| {
                let band = tuned
                    .targets
                    .get(id)
                    .and_then(|t| Some(t.upper()? - t.lower()?));
                let values: Vec<f64> = ends
                    .iter()
                    .filter_map(|e| e.as_ref().ok())
                    .filter_map(|e| e.metrics.iter().find(|m| &m.id == id)?.value)
                    .chain(at_multi(id))
                    .collect();
                let span = (values.len() >= 2).then(|| {
                    let (lo, hi) = values
                        .iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
                            (l.min(v), h.max(v))
                        });
                    hi - lo
                });
                (id.clone(), span.zip(band).map(|(d, w)| d / w))
            })
            .collect();
        let score = if failure.is_some() {
            0.0
        } else {
            effects.iter().filter_map(|e| e.1).sum()
        };
        rows.push(ChoiceRow {
            param: p.clone(),
            effects,
            score,
            chosen: false,
            failure,
        });
    }
    let mut order: Vec<usize> = (0..rows.len())
        .filter(|&i| rows[i].failure.is_none())
        .collect();
    if order.is_empty() {
        let why: Vec<&str> = rows.iter().filter_map(|r| r.failure.as_deref()).collect();
        return Err(StudyError::Invalid(format!(
            "global choice: every candidate failed: {}",
            why.join("; ")
        )));
    }
    // Largest first; equal scores keep the candidates' order, so the choice is deterministic.
    order.sort_by(|&a, &b| rows[b].score.total_cmp(&rows[a].score));
    let top = rows[order[0]].score;
    for (rank, &i) in order.iter().enumerate() {
        rows[i].chosen = rank == 0 || (rank < t.next_max && rows[i].score >= CHOICE_SHARE * top);
    }
    Ok(Some(GlobalChoice { metrics, rows }))
}
