//! The optimisation view: choose the seed's three-step process or a single study (parameters
//! with boxes, metrics in the cost, budget), run it in the background with "Optimise", end it
//! with "Stop", watch it live (the current step, its iteration and best cost, the finished
//! steps, parameter values, cost and best-so-far, the surrogate mean over a 2-D step's box with
//! its sampled points) and copy the result into the editable setup with "Apply best".
//!
//! Everything drawn is kept up to date by the session when the study thread's messages arrive
//! ([`OptimiseState::poll`]); a frame only draws it and turns the buttons into
//! [`Session`] calls.

use egui_plot::{Heatmap, Legend, Line, MarkerShape, Plot, PlotPoint, PlotPoints, Points};

use epas_core::setup::Setup;
use epas_optimise::study::{GlobalChoice, box_edge};

use crate::backend::{StopReason, StudyKind, TunableParam, three_step_spec};
use crate::panels::{CURRENT_COLOUR, OUTSIDE_COLOUR};
use crate::session::Session;
/// The optimisation's state lives in the session.
pub use crate::session::study::{OptimiseState, ParamChoice, StepState};

/// Label of the three-step choice (tests click it).
pub const THREE_STEP_LABEL: &str = "Three-step process (seed)";
/// Label of the single-study choice.
pub const SINGLE_STUDY_LABEL: &str = "Single study";

/// Distinct line colours for parameters and steps.
fn palette(i: usize) -> egui::Color32 {
    const COLOURS: [egui::Color32; 6] = [
        egui::Color32::from_rgb(235, 125, 35),
        egui::Color32::from_rgb(60, 140, 220),
        egui::Color32::from_rgb(60, 170, 90),
        egui::Color32::from_rgb(190, 80, 190),
        egui::Color32::from_rgb(200, 170, 40),
        egui::Color32::from_rgb(90, 190, 190),
    ];
    COLOURS[i % COLOURS.len()]
}

/// Room above the data for the step names, as a fraction of the data's top.
const MARKER_HEADROOM: f64 = 0.15;

/// A vertical line where each step starts, with the step's name above `top` (more than one
/// step).
fn step_markers(plot_ui: &mut egui_plot::PlotUi<'_>, starts: &[(f64, String)], top: f64) {
    if starts.len() < 2 {
        return;
    }
    let colour = egui::Color32::from_gray(110);
    for (x, name) in starts {
        // Unnamed: step markers stay out of the legend.
        plot_ui.vline(
            egui_plot::VLine::new("", *x - 0.5)
                .color(colour)
                .style(egui_plot::LineStyle::dashed_dense()),
        );
        plot_ui.text(
            egui_plot::Text::new(
                "",
                PlotPoint::new(*x - 0.5, top * (1.0 + 0.2 * MARKER_HEADROOM)),
                name.as_str(),
            )
            .anchor(egui::Align2::LEFT_BOTTOM)
            .color(colour),
        );
    }
}

/// The session's `[x, y]` points as a plot's.
fn plot_points(points: &[[f64; 2]]) -> PlotPoints<'static> {
    PlotPoints::Owned(points.iter().map(|&[x, y]| PlotPoint::new(x, y)).collect())
}

/// A parameter label without its unit, for compact table cells.
fn short_label(label: &str) -> &str {
    label.split(" [").next().unwrap_or(label)
}

/// The study editor, the buttons, the live status, the steps table and the live plots.
pub fn optimise_view_ui(
    ui: &mut egui::Ui,
    session: &mut Session,
    selected_curve: usize,
    metric_names: &[(String, String)],
) {
    let running = session.optimise().is_running();
    if session.optimise_mut().take_fresh() {
        // New rows change the grids' column widths, which egui settles on the next frame.
        ui.ctx().request_repaint();
    }
    ui.heading("Optimisation");
    let (state, setup) = session.study_editor();
    ui.horizontal(|ui| {
        ui.label("Study:");
        ui.add_enabled_ui(!running, |ui| {
            ui.radio_value(&mut state.kind, StudyKind::ThreeStep, THREE_STEP_LABEL)
                .on_hover_text("the seed paper's process: single metric, weights, multi, global");
            ui.radio_value(&mut state.kind, StudyKind::Single, SINGLE_STUDY_LABEL)
                .on_hover_text("one EGO optimisation of the ticked parameters");
        });
    });
    match state.kind {
        StudyKind::ThreeStep => three_step_summary_ui(ui, setup),
        StudyKind::Single => {
            ui.columns(2, |columns| {
                study_editor_ui(&mut columns[0], state, setup, selected_curve, running);
                metric_choice_ui(&mut columns[1], state, setup, metric_names, running);
            });
        }
    }
    study_buttons_ui(ui, session, running);
    let state = session.optimise();
    steps_table_ui(ui, state);
    if let Some(choice) = state
        .outcome
        .as_ref()
        .and_then(|o| o.global_choice.as_ref())
    {
        global_choice_ui(ui, choice);
    }
    ui.separator();
    iteration_plots_ui(ui, state);
}

