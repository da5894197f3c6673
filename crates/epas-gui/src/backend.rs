//! The GUI's only seam to the core: evaluation, studies (optimisation), sensitivity and preset
//! files. Everything the GUI needs from other modules goes through the types here.
//!
//! * preset files: `epas_core::setup::load` → [`parse_setup`], [`load_setup`],
//!   [`save_setup_atomic`], [`default_setup`];
//! * studies: `epas_optimise::study` (a single EGO study or the seed's three-step process) →
//!   [`EgoStudy`], reporting steps and iterations as [`StudyProgress`];
//! * sensitivity (seed eq. 3, Figure 12): `epas_optimise::sensitivity` → [`SweepSensitivity`];
//! * robustness over vehicle variants: `epas_optimise::robustness` → [`VariantRobustness`].
//!
//! The evaluation is the real [`epas_core::evaluation::evaluate`] ([`Backend::core`]); tests inject
//! a synthetic one through [`Backend::with_evaluate`].

use std::path::Path;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use epas_core::evaluation::{Cancel, Channels, EvalError, EvalOptions, Evaluation, Progress};
use epas_core::setup::Setup;
use epas_core::setup::load::get_param;
use epas_optimise::sensitivity::run_sensitivity_with;
use epas_optimise::space::ParamSpec;
use epas_optimise::study::{
    DEFAULT_BATCH, GlobalChoice, GuardSpec, MetricWeight, OptimisationSpec, StudyEvent,
    StudyOptions, StudySpec, ThreeStepSpec, run_study_with, weighted_cost,
};

// ---------------------------------------------------------------------------------------------
// Evaluation
// ---------------------------------------------------------------------------------------------

/// The signature of [`epas_core::evaluation::evaluate`], as a shareable value.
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
    pub robustness: Arc<dyn RobustnessRunner>,
}

impl Backend {
    /// The real core: [`epas_core::evaluation::evaluate`] plus the study and sensitivity runners.
    pub fn core() -> Self {
        Self::with_evaluate(Arc::new(epas_core::evaluation::evaluate))
    }

