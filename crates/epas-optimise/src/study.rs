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
//! Batches: each step asks EGO for `batch` points at a time ([`Ego::ask_batch`]) and evaluates
//! them in parallel (an evaluation's serial phases leave cores idle that a second evaluation
//! fills); results are collected in index order and told, checked and reported one by one in
//! that order, so a seed gives the same history on any thread count.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::ego::{Ego, EgoConfig, EgoError, InitialDesign};
use super::space::{
    PAPER_BST_CURVE, ParamSpec, apply, global_candidate_space, start_point, tuning_bst_space,
};
use epas_core::evaluation::{
    Cancel, EvalError, EvalOptions, Evaluation, evaluate, groups_for_metric, groups_for_metrics,
};

/// The evaluation a study calls; defined with the evaluation it stands for.
pub use epas_core::evaluation::Evaluator;
use epas_core::setup::load::{SetupError, get_param, require_used_by_model};
use epas_core::setup::{Setup, Target};

/// One metric of a cost function with its weight ω.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricWeight {
    pub id: String,
    #[serde(default = "one")]
    pub weight: f64,
}

fn one() -> f64 {
    1.0
}

/// Guard metrics: the study may not push a metric out of its target that was within it at the
/// start. In JSON `"guard": {"enabled": true}`; absent = enabled, so older study files get it.
///
/// The guard set is fixed once per study: the start setup is evaluated on the whole plan, and
/// every metric with a target (the preset's `targets`) that is within it there is guarded,
/// except the study's own metrics. The study's evaluations run only the case groups of its own
/// metrics, so guards read from those groups are checked on every candidate for free. The
/// others are checked lazily: only a candidate whose cost would become the step's new best is
/// re-evaluated on the missing groups. A candidate that loses a guard (outside its target, or
/// refused) is told to EGO as J + Σ e over the lost guards (e the normalised excursion of
/// docs/metrics.md §7, [`Target::excursion`]; 1.0 for a refused one) and never becomes the best, so
/// a step's best is always guard-feasible. These checks are extra evaluations outside the
/// budget; the eq. 7 finite differences are not guarded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GuardSpec {
    #[serde(default = "enabled")]
    pub enabled: bool,
}

impl Default for GuardSpec {
    fn default() -> Self {
        Self { enabled: true }
    }
}

fn enabled() -> bool {
    true
}

/// The penalty of a guard metric that was refused: a refusal is infeasible, never zero
/// (docs/metrics.md §7), and 1.0 is an excursion of a whole range width.
pub const REFUSED_GUARD_PENALTY: f64 = 1.0;

/// Points per EGO round after the initial design when a study file does not say. 1, not 2:
/// on the paper's three-step process a batch of 2 loses outcome (README, "Studies": with the
/// multi and global steps at 2 the final cost was worse on each of seeds 1–4, with Kriging
/// believer and constant-liar fantasies alike), so 2 is an opt-in.
pub const DEFAULT_BATCH: usize = 1;

/// The allowed `batch` values (points per round after the initial design, which is one round
/// of its own): more than this gains nothing on the machines the tool targets and leaves EGO
/// proposing mostly on fantasies.
pub const BATCH_RANGE: std::ops::RangeInclusive<usize> = 1..=8;

fn default_batch() -> usize {
    DEFAULT_BATCH
}

/// `batch` of a study file, checked against [`BATCH_RANGE`].
fn check_batch(batch: usize) -> Result<usize, StudyError> {
    if BATCH_RANGE.contains(&batch) {
        Ok(batch)
    } else {
        Err(StudyError::Invalid(format!(
            "batch = {batch}: the points evaluated together per EGO round after the initial design must be {}–{}",
            BATCH_RANGE.start(),
            BATCH_RANGE.end()
        )))
    }
}

