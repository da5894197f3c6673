//! The vehicle and steering hardware parameters: collapsible sections (closed by default) of
//! labelled drag values, one row per field that the parameter table
//! ([`epas_core::setup::param_table`]) gives a GUI range, in the table's order, with its
//! label, unit and range from there.

use epas_core::setup::Setup;
use epas_core::setup::param_table::{Param, gui_params};

use super::drag_row_ui;

/// A striped two-column grid of one drag row per parameter.
fn field_grid_ui<'p>(
    ui: &mut egui::Ui,
    id: &str,
    setup: &mut Setup,
    rows: impl Iterator<Item = &'p Param>,
) {
    egui::Grid::new(id)
        .num_columns(2)
        .striped(true)
        .show(ui, |ui| {
            for param in rows {
                // `gui_params` yields only rows with a field and a range.
                if let (Some(field), Some((lo, hi))) = (param.field, param.gui_range) {
                    drag_row_ui(
                        ui,
                        &param.label_with_unit(),
                        (field.get_mut)(setup),
                        lo..=hi,
                    );
                }
            }
        });
}

/// The vehicle parameters (with its speed controller), collapsible (closed by default).
pub fn vehicle_ui(ui: &mut egui::Ui, setup: &mut Setup) {
    egui::CollapsingHeader::new("Vehicle")
        .id_salt("vehicle-section")
        .show(ui, |ui| {
            field_grid_ui(ui, "vehicle-grid", setup, gui_params("vehicle."))
        });
}

/// The steering hardware parameters, collapsible (closed by default); the upper column's
/// rows show when the column is modelled.
pub fn steering_ui(ui: &mut egui::Ui, setup: &mut Setup) {
    egui::CollapsingHeader::new("Steering")
        .id_salt("steering-section")
        .show(ui, |ui| {
            let hardware =
                gui_params("steering.").filter(|p| !p.path.starts_with("steering.column."));
            field_grid_ui(ui, "steering-grid", setup, hardware);
            ui.checkbox(
                &mut setup.steering.column.enabled,
                "Model the upper column (rim torque)",
            );
            if setup.steering.column.enabled {
                field_grid_ui(ui, "column-grid", setup, gui_params("steering.column."));
            }
        });
}
