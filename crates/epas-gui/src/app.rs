//! [`TunerApp`]: the window over a [`Session`]. The app keeps the session plus what only the
//! window needs (the file dialogs, the quit prompt, the BST plot's cached lines, the egui
//! context); its per-frame [`TunerApp::ui`] polls the session, draws it and turns clicks and
//! widget edits into session calls (the eframe pattern: state in the app, `ui` only draws).
//! The public methods below forward to the session, so the shell and the tests can drive the
//! app as a whole.

use std::path::{Path, PathBuf};
use std::time::Instant;

use epas_core::setup::Setup;
use epas_core::setup::load::Problem;

use crate::backend::Backend;
use crate::files::{DialogPurpose, FileDialogs};
use crate::measurement::{LoadedMeasurement, ShownCorrelation};
use crate::messages::{Messages, messages_panel_ui, toasts_ui};
use crate::optimise_view::OptimiseState;
use crate::panels::params::BstPlotCache;
use crate::panels::robustness::RobustnessState;
use crate::panels::sensitivity::SensitivityState;
use crate::persist::{AppPaths, PersistedState};
use crate::plot_data::PlotData;
use crate::session::{AUTOSAVE_DELAY, Repaint, Session, ShownMetric};

/// Progress of the evaluation and the header's metric live in the session.
pub use crate::session::{EvalStatus, FRICTION_FEEL_ID};

mod central;
mod window;

/// Prefix of the header label with the friction-feel value (tests read it).
pub const FRICTION_FEEL_LABEL: &str = "Friction feel (T1):";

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