/// One EGO optimisation: parameters, weighted metrics, evaluation budget.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OptimisationSpec {
    #[serde(default)]
    pub name: String,
    pub params: Vec<ParamSpec>,
    pub metrics: Vec<MetricWeight>,
    /// Evaluations in all, initial design included (guard checks come on top).
    pub budget: usize,
    #[serde(default)]
    pub seed: u64,
    /// Guard metrics (default: on).
    #[serde(default)]
    pub guard: GuardSpec,
    /// Robust tuning: minimise a quantile of J over vehicle variants (default: off, J of the
    /// nominal car).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust: Option<RobustSpec>,
    /// Points EGO proposes per round, evaluated in parallel ([`BATCH_RANGE`], default
    /// [`DEFAULT_BATCH`]).
    #[serde(default = "default_batch")]
    pub batch: usize,
}

/// The seed's three-step process.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThreeStepSpec {
    /// The metrics (seed: torque deadband T9, torque build-up T10, friction feel T1).
    pub metrics: Vec<String>,
    /// The BST parameters of steps i–ii (seed: A and B of curve V5).
    pub bst: Vec<ParamSpec>,
    /// Index in `bst` of the parameter the eq. 7 weights differentiate by (seed: A).
    pub weight_param: usize,
    /// Relative finite-difference step of eq. 7, as a fraction of that parameter's range.
    pub weight_step: f64,
    /// The "next" parameter(s) of the global step, when the study fixes them (the seed's
    /// own run: active damping). Empty = chosen from `next_candidates` by their effect.
    #[serde(default)]
    pub next: Vec<ParamSpec>,
    /// When `next` is empty: the parameters the global step chooses from, by a one-at-a-time
    /// sensitivity table at the multi step's optimum (see [`GlobalChoice`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub next_candidates: Vec<ParamSpec>,
    /// At most this many of `next_candidates` are chosen (1–3, default 3).
    #[serde(default = "default_next_max")]
    pub next_max: usize,
    pub budget_single: usize,
    pub budget_multi: usize,
    pub budget_global: usize,
    #[serde(default)]
    pub seed: u64,
    /// Guard metrics over all steps (default: on); the guard set excludes all of `metrics`.
    #[serde(default)]
    pub guard: GuardSpec,
    /// Robust tuning in every EGO step (not in the eq. 7 weights, which stay nominal).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust: Option<RobustSpec>,
    /// Points EGO proposes per round in every step, evaluated in parallel ([`BATCH_RANGE`],
    /// default [`DEFAULT_BATCH`]).
    #[serde(default = "default_batch")]
    pub batch: usize,
}

impl ThreeStepSpec {
    /// The paper's process on T9, T10, T1 over (A, B) of V5 in [`tuning_bst_space`], then the
    /// global step over the ECU gains of [`global_candidate_space`] that move the metrics
    /// still outside the most. 80 evaluations a single step: the wider box's feasible valley
    /// (A falls as B rises) is narrow; 24 left the T1 and T10 single steps outside, 60 the T1
    /// step 0.0007 N·m outside.
    pub fn paper() -> Self {
        Self {
            metrics: vec!["T9".into(), "T10".into(), "T1".into()],
            bst: tuning_bst_space(PAPER_BST_CURVE),
            weight_param: 0,
            weight_step: 0.02,
            next: Vec::new(),
            next_candidates: global_candidate_space(),
            next_max: default_next_max(),
            budget_single: 80,
            budget_multi: 45,
            budget_global: 30,
            seed: 1,
            guard: GuardSpec::default(),
            robust: None,
            batch: DEFAULT_BATCH,
        }
    }
}

/// A study file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum StudySpec {
    Optimisation(OptimisationSpec),
    ThreeStep(ThreeStepSpec),
}

