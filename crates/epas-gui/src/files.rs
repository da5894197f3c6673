//! Native file dialogs (rfd). A dialog runs on its own thread and posts the chosen path back
//! over a channel, so it never blocks the UI thread. With dialogs disabled (tests), a request
//! is only recorded. What is done with the chosen file is the session's
//! ([`crate::session::files`], where the exports live).

use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, Receiver, Sender};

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
    tx: Sender<DialogAnswer>,
    rx: Receiver<DialogAnswer>,
    open: Option<DialogPurpose>,
    /// The open dialog's thread: when it ends without an answer (it panicked inside the native
    /// dialog), the dialog counts as closed so the next one can open.
    thread: Option<std::thread::JoinHandle<()>>,
    /// Requests made while dialogs are disabled (what a test can check).
    pub requested: Vec<DialogPurpose>,
}

impl FileDialogs {
    /// `enabled = false` never opens a native dialog (tests, headless runs).
    pub fn new(enabled: bool) -> Self {
        let (tx, rx) = mpsc::channel();
        Self {
            enabled,
            tx,
            rx,
            open: None,
            thread: None,
            requested: Vec::new(),
        }
    }

    /// True while a dialog is open (only one at a time).
    pub fn is_open(&self) -> bool {
        self.open.is_some()
    }

    /// Opens a dialog for `purpose` on a helper thread. `suggested` seeds the folder and name.
    pub fn request(
        &mut self,
        purpose: DialogPurpose,
        suggested: Option<&Path>,
        ctx: &egui::Context,
    ) -> Result<(), String> {
        if self.open.is_some() {
            return Err("a file dialog is already open".into());
        }
        if !self.enabled {
            self.requested.push(purpose);
            return Ok(());
        }
        let tx = self.tx.clone();
        let ctx = ctx.clone();
        let suggested = suggested.map(Path::to_path_buf);
        let thread = std::thread::Builder::new()
            .name("epas-gui-file-dialog".into())
            .spawn(move || {
                let mut dialog = rfd::FileDialog::new().set_title(purpose.title());
                if let Some(s) = &suggested {
                    if let Some(dir) = s.parent().filter(|d| d.is_dir()) {
                        dialog = dialog.set_directory(dir);
                    }
                    if let Some(name) = s.file_name() {
                        dialog = dialog.set_file_name(name.to_string_lossy());
                    }
                }
                let path = match purpose {
                    DialogPurpose::OpenPreset | DialogPurpose::OpenBaseline => dialog
                        .add_filter("epas-tuner preset", &["json"])
                        .add_filter("all files", &["*"])
                        .pick_file(),
                    DialogPurpose::SavePresetAs => dialog
                        .add_filter("epas-tuner preset", &["json"])
                        .save_file(),
                    DialogPurpose::ExportEvaluationJson => {
                        dialog.add_filter("JSON", &["json"]).save_file()
                    }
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
                };
                // The receiver lives as long as the app; a send can only fail while it quits.
                let _ = tx.send(DialogAnswer { purpose, path });
                ctx.request_repaint();
            })
            .map_err(|e| format!("could not start the file dialog: {e}"))?;
        self.open = Some(purpose);
        self.thread = Some(thread);
        Ok(())
    }

    /// The answer of the open dialog once it is closed; an error when its thread died without
    /// one (the dialog is then closed, and the next request opens a new one).
    pub fn poll(&mut self) -> Option<Result<DialogAnswer, String>> {
        if let Ok(answer) = self.rx.try_recv() {
            self.open = None;
            self.thread = None;
            return Some(Ok(answer));
        }
        let finished = self.thread.as_ref().is_some_and(|t| t.is_finished());
        if !finished {
            return None;
        }
        // The thread may have sent its answer just before it ended.
        if let Ok(answer) = self.rx.try_recv() {
            self.open = None;
            self.thread = None;
            return Some(Ok(answer));
        }
        let purpose = self.open.take();
        let why = match self.thread.take().map(std::thread::JoinHandle::join) {
            Some(Err(panic)) => panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_string()),
            _ => "it ended without an answer".to_string(),
        };
        Some(Err(format!(
            "The file dialog{} failed ({why}); try again.",
            purpose.map_or(String::new(), |p| format!(" \"{}\"", p.title()))
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dialog_thread_that_dies_is_reported_and_the_next_dialog_opens() {
        let mut dialogs = FileDialogs::new(false);
        // What `request` leaves behind when the native dialog then panics on its thread.
        dialogs.open = Some(DialogPurpose::OpenPreset);
        dialogs.thread = Some(std::thread::spawn(|| panic!("native dialog crashed")));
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
