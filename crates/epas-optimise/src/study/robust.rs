//! Robust tuning: a study's cost of a candidate is a quantile (default p95) of its J over
//! vehicle variants instead of J of the nominal car, so the calibration is tuned for the cars
//! that leave the line. The variants are sampled once per study (the same cars for every
//! candidate: common random numbers, so EGO compares candidates, not samples).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{CandidateFailure, Evaluator, MetricWeight, weighted_cost};
use crate::robustness::{RobustnessSpec, quantile};
use epas_core::evaluation::EvalOptions;
use epas_core::setup::Setup;

/// Most variants per candidate: each is a whole evaluation of the study's case groups.
pub const MAX_ROBUST_VARIANTS: usize = 64;

/// In a study file: `"robust": {"variants": {...robustness spec...}, "quantile": 0.95}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobustSpec {
    /// The variants, as for `epas-tuner robustness` (`samples` of them per candidate).
    pub variants: RobustnessSpec,
    /// The quantile of J over the variants that is minimised (0…1).
    #[serde(default = "p95")]
    pub quantile: f64,
}

fn p95() -> f64 {
    0.95
}

/// The robust cost of a study, with its variants drawn.
#[derive(Debug, Clone)]
pub(super) struct RobustObjective {
    spec: RobustSpec,
    samples: Vec<Vec<f64>>,
}

impl RobustObjective {
    /// Checks the spec against the start setup and draws the variants.
    pub(super) fn new(spec: &RobustSpec, setup: &Setup) -> Result<Self, String> {
        if !(0.0..=1.0).contains(&spec.quantile) {
            return Err(format!(
                "robust.quantile = {}: expected 0 ≤ value ≤ 1",
                spec.quantile
            ));
        }
        let n = spec.variants.samples;
        if !(2..=MAX_ROBUST_VARIANTS).contains(&n) {
            return Err(format!(
                "robust.variants.samples = {n}: expected 2 ≤ value ≤ {MAX_ROBUST_VARIANTS} \
                 (each is an evaluation of every candidate)"
            ));
        }
        spec.variants
            .check(setup)
            .map_err(|e| format!("robust.variants: {e}"))?;
        Ok(Self {
            spec: spec.clone(),
            samples: spec.variants.samples(),
        })
    }

    /// Evaluations per candidate.
    pub(super) fn variants(&self) -> usize {
        self.samples.len()
    }

    /// The quantile of J (eq. 4 over `metrics`, targets of `targets_setup`) over the variants
    /// of `candidate`. Any variant without a J (refused metric, failed run) makes the candidate
    /// fail: a calibration that breaks on some cars is not robust.
    pub(super) fn cost(
        &self,
        evaluator: Evaluator<'_>,
        candidate: &Setup,
        targets_setup: &Setup,
        options: &EvalOptions,
        metrics: &[MetricWeight],
    ) -> Result<f64, CandidateFailure> {
        let costs: Vec<Result<f64, CandidateFailure>> = self
            .samples
            .par_iter()
            .enumerate()
            .map(|(k, sample)| {
                let variant = self.spec.variants.variant(candidate, sample)?;
                let eval = evaluator(&variant, options, &|_| {})?;
                Ok(weighted_cost(&eval, targets_setup, metrics)
                    .map_err(|e| format!("vehicle variant {k}: {e}"))?)
            })
            .collect();
        // One variant cut short by a cancel leaves the candidate without a result at all.
        if costs.contains(&Err(CandidateFailure::Cancelled)) {
            return Err(CandidateFailure::Cancelled);
        }
        let mut costs = costs
            .into_iter()
            .collect::<Result<Vec<f64>, CandidateFailure>>()?;
        costs.sort_by(f64::total_cmp);
        quantile(&costs, self.spec.quantile)
            .ok_or_else(|| CandidateFailure::Failed("no vehicle variants".to_owned()))
    }
}
