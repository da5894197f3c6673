//! Parameter editing: the BST curves ([`bst`]: plot of every speed curve as rack assist force
//! against SWT, the seed's Figure 6 view, over the baseline's; power-law A/B sliders or a point
//! table for the selected curve), active return, active damping, friction compensation and
//! inertia compensation with units and allowed ranges, the stability compensator, and the
//! vehicle and steering parameters in collapsible sections ([`hardware`]).

use std::ops::RangeInclusive;

use epas_core::setup::{
    ActiveDampingParams, ActiveReturnParams, CompensatorParams, FrictionCompensationParams,
    InertiaCompensationParams,
};

use crate::backend::TunableParam;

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

/// Active return: overall gain, rate damping, fade and limit, and the stiffness table.
pub fn active_return_ui(ui: &mut egui::Ui, active_return: &mut ActiveReturnParams) {
    let (lo, hi) = TunableParam::ActiveReturnGain.allowed_range();
    slider_row_ui(
        ui,
        &mut active_return.gain,
        lo..=hi,
        "Active return gain [-]",
    );
    slider_row_ui(
        ui,
        &mut active_return.rate_damping_nms_per_rad,
        0.0..=2.0,
        "Return rate damping [N·m·s/rad]",
    );
    let (lo, hi) = TunableParam::ActiveReturnFadeTorque.allowed_range();
    slider_row_ui(
        ui,
        &mut active_return.fade_torque_nm,
        lo..=hi,
        "Active return fade torque [N·m]",
    );
    slider_row_ui(
        ui,
        &mut active_return.max_torque_nm,
        0.0..=5.0,
        "Active return max torque [N·m]",
    );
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
pub fn active_damping_ui(ui: &mut egui::Ui, active_damping: &mut ActiveDampingParams) {
    let (lo, hi) = TunableParam::ActiveDampingGain.allowed_range();
    slider_row_ui(
        ui,
        &mut active_damping.gain,
        lo..=hi,
        "Active damping gain [-]",
    );
    let (lo, hi) = TunableParam::ActiveDampingFadeTorque.allowed_range();
    slider_row_ui(
        ui,
        &mut active_damping.fade_torque_nm,
        lo..=hi,
        "Active damping fade torque [N·m]",
    );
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
pub fn friction_compensation_ui(ui: &mut egui::Ui, fc: &mut FrictionCompensationParams) {
    let (lo, hi) = TunableParam::FrictionCompensationGain.allowed_range();
    slider_row_ui(ui, &mut fc.gain, lo..=hi, "Friction compensation gain [-]");
    slider_row_ui(
        ui,
        &mut fc.rate_scale_rad_s,
        0.001..=0.2,
        "Friction comp. rate scale ω0 [rad/s]",
    );
    slider_row_ui(
        ui,
        &mut fc.rate_filter_s,
        0.0..=0.05,
        "Friction comp. rate filter [s]",
    );
    slider_row_ui(
        ui,
        &mut fc.fade_torque_nm,
        0.2..=8.0,
        "Friction comp. fade torque [N·m]",
    );
    slider_row_ui(
        ui,
        &mut fc.max_torque_nm,
        0.0..=5.0,
        "Friction comp. max torque [N·m]",
    );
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
pub fn inertia_compensation_ui(ui: &mut egui::Ui, ic: &mut InertiaCompensationParams) {
    let (lo, hi) = TunableParam::InertiaCompensationGain.allowed_range();
    slider_row_ui(ui, &mut ic.gain, lo..=hi, "Inertia compensation gain [-]");
    slider_row_ui(
        ui,
        &mut ic.acceleration_filter_s,
        0.0..=0.05,
        "Inertia comp. acceleration filter [s]",
    );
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
pub fn compensator_ui(ui: &mut egui::Ui, compensator: &mut CompensatorParams) {
    ui.checkbox(&mut compensator.enabled, "Stability compensator on");
    slider_row_ui(
        ui,
        &mut compensator.lead_time_s,
        0.0..=0.02,
        "Gradient-scaled lead τd [s]",
    );
    slider_row_ui(
        ui,
        &mut compensator.derivative_filter_s,
        0.0..=0.01,
        "Derivative filter [s]",
    );
    slider_row_ui(
        ui,
        &mut compensator.torque_rate_gain_s,
        0.0..=0.01,
        "Torque-rate lead τ0 [s]",
    );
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
