//! The GUI's only seam to the core: evaluation, studies (optimisation), sensitivity and preset
//! files. Everything the GUI needs from other modules goes through the types here, so wiring the
//! real implementations is a change to this one file.
//!
//! Items marked `// WIRING:` are TEMPORARY stand-ins for code other engineers are writing:
//! * `crate::setup::load::{parse_setup, load_setup, save_setup_atomic, default_setup}` →
//!   [`parse_setup`], [`load_setup`], [`save_setup_atomic`], [`default_setup`];
//! * `crate::optimise` (EGO ask/tell + studies) → [`CompassSearchStudy`];
//! * `crate::optimise` sensitivity (seed eq. 3, Figure 12) → [`OneAtATimeSensitivity`].
//!
//! The evaluation itself already calls the real [`crate::evaluation::evaluate`]
//! ([`Backend::core`]); tests inject a synthetic one through [`Backend::with_evaluate`].

use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::evaluation::{Cancel, EvalError, EvalOptions, Evaluation, Progress};
use crate::setup::{
    ActiveDampingParams, ActiveReturnParams, AmplitudeSpec, BstCurve, BstForm, BstParams,
    CaseGroup, ColumnParams, CompensatorParams, Direction, EcuParams, LuGreParams, ModelOptions,
    MotorParams, PRESET_FORMAT, RampSpec, Setup, SpeedControllerParams, SteeringParams, SwdSeries,
    SwdSpec, SweepSpec, Target, TestPlan, TyreOffsets, TyreSetup, TyreSource, VehicleParams,
    WeaveSpec,
};

// ---------------------------------------------------------------------------------------------
// Evaluation
// ---------------------------------------------------------------------------------------------

/// The signature of [`crate::evaluation::evaluate`], as a shareable value.
pub type EvaluateFn = Arc<
    dyn Fn(&Setup, &EvalOptions, &(dyn Fn(Progress) + Sync)) -> Result<Evaluation, EvalError>
        + Send
        + Sync,
>;

/// The case groups of the quick first pass after an edit (nominal ramp and on-centre weave).
pub const QUICK_GROUPS: [&str; 2] = ["RS-100", "OC-100-ay3"];

/// Everything the GUI runs in the background. Cheap to clone.
#[derive(Clone)]
pub struct Backend {
    pub evaluate: EvaluateFn,
    pub study: Arc<dyn StudyRunner>,
    pub sensitivity: Arc<dyn SensitivityRunner>,
}

impl Backend {
    /// The real core: [`crate::evaluation::evaluate`] plus the study and sensitivity runners.
    pub fn core() -> Self {
        Self::with_evaluate(Arc::new(crate::evaluation::evaluate))
    }