/// Why a study could not run (a failing evaluation is not one: it is told as a failure).
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    #[error("study: {0}")]
    Invalid(String),
    #[error("study parameter: {0}")]
    Param(#[from] SetupError),
    #[error("optimiser: {0}")]
    Ego(#[from] EgoError),
    #[error("guard metrics: {0}")]
    Guard(String),
    #[error("study cancelled")]
    Cancelled,
}

/// One evaluated point of a step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IterationRecord {
    pub step: String,
    pub iteration: usize,
    /// The EGO round of the step (0-based): the points of one round were proposed together
    /// and evaluated in parallel. Round 0 holds the initial design (its points depend on no
    /// result); after it, a round has `batch` points.
    pub round: usize,
    pub x: Vec<f64>,
    /// The cost told to EGO: J, plus `guard_penalty` when a guard was lost. `None` when the
    /// evaluation failed or a metric was refused (told as a failure).
    pub cost: Option<f64>,
    /// The best guard-feasible J of the step so far.
    pub best_cost: Option<f64>,
    /// Guard metrics this point was found to lose (outside their target or refused): those
    /// read from the step's own case groups on every point, the others only when it was
    /// re-checked. Such a point is never the best.
    pub guard_lost: Vec<String>,
    /// Σ e over `guard_lost` (1.0 per refused guard), included in `cost`; 0 when none was lost.
    pub guard_penalty: f64,
    /// True when the point was re-evaluated on the guard metrics' other case groups (it would
    /// have become the best).
    pub guard_checked: bool,
    /// The study metrics at this point (`None` = refused).
    pub metrics: Vec<(String, Option<f64>)>,
    /// Surrogate correlation parameters after this point.
    pub theta: Vec<f64>,
    pub failure: Option<String>,
}

/// The surrogate's mean over a 2-D parameter box, for the GUI's heat map.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SurrogateGrid {
    pub x_range: (f64, f64),
    pub y_range: (f64, f64),
    /// Points per side.
    pub n: usize,
    /// Row-major, y outer, x inner; `NaN` where the prediction failed.
    pub mean: Vec<f64>,
}

/// What a study reports while it runs.
// One event per evaluation, seconds apart: its size does not matter, and boxing the record
// would change every receiver's pattern.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum StudyEvent {
    StepStarted {
        step: String,
        params: Vec<String>,
    },
    Iteration {
        record: IterationRecord,
        surrogate: Option<SurrogateGrid>,
    },
    StepFinished {
        step: String,
        best_x: Vec<f64>,
        best_cost: Option<f64>,
    },
}

/// The outcome of one step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepResult {
    pub step: String,
    pub params: Vec<ParamSpec>,
    pub metrics: Vec<MetricWeight>,
    /// The best point; the setup's own values when no (guard-feasible) point was found.
    pub best_x: Vec<f64>,
    /// `None` when no point was found: the step then leaves the setup unchanged.
    pub best_cost: Option<f64>,
    /// Metric values at the best point, with their deviation from the target middle [%].
    pub best_metrics: Vec<MetricOutcome>,
    /// Candidates of this step that lost a guard.
    pub guard_rejected: usize,
    /// The parameters whose best value lies on an edge of the box, e.g. "B = 0.8 (upper
    /// edge)": the optimum may lie beyond it (empty when none does).
    pub on_edge: Vec<String>,
}

/// A metric at a step's optimum, against its target.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MetricOutcome {
    pub id: String,
    pub value: Option<f64>,
    pub target_min: Option<f64>,
    pub target_max: Option<f64>,
    pub within: Option<bool>,
    /// (value − middle) / middle · 100; `None` for a one-sided target (it has no middle).
    pub deviation_pct: Option<f64>,
    /// (value − middle) / (max − min) · 100: the seed's Table 4 reading, the deviation as a
    /// share of the band (within the band means at most ±50 %); `None` for a one-sided target.
    pub deviation_band_pct: Option<f64>,
}

/// A guarded metric: within its target at the start of the study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GuardMetric {
    pub id: String,
    pub start_value: f64,
    /// `None` = that side is open.
    pub target_min: Option<f64>,
    pub target_max: Option<f64>,
}

