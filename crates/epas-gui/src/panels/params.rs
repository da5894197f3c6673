//! Parameter editing: the BST curves (plot of every speed curve as rack assist force against
//! SWT, the seed's Figure 6 view, over the baseline's; power-law A/B sliders or a point table
//! for the selected curve), active return, active damping, friction compensation and inertia
//! compensation with units and allowed ranges, the stability compensator, and the vehicle and
//! steering parameters in collapsible sections.

use std::ops::RangeInclusive;

use egui_plot::{
    AxisHints, HLine, Legend, Line, LineStyle, Plot, PlotPoint, PlotPoints, log_grid_spacer,
};

use epas_core::setup::{
    ActiveDampingParams, ActiveReturnParams, BstCurve, BstForm, BstParams, CompensatorParams,
    FrictionCompensationParams, InertiaCompensationParams, MotorParams, Setup, SteeringParams,
    VehicleParams,
};

use super::{BASELINE_COLOUR, CURRENT_COLOUR};
use crate::backend::TunableParam;

/// SWT range of the BST plot: the seed's Figure 6 runs to 8 N·m.
pub const BST_PLOT_MAX_SWT_NM: f64 = 8.0;
/// Samples per curve over the plotted SWT range (0.05 N·m apart).
pub const BST_PLOT_SAMPLES: usize = 160;
/// SWT range of tables made from a power law when the form is switched to tables.
const TABLE_FILL_MAX_SWT_NM: f64 = 6.0;
/// Curves are drawn up to this multiple of the motor's rack-force limit (beyond it they leave
/// the plot, so the steep low-speed curves do not squash the others).
const BST_PLOT_CEILING_OVER_LIMIT: f64 = 1.3;

/// Title of the BST plot (tests look for it).
pub const BST_PLOT_TITLE: &str = "Rack assist force against SWT, every speed curve";

/// Pinion radius from the c-factor (rack travel per pinion revolution).
pub fn pinion_radius_m(steering: &SteeringParams) -> f64 {
    steering.rack_travel_per_rev_mm / 1000.0 / std::f64::consts::TAU
}

/// The largest rack force the motor can supply [N]: its torque limit through the belt and the
/// ball screw (2π·belt ratio / lead), times the assist efficiency.
pub fn motor_rack_force_limit_n(steering: &SteeringParams, motor: &MotorParams) -> f64 {
    let ratio_rad_per_m =
        std::f64::consts::TAU * steering.belt_ratio / (steering.ballscrew_lead_mm * 1e-3);
    motor.torque_limit_nm * ratio_rad_per_m * steering.assist_efficiency
}

/// Assist torque of a power-law curve (`form = power_law`: F_assist = (|T|/A)^(1/B), the assist
/// torque r_p·F_assist), by the ECU's own curve evaluation.
pub fn power_law_assist_nm(a: f64, b: f64, swt_nm: f64, pinion_radius_m: f64) -> f64 {
    if a <= 0.0 || b <= 0.0 {
        return 0.0;
    }
    let curve = BstCurve {
        speed_kph: 0.0,
        a,
        b,
        t0_nm: 0.0,
        torsion_bar_torque_nm: Vec::new(),
        assist_nm: Vec::new(),
    };
    curve_assist_nm(&curve, BstForm::PowerLaw, swt_nm, pinion_radius_m)
}

/// Assist torque of a curve at `swt_nm` in the given form: the ECU's own curve evaluation.
pub fn curve_assist_nm(curve: &BstCurve, form: BstForm, swt_nm: f64, pinion_radius_m: f64) -> f64 {
    epas_core::model::ecu::curve_assist_nm(curve, form, swt_nm, pinion_radius_m)
}

/// Rack assist force [N] of one curve at `swt_nm`: its pinion-equivalent assist torque over
/// the pinion radius.
pub fn rack_assist_force_n(
    curve: &BstCurve,
    form: BstForm,
    swt_nm: f64,
    pinion_radius_m: f64,
) -> f64 {
    curve_assist_nm(curve, form, swt_nm, pinion_radius_m) / pinion_radius_m
}

