//! [`TunerApp`]: all GUI state and the per-frame `ui` that draws it. The frame only draws and
//! routes edits: every change of the working setup becomes an undo step, a background
//! re-evaluation and (debounced) an autosave. Long work (evaluations, studies, sensitivity,
//! file dialogs) runs on other threads and is picked up here when it arrives.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use epas_core::evaluation::Evaluation;
use epas_core::setup::load::Problem;
use epas_core::setup::{Setup, TestPlan, validation_problems};

use super::backend::{Backend, load_setup, save_setup_atomic};
use super::files::{DialogPurpose, FileDialogs, export_evaluation_json, export_traces_csv};
use super::measurement::{JobAnswer, LoadedMeasurement, MeasurementJobs, ShownCorrelation};
use super::messages::{Messages, messages_panel_ui, toasts_ui};
use super::optimise_view::{OptimiseState, optimise_view_ui};
use super::panels::correlation::{CorrelationView, correlation_ui};
use super::panels::metric_bars::{ShownMetric, format_value, metric_bars_ui};
use super::panels::params::{
    BstPlotCache, active_damping_ui, active_return_ui, bst_editor_ui, compensator_ui,
    friction_compensation_ui, inertia_compensation_ui, steering_ui, vehicle_ui,
};
use super::panels::plots::{frequency_response_ui, hysteresis_plot_ui, ramp_plots_ui, swd_plot_ui};
use super::panels::robustness::{RobustnessAction, RobustnessState, robustness_controls_ui};
use super::panels::sensitivity::{SensitivityState, sensitivity_view_ui};
use super::persist::{AppPaths, Autosave, MainView, PersistedState};
use super::plot_data::{PlotData, PreparedEvaluation};
use super::undo::UndoStack;
use super::worker::{EvalWorker, JobPlan, Pass, WorkerEvent};

mod calibration;
mod window;

/// The metric whose value is shown in the header (the paper's "friction feel").
pub const FRICTION_FEEL_ID: &str = "T1";
/// Prefix of the header label with the friction-feel value (tests read it).
pub const FRICTION_FEEL_LABEL: &str = "Friction feel (T1):";

/// The working setup is autosaved this long after the last edit.
const AUTOSAVE_DELAY: Duration = Duration::from_millis(1500);
/// An undo step stays open (coalescing) this long after the last change.
const UNDO_COALESCE: Duration = Duration::from_millis(500);

/// How the app is wired: file locations, the backend, and whether native dialogs may open.
#[derive(Clone)]
pub struct AppOptions {
    pub paths: AppPaths,
    pub backend: Backend,
    /// False in tests: dialog requests are recorded, never opened.
    pub native_dialogs: bool,
}

impl AppOptions {
    /// The real core, XDG paths, native dialogs.
    pub fn desktop() -> Self {
        Self {
            paths: AppPaths::from_env(),
            backend: Backend::core(),
            native_dialogs: true,
        }
    }
}

/// The baseline every plot and bar compares against.
struct Baseline {
    setup: Setup,
    /// Where it came from, for the header ("loaded preset", "pinned", a file name).
    label: String,
    result: Option<PreparedEvaluation>,
}

/// Progress of the current setup's evaluation.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EvalStatus {
    pub pass: Option<Pass>,
    pub done: usize,
    pub total: usize,
    pub last_case: String,
    /// Error of the latest run, if it failed.
    pub error: Option<String>,
    /// Wall time of the last full evaluation.
    pub last_wall_ms: Option<f64>,
}

/// The open measured run and its correlation with the latest evaluation of its case.
struct OpenMeasurement {
    loaded: Arc<LoadedMeasurement>,
    correlation: Option<ShownCorrelation>,
    /// Why there is no up-to-date correlation (the case failed, or matches no plan case).
    problem: Option<String>,
    /// The plan a re-match was asked for: not asked again while that plan is evaluated.
    rematch_for: Option<TestPlan>,
    /// The setup whose comparison is running on the helper thread.
    comparing_for: Option<Arc<Setup>>,
}

impl OpenMeasurement {
    fn new(loaded: LoadedMeasurement) -> Self {
        Self {
            loaded: Arc::new(loaded),
            correlation: None,
            problem: None,
            rematch_for: None,
            comparing_for: None,
        }
    }
}

/// The same setup: the same shared value, or equal.
fn same_setup(a: &Arc<Setup>, b: &Arc<Setup>) -> bool {
    Arc::ptr_eq(a, b) || a == b
}

/// What the quit prompt is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
enum QuitState {
    #[default]
    Idle,
    Prompting,
    /// Waiting for a "Save as" dialog before quitting.
    SavingThenQuit,
    /// The user confirmed: the shell may close the window.
    Confirmed,
}

