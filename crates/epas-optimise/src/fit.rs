//! Model fitting to measured runs: EGO searches factors on vehicle and steering parameters
//! (rack friction, cornering stiffness, damping, …) that make the simulated plan cases match
//! the measurements. The cost is the correlation's RMS of relative metric differences
//! (`crate::correlation`), over the metrics both sides have at the start point; a point where
//! one of them is refused on the simulated side is a failed evaluation.
//!
//! Each parameter is a factor on the preset's own values at one or more paths (Coulomb and
//! static rack friction move together), so the bounds are dimensionless and the fitted preset
//! keeps every ratio the preset had inside a group.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::ego::{Ego, EgoConfig, EgoError, InitialDesign};
use crate::correlation::{RunCorrelation, case_params, choose_case, compare, simulate_cases};
use epas_core::manoeuvre::plan::CaseInfo;
use epas_core::setup::Setup;
use epas_core::setup::load::{SetupError, get_param, require_used_by_model, set_params};
use epas_core::sim::engine::Model;
use epas_core::sim::{Cancel, Trace};

/// Most evaluations a fit may ask for.
pub const MAX_EVALUATIONS: usize = 1000;
/// Most parameters of one fit (EGO's surrogate is fitted on every iteration).
pub const MAX_PARAMS: usize = 10;

/// One fitted quantity: a factor on the preset's values at `paths`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitParam {
    /// Name in reports, e.g. "rack friction".
    pub label: String,
    /// The preset values the factor multiplies, e.g. `steering.friction.coulomb_n` and
    /// `steering.friction.static_n`.
    pub paths: Vec<String>,
    /// Bounds of the factor (dimensionless), `0 < min < max`.
    pub min: f64,
    pub max: f64,
}

/// What to fit (`fit --params spec.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitSpec {
    pub params: Vec<FitParam>,
    /// Evaluations in all, the initial design of 2d+1 points (the preset first) included.
    #[serde(default = "default_evaluations")]
    pub evaluations: usize,
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Metric ids left out of the cost (a metric near zero whose relative difference would
    /// outweigh the rest, or one the tuner does not trust in the measurement).
    #[serde(default)]
    pub exclude_metrics: Vec<String>,
}

fn default_evaluations() -> usize {
    40
}

fn default_seed() -> u64 {
    1
}

/// Why a fit could not run.
#[derive(Debug, thiserror::Error)]
pub enum FitError {
    /// The spec asks for something impossible (exit 2 in the CLI).
    #[error("fit spec: {0}")]
    Invalid(String),
    #[error("fit spec: {0}")]
    Param(#[from] SetupError),
    /// The start point does not simulate, or matches no metric.
    #[error("{0}")]
    Start(String),
    #[error("optimiser: {0}")]
    Ego(#[from] EgoError),
    #[error("cancelled")]
    Cancelled,
}

/// A measured run ready to fit: its trace and the plan cases it may be (several only for a
/// sine-with-dwell series, see `correlation::choose_case`).
#[derive(Debug, Clone)]
pub struct FitRun {
    pub label: String,
    pub trace: Arc<Trace>,
    pub candidates: Vec<CaseInfo>,
}

/// One evaluation of the fit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitIteration {
    pub iteration: usize,
    /// The factors, in the order of the spec.
    pub factors: Vec<f64>,
    /// RMS of relative differences (fraction), `None` when the evaluation failed.
    pub cost: Option<f64>,
    pub best_cost: Option<f64>,
    pub failure: Option<String>,
}

/// One fitted parameter in the result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FittedParam {
    pub label: String,
    pub factor: f64,
    /// `(path, preset value, fitted value)`.
    pub values: Vec<(String, f64, f64)>,
}

/// The outcome of a fit.
#[derive(Debug, Clone, Serialize)]
pub struct FitResult {
    pub params: Vec<FittedParam>,
    /// The metric ids in the cost.
    pub metrics: Vec<String>,
    pub cost_start: f64,
    pub cost_best: f64,
    pub correlation_start: Vec<RunCorrelation>,
    pub correlation_best: Vec<RunCorrelation>,
    pub history: Vec<FitIteration>,
    /// True when the fit was cancelled before its budget (the best so far is reported).
    pub stopped: bool,
    #[serde(skip)]
    pub fitted: Setup,
}

