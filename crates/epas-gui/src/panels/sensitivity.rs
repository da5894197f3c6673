//! The sensitivity view: the seed paper's Figure 12 table (normalised one-at-a-time
//! sensitivity of every metric to every chosen parameter), coloured by sign and size, run in
//! the background from a button (the session runs it: [`SensitivityState`]).

use crate::backend::TunableParam;
use crate::session::Session;
/// The sensitivity table's state lives in the session.
pub use crate::session::sensitivity::SensitivityState;

/// A diverging colour: blue for negative, red for positive, stronger with |s| (saturating at 1).
/// The paper's Figure 12 scale: no colour at 0 %, full colour at 15 % and above.
fn sensitivity_colour(change_pct: f64) -> egui::Color32 {
    let strength = (change_pct.abs() / 15.0).min(1.0) as f32;
    egui::Color32::TRANSPARENT
        .lerp_to_gamma(egui::Color32::from_rgb(220, 60, 50), 0.05 + 0.95 * strength)
}

/// The controls and the table.
pub fn sensitivity_view_ui(ui: &mut egui::Ui, session: &mut Session, selected_curve: usize) {
    ui.heading("Sensitivity (as the paper's Figure 12)");
    ui.label(
        "One parameter at a time is raised by the relative step; each cell is the normalised \
         sensitivity (ΔM/M)/(ΔP/P). Red: the metric rises with the parameter, blue: it falls.",
    );
    let (state, setup) = session.sensitivity_editor();
    let running = state.is_running();
    for (param, on) in &mut state.params {
        if let TunableParam::BstA { curve } | TunableParam::BstB { curve } = param
            && !running
        {
            *curve = selected_curve;
        }
        ui.add_enabled(!running, egui::Checkbox::new(on, param.label(setup)));
    }
    ui.horizontal(|ui| {
        let label = ui.label("Points per parameter [-]");
        ui.add_enabled(
            !running,
            egui::DragValue::new(&mut state.steps)
                .range(2..=21)
                .speed(0.1),
        )
        .labelled_by(label.id);
    });
    ui.horizontal(|ui| {
        if ui
            .add_enabled(!running, egui::Button::new("Run sensitivity"))
            .clicked()
        {
            session.start_sensitivity();
        }
        if ui
            .add_enabled(running, egui::Button::new("Stop sensitivity"))
            .clicked()
        {
            session.stop_sensitivity();
        }
        if running {
            ui.spinner();
            let (done, total) = session.sensitivity().progress;
            ui.label(format!("Sensitivity: {done}/{total} evaluations"));
        }
    });
    sensitivity_table_ui(ui, session.sensitivity());
}

/// The table of the last finished sweep, or a hint to run one.
fn sensitivity_table_ui(ui: &mut egui::Ui, state: &SensitivityState) {
    ui.separator();
    let Some(table) = &state.table else {
        ui.weak("No sensitivity table yet: press \"Run sensitivity\".");
        return;
    };
    egui::ScrollArea::both()
        .id_salt("sensitivity-scroll")
        .show(ui, |ui| {
            egui::Grid::new("sensitivity-grid")
                .striped(true)
                .spacing([6.0, 2.0])
                .show(ui, |ui| {
                    ui.strong("metric");
                    for label in &table.param_labels {
                        ui.strong(label);
                    }
                    ui.end_row();
                    for (row, (id, name, unit)) in table.metrics.iter().enumerate() {
                        ui.label(format!("{id} {name} [{unit}]"));
                        for col in 0..table.param_labels.len() {
                            let value = table
                                .values
                                .get(row)
                                .and_then(|r| r.get(col))
                                .copied()
                                .flatten();
                            match value {
                                Some(s) => {
                                    egui::Frame::new()
                                        .fill(sensitivity_colour(s))
                                        .inner_margin(egui::Margin::symmetric(6, 1))
                                        .show(ui, |ui| {
                                            ui.label(format!("{s:.1} %"));
                                        });
                                }
                                None => {
                                    ui.weak("n/a").on_hover_text(
                                        "refused somewhere in the sweep, or the metric changes sign",
                                    );
                                }
                            }
                        }
                        ui.end_row();
                    }
                });
        });
}