    /// The given evaluation, with the study and sensitivity runners built on top of it.
    pub fn with_evaluate(evaluate: EvaluateFn) -> Self {
        Self {
            study: Arc::new(EgoStudy {
                evaluate: evaluate.clone(),
            }),
            sensitivity: Arc::new(SweepSensitivity {
                evaluate: evaluate.clone(),
            }),
            robustness: Arc::new(VariantRobustness {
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
    /// Overall multiplier on the friction-compensation table [-].
    FrictionCompensationGain,
    /// Overall multiplier on the inertia-compensation table [-].
    InertiaCompensationGain,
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
            TunableParam::FrictionCompensationGain => "Friction compensation gain [-]".into(),
            TunableParam::InertiaCompensationGain => "Inertia compensation gain [-]".into(),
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
            TunableParam::FrictionCompensationGain => Some(ecu.friction_compensation.gain),
            TunableParam::InertiaCompensationGain => Some(ecu.inertia_compensation.gain),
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
            TunableParam::FrictionCompensationGain => Some(&mut ecu.friction_compensation.gain),
            TunableParam::InertiaCompensationGain => Some(&mut ecu.inertia_compensation.gain),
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
            TunableParam::FrictionCompensationGain | TunableParam::InertiaCompensationGain => {
                (0.0, 2.0)
            }
            TunableParam::ActiveDampingFadeTorque | TunableParam::ActiveReturnFadeTorque => {
                (0.2, 6.0)
            }
        }
    }

    /// The stable setup path of the parameter (see `epas_core::setup::load::set_param`).
    pub fn path(&self) -> String {
        match self {
            TunableParam::BstA { curve } => format!("ecu.bst.curves[{curve}].a"),
            TunableParam::BstB { curve } => format!("ecu.bst.curves[{curve}].b"),
            TunableParam::ActiveReturnGain => "ecu.active_return.gain".into(),
            TunableParam::ActiveDampingGain => "ecu.active_damping.gain".into(),
            TunableParam::ActiveDampingFadeTorque => "ecu.active_damping.fade_torque_nm".into(),
            TunableParam::ActiveReturnFadeTorque => "ecu.active_return.fade_torque_nm".into(),
            TunableParam::FrictionCompensationGain => "ecu.friction_compensation.gain".into(),
            TunableParam::InertiaCompensationGain => "ecu.inertia_compensation.gain".into(),
        }
    }

    /// The parameter at a stable setup path, if it is one of these.
    pub fn from_path(path: &str) -> Option<Self> {
        const SCALARS: [TunableParam; 6] = [
            TunableParam::ActiveReturnGain,
            TunableParam::ActiveDampingGain,
            TunableParam::ActiveDampingFadeTorque,
            TunableParam::ActiveReturnFadeTorque,
            TunableParam::FrictionCompensationGain,
            TunableParam::InertiaCompensationGain,
        ];
        if let Some(p) = SCALARS.into_iter().find(|p| p.path() == path) {
            return Some(p);
        }
        let rest = path.strip_prefix("ecu.bst.curves[")?;
        let (index, field) = rest.split_once("].")?;
        // Not a BST curve path (no index): the caller shows the generic label instead.
        let curve = index.parse().ok()?;
        match field {
            "a" => Some(TunableParam::BstA { curve }),
            "b" => Some(TunableParam::BstB { curve }),
            _ => None,
        }
    }

    /// The sweep range of the sensitivity table: the study box (the paper swept each ECU
    /// function from 0, or its minimum, to its maximum allowed value).
    pub fn sensitivity_range(&self) -> (f64, f64) {
        self.default_study_box()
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

/// Which study "Optimise" runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum StudyKind {
    /// One EGO optimisation of the ticked parameters on the ticked metrics.
    #[default]
    Single,
    /// The seed's three-step process ([`ThreeStepSpec::paper`]): single metric T9, T10, T1 over
    /// A and B of V5, the eq. 7 weights, the weighted multi-metric step, then the global step
    /// over the ECU gains it chooses by their effect on the metrics still outside.
    ThreeStep,
}

/// What the Optimisation view asks for: parameters with boxes, the metrics in the cost, the
/// evaluation budget (the GUI's request; the core's study file is [`StudySpec`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyRequest {
    /// Single study or the seed's three-step process (which has its own parameters, metrics and
    /// budgets; the fields below are then not used).
    #[serde(default)]
    pub kind: StudyKind,
    pub params: Vec<ParamBox>,
    /// Metric ids in the cost (seed eq. 4, with the setup's targets and weights). Empty: all
    /// metrics that have targets (the evaluation's own cost).
    pub metric_ids: Vec<String>,
    /// Number of evaluations, initial design included.
    pub budget: usize,
}

/// The three-step process the GUI runs: the seed's, as the core defines it.
pub fn three_step_spec() -> ThreeStepSpec {
    ThreeStepSpec::paper()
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
    /// Index of the step it belongs to (0 when the study has one step).
    pub step: usize,
    /// 1-based iteration number within its step.
    pub iteration: usize,
    /// Parameter values, in the order of the step's parameters.
    pub x: Vec<f64>,
    /// The cost, or None when the evaluation failed or a metric in the cost was refused.
    pub cost: Option<f64>,
    /// Best cost of the step so far (infinite until a feasible point was found).
    pub best: f64,
    /// The surrogate mean over the box of a 2-D step, when the runner has one.
    pub surrogate: Option<Grid2d>,
}

/// A step of a study as it starts: a single study has one, the three-step process five.
#[derive(Debug, Clone, PartialEq)]
pub struct StepInfo {
    /// 0-based position of the step in the study.
    pub index: usize,
    /// The core's step name ("single T9", "single T10", "single T1", "multi", "global"; the
    /// study's name for a single study).
    pub name: String,
    /// Parameter labels with units, in the order of [`IterationEvent::x`].
    pub params: Vec<String>,
    /// The parameters' boxes (min, max), same order; empty when the runner does not know them.
    pub bounds: Vec<(f64, f64)>,
    /// Evaluations of the step, initial design included.
    pub budget: usize,
}

/// What a study reports while it runs, in order: each step starts, iterates and finishes.
#[derive(Debug, Clone, PartialEq)]
pub enum StudyProgress {
    StepStarted(StepInfo),
    Iteration(IterationEvent),
    StepFinished {
        step: usize,
        best_x: Vec<f64>,
        /// None when no point of the step had a cost.
        best_cost: Option<f64>,
    },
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
    /// Best point of the last step (None when no evaluation of it succeeded).
    pub best_x: Option<Vec<f64>>,
    pub best_cost: Option<f64>,
    /// Every parameter the study tuned, as (setup path, value) of the tuned setup: what
    /// "Apply best" writes. Empty when no step found a point.
    pub tuned: Vec<(String, f64)>,
    pub iterations: usize,
    pub reason: StopReason,
    /// How the three-step process chose its global step's parameters (the GUI's steps
    /// table shows it).
    pub global_choice: Option<GlobalChoice>,
}

/// Runs a study. Implementations report every step and iteration through `on_progress` and
/// check `cancel` between evaluations (and pass it to the evaluation).
pub trait StudyRunner: Send + Sync {
    fn run(
        &self,
        setup: &Setup,
        spec: &StudyRequest,
        cancel: &Cancel,
        on_progress: &dyn Fn(StudyProgress),
    ) -> Result<StudyOutcome, String>;
}

/// Seed eq. 4 over `metric_ids` with the setup's targets and weights; every metric with a
/// positive weight when the list is empty. None when a metric in the cost was refused.
pub fn study_cost(evaluation: &Evaluation, metric_ids: &[String], setup: &Setup) -> Option<f64> {
    weighted_cost(evaluation, setup, &study_metrics(metric_ids, setup)).ok()
}

/// The study's metrics with their target weights (weight 1 when the target has 0).
fn study_metrics(metric_ids: &[String], setup: &Setup) -> Vec<MetricWeight> {
    if metric_ids.is_empty() {
        return setup
            .targets
            .iter()
            .filter(|(_, t)| t.weight > 0.0)
            .map(|(id, t)| MetricWeight {
                id: id.clone(),
                weight: t.weight,
            })
            .collect();
    }
    metric_ids
        .iter()
        .map(|id| MetricWeight {
            id: id.clone(),
            weight: setup
                .targets
                .get(id)
                .map_or(1.0, |t| if t.weight > 0.0 { t.weight } else { 1.0 }),
        })
        .collect()
}

/// Runs `work` on a scoped thread and hands each message it sends to `on_message` on this
/// thread, so the GUI's callbacks need not be `Sync`. A panic in `work` becomes an error.
fn relay_on_this_thread<M: Send, R: Send>(
    work: impl FnOnce(&(dyn Fn(M) + Sync)) -> R + Send,
    on_message: impl Fn(M),
) -> Result<R, String> {
    let (tx, rx) = std::sync::mpsc::channel::<M>();
    let tx = std::sync::Mutex::new(tx);
    let send = move |m: M| {
        // A poisoned lock or a gone receiver means the UI side ended: nobody to tell.
        if let Ok(tx) = tx.lock() {
            let _ = tx.send(m);
        }
    };
    std::thread::scope(|scope| {
        let worker = scope.spawn(move || work(&send));
        loop {
            match rx.recv_timeout(std::time::Duration::from_millis(20)) {
                Ok(m) => on_message(m),
                Err(std::sync::mpsc::RecvTimeoutError::Timeout) if !worker.is_finished() => {}
                Err(_) => break,
            }
        }
        while let Ok(m) = rx.try_recv() {
            on_message(m);
        }
        worker
            .join()
            .map_err(|_| "the background thread panicked".to_string())
    })
}

/// The GUI's label of a core parameter: the [`TunableParam`] label with units when the path
/// is one, else the parameter's own name.
fn param_label(p: &ParamSpec, setup: &Setup) -> String {
    TunableParam::from_path(&p.path)
        .map_or_else(|| p.display_name().to_string(), |t| t.label(setup))
}

/// Name of the single study's step.
pub const SINGLE_STUDY_STEP: &str = "study";

/// Parameters and budget of a step, by the core's step name.
type StepLookup = Box<dyn Fn(&str) -> (Vec<ParamSpec>, usize)>;

/// Turns the core's study events into [`StudyProgress`], numbering the steps.
struct ProgressMapper<'a> {
    setup: &'a Setup,
    /// Parameters and budget of a step, by the core's step name.
    step_params: &'a dyn Fn(&str) -> (Vec<ParamSpec>, usize),
    /// The steps announced so far, by the core's name, in order: their indices. Steps that run
    /// side by side (the three-step process's single-metric steps on a pool of 2 or more)
    /// interleave their iterations, so each event is placed by the step it names.
    steps: std::cell::RefCell<Vec<String>>,
}

impl ProgressMapper<'_> {
    /// The index of the step named `step`; the latest one for a name never announced.
    fn index_of(&self, step: &str) -> usize {
        let steps = self.steps.borrow();
        steps
            .iter()
            .position(|s| s == step)
            .unwrap_or_else(|| steps.len().saturating_sub(1))
    }