impl From<&egui::Context> for Repaint {
    /// Background work wakes the window by asking egui for the next frame.
    fn from(ctx: &egui::Context) -> Self {
        let ctx = ctx.clone();
        Repaint::new(move || ctx.request_repaint())
    }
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
    session: Session,
    files: FileDialogs,
    quit: QuitState,
    /// The BST plot's lines, rebuilt only when the curves change.
    bst_plot: BstPlotCache,
    /// The UI context, once the first frame ran.
    ctx: Option<egui::Context>,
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
        Self {
            session: Session::new(setup, preset_path, options.paths, options.backend),
            files: FileDialogs::new(options.native_dialogs),
            quit: QuitState::Idle,
            bst_plot: BstPlotCache::default(),
            ctx: None,
        }
    }

    /// The session the window draws.
    pub fn session(&self) -> &Session {
        &self.session
    }

    /// The session, to drive it directly.
    pub fn session_mut(&mut self) -> &mut Session {
        &mut self.session
    }

    // ----- read access (for the eframe shell and tests) ---------------------------------------

    /// The working setup.
    pub fn setup(&self) -> &Setup {
        self.session.setup()
    }

    /// Mutable working setup; changes are picked up like UI edits at the end of the next frame.
    pub fn setup_mut(&mut self) -> &mut Setup {
        self.session.setup_mut()
    }

    /// True when the working setup differs from the last loaded or saved preset.
    pub fn has_unsaved_changes(&self) -> bool {
        self.session.has_unsaved_changes()
    }

    /// Progress and errors of the current evaluation.
    pub fn status(&self) -> &EvalStatus {
        self.session.status()
    }

    /// True while the working setup is being evaluated.
    pub fn is_evaluating(&self) -> bool {
        self.session.is_evaluating()
    }

    /// How many evaluations of the working setup were started.
    pub fn evaluations_started(&self) -> u64 {
        self.session.evaluations_started()
    }

    /// The problems of the working setup's last edit (empty when it is valid).
    pub fn invalid_edit(&self) -> &[Problem] {
        self.session.invalid_edit()
    }

    /// The metrics as shown.
    pub fn shown_metrics(&self) -> &[ShownMetric] {
        self.session.shown_metrics()
    }

    /// The setup the shown full evaluation belongs to (None until one finished).
    pub fn evaluated_setup(&self) -> Option<&Setup> {
        self.session.evaluated_setup()
    }

    /// The plot data as shown.
    pub fn plot_data(&self) -> &PlotData {
        self.session.plot_data()
    }

    /// The friction-feel value as shown in the header (None until evaluated).
    pub fn friction_feel(&self) -> Option<f64> {
        self.session.friction_feel()
    }

    /// The open measured run, once read and matched to a plan case.
    pub fn measurement(&self) -> Option<&LoadedMeasurement> {
        self.session.measurement()
    }

    /// The open measurement's correlation with the latest evaluation of its case.
    pub fn correlation(&self) -> Option<&ShownCorrelation> {
        self.session.correlation()
    }

    /// True while a measured file is being read and matched.
    pub fn is_loading_measurement(&self) -> bool {
        self.session.is_loading_measurement()
    }

    /// True while the open measurement is being compared with a new evaluation.
    pub fn is_correlating(&self) -> bool {
        self.session.is_correlating()
    }

    /// The message log.
    pub fn messages(&self) -> &Messages {
        self.session.messages()
    }

    /// The optimisation view's state.
    pub fn optimise(&self) -> &OptimiseState {
        self.session.optimise()
    }

    /// Mutable optimisation state (tests set the budget).
    pub fn optimise_mut(&mut self) -> &mut OptimiseState {
        self.session.optimise_mut()
    }

    /// The sensitivity view's state.
    pub fn sensitivity(&self) -> &SensitivityState {
        self.session.sensitivity()
    }

    /// The robustness run's state (variants, progress, the last spread).
    pub fn robustness(&self) -> &RobustnessState {
        self.session.robustness()
    }

    /// Starts a robustness run over `samples` variants of the working setup, as the "Run
    /// robustness" button does.
    pub fn start_robustness(&mut self, samples: usize, ctx: &egui::Context) -> Result<(), String> {
        self.session.start_robustness(samples, ctx)
    }

    /// The persisted app state.
    pub fn persisted(&self) -> &PersistedState {
        self.session.persisted()
    }

    /// Mutable persisted state (layout choices, recent files).
    pub fn persisted_mut(&mut self) -> &mut PersistedState {
        self.session.persisted_mut()
    }

    /// Dialog requests recorded while native dialogs are disabled.
    pub fn requested_dialogs(&self) -> &[DialogPurpose] {
        &self.files.requested
    }

    /// True when an autosave that differs from the loaded setup is offered for restoring.
    pub fn restore_offered(&self) -> bool {
        self.session.restore_offer().is_some()
    }

    /// True once the user confirmed quitting (the shell then closes the window).
    pub fn quit_confirmed(&self) -> bool {
        self.quit == QuitState::Confirmed
    }

    // ----- actions ---------------------------------------------------------------------------

    /// Loads a preset; on failure shows the error and keeps the current setup. The setup
    /// being replaced stays reachable with Undo.
    pub fn open_preset(&mut self, path: &Path) {
        self.session.open_preset(path);
    }

    /// Opens a measured run (see [`Session::open_measurement`]).
    pub fn open_measurement(&mut self, path: &Path) {
        self.session.open_measurement(path);
    }

    /// Closes the measured run (and forgets one still being read).
    pub fn close_measurement(&mut self) {
        self.session.close_measurement();
    }

    /// Saves the working setup to `path` atomically; a failure keeps the old file.
    pub fn save_preset_to(&mut self, path: &Path) -> bool {
        self.session.save_preset_to(path)
    }

    /// Pins the working setup as the baseline.
    pub fn pin_baseline(&mut self) {
        self.session.pin_baseline();
    }

    /// Makes the loaded (or last saved) preset the baseline again.
    pub fn reset_baseline(&mut self) {
        self.session.reset_baseline();
    }

    /// Undoes the last edit step.
    pub fn undo(&mut self) {
        self.session.undo();
    }

    /// Redoes the last undone step.
    pub fn redo(&mut self) {
        self.session.redo();
    }

    /// Writes the autosave now, if the working setup has unsaved changes.
    pub fn autosave_now(&mut self) {
        self.session.autosave_now();
    }

    /// Writes the persisted app state; errors are shown.
    pub fn save_state(&mut self) {
        self.session.save_state();
    }

    /// Exports the latest full evaluation as JSON.
    pub fn export_json_to(&mut self, path: &Path) {
        self.session.export_json_to(path);
    }

    /// Exports the traces of the latest full evaluation as CSV files into `dir`.
    pub fn export_traces_to(&mut self, dir: &Path) {
        self.session.export_traces_to(dir);
    }

    /// Writes the working setup's calibration as DCM 2.0 to `path` (atomically).
    pub fn export_dcm_to(&mut self, path: &Path) {
        self.session.export_dcm_to(path);
    }

    /// Applies a DCM file to the working setup as one undoable change.
    pub fn import_dcm_from(&mut self, path: &Path) {
        self.session.import_dcm_from(path);
    }

    /// Asks to quit: true when the window may close now; otherwise the quit prompt opens.
    pub fn request_quit(&mut self) -> bool {
        if self.quit == QuitState::Confirmed || !self.session.has_unsaved_changes() {
            self.quit = QuitState::Confirmed;
            return true;
        }
        self.quit = QuitState::Prompting;
        false
    }

    /// Last things before the process ends: state, autosave, stop background work.
    pub fn on_exit(&mut self) {
        self.session.shut_down();
    }

    /// Applies an edit the way a slider does (undo step, autosave, background re-evaluation),
    /// for scripted use such as the frame-time benchmark. Only edits the setup before the
    /// first frame.
    pub fn apply_edit(&mut self, edit: impl FnOnce(&mut Setup)) {
        match &self.ctx {
            Some(ctx) => {
                if self.session.edit(Instant::now(), edit) {
                    ctx.request_repaint_after(AUTOSAVE_DELAY);
                }
            }
            None => edit(self.session.setup_mut()),
        }
    }
}

// ----- the frame ---------------------------------------------------------------------------------

