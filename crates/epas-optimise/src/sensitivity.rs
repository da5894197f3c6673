//! One-at-a-time sensitivity analysis (seed eq. 3, Figures 11 and 12): each parameter is swept
//! from its minimum to its maximum in N steps, all else at the preset's values, and each
//! metric's spread is reported as Δ = max/min·100 and as the change (max/min − 1)·100 %.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::space::{ParamSpec, apply};
use epas_core::evaluation::Evaluator;
use epas_core::evaluation::{Cancel, EvalOptions, Evaluation, evaluate};
use epas_core::metrics::catalogue::CATALOGUE;
use epas_core::setup::Setup;
use epas_core::setup::load::require_used_by_model;

/// What to sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensitivitySpec {
    /// Parameters with their minimum and maximum (the start value is not used).
    pub params: Vec<ParamSpec>,
    /// Points per parameter, both ends included (≥ 2).
    pub steps: usize,
}

impl SensitivitySpec {
    /// The seed's three functions: BST (×0…2, Figure 11), active return and active damping;
    /// then the ECU's friction and inertia compensation (not in the seed's figure, but levers
    /// of T1, T7 and T12 the tuner needs to see next to them).
    pub fn paper() -> Self {
        let p = |path: &str, label: &str, min: f64, max: f64| {
            ParamSpec::new(path, label, min, max, None)
        };
        Self {
            params: vec![
                p("ecu.bst.gain", "1.1 BST factor", 0.0, 2.0),
                p("ecu.active_return.gain", "2.1 return gain", 0.0, 4.0),
                p(
                    "ecu.active_return.fade_torque_nm",
                    "2.2 return fade torque",
                    0.5,
                    4.0,
                ),
                p(
                    "ecu.active_return.max_torque_nm",
                    "2.3 return torque limit",
                    0.5,
                    4.0,
                ),
                p(
                    "ecu.active_return.rate_damping_nms_per_rad",
                    "2.4 return rate damping",
                    0.0,
                    0.5,
                ),
                p("ecu.active_damping.gain", "3.1 damping gain", 0.0, 4.0),
                p(
                    "ecu.active_damping.fade_torque_nm",
                    "3.2 damping fade torque",
                    0.5,
                    4.0,
                ),
                p(
                    "ecu.friction_compensation.gain",
                    "4.1 friction compensation gain",
                    0.0,
                    2.0,
                ),
                p(
                    "ecu.inertia_compensation.gain",
                    "4.2 inertia compensation gain",
                    0.0,
                    2.0,
                ),
            ],
            steps: 5,
        }
    }
}

/// One metric's spread over one parameter's sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensitivityCell {
    pub metric: String,
    /// Seed eq. 3: max/min·100 [%] (100 = no effect). `None` when refused at some point or
    /// when the metric changes sign (a ratio is then meaningless).
    pub delta_pct: Option<f64>,
    /// (max/min − 1)·100 [%], the "% change" of Figure 12.
    pub change_pct: Option<f64>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub note: Option<String>,
}

/// One row of the table: a parameter and its effect on every metric.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensitivityRow {
    pub param: ParamSpec,
    pub values: Vec<f64>,
    pub cells: Vec<SensitivityCell>,
}

/// The table of Figure 12.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensitivityTable {
    pub rows: Vec<SensitivityRow>,
    pub evaluations: usize,
}

/// Why a sensitivity run failed as a whole.
#[derive(Debug, thiserror::Error)]
pub enum SensitivityError {
    #[error("sensitivity: {0}")]
    Invalid(String),
    #[error("sensitivity cancelled")]
    Cancelled,
}