/// The whole GUI.
pub struct TunerApp {
    setup: Setup,
    /// The setup as last loaded or saved (unsaved changes = difference from this).
    saved_setup: Setup,
    preset_path: Option<PathBuf>,
    baseline: Baseline,
    undo: UndoStack,
    last_change: Option<Instant>,
    worker: EvalWorker,
    baseline_worker: EvalWorker,
    status: EvalStatus,
    metrics: Vec<ShownMetric>,
    plots: PlotData,
    /// The latest full evaluation (exports use it).
    full_result: Option<PreparedEvaluation>,
    /// The latest pass of the working setup's evaluation, quick or full (the correlation reads
    /// its case traces; a quick pass holds only its few cases).
    latest_pass: Option<PreparedEvaluation>,
    /// File → Open measurement…: the run, once read and matched.
    measurement: Option<OpenMeasurement>,
    measurement_jobs: MeasurementJobs,
    /// A measurement asked for before the first frame (`gui --measured FILE`).
    pending_measurement: Option<PathBuf>,
    /// Number of evaluations submitted for the working setup (tests watch it).
    evaluations_started: u64,
    /// What is wrong with the working setup after an edit; empty when it is valid. While
    /// non-empty the setup is not evaluated and the results shown are the last valid setup's.
    invalid: Vec<Problem>,
    optimise: OptimiseState,
    sensitivity: SensitivityState,
    robustness: RobustnessState,
    files: FileDialogs,
    messages: Messages,
    state: PersistedState,
    paths: AppPaths,
    backend: Backend,
    autosave_due: Option<Instant>,
    restore_offer: Option<Autosave>,
    quit: QuitState,
    started: bool,
    /// The UI context, once the first frame ran (workers wake the UI through it).
    repaint_ctx: Option<egui::Context>,
    /// Set when undo/redo/open replaced the setup this frame: not a new edit step.
    setup_replaced: bool,
    /// The BST plot's lines, rebuilt only when the curves change.
    bst_plot: BstPlotCache,
}

impl TunerApp {
    /// The desktop app: real core, XDG paths, native dialogs.
    pub fn new(setup: Setup, preset_path: Option<PathBuf>) -> Self {
        Self::with_options(setup, preset_path, AppOptions::desktop())
    }

    /// The real core with state files in `paths` and no native dialogs (for tests).
    pub fn new_with_paths(setup: Setup, paths: AppPaths) -> Self {
        Self::with_options(
            setup,
            None,
            AppOptions {
                paths,
                backend: Backend::core(),
                native_dialogs: false,
            },
        )
    }

    /// Fully configured.
    pub fn with_options(setup: Setup, preset_path: Option<PathBuf>, options: AppOptions) -> Self {
        let mut messages = Messages::default();
        let (mut state, state_error) = PersistedState::load(&options.paths.state_file);
        if let Some(e) = state_error {
            messages.error(e);
        }
        if let Some(p) = &preset_path {
            state.add_recent(p);
            state.last_preset = Some(p.clone());
        }
        let restore_offer = match Autosave::load(&options.paths.autosave_file) {
            Ok(Some(autosave)) if autosave.setup != setup => Some(autosave),
            Ok(_) => None,
            Err(e) => {
                messages.error(e);
                None
            }
        };
        let mut optimise = OptimiseState::default();
        if let Some(spec) = &state.study {
            optimise.load_spec(spec);
        }
        let baseline_label = preset_path.as_deref().map_or_else(
            || "loaded preset".to_string(),
            |p| format!("loaded preset {}", file_name(p)),
        );
        Self {
            worker: EvalWorker::new("eval", options.backend.evaluate.clone()),
            baseline_worker: EvalWorker::new("baseline", options.backend.evaluate.clone()),
            baseline: Baseline {
                setup: setup.clone(),
                label: baseline_label,
                result: None,
            },
            saved_setup: setup.clone(),
            setup,
            preset_path,
            undo: UndoStack::default(),
            last_change: None,
            status: EvalStatus::default(),
            metrics: Vec::new(),
            plots: PlotData::default(),
            full_result: None,
            latest_pass: None,
            measurement: None,
            measurement_jobs: MeasurementJobs::default(),
            pending_measurement: None,
            evaluations_started: 0,
            invalid: Vec::new(),
            optimise,
            sensitivity: SensitivityState::default(),
            robustness: RobustnessState::default(),
            files: FileDialogs::new(options.native_dialogs),
            messages,
            state,
            paths: options.paths,
            backend: options.backend,
            autosave_due: None,
            restore_offer,
            quit: QuitState::Idle,
            started: false,
            repaint_ctx: None,
            setup_replaced: false,
            bst_plot: BstPlotCache::default(),
        }
    }

    // ----- read access (for the eframe shell and tests) ---------------------------------------

    /// The working setup.
    pub fn setup(&self) -> &Setup {
        &self.setup
    }

    /// Mutable working setup; changes are picked up like UI edits at the end of the next frame.
    pub fn setup_mut(&mut self) -> &mut Setup {
        &mut self.setup
    }