impl FitSpec {
    /// Checks the spec against the setup and returns the preset values of each parameter.
    fn check(&self, setup: &Setup) -> Result<Vec<Vec<f64>>, FitError> {
        let bad = |why: String| Err(FitError::Invalid(why));
        if self.params.is_empty() {
            return bad("`params` is empty: name at least one parameter to fit".to_owned());
        }
        if self.params.len() > MAX_PARAMS {
            return bad(format!(
                "`params` has {} entries, at most {MAX_PARAMS} are allowed",
                self.params.len()
            ));
        }
        let d = self.params.len();
        if !(2 * d + 2..=MAX_EVALUATIONS).contains(&self.evaluations) {
            return bad(format!(
                "`evaluations` = {}: expected {}..={MAX_EVALUATIONS} (the initial design of \
                 2d+1 = {} points plus at least one infill)",
                self.evaluations,
                2 * d + 2,
                2 * d + 1
            ));
        }
        let mut seen_paths: Vec<&str> = Vec::new();
        let mut base = Vec::with_capacity(d);
        for (i, p) in self.params.iter().enumerate() {
            let at = format!("params[{i}]");
            if p.label.trim().is_empty() {
                return bad(format!("{at}.label is empty"));
            }
            if !(p.min.is_finite() && p.max.is_finite() && p.min > 0.0 && p.min < p.max) {
                return bad(format!(
                    "{at} ({}): factor bounds [{}, {}] must satisfy 0 < min < max",
                    p.label, p.min, p.max
                ));
            }
            if p.paths.is_empty() {
                return bad(format!("{at}.paths is empty ({})", p.label));
            }
            let mut values = Vec::with_capacity(p.paths.len());
            for path in &p.paths {
                if seen_paths.contains(&path.as_str()) {
                    return bad(format!("{at}: `{path}` is named twice in the spec"));
                }
                seen_paths.push(path);
                require_used_by_model(setup, path)?;
                let v = get_param(setup, path)?;
                if v == 0.0 {
                    return bad(format!(
                        "{at}: `{path}` is 0 in the preset, so no factor changes it"
                    ));
                }
                values.push(v);
            }
            base.push(values);
        }
        Ok(base)
    }
}

/// The setup with each parameter's preset values multiplied by its factor (validated).
fn apply_factors(
    setup: &Setup,
    spec: &FitSpec,
    base: &[Vec<f64>],
    factors: &[f64],
) -> Result<Setup, SetupError> {
    let mut edits: Vec<(&str, f64)> = Vec::new();
    for ((p, values), f) in spec.params.iter().zip(base).zip(factors) {
        for (path, v) in p.paths.iter().zip(values) {
            edits.push((path, v * f));
        }
    }
    set_params(setup, &edits)
}

/// Simulates the runs' cases on `setup` and correlates each run.
fn correlate_all(
    setup: &Setup,
    base_dir: Option<&Path>,
    runs: &[FitRun],
    cancel: &Cancel,
) -> Result<Vec<RunCorrelation>, String> {
    let model = Model::new(setup, base_dir).map_err(|e| e.to_string())?;
    let cases: Vec<CaseInfo> = runs
        .iter()
        .flat_map(|r| r.candidates.iter().cloned())
        .collect();
    let simulated = simulate_cases(&model, setup, &cases, cancel);
    let mut out = Vec::with_capacity(runs.len());
    for run in runs {
        let case = choose_case(&run.trace, &run.candidates, &simulated);
        let trace = match simulated.get(&case.id) {
            Some(Ok(t)) => t,
            Some(Err(why)) => return Err(format!("{}: case {} failed: {why}", run.label, case.id)),
            None => return Err(format!("{}: case {} did not run", run.label, case.id)),
        };
        let params = case_params(&setup.test_plan, case);
        out.push(compare(
            &run.label,
            case,
            &params,
            trace,
            &run.trace,
            &setup.metric_options,
        ));
    }
    Ok(out)
}

