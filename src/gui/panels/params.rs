//! Parameter editing: the BST curves (plot of every speed curve, power-law A/B sliders or a
//! point table for the selected curve), active return and active damping sliders with units
//! and allowed ranges, and the vehicle and steering parameters in collapsible sections.

use std::ops::RangeInclusive;

use egui_plot::{Legend, Line, Plot, PlotPoints};

use crate::setup::{
    ActiveDampingParams, ActiveReturnParams, BstCurve, BstForm, BstParams, Setup, SteeringParams,
    VehicleParams,
};

use super::{BASELINE_COLOUR, CURRENT_COLOUR};
use crate::gui::backend::TunableParam;

/// SWT range of the BST plot and of tables made from a power law.
const BST_PLOT_MAX_SWT_NM: f64 = 6.0;

/// Pinion radius from the c-factor (rack travel per pinion revolution).
pub fn pinion_radius_m(steering: &SteeringParams) -> f64 {
    steering.rack_travel_per_rev_mm / 1000.0 / std::f64::consts::TAU
}

/// Assist torque of a power-law curve (MODEL.md §4.5: driver torque = A·F_rack^B).
pub fn power_law_assist_nm(a: f64, b: f64, swt_nm: f64, pinion_radius_m: f64) -> f64 {
    if a <= 0.0 || b <= 0.0 {
        return 0.0;
    }
    let curve = BstCurve {
        speed_kph: 0.0,
        a,
        b,
        t0_nm: 0.0,
        swt_nm: Vec::new(),
        assist_nm: Vec::new(),
    };
    curve_assist_nm(&curve, BstForm::PowerLaw, swt_nm, pinion_radius_m)
}

/// Assist torque of a curve at `swt_nm` in the given form: the ECU's own curve evaluation.
pub fn curve_assist_nm(curve: &BstCurve, form: BstForm, swt_nm: f64, pinion_radius_m: f64) -> f64 {
    crate::model::ecu::curve_assist_nm(curve, form, swt_nm, pinion_radius_m)
}

fn curve_points(curve: &BstCurve, form: BstForm, r_p: f64) -> Vec<[f64; 2]> {
    match form {
        BstForm::Table => curve
            .swt_nm
            .iter()
            .zip(&curve.assist_nm)
            .map(|(x, y)| [*x, *y])
            .collect(),
        BstForm::PowerLaw | BstForm::PowerLawTotal | BstForm::Boost => (0..=120)
            .map(|i| {
                let swt = BST_PLOT_MAX_SWT_NM * i as f64 / 120.0;
                [swt, curve_assist_nm(curve, form, swt, r_p)]
            })
            .collect(),
    }
}

/// Fills empty tables from the power law (when the form is switched to tables).
fn fill_tables_from_power_law(bst: &mut BstParams, r_p: f64) {
    for curve in &mut bst.curves {
        if curve.swt_nm.is_empty() {
            curve.swt_nm = (0..=12)
                .map(|i| BST_PLOT_MAX_SWT_NM * i as f64 / 12.0)
                .collect();
            curve.assist_nm = curve
                .swt_nm
                .iter()
                .map(|x| power_law_assist_nm(curve.a, curve.b, *x, r_p))
                .collect();
        }
    }
}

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

