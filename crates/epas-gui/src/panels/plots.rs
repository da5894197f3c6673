//! The result plots (egui_plot): SWT–SWA hysteresis of the on-centre weave, the ramp's SWT
//! against ay and SWA, the sweep's frequency response and the sine-with-dwell yaw rates. Each
//! draws the current setup over the baseline, and an open measurement's run over both where
//! it is the plotted case. The data are prepared off the UI thread ([`PlotData`],
//! [`crate::measurement::LoadedMeasurement::plots`]); here they are only drawn.

use egui_plot::{Legend, Line, LineStyle, Plot, PlotPoints};

use epas_core::plot_data::{FrequencyResponse, PlotData, RAMP_CASE, SWEEP_CASE, Series};

use super::{BASELINE_COLOUR, CURRENT_COLOUR, MEASURED_COLOUR};

/// Title of the hysteresis plot (tests look for it).
pub const HYSTERESIS_TITLE: &str = "SWT–SWA hysteresis (OC-100-ay3)";

fn current_line(series: &Series) -> Line<'static> {
    Line::new(
        format!("current {}", series.name),
        PlotPoints::from(series.points.clone()),
    )
    .color(CURRENT_COLOUR)
    .width(2.0)
}

/// The measured series is already named ("measured FILE").
fn measured_line(series: &Series) -> Line<'static> {
    Line::new(series.name.clone(), PlotPoints::from(series.points.clone()))
        .color(MEASURED_COLOUR)
        .width(1.5)
}

fn baseline_line(series: &Series) -> Line<'static> {
    Line::new(
        format!("baseline {}", series.name),
        PlotPoints::from(series.points.clone()),
    )
    .color(BASELINE_COLOUR)
    .style(LineStyle::dashed_loose())
}

/// The series one plot draws: the current setup's, the baseline's and a measured run's.
#[derive(Clone, Copy, Default)]
struct Layers<'a> {
    current: Option<&'a Series>,
    baseline: Option<&'a Series>,
    measured: Option<&'a Series>,
}

/// A titled plot of one current series over its baseline (and a measured run).
fn overlay_plot_ui(
    ui: &mut egui::Ui,
    id: &str,
    title: &str,
    (x_label, y_label): (&str, &str),
    layers: Layers<'_>,
    height: f32,
) {
    ui.strong(title);
    plot_body_ui(ui, id, (x_label, y_label), layers, height);
}

/// The plot of [`overlay_plot_ui`] without its title.
fn plot_body_ui(
    ui: &mut egui::Ui,
    id: &str,
    (x_label, y_label): (&str, &str),
    layers: Layers<'_>,
    height: f32,
) {
    let Layers {
        current,
        baseline,
        measured,
    } = layers;
    if current.is_none() && baseline.is_none() {
        ui.weak("No data yet: waiting for the evaluation.");
    }
    Plot::new(id)
        .height(height)
        .legend(Legend::default())
        .x_axis_label(x_label)
        .y_axis_label(y_label)
        .allow_scroll(false)
        .show(ui, |plot_ui| {
            if let Some(b) = baseline {
                plot_ui.line(baseline_line(b));
            }
            if let Some(c) = current {
                plot_ui.line(current_line(c));
            }
            // Over the simulated curves: where they agree, the current one shows at its edges.
            if let Some(m) = measured {
                plot_ui.line(measured_line(m));
            }
        });
}

/// The on-centre weave's SWT over SWA, current against baseline (and a measured weave): the
/// steady cycles only (the metrics' analysis window), or why they could not be found, never
/// the start transient.
pub fn hysteresis_plot_ui(
    ui: &mut egui::Ui,
    current: &PlotData,
    baseline: Option<&PlotData>,
    measured: Option<&PlotData>,
    height: f32,
) {
    ui.strong(HYSTERESIS_TITLE);
    let window_text = |data: &PlotData| {
        data.hysteresis_window.map(|w| {
            format!(
                "{} steady cycles, t = {:.1}–{:.1} s",
                w.cycles, w.start_s, w.end_s
            )
        })
    };
    match (&current.hysteresis_refusal, window_text(current)) {
        (Some(why), _) => {
            ui.colored_label(
                ui.visuals().warn_fg_color,
                format!("No steady cycles to show: {why}"),
            );
        }
        (None, Some(text)) => {
            let base = baseline.and_then(window_text);
            ui.weak(match base {
                Some(b) if b != text => format!("current: {text}; baseline: {b}"),
                _ => format!("{text} (after the fade-in and the first cycle)"),
            });
        }
        (None, None) => {}
    }
    if let Some(why) = baseline.and_then(|b| b.hysteresis_refusal.as_ref()) {
        ui.weak(format!("Baseline: no steady cycles: {why}"));
    }
    if let Some(m) = measured {
        if let Some(why) = &m.hysteresis_refusal {
            ui.colored_label(
                ui.visuals().warn_fg_color,
                format!("Measured: no steady cycles: {why}"),
            );
        } else if let Some(w) = m.hysteresis_window {
            ui.weak(format!(
                "measured: {} steady cycles, t = {:.1}–{:.1} s",
                w.cycles, w.start_s, w.end_s
            ));
        }
    }
    plot_body_ui(
        ui,
        "hysteresis-plot",
        ("SWA [deg]", "SWT [N·m]"),
        Layers {
            current: current.hysteresis.as_ref(),
            baseline: baseline.and_then(|b| b.hysteresis.as_ref()),
            measured: measured.and_then(|m| m.hysteresis.as_ref()),
        },
        height,
    );
}

