//! File → Export calibration (DCM)… and Import calibration (DCM)…: the working setup's ECU
//! tables and gains written for INCA / CANape, and a DCM file applied to the working setup as
//! one undoable change (the CLI's `dcm export` / `dcm import`, through
//! `epas_io::calibration`).

use super::*;
use epas_io::calibration::{export_setup, import_into, parse_dcm, write_dcm};

impl TunerApp {
    /// Writes the working setup's calibration as DCM 2.0 to `path` (atomically).
    pub fn export_dcm_to(&mut self, path: &Path) {
        let file = match export_setup(&self.setup) {
            Ok(f) => f,
            Err(e) => {
                self.messages
                    .error(format!("Could not export the calibration: {e}"));
                return;
            }
        };
        match super::super::backend::write_atomic(path, write_dcm(&file).as_bytes()) {
            Ok(()) => self.messages.info(format!(
                "Exported {} characteristics to {} (DCM 2.0).",
                file.blocks.len(),
                path.display()
            )),
            Err(e) => self
                .messages
                .error(format!("Could not export the calibration: {e}")),
        }
    }

    /// Applies the characteristics of the DCM file at `path` that the setup's `calibration`
    /// names map, as one undoable change of the working setup; reports the applied and the
    /// unknown ones. A file that does not parse or fit leaves the setup as it is.
    pub fn import_dcm_from(&mut self, path: &Path) {
        let label = path.display().to_string();
        let imported = std::fs::read(path)
            .map_err(|e| format!("{label}: cannot read the DCM file: {e}"))
            .and_then(|bytes| parse_dcm(&bytes, &label).map_err(|e| e.to_string()))
            .and_then(|file| {
                import_into(&self.setup, &file, &label)
                    .map(|import| (import, file.blocks.len()))
                    .map_err(|e| e.to_string())
            });
        let (import, total) = match imported {
            Ok(i) => i,
            Err(e) => {
                self.messages
                    .error(format!("Could not import the calibration: {e}"));
                return;
            }
        };
        let mut text = format!(
            "Imported {} of the {total} characteristics of {}",
            import.applied.len(),
            file_name(path)
        );
        if !import.applied.is_empty() {
            let names: Vec<&str> = import.applied.iter().map(|a| a.name.as_str()).collect();
            text.push_str(&format!(": {}", names.join(", ")));
        }
        text.push('.');
        if !import.unknown.is_empty() {
            let names: Vec<&str> = import.unknown.iter().map(|u| u.name.as_str()).collect();
            text.push_str(&format!(
                " Not among the calibration names, left out: {}.",
                names.join(", ")
            ));
        }
        if !import.notes.is_empty() {
            text.push_str(&format!(
                " Skipped {} blocks (see `epas-tuner dcm import`).",
                import.notes.len()
            ));
        }
        text.push_str(" Undo returns to the previous setup.");
        if import.setup == self.setup {
            self.messages
                .info(format!("{text} The setup did not change."));
            return;
        }
        self.undo.close_step();
        self.undo.record_change(&self.setup);
        self.undo.close_step();
        self.setup = import.setup;
        self.setup_replaced = true;
        self.autosave_due = Some(Instant::now() + AUTOSAVE_DELAY);
        self.messages.info(text);
        self.submit_evaluation(None);
    }
}