/// The guard metrics of a study and what guarding them cost.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GuardReport {
    pub enabled: bool,
    /// Within their target at the start and not a study metric, in catalogue order.
    pub metrics: Vec<GuardMetric>,
    /// Metrics with a target that were outside it or refused at the start: not guarded.
    pub outside_at_start: Vec<String>,
    /// Extra evaluations: the start setup on the whole plan and the re-checks of candidates.
    pub evaluations: usize,
    /// Candidates (all steps) told with a penalty because they lost a guard.
    pub rejected: usize,
}

/// The whole result: the tuned setup, every step, the eq. 7 weights and the history.
#[derive(Debug, Clone, Serialize)]
pub struct StudyResult {
    pub tuned: Setup,
    pub steps: Vec<StepResult>,
    pub weights: Vec<MetricWeight>,
    pub history: Vec<IterationRecord>,
    /// True when the study was stopped before its budget was spent.
    pub stopped: bool,
    /// All evaluations: the budgets, the eq. 7 differences, the global step's choice and the
    /// guard evaluations.
    pub evaluations: usize,
    pub guard: GuardReport,
    /// How the three-step process chose its global step's parameters (`None` when the study
    /// named them, or is not a three-step process).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub global_choice: Option<GlobalChoice>,
}

/// One evaluated point of a round: x, the setup at x (or why it could not be built) and
/// its cost with the evaluation (or why there is none).
type RoundPoint = (
    Vec<f64>,
    Result<Setup, String>,
    Result<(f64, Evaluation), CandidateFailure>,
);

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

/// Why a candidate has no cost.
#[derive(Debug, Clone, PartialEq)]
enum CandidateFailure {
    /// The study was cancelled while the candidate was evaluated: it has no result to tell.
    Cancelled,
    /// The candidate failed (a run, a refused metric): told to EGO as a failure, with why.
    Failed(String),
}

impl From<String> for CandidateFailure {
    fn from(why: String) -> Self {
        Self::Failed(why)
    }
}

impl From<EvalError> for CandidateFailure {
    fn from(e: EvalError) -> Self {
        match e {
            EvalError::Cancelled => Self::Cancelled,
            e => Self::Failed(e.to_string()),
        }
    }
}

/// The cost a candidate is told to EGO, with its nominal evaluation: J of the nominal car, or
/// with robust tuning the quantile of J over the variants.
fn candidate_cost(
    evaluator: Evaluator<'_>,
    robust: Option<&RobustObjective>,
    candidate: &Setup,
    targets_setup: &Setup,
    options: &EvalOptions,
    metrics: &[MetricWeight],
) -> Result<(f64, Evaluation), CandidateFailure> {
    let nominal = evaluator(candidate, options, &|_| {})?;
    let j = weighted_cost(&nominal, targets_setup, metrics)?;
    match robust {
        None => Ok((j, nominal)),
        Some(r) => Ok((
            r.cost(evaluator, candidate, targets_setup, options, metrics)?,
            nominal,
        )),
    }
}

/// Seed eq. 4 over `metrics`, M_d the middle of each target range; an error when a metric is
/// refused, has no two-sided target, or is zero.
pub fn weighted_cost(
    eval: &Evaluation,
    setup: &Setup,
    metrics: &[MetricWeight],
) -> Result<f64, String> {
    if metrics.is_empty() {
        return Err("no metrics".into());
    }
    let mut sum = 0.0;
    for mw in metrics {
        let m = eval
            .metrics
            .iter()
            .find(|m| m.id == mw.id)
            .ok_or_else(|| format!("unknown metric {}", mw.id))?;
        let Some(actual) = m.value else {
            return Err(format!(
                "{} refused: {}",
                mw.id,
                m.refused.clone().unwrap_or_default()
            ));
        };
        let desired = target_middle(setup, &mw.id)?;
        if actual.abs() < 1e-12 {
            return Err(format!("{} is zero; eq. 4 divides by it", mw.id));
        }
        sum += mw.weight * ((actual - desired) / actual).powi(2);
    }
    Ok((sum / metrics.len() as f64).sqrt())
}

