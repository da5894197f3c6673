//! Native file dialogs (rfd) and exports. A dialog runs on its own thread and posts the chosen
//! path back over a channel, so it never blocks the UI thread. With dialogs disabled (tests),
//! a request is only recorded. Exports are written atomically.

use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, Receiver, Sender};

use crate::evaluation::Evaluation;

use super::backend::{FileError, write_atomic};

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
}

impl DialogPurpose {
    fn title(self) -> &'static str {
        match self {
            DialogPurpose::OpenPreset => "Open preset",
            DialogPurpose::SavePresetAs => "Save preset as",
            DialogPurpose::ExportEvaluationJson => "Export evaluation as JSON",
            DialogPurpose::ExportTracesCsv => "Choose a folder for the trace CSV files",
            DialogPurpose::OpenBaseline => "Open a preset as the baseline",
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
        std::thread::Builder::new()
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
                };
                let _ = tx.send(DialogAnswer { purpose, path });
                ctx.request_repaint();
            })
            .map_err(|e| format!("could not start the file dialog: {e}"))?;
        self.open = Some(purpose);
        Ok(())
    }

    /// The answer of the open dialog, once it is closed.
    pub fn poll(&mut self) -> Option<DialogAnswer> {
        let answer = self.rx.try_recv().ok()?;
        self.open = None;
        Some(answer)
    }
}

/// Writes the evaluation as the JSON object of the CLI's `evaluate --json`.
pub fn export_evaluation_json(path: &Path, evaluation: &Evaluation) -> Result<(), FileError> {
    let text = serde_json::to_string_pretty(evaluation).map_err(|e| FileError::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    write_atomic(path, text.as_bytes())
}

/// Writes one `<case id>.csv` per case with a trace into `dir`. Returns the number written.
pub fn export_traces_csv(dir: &Path, evaluation: &Evaluation) -> Result<usize, FileError> {
    let mut written = 0;
    for case in &evaluation.cases {
        let Some(trace) = &case.trace else { continue };
        let safe_name: String = case
            .id
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        write_atomic(
            &dir.join(format!("{safe_name}.csv")),
            trace.to_csv().as_bytes(),
        )?;
        written += 1;
    }
    Ok(written)
}
