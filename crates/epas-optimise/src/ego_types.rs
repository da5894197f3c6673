//! The EGO optimiser's public data: configuration, initial design and infill choices, errors,
//! suggestions and per-iteration reports.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::gp::{GpError, Kernel, LogThetaPrior};

// ---------------------------------------------------------------------------------------------
// Configuration, errors and reports

/// How the first points are chosen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum InitialDesign {
    /// The user's start point (real units) first, then a maximin Latin hypercube from the
    /// optimiser's RNG, `n` points in total.
    StartPlusLhs { start: Option<Vec<f64>>, n: usize },
    /// Explicit points in real units, proposed in order.
    Given(Vec<Vec<f64>>),
}

/// Infill criterion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Infill {
    /// Log expected improvement (default; robust where EI underflows).
    LogEi,
    /// Plain expected improvement (flat, underflowing landscape far from the incumbent).
    Ei,
    /// Lower confidence bound `mean − kappa · sd` (minimised).
    Lcb { kappa: f64 },
}

/// The fantasy value an outstanding point of a batch gets while the next point is proposed
/// ([`crate::Ego::ask_batch`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum BatchFantasy {
    /// The surrogate mean there (Kriging believer): the landscape stays as modelled, only σ
    /// collapses around the point.
    #[default]
    KrigingBeliever,
    /// The best observed cost (constant liar, min): more optimistic there, so the next point
    /// is pushed further away.
    ConstantLiarMin,
}

/// Optimiser settings. [`EgoConfig::new`] gives the defaults used by the benchmark.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EgoConfig {
    /// Box bounds `(lo, hi)` per parameter, real units, `lo < hi`.
    pub bounds: Vec<(f64, f64)>,
    pub seed: u64,
    pub initial_design: InitialDesign,
    pub kernel: Kernel,
    pub infill: Infill,
    /// Model `ln(y − y_min + δ)` instead of y (costs spanning decades); δ is a small fraction
    /// of the observed range.
    pub log_transform: bool,
    /// When `log_transform` is off, model the log of the shifted cost whenever a Box–Cox
    /// likelihood comparison on the observed costs prefers it to the identity (costs spanning
    /// decades, e.g. Goldstein–Price).
    pub auto_transform: bool,
    /// Latin-hypercube starts of the θ fit on every refit, besides the warm start.
    pub fit_starts: usize,
    /// A full multistart refit every this many refits (and on a likelihood drop).
    pub full_refit_every: usize,
    /// Latin-hypercube starts of a full refit.
    pub full_refit_starts: usize,
    /// Gaussian prior on each ln θ_k (MAP fit); `None` for plain maximum likelihood.
    pub theta_prior: Option<LogThetaPrior>,
    /// Quasi-Newton iterations per θ start.
    pub fit_max_iter: usize,
    /// Space-filling infill candidates per dimension.
    pub candidates_per_dim: usize,
    /// Gradient refinements from the best candidates (plus two from the incumbent).
    pub refine_starts: usize,
    /// Quasi-Newton iterations per refinement.
    pub refine_max_iter: usize,
    /// Every this many infills is a local one (LogEI searched only within `local_radius` of
    /// the incumbent, unit-cube half-width); 0 disables.
    pub local_every: usize,
    pub local_radius: f64,
    /// Once the search stalls, bar the global steps from the incumbent's basin and let them
    /// seek improvement over the best point outside it.
    pub escape_stall: bool,
    /// Extent of that basin per dimension: a point belongs to the incumbent's basin when its
    /// scaled squared distance `Σ θ_k (x_k − c_k)²` (unit cube, fitted θ) is below `d` times
    /// this. Per dimension because that distance is a sum over the `d` coordinates. 0 disables
    /// the escape.
    pub basin_extent_per_dim: f64,
    /// The search counts as stalled when the last this many evaluations improved the best by
    /// less than a thousandth of the observed cost range.
    pub stall_window: usize,
    /// No proposal closer than this (unit-cube Euclidean distance) to an existing point.
    pub min_distance: f64,
    /// Stop (ask returns [`EgoError::Stopped`]) after this many told evaluations.
    pub max_evaluations: Option<usize>,
    /// Jones's rule: stop when the maximum EI falls below this fraction of |best y|
    /// (surrogate units: the log-transformed cost when `log_transform` is on).
    pub ei_stop_fraction: Option<f64>,
    /// Fantasy value of the outstanding points of a batch (no effect on single asks).
    #[serde(default)]
    pub batch_fantasy: BatchFantasy,
}