    fn map(&self, event: StudyEvent) -> StudyProgress {
        match event {
            StudyEvent::StepStarted { step, params } => {
                let index = {
                    let mut steps = self.steps.borrow_mut();
                    steps.push(step.clone());
                    steps.len() - 1
                };
                let (specs, budget) = (self.step_params)(&step);
                // A step whose parameters the core chose (the three-step process's global
                // step picks among candidates) is matched to its candidates by name.
                let specs: Vec<ParamSpec> = if specs.len() == params.len() {
                    specs
                } else {
                    params
                        .iter()
                        .filter_map(|name| specs.iter().find(|p| p.display_name() == name))
                        .cloned()
                        .collect()
                };
                // The core's names are the fallback when the step is not one we know.
                let (labels, bounds) = if specs.len() == params.len() {
                    (
                        specs.iter().map(|p| param_label(p, self.setup)).collect(),
                        specs.iter().map(|p| (p.min, p.max)).collect(),
                    )
                } else {
                    (params, Vec::new())
                };
                StudyProgress::StepStarted(StepInfo {
                    index,
                    name: step,
                    params: labels,
                    bounds,
                    budget,
                })
            }
            StudyEvent::Iteration { record, surrogate } => {
                StudyProgress::Iteration(IterationEvent {
                    step: self.index_of(&record.step),
                    iteration: record.iteration + 1,
                    x: record.x,
                    cost: record.cost,
                    best: record.best_cost.unwrap_or(f64::INFINITY),
                    surrogate: surrogate.map(|g| Grid2d {
                        x_range: g.x_range,
                        y_range: g.y_range,
                        cols: g.n,
                        rows: g.n,
                        values: g.mean,
                    }),
                })
            }
            StudyEvent::StepFinished {
                step,
                best_x,
                best_cost,
            } => StudyProgress::StepFinished {
                step: self.index_of(&step),
                best_x,
                best_cost,
            },
        }
    }
}

