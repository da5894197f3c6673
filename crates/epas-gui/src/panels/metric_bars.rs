//! Metric bars against their target ranges, as in the seed paper's Figures 7, 9 and 10: per
//! metric a grey target band, a baseline marker and a current marker coloured by in or out of
//! range, with a measurement open, a measured marker (a diamond), and after a robustness run
//! whiskers from p5 to p95 over the vehicle variants. Grouped like the figures: torque,
//! response, roll control / steady state / limit.

use std::collections::BTreeMap;

use epas_core::evaluation::{Evaluation, MetricResult};
use epas_core::setup::Target;

use super::{BASELINE_COLOUR, MEASURED_COLOUR, OUTSIDE_COLOUR, WITHIN_COLOUR};

/// Heading of the metric bars (tests look for it).
pub const METRIC_BARS_TITLE: &str = "Metric bars against targets";

/// What the bars show; kept by the session and the measurement.
pub use crate::measurement::MeasuredMarkers;
pub use crate::session::ShownMetric;

/// Legend text of the measured marker (tests look for it).
pub const MEASURED_LEGEND: &str = "measured";

/// Legend text of the robustness whiskers (tests look for it).
pub const WHISKERS_LEGEND: &str = "p5–p95 over variants";

/// The p5–p95 of each metric over a robustness run's variants, and whether they belong to an
/// older setup than the one shown (then drawn faded).
#[derive(Debug, Clone, Copy)]
pub struct Whiskers<'a> {
    pub p5_p95: &'a BTreeMap<String, (f64, f64)>,
    pub stale: bool,
}

/// The figure group a metric id belongs to.
fn group_of(id: &str) -> usize {
    match id.chars().next() {
        Some('T') => 0,
        Some('R') => 1,
        _ => 2,
    }
}

const GROUP_TITLES: [&str; 3] = [
    "Torque feel (as the paper's Fig. 7)",
    "Response (as Fig. 9)",
    "Roll control, steady state and ESC limits (as Fig. 10)",
];

/// The core's one value formatter, as the bars print values.
pub use epas_core::metrics::report::format_value;

/// The bars of all metrics; before the first evaluation, the targets alone.
pub fn metric_bars_ui(
    ui: &mut egui::Ui,
    metrics: &[ShownMetric],
    baseline: Option<&Evaluation>,
    measured: Option<&MeasuredMarkers>,
    whiskers: Option<Whiskers>,
    targets: &BTreeMap<String, Target>,
) {
    ui.strong(METRIC_BARS_TITLE);
    let measured = measured.filter(|m| !m.values.is_empty());
    ui.horizontal(|ui| {
        legend_swatch_ui(ui, ui.visuals().widgets.inactive.bg_fill, "target band");
        legend_swatch_ui(ui, BASELINE_COLOUR, "baseline");
        legend_swatch_ui(ui, WITHIN_COLOUR, "current, within");
        legend_swatch_ui(ui, OUTSIDE_COLOUR, "current, outside");
        if measured.is_some() {
            legend_swatch_ui(ui, MEASURED_COLOUR, MEASURED_LEGEND);
        }
        if whiskers.is_some() {
            legend_swatch_ui(ui, ui.visuals().text_color(), WHISKERS_LEGEND);
        }
    });
    let rows: Vec<ShownMetric> = if metrics.is_empty() {
        targets
            .iter()
            .map(|(id, t)| ShownMetric {
                result: MetricResult::without_value(
                    id.clone(),
                    "not evaluated yet",
                    Some(t.into()),
                ),
                stale: false,
            })
            .collect()
    } else {
        metrics.to_vec()
    };
    // Name, bar and value share the width: the bar takes what the text leaves.
    let bar_width = (ui.available_width() * 0.3).clamp(80.0, 240.0);
    for (group, title) in GROUP_TITLES.iter().enumerate() {
        let in_group: Vec<&ShownMetric> = rows
            .iter()
            .filter(|m| group_of(&m.result.id) == group)
            .collect();
        if in_group.is_empty() {
            continue;
        }
        egui::CollapsingHeader::new(*title)
            .id_salt(("metric-group", group))
            .default_open(true)
            .show(ui, |ui| {
                egui::Grid::new(("metric-grid", group))
                    .num_columns(3)
                    .spacing([8.0, 3.0])
                    .show(ui, |ui| {
                        for shown in in_group {
                            let baseline_value = baseline.and_then(|b| {
                                b.metrics
                                    .iter()
                                    .find(|m| m.id == shown.result.id)
                                    .and_then(|m| m.value)
                            });
                            let measured_value = measured.and_then(|m| {
                                m.values
                                    .get(&shown.result.id)
                                    .map(|v| (*v, m.case.as_str()))
                            });
                            let spread = whiskers.and_then(|w| {
                                w.p5_p95.get(&shown.result.id).map(|&r| (r, w.stale))
                            });
                            let marks = RowMarks {
                                baseline: baseline_value,
                                measured: measured_value,
                                spread,
                            };
                            metric_row_ui(ui, shown, marks, targets, bar_width);
                            ui.end_row();
                        }
                    });
            });
    }
}

