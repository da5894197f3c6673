//! Studies: an EGO optimisation of named setup parameters against metric targets (seed eq. 4),
//! and the seed's three-step process (single metric → weights by eq. 7 → multiple metrics by
//! eq. 8 → global, the next parameter). A study is data (JSON); its result is the tuned setup
//! plus the full iteration history.
//!
//! Every study guards by default ("tuning that does no harm"): each metric with a target that
//! is within it at the start, other than the study's own metrics, must still be within it at
//! the study's best point. See [`GuardSpec`] for how this is checked without running the
//! whole plan at every evaluation.
//!
//! Batches: each step asks EGO for `batch` points at a time
//! ([`Ego::ask_batch`](crate::ego::Ego::ask_batch)) and evaluates them in parallel (an
//! evaluation's serial phases leave cores idle that a second evaluation fills); results are
//! collected in index order and told, checked and reported one by one in that order, so a
//! seed gives the same history on any thread count.
//!
//! The parts: `spec` the study file, `record` what a study reports, `cost` what a
//! candidate costs (eq. 4), `guard` the guard set and its checks, `step` one EGO step, `robust`
//! robust tuning's cost over variants, `three_step` the paper's process; this module runs a
//! study on them and holds the run state they share.

use rayon::prelude::*;

use crate::space::ParamSpec;
use epas_core::evaluation::{
    Cancel, EvalError, EvalOptions, Evaluation, evaluate, groups_for_metrics,
};

/// The evaluation a study calls; defined with the evaluation it stands for.
pub use epas_core::evaluation::Evaluator;
use epas_core::setup::load::require_used_by_model;
use epas_core::setup::{Setup, Target};

mod cost;
mod guard;
pub mod record;
mod robust;
pub mod spec;
mod step;
mod three_step;

use super::ego::EgoError;
use cost::CandidateFailure;
pub use cost::weighted_cost;
pub use guard::REFUSED_GUARD_PENALTY;
pub use record::{
    GuardMetric, GuardReport, IterationRecord, MetricOutcome, StepResult, StudyError, StudyEvent,
    StudyResult, SurrogateGrid,
};
use robust::RobustObjective;
pub use robust::{MAX_ROBUST_VARIANTS, RobustSpec};
use spec::check_batch;
pub use spec::{
    BATCH_RANGE, DEFAULT_BATCH, GuardSpec, MetricWeight, OptimisationSpec, StudyOptions, StudySpec,
    ThreeStepSpec,
};
pub use step::{EDGE_FRACTION, box_edge};
use three_step::three_step;
pub use three_step::{CHOICE_SHARE, ChoiceRow, GlobalChoice, NEXT_MAX_RANGE};

/// Shared run state of a study.
struct Runner<'a> {
    evaluator: Evaluator<'a>,
    base_options: EvalOptions,
    cancel: Cancel,
    on_event: &'a (dyn Fn(StudyEvent) + Sync),
    history: Vec<IterationRecord>,
    evaluations: usize,
    stopped: bool,
    /// Guarded metrics with their targets (empty when the guard is off).
    guards: Vec<(String, Target)>,
    guard: GuardReport,
    /// Robust tuning's variants, when the study asks for it.
    robust: Option<RobustObjective>,
    /// The step's StepStarted went out already (steps announced together, run side by side).
    announced: bool,
    /// The three-step process's choice of its global step's parameters, once made.
    global_choice: Option<GlobalChoice>,
}

/// The event that announces a step.
fn step_started(step: &str, params: &[ParamSpec]) -> StudyEvent {
    StudyEvent::StepStarted {
        step: step.to_string(),
        params: params
            .iter()
            .map(|p| p.display_name().to_string())
            .collect(),
    }
}

impl<'a> Runner<'a> {
    /// A runner for a study: nothing evaluated, no guards (see `init_guards`), no robust
    /// tuning yet.
    fn new(
        evaluator: Evaluator<'a>,
        base: &EvalOptions,
        on_event: &'a (dyn Fn(StudyEvent) + Sync),
    ) -> Self {
        Runner {
            evaluator,
            base_options: base.clone(),
            cancel: base.cancel.clone(),
            on_event,
            history: Vec::new(),
            evaluations: 0,
            stopped: false,
            guards: Vec::new(),
            guard: GuardReport {
                enabled: false,
                metrics: Vec::new(),
                outside_at_start: Vec::new(),
                evaluations: 0,
                rejected: 0,
            },
            robust: None,
            announced: false,
            global_choice: None,
        }
    }