    /// True when the working setup differs from the last loaded or saved preset.
    pub fn has_unsaved_changes(&self) -> bool {
        self.setup != self.saved_setup
    }

    /// Progress and errors of the current evaluation.
    pub fn status(&self) -> &EvalStatus {
        &self.status
    }

    /// True while the working setup is being evaluated.
    pub fn is_evaluating(&self) -> bool {
        self.worker.is_running()
    }

    /// How many evaluations of the working setup were started.
    pub fn evaluations_started(&self) -> u64 {
        self.evaluations_started
    }

    /// The metrics as shown.
    /// The problems of the working setup's last edit (empty when it is valid).
    pub fn invalid_edit(&self) -> &[Problem] {
        &self.invalid
    }

    pub fn shown_metrics(&self) -> &[ShownMetric] {
        &self.metrics
    }

    /// The setup the shown full evaluation belongs to (None until one finished).
    pub fn evaluated_setup(&self) -> Option<&Setup> {
        self.full_result.as_ref().map(|r| r.setup.as_ref())
    }

    /// The plot data as shown.
    pub fn plot_data(&self) -> &PlotData {
        &self.plots
    }

    /// The friction-feel value as shown in the header (None until evaluated).
    pub fn friction_feel(&self) -> Option<f64> {
        self.metrics
            .iter()
            .find(|m| m.result.id == FRICTION_FEEL_ID)
            .and_then(|m| m.result.value)
    }

    /// The open measured run, once read and matched to a plan case.
    pub fn measurement(&self) -> Option<&LoadedMeasurement> {
        self.measurement.as_ref().map(|m| m.loaded.as_ref())
    }

    /// The open measurement's correlation with the latest evaluation of its case.
    pub fn correlation(&self) -> Option<&ShownCorrelation> {
        self.measurement
            .as_ref()
            .and_then(|m| m.correlation.as_ref())
    }

    /// True while a measured file is being read and matched.
    pub fn is_loading_measurement(&self) -> bool {
        self.measurement_jobs.is_loading() || self.pending_measurement.is_some()
    }

    /// True while the open measurement is being compared with a new evaluation.
    pub fn is_correlating(&self) -> bool {
        self.measurement_jobs.is_comparing()
    }

    /// The message log.
    pub fn messages(&self) -> &Messages {
        &self.messages
    }

    /// The optimisation view's state.
    pub fn optimise(&self) -> &OptimiseState {
        &self.optimise
    }

    /// Mutable optimisation state (tests set the budget).
    pub fn optimise_mut(&mut self) -> &mut OptimiseState {
        &mut self.optimise
    }

    /// The sensitivity view's state.
    pub fn sensitivity(&self) -> &SensitivityState {
        &self.sensitivity
    }

    /// The robustness run's state (variants, progress, the last spread).
    pub fn robustness(&self) -> &RobustnessState {
        &self.robustness
    }

    /// Starts a robustness run over `samples` variants of the working setup, as the "Run
    /// robustness" button does.
    pub fn start_robustness(&mut self, samples: usize, ctx: &egui::Context) -> Result<(), String> {
        self.robustness.samples = samples;
        self.robustness
            .start(&self.setup, self.backend.robustness.clone(), ctx)
    }

    /// The persisted app state.
    pub fn persisted(&self) -> &PersistedState {
        &self.state
    }

    /// Mutable persisted state (layout choices, recent files).
    pub fn persisted_mut(&mut self) -> &mut PersistedState {
        &mut self.state
    }

    /// Dialog requests recorded while native dialogs are disabled.
    pub fn requested_dialogs(&self) -> &[DialogPurpose] {
        &self.files.requested
    }

    /// True when an autosave that differs from the loaded setup is offered for restoring.
    pub fn restore_offered(&self) -> bool {
        self.restore_offer.is_some()
    }

    /// True once the user confirmed quitting (the shell then closes the window).
    pub fn quit_confirmed(&self) -> bool {
        self.quit == QuitState::Confirmed
    }

    // ----- actions ---------------------------------------------------------------------------

    /// Loads a preset; on failure shows the error and keeps the current setup. The setup
    /// being replaced stays reachable with Undo.
    pub fn open_preset(&mut self, path: &Path) {
        match load_setup(path) {
            Ok(setup) => {
                self.undo.close_step();
                self.undo.record_change(&self.setup);
                self.undo.close_step();
                self.saved_setup = setup.clone();
                self.setup = setup;
                self.preset_path = Some(path.to_path_buf());
                self.setup_replaced = true;
                self.state.add_recent(path);
                self.state.last_preset = Some(path.to_path_buf());
                self.baseline = Baseline {
                    setup: self.setup.clone(),
                    label: format!("loaded preset {}", file_name(path)),
                    result: None,
                };
                self.messages.info(format!(
                    "Opened {}. Undo returns to the previous setup.",
                    path.display()
                ));
                self.save_state();
                self.submit_evaluation(None);
            }
            Err(e) => {
                self.messages
                    .error(format!("Could not load the preset: {e}"));
            }
        }
    }