fn legend_swatch_ui(ui: &mut egui::Ui, colour: egui::Color32, text: &str) {
    let (rect, _) = ui.allocate_exact_size(egui::vec2(12.0, 12.0), egui::Sense::hover());
    ui.painter().rect_filled(rect, 2.0, colour);
    ui.small(text);
}

/// What a bar marks besides the metric's own value: the baseline's value, a measured run's
/// (with its case) and the variants' p5–p95 (and whether they are of an older setup).
#[derive(Clone, Copy)]
struct RowMarks<'a> {
    baseline: Option<f64>,
    measured: Option<(f64, &'a str)>,
    spread: Option<((f64, f64), bool)>,
}

/// One metric's row: its name, its bar (hover: the numbers) and its value.
fn metric_row_ui(
    ui: &mut egui::Ui,
    shown: &ShownMetric,
    marks: RowMarks<'_>,
    targets: &BTreeMap<String, Target>,
    bar_width: f32,
) {
    let m = &shown.result;
    let target = m
        .target
        .map(|t| (t.min, t.max))
        .or_else(|| targets.get(&m.id).map(|t| (t.min, t.max)));
    metric_name_ui(ui, m);
    let response = metric_bar_ui(ui, shown, target, marks, bar_width);
    response.on_hover_text(bar_hover_text(m, target, marks));
    metric_value_ui(ui, shown);
}

/// The metric's id and name, shortened when long (in full on hover).
fn metric_name_ui(ui: &mut egui::Ui, m: &MetricResult) {
    let name = if m.name.is_empty() {
        m.id.clone()
    } else {
        format!("{} {}", m.id, m.name)
    };
    // Long catalogue names would push the bars out of the window: shorten, full name on hover.
    const NAME_CHARS: usize = 34;
    if name.chars().count() > NAME_CHARS {
        let short: String = name.chars().take(NAME_CHARS - 1).collect();
        ui.label(format!("{short}…")).on_hover_text(name);
    } else {
        ui.label(name);
    }
}