impl TunerApp {
    /// Draws the whole window and routes its edits. Call once per frame.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        if self.ctx.is_none() {
            self.ctx = Some(ctx.clone());
            self.session.start(Repaint::from(&ctx));
        }
        self.session.poll_background();
        self.poll_dialogs(&ctx);
        self.session.poll_measurement();
        let gesture = ctx.input(|i| i.pointer.any_down());
        self.session
            .close_undo_step_if_idle(Instant::now(), gesture);
        self.shortcuts(&ctx);

        let before = self.session.setup().clone();
        self.panels_ui(ui);
        toasts_ui(ui, self.session.messages_mut());
        self.quit_prompt_ui(&ctx);

        if self.session.take_frame_edit(&before, Instant::now()) {
            ctx.request_repaint_after(AUTOSAVE_DELAY);
        }
        if let Some(wait) = self.session.autosave_if_due(Instant::now()) {
            ctx.request_repaint_after(wait);
        }
    }

    /// The window's panels: menu and status bars, restore banner, messages, parameters and
    /// the central views.
    fn panels_ui(&mut self, ui: &mut egui::Ui) {
        egui::Panel::top("menu-bar").show(ui, |ui| {
            self.menu_bar_ui(ui);
            self.status_bar_ui(ui);
        });
        if self.session.restore_offer().is_some() {
            egui::Panel::top("restore-banner").show(ui, |ui| self.restore_banner_ui(ui));
        }
        if self.session.persisted().show_messages_panel {
            egui::Panel::bottom("messages-panel")
                .resizable(true)
                .show(ui, |ui| messages_panel_ui(ui, self.session.messages_mut()));
        }
        if self.session.persisted().show_parameter_panel {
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
    }

    fn shortcuts(&mut self, ctx: &egui::Context) {
        use egui::{Key, KeyboardShortcut, Modifiers};
        let undo = KeyboardShortcut::new(Modifiers::COMMAND, Key::Z);
        let redo = KeyboardShortcut::new(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
        let redo_y = KeyboardShortcut::new(Modifiers::COMMAND, Key::Y);
        let save = KeyboardShortcut::new(Modifiers::COMMAND, Key::S);
        // Redo first: its shortcut contains undo's.
        if ctx.input_mut(|i| i.consume_shortcut(&redo) || i.consume_shortcut(&redo_y)) {
            self.session.redo();
        }
        if ctx.input_mut(|i| i.consume_shortcut(&undo)) {
            self.session.undo();
        }
        if ctx.input_mut(|i| i.consume_shortcut(&save)) {
            self.save_action(ctx);
        }
    }

    // ----- file dialogs ------------------------------------------------------------------------

    fn request_dialog(&mut self, purpose: DialogPurpose, ctx: &egui::Context) {
        let preset_path = self.session.preset_path();
        let suggested = match purpose {
            DialogPurpose::OpenMeasurement => self.session.measurement().map(|m| m.path.clone()),
            DialogPurpose::ExportDcm => preset_path.map(|p| p.with_extension("dcm")),
            _ => preset_path.map(Path::to_path_buf),
        };
        if let Err(e) = self.files.request(purpose, suggested.as_deref(), ctx) {
            self.session.messages_mut().error(e);
        }
    }

    fn save_action(&mut self, ctx: &egui::Context) {
        match self.session.preset_path().map(Path::to_path_buf) {
            Some(path) => {
                self.session.save_preset_to(&path);
            }
            None => self.request_dialog(DialogPurpose::SavePresetAs, ctx),
        }
    }

    /// Picks up the answer of the open file dialog.
    fn poll_dialogs(&mut self, ctx: &egui::Context) {
        match self.files.poll() {
            Some(Ok(answer)) => self.on_dialog_answer(answer.purpose, answer.path, ctx),
            Some(Err(e)) => self.session.messages_mut().error(e),
            None => {}
        }
    }

    fn on_dialog_answer(
        &mut self,
        purpose: DialogPurpose,
        path: Option<PathBuf>,
        ctx: &egui::Context,
    ) {
        let Some(path) = path else {
            if self.quit == QuitState::SavingThenQuit {
                self.quit = QuitState::Prompting;
            }
            return;
        };
        let session = &mut self.session;
        match purpose {
            DialogPurpose::OpenPreset => session.open_preset(&path),
            DialogPurpose::SavePresetAs => {
                let saved = session.save_preset_to(&path);
                if self.quit == QuitState::SavingThenQuit {
                    if saved {
                        self.quit = QuitState::Confirmed;
                        ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                    } else {
                        self.quit = QuitState::Prompting;
                    }
                }
            }
            DialogPurpose::ExportEvaluationJson => session.export_json_to(&path),
            DialogPurpose::ExportTracesCsv => session.export_traces_to(&path),
            DialogPurpose::OpenMeasurement => session.open_measurement(&path),
            DialogPurpose::ExportDcm => session.export_dcm_to(&path),
            DialogPurpose::ImportDcm => session.import_dcm_from(&path),
            DialogPurpose::OpenBaseline => session.pin_baseline_file(&path),
        }
    }
}