/// "Optimise", "Stop", "Apply best" and the live status line.
fn study_buttons_ui(ui: &mut egui::Ui, session: &mut Session, running: bool) {
    ui.horizontal(|ui| {
        if ui
            .add_enabled(!running, egui::Button::new("Optimise"))
            .clicked()
        {
            session.start_study();
        }
        if ui.add_enabled(running, egui::Button::new("Stop")).clicked() {
            session.stop_study();
        }
        let state = session.optimise();
        let has_best = state.outcome.as_ref().is_some_and(|o| !o.tuned.is_empty());
        if ui
            .add_enabled(has_best && !running, egui::Button::new("Apply best"))
            .on_hover_text("copy the tuned parameters into the editable setup (undoable)")
            .clicked()
        {
            session.apply_best();
        }
        if running {
            ui.spinner();
        }
        ui.label(study_status_text(session.optimise()));
    });
}

/// What the three-step process will do, from the core's spec.
fn three_step_summary_ui(ui: &mut egui::Ui, setup: &Setup) {
    let spec = three_step_spec();
    let labels = |params: &[epas_optimise::space::ParamSpec]| {
        params
            .iter()
            .map(|p| {
                let label = TunableParam::from_path(&p.path)
                    .map_or_else(|| p.display_name().to_string(), |t| t.label(setup));
                format!("{} in [{}, {}]", short_label(&label), p.min, p.max)
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    let bst = labels(&spec.bst);
    let metrics = spec.metrics.join(", ");
    ui.strong("The seed paper's three-step process, from the current setup");
    egui::Grid::new("three-step-summary")
        .num_columns(3)
        .striped(true)
        .show(ui, |ui| {
            ui.strong("step");
            ui.strong("what");
            ui.strong("evaluations");
            ui.end_row();
            ui.label("i) single metric");
            ui.label(format!("each of {metrics} alone, over {bst}"));
            ui.label(format!("{} each", spec.budget_single));
            ui.end_row();
            ui.label("ii) weights");
            ui.label("eq. 7: ω = |dM/dA| / M at each single-metric optimum");
            ui.label(format!("3 × {}", spec.metrics.len()));
            ui.end_row();
            ui.label("iii) multi");
            ui.label(format!("{metrics} weighted by ω (eq. 8), over {bst}"));
            ui.label(format!("{}", spec.budget_multi));
            ui.end_row();
            ui.label("iv) global");
            if spec.next.is_empty() {
                // The candidates' short names: the long ones would widen the whole view.
                let names: Vec<&str> = spec
                    .next_candidates
                    .iter()
                    .map(|p| p.display_name())
                    .collect();
                ui.label(format!(
                    "the tuned BST fixed, over up to {} of: {}, those moving the metrics still \
                     outside the most (table below)",
                    spec.next_max,
                    names.join(", ")
                ));
            } else {
                ui.label(format!(
                    "the tuned BST fixed, over {} on the same cost",
                    labels(&spec.next)
                ));
            }
            ui.label(format!("{}", spec.budget_global));
            ui.end_row();
        });
}

fn study_status_text(state: &OptimiseState) -> String {
    let format_best = |b: f64| {
        if b.is_finite() {
            format!("{b:.4}")
        } else {
            "–".to_string()
        }
    };
    match (&state.outcome, state.is_running()) {
        (_, true) => match state.current_step() {
            None => "Starting: evaluating the start setup…".to_string(),
            Some(step) if step.finished.is_some() => {
                let next = if state.kind_of_run() == Some(StudyKind::ThreeStep)
                    && step.info.index + 1 == three_step_spec().metrics.len()
                {
                    "computing the eq. 7 weights"
                } else {
                    "starting the next step"
                };
                format!("Step {} finished; {next}…", step.info.name)
            }
            Some(step) => {
                let of_steps = if state.planned_steps() > 1 {
                    format!(" ({}/{})", step.info.index + 1, state.planned_steps())
                } else {
                    String::new()
                };
                let beside = match state.running_steps() {
                    n if n > 1 => format!("; {} more step(s) running beside it", n - 1),
                    _ => String::new(),
                };
                format!(
                    "Step {}{of_steps}: iteration {}/{}, best J = {}{beside}",
                    step.info.name,
                    step.iterations,
                    step.info.budget,
                    format_best(step.best)
                )
            }
        },
        (Some(o), false) => {
            let reason = match o.reason {
                StopReason::BudgetReached => "budget used",
                StopReason::StoppedByUser => "stopped",
                StopReason::Converged => "converged",
            };
            format!(
                "Finished: {} iterations ({reason}), best J = {}",
                o.iterations,
                o.best_cost.map_or_else(|| "–".to_string(), format_best)
            )
        }
        (None, false) if !state.steps.is_empty() => "The study ended with an error.".to_string(),
        (None, false) => "No study run yet.".to_string(),
    }
}

/// The steps so far: name, best point, best cost, evaluations.
fn steps_table_ui(ui: &mut egui::Ui, state: &OptimiseState) {
    if state.steps.is_empty() {
        return;
    }
    ui.strong("Steps");
    // The long best point goes last and the others get a fixed minimum width: a grid sizes
    // its columns from the previous frame, so a new wider cell would overlap its neighbour.
    egui::Grid::new("study-steps")
        .num_columns(4)
        .min_col_width(80.0)
        .striped(true)
        .show(ui, |ui| {
            ui.strong("step");
            ui.strong("best J");
            ui.strong("evaluations");
            ui.strong("best x");
            ui.end_row();
            for step in &state.steps {
                ui.label(&step.info.name);
                let best = match &step.finished {
                    Some((_, cost)) => *cost,
                    None => Some(step.best).filter(|b| b.is_finite()),
                };
                ui.label(best.map_or_else(|| "–".to_string(), |c| format!("{c:.4}")));
                ui.label(format!("{}/{}", step.iterations, step.info.budget));
                match &step.finished {
                    Some((x, _)) => {
                        // A best value on the box's edge says so: the optimum may lie beyond.
                        let point = step
                            .info
                            .params
                            .iter()
                            .zip(x)
                            .enumerate()
                            .map(|(i, (p, v))| {
                                let edge = step
                                    .info
                                    .bounds
                                    .get(i)
                                    .and_then(|&(lo, hi)| box_edge(lo, hi, *v))
                                    .map_or_else(String::new, |e| format!(" ({e} edge)"));
                                format!("{} = {v:.4}{edge}", short_label(p))
                            })
                            .collect::<Vec<_>>()
                            .join(", ");
                        ui.label(point);
                    }
                    None => {
                        ui.weak("running…");
                    }
                }
                ui.end_row();
            }
        });
}

/// How the global step's parameters were chosen: each candidate's effect on the metrics
/// still outside after the multi step (|ΔM| over the box, in target bands).
fn global_choice_ui(ui: &mut egui::Ui, choice: &GlobalChoice) {
    ui.strong(format!(
        "Global step's parameters: effect over each box on {} (|ΔM| / target band)",
        choice.metrics.join(", ")
    ));
    egui::Grid::new("study-global-choice")
        .num_columns(3)
        .min_col_width(80.0)
        .striped(true)
        .show(ui, |ui| {
            ui.strong("parameter");
            ui.strong("effect");
            ui.strong("chosen");
            ui.end_row();
            for row in &choice.rows {
                ui.label(format!(
                    "{} [{}, {}]",
                    row.param.display_name(),
                    row.param.min,
                    row.param.max
                ));
                ui.label(format!("{:.3}", row.score));
                match &row.failure {
                    Some(why) => {
                        ui.weak("failed").on_hover_text(why);
                    }
                    None => {
                        ui.label(if row.chosen { "yes" } else { "–" });
                    }
                }
                ui.end_row();
            }
        });
}

fn study_editor_ui(
    ui: &mut egui::Ui,
    state: &mut OptimiseState,
    setup: &Setup,
    selected_curve: usize,
    running: bool,
) {
    ui.strong("Parameters and their boxes");
    egui::Grid::new("study-params")
        .num_columns(3)
        .show(ui, |ui| {
            for (i, choice) in state.choices.iter_mut().enumerate() {
                if !running
                    && let TunableParam::BstA { curve } | TunableParam::BstB { curve } =
                        &mut choice.bounds.param
                {
                    *curve = selected_curve;
                }
                let label = choice.bounds.param.label(setup);
                let check =
                    ui.add_enabled(!running, egui::Checkbox::new(&mut choice.enabled, label));
                let (lo, hi) = choice.bounds.param.allowed_range();
                let speed = (hi - lo) / 500.0;
                ui.add_enabled(
                    !running,
                    egui::DragValue::new(&mut choice.bounds.min)
                        .range(lo..=hi)
                        .speed(speed)
                        .prefix("min ")
                        .max_decimals(4),
                )
                .labelled_by(check.id)
                .on_hover_text(format!("lower bound of parameter {i}"));
                ui.add_enabled(
                    !running,
                    egui::DragValue::new(&mut choice.bounds.max)
                        .range(lo..=hi)
                        .speed(speed)
                        .prefix("max ")
                        .max_decimals(4),
                )
                .labelled_by(check.id)
                .on_hover_text(format!("upper bound of parameter {i}"));
                ui.end_row();
            }
        });
    ui.horizontal(|ui| {
        let label = ui.label("Budget [evaluations]");
        ui.add_enabled(
            !running,
            egui::DragValue::new(&mut state.budget)
                .range(2..=1000)
                .speed(1),
        )
        .labelled_by(label.id);
    });
}

fn metric_choice_ui(
    ui: &mut egui::Ui,
    state: &mut OptimiseState,
    setup: &Setup,
    metric_names: &[(String, String)],
    running: bool,
) {
    ui.strong("Metrics in the cost (none ticked: every metric with a target)");
    egui::ScrollArea::vertical()
        .id_salt("study-metrics")
        .max_height(150.0)
        .show(ui, |ui| {
            for id in setup.targets.keys() {
                let name = metric_names
                    .iter()
                    .find(|(m, _)| m == id)
                    .map_or("", |(_, n)| n.as_str());
                let mut on = state.metric_ids.contains(id);
                if ui
                    .add_enabled(
                        !running,
                        egui::Checkbox::new(&mut on, format!("{id} {name}")),
                    )
                    .changed()
                {
                    if on {
                        state.metric_ids.push(id.clone());
                    } else {
                        state.metric_ids.retain(|m| m != id);
                    }
                }
            }
        });
}

/// The step whose surrogate the heat map shows: the current step when it is 2-D, else the
/// latest 2-D step.
fn heat_map_step(state: &OptimiseState) -> Option<&StepState> {
    state
        .current_step()
        .filter(|s| s.info.params.len() == 2)
        .or_else(|| state.steps.iter().rev().find(|s| s.info.params.len() == 2))
}

fn iteration_plots_ui(ui: &mut egui::Ui, state: &OptimiseState) {
    if state.running_spec.is_none() {
        ui.weak("Press \"Optimise\" to run the study; its iterations appear here live.");
        return;
    }
    let plots = state.plots();
    let height = 200.0;
    ui.columns(2, |columns| {
        let ui = &mut columns[0];
        ui.strong("Parameter values per iteration");
        Plot::new("study-params-plot")
            .height(height)
            .legend(Legend::default())
            .x_axis_label("iteration (whole study)")
            .y_axis_label("position in box [0–1]")
            .include_y(0.0)
            .include_y(1.0 + MARKER_HEADROOM)
            .allow_scroll(false)
            .show(ui, |plot_ui| {
                step_markers(plot_ui, &plots.step_starts, 1.0);
                for line in &plots.params {
                    plot_ui.line(
                        Line::new(line.label.as_str(), plot_points(&line.points))
                            .color(palette(line.colour)),
                    );
                }
            });
        ui.strong("Cost and best so far per iteration");
        if plots.failed > 0 {
            ui.colored_label(
                OUTSIDE_COLOUR,
                format!(
                    "{} iteration(s) failed or had a refused metric (no cost).",
                    plots.failed
                ),
            );
        }
        let single = plots.best.len() <= 1;
        let top = plots
            .costs
            .iter()
            .map(|p| p[1])
            .filter(|y| y.is_finite())
            .fold(0.0_f64, f64::max);
        Plot::new("study-cost-plot")
            .height(height)
            .legend(Legend::default())
            .x_axis_label("iteration (whole study)")
            .y_axis_label("cost J")
            .include_y(0.0)
            .include_y(top * (1.0 + MARKER_HEADROOM))
            .allow_scroll(false)
            .show(ui, |plot_ui| {
                step_markers(plot_ui, &plots.step_starts, top);
                plot_ui.points(Points::new("cost", plot_points(&plots.costs)).radius(3.0));
                // Costs of different steps measure different metrics: one best line per step,
                // under one legend entry.
                for (i, (_, points)) in plots.best.iter().enumerate() {
                    let colour = if single { CURRENT_COLOUR } else { palette(i) };
                    plot_ui.line(
                        Line::new("best so far (per step)", plot_points(points))
                            .color(colour)
                            .width(2.0),
                    );
                }
            });

        let ui = &mut columns[1];
        surrogate_ui(ui, state, 2.0 * height + 30.0);
    });
}

/// The surrogate mean of the latest 2-D step with its sampled points and best point.
fn surrogate_ui(ui: &mut egui::Ui, state: &OptimiseState, height: f32) {
    let Some(step) = heat_map_step(state) else {
        ui.strong("Surrogate mean over the parameter box");
        ui.weak(match state.current_step() {
            Some(s) => format!(
                "The heat map needs a step with two parameters; step {} has {}.",
                s.info.name,
                s.info.params.len()
            ),
            None => "The heat map needs two parameters.".to_string(),
        });
        return;
    };
    ui.strong(format!(
        "Surrogate mean over the parameter box (step {})",
        step.info.name
    ));
    if let Some(current) = state.current_step()
        && current.info.index != step.info.index
    {
        ui.weak(format!(
            "Step {} has {} parameter(s): the map shows step {}.",
            current.info.name,
            current.info.params.len(),
            step.info.name
        ));
    } else if step.surrogate.is_none() {
        ui.weak("No surrogate yet.");
    }
    let best_point = step
        .finished
        .as_ref()
        .filter(|(x, cost)| x.len() == 2 && cost.is_some())
        .map(|(x, _)| PlotPoint::new(x[0], x[1]));
    Plot::new("study-surrogate-plot")
        .height(height)
        .legend(Legend::default())
        .x_axis_label(step.info.params[0].clone())
        .y_axis_label(step.info.params[1].clone())
        .allow_scroll(false)
        .show(ui, |plot_ui| {
            if let Some(grid) = &step.surrogate {
                let (w, h) = (
                    grid.x_range.1 - grid.x_range.0,
                    grid.y_range.1 - grid.y_range.0,
                );
                plot_ui.add(
                    Heatmap::new(grid.values.clone(), grid.cols)
                        .at(PlotPoint::new(grid.x_range.0, grid.y_range.0))
                        .size(w as f32, h as f32)
                        .show_labels(false)
                        .name("surrogate mean"),
                );
            }
            plot_ui.points(
                Points::new("sampled points", plot_points(step.sampled()))
                    .shape(MarkerShape::Circle)
                    .radius(3.5)
                    .color(egui::Color32::WHITE),
            );
            if let Some(b) = best_point {
                plot_ui.points(
                    Points::new("best", PlotPoints::Owned(vec![b]))
                        .shape(MarkerShape::Diamond)
                        .radius(6.0)
                        .color(CURRENT_COLOUR),
                );
            }
        });
}