/// The bar: the target band, the baseline's line, the variants' whisker, the measured
/// diamond and the current value's dot, on a scale that covers them all with margin. An open
/// side of a one-sided target (±∞) does not count for the scale; its band runs to the edge.
fn metric_bar_ui(
    ui: &mut egui::Ui,
    shown: &ShownMetric,
    target: Option<(f64, f64)>,
    marks: RowMarks<'_>,
    bar_width: f32,
) -> egui::Response {
    let m = &shown.result;
    let (rect, response) =
        ui.allocate_exact_size(egui::vec2(bar_width, 16.0), egui::Sense::hover());
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in [
        target.map(|t| t.0),
        target.map(|t| t.1),
        marks.baseline,
        m.value,
        marks.measured.map(|(v, _)| v),
        marks.spread.map(|((p5, _), _)| p5),
        marks.spread.map(|((_, p95), _)| p95),
    ]
    .into_iter()
    .flatten()
    .filter(|v| v.is_finite())
    {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    let painter = ui.painter_at(rect);
    painter.rect_stroke(
        rect,
        2.0,
        egui::Stroke::new(1.0, ui.visuals().widgets.noninteractive.bg_stroke.color),
        egui::StrokeKind::Inside,
    );
    if lo.is_finite() && hi.is_finite() {
        paint_bar(ui, &painter, rect, (lo, hi), shown, target, marks);
    }
    response
}

/// Paints the bar's band and markers between `lo` and `hi` (before the margin).
fn paint_bar(
    ui: &egui::Ui,
    painter: &egui::Painter,
    rect: egui::Rect,
    (lo, hi): (f64, f64),
    shown: &ShownMetric,
    target: Option<(f64, f64)>,
    marks: RowMarks<'_>,
) {
    let m = &shown.result;
    let span = (hi - lo).max(1e-9 * lo.abs().max(1.0));
    let (lo, hi) = (lo - 0.2 * span, hi + 0.2 * span);
    let x_of = |v: f64| rect.left() + ((v - lo) / (hi - lo)) as f32 * rect.width();
    if let Some((t_lo, t_hi)) = target {
        let left = if t_lo.is_finite() {
            x_of(t_lo)
        } else {
            rect.left()
        };
        let right = if t_hi.is_finite() {
            x_of(t_hi)
        } else {
            rect.right()
        };
        let band = egui::Rect::from_x_y_ranges(left..=right, rect.y_range());
        painter.rect_filled(
            band.shrink2(egui::vec2(0.0, 2.0)),
            1.0,
            ui.visuals().widgets.inactive.bg_fill,
        );
    }
    if let Some(b) = marks.baseline {
        let x = x_of(b);
        painter.line_segment(
            [
                egui::pos2(x, rect.top() + 1.0),
                egui::pos2(x, rect.bottom() - 1.0),
            ],
            egui::Stroke::new(3.0, BASELINE_COLOUR),
        );
    }
    if let Some(((p5, p95), stale)) = marks.spread {
        // A whisker through the bar's middle with end ticks: where the variants' metric
        // lies, against the band, under the markers of the nominal car.
        let colour = ui.visuals().text_color();
        let colour = if stale {
            colour.gamma_multiply(0.35)
        } else {
            colour
        };
        let stroke = egui::Stroke::new(1.5, colour);
        let (a, b, y) = (x_of(p5), x_of(p95), rect.center().y);
        painter.line_segment([egui::pos2(a, y), egui::pos2(b, y)], stroke);
        for x in [a, b] {
            painter.line_segment([egui::pos2(x, y - 4.0), egui::pos2(x, y + 4.0)], stroke);
        }
    }
    if let Some((v, _)) = marks.measured {
        // A diamond outline: it stays readable under and over the current marker's dot.
        let c = egui::pos2(x_of(v), rect.center().y);
        let r = 6.0;
        painter.add(egui::Shape::convex_polygon(
            vec![
                egui::pos2(c.x, c.y - r),
                egui::pos2(c.x + r, c.y),
                egui::pos2(c.x, c.y + r),
                egui::pos2(c.x - r, c.y),
            ],
            egui::Color32::TRANSPARENT,
            egui::Stroke::new(2.0, MEASURED_COLOUR),
        ));
    }
    if let Some(v) = m.value {
        let colour = match m.within {
            Some(true) => WITHIN_COLOUR,
            Some(false) => OUTSIDE_COLOUR,
            None => ui.visuals().text_color(),
        };
        let colour = if shown.stale {
            colour.gamma_multiply(0.4)
        } else {
            colour
        };
        let centre = egui::pos2(x_of(v), rect.center().y);
        if m.censored.is_some() {
            // Censored above: the true value lies somewhere right of the marker.
            painter.line_segment(
                [centre, egui::pos2(rect.right() - 1.0, centre.y)],
                egui::Stroke::new(2.0, colour),
            );
        }
        painter.circle_filled(centre, 5.0, colour);
    }
}

/// The hover text of a bar: target, baseline, measured and variants' values, threshold note.
fn bar_hover_text(m: &MetricResult, target: Option<(f64, f64)>, marks: RowMarks<'_>) -> String {
    let target_text = match target {
        None => "no target".to_string(),
        Some((a, b)) if a.is_finite() && b.is_finite() => {
            format!("target {} … {}", format_value(a), format_value(b))
        }
        Some((a, _)) if a.is_finite() => format!("target ≥ {}", format_value(a)),
        Some((_, b)) if b.is_finite() => format!("target ≤ {}", format_value(b)),
        Some(_) => "target: any value".to_string(),
    };
    let baseline_text = marks.baseline.map_or_else(
        || "baseline –".to_string(),
        |b| format!("baseline {}", format_value(b)),
    );
    let measured_text = marks.measured.map_or_else(String::new, |(v, case)| {
        format!(", measured {} ({case})", format_value(v))
    });
    let spread_text = marks.spread.map_or_else(String::new, |((p5, p95), stale)| {
        let old = if stale { " (of an earlier setup)" } else { "" };
        format!(
            ", variants p5 {} … p95 {}{old}",
            format_value(p5),
            format_value(p95)
        )
    });
    let note_text = m
        .threshold_note()
        .map_or_else(String::new, |note| format!("\n{note}"));
    format!(
        "{}: {target_text}, {baseline_text}{measured_text}{spread_text}{note_text}",
        m.id
    )
}

/// The value with its unit and range status, shortened when long (in full on hover).
fn metric_value_ui(ui: &mut egui::Ui, shown: &ShownMetric) {
    let m = &shown.result;
    let value_text = match (m.value, &m.refused) {
        (Some(v), _) => {
            let status = match (m.within, m.censored) {
                (Some(true), _) => " (in range)",
                (Some(false), _) => " (out of range)",
                // A bound the target cannot place: say so rather than leave it looking in range.
                (None, Some(_)) => " (beyond the analysed band: range undecided)",
                (None, None) => "",
            };
            let stale = if shown.stale { " (previous run)" } else { "" };
            format!(
                "{}{} {}{status}{stale}",
                m.bound_mark(),
                format_value(v),
                m.unit
            )
        }
        (None, Some(reason)) => format!("– ({reason})"),
        (None, None) => "–".to_string(),
    };
    // A refusal's reason can be a sentence: shortened here, in full on hover.
    const VALUE_CHARS: usize = 30;
    let full = value_text.clone();
    let value_text = if value_text.chars().count() > VALUE_CHARS {
        let short: String = value_text.chars().take(VALUE_CHARS - 1).collect();
        format!("{short}…")
    } else {
        value_text
    };
    let response = match m.within {
        Some(false) => ui.colored_label(OUTSIDE_COLOUR, value_text),
        _ => ui.label(value_text),
    };
    if full.chars().count() > VALUE_CHARS {
        response.on_hover_text(full);
    }
}