/// M_d of eq. 4 for metric `id`: the middle of its target, which must have both bounds.
fn target_middle(setup: &Setup, id: &str) -> Result<f64, String> {
    let t = setup
        .targets
        .get(id)
        .ok_or_else(|| format!("{id} has no target in the preset"))?;
    t.middle().ok_or_else(|| {
        format!("{id}'s target is one-sided; eq. 4 needs the middle of a two-sided range")
    })
}

fn outcome(eval: Option<&Evaluation>, setup: &Setup, id: &str) -> MetricOutcome {
    let value = eval
        .and_then(|e| e.metrics.iter().find(|m| m.id == id))
        .and_then(|m| m.value);
    let t = setup.targets.get(id);
    let mid = t.and_then(Target::middle);
    MetricOutcome {
        id: id.to_string(),
        value,
        target_min: t.and_then(Target::lower),
        target_max: t.and_then(Target::upper),
        within: value.zip(t).map(|(v, t)| t.contains(v)),
        deviation_pct: value.zip(mid).map(|(v, m)| (v - m) / m * 100.0),
        deviation_band_pct: value.zip(t).and_then(|(v, t)| {
            let (lo, hi) = (t.lower()?, t.upper()?);
            Some((v - 0.5 * (lo + hi)) / (hi - lo) * 100.0)
        }),
    }
}

