//! The BST (basic steering torque) curves: their maths for the plot (every speed curve as rack
//! assist force against SWT, the seed's Figure 6 view, by the ECU's own curve evaluation), the
//! plot's cached lines, and the editor (form, plot over the baseline's curves, curve selector,
//! the selected curve's A/B sliders or point table).

use egui_plot::{
    AxisHints, HLine, Legend, Line, LineStyle, Plot, PlotPoint, PlotPoints, log_grid_spacer,
};

use epas_core::setup::{BstCurve, BstForm, BstParams, MotorParams, Setup, SteeringParams};

use super::{drag_row_ui, slider_row_ui};
use crate::backend::TunableParam;
use crate::panels::{BASELINE_COLOUR, CURRENT_COLOUR};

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
pub(super) fn clip_at_ceiling(points: &[[f64; 2]], ceiling: f64) -> Vec<PlotPoint> {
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
    bst_form_ui(ui, bst, r_p);
    bst_plot_ui(ui, plot_cache, bst.gain);
    ui.horizontal_wrapped(|ui| {
        ui.label("Selected curve:");
        for (i, c) in bst.curves.iter().enumerate() {
            ui.selectable_value(selected_curve, i, format!("V{i} {:.0} km/h", c.speed_kph));
        }
    });
    selected_curve_ui(ui, bst, *selected_curve);
}

/// The curves' form; switching to tables fills empty tables from the previous form.
fn bst_form_ui(ui: &mut egui::Ui, bst: &mut BstParams, r_p: f64) {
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
}

/// The plot of every speed curve over the baseline's and the motor limit, from the cache.
fn bst_plot_ui(ui: &mut egui::Ui, cache: &BstPlotCache, gain: f64) {
    ui.strong(BST_PLOT_TITLE);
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
    if (gain - 1.0).abs() > 1e-12 {
        ui.weak(format!(
            "Curves as calibrated; the ECU multiplies them by the BST gain {gain:.3}."
        ));
    }
}

/// The selected curve's speed (between its neighbours') and its form's parameters.
fn selected_curve_ui(ui: &mut egui::Ui, bst: &mut BstParams, index: usize) {
    let form = bst.form;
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