fn cell(metric: &str, samples: &[Option<f64>]) -> SensitivityCell {
    let empty = |note: String| SensitivityCell {
        metric: metric.to_string(),
        delta_pct: None,
        change_pct: None,
        min: None,
        max: None,
        note: Some(note),
    };
    let Some(values) = samples.iter().copied().collect::<Option<Vec<f64>>>() else {
        let refused = samples.iter().filter(|v| v.is_none()).count();
        return empty(format!("refused at {refused} of {} points", samples.len()));
    };
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut c = SensitivityCell {
        metric: metric.to_string(),
        delta_pct: None,
        change_pct: None,
        min: Some(lo),
        max: Some(hi),
        note: None,
    };
    if lo > 0.0 || hi < 0.0 {
        // Same sign throughout: the ratio of magnitudes.
        let (small, large) = if lo > 0.0 {
            (lo, hi)
        } else {
            (hi.abs(), lo.abs())
        };
        c.delta_pct = Some(large / small * 100.0);
        c.change_pct = Some((large / small - 1.0) * 100.0);
    } else {
        c.note = Some("changes sign (or reaches 0): eq. 3 is undefined".into());
    }
    c
}

/// Sweeps every parameter of `spec` (its points in parallel, reduced in order).
pub fn run_sensitivity(
    setup: &Setup,
    spec: &SensitivitySpec,
    base: &EvalOptions,
    on_point: &(dyn Fn(usize, usize) + Sync),
) -> Result<SensitivityTable, SensitivityError> {
    run_sensitivity_with(&evaluate, setup, spec, base, on_point)
}