/// The ramp's SWT over ay and SWT over SWA, side by side (with a measured ramp over them).
pub fn ramp_plots_ui(
    ui: &mut egui::Ui,
    current: &PlotData,
    baseline: Option<&PlotData>,
    measured: Option<&PlotData>,
    height: f32,
) {
    ui.columns(2, |columns| {
        overlay_plot_ui(
            &mut columns[0],
            "ramp-swt-ay",
            &format!("SWT against ay ({RAMP_CASE})"),
            ("ay [g]", "SWT [N·m]"),
            Layers {
                current: current.ramp_swt_vs_ay.as_ref(),
                baseline: baseline.and_then(|b| b.ramp_swt_vs_ay.as_ref()),
                measured: measured.and_then(|m| m.ramp_swt_vs_ay.as_ref()),
            },
            height,
        );
        overlay_plot_ui(
            &mut columns[1],
            "ramp-swt-swa",
            &format!("SWT against SWA ({RAMP_CASE})"),
            ("SWA [deg]", "SWT [N·m]"),
            Layers {
                current: current.ramp_swt_vs_swa.as_ref(),
                baseline: baseline.and_then(|b| b.ramp_swt_vs_swa.as_ref()),
                measured: measured.and_then(|m| m.ramp_swt_vs_swa.as_ref()),
            },
            height,
        );
    });
}

fn response_series(
    name: &str,
    response: Option<&FrequencyResponse>,
    phase: bool,
) -> Option<Series> {
    response.map(|r| Series {
        name: name.to_string(),
        points: if phase {
            r.phase_deg.clone()
        } else {
            r.gain.clone()
        },
    })
}

/// One plot of the frequency response: the gain or the phase of one response of the sweep.
struct ResponsePlot {
    /// The egui id of the plot.
    id: &'static str,
    /// The title, before "(SWEEP_CASE)".
    title: &'static str,
    /// The series' name in the legend (after "current"/"baseline").
    name: &'static str,
    y_label: &'static str,
    response: fn(&PlotData) -> Option<&FrequencyResponse>,
    /// The phase, else the gain.
    phase: bool,
}

/// The frequency-response plots by column: yaw rate on the left, ay on the right; gain above
/// phase.
const RESPONSE_PLOTS: [[ResponsePlot; 2]; 2] = [
    [
        ResponsePlot {
            id: "fr-yaw-gain",
            title: "Yaw-rate gain",
            name: "yaw gain",
            y_label: "yaw rate / SWA [(deg/s)/deg]",
            response: |p| p.yaw_response.as_ref(),
            phase: false,
        },
        ResponsePlot {
            id: "fr-yaw-phase",
            title: "Yaw-rate phase",
            name: "yaw phase",
            y_label: "phase [deg]",
            response: |p| p.yaw_response.as_ref(),
            phase: true,
        },
    ],
    [
        ResponsePlot {
            id: "fr-ay-gain",
            title: "Lateral-acceleration gain",
            name: "ay gain",
            y_label: "ay / SWA [g/100 deg]",
            response: |p| p.ay_response.as_ref(),
            phase: false,
        },
        ResponsePlot {
            id: "fr-ay-phase",
            title: "Lateral-acceleration phase",
            name: "ay phase",
            y_label: "phase [deg]",
            response: |p| p.ay_response.as_ref(),
            phase: true,
        },
    ],
];

/// Frequency response of the sweep: yaw-rate and ay gain, and their phase.
pub fn frequency_response_ui(
    ui: &mut egui::Ui,
    current: &PlotData,
    baseline: Option<&PlotData>,
    height: f32,
) {
    ui.columns(2, |columns| {
        for (ui, plots) in columns.iter_mut().zip(&RESPONSE_PLOTS) {
            for plot in plots {
                let series = |data: Option<&PlotData>| {
                    response_series(plot.name, data.and_then(plot.response), plot.phase)
                };
                overlay_plot_ui(
                    ui,
                    plot.id,
                    &format!("{} ({SWEEP_CASE})", plot.title),
                    ("frequency [Hz]", plot.y_label),
                    Layers {
                        current: series(Some(current)).as_ref(),
                        baseline: series(baseline).as_ref(),
                        measured: None,
                    },
                    height,
                );
            }
        }
    });
}

/// Yaw rate over time of every sine-with-dwell run (current solid, baseline dashed).
pub fn swd_plot_ui(
    ui: &mut egui::Ui,
    current: &PlotData,
    baseline: Option<&PlotData>,
    height: f32,
) {
    ui.strong("Sine with dwell: yaw rate (SWD series)");
    if current.swd_yaw_rate.is_empty() {
        ui.weak("No sine-with-dwell runs yet.");
    }
    let current_runs = current.swd_yaw_rate.clone();
    let baseline_runs = baseline.map(|b| b.swd_yaw_rate.clone()).unwrap_or_default();
    Plot::new("swd-yaw-rate")
        .height(height)
        .legend(Legend::default())
        .x_axis_label("time [s]")
        .y_axis_label("yaw rate [deg/s]")
        .allow_scroll(false)
        .show(ui, move |plot_ui| {
            for s in &baseline_runs {
                plot_ui.line(
                    Line::new("baseline", PlotPoints::from(s.points.clone()))
                        .color(BASELINE_COLOUR.gamma_multiply(0.6))
                        .style(LineStyle::dashed_loose()),
                );
            }
            let n = current_runs.len().max(1) as f32;
            for (i, s) in current_runs.iter().enumerate() {
                // Later (larger) runs drawn stronger.
                let strength = 0.35 + 0.65 * (i as f32 + 1.0) / n;
                plot_ui.line(
                    Line::new(s.name.clone(), PlotPoints::from(s.points.clone()))
                        .color(CURRENT_COLOUR.gamma_multiply(strength)),
                );
            }
        });
}