/// Studies on the EGO optimiser of [`epas_optimise::study`], over the backend's evaluation.
pub struct EgoStudy {
    pub evaluate: EvaluateFn,
}

impl StudyRunner for EgoStudy {
    fn run(
        &self,
        setup: &Setup,
        spec: &StudyRequest,
        cancel: &Cancel,
        on_progress: &dyn Fn(StudyProgress),
    ) -> Result<StudyOutcome, String> {
        let (core_spec, step_params): (StudySpec, StepLookup) = match spec.kind {
            StudyKind::Single => {
                let params: Vec<ParamSpec> = spec
                    .params
                    .iter()
                    .map(|b| {
                        ParamSpec::new(&b.param.path(), &b.param.label(setup), b.min, b.max, None)
                    })
                    .collect();
                let budget = spec.budget;
                let step_specs = params.clone();
                (
                    StudySpec::Optimisation(OptimisationSpec {
                        name: SINGLE_STUDY_STEP.into(),
                        params,
                        metrics: study_metrics(&spec.metric_ids, setup),
                        budget,
                        options: StudyOptions {
                            seed: 1,
                            guard: GuardSpec::default(),
                            robust: None,
                            batch: DEFAULT_BATCH,
                        },
                    }),
                    Box::new(move |_: &str| (step_specs.clone(), budget)),
                )
            }
            StudyKind::ThreeStep => {
                let three = three_step_spec();
                let lookup = three.clone();
                (
                    StudySpec::ThreeStep(three),
                    Box::new(move |name: &str| match name {
                        "multi" => (lookup.bst.clone(), lookup.budget_multi),
                        "global" if lookup.next.is_empty() => {
                            (lookup.next_candidates.clone(), lookup.budget_global)
                        }
                        "global" => (lookup.next.clone(), lookup.budget_global),
                        _ => (lookup.bst.clone(), lookup.budget_single),
                    }),
                )
            }
        };
        // A study keeps each evaluation's metrics and cost, no trace.
        let options = EvalOptions {
            cancel: cancel.clone(),
            channels: Channels::Required,
            ..EvalOptions::default()
        };
        let mapper = ProgressMapper {
            setup,
            step_params: &*step_params,
            steps: std::cell::RefCell::new(Vec::new()),
        };
        let result = relay_on_this_thread(
            |send| run_study_with(&*self.evaluate, setup, &core_spec, &options, send),
            |event| on_progress(mapper.map(event)),
        )?;
        let result = result.map_err(|e| e.to_string())?;
        let step = result.steps.last();
        // Every tuned parameter, read back from the tuned setup (a step without a feasible
        // point left its parameters at the start).
        let mut tuned: Vec<(String, f64)> = Vec::new();
        for s in result.steps.iter().filter(|s| s.best_cost.is_some()) {
            for p in &s.params {
                if !tuned.iter().any(|(path, _)| *path == p.path)
                    && let Ok(v) = get_param(&result.tuned, &p.path)
                {
                    tuned.push((p.path.clone(), v));
                }
            }
        }
        Ok(StudyOutcome {
            best_x: step.and_then(|s| s.best_cost.map(|_| s.best_x.clone())),
            best_cost: step.and_then(|s| s.best_cost),
            tuned,
            iterations: result.history.len(),
            reason: if result.stopped {
                StopReason::StoppedByUser
            } else {
                StopReason::BudgetReached
            },
            global_choice: result.global_choice,
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Sensitivity (seed eq. 3, Figure 12)
// ---------------------------------------------------------------------------------------------

/// Which parameters the Sensitivity view sweeps (seed eq. 3) and in how many points (the GUI's
/// request; the core's is [`epas_optimise::sensitivity::SensitivitySpec`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SensitivityRequest {
    pub params: Vec<TunableParam>,
    /// Points per parameter over its allowed range, both ends included (≥ 2).
    pub steps: usize,
}

/// What the Sensitivity view shows: one row per metric, one column per parameter, the "% change"
/// of the paper's Figure 12, (max/min − 1)·100 over the parameter's range.
#[derive(Debug, Clone, PartialEq)]
pub struct SensitivityView {
    pub param_labels: Vec<String>,
    /// (id, name, unit) per row.
    pub metrics: Vec<(String, String, String)>,
    /// `values[row][col]` in %; None when refused somewhere in the sweep or the sign changes.
    pub values: Vec<Vec<Option<f64>>>,
}

/// Runs a sensitivity study; `progress(done, total)` after every evaluation.
pub trait SensitivityRunner: Send + Sync {
    fn run(
        &self,
        setup: &Setup,
        spec: &SensitivityRequest,
        cancel: &Cancel,
        progress: &dyn Fn(usize, usize),
    ) -> Result<SensitivityView, String>;
}

/// The one-at-a-time sweep of [`epas_optimise::sensitivity`] over the backend's evaluation.
pub struct SweepSensitivity {
    pub evaluate: EvaluateFn,
}

impl SensitivityRunner for SweepSensitivity {
    fn run(
        &self,
        setup: &Setup,
        spec: &SensitivityRequest,
        cancel: &Cancel,
        progress: &dyn Fn(usize, usize),
    ) -> Result<SensitivityView, String> {
        let sweep = epas_optimise::sensitivity::SensitivitySpec {
            params: spec
                .params
                .iter()
                .map(|p| {
                    let (lo, hi) = p.sensitivity_range();
                    ParamSpec::new(&p.path(), &p.label(setup), lo, hi, None)
                })
                .collect(),
            steps: spec.steps,
        };
        // A study keeps each evaluation's metrics and cost, no trace.
        let options = EvalOptions {
            cancel: cancel.clone(),
            channels: Channels::Required,
            ..EvalOptions::default()
        };
        let table = relay_on_this_thread(
            |send| {
                run_sensitivity_with(&*self.evaluate, setup, &sweep, &options, &|done, total| {
                    send((done, total))
                })
            },
            |(done, total)| progress(done, total),
        )?
        .map_err(|e| e.to_string())?;
        let metrics: Vec<(String, String, String)> = epas_core::metrics::catalogue::CATALOGUE
            .iter()
            .map(|d| (d.id.to_string(), d.name.to_string(), d.unit.to_string()))
            .collect();
        let values = (0..metrics.len())
            .map(|row| {
                table
                    .rows
                    .iter()
                    .map(|r| r.cells.get(row).and_then(|c| c.change_pct))
                    .collect()
            })
            .collect();
        Ok(SensitivityView {
            param_labels: spec.params.iter().map(|p| p.label(setup)).collect(),
            metrics,
            values,
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Robustness over vehicle variants
// ---------------------------------------------------------------------------------------------

/// What the metric bars draw of a robustness run: the p5–p95 of each metric that had values.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustnessSpread {
    pub samples: usize,
    pub p5_p95: std::collections::BTreeMap<String, (f64, f64)>,
}

/// Runs `samples` variants of the production scatter; `progress(done, total)` per variant.
pub trait RobustnessRunner: Send + Sync {
    fn run(
        &self,
        setup: &Setup,
        samples: usize,
        cancel: &Cancel,
        progress: &dyn Fn(usize, usize),
    ) -> Result<RobustnessSpread, String>;
}

/// [`epas_optimise::robustness`] over the production scatter (presets/variants.json) with
/// the backend's evaluation, as many variants in flight as the background pool has threads.
pub struct VariantRobustness {
    pub evaluate: EvaluateFn,
}

impl RobustnessRunner for VariantRobustness {
    fn run(
        &self,
        setup: &Setup,
        samples: usize,
        cancel: &Cancel,
        progress: &dyn Fn(usize, usize),
    ) -> Result<RobustnessSpread, String> {
        use epas_optimise::robustness::{RobustnessSpec, run_robustness};
        let mut spec = RobustnessSpec::production().map_err(|e| e.to_string())?;
        spec.samples = samples;
        // A study keeps each evaluation's metrics and cost, no trace.
        let options = EvalOptions {
            cancel: cancel.clone(),
            channels: Channels::Required,
            ..EvalOptions::default()
        };
        let workers = rayon::current_num_threads();
        let report = relay_on_this_thread(
            |send| {
                run_robustness(
                    setup,
                    &spec,
                    &*self.evaluate,
                    &options,
                    workers,
                    &mut |done, total| send((done, total)),
                )
            },
            |(done, total)| progress(done, total),
        )?
        .map_err(|e| e.to_string())?;
        let p5_p95 = report
            .metrics
            .iter()
            .filter_map(|m| Some((m.id.clone(), (m.spread.p5?, m.spread.p95?))))
            .collect();
        Ok(RobustnessSpread {
            samples: report.samples,
            p5_p95,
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
    /// Loading, validating or saving a preset.
    #[error("{0}")]
    Setup(#[from] epas_core::setup::load::SetupError),
}

/// Parses and validates a preset (field paths in errors). `origin` names the file in errors.
pub fn parse_setup(text: &str, origin: &str) -> Result<Setup, FileError> {
    Ok(epas_core::setup::load::parse_setup(text, origin)?)
}

/// Reads, parses and validates a preset file.
pub fn load_setup(path: &Path) -> Result<Setup, FileError> {
    Ok(epas_core::setup::load::load_setup(path)?)
}

/// Writes a preset atomically (temp file + rename): a failed save keeps the old file. The
/// arguments in the core's order ([`epas_core::setup::load::save_setup_atomic`]): the setup, then where.
pub fn save_setup_atomic(setup: &Setup, path: &Path) -> Result<(), FileError> {
    Ok(epas_core::setup::load::save_setup_atomic(setup, path)?)
}

/// Writes `bytes` atomically ([`epas_core::setup::atomic`]): a failed write keeps the old file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    epas_core::setup::atomic::write_atomic(path, bytes).map_err(|e| FileError::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// The embedded default setup (presets/sedan.json, validated by a unit test of the loader).
pub fn default_setup() -> Result<Setup, FileError> {
    Ok(epas_core::setup::load::default_setup()?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_setup_round_trips_through_json() {
        let setup = default_setup().expect("embedded preset");
        let text = serde_json::to_string(&setup).unwrap_or_default();
        let back = parse_setup(&text, "memory");
        assert!(matches!(back, Ok(ref s) if *s == setup), "{back:?}");
    }

    #[test]
    fn parse_error_names_file_and_field() {
        let mut value =
            serde_json::to_value(default_setup().expect("embedded preset")).unwrap_or_default();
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
