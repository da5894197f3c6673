//! The correlation table of an open measurement: per metric of the run the simulated value (of
//! the latest evaluation of its case), the measured one, sim − meas, the relative difference
//! and the unit, then the RMS of the relative differences, as `epas-tuner correlate` prints.

use crate::measurement::ShownCorrelation;

use super::MEASURED_COLOUR;
use super::metric_bars::format_value;

/// Title of the collapsible section (tests look for it).
pub const CORRELATION_TITLE: &str = "Correlation with measurement";
/// Prefix of the RMS line (tests look for it).
pub const RMS_LABEL: &str = "RMS of the relative differences:";

/// What the section shows.
pub struct CorrelationView<'a> {
    /// The file name of the open measurement; None while the first one is being read.
    pub label: Option<&'a str>,
    /// The case it was matched to.
    pub case: &'a str,
    pub correlation: Option<&'a ShownCorrelation>,
    /// Why there is no up-to-date correlation.
    pub problem: Option<&'a str>,
    /// A file is being read.
    pub loading: bool,
}

/// The collapsible "Correlation with measurement" section.
pub fn correlation_ui(ui: &mut egui::Ui, view: &CorrelationView<'_>) {
    egui::CollapsingHeader::new(CORRELATION_TITLE)
        .id_salt("correlation-section")
        .default_open(true)
        .show(ui, |ui| correlation_body_ui(ui, view));
}

fn correlation_body_ui(ui: &mut egui::Ui, view: &CorrelationView<'_>) {
    if view.loading {
        ui.horizontal(|ui| {
            ui.spinner();
            ui.label("Reading the measurement…");
        });
    }
    let Some(label) = view.label else {
        return;
    };
    match view.correlation {
        Some(c) => {
            ui.colored_label(
                MEASURED_COLOUR,
                format!(
                    "{label}: matched to case {} ({}, {:.0} km/h)",
                    c.run.case, c.run.manoeuvre, c.run.speed_kph
                ),
            );
            if c.stale {
                ui.weak("Simulated side from the previous run: waiting for its case's evaluation.");
            }
        }
        None => {
            ui.colored_label(
                MEASURED_COLOUR,
                format!("{label}: matched to case {}", view.case),
            );
        }
    }
    if let Some(why) = view.problem {
        ui.colored_label(ui.visuals().warn_fg_color, why);
    }
    let Some(c) = view.correlation else {
        if view.problem.is_none() {
            ui.weak("Waiting for the evaluation of the case…");
        }
        return;
    };
    let num = |v: Option<f64>| v.map_or_else(|| "—".to_owned(), format_value);
    // In its own horizontal scroll area: a narrow column scrolls the table, never pushes the
    // metric bars beside it out of the window.
    egui::ScrollArea::horizontal()
        .id_salt("correlation-scroll")
        .show(ui, |ui| correlation_grid_ui(ui, c, &num));
    ui.label(format!(
        "{RMS_LABEL} {}",
        c.run.rms_relative.map_or_else(
            || "— (no metric on both sides)".to_owned(),
            |r| format!("{:.2} %", 100.0 * r)
        )
    ));
}

fn correlation_grid_ui(
    ui: &mut egui::Ui,
    c: &ShownCorrelation,
    num: &dyn Fn(Option<f64>) -> String,
) {
    egui::Grid::new("correlation-grid")
        .num_columns(7)
        .striped(true)
        .spacing([5.0, 2.0])
        .show(ui, |ui| {
            for head in [
                "id",
                "metric",
                "simulated",
                "measured",
                "sim − meas",
                "relative",
                "unit",
            ] {
                ui.strong(head);
            }
            ui.end_row();
            for m in &c.run.metrics {
                ui.label(&m.id);
                // Long catalogue names: shortened, in full (with any refusal) on hover.
                const NAME_CHARS: usize = 11;
                let short = if m.name.chars().count() > NAME_CHARS {
                    let cut: String = m.name.chars().take(NAME_CHARS - 1).collect();
                    format!("{cut}…")
                } else {
                    m.name.clone()
                };
                let hover = match &m.refused {
                    Some(why) => format!("{}: {}\n{why}", m.id, m.name),
                    None => format!("{}: {}", m.id, m.name),
                };
                ui.label(short).on_hover_text(hover);
                ui.label(num(m.simulated));
                ui.colored_label(MEASURED_COLOUR, num(m.measured));
                ui.label(num(m.difference));
                ui.label(
                    m.relative
                        .map_or_else(|| "—".to_owned(), |r| format!("{:+.1} %", 100.0 * r)),
                );
                ui.label(&m.unit);
                ui.end_row();
            }
        });
}