/// The guards `eval` shows lost, with their penalty: Σ e for those outside their target,
/// [`REFUSED_GUARD_PENALTY`] for each refused (or absent) one.
fn lost_guards<'g>(
    guards: impl IntoIterator<Item = &'g (String, Target)>,
    eval: Option<&Evaluation>,
) -> (Vec<String>, f64) {
    let mut lost = Vec::new();
    let mut penalty = 0.0;
    for (id, target) in guards {
        let value = eval
            .and_then(|e| e.metrics.iter().find(|m| &m.id == id))
            .and_then(|m| m.value);
        match value {
            Some(v) if target.contains(v) => {}
            Some(v) => {
                lost.push(id.clone());
                penalty += target.excursion(v);
            }
            None => {
                lost.push(id.clone());
                penalty += REFUSED_GUARD_PENALTY;
            }
        }
    }
    (lost, penalty)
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

impl Runner<'_> {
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

    /// A guard evaluation of `setup`: on `groups`, or the whole plan for `None`.
    fn evaluate_for_guards(
        &mut self,
        setup: &Setup,
        groups: Option<Vec<String>>,
    ) -> Result<Evaluation, EvalError> {
        self.evaluations += 1;
        self.guard.evaluations += 1;
        let options = EvalOptions {
            only_groups: groups,
            cancel: self.cancel.clone(),
            ..self.base_options.clone()
        };
        (self.evaluator)(setup, &options, &|_| {})
    }

    /// Fixes the guard set: the start setup on the whole plan; every metric with a target that
    /// is within it there, other than `study_metrics`.
    fn init_guards(&mut self, setup: &Setup, study_metrics: &[String]) -> Result<(), StudyError> {
        self.guard.enabled = true;
        let start = match self.evaluate_for_guards(setup, None) {
            Ok(e) => e,
            Err(EvalError::Cancelled) => {
                // The steps see the flag and return at once.
                self.stopped = true;
                return Ok(());
            }
            Err(e) => {
                return Err(StudyError::Guard(format!(
                    "the start setup could not be evaluated: {e}"
                )));
            }
        };
        for m in &start.metrics {
            let Some(target) = setup.targets.get(&m.id) else {
                continue;
            };
            if study_metrics.contains(&m.id) {
                continue;
            }
            match m.value {
                Some(v) if target.contains(v) => {
                    self.guards.push((m.id.clone(), target.clone()));
                    self.guard.metrics.push(GuardMetric {
                        id: m.id.clone(),
                        start_value: v,
                        target_min: target.lower(),
                        target_max: target.upper(),
                    });
                }
                _ => self.guard.outside_at_start.push(m.id.clone()),
            }
        }
        Ok(())
    }

    /// One EGO optimisation from `setup`; returns the step result and the setup at its best.
    // Each argument is one field of the study spec, passed as the three-step process varies it.
    #[allow(clippy::too_many_arguments)]
    fn optimise(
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
            target_middle(setup, &m.id)
                .map_err(|why| StudyError::Invalid(format!("{step}: {why}")))?;
        }
        let ids: Vec<String> = metrics.iter().map(|m| m.id.clone()).collect();
        let start = start_point(setup, params)?;
        // Guards read from the groups this step runs anyway are checked on every candidate;
        // the rest only on a would-be best, on the groups they need beyond the step's own.
        let step_groups = groups_for_metrics(&ids);
        let (free_guards, checked_guards): (Vec<(String, Target)>, Vec<_>) =
            self.guards.iter().cloned().partition(|(id, _)| {
                groups_for_metric(id)
                    .iter()
                    .all(|g| step_groups.contains(g))
            });
        let guard_groups: Vec<String> = groups_for_metrics(
            &checked_guards
                .iter()
                .map(|(id, _)| id.as_str())
                .collect::<Vec<_>>(),
        )
        .into_iter()
        .filter(|g| !step_groups.contains(g))
        .collect();
        // The step's start point is guard-feasible by construction when it is the step's start
        // setup itself (the study start, or a previous step's feasible best): no re-check.
        let start_is_setup = apply(setup, params, &start).is_ok_and(|s| s == *setup);
        let mut guard_rejected = 0usize;
        let mut config = EgoConfig::new(params.iter().map(|p| (p.min, p.max)).collect(), seed);
        config.initial_design = InitialDesign::StartPlusLhs {
            start: Some(start.clone()),
            n: 2 * params.len() + 1,
        };
        config.max_evaluations = Some(budget);
        // J is an RMS of relative deviations: bounded, never spanning decades, so the identity
        // model is right. With the automatic log switch the multi-metric step of the default
        // three-step study ended at J = 0.381 instead of 0.231 (same seed and budget).
        config.auto_transform = false;
        let mut ego = Ego::new(config)?;
        if !self.announced {
            (self.on_event)(step_started(step, params));
        }
        let mut best: Option<(Vec<f64>, f64, Evaluation)> = None;
        let options = self.options_for(&ids);
        let evaluator = self.evaluator;
        let mut round = 0usize;
        'rounds: while ego.evaluations() < budget {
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
            // The round's points evaluate in parallel, collected in index order (each
            // evaluation is deterministic, so the order of completion does not matter).
            let robust = self.robust.as_ref();
            let evaluated: Vec<RoundPoint> = suggestions
                .into_par_iter()
                .map(|suggestion| {
                    let x = suggestion.x;
                    let candidate = apply(setup, params, &x).map_err(|e| e.to_string());
                    let evaluated = match &candidate {
                        // A cancelled evaluation comes back as `CandidateFailure::Cancelled`:
                        // the tell loop below stops there, before EGO is told.
                        Ok(s) => candidate_cost(evaluator, robust, s, setup, &options, metrics),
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
            // Then one by one in index order, as a round of one would: the guard re-check
            // depends on the best so far, which the earlier points of the round may have moved.
            for (x, candidate, evaluated) in evaluated {
                // A point whose evaluation the cancel cut short has nothing to tell, and neither
                // have the ones after it. The points before it finished: they are told, so a
                // study stopped in a round keeps them, as one stopped between rounds does.
                let evaluated = match evaluated {
                    Ok(done) => Ok(done),
                    Err(CandidateFailure::Failed(why)) => Err(why),
                    Err(CandidateFailure::Cancelled) => {
                        self.stopped = true;
                        break 'rounds;
                    }
                };
                // Guards: free ones always, the others only where the point would be the new
                // best.
                let mut guard_lost = Vec::new();
                let mut guard_penalty = 0.0;
                let mut guard_checked = false;
                if let (Ok((c, e)), Ok(s)) = (&evaluated, &candidate) {
                    (guard_lost, guard_penalty) = lost_guards(&free_guards, Some(e));
                    let would_be_best = best.as_ref().is_none_or(|(_, b, _)| c < b);
                    let known_feasible = start_is_setup && x == start;
                    if guard_lost.is_empty()
                        && would_be_best
                        && !checked_guards.is_empty()
                        && !known_feasible
                    {
                        guard_checked = true;
                        let recheck = self.evaluate_for_guards(s, Some(guard_groups.clone()));
                        // A cancelled re-check decides nothing: the point is not told.
                        if matches!(recheck, Err(EvalError::Cancelled)) {
                            self.stopped = true;
                            break 'rounds;
                        }
                        // A failed re-check leaves every checked guard refused.
                        (guard_lost, guard_penalty) =
                            lost_guards(&checked_guards, recheck.ok().as_ref());
                    }
                }
                let (report, cost, failure, eval) = match evaluated {
                    Ok((c, e)) => {
                        let told = c + guard_penalty;
                        (ego.tell(&x, told)?, Some(told), None, Some(e))
                    }
                    Err(why) => (ego.tell_failed(&x)?, None, Some(why), None),
                };
                if !guard_lost.is_empty() {
                    guard_rejected += 1;
                    self.guard.rejected += 1;
                } else if let (Some(c), Some(e)) = (cost, &eval)
                    && best.as_ref().is_none_or(|(_, b, _)| c < *b)
                {
                    best = Some((x.clone(), c, e.clone()));
                }
                let record = IterationRecord {
                    step: step.to_string(),
                    iteration: report.iteration,
                    round,
                    x: x.clone(),
                    cost,
                    best_cost: best.as_ref().map(|(_, c, _)| *c),
                    guard_lost,
                    guard_penalty,
                    guard_checked,
                    metrics: ids
                        .iter()
                        .map(|id| {
                            (
                                id.clone(),
                                eval.as_ref()
                                    .and_then(|e| e.metrics.iter().find(|m| &m.id == id))
                                    .and_then(|m| m.value),
                            )
                        })
                        .collect(),
                    theta: report.theta.clone(),
                    failure,
                };
                let surrogate = surrogate_grid(&ego, params);
                self.history.push(record.clone());
                (self.on_event)(StudyEvent::Iteration { record, surrogate });
            }
            round += 1;
        }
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
    let mut runner = Runner {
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
    };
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
    let robust = match spec {
        StudySpec::Optimisation(o) => o.robust.as_ref(),
        StudySpec::ThreeStep(t) => t.robust.as_ref(),
    };
    if let Some(r) = robust {
        runner.robust = Some(RobustObjective::new(r, setup).map_err(StudyError::Invalid)?);
    }
    // A bad batch or three-step layout is the study file's error, found before any evaluation.
    check_batch(match spec {
        StudySpec::Optimisation(o) => o.batch,
        StudySpec::ThreeStep(t) => t.batch,
    })?;
    if let StudySpec::ThreeStep(t) = spec {
        three_step::check_three_step(t)?;
    }
    let (guard, study_metrics): (&GuardSpec, Vec<String>) = match spec {
        StudySpec::Optimisation(o) => (&o.guard, o.metrics.iter().map(|m| m.id.clone()).collect()),
        StudySpec::ThreeStep(t) => (&t.guard, t.metrics.clone()),
    };
    if guard.enabled {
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
                o.seed,
                o.batch,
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

mod robust;
mod three_step;
use robust::RobustObjective;
pub use robust::{MAX_ROBUST_VARIANTS, RobustSpec};
pub use three_step::{CHOICE_SHARE, ChoiceRow, GlobalChoice, NEXT_MAX_RANGE};
use three_step::{default_next_max, three_step};
