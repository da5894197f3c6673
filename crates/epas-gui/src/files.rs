//! Native file dialogs (rfd). A dialog runs as a background [`Job`] whose result is the chosen
//! path, so it never blocks the UI thread. With dialogs disabled (tests), a request
//! is only recorded. What is done with the chosen file is the session's
//! ([`crate::session::files`], where the exports live).

use std::path::{Path, PathBuf};

use crate::session::job::Job;
use crate::session::repaint::Repaint;

/// The exports are the session's; they were here.
pub use crate::session::files::{export_evaluation_json, export_traces_csv};

/// What a dialog was opened for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DialogPurpose {
    OpenPreset,
    SavePresetAs,
    ExportEvaluationJson,
    /// A folder to write one CSV per case into.
    ExportTracesCsv,
    /// A preset to pin as the baseline.
    OpenBaseline,
    /// A measured run (CSV, MDF4) to set beside its simulated case.
    OpenMeasurement,
    /// A DCM file to write the working calibration to.
    ExportDcm,
    /// A DCM file to apply to the working setup.
    ImportDcm,
}

impl DialogPurpose {
    fn title(self) -> &'static str {
        match self {
            DialogPurpose::OpenPreset => "Open preset",
            DialogPurpose::SavePresetAs => "Save preset as",
            DialogPurpose::ExportEvaluationJson => "Export evaluation as JSON",
            DialogPurpose::ExportTracesCsv => "Choose a folder for the trace CSV files",
            DialogPurpose::OpenBaseline => "Open a preset as the baseline",
            DialogPurpose::OpenMeasurement => "Open a measured run (CSV or MDF4)",
            DialogPurpose::ExportDcm => "Export the calibration as DCM 2.0",
            DialogPurpose::ImportDcm => "Import a DCM calibration",
        }
    }
}

/// The answer of a dialog: None when the user cancelled.
#[derive(Debug, Clone, PartialEq)]
pub struct DialogAnswer {
    pub purpose: DialogPurpose,
    pub path: Option<PathBuf>,
}

/// Runs dialogs off the UI thread.
pub struct FileDialogs {
    enabled: bool,
    /// What the open dialog is for (its title names it when it fails).
    open: Option<DialogPurpose>,
    /// The open dialog as a background job. When it fails (it panicked inside the native
    /// dialog), the dialog counts as closed so the next one can open.
    dialog: Job<DialogAnswer>,
    /// Requests made while dialogs are disabled (what a test can check).
    pub requested: Vec<DialogPurpose>,
}

impl FileDialogs {
    /// `enabled = false` never opens a native dialog (tests, headless runs).
    pub fn new(enabled: bool) -> Self {
        Self {
            enabled,
            open: None,
            dialog: Job::default(),
            requested: Vec::new(),
        }
    }

    /// True while a dialog is open (only one at a time).
    pub fn is_open(&self) -> bool {
        self.dialog.is_running()
    }

    /// Opens a dialog for `purpose` on a helper thread. `suggested` seeds the folder and name.
    pub fn request(
        &mut self,
        purpose: DialogPurpose,
        suggested: Option<&Path>,
        ctx: &egui::Context,
    ) -> Result<(), String> {
        if self.is_open() {
            return Err("a file dialog is already open".into());
        }
        if !self.enabled {
            self.requested.push(purpose);
            return Ok(());
        }
        let suggested = suggested.map(Path::to_path_buf);
        self.start(purpose, ctx.into(), move || {
            show_dialog(purpose, suggested.as_deref())
        })
    }

    /// Runs `show` (the native dialog) as the open dialog's job.
    fn start(
        &mut self,
        purpose: DialogPurpose,
        repaint: Repaint,
        show: impl FnOnce() -> Option<PathBuf> + Send + 'static,
    ) -> Result<(), String> {
        self.dialog = Job::spawn("file dialog", repaint, move |_, _| {
            Ok(DialogAnswer {
                purpose,
                path: show(),
            })
        })?;
        self.open = Some(purpose);
        Ok(())
    }

    /// The answer of the open dialog once it is closed; an error when it failed (the dialog is
    /// then closed, and the next request opens a new one).
    pub fn poll(&mut self) -> Option<Result<DialogAnswer, String>> {
        let ended = self.dialog.poll_result()?;
        let purpose = self.open.take();
        Some(ended.map_err(|why| {
            format!(
                "The file dialog{} failed ({why}); try again.",
                purpose.map_or(String::new(), |p| format!(" \"{}\"", p.title()))
            )
        }))
    }
}

/// Shows the native dialog for `purpose` (blocking its thread until the user closes it):
/// the chosen path, None when cancelled. `suggested` seeds the folder and name.
fn show_dialog(purpose: DialogPurpose, suggested: Option<&Path>) -> Option<PathBuf> {
    let mut dialog = rfd::FileDialog::new().set_title(purpose.title());
    if let Some(s) = suggested {
        if let Some(dir) = s.parent().filter(|d| d.is_dir()) {
            dialog = dialog.set_directory(dir);
        }
        if let Some(name) = s.file_name() {
            dialog = dialog.set_file_name(name.to_string_lossy());
        }
    }
    match purpose {
        DialogPurpose::OpenPreset | DialogPurpose::OpenBaseline => dialog
            .add_filter("epas-tuner preset", &["json"])
            .add_filter("all files", &["*"])
            .pick_file(),
        DialogPurpose::SavePresetAs => dialog
            .add_filter("epas-tuner preset", &["json"])
            .save_file(),
        DialogPurpose::ExportEvaluationJson => dialog.add_filter("JSON", &["json"]).save_file(),
        DialogPurpose::ExportTracesCsv => dialog.pick_folder(),
        DialogPurpose::OpenMeasurement => dialog
            .add_filter("measured run (CSV, MDF4)", &["csv", "mf4", "mdf"])
            .add_filter("all files", &["*"])
            .pick_file(),
        DialogPurpose::ExportDcm => dialog
            .add_filter("DCM calibration", &["dcm", "DCM"])
            .save_file(),
        DialogPurpose::ImportDcm => dialog
            .add_filter("DCM calibration", &["dcm", "DCM"])
            .add_filter("all files", &["*"])
            .pick_file(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dialog_thread_that_dies_is_reported_and_the_next_dialog_opens() {
        let mut dialogs = FileDialogs::new(false);
        // The native dialog panics on its thread.
        dialogs
            .start(DialogPurpose::OpenPreset, Repaint::none(), || {
                panic!("native dialog crashed")
            })
            .expect("the dialog's thread starts");
        let ctx = egui::Context::default();
        assert!(
            dialogs
                .request(DialogPurpose::SavePresetAs, None, &ctx)
                .is_err()
        );
        let answer = loop {
            if let Some(a) = dialogs.poll() {
                break a;
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        };
        let why = answer.expect_err("no answer came");
        assert!(why.contains("native dialog crashed"), "{why}");
        assert!(why.contains(DialogPurpose::OpenPreset.title()), "{why}");
        assert!(!dialogs.is_open());
        dialogs
            .request(DialogPurpose::SavePresetAs, None, &ctx)
            .expect("the next dialog opens");
        assert_eq!(dialogs.requested, [DialogPurpose::SavePresetAs]);
    }
}