/// The BST plot's points of one curve: (SWT [N·m], rack assist force [kN]) from 0 to
/// [`BST_PLOT_MAX_SWT_NM`] in [`BST_PLOT_SAMPLES`] steps, with a table's own points added so
/// its corners are drawn where they are. Works for every form.
pub fn bst_force_points_kn(curve: &BstCurve, form: BstForm, pinion_radius_m: f64) -> Vec<[f64; 2]> {
    let mut swt: Vec<f64> = (0..=BST_PLOT_SAMPLES)
        .map(|i| BST_PLOT_MAX_SWT_NM * i as f64 / BST_PLOT_SAMPLES as f64)
        .collect();
    if form == BstForm::Table {
        swt.extend(
            curve
                .torsion_bar_torque_nm
                .iter()
                .copied()
                .filter(|x| (0.0..=BST_PLOT_MAX_SWT_NM).contains(x)),
        );
        swt.sort_by(f64::total_cmp);
        swt.dedup();
    }
    swt.into_iter()
        .map(|t| {
            [
                t,
                rack_assist_force_n(curve, form, t, pinion_radius_m) / 1000.0,
            ]
        })
        .collect()
}

/// `points` up to where they pass `ceiling` (the crossing interpolated), so a line leaves the
/// top of the plot instead of stretching its range.
fn clip_at_ceiling(points: &[[f64; 2]], ceiling: f64) -> Vec<PlotPoint> {
    let mut out = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        if p[1] <= ceiling || !ceiling.is_finite() {
            out.push(PlotPoint::new(p[0], p[1]));
            continue;
        }
        if let Some(q) = i.checked_sub(1).map(|j| points[j])
            && q[1] < ceiling
        {
            let f = (ceiling - q[1]) / (p[1] - q[1]);
            out.push(PlotPoint::new(q[0] + f * (p[0] - q[0]), ceiling));
        }
        break;
    }
    out
}

/// One speed curve of the BST plot.
#[derive(Debug, Clone, PartialEq)]
struct BstLine {
    name: String,
    points: Vec<PlotPoint>,
    selected: bool,
}

/// What the BST plot draws, rebuilt only when the curves (or the baseline's) change.
#[derive(Debug, Clone, Default)]
pub struct BstPlotCache {
    /// The inputs the lines were built from.
    key: Option<BstPlotKey>,
    lines: Vec<BstLine>,
    baseline: Vec<Vec<PlotPoint>>,
    limit_kn: f64,
}

#[derive(Debug, Clone, PartialEq)]
struct BstPlotKey {
    bst: BstParams,
    r_p: f64,
    limit_n: f64,
    selected: usize,
    baseline: Option<(BstParams, f64)>,
}

impl BstPlotCache {
    /// Rebuilds the lines when the inputs differ from the last build.
    fn update(&mut self, setup: &Setup, baseline: Option<&Setup>, selected: usize) {
        let r_p = pinion_radius_m(&setup.steering);
        let limit_n = motor_rack_force_limit_n(&setup.steering, &setup.ecu.motor);
        let same = self.key.as_ref().is_some_and(|k| {
            k.bst == setup.ecu.bst
                && k.r_p == r_p
                && k.limit_n == limit_n
                && k.selected == selected
                && match (&k.baseline, baseline) {
                    (Some((b, r)), Some(s)) => {
                        *b == s.ecu.bst && *r == pinion_radius_m(&s.steering)
                    }
                    (None, None) => true,
                    _ => false,
                }
        });
        if same {
            return;
        }
        let limit_kn = limit_n / 1000.0;
        let ceiling = if limit_kn > 0.0 {
            BST_PLOT_CEILING_OVER_LIMIT * limit_kn
        } else {
            f64::INFINITY
        };
        let bst = &setup.ecu.bst;
        self.lines = bst
            .curves
            .iter()
            .enumerate()
            .map(|(i, c)| BstLine {
                name: format!("{:.0} km/h", c.speed_kph),
                points: clip_at_ceiling(&bst_force_points_kn(c, bst.form, r_p), ceiling),
                selected: i == selected,
            })
            .collect();
        self.baseline = baseline.map_or_else(Vec::new, |b| {
            let r = pinion_radius_m(&b.steering);
            b.ecu
                .bst
                .curves
                .iter()
                .map(|c| clip_at_ceiling(&bst_force_points_kn(c, b.ecu.bst.form, r), ceiling))
                .collect()
        });
        self.limit_kn = limit_kn;
        self.key = Some(BstPlotKey {
            bst: bst.clone(),
            r_p,
            limit_n,
            selected,
            baseline: baseline.map(|b| (b.ecu.bst.clone(), pinion_radius_m(&b.steering))),
        });
    }
}

