//! Parameter editing: the BST curves ([`bst`]: plot of every speed curve as rack assist force
//! against SWT, the seed's Figure 6 view, over the baseline's; power-law A/B sliders or a point
//! table for the selected curve), active return, active damping, friction compensation and
//! inertia compensation with units and allowed ranges, the stability compensator, and the
//! vehicle and steering parameters in collapsible sections ([`hardware`]).

use std::ops::RangeInclusive;

use epas_core::setup::Setup;
use epas_core::setup::param_table::gui_params;

pub mod bst;
pub mod hardware;
#[cfg(test)]
mod tests;

pub use bst::{
    BST_PLOT_MAX_SWT_NM, BST_PLOT_SAMPLES, BST_PLOT_TITLE, BstPlotCache, bst_editor_ui,
    bst_force_points_kn, curve_assist_nm, motor_rack_force_limit_n, pinion_radius_m,
    power_law_assist_nm, rack_assist_force_n,
};
pub use hardware::{steering_ui, vehicle_ui};

/// A slider with its unit in the label and the allowed range beside it.
pub fn slider_row_ui(
    ui: &mut egui::Ui,
    value: &mut f64,
    range: RangeInclusive<f64>,
    label: &str,
) -> egui::Response {
    let (lo, hi) = (*range.start(), *range.end());
    ui.horizontal(|ui| {
        let response = ui
            .add(
                // Only edits are clamped: showing a preset's out-of-range value must not change it.
                egui::Slider::new(value, range)
                    .text(label)
                    .max_decimals(4)
                    .clamping(egui::SliderClamping::Edits),
            )
            .on_hover_text(format!("{label}: allowed range {lo} … {hi}"));
        ui.weak(format!("{lo}…{hi}"));
        response
    })
    .inner
}

/// A labelled drag value in a two-column grid row.
fn drag_row_ui(ui: &mut egui::Ui, label: &str, value: &mut f64, range: RangeInclusive<f64>) {
    let label_response = ui.label(label);
    let speed = ((range.end() - range.start()) / 1000.0).max(1e-6);
    ui.add(
        egui::DragValue::new(value)
            .range(range)
            .clamp_existing_to_range(false)
            .speed(speed)
            .max_decimals(6),
    )
    .labelled_by(label_response.id);
    ui.end_row();
}

/// One slider per parameter under `prefix` that the parameter table gives a GUI range, in the
/// table's order, with its label, unit and range from there.
fn param_sliders_ui(ui: &mut egui::Ui, setup: &mut Setup, prefix: &'static str) {
    for param in gui_params(prefix) {
        if let (Some(field), Some((lo, hi))) = (param.field, param.gui_range) {
            slider_row_ui(
                ui,
                (field.get_mut)(setup),
                lo..=hi,
                &param.label_with_unit(),
            );
        }
    }
}

/// Active return: overall gain, rate damping, fade and limit, and the stiffness table.
pub fn active_return_ui(ui: &mut egui::Ui, setup: &mut Setup) {
    param_sliders_ui(ui, setup, "ecu.active_return.");
    let active_return = &mut setup.ecu.active_return;
    egui::CollapsingHeader::new("Return stiffness per speed")
        .id_salt("ar-table")
        .show(ui, |ui| {
            speed_table_ui(
                ui,
                "ar-table-grid",
                &active_return.speeds_kph,
                &mut active_return.stiffness_nm_per_deg,
                "stiffness [N·m/deg]",
                0.0..=0.2,
            );
        });
}

/// Active damping: overall gain, fade torque and the damping table.
pub fn active_damping_ui(ui: &mut egui::Ui, setup: &mut Setup) {
    param_sliders_ui(ui, setup, "ecu.active_damping.");
    let active_damping = &mut setup.ecu.active_damping;
    egui::CollapsingHeader::new("Damping per speed")
        .id_salt("ad-table")
        .show(ui, |ui| {
            speed_table_ui(
                ui,
                "ad-table-grid",
                &active_damping.speeds_kph,
                &mut active_damping.damping_nms_per_rad,
                "damping [N·m·s/rad]",
                0.0..=1.0,
            );
        });
}

/// Friction compensation: overall gain, the compensated friction per speed, and how it is
/// shaped (rate scale and filter, fade torque, output limit).
pub fn friction_compensation_ui(ui: &mut egui::Ui, setup: &mut Setup) {
    param_sliders_ui(ui, setup, "ecu.friction_compensation.");
    let fc = &mut setup.ecu.friction_compensation;
    egui::CollapsingHeader::new("Compensated friction per speed")
        .id_salt("fc-table")
        .show(ui, |ui| {
            speed_table_ui(
                ui,
                "fc-table-grid",
                &fc.speeds_kph,
                &mut fc.torque_nm,
                "friction torque [N·m]",
                0.0..=3.0,
            );
        });
}

/// Inertia compensation: overall gain, the compensated inertia per speed and the filter of the
/// steering-wheel acceleration estimate.
pub fn inertia_compensation_ui(ui: &mut egui::Ui, setup: &mut Setup) {
    param_sliders_ui(ui, setup, "ecu.inertia_compensation.");
    let ic = &mut setup.ecu.inertia_compensation;
    egui::CollapsingHeader::new("Compensated inertia per speed")
        .id_salt("ic-table")
        .show(ui, |ui| {
            speed_table_ui(
                ui,
                "ic-table-grid",
                &ic.speeds_kph,
                &mut ic.inertia_kgm2,
                "inertia [kg·m²]",
                0.0..=0.3,
            );
        });
}

/// The stability compensator: the gradient-scaled lead and the fixed torque-rate lead τ0.
pub fn compensator_ui(ui: &mut egui::Ui, setup: &mut Setup) {
    ui.checkbox(
        &mut setup.ecu.compensator.enabled,
        "Stability compensator on",
    );
    param_sliders_ui(ui, setup, "ecu.compensator.");
}

fn speed_table_ui(
    ui: &mut egui::Ui,
    id: &str,
    speeds_kph: &[f64],
    values: &mut [f64],
    value_label: &str,
    range: RangeInclusive<f64>,
) {
    egui::Grid::new(id)
        .num_columns(2)
        .striped(true)
        .show(ui, |ui| {
            ui.strong("speed [km/h]");
            ui.strong(value_label);
            ui.end_row();
            for (speed, value) in speeds_kph.iter().zip(values.iter_mut()) {
                drag_row_ui(ui, &format!("{speed:.0}"), value, range.clone());
            }
        });
}