/// The RMS of relative differences over the `(run, metric id)` pairs of `keys`; Err names the
/// first one the simulated side refused.
fn cost_over(runs: &[RunCorrelation], keys: &[(usize, String)]) -> Result<f64, String> {
    let mut sum = 0.0;
    for (run, id) in keys {
        let m = runs[*run]
            .metrics
            .iter()
            .find(|m| &m.id == id)
            .ok_or_else(|| format!("{}: metric {id} missing", runs[*run].measured))?;
        let r = m.relative.ok_or_else(|| {
            format!(
                "{}: {id} refused ({})",
                runs[*run].measured,
                m.refused.clone().unwrap_or_default()
            )
        })?;
        sum += r * r;
    }
    Ok((sum / keys.len() as f64).sqrt())
}

/// The start of a fit: every factor at 1 (clamped into its box), its setup and correlation,
/// the cost's metric set (fixed there) and the cost.
struct FitStart {
    factors: Vec<f64>,
    setup: Setup,
    correlation: Vec<RunCorrelation>,
    /// `(run, metric id)`: every metric with a value on both sides at the start.
    keys: Vec<(usize, String)>,
    cost: f64,
}

/// The best point of a fit: factors, cost, correlation and setup.
type FitBest = (Vec<f64>, f64, Vec<RunCorrelation>, Setup);

/// Fits `spec` to `runs`; `on_iteration` sees every evaluation as it is told to EGO.
pub fn fit(
    setup: &Setup,
    base_dir: Option<&Path>,
    spec: &FitSpec,
    runs: &[FitRun],
    cancel: &Cancel,
    on_iteration: &dyn Fn(&FitIteration),
) -> Result<FitResult, FitError> {
    let base = spec.check(setup)?;
    if runs.is_empty() {
        return Err(FitError::Invalid("no measured run to fit to".to_owned()));
    }
    let start = fit_start(setup, base_dir, spec, &base, runs, cancel)?;
    let keys = &start.keys;
    let mut ego = fit_ego(spec, &start.factors)?;
    let mut history: Vec<FitIteration> = Vec::new();
    let mut best: Option<FitBest> = None;
    let mut stopped = false;
    // The start point is already evaluated: it is the design's first point, told without a
    // second simulation.
    let mut known: BTreeMap<Vec<u64>, (f64, Vec<RunCorrelation>, Setup)> = BTreeMap::new();
    known.insert(
        start.factors.iter().map(|v| v.to_bits()).collect(),
        (start.cost, start.correlation.clone(), start.setup.clone()),
    );
    while ego.evaluations() < spec.evaluations {
        if cancel.is_cancelled() {
            stopped = true;
            break;
        }
        let x = match ego.ask() {
            Ok(s) => s.x,
            Err(EgoError::Stopped(_)) => break,
            Err(e) => return Err(e.into()),
        };
        let key: Vec<u64> = x.iter().map(|v| v.to_bits()).collect();
        let outcome = match known.remove(&key) {
            Some(k) => Ok(k),
            None => apply_factors(setup, spec, &base, &x)
                .map_err(|e| e.to_string())
                .and_then(|s| {
                    let runs = correlate_all(&s, base_dir, runs, cancel)?;
                    let c = cost_over(&runs, keys)?;
                    Ok((c, runs, s))
                }),
        };
        if cancel.is_cancelled() {
            stopped = true;
            break;
        }
        let (report, cost, failure) = match outcome {
            Ok((c, correlation, s)) => {
                if best.as_ref().is_none_or(|(_, b, _, _)| c < *b) {
                    best = Some((x.clone(), c, correlation, s));
                }
                (ego.tell(&x, c * c)?, Some(c), None)
            }
            Err(why) => (ego.tell_failed(&x)?, None, Some(why)),
        };
        let record = FitIteration {
            iteration: report.iteration,
            factors: x,
            cost,
            best_cost: best.as_ref().map(|(_, c, _, _)| *c),
            failure,
        };
        on_iteration(&record);
        history.push(record);
    }
    if stopped && best.is_none() {
        return Err(FitError::Cancelled);
    }
    Ok(fit_result(spec, &base, start, best, history, stopped))
}