/// The BST editor: a plot of all curves, the curve selector and the selected curve's editor.
pub fn bst_editor_ui(
    ui: &mut egui::Ui,
    setup: &mut Setup,
    baseline: Option<&Setup>,
    selected_curve: &mut usize,
) {
    let r_p = pinion_radius_m(&setup.steering);
    let bst = &mut setup.ecu.bst;
    if bst.curves.is_empty() {
        ui.colored_label(ui.visuals().error_fg_color, "The preset has no BST curves.");
        return;
    }
    *selected_curve = (*selected_curve).min(bst.curves.len() - 1);

    ui.horizontal(|ui| {
        let label = ui.label("Curve form");
        let before = bst.form;
        egui::ComboBox::from_id_salt("bst-form")
            .selected_text(match bst.form {
                BstForm::PowerLaw => "Power law A·F^B",
                BstForm::PowerLawTotal => "Power law, total force",
                BstForm::Table => "Table",
                BstForm::Boost => "Boost A·(T−T0)^B",
            })
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut bst.form, BstForm::PowerLaw, "Power law A·F^B");
                ui.selectable_value(
                    &mut bst.form,
                    BstForm::PowerLawTotal,
                    "Power law, total force",
                );
                ui.selectable_value(&mut bst.form, BstForm::Table, "Table");
                ui.selectable_value(&mut bst.form, BstForm::Boost, "Boost A·(T−T0)^B");
            })
            .response
            .labelled_by(label.id);
        if before != bst.form && bst.form == BstForm::Table {
            fill_tables_from_power_law(bst, r_p);
        }
    });

    ui.strong("Assist against SWT, every speed curve");
    let form = bst.form;
    let selected = *selected_curve;
    let baseline_curve = baseline.and_then(|b| {
        b.ecu.bst.curves.get(selected).map(|c| {
            (
                curve_points(c, b.ecu.bst.form, pinion_radius_m(&b.steering)),
                c.speed_kph,
            )
        })
    });
    let curves: Vec<(String, Vec<[f64; 2]>, bool)> = bst
        .curves
        .iter()
        .enumerate()
        .map(|(i, c)| {
            (
                format!("V{i} {:.0} km/h", c.speed_kph),
                curve_points(c, form, r_p),
                i == selected,
            )
        })
        .collect();
    Plot::new("bst-curves")
        .height(190.0)
        .legend(Legend::default())
        .x_axis_label("SWT [N·m]")
        .y_axis_label("assist [N·m]")
        .allow_scroll(false)
        .show(ui, |plot_ui| {
            if let Some((points, speed)) = baseline_curve {
                plot_ui.line(
                    Line::new(
                        format!("baseline {speed:.0} km/h"),
                        PlotPoints::from(points),
                    )
                    .color(BASELINE_COLOUR)
                    .style(egui_plot::LineStyle::dashed_loose()),
                );
            }
            for (name, points, is_selected) in curves {
                let mut line = Line::new(name, PlotPoints::from(points));
                if is_selected {
                    line = line.width(3.0).color(CURRENT_COLOUR);
                }
                plot_ui.line(line);
            }
        });

    ui.horizontal_wrapped(|ui| {
        ui.label("Selected curve:");
        for (i, c) in bst.curves.iter().enumerate() {
            ui.selectable_value(selected_curve, i, format!("V{i} {:.0} km/h", c.speed_kph));
        }
    });
    let index = *selected_curve;
    let (lower, upper) = (
        index
            .checked_sub(1)
            .and_then(|i| bst.curves.get(i))
            .map(|c| c.speed_kph),
        bst.curves.get(index + 1).map(|c| c.speed_kph),
    );
    let Some(curve) = bst.curves.get_mut(index) else {
        return;
    };
    egui::Grid::new("bst-speed").num_columns(2).show(ui, |ui| {
        // Curves stay sorted by speed: the speed may move only between its neighbours.
        let lo = lower.map_or(0.0, |s| s + 1.0);
        let hi = upper.map_or(300.0, |s| s - 1.0).max(lo);
        drag_row_ui(ui, "Curve speed [km/h]", &mut curve.speed_kph, lo..=hi);
    });
    match form {
        BstForm::PowerLaw | BstForm::PowerLawTotal => {
            let (a_lo, a_hi) = TunableParam::BstA { curve: index }.allowed_range();
            let (b_lo, b_hi) = TunableParam::BstB { curve: index }.allowed_range();
            slider_row_ui(ui, &mut curve.a, a_lo..=a_hi, "A [N·m/N^B]");
            slider_row_ui(ui, &mut curve.b, b_lo..=b_hi, "B [-]");
        }
        BstForm::Table => bst_table_ui(ui, curve, index),
        BstForm::Boost => {
            slider_row_ui(ui, &mut curve.a, 0.0..=10.0, "A [N·m^(1−B)]");
            slider_row_ui(ui, &mut curve.b, 1.0..=3.0, "B [-]");
            slider_row_ui(ui, &mut curve.t0_nm, 0.0..=2.0, "T0 [N·m]");
        }
    }
}