    /// Opens a measured run (CSV, or MDF4 by its extension `.mf4`/`.mdf`), read and matched to
    /// a plan case on a helper thread. When it arrives it replaces the open one and is compared
    /// with the latest evaluation of its case; an error (unreadable file, missing channel, no
    /// matching case) goes to the messages and the open measurement stays.
    pub fn open_measurement(&mut self, path: &Path) {
        if !self.started {
            // Before the first frame there is no context to wake the UI with.
            self.pending_measurement = Some(path.to_path_buf());
            return;
        }
        self.measurement_jobs
            .open(path, self.setup.test_plan.clone(), self.repaint_ctx.clone());
    }

    /// Closes the measured run (and forgets one still being read).
    pub fn close_measurement(&mut self) {
        self.measurement_jobs.cancel_load();
        self.measurement_jobs.cancel_compare();
        self.pending_measurement = None;
        if let Some(open) = self.measurement.take() {
            self.messages
                .info(format!("Closed the measurement {}.", open.loaded.label));
        }
    }

    /// Saves the working setup to `path` atomically; a failure keeps the old file.
    pub fn save_preset_to(&mut self, path: &Path) -> bool {
        match save_setup_atomic(&self.setup, path) {
            Ok(()) => {
                self.saved_setup = self.setup.clone();
                self.preset_path = Some(path.to_path_buf());
                self.state.add_recent(path);
                self.state.last_preset = Some(path.to_path_buf());
                self.autosave_due = None;
                if let Err(e) = Autosave::remove(&self.paths.autosave_file) {
                    self.messages.error(e);
                }
                self.messages.info(format!("Saved {}.", path.display()));
                self.save_state();
                true
            }
            Err(e) => {
                self.messages
                    .error(format!("Could not save the preset: {e}"));
                false
            }
        }
    }

    /// Pins the working setup as the baseline.
    pub fn pin_baseline(&mut self) {
        self.baseline.setup = self.setup.clone();
        self.baseline.label = "pinned setup".into();
        self.refresh_baseline_result(None);
    }

    /// Makes the loaded (or last saved) preset the baseline again.
    pub fn reset_baseline(&mut self) {
        self.baseline.setup = self.saved_setup.clone();
        self.baseline.label = self.preset_path.as_deref().map_or_else(
            || "loaded preset".to_string(),
            |p| format!("loaded preset {}", file_name(p)),
        );
        self.refresh_baseline_result(None);
    }

    /// Undoes the last edit step.
    pub fn undo(&mut self) {
        if let Some(previous) = self.undo.undo(&self.setup) {
            self.setup = previous;
            self.after_history_move();
        }
    }

    /// Redoes the last undone step.
    pub fn redo(&mut self) {
        if let Some(next) = self.undo.redo(&self.setup) {
            self.setup = next;
            self.after_history_move();
        }
    }

    /// Writes the autosave now, if the working setup has unsaved changes.
    pub fn autosave_now(&mut self) {
        self.autosave_due = None;
        if !self.has_unsaved_changes() {
            return;
        }
        let autosave = Autosave {
            preset_path: self.preset_path.clone(),
            setup: self.setup.clone(),
        };
        if let Err(e) = autosave.save(&self.paths.autosave_file) {
            self.messages.error(format!("Autosave failed: {e}"));
        }
    }

    /// Writes the persisted app state; errors are shown.
    pub fn save_state(&mut self) {
        self.state.study = Some(self.optimise.spec());
        if let Err(e) = self.state.save(&self.paths.state_file) {
            self.messages
                .error(format!("Could not save the app state: {e}"));
        }
    }

    /// Asks to quit: true when the window may close now; otherwise the quit prompt opens.
    pub fn request_quit(&mut self) -> bool {
        if self.quit == QuitState::Confirmed || !self.has_unsaved_changes() {
            self.quit = QuitState::Confirmed;
            return true;
        }
        self.quit = QuitState::Prompting;
        false
    }

    /// Last things before the process ends: state, autosave, stop background work.
    pub fn on_exit(&mut self) {
        self.save_state();
        if self.has_unsaved_changes() {
            self.autosave_now();
        }
        self.worker.cancel();
        self.baseline_worker.cancel();
        self.measurement_jobs.cancel_load();
        self.measurement_jobs.cancel_compare();
        self.optimise.stop();
        self.sensitivity.stop();
        self.robustness.stop();
    }

    fn after_history_move(&mut self) {
        self.setup_replaced = true;
        // The undo/redo itself is not a new edit: re-evaluate and autosave, no new step.
        self.last_change = None;
        self.autosave_due = Some(Instant::now() + AUTOSAVE_DELAY);
        self.submit_if_valid(None);
    }

