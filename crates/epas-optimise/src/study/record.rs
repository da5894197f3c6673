//! What a study reports: its errors, one record per evaluated point, the events it sends
//! while it runs, each step's outcome, the guard report and the whole result.

use serde::Serialize;

use super::{EgoError, GlobalChoice, MetricWeight};
use crate::space::ParamSpec;
use epas_core::setup::Setup;
use epas_core::setup::load::SetupError;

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
