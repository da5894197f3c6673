//! The desktop GUI (eframe/egui): the only module that uses egui. A thin shell around the core:
//! the panels edit a [`Setup`](epas_core::setup::Setup), background workers run evaluations and
//! studies, and the UI thread only draws the latest results.
//!
//! * [`session`]: [`Session`](session::Session), everything the GUI works on apart from
//!   drawing (the setup with undo and autosave, the evaluation workers, the background jobs);
//!   no egui, tested without a window;
//! * [`app`]: [`TunerApp`], the window over a session and its per-frame `ui` (kittest drives
//!   it directly);
//! * [`worker`]: the coalescing background evaluation worker (part of the session);
//! * [`backend`]: the seam to the core (evaluation, studies, sensitivity, preset files);
//! * [`panels`], [`optimise_view`]: drawing functions;
//! * [`measurement`]: File → Open measurement…, a measured run matched to its plan case and
//!   compared with each new evaluation of it (the seam to `measured` and `correlation`);
//! * [`files`], [`persist`], [`undo`], [`messages`], [`plot_data`]: support.
//!
//! [`run_gui`] opens the window (title "epas-tuner", icon from `assets/icon.png`).

pub mod app;
pub mod backend;
pub mod files;
pub mod measurement;
pub mod messages;
pub mod optimise_view;
pub mod panels;
pub mod persist;
/// The plot data lives in the core (`epas_core::plot_data`), shared with the HTML report.
pub use epas_core::plot_data;
pub mod session;
pub mod undo;
/// The evaluation worker is the session's.
pub use session::worker;

use std::path::PathBuf;

pub use app::{AppOptions, TunerApp};

use epas_core::setup::Setup;

/// The window icon, embedded so the binary needs no asset files at run time.
const ICON_PNG: &[u8] = include_bytes!("../../../assets/icon.png");

/// The eframe shell: forwards frames to [`TunerApp::ui`] and turns window-close requests into
/// the unsaved-changes prompt.
struct EframeShell {
    app: TunerApp,
    close_sent: bool,
}

impl eframe::App for EframeShell {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        if ctx.input(|i| i.viewport().close_requested()) && !self.app.request_quit() {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
        }
        self.app.ui(ui);
        if self.app.quit_confirmed() && !self.close_sent {
            self.close_sent = true;
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
    }

    fn on_exit(&mut self) {
        self.app.on_exit();
    }
}

/// Opens the GUI window with `setup` (the embedded default or the `--preset` file at
/// `preset_path`), opens the measured run `measured` if given (`--measured`, as File → Open
/// measurement… would), and runs until the window closes.
pub fn run_gui(
    setup: Setup,
    preset_path: Option<PathBuf>,
    measured: Option<PathBuf>,
) -> Result<(), eframe::Error> {
    run_gui_with(setup, preset_path, measured, AppOptions::desktop())
}

/// Threads of the background pool: one core fewer than the machine has (one on a single core).
pub fn background_threads() -> usize {
    std::thread::available_parallelism()
        .map_or(1, usize::from)
        .saturating_sub(1)
        .max(1)
}

/// [`run_gui`] with explicit wiring (another backend, other state paths).
pub fn run_gui_with(
    setup: Setup,
    preset_path: Option<PathBuf>,
    measured: Option<PathBuf>,
    app_options: AppOptions,
) -> Result<(), eframe::Error> {
    // The background work (evaluations, studies, sensitivity, robustness) runs on rayon's
    // global pool: cores − 1 threads leave the UI thread a core of its own. A pool the
    // embedding program already sized stays as it is.
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(background_threads())
        .build_global();
    let mut viewport = egui::ViewportBuilder::default()
        .with_title("epas-tuner")
        .with_app_id("epas-tuner")
        .with_inner_size([1600.0, 1000.0])
        .with_min_inner_size([800.0, 500.0]);
    // A broken icon must not stop the app: the window then has the platform's default icon.
    if let Ok(icon) = eframe::icon_data::from_png_bytes(ICON_PNG) {
        viewport = viewport.with_icon(icon);
    }
    let options = eframe::NativeOptions {
        viewport,
        ..Default::default()
    };
    eframe::run_native(
        "epas-tuner",
        options,
        Box::new(move |_creation_context| {
            let mut app = TunerApp::with_options(setup, preset_path, app_options);
            if let Some(path) = &measured {
                app.open_measurement(path);
            }
            Ok(Box::new(EframeShell {
                app,
                close_sent: false,
            }))
        }),
    )
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_embedded_icon_decodes() {
        let icon = eframe::icon_data::from_png_bytes(super::ICON_PNG);
        assert!(matches!(icon, Ok(ref i) if i.width == 128 && i.height == 128));
    }
}