    /// Evaluates the working setup if it is valid. Otherwise the edit stays in the setup for the
    /// user to correct (and in the autosave), its problems go to the error panel and to the
    /// field's section, and the results of the last valid setup stay shown.
    fn submit_if_valid(&mut self, ctx: Option<&egui::Context>) {
        let problems = validation_problems(&self.setup);
        if problems.is_empty() {
            if !self.invalid.is_empty() {
                self.messages
                    .info("The setup is valid again: evaluating it.".to_string());
            }
            self.invalid.clear();
            self.submit_evaluation(ctx);
            return;
        }
        if problems != self.invalid {
            let list: Vec<String> = problems
                .iter()
                .map(|p| format!("{}: expected {}, found {}", p.path, p.expected, p.found))
                .collect();
            self.messages.error(format!(
                "Not evaluated — {}. The results shown are the last valid setup's; correct \
                 the value or undo.",
                list.join("; ")
            ));
        }
        self.invalid = problems;
    }

    fn submit_evaluation(&mut self, ctx: Option<&egui::Context>) {
        self.evaluations_started += 1;
        self.status.pass = Some(Pass::Quick);
        self.status.done = 0;
        self.status.total = 0;
        self.status.error = None;
        self.status.last_case.clear();
        let ctx = ctx.cloned().or_else(|| self.repaint_ctx.clone());
        self.worker
            .submit(self.setup.clone(), JobPlan::QuickThenFull, ctx);
    }

    /// Uses the current full result for the baseline when it is for the same setup;
    /// otherwise evaluates the baseline in the background.
    fn refresh_baseline_result(&mut self, ctx: Option<&egui::Context>) {
        match &self.full_result {
            Some(r) if *r.setup == self.baseline.setup => {
                self.baseline.result = Some(r.clone());
                self.baseline_worker.cancel();
            }
            _ => {
                self.baseline.result = None;
                let ctx = ctx.cloned().or_else(|| self.repaint_ctx.clone());
                self.baseline_worker
                    .submit(self.baseline.setup.clone(), JobPlan::FullOnly, ctx);
            }
        }
    }
}

// ----- the frame ---------------------------------------------------------------------------------

