//! One evaluation of a setup: run the test plan, extract the metrics, compare them with the
//! targets and compute the cost J (seed eq. 4). This is the function the CLI, the GUI and the
//! optimiser all call.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use serde::Serialize;

use crate::setup::{Setup, Target};
use crate::sim::Trace;

/// A metric's outcome: a value, or a refusal with its reason (never a silent zero).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MetricResult {
    /// Stable id, e.g. "T1".
    pub id: String,
    /// Stable name, e.g. "Friction feel (SWT at 0 g)".
    pub name: String,
    pub unit: String,
    pub value: Option<f64>,
    pub refused: Option<String>,
    pub target: Option<TargetRange>,
    pub within: Option<bool>,
}

/// A target range as reported.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TargetRange {
    pub min: f64,
    pub max: f64,
}

impl From<&Target> for TargetRange {
    fn from(t: &Target) -> Self {
        Self {
            min: t.min,
            max: t.max,
        }
    }
}

/// What happened to one case of the plan.
#[derive(Debug, Clone, Serialize)]
pub struct CaseOutcome {
    pub id: String,
    pub manoeuvre: String,
    pub speed_kph: f64,
    pub ok: bool,
    pub error: Option<String>,
    /// The recorded run (absent when the case failed). Shared, so the GUI can keep it cheaply.
    #[serde(skip)]
    pub trace: Option<Arc<Trace>>,
}

/// The whole result of one evaluation.
#[derive(Debug, Clone, Serialize)]
pub struct Evaluation {
    pub preset: String,
    /// Cost J over the metrics that have targets; `None` when a weighted metric was refused.
    pub cost: Option<f64>,
    pub metrics: Vec<MetricResult>,
    pub cases: Vec<CaseOutcome>,
    pub timing: Timing,
}

/// Wall time of the evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Timing {
    pub wall_ms: f64,
}

/// Progress reported while an evaluation runs (one event per finished case).
#[derive(Debug, Clone, PartialEq)]
pub enum Progress {
    CaseFinished {
        id: String,
        ok: bool,
        done: usize,
        total: usize,
    },
}

/// A cancellation flag shared between the caller and the running evaluation.
#[derive(Debug, Clone, Default)]
pub struct Cancel(Arc<AtomicBool>);

impl Cancel {
    /// Asks the evaluation to stop as soon as possible.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::Relaxed);
    }
    /// True once `cancel` was called.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// Why an evaluation did not produce a result at all (single case failures are reported per case).
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    #[error("evaluation cancelled")]
    Cancelled,
    #[error("test plan: {0}")]
    Plan(String),
}

/// How to run an evaluation.
#[derive(Debug, Clone, Default)]
pub struct EvalOptions {
    /// Cooperative cancellation; checked between cases and inside long simulations.
    pub cancel: Cancel,
    /// Run only these case groups (by group id, e.g. "OC-100-ay3"), plus the pre-events they
    /// need. `None` runs the whole plan. Metrics whose cases did not run are refused.
    pub only_groups: Option<Vec<String>>,
}

/// Runs the test plan of `setup` and extracts every metric. `progress` is called from worker
/// threads as each case finishes.
pub fn evaluate(
    setup: &Setup,
    options: &EvalOptions,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Evaluation, EvalError> {
    let _ = (setup, options, progress);
    Err(EvalError::Plan(
        "the evaluation pipeline is not built yet".into(),
    ))
}