/// Fills empty tables from the curves' previous form (when the form is switched to tables).
fn fill_tables_from(bst: &mut BstParams, previous: BstForm, r_p: f64) {
    for curve in &mut bst.curves {
        if curve.torsion_bar_torque_nm.is_empty() {
            curve.torsion_bar_torque_nm = (0..=12)
                .map(|i| TABLE_FILL_MAX_SWT_NM * i as f64 / 12.0)
                .collect();
            let evaluated = curve.clone();
            curve.assist_nm = curve
                .torsion_bar_torque_nm
                .iter()
                .map(|x| curve_assist_nm(&evaluated, previous, *x, r_p))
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
    plot_cache: &mut BstPlotCache,
) {
    if setup.ecu.bst.curves.is_empty() {
        ui.colored_label(ui.visuals().error_fg_color, "The preset has no BST curves.");
        return;
    }
    *selected_curve = (*selected_curve).min(setup.ecu.bst.curves.len() - 1);
    plot_cache.update(setup, baseline, *selected_curve);
    let r_p = pinion_radius_m(&setup.steering);
    let bst = &mut setup.ecu.bst;

    ui.horizontal(|ui| {
        let label = ui.label("Curve form");
        let before = bst.form;
        egui::ComboBox::from_id_salt("bst-form")
            .selected_text(match bst.form {
                BstForm::PowerLaw => "Power law T = A·F^B",
                BstForm::PowerLawTotal => "Power law, total force",
                BstForm::Table => "Table",
                BstForm::Boost => "Boost A·(T−T0)^B",
            })
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut bst.form, BstForm::PowerLaw, "Power law T = A·F^B");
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
            fill_tables_from(bst, before, r_p);
        }
    });

    ui.strong(BST_PLOT_TITLE);
    let form = bst.form;
    let cache = &*plot_cache;
    // Short legend names, top left: the curves only get there at large SWT, off its right.
    // Legend in drawing order: the baseline under the speed curves (hidden where they agree),
    // the speed curves, the motor limit.
    Plot::new("bst-curves")
        .height(260.0)
        .legend(
            Legend::default()
                .position(egui_plot::Corner::LeftTop)
                .follow_insertion_order(true),
        )
        // A label on every N·m: the default needs 60 px between x labels, one N·m has ~40.
        .custom_x_axes(vec![
            AxisHints::new_x()
                .label("SWT (torsion-bar torque) [N·m]")
                .label_spacing(24.0..=36.0),
        ])
        .y_axis_label("rack assist force [kN]")
        .y_grid_spacer(log_grid_spacer(2))
        .include_x(0.0)
        .include_x(BST_PLOT_MAX_SWT_NM)
        .include_y(0.0)
        .allow_scroll(false)
        .show(ui, |plot_ui| {
            for points in &cache.baseline {
                // One legend entry for all baseline curves (same name).
                plot_ui.line(
                    Line::new("baseline", PlotPoints::Borrowed(points))
                        .color(BASELINE_COLOUR)
                        .style(LineStyle::dashed_loose()),
                );
            }
            for line in &cache.lines {
                let mut l = Line::new(line.name.as_str(), PlotPoints::Borrowed(&line.points));
                if line.selected {
                    l = l.width(3.0).color(CURRENT_COLOUR);
                }
                plot_ui.line(l);
            }
            if cache.limit_kn > 0.0 {
                plot_ui.hline(
                    HLine::new("motor limit", cache.limit_kn)
                        .color(egui::Color32::from_gray(150))
                        .style(LineStyle::dotted_dense()),
                );
            }
        });
    ui.weak(format!(
        "Dashed grey: the baseline's curves; dotted: the motor's limit, {:.1} kN.",
        cache.limit_kn
    ));
    if (bst.gain - 1.0).abs() > 1e-12 {
        ui.weak(format!(
            "Curves as calibrated; the ECU multiplies them by the BST gain {:.3}.",
            bst.gain
        ));
    }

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
    let n = curve.torsion_bar_torque_nm.len().min(curve.assist_nm.len());
    curve.torsion_bar_torque_nm.truncate(n);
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
                            egui::DragValue::new(&mut curve.torsion_bar_torque_nm[i])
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
        curve.torsion_bar_torque_nm.remove(i);
        curve.assist_nm.remove(i);
    }
    if ui.button("Add point").clicked() {
        let last_x = curve.torsion_bar_torque_nm.last().copied().unwrap_or(0.0);
        let last_y = curve.assist_nm.last().copied().unwrap_or(0.0);
        curve.torsion_bar_torque_nm.push(last_x + 0.5);
        curve.assist_nm.push(last_y);
    }
    let increasing = curve.torsion_bar_torque_nm.windows(2).all(|w| w[1] > w[0]);
    let non_decreasing = curve.assist_nm.windows(2).all(|w| w[1] >= w[0]);
    if !increasing
        || !non_decreasing
        || curve
            .torsion_bar_torque_nm
            .first()
            .is_some_and(|x| *x != 0.0)
    {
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

    fn power_law_curve(a: f64, b: f64) -> BstCurve {
        BstCurve {
            speed_kph: 100.0,
            a,
            b,
            t0_nm: 0.0,
            torsion_bar_torque_nm: Vec::new(),
            assist_nm: Vec::new(),
        }
    }

    fn relative_error(value: f64, expected: f64) -> f64 {
        ((value - expected) / expected).abs()
    }

    /// The force of the plot at an SWT that is one of its samples.
    fn plotted_kn(points: &[[f64; 2]], swt: f64) -> f64 {
        points
            .iter()
            .find(|p| (p[0] - swt).abs() < 1e-12)
            .map_or(f64::NAN, |p| p[1])
    }

    #[test]
    fn bst_plot_is_the_seed_figure_6_power_law_in_kn() {
        // Seed Figure 6 at the start point: F_assist = (T/A)^(1/B).
        let (a, b) = (0.2864, 0.3421);
        let r_p = 0.054 / std::f64::consts::TAU;
        let points = bst_force_points_kn(&power_law_curve(a, b), BstForm::PowerLaw, r_p);
        assert_eq!(points.len(), BST_PLOT_SAMPLES + 1);
        assert_eq!(points.first().map(|p| p[0]), Some(0.0));
        assert_eq!(points.last().map(|p| p[0]), Some(BST_PLOT_MAX_SWT_NM));
        assert_eq!(points[0][1], 0.0);
        for (swt, roughly_n) in [(1.0, 38.7), (2.0, 290.0), (3.0, 960.0), (5.0, 4270.0)] {
            let exact_n = (swt / a).powf(1.0 / b);
            let plotted = plotted_kn(&points, swt);
            assert!(
                relative_error(plotted, exact_n / 1000.0) < 1e-9,
                "{swt} N·m: plotted {plotted} kN, formula {exact_n} N"
            );
            assert!(
                relative_error(exact_n, roughly_n) < 0.02,
                "{swt} N·m: {exact_n} N against the seed's ≈ {roughly_n} N"
            );
        }
        assert!(points.windows(2).all(|w| w[1][1] >= w[0][1]), "monotone");
        assert_eq!(power_law_assist_nm(0.0, b, 3.0, r_p), 0.0);
    }

    #[test]
    fn bst_plot_of_the_total_force_reading_subtracts_the_driver_share() {
        // power_law_total: A·F^B is the driver torque for the total rack force, the assist
        // supplies the rest: F_assist = (T/A)^(1/B) − T/r_p, never below 0.
        let (a, b) = (0.2864, 0.3421);
        let r_p = 0.054 / std::f64::consts::TAU;
        let points = bst_force_points_kn(&power_law_curve(a, b), BstForm::PowerLawTotal, r_p);
        for swt in [1.0, 3.0, 5.0] {
            let expected_n = ((swt / a).powf(1.0 / b) - swt / r_p).max(0.0);
            let plotted = plotted_kn(&points, swt) * 1000.0;
            assert!(
                (plotted - expected_n).abs() <= 1e-9 * expected_n.max(1.0),
                "{swt} N·m: plotted {plotted} N, expected {expected_n} N"
            );
        }
        assert_eq!(plotted_kn(&points, 1.0), 0.0, "no assist near centre");
    }

    #[test]
    fn bst_plot_of_a_table_is_its_assist_over_the_pinion_radius() {
        let curve = BstCurve {
            speed_kph: 0.0,
            a: 0.0,
            b: 0.0,
            t0_nm: 0.0,
            torsion_bar_torque_nm: vec![0.0, 1.0, 2.33],
            assist_nm: vec![0.0, 2.0, 6.0],
        };
        let r_p = 0.01;
        let points = bst_force_points_kn(&curve, BstForm::Table, r_p);
        // The table's own corner at 2.33 N·m is a plotted point.
        assert!((plotted_kn(&points, 2.33) - 6.0 / r_p / 1000.0).abs() < 1e-12);
        assert!((plotted_kn(&points, 0.5) - 1.0 / r_p / 1000.0).abs() < 1e-12);
        assert!(points.windows(2).all(|w| w[1][0] > w[0][0]), "sorted SWT");
        assert_eq!(points.last().map(|p| p[0]), Some(BST_PLOT_MAX_SWT_NM));
    }

    #[test]
    fn bst_plot_of_the_boost_law() {
        let curve = BstCurve {
            speed_kph: 0.0,
            a: 2.0,
            b: 2.0,
            t0_nm: 1.0,
            torsion_bar_torque_nm: Vec::new(),
            assist_nm: Vec::new(),
        };
        let r_p = 0.01;
        let points = bst_force_points_kn(&curve, BstForm::Boost, r_p);
        // assist = A·max(T − T0, 0)^B = 2·(3 − 1)² = 8 N·m at 3 N·m.
        assert!((plotted_kn(&points, 3.0) - 8.0 / r_p / 1000.0).abs() < 1e-9);
        assert_eq!(plotted_kn(&points, 0.5), 0.0);
    }

    #[test]
    fn curves_leave_the_plot_at_the_ceiling() {
        let points = [[0.0, 0.0], [1.0, 5.0], [2.0, 15.0], [3.0, 40.0]];
        let clipped = clip_at_ceiling(&points, 10.0);
        assert_eq!(clipped.len(), 3);
        assert!((clipped[2].x - 1.5).abs() < 1e-12 && clipped[2].y == 10.0);
        assert_eq!(clip_at_ceiling(&points, f64::INFINITY).len(), 4);
    }

    #[test]
    fn motor_limit_of_the_default_car_is_about_12_kn() {
        let setup = crate::backend::default_setup().expect("embedded preset");
        let limit = motor_rack_force_limit_n(&setup.steering, &setup.ecu.motor);
        // 5 N·m · 2π · 2.7 / 7 mm = 12.1 kN.
        assert!((limit - 12_117.6).abs() < 1.0, "{limit}");
    }

    #[test]
    fn table_interpolates_and_extrapolates_like_the_ecu() {
        let curve = BstCurve {
            speed_kph: 0.0,
            a: 0.0,
            b: 0.0,
            t0_nm: 0.0,
            torsion_bar_torque_nm: vec![0.0, 1.0, 2.0],
            assist_nm: vec![0.0, 2.0, 6.0],
        };
        assert_eq!(curve_assist_nm(&curve, BstForm::Table, 1.5, 0.01), 4.0);
        assert_eq!(curve_assist_nm(&curve, BstForm::Table, -1.5, 0.01), 4.0);
        // Beyond the last point the ECU continues with the last slope (the motor limit caps it).
        assert_eq!(curve_assist_nm(&curve, BstForm::Table, 9.0, 0.01), 34.0);
    }

    #[test]
    fn new_gains_have_paths_and_ranges() {
        let mut setup = crate::backend::default_setup().expect("embedded preset");
        for (param, path) in [
            (
                TunableParam::FrictionCompensationGain,
                "ecu.friction_compensation.gain",
            ),
            (
                TunableParam::InertiaCompensationGain,
                "ecu.inertia_compensation.gain",
            ),
        ] {
            assert_eq!(param.path(), path);
            assert_eq!(TunableParam::from_path(path), Some(param));
            assert_eq!(param.allowed_range(), (0.0, 2.0));
            assert!(param.set(&mut setup, 1.5));
            assert_eq!(param.get(&setup), Some(1.5));
            assert_eq!(
                epas_core::setup::load::get_param(&setup, path).ok(),
                Some(1.5)
            );
        }
        assert_eq!(
            TunableParam::from_path("ecu.bst.curves[5].b"),
            Some(TunableParam::BstB { curve: 5 })
        );
        assert_eq!(TunableParam::from_path("ecu.bst.curves[5].t0_nm"), None);
    }
}