impl TunerApp {
    /// Draws the whole window and routes its edits. Call once per frame.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        if !self.started {
            self.started = true;
            self.repaint_ctx = Some(ctx.clone());
            self.submit_evaluation(Some(&ctx));
            if self.baseline.setup != self.setup {
                self.refresh_baseline_result(Some(&ctx));
            }
            if let Some(path) = self.pending_measurement.take() {
                self.open_measurement(&path);
            }
        }
        self.poll_background();
        self.close_undo_step_if_idle(&ctx);
        self.shortcuts(&ctx);

        let before = self.setup.clone();

        egui::Panel::top("menu-bar").show(ui, |ui| {
            self.menu_bar_ui(ui);
            self.status_bar_ui(ui);
        });
        if self.restore_offer.is_some() {
            egui::Panel::top("restore-banner").show(ui, |ui| self.restore_banner_ui(ui));
        }
        if self.state.show_messages_panel {
            egui::Panel::bottom("messages-panel")
                .resizable(true)
                .show(ui, |ui| messages_panel_ui(ui, &mut self.messages));
        }
        if self.state.show_parameter_panel {
            egui::Panel::left("parameter-panel")
                .resizable(true)
                .default_size(380.0)
                .show(ui, |ui| {
                    egui::ScrollArea::vertical()
                        .id_salt("parameter-scroll")
                        .show(ui, |ui| self.parameter_panel_ui(ui));
                });
        }
        egui::CentralPanel::default().show(ui, |ui| self.central_ui(ui));

        toasts_ui(ui, &mut self.messages);
        self.quit_prompt_ui(&ctx);

        if std::mem::take(&mut self.setup_replaced) {
            // Undo, redo and opening a preset manage history and evaluation themselves.
        } else if self.setup != before {
            self.on_setup_edited(&before, &ctx);
        }
        self.autosave_if_due(&ctx);
    }

    /// Applies an edit the way a slider does (undo step, autosave, background re-evaluation),
    /// for scripted use such as the frame-time benchmark. Does nothing before the first frame.
    pub fn apply_edit(&mut self, edit: impl FnOnce(&mut Setup)) {
        let before = self.setup.clone();
        edit(&mut self.setup);
        if self.setup != before
            && let Some(ctx) = self.repaint_ctx.clone()
        {
            self.on_setup_edited(&before, &ctx);
        }
    }

    fn on_setup_edited(&mut self, before: &Setup, ctx: &egui::Context) {
        self.undo.record_change(before);
        self.last_change = Some(Instant::now());
        self.autosave_due = Some(Instant::now() + AUTOSAVE_DELAY);
        ctx.request_repaint_after(AUTOSAVE_DELAY);
        self.submit_if_valid(Some(ctx));
    }

    fn close_undo_step_if_idle(&mut self, ctx: &egui::Context) {
        let pointer_down = ctx.input(|i| i.pointer.any_down());
        let idle = self
            .last_change
            .is_none_or(|t| t.elapsed() >= UNDO_COALESCE);
        if !pointer_down && idle {
            self.undo.close_step();
        }
    }

    fn autosave_if_due(&mut self, ctx: &egui::Context) {
        if let Some(due) = self.autosave_due {
            let now = Instant::now();
            if now >= due {
                self.autosave_now();
            } else {
                ctx.request_repaint_after(due - now);
            }
        }
    }

    fn shortcuts(&mut self, ctx: &egui::Context) {
        use egui::{Key, KeyboardShortcut, Modifiers};
        let undo = KeyboardShortcut::new(Modifiers::COMMAND, Key::Z);
        let redo = KeyboardShortcut::new(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
        let redo_y = KeyboardShortcut::new(Modifiers::COMMAND, Key::Y);
        let save = KeyboardShortcut::new(Modifiers::COMMAND, Key::S);
        // Redo first: its shortcut contains undo's.
        if ctx.input_mut(|i| i.consume_shortcut(&redo) || i.consume_shortcut(&redo_y)) {
            self.redo();
        }
        if ctx.input_mut(|i| i.consume_shortcut(&undo)) {
            self.undo();
        }
        if ctx.input_mut(|i| i.consume_shortcut(&save)) {
            self.save_action(ctx);
        }
    }

    /// Picks up worker, study, sensitivity and dialog results.
    fn poll_background(&mut self) {
        for event in self.worker.poll() {
            match event {
                WorkerEvent::Progress {
                    pass,
                    case_id,
                    done,
                    total,
                    ..
                } => {
                    self.status.pass = Some(pass);
                    self.status.done = done;
                    self.status.total = total;
                    self.status.last_case = case_id;
                }
                WorkerEvent::PassDone { pass, result, .. } => self.take_result(pass, result),
                WorkerEvent::Failed { message, .. } => {
                    self.status.pass = None;
                    self.status.error = Some(message.clone());
                    self.messages.error(message);
                }
                WorkerEvent::Cancelled { .. } => self.status.pass = None,
            }
        }
        for event in self.baseline_worker.poll() {
            match event {
                WorkerEvent::PassDone { result, .. } => {
                    if *result.setup == self.baseline.setup {
                        self.baseline.result = Some(result);
                    }
                }
                WorkerEvent::Failed { message, .. } => {
                    self.messages.error(format!("Baseline: {message}"));
                }
                WorkerEvent::Progress { .. } | WorkerEvent::Cancelled { .. } => {}
            }
        }
        self.optimise.poll(&mut self.messages);
        self.sensitivity.poll(&mut self.messages);
        self.robustness.poll(&mut self.messages);
        match self.files.poll() {
            Some(Ok(answer)) => self.on_dialog_answer(answer.purpose, answer.path),
            Some(Err(e)) => self.messages.error(e),
            None => {}
        }
        for answer in self.measurement_jobs.poll() {
            match answer {
                JobAnswer::Loaded { result, rematch } => {
                    self.on_measurement_loaded(result, rematch)
                }
                JobAnswer::Correlated { result } => self.on_correlated(result),
            }
        }
    }

    fn on_measurement_loaded(&mut self, result: Result<LoadedMeasurement, String>, rematch: bool) {
        match result {
            Ok(loaded) => {
                let verb = if rematch { "Re-matched" } else { "Opened" };
                let plotted =
                    loaded.plots.hysteresis.is_some() || loaded.plots.ramp_swt_vs_ay.is_some();
                self.messages.info(format!(
                    "{verb} the measurement {}: case {} ({}).",
                    loaded.label,
                    loaded.case_id(),
                    if plotted {
                        "drawn over its plot, compared in the correlation table"
                    } else {
                        "not a plotted case: compared in the correlation table"
                    }
                ));
                // A comparison of the previous run is of no use now.
                self.measurement_jobs.cancel_compare();
                self.measurement = Some(OpenMeasurement::new(loaded));
                self.refresh_correlation();
            }
            Err(e) if !rematch => {
                self.messages
                    .error(format!("Could not open the measurement: {e}"));
            }
            Err(e) => {
                let label = self
                    .measurement
                    .as_ref()
                    .map_or_else(String::new, |m| format!(" {}", m.loaded.label));
                self.messages.error(format!(
                    "The measurement{label} matches no case of the evaluated test plan: {e}"
                ));
                if let Some(open) = &mut self.measurement {
                    open.correlation = None;
                    open.problem = Some(e);
                }
            }
        }
    }

    fn on_correlated(&mut self, result: Result<ShownCorrelation, String>) {
        let newest = self.latest_pass.as_ref().map(|r| r.setup.clone());
        let Some(open) = &mut self.measurement else {
            return;
        };
        open.comparing_for = None;
        match result {
            Ok(mut c) => {
                c.stale = newest.is_some_and(|n| !same_setup(&c.setup, &n));
                open.correlation = Some(c);
            }
            Err(why) => {
                if let Some(c) = &mut open.correlation {
                    c.stale = true;
                }
                open.problem = Some(why);
            }
        }
    }

    /// Compares the open measurement with the newest evaluation that has its case: the latest
    /// pass, else the latest full evaluation (the table then says it is the previous run's).
    /// Runs when a pass or a measurement arrives, never per frame; the comparison itself runs
    /// on a helper thread. When the evaluated test plan is not the one the run was matched
    /// with, the run is re-matched in the background first.
    fn refresh_correlation(&mut self) {
        let Some(open) = &mut self.measurement else {
            return;
        };
        let mut sources: Vec<&PreparedEvaluation> = Vec::new();
        for r in [self.latest_pass.as_ref(), self.full_result.as_ref()]
            .into_iter()
            .flatten()
        {
            if !sources
                .iter()
                .any(|s| Arc::ptr_eq(&s.evaluation, &r.evaluation))
            {
                sources.push(r);
            }
        }
        let Some(newest) = sources.first().copied() else {
            return;
        };
        if newest.setup.test_plan != open.loaded.plan {
            if open.rematch_for.as_ref() != Some(&newest.setup.test_plan) {
                open.rematch_for = Some(newest.setup.test_plan.clone());
                self.measurement_jobs.rematch(
                    &open.loaded,
                    newest.setup.test_plan.clone(),
                    self.repaint_ctx.clone(),
                );
            }
            if let Some(c) = &mut open.correlation {
                c.stale = true;
            }
            return;
        }
        let loaded = &open.loaded;
        let has_case = |r: &PreparedEvaluation| {
            r.setup.test_plan == loaded.plan
                && r.evaluation
                    .cases
                    .iter()
                    .any(|c| c.trace.is_some() && loaded.candidates.iter().any(|k| k.id == c.id))
        };
        // A full evaluation without a trace of the case: it failed (say why). A quick pass
        // without it just does not run it; the table waits for the full pass.
        let newest_is_full = self
            .full_result
            .as_ref()
            .is_some_and(|f| Arc::ptr_eq(&f.evaluation, &newest.evaluation));
        open.problem = (newest_is_full && !has_case(newest)).then(|| {
            let ids: Vec<&str> = loaded.candidates.iter().map(|c| c.id.as_str()).collect();
            let why = newest
                .evaluation
                .cases
                .iter()
                .filter(|c| ids.contains(&c.id.as_str()))
                .find_map(|c| c.error.clone())
                .unwrap_or_else(|| "it did not run".to_owned());
            format!("The simulated case {} has no trace: {why}", ids.join(", "))
        });
        let Some(source) = sources.into_iter().find(|r| has_case(r)) else {
            if let Some(c) = &mut open.correlation {
                c.stale = true;
            }
            return;
        };
        let stale = !same_setup(&source.setup, &newest.setup);
        if let Some(c) = &mut open.correlation
            && same_setup(&c.setup, &source.setup)
        {
            // Already compared with this setup's run of the case.
            c.stale = stale;
            return;
        }
        if let Some(c) = &mut open.correlation {
            c.stale = true;
        }
        if open
            .comparing_for
            .as_ref()
            .is_some_and(|p| same_setup(p, &source.setup))
        {
            return;
        }
        open.comparing_for = Some(source.setup.clone());
        self.measurement_jobs.correlate(
            open.loaded.clone(),
            source.evaluation.clone(),
            source.setup.clone(),
            self.repaint_ctx.clone(),
        );
    }

    /// Merges a pass result into what is shown: a quick pass refreshes its metrics and plots
    /// and marks the others as from the previous run; the full pass replaces everything.
    fn take_result(&mut self, pass: Pass, result: PreparedEvaluation) {
        let evaluation = &result.evaluation;
        match pass {
            Pass::Quick => {
                let mut merged: Vec<ShownMetric> = Vec::with_capacity(evaluation.metrics.len());
                for m in &evaluation.metrics {
                    if m.value.is_some() {
                        merged.push(ShownMetric {
                            result: m.clone(),
                            stale: false,
                        });
                    } else if let Some(old) = self.metrics.iter().find(|o| o.result.id == m.id) {
                        merged.push(ShownMetric {
                            result: old.result.clone(),
                            stale: true,
                        });
                    } else {
                        merged.push(ShownMetric {
                            result: m.clone(),
                            stale: false,
                        });
                    }
                }
                self.metrics = merged;
                let quick = &result.plots;
                if quick.hysteresis.is_some() || quick.hysteresis_refusal.is_some() {
                    self.plots.hysteresis = quick.hysteresis.clone();
                    self.plots.hysteresis_window = quick.hysteresis_window;
                    self.plots.hysteresis_refusal = quick.hysteresis_refusal.clone();
                }
                if quick.ramp_swt_vs_ay.is_some() {
                    self.plots.ramp_swt_vs_ay = quick.ramp_swt_vs_ay.clone();
                    self.plots.ramp_swt_vs_swa = quick.ramp_swt_vs_swa.clone();
                }
                self.status.pass = Some(Pass::Full);
                self.status.done = 0;
                self.status.total = 0;
                drop_in_background(self.latest_pass.replace(result));
                self.refresh_correlation();
            }
            Pass::Full => {
                self.metrics = evaluation
                    .metrics
                    .iter()
                    .map(|m| ShownMetric {
                        result: m.clone(),
                        stale: false,
                    })
                    .collect();
                self.plots = (*result.plots).clone();
                self.status.pass = None;
                self.status.last_wall_ms = Some(evaluation.timing.wall_ms);
                if self.baseline.result.is_none() && *result.setup == self.baseline.setup {
                    self.baseline.result = Some(result.clone());
                    self.baseline_worker.cancel();
                }
                drop_in_background(self.latest_pass.replace(result.clone()));
                drop_in_background(self.full_result.replace(result));
                self.refresh_correlation();
            }
        }
    }

    fn on_dialog_answer(&mut self, purpose: DialogPurpose, path: Option<PathBuf>) {
        let Some(path) = path else {
            if self.quit == QuitState::SavingThenQuit {
                self.quit = QuitState::Prompting;
            }
            return;
        };
        match purpose {
            DialogPurpose::OpenPreset => self.open_preset(&path),
            DialogPurpose::SavePresetAs => {
                let saved = self.save_preset_to(&path);
                if self.quit == QuitState::SavingThenQuit {
                    if saved {
                        self.quit = QuitState::Confirmed;
                        if let Some(ctx) = &self.repaint_ctx {
                            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                        }
                    } else {
                        self.quit = QuitState::Prompting;
                    }
                }
            }
            DialogPurpose::ExportEvaluationJson => self.export_json_to(&path),
            DialogPurpose::ExportTracesCsv => self.export_traces_to(&path),
            DialogPurpose::OpenMeasurement => self.open_measurement(&path),
            DialogPurpose::ExportDcm => self.export_dcm_to(&path),
            DialogPurpose::ImportDcm => self.import_dcm_from(&path),
            DialogPurpose::OpenBaseline => match load_setup(&path) {
                Ok(setup) => {
                    self.baseline.setup = setup;
                    self.baseline.label = format!("pinned {}", file_name(&path));
                    self.refresh_baseline_result(None);
                }
                Err(e) => self
                    .messages
                    .error(format!("Could not load the baseline: {e}")),
            },
        }
    }

    /// Exports the latest full evaluation as JSON.
    pub fn export_json_to(&mut self, path: &Path) {
        let Some(result) = &self.full_result else {
            self.messages
                .error("Nothing to export yet: no full evaluation has finished.");
            return;
        };
        match export_evaluation_json(path, &result.evaluation) {
            Ok(()) => self
                .messages
                .info(format!("Exported the evaluation to {}.", path.display())),
            Err(e) => self.messages.error(format!("Export failed: {e}")),
        }
    }

    /// Exports the traces of the latest full evaluation as CSV files into `dir`.
    pub fn export_traces_to(&mut self, dir: &Path) {
        let Some(result) = &self.full_result else {
            self.messages
                .error("Nothing to export yet: no full evaluation has finished.");
            return;
        };
        match export_traces_csv(dir, &result.evaluation) {
            Ok(n) => self
                .messages
                .info(format!("Wrote {n} trace CSV files to {}.", dir.display())),
            Err(e) => self.messages.error(format!("Export failed: {e}")),
        }
    }

    fn request_dialog(&mut self, purpose: DialogPurpose, ctx: &egui::Context) {
        let suggested = match purpose {
            DialogPurpose::OpenMeasurement => {
                self.measurement.as_ref().map(|m| m.loaded.path.clone())
            }
            DialogPurpose::ExportDcm => self.preset_path.as_ref().map(|p| p.with_extension("dcm")),
            _ => self.preset_path.clone(),
        };
        if let Err(e) = self.files.request(purpose, suggested.as_deref(), ctx) {
            self.messages.error(e);
        }
    }

    fn save_action(&mut self, ctx: &egui::Context) {
        match self.preset_path.clone() {
            Some(path) => {
                self.save_preset_to(&path);
            }
            None => self.request_dialog(DialogPurpose::SavePresetAs, ctx),
        }
    }
}

fn file_name(path: &Path) -> String {
    path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// Frees a value on another thread. An evaluation holds 46 traces (≈ 80 MB of samples); freeing
/// them on the UI thread took 25–50 ms, a visible stutter.
fn drop_in_background<T: Send + 'static>(value: T) {
    let spawned = std::thread::Builder::new()
        .name("epas-gui-free".into())
        .spawn(move || drop(value));
    // If no thread can be started the value was dropped with the closure: the same as before.
    let _ = spawned;
}
