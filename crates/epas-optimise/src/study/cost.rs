//! What a candidate costs: seed eq. 4 (J) over the study's weighted metrics, of the nominal
//! car or, with robust tuning, as a quantile over the variants; and how a metric at a step's
//! optimum reads against its target.

use super::{Evaluator, MetricOutcome, MetricWeight, RobustObjective};
use epas_core::evaluation::{EvalError, EvalOptions, Evaluation};
use epas_core::setup::{Setup, Target};

/// Why a candidate has no cost.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum CandidateFailure {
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
pub(super) fn candidate_cost(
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
pub(super) fn target_middle(setup: &Setup, id: &str) -> Result<f64, String> {
    let t = setup
        .targets
        .get(id)
        .ok_or_else(|| format!("{id} has no target in the preset"))?;
    t.middle().ok_or_else(|| {
        format!("{id}'s target is one-sided; eq. 4 needs the middle of a two-sided range")
    })
}

/// Metric `id` at a step's best point (`eval`; `None` = no point) against its target.
pub(super) fn outcome(eval: Option<&Evaluation>, setup: &Setup, id: &str) -> MetricOutcome {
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