/// Point-by-point editor of a table curve.
fn bst_table_ui(ui: &mut egui::Ui, curve: &mut BstCurve, index: usize) {
    let n = curve.swt_nm.len().min(curve.assist_nm.len());
    curve.swt_nm.truncate(n);
    curve.assist_nm.truncate(n);
    let mut remove: Option<usize> = None;
    egui::ScrollArea::vertical()
        .id_salt("bst-table-scroll")
        .max_height(220.0)
        .show(ui, |ui| {
            egui::Grid::new(("bst-table", index))
                .num_columns(4)
                .striped(true)
                .show(ui, |ui| {
                    ui.strong("#");
                    ui.strong("SWT [N·m]");
                    ui.strong("assist [N·m]");
                    ui.end_row();
                    for i in 0..n {
                        let row = ui.label(format!("{i}"));
                        ui.add(
                            egui::DragValue::new(&mut curve.swt_nm[i])
                                .range(0.0..=20.0)
                                .clamp_existing_to_range(false)
                                .speed(0.01)
                                .max_decimals(3),
                        )
                        .labelled_by(row.id);
                        ui.add(
                            egui::DragValue::new(&mut curve.assist_nm[i])
                                .range(0.0..=200.0)
                                .clamp_existing_to_range(false)
                                .speed(0.05)
                                .max_decimals(3),
                        )
                        .labelled_by(row.id);
                        if ui
                            .add_enabled(n > 2, egui::Button::new("Remove").small())
                            .on_hover_text(format!("remove point {i}"))
                            .clicked()
                        {
                            remove = Some(i);
                        }
                        ui.end_row();
                    }
                });
        });
    if let Some(i) = remove {
        curve.swt_nm.remove(i);
        curve.assist_nm.remove(i);
    }
    if ui.button("Add point").clicked() {
        let last_x = curve.swt_nm.last().copied().unwrap_or(0.0);
        let last_y = curve.assist_nm.last().copied().unwrap_or(0.0);
        curve.swt_nm.push(last_x + 0.5);
        curve.assist_nm.push(last_y);
    }
    let increasing = curve.swt_nm.windows(2).all(|w| w[1] > w[0]);
    let non_decreasing = curve.assist_nm.windows(2).all(|w| w[1] >= w[0]);
    if !increasing || !non_decreasing || curve.swt_nm.first().is_some_and(|x| *x != 0.0) {
        ui.colored_label(
            ui.visuals().warn_fg_color,
            "The table needs SWT strictly increasing from 0 and assist non-decreasing.",
        );
    }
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

/// The vehicle parameters, collapsible (closed by default).
pub fn vehicle_ui(ui: &mut egui::Ui, vehicle: &mut VehicleParams) {
    egui::CollapsingHeader::new("Vehicle")
        .id_salt("vehicle-section")
        .show(ui, |ui| {
            egui::Grid::new("vehicle-grid")
                .num_columns(2)
                .striped(true)
                .show(ui, |ui| {
                    let v = vehicle;
                    drag_row_ui(ui, "Mass [kg]", &mut v.mass_kg, 500.0..=5000.0);
                    drag_row_ui(ui, "Wheelbase [m]", &mut v.wheelbase_m, 1.5..=4.5);
                    drag_row_ui(
                        ui,
                        "CoG to front axle [m]",
                        &mut v.cog_to_front_axle_m,
                        0.3..=4.0,
                    );
                    drag_row_ui(ui, "CoG height [m]", &mut v.cog_height_m, 0.2..=1.5);
                    drag_row_ui(ui, "Track front [m]", &mut v.track_front_m, 1.0..=2.2);
                    drag_row_ui(ui, "Track rear [m]", &mut v.track_rear_m, 1.0..=2.2);
                    drag_row_ui(
                        ui,
                        "Yaw inertia [kg·m²]",
                        &mut v.yaw_inertia_kgm2,
                        300.0..=15000.0,
                    );
                    drag_row_ui(
                        ui,
                        "Roll inertia [kg·m²]",
                        &mut v.roll_inertia_kgm2,
                        50.0..=5000.0,
                    );
                    drag_row_ui(
                        ui,
                        "Unsprung mass front [kg]",
                        &mut v.unsprung_mass_front_kg,
                        10.0..=400.0,
                    );
                    drag_row_ui(
                        ui,
                        "Unsprung mass rear [kg]",
                        &mut v.unsprung_mass_rear_kg,
                        10.0..=400.0,
                    );
                    drag_row_ui(
                        ui,
                        "Unsprung CoG height [m]",
                        &mut v.unsprung_cog_height_m,
                        0.1..=0.8,
                    );
                    drag_row_ui(
                        ui,
                        "Roll centre height front [m]",
                        &mut v.roll_centre_height_front_m,
                        -0.2..=0.6,
                    );
                    drag_row_ui(
                        ui,
                        "Roll centre height rear [m]",
                        &mut v.roll_centre_height_rear_m,
                        -0.2..=0.6,
                    );
                    drag_row_ui(
                        ui,
                        "Roll stiffness front [N·m/rad]",
                        &mut v.roll_stiffness_front_nm_per_rad,
                        1e3..=5e5,
                    );
                    drag_row_ui(
                        ui,
                        "Roll stiffness rear [N·m/rad]",
                        &mut v.roll_stiffness_rear_nm_per_rad,
                        1e3..=5e5,
                    );
                    drag_row_ui(
                        ui,
                        "Roll damping front [N·m·s/rad]",
                        &mut v.roll_damping_front_nms_per_rad,
                        0.0..=5e4,
                    );
                    drag_row_ui(
                        ui,
                        "Roll damping rear [N·m·s/rad]",
                        &mut v.roll_damping_rear_nms_per_rad,
                        0.0..=5e4,
                    );
                    drag_row_ui(
                        ui,
                        "Compliance steer front [deg/kN]",
                        &mut v.compliance_steer_front_deg_per_kn,
                        -1.0..=1.0,
                    );
                    drag_row_ui(
                        ui,
                        "Compliance steer rear [deg/kN]",
                        &mut v.compliance_steer_rear_deg_per_kn,
                        -1.0..=1.0,
                    );
                    drag_row_ui(
                        ui,
                        "Roll steer front [deg/deg]",
                        &mut v.roll_steer_front_deg_per_deg,
                        -0.5..=0.5,
                    );
                    drag_row_ui(
                        ui,
                        "Roll steer rear [deg/deg]",
                        &mut v.roll_steer_rear_deg_per_deg,
                        -0.5..=0.5,
                    );
                    drag_row_ui(ui, "Drag area [m²]", &mut v.drag_area_m2, 0.0..=3.0);
                    drag_row_ui(
                        ui,
                        "Air density [kg/m³]",
                        &mut v.air_density_kg_per_m3,
                        0.8..=1.5,
                    );
                    let c = &mut v.speed_controller;
                    drag_row_ui(
                        ui,
                        "Speed control Kp [N/(m/s)]",
                        &mut c.kp_n_per_mps,
                        0.0..=50_000.0,
                    );
                    drag_row_ui(
                        ui,
                        "Speed control Ki [N/m]",
                        &mut c.ki_n_per_m,
                        0.0..=50_000.0,
                    );
                    drag_row_ui(
                        ui,
                        "Speed control max force [N]",
                        &mut c.max_force_n,
                        0.0..=50_000.0,
                    );
                });
        });
}

/// The steering hardware parameters, collapsible (closed by default).
pub fn steering_ui(ui: &mut egui::Ui, steering: &mut SteeringParams) {
    egui::CollapsingHeader::new("Steering")
        .id_salt("steering-section")
        .show(ui, |ui| {
            egui::Grid::new("steering-grid")
                .num_columns(2)
                .striped(true)
                .show(ui, |ui| {
                    let s = &mut *steering;
                    drag_row_ui(
                        ui,
                        "Torsion bar stiffness [N·m/deg]",
                        &mut s.torsion_bar_stiffness_nm_per_deg,
                        0.5..=10.0,
                    );
                    drag_row_ui(
                        ui,
                        "Torsion bar damping [N·m·s/rad]",
                        &mut s.torsion_bar_damping_nms_per_rad,
                        0.0..=2.0,
                    );
                    drag_row_ui(
                        ui,
                        "Rack travel per rev [mm]",
                        &mut s.rack_travel_per_rev_mm,
                        20.0..=120.0,
                    );
                    drag_row_ui(ui, "Steering arm [m]", &mut s.steering_arm_m, 0.05..=0.4);
                    drag_row_ui(ui, "Rack mass [kg]", &mut s.rack_mass_kg, 0.5..=40.0);
                    drag_row_ui(
                        ui,
                        "Pinion inertia [kg·m²]",
                        &mut s.pinion_inertia_kgm2,
                        0.0..=0.05,
                    );
                    drag_row_ui(
                        ui,
                        "Kingpin inertia [kg·m²]",
                        &mut s.kingpin_inertia_kgm2,
                        0.0..=10.0,
                    );
                    drag_row_ui(
                        ui,
                        "Motor inertia [kg·m²]",
                        &mut s.motor_inertia_kgm2,
                        0.0..=0.01,
                    );
                    drag_row_ui(ui, "Belt ratio [-]", &mut s.belt_ratio, 0.5..=10.0);
                    drag_row_ui(
                        ui,
                        "Ball-screw lead [mm]",
                        &mut s.ballscrew_lead_mm,
                        1.0..=20.0,
                    );
                    drag_row_ui(
                        ui,
                        "Assist efficiency [-]",
                        &mut s.assist_efficiency,
                        0.1..=1.0,
                    );
                    drag_row_ui(
                        ui,
                        "Rack damping [N·s/m]",
                        &mut s.rack_damping_ns_per_m,
                        0.0..=10_000.0,
                    );
                    drag_row_ui(
                        ui,
                        "Motor damping [N·m·s/rad]",
                        &mut s.motor_damping_nms_per_rad,
                        0.0..=0.01,
                    );
                    drag_row_ui(ui, "Caster trail [m]", &mut s.caster_trail_m, -0.05..=0.1);
                    drag_row_ui(ui, "Scrub radius [m]", &mut s.scrub_radius_m, -0.1..=0.1);
                    drag_row_ui(ui, "Jacking [m/rad]", &mut s.jacking_m_per_rad, -0.5..=0.5);
                    let f = &mut s.friction;
                    drag_row_ui(
                        ui,
                        "Rack Coulomb friction [N]",
                        &mut f.coulomb_n,
                        0.0..=2000.0,
                    );
                    drag_row_ui(
                        ui,
                        "Rack static friction [N]",
                        &mut f.static_n,
                        0.0..=2000.0,
                    );
                    drag_row_ui(
                        ui,
                        "Stribeck velocity [m/s]",
                        &mut f.stribeck_velocity_mps,
                        1e-5..=0.05,
                    );
                    drag_row_ui(
                        ui,
                        "Bristle stiffness [N/m]",
                        &mut f.bristle_stiffness_n_per_m,
                        1e4..=1e8,
                    );
                    drag_row_ui(
                        ui,
                        "Bristle damping [N·s/m]",
                        &mut f.bristle_damping_ns_per_m,
                        0.0..=1e6,
                    );
                    drag_row_ui(
                        ui,
                        "Bristle damping velocity [m/s]",
                        &mut f.bristle_damping_velocity_mps,
                        1e-5..=0.05,
                    );
                    drag_row_ui(
                        ui,
                        "Friction viscous [N·s/m]",
                        &mut f.viscous_ns_per_m,
                        0.0..=10_000.0,
                    );
                });
            ui.checkbox(
                &mut steering.column.enabled,
                "Model the upper column (rim torque)",
            );
            if steering.column.enabled {
                egui::Grid::new("column-grid")
                    .num_columns(2)
                    .striped(true)
                    .show(ui, |ui| {
                        let c = &mut steering.column;
                        drag_row_ui(
                            ui,
                            "Steering wheel inertia [kg·m²]",
                            &mut c.steering_wheel_inertia_kgm2,
                            0.0..=0.2,
                        );
                        drag_row_ui(ui, "Column friction [N·m]", &mut c.friction_nm, 0.0..=2.0);
                        drag_row_ui(
                            ui,
                            "Column friction velocity [rad/s]",
                            &mut c.friction_velocity_rad_s,
                            1e-4..=1.0,
                        );
                        drag_row_ui(
                            ui,
                            "Column damping [N·m·s/rad]",
                            &mut c.damping_nms_per_rad,
                            0.0..=1.0,
                        );
                    });
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn power_law_matches_the_seed_numbers() {
        // MODEL.md §4.5: at A0, B0 the driver torque is ≈ 3.0 N·m at 960 N of rack force.
        let (a, b) = (0.2864, 0.3421);
        let r_p = 0.054 / std::f64::consts::TAU;
        let assist = power_law_assist_nm(a, b, 3.0, r_p);
        let force = (assist + 3.0) / r_p;
        assert!((force - 960.0).abs() < 60.0, "rack force {force}");
        assert_eq!(power_law_assist_nm(0.0, b, 3.0, r_p), 0.0);
    }

    #[test]
    fn table_interpolates_and_extrapolates_like_the_ecu() {
        let curve = BstCurve {
            speed_kph: 0.0,
            a: 0.0,
            b: 0.0,
            t0_nm: 0.0,
            swt_nm: vec![0.0, 1.0, 2.0],
            assist_nm: vec![0.0, 2.0, 6.0],
        };
        assert_eq!(curve_assist_nm(&curve, BstForm::Table, 1.5, 0.01), 4.0);
        assert_eq!(curve_assist_nm(&curve, BstForm::Table, -1.5, 0.01), 4.0);
        // Beyond the last point the ECU continues with the last slope (the motor limit caps it).
        assert_eq!(curve_assist_nm(&curve, BstForm::Table, 9.0, 0.01), 34.0);
    }
}
