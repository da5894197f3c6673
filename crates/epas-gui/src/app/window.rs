//! The parts of the main window (menu and status bars, restore banner, parameter panel, central
//! views, quit prompt): drawing only; state changes go through [`TunerApp`]'s methods.

use super::*;

impl TunerApp {
    // ----- parts of the window ----------------------------------------------------------------

    pub(super) fn menu_bar_ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                let dialog_free = !self.files.is_open();
                if ui
                    .add_enabled(dialog_free, egui::Button::new("Open preset…"))
                    .clicked()
                {
                    self.request_dialog(DialogPurpose::OpenPreset, &ctx);
                }
                ui.menu_button("Recent files", |ui| {
                    if self.state.recent_files.is_empty() {
                        ui.weak("No recent files.");
                    }
                    let mut chosen = None;
                    for path in &self.state.recent_files {
                        if ui
                            .button(path.display().to_string())
                            .on_hover_text("open this preset")
                            .clicked()
                        {
                            chosen = Some(path.clone());
                        }
                    }
                    if let Some(path) = chosen {
                        self.open_preset(&path);
                        ui.close();
                    }
                });
                if ui.button("Save preset").clicked() {
                    self.save_action(&ctx);
                }
                if ui
                    .add_enabled(dialog_free, egui::Button::new("Save preset as…"))
                    .clicked()
                {
                    self.request_dialog(DialogPurpose::SavePresetAs, &ctx);
                }
                ui.separator();
                if ui
                    .add_enabled(dialog_free, egui::Button::new("Open measurement…"))
                    .on_hover_text("a measured run (CSV, or MDF4 .mf4/.mdf) to set beside its case")
                    .clicked()
                {
                    self.request_dialog(DialogPurpose::OpenMeasurement, &ctx);
                }
                if ui
                    .add_enabled(
                        self.measurement.is_some() || self.is_loading_measurement(),
                        egui::Button::new("Close measurement"),
                    )
                    .clicked()
                {
                    self.close_measurement();
                    ui.close();
                }
                ui.separator();
                if ui
                    .add_enabled(dialog_free, egui::Button::new("Export calibration (DCM)…"))
                    .on_hover_text("the ECU tables and gains as DCM 2.0, for INCA and CANape")
                    .clicked()
                {
                    self.request_dialog(DialogPurpose::ExportDcm, &ctx);
                }
                if ui
                    .add_enabled(dialog_free, egui::Button::new("Import calibration (DCM)…"))
                    .on_hover_text(
                        "apply a DCM file's characteristics that the preset's calibration names map",
                    )
                    .clicked()
                {
                    self.request_dialog(DialogPurpose::ImportDcm, &ctx);
                }
                ui.separator();
                let has_full = self.full_result.is_some();
                if ui
                    .add_enabled(
                        has_full && dialog_free,
                        egui::Button::new("Export evaluation as JSON…"),
                    )
                    .clicked()
                {
                    self.request_dialog(DialogPurpose::ExportEvaluationJson, &ctx);
                }
                if ui
                    .add_enabled(
                        has_full && dialog_free,
                        egui::Button::new("Export traces as CSV…"),
                    )
                    .clicked()
                {
                    self.request_dialog(DialogPurpose::ExportTracesCsv, &ctx);
                }
                ui.separator();
                if ui.button("Quit").clicked() {
                    if self.request_quit() {
                        ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                    }
                    ui.close();
                }
            });
            ui.menu_button("Edit", |ui| {
                if ui
                    .add_enabled(self.undo.can_undo(), egui::Button::new("Undo (Ctrl+Z)"))
                    .clicked()
                {
                    self.undo();
                }
                if ui
                    .add_enabled(
                        self.undo.can_redo(),
                        egui::Button::new("Redo (Ctrl+Shift+Z)"),
                    )
                    .clicked()
                {
                    self.redo();
                }
            });
            ui.menu_button("Baseline", |ui| {
                if ui.button("Pin the current setup as baseline").clicked() {
                    self.pin_baseline();
                    ui.close();
                }
                if ui.button("Pin a preset file as baseline…").clicked() {
                    self.request_dialog(DialogPurpose::OpenBaseline, &ctx);
                    ui.close();
                }
                if ui.button("Reset baseline to the loaded preset").clicked() {
                    self.reset_baseline();
                    ui.close();
                }
            });
            ui.menu_button("View", |ui| {
                ui.checkbox(&mut self.state.show_parameter_panel, "Parameter panel");
                ui.checkbox(&mut self.state.show_messages_panel, "Messages panel");
            });
            ui.separator();
            if ui
                .add_enabled(self.undo.can_undo(), egui::Button::new("Undo"))
                .on_hover_text("Undo (Ctrl+Z)")
                .clicked()
            {
                self.undo();
            }
            if ui
                .add_enabled(self.undo.can_redo(), egui::Button::new("Redo"))
                .on_hover_text("Redo (Ctrl+Shift+Z)")
                .clicked()
            {
                self.redo();
            }
        });
    }

    pub(super) fn status_bar_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let dirty = if self.has_unsaved_changes() {
                " (modified)"
            } else {
                ""
            };
            let file = self
                .preset_path
                .as_deref()
                .map_or_else(|| "embedded preset".to_string(), file_name);
            ui.label(format!("{} — {file}{dirty}", self.setup.name))
                .on_hover_text(if dirty.is_empty() {
                    "no unsaved changes"
                } else {
                    "unsaved changes (autosaved)"
                });
            ui.separator();
            ui.label(format!("Baseline: {}", self.baseline.label));
            ui.separator();
            if !self.invalid.is_empty() {
                let problems: Vec<String> = self
                    .invalid
                    .iter()
                    .map(|p| format!("{}: expected {}, found {}", p.path, p.expected, p.found))
                    .collect();
                ui.colored_label(
                    ui.visuals().error_fg_color,
                    format!(
                        "Edit not valid ({}): showing the last valid setup's results",
                        self.invalid.len()
                    ),
                )
                .on_hover_text(problems.join("\n"));
                ui.separator();
            }
            match (self.status.pass, &self.status.error) {
                (Some(pass), _) => {
                    ui.spinner();
                    let detail = if self.status.total > 0 {
                        format!(
                            "{}: {}/{} cases (last {})",
                            pass.label(),
                            self.status.done,
                            self.status.total,
                            self.status.last_case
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
                    let text = self.status.last_wall_ms.map_or_else(
                        || "Not evaluated yet".to_string(),
                        |ms| format!("Up to date ({ms:.0} ms)"),
                    );
                    ui.label(text);
                }
            }
            if self.baseline_worker.is_running() {
                ui.separator();
                ui.spinner();
                ui.label("Evaluating the baseline…");
            }
            if self.optimise.is_running() {
                ui.separator();
                ui.label(format!("Optimising: {}", self.optimise.progress_summary()));
            }
        });
    }

    pub(super) fn restore_banner_ui(&mut self, ui: &mut egui::Ui) {
        let Some(offer) = &self.restore_offer else {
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
            Some(true) => {
                if let Some(offer) = self.restore_offer.take() {
                    // Restoring is an edit of the loaded setup: undoable, and it stays unsaved.
                    self.setup = offer.setup;
                    if offer.preset_path.is_some() && self.preset_path.is_none() {
                        self.preset_path = offer.preset_path;
                    }
                }
            }
            Some(false) => {
                self.restore_offer = None;
                if let Err(e) = Autosave::remove(&self.paths.autosave_file) {
                    self.messages.error(e);
                }
            }
            None => {}
        }
    }

    pub(super) fn parameter_panel_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Parameters");
        // Problems of fields this panel does not edit (a preset opened with them cannot be,
        // since loading validates; kept so no problem can be invisible).
        let elsewhere: Vec<&Problem> = self
            .invalid
            .iter()
            .filter(|p| !PANEL_SECTIONS.iter().any(|prefix| under(&p.path, prefix)))
            .collect();
        problems_ui(ui, &elsewhere);
        let invalid = std::mem::take(&mut self.invalid);
        let section = |prefix: &str| -> Vec<&Problem> {
            invalid.iter().filter(|p| under(&p.path, prefix)).collect()
        };
        egui::CollapsingHeader::new("Basic steering torque (BST)")
            .id_salt("bst-section")
            .default_open(true)
            .show(ui, |ui| {
                problems_ui(ui, &section("ecu.bst"));
                bst_editor_ui(
                    ui,
                    &mut self.setup,
                    Some(&self.baseline.setup),
                    &mut self.state.selected_curve,
                    &mut self.bst_plot,
                );
            });
        egui::CollapsingHeader::new("Active return")
            .id_salt("ar-section")
            .default_open(true)
            .show(ui, |ui| {
                problems_ui(ui, &section("ecu.active_return"));
                active_return_ui(ui, &mut self.setup.ecu.active_return)
            });
        egui::CollapsingHeader::new("Active damping")
            .id_salt("ad-section")
            .default_open(true)
            .show(ui, |ui| {
                problems_ui(ui, &section("ecu.active_damping"));
                active_damping_ui(ui, &mut self.setup.ecu.active_damping)
            });
        egui::CollapsingHeader::new("Friction compensation")
            .id_salt("fc-section")
            .default_open(true)
            .show(ui, |ui| {
                problems_ui(ui, &section("ecu.friction_compensation"));
                friction_compensation_ui(ui, &mut self.setup.ecu.friction_compensation)
            });
        egui::CollapsingHeader::new("Inertia compensation")
            .id_salt("ic-section")
            .default_open(true)
            .show(ui, |ui| {
                problems_ui(ui, &section("ecu.inertia_compensation"));
                inertia_compensation_ui(ui, &mut self.setup.ecu.inertia_compensation)
            });
        egui::CollapsingHeader::new("Stability compensator")
            .id_salt("comp-section")
            .show(ui, |ui| {
                problems_ui(ui, &section("ecu.compensator"));
                compensator_ui(ui, &mut self.setup.ecu.compensator)
            });
        problems_ui(ui, &section("vehicle"));
        vehicle_ui(ui, &mut self.setup.vehicle);
        problems_ui(ui, &section("steering"));
        steering_ui(ui, &mut self.setup.steering);
        self.invalid = invalid;
    }

    pub(super) fn central_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            ui.selectable_value(&mut self.state.view, MainView::Feel, "Feel");
            ui.selectable_value(&mut self.state.view, MainView::Response, "Response");
            ui.selectable_value(&mut self.state.view, MainView::Optimise, "Optimisation");
            ui.selectable_value(&mut self.state.view, MainView::Sensitivity, "Sensitivity");
            ui.separator();
            let friction = self.friction_feel().map_or_else(
                || format!("{FRICTION_FEEL_LABEL} –"),
                |v| format!("{FRICTION_FEEL_LABEL} {} N·m", format_value(v)),
            );
            ui.label(friction);
            if let Some(cost) = self.full_result.as_ref().and_then(|r| r.evaluation.cost) {
                ui.separator();
                ui.label(format!("Cost J: {}", format_value(cost)));
            }
        });
        ui.separator();
        let baseline_plots = self.baseline.result.as_ref().map(|r| r.plots.clone());
        let baseline_evaluation: Option<Arc<Evaluation>> =
            self.baseline.result.as_ref().map(|r| r.evaluation.clone());
        let measured_plots = self.measurement.as_ref().map(|m| &m.loaded.plots);
        let measured_markers = self.correlation().map(|c| &c.markers);
        let loading = self.is_loading_measurement();
        let correlation_view = (self.measurement.is_some() || loading).then(|| CorrelationView {
            label: self.measurement.as_ref().map(|m| m.loaded.label.as_str()),
            case: self.measurement.as_ref().map_or("", |m| m.loaded.case_id()),
            correlation: self.correlation(),
            problem: self.measurement.as_ref().and_then(|m| m.problem.as_deref()),
            loading,
        });
        let mut robustness_samples = self.robustness.samples;
        let mut robustness_action = None;
        match self.state.view {
            MainView::Feel => {
                egui::ScrollArea::vertical()
                    .id_salt("feel-scroll")
                    .show(ui, |ui| {
                        // The bars' names, bars and values need more width than the loop.
                        let spacing = ui.spacing().item_spacing.x;
                        let width = ui.available_width() - spacing;
                        let plot_width = (0.42 * width).max(200.0);
                        ui.horizontal_top(|ui| {
                            let top_down = egui::Layout::top_down(egui::Align::Min);
                            ui.allocate_ui_with_layout(
                                egui::vec2(plot_width, 0.0),
                                top_down,
                                |ui| {
                                    ui.set_width(plot_width);
                                    hysteresis_plot_ui(
                                        ui,
                                        &self.plots,
                                        baseline_plots.as_deref(),
                                        measured_plots,
                                        420.0,
                                    );
                                    if let Some(view) = &correlation_view {
                                        ui.separator();
                                        correlation_ui(ui, view);
                                    }
                                },
                            );
                            ui.allocate_ui_with_layout(
                                egui::vec2((width - plot_width).max(200.0), 0.0),
                                top_down,
                                |ui| {
                                    robustness_action = robustness_controls_ui(
                                        ui,
                                        &self.robustness,
                                        &mut robustness_samples,
                                        &self.setup,
                                    );
                                    let whiskers = self.robustness.whiskers(&self.setup);
                                    metric_bars_ui(
                                        ui,
                                        &self.metrics,
                                        baseline_evaluation.as_deref(),
                                        measured_markers,
                                        whiskers,
                                        &self.setup.targets,
                                    );
                                },
                            );
                        });
                        ui.separator();
                        ramp_plots_ui(
                            ui,
                            &self.plots,
                            baseline_plots.as_deref(),
                            measured_plots,
                            220.0,
                        );
                    });
            }
            MainView::Response => {
                egui::ScrollArea::vertical()
                    .id_salt("response-scroll")
                    .show(ui, |ui| {
                        frequency_response_ui(ui, &self.plots, baseline_plots.as_deref(), 180.0);
                        ui.separator();
                        swd_plot_ui(ui, &self.plots, baseline_plots.as_deref(), 260.0);
                    });
            }
            MainView::Optimise => {
                let names: Vec<(String, String)> = self
                    .metrics
                    .iter()
                    .map(|m| (m.result.id.clone(), m.result.name.clone()))
                    .collect();
                let runner = self.backend.study.clone();
                egui::ScrollArea::vertical()
                    .id_salt("optimise-scroll")
                    .show(ui, |ui| {
                        optimise_view_ui(
                            ui,
                            &mut self.optimise,
                            &mut self.setup,
                            self.state.selected_curve,
                            &names,
                            &runner,
                            &mut self.messages,
                        );
                    });
            }
            MainView::Sensitivity => {
                let runner = self.backend.sensitivity.clone();
                sensitivity_view_ui(
                    ui,
                    &mut self.sensitivity,
                    &self.setup,
                    self.state.selected_curve,
                    &runner,
                    &mut self.messages,
                );
            }
        }
        self.robustness.samples = robustness_samples;
        match robustness_action {
            Some(RobustnessAction::Run) => {
                if let Err(e) = self.start_robustness(robustness_samples, ui.ctx()) {
                    self.messages.error(e);
                }
            }
            Some(RobustnessAction::Stop) => self.robustness.stop(),
            None => {}
        }
    }

    pub(super) fn quit_prompt_ui(&mut self, ctx: &egui::Context) {
        if self.quit != QuitState::Prompting {
            return;
        }
        let mut choice: Option<&str> = None;
        let modal = egui::Modal::new(egui::Id::unique("quit-prompt")).show(ctx, |ui| {
            ui.heading("Unsaved changes");
            ui.label("The working setup has changes that are not saved to a preset file.");
            ui.horizontal(|ui| {
                let save_label = if self.preset_path.is_some() {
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
            Some("save") => match self.preset_path.clone() {
                Some(path) => {
                    if self.save_preset_to(&path) {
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
                self.autosave_due = None;
                if let Err(e) = Autosave::remove(&self.paths.autosave_file) {
                    self.messages.error(e);
                }
                // Nothing unsaved is kept on purpose: the user chose to discard.
                self.saved_setup = self.setup.clone();
                self.quit = QuitState::Confirmed;
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            }
            Some(_) => self.quit = QuitState::Idle,
            None => {}
        }
    }
}

/// The path prefixes of the parameter panel's sections, in drawing order.
const PANEL_SECTIONS: [&str; 8] = [
    "ecu.bst",
    "ecu.active_return",
    "ecu.active_damping",
    "ecu.friction_compensation",
    "ecu.inertia_compensation",
    "ecu.compensator",
    "vehicle",
    "steering",
];

/// True when `path` is `prefix` or a field or element inside it.
fn under(path: &str, prefix: &str) -> bool {
    path.strip_prefix(prefix)
        .is_some_and(|rest| rest.is_empty() || rest.starts_with(['.', '[']))
}

/// An invalid edit's problems, in the error colour, where the field is edited.
fn problems_ui(ui: &mut egui::Ui, problems: &[&Problem]) {
    for p in problems {
        ui.colored_label(
            ui.visuals().error_fg_color,
            format!(
                "Invalid: {}: expected {}, found {}",
                p.path, p.expected, p.found
            ),
        );
    }
}