    /// A runner for a step that runs beside others, already announced: the same evaluator,
    /// options, guards, robust variants and event sink, its own history and counts.
    fn fork(&self) -> Self {
        Runner {
            evaluator: self.evaluator,
            base_options: self.base_options.clone(),
            cancel: self.cancel.clone(),
            on_event: self.on_event,
            history: Vec::new(),
            evaluations: 0,
            stopped: false,
            guards: self.guards.clone(),
            guard: GuardReport {
                evaluations: 0,
                rejected: 0,
                ..self.guard.clone()
            },
            robust: self.robust.clone(),
            announced: true,
            global_choice: None,
        }
    }

    /// Takes in a forked runner's history and counts, after the steps before it.
    fn absorb(&mut self, other: Runner<'_>) {
        self.history.extend(other.history);
        self.evaluations += other.evaluations;
        self.guard.evaluations += other.guard.evaluations;
        self.guard.rejected += other.guard.rejected;
        self.stopped |= other.stopped;
    }

    fn options_for(&self, metric_ids: &[String]) -> EvalOptions {
        EvalOptions {
            only_groups: Some(groups_for_metrics(metric_ids)),
            cancel: self.cancel.clone(),
            ..self.base_options.clone()
        }
    }

    /// Evaluates independent setups side by side, each on the groups its metrics need, and
    /// returns the results in the order of `jobs`; a job that is already an error stays that
    /// error (it is not evaluated, nor counted).
    fn evaluate_all(
        &mut self,
        jobs: Vec<Result<(Setup, Vec<String>), EvalError>>,
    ) -> Vec<Result<Evaluation, EvalError>> {
        self.evaluations += jobs.iter().filter(|j| j.is_ok()).count();
        let evaluator = self.evaluator;
        let this = &*self;
        jobs.into_par_iter()
            .map(|job| {
                let (setup, ids) = job?;
                evaluator(&setup, &this.options_for(&ids), &|_| {})
            })
            .collect()
    }
}

/// Runs a study on `setup`. `on_event` receives one event per iteration, from this thread, or
/// from pool workers while the three-step process runs its single-metric steps side by side
/// (on a pool of two or more: announced together, their iterations interleaved, each naming
/// its step; the result is the same as in turn).
pub fn run_study(
    setup: &Setup,
    spec: &StudySpec,
    base: &EvalOptions,
    on_event: &(dyn Fn(StudyEvent) + Sync),
) -> Result<StudyResult, StudyError> {
    run_study_with(&evaluate, setup, spec, base, on_event)
}

/// [`run_study`] with another evaluation function.
pub fn run_study_with(
    evaluator: Evaluator<'_>,
    setup: &Setup,
    spec: &StudySpec,
    base: &EvalOptions,
    on_event: &(dyn Fn(StudyEvent) + Sync),
) -> Result<StudyResult, StudyError> {
    let mut runner = Runner::new(evaluator, base, on_event);
    // A parameter the model ignores (A/B on a table BST) would be "tuned" to a flat, perfect-
    // looking cost: refused up front, naming the path and why.
    let params: Vec<&ParamSpec> = match spec {
        StudySpec::Optimisation(o) => o.params.iter().collect(),
        StudySpec::ThreeStep(t) => t
            .bst
            .iter()
            .chain(&t.next)
            .chain(&t.next_candidates)
            .collect(),
    };
    for p in params {
        require_used_by_model(setup, &p.path)?;
    }
    let options = spec.options();
    if let Some(r) = &options.robust {
        runner.robust = Some(RobustObjective::new(r, setup).map_err(StudyError::Invalid)?);
    }
    // A bad batch or three-step layout is the study file's error, found before any evaluation.
    check_batch(options.batch)?;
    if let StudySpec::ThreeStep(t) = spec {
        three_step::check_three_step(t)?;
    }
    let study_metrics: Vec<String> = match spec {
        StudySpec::Optimisation(o) => o.metrics.iter().map(|m| m.id.clone()).collect(),
        StudySpec::ThreeStep(t) => t.metrics.clone(),
    };
    if options.guard.enabled {
        runner.init_guards(setup, &study_metrics)?;
    }
    match spec {
        StudySpec::Optimisation(o) => {
            let (step, tuned) = runner.optimise(
                if o.name.is_empty() {
                    "optimisation"
                } else {
                    &o.name
                },
                setup,
                &o.params,
                &o.metrics,
                o.budget,
                o.options.seed,
                o.options.batch,
            )?;
            Ok(StudyResult {
                tuned,
                steps: vec![step],
                weights: o.metrics.clone(),
                history: runner.history,
                stopped: runner.stopped,
                evaluations: runner.evaluations,
                guard: runner.guard,
                global_choice: None,
            })
        }
        StudySpec::ThreeStep(t) => three_step(&mut runner, setup, t),
    }
}

#[cfg(test)]
mod tests;