impl EgoConfig {
    /// Defaults (tuned on the docs/optimiser.md benchmark): 2d+1-point design (no start point), SE kernel,
    /// LogEI, every second infill local, ln θ prior N(1, 1), automatic log transform.
    pub fn new(bounds: Vec<(f64, f64)>, seed: u64) -> Self {
        let d = bounds.len();
        Self {
            bounds,
            seed,
            initial_design: InitialDesign::StartPlusLhs {
                start: None,
                n: 2 * d + 1,
            },
            kernel: Kernel::SquaredExponential,
            infill: Infill::LogEi,
            log_transform: false,
            auto_transform: true,
            fit_starts: 1,
            full_refit_every: 5,
            full_refit_starts: 6,
            theta_prior: Some(LogThetaPrior { mean: 1.0, sd: 1.0 }),
            fit_max_iter: 50,
            candidates_per_dim: 200,
            refine_starts: 4,
            refine_max_iter: 40,
            local_every: 2,
            local_radius: 0.1,
            escape_stall: true,
            basin_extent_per_dim: 0.5,
            stall_window: 3,
            min_distance: 1e-6,
            max_evaluations: None,
            ei_stop_fraction: None,
            batch_fantasy: BatchFantasy::KrigingBeliever,
        }
    }
}

/// Why the optimiser stopped proposing points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum StopReason {
    MaxEvaluations(usize),
    ExpectedImprovementBelow { max_ei: f64, threshold: f64 },
}

/// Everything that can go wrong; the optimiser never panics.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EgoError {
    #[error("invalid bounds: {0}")]
    InvalidBounds(String),
    #[error("invalid initial design: {0}")]
    InvalidDesign(String),
    #[error("invalid configuration: {0}")]
    InvalidConfig(String),
    #[error("point has {got} coordinates, expected {expected}")]
    Dimension { expected: usize, got: usize },
    #[error("point has a non-finite coordinate")]
    NonFiniteX,
    #[error("coordinate {index} = {value} is outside the bounds")]
    OutOfBounds { index: usize, value: f64 },
    #[error("surrogate: {0}")]
    Gp(#[from] GpError),
    #[error("optimisation stopped: {0:?}")]
    Stopped(StopReason),
}

/// Where a suggestion came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum SuggestionKind {
    Initial,
    Infill,
}

/// The next point to evaluate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Suggestion {
    /// Real units.
    pub x: Vec<f64>,
    pub kind: SuggestionKind,
    /// Surrogate mean and standard deviation at x (original cost units), for infill points.
    pub mean: Option<f64>,
    pub sigma: Option<f64>,
    /// log EI at x in surrogate units (also reported when the criterion is EI or LCB).
    pub log_ei: Option<f64>,
}

/// What one `tell` / `tell_failed` did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IterationReport {
    /// 0-based index of this evaluation in the history.
    pub iteration: usize,
    pub x: Vec<f64>,
    /// Cost as told (NaN for a failure).
    pub y: f64,
    pub failed: bool,
    /// `Some` when x was the pending suggestion.
    pub suggested: Option<SuggestionKind>,
    pub best_x: Option<Vec<f64>>,
    pub best_y: Option<f64>,
    /// Correlation parameters of the surrogate after this tell (empty until the first fit).
    pub theta: Vec<f64>,
    pub log_likelihood: Option<f64>,
    /// Whether this refit was a full multistart.
    pub full_refit: bool,
}
