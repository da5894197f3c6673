//! The window's frame around the views: the menu bar, the status bar, the autosave restore
//! banner and the quit prompt. Drawing only; what a click does is a [`Session`] call or a
//! file dialog request.
//!
//! [`Session`]: crate::session::Session

use std::path::Path;

use super::{QuitState, TunerApp};
use crate::files::DialogPurpose;
use crate::session::files::file_name;

impl TunerApp {
    pub(super) fn menu_bar_ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| self.file_menu_ui(ui, &ctx));
            ui.menu_button("Edit", |ui| self.edit_menu_ui(ui));
            ui.menu_button("Baseline", |ui| self.baseline_menu_ui(ui, &ctx));
            ui.menu_button("View", |ui| {
                let state = self.session.persisted_mut();
                ui.checkbox(&mut state.show_parameter_panel, "Parameter panel");
                ui.checkbox(&mut state.show_messages_panel, "Messages panel");
            });
            ui.separator();
            if ui
                .add_enabled(self.session.can_undo(), egui::Button::new("Undo"))
                .on_hover_text("Undo (Ctrl+Z)")
                .clicked()
            {
                self.session.undo();
            }
            if ui
                .add_enabled(self.session.can_redo(), egui::Button::new("Redo"))
                .on_hover_text("Redo (Ctrl+Shift+Z)")
                .clicked()
            {
                self.session.redo();
            }
        });
    }

    /// File: presets, measurements, calibrations, exports, quit.
    fn file_menu_ui(&mut self, ui: &mut egui::Ui, ctx: &egui::Context) {
        let dialog_free = !self.files.is_open();
        if ui
            .add_enabled(dialog_free, egui::Button::new("Open preset…"))
            .clicked()
        {
            self.request_dialog(DialogPurpose::OpenPreset, ctx);
        }
        ui.menu_button("Recent files", |ui| self.recent_files_ui(ui));
        if ui.button("Save preset").clicked() {
            self.save_action(ctx);
        }
        if ui
            .add_enabled(dialog_free, egui::Button::new("Save preset as…"))
            .clicked()
        {
            self.request_dialog(DialogPurpose::SavePresetAs, ctx);
        }
        ui.separator();
        if ui
            .add_enabled(dialog_free, egui::Button::new("Open measurement…"))
            .on_hover_text("a measured run (CSV, or MDF4 .mf4/.mdf) to set beside its case")
            .clicked()
        {
            self.request_dialog(DialogPurpose::OpenMeasurement, ctx);
        }
        if ui
            .add_enabled(
                self.session.measurement().is_some() || self.session.is_loading_measurement(),
                egui::Button::new("Close measurement"),
            )
            .clicked()
        {
            self.session.close_measurement();
            ui.close();
        }
        ui.separator();
        if ui
            .add_enabled(dialog_free, egui::Button::new("Export calibration (DCM)…"))
            .on_hover_text("the ECU tables and gains as DCM 2.0, for INCA and CANape")
            .clicked()
        {
            self.request_dialog(DialogPurpose::ExportDcm, ctx);
        }
        if ui
            .add_enabled(dialog_free, egui::Button::new("Import calibration (DCM)…"))
            .on_hover_text(
                "apply a DCM file's characteristics that the preset's calibration names map",
            )
            .clicked()
        {
            self.request_dialog(DialogPurpose::ImportDcm, ctx);
        }
        ui.separator();
        self.export_items_ui(ui, ctx, dialog_free);
        ui.separator();
        if ui.button("Quit").clicked() {
            if self.request_quit() {
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            }
            ui.close();
        }
    }

    /// File → Recent files: each opens its preset.
    fn recent_files_ui(&mut self, ui: &mut egui::Ui) {
        let recent = &self.session.persisted().recent_files;
        if recent.is_empty() {
            ui.weak("No recent files.");
        }
        let mut chosen = None;
        for path in recent {
            if ui
                .button(path.display().to_string())
                .on_hover_text("open this preset")
                .clicked()
            {
                chosen = Some(path.clone());
            }
        }
        if let Some(path) = chosen {
            self.session.open_preset(&path);
            ui.close();
        }
    }

    /// The exports of the latest full evaluation (off until there is one).
    fn export_items_ui(&mut self, ui: &mut egui::Ui, ctx: &egui::Context, dialog_free: bool) {
        let has_full = self.session.full_result().is_some();
        if ui
            .add_enabled(
                has_full && dialog_free,
                egui::Button::new("Export evaluation as JSON…"),
            )
            .clicked()
        {
            self.request_dialog(DialogPurpose::ExportEvaluationJson, ctx);
        }
        if ui
            .add_enabled(
                has_full && dialog_free,
                egui::Button::new("Export traces as CSV…"),
            )
            .clicked()
        {
            self.request_dialog(DialogPurpose::ExportTracesCsv, ctx);
        }
    }

    fn edit_menu_ui(&mut self, ui: &mut egui::Ui) {
        if ui
            .add_enabled(self.session.can_undo(), egui::Button::new("Undo (Ctrl+Z)"))
            .clicked()
        {
            self.session.undo();
        }
        if ui
            .add_enabled(
                self.session.can_redo(),
                egui::Button::new("Redo (Ctrl+Shift+Z)"),
            )
            .clicked()
        {
            self.session.redo();
        }
    }

    fn baseline_menu_ui(&mut self, ui: &mut egui::Ui, ctx: &egui::Context) {
        if ui.button("Pin the current setup as baseline").clicked() {
            self.session.pin_baseline();
            ui.close();
        }
        if ui.button("Pin a preset file as baseline…").clicked() {
            self.request_dialog(DialogPurpose::OpenBaseline, ctx);
            ui.close();
        }
        if ui.button("Reset baseline to the loaded preset").clicked() {
            self.session.reset_baseline();
            ui.close();
        }
    }

    pub(super) fn status_bar_ui(&mut self, ui: &mut egui::Ui) {
        let session = &self.session;
        ui.horizontal(|ui| {
            let dirty = if session.has_unsaved_changes() {
                " (modified)"
            } else {
                ""
            };
            let file = session
                .preset_path()
                .map_or_else(|| "embedded preset".to_string(), file_name);
            ui.label(format!("{} — {file}{dirty}", session.setup().name))
                .on_hover_text(if dirty.is_empty() {
                    "no unsaved changes"
                } else {
                    "unsaved changes (autosaved)"
                });
            ui.separator();
            ui.label(format!("Baseline: {}", session.baseline_label()));
            ui.separator();
            let invalid = session.invalid_edit();
            if !invalid.is_empty() {
                let problems: Vec<String> = invalid
                    .iter()
                    .map(|p| format!("{}: expected {}, found {}", p.path, p.expected, p.found))
                    .collect();
                ui.colored_label(
                    ui.visuals().error_fg_color,
                    format!(
                        "Edit not valid ({}): showing the last valid setup's results",
                        invalid.len()
                    ),
                )
                .on_hover_text(problems.join("\n"));
                ui.separator();
            }
            evaluation_status_ui(ui, session.status());
            if session.is_evaluating_baseline() {
                ui.separator();
                ui.spinner();
                ui.label("Evaluating the baseline…");
            }
            if session.optimise().is_running() {
                ui.separator();
                ui.label(format!(
                    "Optimising: {}",
                    session.optimise().progress_summary()
                ));
            }
        });
    }

    pub(super) fn restore_banner_ui(&mut self, ui: &mut egui::Ui) {
        let Some(offer) = self.session.restore_offer() else {
            return;
        };
        let from = offer
            .preset_path
            .as_deref()
            .map_or_else(|| "the embedded preset".to_string(), file_name);
        let mut choice = None;
        ui.horizontal(|ui| {
            ui.colored_label(
                ui.visuals().warn_fg_color,
                format!(
                    "An autosaved working setup \"{}\" (from {from}) differs from the loaded one.",
                    offer.setup.name
                ),
            );
            if ui.button("Restore autosave").clicked() {
                choice = Some(true);
            }
            if ui.button("Discard autosave").clicked() {
                choice = Some(false);
            }
        });
        match choice {
            Some(true) => self.session.restore_autosave(),
            Some(false) => self.session.discard_autosave(),
            None => {}
        }
    }

    pub(super) fn quit_prompt_ui(&mut self, ctx: &egui::Context) {
        if self.quit != QuitState::Prompting {
            return;
        }
        let mut choice: Option<&str> = None;
        let has_file = self.session.preset_path().is_some();
        let modal = egui::Modal::new(egui::Id::unique("quit-prompt")).show(ctx, |ui| {
            ui.heading("Unsaved changes");
            ui.label("The working setup has changes that are not saved to a preset file.");
            ui.horizontal(|ui| {
                let save_label = if has_file {
                    "Save and quit"
                } else {
                    "Save as… and quit"
                };
                if ui.button(save_label).clicked() {
                    choice = Some("save");
                }
                if ui.button("Quit without saving").clicked() {
                    choice = Some("discard");
                }
                if ui.button("Cancel").clicked() {
                    choice = Some("cancel");
                }
            });
        });
        if modal.should_close() && choice.is_none() {
            choice = Some("cancel");
        }
        match choice {
            Some("save") => match self.session.preset_path().map(Path::to_path_buf) {
                Some(path) => {
                    if self.session.save_preset_to(&path) {
                        self.quit = QuitState::Confirmed;
                        ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                    }
                }
                None => {
                    self.quit = QuitState::SavingThenQuit;
                    self.request_dialog(DialogPurpose::SavePresetAs, ctx);
                }
            },
            Some("discard") => {
                self.session.discard_changes();
                self.quit = QuitState::Confirmed;
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            }
            Some(_) => self.quit = QuitState::Idle,
            None => {}
        }
    }
}

/// The evaluation's progress, its failure, or how long the last one took.
fn evaluation_status_ui(ui: &mut egui::Ui, status: &crate::session::EvalStatus) {
    match (status.pass, &status.error) {
        (Some(pass), _) => {
            ui.spinner();
            let detail = if status.total > 0 {
                format!(
                    "{}: {}/{} cases (last {})",
                    pass.label(),
                    status.done,
                    status.total,
                    status.last_case
                )
            } else {
                format!("{}: running…", pass.label())
            };
            ui.label(detail);
        }
        (None, Some(error)) => {
            ui.colored_label(ui.visuals().error_fg_color, "Evaluation failed")
                .on_hover_text(error.as_str());
        }
        (None, None) => {
            let text = status.last_wall_ms.map_or_else(
                || "Not evaluated yet".to_string(),
                |ms| format!("Up to date ({ms:.0} ms)"),
            );
            ui.label(text);
        }
    }
}