/// The fit's start point, evaluated, and the cost's metric set fixed there.
fn fit_start(
    setup: &Setup,
    base_dir: Option<&Path>,
    spec: &FitSpec,
    base: &[Vec<f64>],
    runs: &[FitRun],
    cancel: &Cancel,
) -> Result<FitStart, FitError> {
    let factors: Vec<f64> = spec
        .params
        .iter()
        .map(|p| 1.0_f64.clamp(p.min, p.max))
        .collect();
    let start_setup = apply_factors(setup, spec, base, &factors).map_err(FitError::Param)?;
    let correlation = correlate_all(&start_setup, base_dir, runs, cancel)
        .map_err(|e| FitError::Start(format!("the start point does not simulate: {e}")))?;
    // The cost's metric set is fixed at the start: every metric with a value on both sides.
    let keys: Vec<(usize, String)> = correlation
        .iter()
        .enumerate()
        .flat_map(|(i, r)| {
            r.metrics
                .iter()
                .filter(|m| m.relative.is_some() && !spec.exclude_metrics.contains(&m.id))
                .map(move |m| (i, m.id.clone()))
        })
        .collect();
    if keys.is_empty() {
        return Err(FitError::Start(
            "no metric has a value on both sides at the start point: nothing to fit".to_owned(),
        ));
    }
    let cost = cost_over(&correlation, &keys).map_err(FitError::Start)?;
    Ok(FitStart {
        factors,
        setup: start_setup,
        correlation,
        keys,
        cost,
    })
}

/// The fit's EGO over the factor boxes: a design of the start plus 2·d + 1 Latin-hypercube
/// points, `spec.evaluations` in all.
fn fit_ego(spec: &FitSpec, start_factors: &[f64]) -> Result<Ego, EgoError> {
    let d = spec.params.len();
    let mut config = EgoConfig::new(
        spec.params.iter().map(|p| (p.min, p.max)).collect(),
        spec.seed,
    );
    config.initial_design = InitialDesign::StartPlusLhs {
        start: Some(start_factors.to_vec()),
        n: 2 * d + 1,
    };
    config.max_evaluations = Some(spec.evaluations);
    // EGO models the mean square, not the RMS: near the fit it is a quadratic bowl that a
    // smooth kernel represents, where the RMS has a cone's kink; and it spans decades from the
    // first guesses to the fit, which the automatic log transform is for.
    config.auto_transform = true;
    Ego::new(config)
}

/// The result: the best point (the start when no point was better), the fitted factors with
/// the values they give, both correlations and the history.
fn fit_result(
    spec: &FitSpec,
    base: &[Vec<f64>],
    start: FitStart,
    best: Option<FitBest>,
    history: Vec<FitIteration>,
    stopped: bool,
) -> FitResult {
    let (best_x, cost_best, correlation_best, fitted) = match best {
        Some(b) => b,
        None => (
            start.factors,
            start.cost,
            start.correlation.clone(),
            start.setup,
        ),
    };
    let params = spec
        .params
        .iter()
        .zip(base)
        .zip(&best_x)
        .map(|((p, values), f)| FittedParam {
            label: p.label.clone(),
            factor: *f,
            values: p
                .paths
                .iter()
                .zip(values)
                .map(|(path, v)| (path.clone(), *v, v * f))
                .collect(),
        })
        .collect();
    FitResult {
        params,
        metrics: start
            .keys
            .iter()
            .map(|(i, id)| format!("{}:{id}", start.correlation[*i].case))
            .collect(),
        cost_start: start.cost,
        cost_best,
        correlation_start: start.correlation,
        correlation_best,
        history,
        stopped,
        fitted,
    }
}