/// [`run_sensitivity`] with another evaluation function.
pub fn run_sensitivity_with(
    evaluator: Evaluator<'_>,
    setup: &Setup,
    spec: &SensitivitySpec,
    base: &EvalOptions,
    on_point: &(dyn Fn(usize, usize) + Sync),
) -> Result<SensitivityTable, SensitivityError> {
    if spec.steps < 2 {
        return Err(SensitivityError::Invalid(format!(
            "steps = {}: at least 2 are needed",
            spec.steps
        )));
    }
    let total = spec.params.len() * spec.steps;
    // The count and its report under one lock, so the reports arrive in counting order.
    let done = std::sync::Mutex::new(0usize);
    let cancel: &Cancel = &base.cancel;
    let mut rows = Vec::new();
    // Every path is checked before the first evaluation: a path that does not exist, or one
    // the model ignores, would sweep to a table of "n/a" or of zeros.
    for p in &spec.params {
        if !(p.min.is_finite() && p.max.is_finite() && p.min <= p.max) {
            return Err(SensitivityError::Invalid(format!(
                "{}: bounds [{}, {}]",
                p.path, p.min, p.max
            )));
        }
        require_used_by_model(setup, &p.path)
            .map_err(|e| SensitivityError::Invalid(e.to_string()))?;
    }
    for p in &spec.params {
        let values: Vec<f64> = (0..spec.steps)
            .map(|k| p.min + (p.max - p.min) * k as f64 / (spec.steps - 1) as f64)
            .collect();
        let evals: Vec<Result<Evaluation, String>> = values
            .par_iter()
            .map(|v| {
                let r = apply(setup, std::slice::from_ref(p), &[*v])
                    .map_err(|e| e.to_string())
                    .and_then(|s| evaluator(&s, base, &|_| {}).map_err(|e| e.to_string()));
                // A poisoned count means a progress callback panicked; that panic is the report.
                if let Ok(mut count) = done.lock() {
                    *count += 1;
                    on_point(*count, total);
                }
                r
            })
            .collect();
        if cancel.is_cancelled() {
            return Err(SensitivityError::Cancelled);
        }
        // A failed evaluation (not a refused metric) is named in every cell it leaves empty, so
        // a sweep point that could not run never reads as a metric's refusal.
        let failures: Vec<&String> = evals.iter().filter_map(|e| e.as_ref().err()).collect();
        let cells = CATALOGUE
            .iter()
            .map(|def| {
                let samples: Vec<Option<f64>> = evals
                    .iter()
                    .map(|e| {
                        e.as_ref()
                            .ok()
                            .and_then(|e| e.metrics.iter().find(|m| m.id == def.id))
                            .and_then(|m| m.value)
                    })
                    .collect();
                let mut c = cell(def.id, &samples);
                if let (Some(note), Some(first)) = (&mut c.note, failures.first()) {
                    let missing = samples.iter().filter(|v| v.is_none()).count();
                    let refused = missing - failures.len();
                    *note = format!(
                        "the evaluation failed at {} of {} points (first: {first}); refused at \
                         {refused} more",
                        failures.len(),
                        evals.len()
                    );
                }
                c
            })
            .collect();
        rows.push(SensitivityRow {
            param: p.clone(),
            values,
            cells,
        });
    }
    Ok(SensitivityTable {
        rows,
        evaluations: total,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use epas_core::setup::load::{default_setup, get_param};

    #[test]
    fn the_paper_spec_sweeps_nine_ecu_parameters_all_on_the_default_preset() {
        let spec = SensitivitySpec::paper();
        let labels: Vec<&str> = spec.params.iter().map(|p| p.display_name()).collect();
        assert_eq!(labels.len(), 9);
        assert_eq!(
            labels[7..],
            [
                "4.1 friction compensation gain",
                "4.2 inertia compensation gain"
            ]
        );
        let comp = &spec.params[7..];
        assert_eq!(
            (comp[0].path.as_str(), comp[0].min, comp[0].max),
            ("ecu.friction_compensation.gain", 0.0, 2.0)
        );
        assert_eq!(
            (comp[1].path.as_str(), comp[1].min, comp[1].max),
            ("ecu.inertia_compensation.gain", 0.0, 2.0)
        );
        // Every path resolves and takes both ends of its range.
        let setup = default_setup().expect("embedded preset");
        for p in &spec.params {
            assert!(get_param(&setup, &p.path).is_ok(), "{}", p.path);
            for v in [p.min, p.max] {
                let s = apply(&setup, std::slice::from_ref(p), &[v]).expect("applies");
                assert_eq!(get_param(&s, &p.path).ok(), Some(v), "{}", p.path);
            }
        }
    }

    #[test]
    fn a_point_whose_evaluation_failed_is_named_not_counted_as_a_refusal() {
        use epas_core::evaluation::{
            EvalError, Evaluation, Progress, Timing, cost_j, report_metrics,
        };
        use epas_core::metrics::realism::realism_report;
        use epas_core::metrics::report::MetricValue;
        use std::collections::BTreeMap;
        // T1 = 1 + gain, except that the evaluation at gain 1.0 fails outright.
        let evaluator = |s: &Setup, _: &EvalOptions, _: &(dyn Fn(Progress) + Sync)| {
            let gain = s.ecu.active_damping.gain;
            if (gain - 1.0).abs() < 1e-9 {
                return Err(EvalError::Plan("the model diverged".into()));
            }
            let values = BTreeMap::from([("T1", Ok(MetricValue::from(1.0 + gain)))]);
            let metrics = report_metrics(&values, &s.targets);
            Ok(Evaluation {
                preset: "toy".into(),
                cost: cost_j(&metrics, &s.targets),
                realism: realism_report(&metrics),
                metrics,
                cases: Vec::new(),
                timing: Timing { wall_ms: 0.0 },
            })
        };
        let spec = SensitivitySpec {
            params: vec![ParamSpec::new(
                "ecu.active_damping.gain",
                "d",
                0.0,
                2.0,
                None,
            )],
            steps: 3,
        };
        let setup = default_setup().expect("default");
        let table = run_sensitivity_with(
            &evaluator,
            &setup,
            &spec,
            &EvalOptions::default(),
            &|_, _| {},
        )
        .expect("runs");
        let t1 = &table.rows[0].cells[0];
        assert_eq!(t1.metric, "T1");
        assert_eq!(t1.change_pct, None);
        let note = t1.note.as_deref().unwrap_or_default();
        assert_eq!(
            note,
            "the evaluation failed at 1 of 3 points (first: test plan: the model diverged); \
             refused at 0 more"
        );
    }
}