    /// The given evaluation, with the study and sensitivity runners built on top of it.
    pub fn with_evaluate(evaluate: EvaluateFn) -> Self {
        Self {
            study: Arc::new(CompassSearchStudy {
                evaluate: evaluate.clone(),
            }),
            sensitivity: Arc::new(OneAtATimeSensitivity {
                evaluate: evaluate.clone(),
            }),
            evaluate,
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Tunable parameters (what a study or the sensitivity table may vary)
// ---------------------------------------------------------------------------------------------

/// A scalar ECU parameter that studies and the sensitivity table can vary.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum TunableParam {
    /// Power-law A of BST curve `curve` [N·m/N^B].
    BstA {
        curve: usize,
    },
    /// Power-law B of BST curve `curve` [-].
    BstB {
        curve: usize,
    },
    ActiveReturnGain,
    ActiveDampingGain,
    ActiveDampingFadeTorque,
    ActiveReturnFadeTorque,
}

impl TunableParam {
    /// Label with unit, naming the curve's speed when there is one.
    pub fn label(&self, setup: &Setup) -> String {
        let speed = |curve: usize| {
            setup.ecu.bst.curves.get(curve).map_or_else(
                || format!("curve {curve}"),
                |c| format!("{:.0} km/h", c.speed_kph),
            )
        };
        match self {
            TunableParam::BstA { curve } => format!("BST A @ {} [N·m/N^B]", speed(*curve)),
            TunableParam::BstB { curve } => format!("BST B @ {} [-]", speed(*curve)),
            TunableParam::ActiveReturnGain => "Active return gain [-]".into(),
            TunableParam::ActiveDampingGain => "Active damping gain [-]".into(),
            TunableParam::ActiveDampingFadeTorque => "Active damping fade torque [N·m]".into(),
            TunableParam::ActiveReturnFadeTorque => "Active return fade torque [N·m]".into(),
        }
    }

    /// Current value in `setup` (None when the curve does not exist).
    pub fn get(&self, setup: &Setup) -> Option<f64> {
        let ecu = &setup.ecu;
        match self {
            TunableParam::BstA { curve } => ecu.bst.curves.get(*curve).map(|c| c.a),
            TunableParam::BstB { curve } => ecu.bst.curves.get(*curve).map(|c| c.b),
            TunableParam::ActiveReturnGain => Some(ecu.active_return.gain),
            TunableParam::ActiveDampingGain => Some(ecu.active_damping.gain),
            TunableParam::ActiveDampingFadeTorque => Some(ecu.active_damping.fade_torque_nm),
            TunableParam::ActiveReturnFadeTorque => Some(ecu.active_return.fade_torque_nm),
        }
    }

    /// Writes `value` into `setup`; false when the curve does not exist.
    pub fn set(&self, setup: &mut Setup, value: f64) -> bool {
        let ecu = &mut setup.ecu;
        let slot = match self {
            TunableParam::BstA { curve } => ecu.bst.curves.get_mut(*curve).map(|c| &mut c.a),
            TunableParam::BstB { curve } => ecu.bst.curves.get_mut(*curve).map(|c| &mut c.b),
            TunableParam::ActiveReturnGain => Some(&mut ecu.active_return.gain),
            TunableParam::ActiveDampingGain => Some(&mut ecu.active_damping.gain),
            TunableParam::ActiveDampingFadeTorque => Some(&mut ecu.active_damping.fade_torque_nm),
            TunableParam::ActiveReturnFadeTorque => Some(&mut ecu.active_return.fade_torque_nm),
        };
        match slot {
            Some(v) => {
                *v = value;
                true
            }
            None => false,
        }
    }

    /// The allowed range (also the slider range); BST A/B default to the seed paper's box.
    pub fn allowed_range(&self) -> (f64, f64) {
        match self {
            TunableParam::BstA { .. } => (0.05, 1.0),
            TunableParam::BstB { .. } => (0.1, 0.9),
            TunableParam::ActiveReturnGain | TunableParam::ActiveDampingGain => (0.0, 3.0),
            TunableParam::ActiveDampingFadeTorque | TunableParam::ActiveReturnFadeTorque => {
                (0.2, 6.0)
            }
        }
    }

    /// The default study box (the paper's A ∈ [0.1, 0.4], B ∈ [0.25, 0.4]).
    pub fn default_study_box(&self) -> (f64, f64) {
        match self {
            TunableParam::BstA { .. } => (0.1, 0.4),
            TunableParam::BstB { .. } => (0.25, 0.4),
            other => other.allowed_range(),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Studies (optimisation)
// ---------------------------------------------------------------------------------------------

/// One varied parameter with its search box.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParamBox {
    pub param: TunableParam,
    pub min: f64,
    pub max: f64,
}

/// What to optimise: parameters with boxes, the metrics in the cost, the evaluation budget.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudySpec {
    pub params: Vec<ParamBox>,
    /// Metric ids in the cost (seed eq. 4, with the setup's targets and weights). Empty: all
    /// metrics that have targets (the evaluation's own cost).
    pub metric_ids: Vec<String>,
    /// Number of evaluations, initial design included.
    pub budget: usize,
}

/// A surrogate prediction on a regular grid over a 2-D parameter box (row 0 is `y_range.0`).
#[derive(Debug, Clone, PartialEq)]
pub struct Grid2d {
    pub x_range: (f64, f64),
    pub y_range: (f64, f64),
    pub cols: usize,
    pub rows: usize,
    /// Row-major, `rows * cols` values.
    pub values: Vec<f64>,
}

/// One finished iteration of a study, as published to the GUI.
#[derive(Debug, Clone, PartialEq)]
pub struct IterationEvent {
    /// Step of the seed's three-step process (0 when the study has one step).
    pub step: usize,
    /// 1-based iteration number.
    pub iteration: usize,
    /// Parameter values, in the order of `StudySpec::params`.
    pub x: Vec<f64>,
    /// The cost, or None when the evaluation failed or a metric in the cost was refused.
    pub cost: Option<f64>,
    /// Best cost so far (infinite until a feasible point was found).
    pub best: f64,
    /// The surrogate mean over the box of the first two parameters, when the runner has one.
    pub surrogate: Option<Grid2d>,
}

/// Why a study ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    BudgetReached,
    StoppedByUser,
    Converged,
}

/// The result of a study.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyOutcome {
    /// Best point (None when no evaluation succeeded).
    pub best_x: Option<Vec<f64>>,
    pub best_cost: Option<f64>,
    pub iterations: usize,
    pub reason: StopReason,
}

/// Runs a study. Implementations call `on_iteration` after every evaluation and check `cancel`
/// between evaluations (and pass it to the evaluation).
pub trait StudyRunner: Send + Sync {
    fn run(
        &self,
        setup: &Setup,
        spec: &StudySpec,
        cancel: &Cancel,
        on_iteration: &dyn Fn(IterationEvent),
    ) -> Result<StudyOutcome, String>;
}

/// Cost of one evaluation for a study: seed eq. 4 over `metric_ids`, normalised by the target
/// half-width; None when a metric in the cost was refused or has no target.
// WIRING: replace with crate::optimise's cost J (seed eq. 4) when it lands.
pub fn study_cost(evaluation: &Evaluation, metric_ids: &[String], setup: &Setup) -> Option<f64> {
    if metric_ids.is_empty() {
        return evaluation.cost;
    }
    let mut cost = 0.0;
    for id in metric_ids {
        let metric = evaluation.metrics.iter().find(|m| &m.id == id)?;
        let value = metric.value?;
        let target = setup.targets.get(id)?;
        let middle = 0.5 * (target.min + target.max);
        let half_width = (0.5 * (target.max - target.min)).max(1e-12);
        cost += target.weight * ((value - middle) / half_width).powi(2);
    }
    Some(cost)
}

/// TEMPORARY study runner: a deterministic compass search over the real evaluation, with an
/// inverse-distance "surrogate" for the heat map.
// WIRING: replace with crate::optimise (Study + Ego ask/tell; surrogate from `Ego::model()`).
pub struct CompassSearchStudy {
    pub evaluate: EvaluateFn,
}

impl StudyRunner for CompassSearchStudy {
    fn run(
        &self,
        setup: &Setup,
        spec: &StudySpec,
        cancel: &Cancel,
        on_iteration: &dyn Fn(IterationEvent),
    ) -> Result<StudyOutcome, String> {
        let dims = spec.params.len();
        if dims == 0 {
            return Err("the study has no parameters: tick at least one".into());
        }
        for b in &spec.params {
            // Also rejects NaN bounds.
            if b.min.partial_cmp(&b.max) != Some(std::cmp::Ordering::Less) {
                return Err(format!(
                    "{}: the box must have min < max (got {} … {})",
                    b.param.label(setup),
                    b.min,
                    b.max
                ));
            }
        }
        let to_x = |unit: &[f64]| -> Vec<f64> {
            unit.iter()
                .zip(&spec.params)
                .map(|(u, b)| b.min + u.clamp(0.0, 1.0) * (b.max - b.min))
                .collect()
        };
        let start: Vec<f64> = spec
            .params
            .iter()
            .map(|b| {
                let v = b.param.get(setup).unwrap_or(b.min);
                ((v - b.min) / (b.max - b.min)).clamp(0.0, 1.0)
            })
            .collect();

        let mut samples: Vec<(Vec<f64>, Option<f64>)> = Vec::new();
        let mut best: Option<(Vec<f64>, f64)> = None;
        let mut centre = start.clone();
        let mut step = 0.25;
        let mut queue: Vec<Vec<f64>> = vec![start];
        let mut reason = StopReason::BudgetReached;

        while samples.len() < spec.budget {
            if cancel.is_cancelled() {
                reason = StopReason::StoppedByUser;
                break;
            }
            let Some(unit) = queue.pop() else {
                // Nothing left at this step size: shrink and poll around the best point again.
                step *= 0.5;
                if step < 1e-3 {
                    reason = StopReason::Converged;
                    break;
                }
                for d in (0..dims).rev() {
                    for sign in [-1.0, 1.0] {
                        let mut p = centre.clone();
                        p[d] = (p[d] + sign * step).clamp(0.0, 1.0);
                        if !samples.iter().any(|(s, _)| s == &p) {
                            queue.push(p);
                        }
                    }
                }
                continue;
            };
            let x = to_x(&unit);
            let mut candidate = setup.clone();
            for (b, v) in spec.params.iter().zip(&x) {
                b.param.set(&mut candidate, *v);
            }
            let options = EvalOptions {
                cancel: cancel.clone(),
                only_groups: None,
            };
            let cost = match (self.evaluate)(&candidate, &options, &|_| {}) {
                Ok(evaluation) => study_cost(&evaluation, &spec.metric_ids, &candidate),
                Err(EvalError::Cancelled) => {
                    reason = StopReason::StoppedByUser;
                    break;
                }
                Err(_) => None,
            };
            samples.push((unit.clone(), cost));
            if let Some(c) = cost
                && best.as_ref().is_none_or(|(_, b)| c < *b)
            {
                best = Some((unit.clone(), c));
                centre = unit.clone();
                // A better point: poll its neighbourhood at the current step.
                queue.clear();
                for d in (0..dims).rev() {
                    for sign in [-1.0, 1.0] {
                        let mut p = unit.clone();
                        p[d] = (p[d] + sign * step).clamp(0.0, 1.0);
                        if !samples.iter().any(|(s, _)| s == &p) {
                            queue.push(p);
                        }
                    }
                }
            }
            let surrogate = (dims >= 2).then(|| idw_surrogate(&samples, spec));
            on_iteration(IterationEvent {
                step: 0,
                iteration: samples.len(),
                x,
                cost,
                best: best.as_ref().map_or(f64::INFINITY, |(_, c)| *c),
                surrogate: surrogate.flatten(),
            });
        }
        Ok(StudyOutcome {
            best_x: best.as_ref().map(|(u, _)| to_x(u)),
            best_cost: best.map(|(_, c)| c),
            iterations: samples.len(),
            reason,
        })
    }
}

/// Inverse-distance weighting of the feasible samples over the first two parameters' box.
// WIRING: the real surrogate is the kriging mean from crate::optimise.
fn idw_surrogate(samples: &[(Vec<f64>, Option<f64>)], spec: &StudySpec) -> Option<Grid2d> {
    let feasible: Vec<(&[f64], f64)> = samples
        .iter()
        .filter_map(|(u, c)| c.map(|c| (u.as_slice(), c)))
        .collect();
    if feasible.is_empty() || spec.params.len() < 2 {
        return None;
    }
    let (cols, rows) = (24, 24);
    let mut values = Vec::with_capacity(cols * rows);
    for r in 0..rows {
        for c in 0..cols {
            let (ux, uy) = (
                (c as f64 + 0.5) / cols as f64,
                (r as f64 + 0.5) / rows as f64,
            );
            let (mut num, mut den) = (0.0, 0.0);
            for (u, cost) in &feasible {
                let d2 = (u[0] - ux).powi(2) + (u[1] - uy).powi(2) + 1e-9;
                let w = 1.0 / d2;
                num += w * cost;
                den += w;
            }
            values.push(num / den);
        }
    }
    Some(Grid2d {
        x_range: (spec.params[0].min, spec.params[0].max),
        y_range: (spec.params[1].min, spec.params[1].max),
        cols,
        rows,
        values,
    })
}

// ---------------------------------------------------------------------------------------------
// Sensitivity (seed eq. 3, Figure 12)
// ---------------------------------------------------------------------------------------------

/// Which parameters to perturb, and by how much (relative).
#[derive(Debug, Clone, PartialEq)]
pub struct SensitivitySpec {
    pub params: Vec<TunableParam>,
    /// Relative perturbation, e.g. 0.1 for +10 %.
    pub relative_step: f64,
}

/// One row per metric, one column per parameter: normalised sensitivity (ΔM/M)/(ΔP/P).
#[derive(Debug, Clone, PartialEq)]
pub struct SensitivityTable {
    pub param_labels: Vec<String>,
    /// (id, name, unit) per row.
    pub metrics: Vec<(String, String, String)>,
    /// `values[row][col]`; None when the metric was refused in either run.
    pub values: Vec<Vec<Option<f64>>>,
}

/// Runs a sensitivity study; `progress(done, total)` after every evaluation.
pub trait SensitivityRunner: Send + Sync {
    fn run(
        &self,
        setup: &Setup,
        spec: &SensitivitySpec,
        cancel: &Cancel,
        progress: &dyn Fn(usize, usize),
    ) -> Result<SensitivityTable, String>;
}

/// TEMPORARY one-at-a-time sensitivity over the real evaluation.
// WIRING: replace with crate::optimise's sensitivity (the `epas-tuner sensitivity` table).
pub struct OneAtATimeSensitivity {
    pub evaluate: EvaluateFn,
}

impl SensitivityRunner for OneAtATimeSensitivity {
    fn run(
        &self,
        setup: &Setup,
        spec: &SensitivitySpec,
        cancel: &Cancel,
        progress: &dyn Fn(usize, usize),
    ) -> Result<SensitivityTable, String> {
        let total = spec.params.len() + 1;
        let options = EvalOptions {
            cancel: cancel.clone(),
            only_groups: None,
        };
        let base = (self.evaluate)(setup, &options, &|_| {})
            .map_err(|e| format!("sensitivity: the baseline evaluation failed: {e}"))?;
        progress(1, total);
        let metrics: Vec<(String, String, String)> = base
            .metrics
            .iter()
            .map(|m| (m.id.clone(), m.name.clone(), m.unit.clone()))
            .collect();
        let mut values = vec![vec![None; spec.params.len()]; metrics.len()];
        for (col, param) in spec.params.iter().enumerate() {
            let p0 = param
                .get(setup)
                .ok_or_else(|| format!("sensitivity: {} does not exist", param.label(setup)))?;
            let (lo, hi) = param.allowed_range();
            // A zero parameter has no relative step: use a step of the allowed range instead.
            let dp = if p0.abs() > 1e-12 {
                p0 * spec.relative_step
            } else {
                (hi - lo) * spec.relative_step
            };
            let mut perturbed = setup.clone();
            param.set(&mut perturbed, p0 + dp);
            let run = (self.evaluate)(&perturbed, &options, &|_| {}).map_err(|e| {
                format!(
                    "sensitivity: evaluation with {} changed failed: {e}",
                    param.label(setup)
                )
            })?;
            for (row, m0) in base.metrics.iter().enumerate() {
                let m1 = run.metrics.iter().find(|m| m.id == m0.id);
                values[row][col] = match (m0.value, m1.and_then(|m| m.value)) {
                    (Some(a), Some(b)) if a.abs() > 1e-12 && p0.abs() > 1e-12 => {
                        Some(((b - a) / a) / (dp / p0))
                    }
                    // Relative change undefined: report the absolute change per relative step.
                    (Some(a), Some(b)) => Some((b - a) / spec.relative_step),
                    _ => None,
                };
            }
            progress(col + 2, total);
        }
        Ok(SensitivityTable {
            param_labels: spec.params.iter().map(|p| p.label(setup)).collect(),
            metrics,
            values,
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Preset files
// ---------------------------------------------------------------------------------------------

/// Why a preset or export file could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    #[error("{path}: cannot read: {source}")]
    Read {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: not a valid preset: at `{field}`: {message}")]
    Parse {
        path: String,
        field: String,
        message: String,
    },
    #[error("{path}: invalid preset: {message}")]
    Invalid { path: String, message: String },
    #[error("{path}: cannot write (the old file is unchanged): {message}")]
    Write { path: String, message: String },
}

/// Parses and checks a preset. `origin` names the file in errors.
// WIRING: use crate::setup::load::parse_setup (full validation with field paths).
pub fn parse_setup(text: &str, origin: &str) -> Result<Setup, FileError> {
    let mut deserializer = serde_json::Deserializer::from_str(text);
    let setup: Setup =
        serde_path_to_error::deserialize(&mut deserializer).map_err(|e| FileError::Parse {
            path: origin.to_string(),
            field: e.path().to_string(),
            message: e.inner().to_string(),
        })?;
    let invalid = |message: String| FileError::Invalid {
        path: origin.to_string(),
        message,
    };
    if setup.format != PRESET_FORMAT {
        return Err(invalid(format!(
            "`format` is {}, expected {PRESET_FORMAT}",
            setup.format
        )));
    }
    if setup.ecu.bst.curves.is_empty() {
        return Err(invalid(
            "`ecu.bst.curves` is empty; expected at least one curve".into(),
        ));
    }
    for (i, pair) in setup.ecu.bst.curves.windows(2).enumerate() {
        if pair[1].speed_kph <= pair[0].speed_kph {
            return Err(invalid(format!(
                "`ecu.bst.curves[{}].speed_kph` must be greater than the curve before it",
                i + 1
            )));
        }
    }
    Ok(setup)
}

/// Reads and parses a preset file.
// WIRING: use crate::setup::load::load_setup (it also resolves `.tir` paths).
pub fn load_setup(path: &Path) -> Result<Setup, FileError> {
    let label = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| FileError::Read {
        path: label.clone(),
        source,
    })?;
    parse_setup(&text, &label)
}

/// Writes a preset atomically (temp file + rename): a failed save keeps the old file.
// WIRING: use crate::setup::load::save_setup_atomic.
pub fn save_setup_atomic(path: &Path, setup: &Setup) -> Result<(), FileError> {
    let text = serde_json::to_string_pretty(setup).map_err(|e| FileError::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    write_atomic(path, text.as_bytes())
}

/// Writes `bytes` to a temp file next to `path`, syncs it, then renames it over `path`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    let fail = |message: String| FileError::Write {
        path: path.display().to_string(),
        message,
    };
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let file_name = path
        .file_name()
        .ok_or_else(|| fail("the path has no file name".into()))?;
    let mut temp_name = std::ffi::OsString::from(".");
    temp_name.push(file_name);
    temp_name.push(format!(".tmp-{}", std::process::id()));
    let temp = parent.join(temp_name);
    let result = (|| -> std::io::Result<()> {
        let mut file = std::fs::File::create(&temp)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        std::fs::rename(&temp, path)
    })();
    if let Err(e) = result {
        // The temp file is ours; the old file was never touched.
        let _ = std::fs::remove_file(&temp);
        return Err(fail(e.to_string()));
    }
    Ok(())
}

/// The embedded default setup ("MidSedan-1800", MODEL.md §2.6/§4.3 values, the 46-case plan).
// WIRING: use crate::setup::load::default_setup (the embedded presets/sedan.json).
pub fn default_setup() -> Setup {
    let ramp = |id: &str, speed_kph: f64| {
        CaseGroup::RampSteer(RampSpec {
            id: id.into(),
            speed_kph,
            rate_dps: 13.5,
            stop_ay_g: 0.55,
            max_swa_deg: 270.0,
            settle_s: 3.0,
            hold_s: 2.0,
            directions: vec![Direction::Left, Direction::Right],
        })
    };
    let amplitude = |from: &str, target_ay_g: f64| AmplitudeSpec {
        from: from.into(),
        target_ay_g,
        correct_iterations: 1,
        tolerance: 0.15,
    };
    let sweep = |id: &str, speed_kph: f64, from: &str, ay: f64| {
        CaseGroup::FrequencySweep(SweepSpec {
            id: id.into(),
            speed_kph,
            start_hz: 0.2,
            end_hz: 4.0,
            sweep_s: 90.0,
            taper_s: 2.0,
            settle_s: 3.0,
            rest_s: 5.0,
            direction: Direction::Left,
            amplitude: amplitude(from, ay),
        })
    };
    let weave = |id: &str, speed_kph: f64, from: &str, ay: f64| {
        CaseGroup::Weave(WeaveSpec {
            id: id.into(),
            speed_kph,
            freq_hz: 0.2,
            cycles: 6,
            fade_in_cycles: 1,
            settle_s: 3.0,
            direction: Direction::Left,
            amplitude: amplitude(from, ay),
        })
    };
    let swd = |id: &str, first_direction| {
        CaseGroup::SineWithDwell(SwdSpec {
            id: id.into(),
            speed_kph: 80.0,
            freq_hz: 0.7,
            dwell_s: 0.5,
            first_direction,
            series: SwdSeries::Seed,
            multipliers: vec![1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0, 6.5],
            stop_at_deg: 300.0,
            reference_from: "RS-080".into(),
            settle_s: 2.0,
            after_s: 2.0,
        })
    };
    let groups = vec![
        ramp("RS-080", 80.0),
        ramp("RS-100", 100.0),
        ramp("RS-120", 120.0),
        ramp("RS-060", 60.0),
        sweep("FS-080-ay3", 80.0, "RS-080", 0.2),
        sweep("FS-100-ay3", 100.0, "RS-100", 0.2),
        sweep("FS-120-ay3", 120.0, "RS-120", 0.2),
        sweep("FS-140-ay3", 140.0, "RS-120", 0.2),
        sweep("FS-100-ay2", 100.0, "RS-100", 0.1),
        sweep("FS-100-ay5", 100.0, "RS-100", 0.4),
        weave("OC-060-ay3", 60.0, "RS-060", 0.2),
        weave("OC-080-ay3", 80.0, "RS-080", 0.2),
        weave("OC-100-ay3", 100.0, "RS-100", 0.2),
        weave("OC-120-ay3", 120.0, "RS-120", 0.2),
        weave("OC-140-ay3", 140.0, "RS-120", 0.2),
        weave("OC-100-ay1", 100.0, "RS-100", 0.05),
        weave("OC-100-ay2", 100.0, "RS-100", 0.1),
        weave("OC-100-ay4", 100.0, "RS-100", 0.3),
        weave("OC-080-ay2", 80.0, "RS-080", 0.1),
        weave("OC-120-ay2", 120.0, "RS-120", 0.1),
        swd("SWD-L", Direction::Left),
        swd("SWD-R", Direction::Right),
    ];
    let target = |min: f64, max: f64| Target {
        min,
        max,
        weight: 1.0,
    };
    let targets: BTreeMap<String, Target> = [
        ("T1", target(0.8, 1.3)),
        ("T2", target(8.0, 14.0)),
        ("T6", target(0.15, 0.3)),
        ("T7", target(1.5, 2.6)),
        ("T9", target(1.0, 3.0)),
        ("T10", target(0.1, 0.25)),
        ("R1", target(4.0, 7.0)),
        ("R2", target(0.8, 1.3)),
        ("R3", target(0.2, 0.35)),
        ("R8", target(0.05, 0.15)),
        ("S3", target(3.0, 4.5)),
        ("E2", target(0.0, 35.0)),
        ("E3", target(0.0, 20.0)),
        ("E4", target(1.83, 3.5)),
    ]
    .into_iter()
    .map(|(id, t)| (id.to_string(), t))
    .collect();
    let bst_curve = |speed_kph: f64, a: f64, b: f64| BstCurve {
        speed_kph,
        a,
        b,
        swt_nm: Vec::new(),
        assist_nm: Vec::new(),
    };
    Setup {
        format: PRESET_FORMAT,
        name: "MidSedan-1800 (GUI fallback)".into(),
        description: "Built-in fallback until presets/sedan.json lands (MODEL.md §2.6, §4.3)."
            .into(),
        vehicle: VehicleParams {
            mass_kg: 1800.0,
            wheelbase_m: 2.872,
            cog_to_front_axle_m: 1.206,
            cog_height_m: 0.55,
            track_front_m: 1.6,
            track_rear_m: 1.6,
            yaw_inertia_kgm2: 3600.0,
            roll_inertia_kgm2: 650.0,
            unsprung_mass_front_kg: 90.0,
            unsprung_mass_rear_kg: 80.0,
            unsprung_cog_height_m: 0.33,
            roll_centre_height_front_m: 0.06,
            roll_centre_height_rear_m: 0.10,
            roll_stiffness_front_nm_per_rad: 75_000.0,
            roll_stiffness_rear_nm_per_rad: 50_000.0,
            roll_damping_front_nms_per_rad: 6_500.0,
            roll_damping_rear_nms_per_rad: 4_500.0,
            compliance_steer_front_deg_per_kn: 0.15,
            compliance_steer_rear_deg_per_kn: 0.03,
            roll_steer_front_deg_per_deg: 0.08,
            roll_steer_rear_deg_per_deg: 0.0,
            drag_area_m2: 0.65,
            air_density_kg_per_m3: 1.205,
            speed_controller: SpeedControllerParams {
                kp_n_per_mps: 2000.0,
                ki_n_per_m: 400.0,
                max_force_n: 8000.0,
            },
        },
        tyres: TyreSetup {
            front: TyreSource::Coefficients(Box::default()),
            rear: TyreSource::Coefficients(Box::default()),
            offsets: TyreOffsets::Zeroed,
        },
        steering: SteeringParams {
            torsion_bar_stiffness_nm_per_deg: 2.0,
            torsion_bar_damping_nms_per_rad: 0.05,
            rack_travel_per_rev_mm: 54.0,
            steering_arm_m: 0.135,
            rack_mass_kg: 4.0,
            pinion_inertia_kgm2: 1.0e-3,
            kingpin_inertia_kgm2: 1.2,
            motor_inertia_kgm2: 2.5e-4,
            belt_ratio: 2.7,
            ballscrew_lead_mm: 7.0,
            assist_efficiency: 1.0,
            rack_damping_ns_per_m: 800.0,
            motor_damping_nms_per_rad: 1e-4,
            caster_trail_m: 0.02,
            scrub_radius_m: 0.01,
            jacking_m_per_rad: 0.0,
            friction: LuGreParams {
                coulomb_n: 250.0,
                static_n: 300.0,
                stribeck_velocity_mps: 0.002,
                bristle_stiffness_n_per_m: 8e6,
                bristle_damping_ns_per_m: 1.6e5,
                bristle_damping_velocity_mps: 0.002,
                viscous_ns_per_m: 0.0,
            },
            column: ColumnParams::default(),
        },
        ecu: EcuParams {
            torque_sensor_filter_s: 0.0005,
            bst: BstParams {
                form: BstForm::PowerLaw,
                curves: vec![
                    bst_curve(0.0, 0.12, 0.42),
                    bst_curve(40.0, 0.16, 0.40),
                    bst_curve(80.0, 0.22, 0.37),
                    bst_curve(100.0, 0.2864, 0.3421),
                    bst_curve(140.0, 0.32, 0.33),
                ],
            },
            compensator: CompensatorParams {
                enabled: true,
                lead_time_s: 0.003,
                derivative_filter_s: 0.0008,
            },
            active_return: ActiveReturnParams {
                gain: 1.0,
                speeds_kph: vec![0.0, 10.0, 40.0, 100.0, 150.0],
                stiffness_nm_per_deg: vec![0.0, 0.02, 0.015, 0.005, 0.0],
                rate_damping_nms_per_rad: 0.0,
                fade_torque_nm: 2.0,
                max_torque_nm: 2.0,
            },
            active_damping: ActiveDampingParams {
                gain: 1.0,
                speeds_kph: vec![0.0, 50.0, 100.0, 150.0],
                damping_nms_per_rad: vec![0.02, 0.06, 0.10, 0.14],
                fade_torque_nm: 2.0,
            },
            motor: MotorParams {
                torque_limit_nm: 5.0,
                base_speed_rad_s: 250.0,
                max_speed_rad_s: 500.0,
                time_constant_s: 0.001,
                torque_constant_nm_per_a: 0.0556,
            },
        },
        options: ModelOptions::default(),
        test_plan: TestPlan { groups },
        targets,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_setup_round_trips_through_json() {
        let setup = default_setup();
        let text = serde_json::to_string(&setup).unwrap_or_default();
        let back = parse_setup(&text, "memory");
        assert!(matches!(back, Ok(ref s) if *s == setup), "{back:?}");
    }

    #[test]
    fn parse_error_names_file_and_field() {
        let mut value = serde_json::to_value(default_setup()).unwrap_or_default();
        value["ecu"]["active_damping"]["gain"] = serde_json::json!("high");
        let err = parse_setup(&value.to_string(), "bad.json").err();
        let text = err.map(|e| e.to_string()).unwrap_or_default();
        assert!(
            text.contains("bad.json") && text.contains("ecu.active_damping.gain"),
            "{text}"
        );
    }

    #[test]
    fn failed_atomic_write_keeps_the_old_content() {
        let dir = std::env::temp_dir().join(format!("epas-gui-atomic-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        assert!(std::fs::create_dir_all(dir.join("target.json")).is_ok());
        // The destination is a directory with content: the rename must fail and leave it alone.
        assert!(std::fs::write(dir.join("target.json").join("keep"), b"old").is_ok());
        assert!(write_atomic(&dir.join("target.json"), b"new").is_err());
        assert_eq!(
            std::fs::read(dir.join("target.json").join("keep")).ok(),
            Some(b"old".to_vec())
        );
        let leftovers = std::fs::read_dir(&dir).map(|r| r.count()).unwrap_or(0);
        assert_eq!(leftovers, 1, "the temp file was removed");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
