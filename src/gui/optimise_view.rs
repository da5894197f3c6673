//! The optimisation view: choose a study (parameters with boxes, metrics in the cost, budget),
//! run it in the background with "Optimise", end it with "Stop", watch the iterations live
//! (parameter values, cost and best-so-far, the surrogate mean over the 2-D box with the sampled
//! points) and copy the result into the editable setup with "Apply best".

use std::panic::AssertUnwindSafe;
use std::sync::Arc;
use std::sync::mpsc::{self, Receiver};

use egui_plot::{Heatmap, Legend, Line, MarkerShape, Plot, PlotPoint, PlotPoints, Points};

use crate::evaluation::Cancel;
use crate::setup::Setup;

use super::backend::{
    IterationEvent, ParamBox, StopReason, StudyOutcome, StudyRunner, StudySpec, TunableParam,
};
use super::messages::Messages;
use super::panels::{CURRENT_COLOUR, OUTSIDE_COLOUR};
use super::worker::panic_message;

enum StudyMessage {
    Iteration(IterationEvent),
    Done(Result<StudyOutcome, String>),
}

struct StudyRun {
    cancel: Cancel,
    rx: Receiver<StudyMessage>,
}

/// One candidate parameter of the study editor.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamChoice {
    pub enabled: bool,
    pub bounds: ParamBox,
}

/// What the optimisation view keeps.
pub struct OptimiseState {
    pub choices: Vec<ParamChoice>,
    /// Metric ids ticked for the cost (empty: all metrics with targets).
    pub metric_ids: Vec<String>,
    pub budget: usize,
    /// The spec of the last started study (its parameter order matches the iterations).
    pub running_spec: Option<StudySpec>,
    pub iterations: Vec<IterationEvent>,
    pub outcome: Option<StudyOutcome>,
    run: Option<StudyRun>,
}

impl Default for OptimiseState {
    fn default() -> Self {
        let choice = |param: TunableParam, enabled: bool| {
            let (min, max) = param.default_study_box();
            ParamChoice {
                enabled,
                bounds: ParamBox { param, min, max },
            }
        };
        Self {
            choices: vec![
                choice(
                    TunableParam::BstA {
                        curve: crate::optimise::space::PAPER_BST_CURVE,
                    },
                    true,
                ),
                choice(
                    TunableParam::BstB {
                        curve: crate::optimise::space::PAPER_BST_CURVE,
                    },
                    true,
                ),
                choice(TunableParam::ActiveReturnGain, false),
                choice(TunableParam::ActiveDampingGain, false),
            ],
            metric_ids: Vec::new(),
            budget: 30,
            running_spec: None,
            iterations: Vec::new(),
            outcome: None,
            run: None,
        }
    }
}

impl OptimiseState {
    /// True while a study runs.
    pub fn is_running(&self) -> bool {
        self.run.is_some()
    }

    /// The study as currently chosen in the editor.
    pub fn spec(&self) -> StudySpec {
        StudySpec {
            params: self
                .choices
                .iter()
                .filter(|c| c.enabled)
                .map(|c| c.bounds.clone())
                .collect(),
            metric_ids: self.metric_ids.clone(),
            budget: self.budget,
        }
    }

    /// Restores an editor state from a saved spec (parameters not in the spec are unticked).
    pub fn load_spec(&mut self, spec: &StudySpec) {
        for choice in &mut self.choices {
            choice.enabled = false;
        }
        for b in &spec.params {
            let same_kind = |c: &ParamChoice| {
                std::mem::discriminant(&c.bounds.param) == std::mem::discriminant(&b.param)
            };
            match self.choices.iter_mut().find(|c| same_kind(c)) {
                Some(c) => {
                    c.enabled = true;
                    c.bounds = b.clone();
                }
                None => self.choices.push(ParamChoice {
                    enabled: true,
                    bounds: b.clone(),
                }),
            }
        }
        self.metric_ids = spec.metric_ids.clone();
        self.budget = spec.budget.max(1);
    }

    /// Starts the study on a background thread.
    pub fn start(
        &mut self,
        setup: &Setup,
        runner: Arc<dyn StudyRunner>,
        ctx: &egui::Context,
    ) -> Result<(), String> {
        if self.run.is_some() {
            return Err("a study is already running".into());
        }
        let spec = self.spec();
        if spec.params.is_empty() {
            return Err("Optimise: tick at least one parameter".into());
        }
        let (tx, rx) = mpsc::channel();
        let cancel = Cancel::default();
        let (setup, thread_spec, thread_cancel, ctx) =
            (setup.clone(), spec.clone(), cancel.clone(), ctx.clone());
        std::thread::Builder::new()
            .name("epas-gui-study".into())
            .spawn(move || {
                let iteration_tx = tx.clone();
                let iteration_ctx = ctx.clone();
                let outcome = std::panic::catch_unwind(AssertUnwindSafe(|| {
                    runner.run(&setup, &thread_spec, &thread_cancel, &|event| {
                        let _ = iteration_tx.send(StudyMessage::Iteration(event));
                        iteration_ctx.request_repaint();
                    })
                }));
                let result = outcome.unwrap_or_else(|panic| {
                    Err(format!(
                        "the study worker panicked: {}",
                        panic_message(panic.as_ref())
                    ))
                });
                let _ = tx.send(StudyMessage::Done(result));
                ctx.request_repaint();
            })
            .map_err(|e| format!("could not start the study thread: {e}"))?;
        self.run = Some(StudyRun { cancel, rx });
        self.running_spec = Some(spec);
        self.iterations.clear();
        self.outcome = None;
        Ok(())
    }

    /// Asks the running study to stop (it ends after the evaluation in flight).
    pub fn stop(&mut self) {
        if let Some(run) = &self.run {
            run.cancel.cancel();
        }
    }

    /// Takes the study thread's messages; errors go to `messages`.
    pub fn poll(&mut self, messages: &mut Messages) {
        let Some(run) = &self.run else { return };
        let mut finished = false;
        while let Ok(message) = run.rx.try_recv() {
            match message {
                StudyMessage::Iteration(event) => self.iterations.push(event),
                StudyMessage::Done(Ok(outcome)) => {
                    let text = match outcome.reason {
                        StopReason::BudgetReached => "the budget was used",
                        StopReason::StoppedByUser => "stopped",
                        StopReason::Converged => "converged",
                    };
                    messages.info(format!(
                        "Optimisation finished after {} iterations ({text}).",
                        outcome.iterations
                    ));
                    self.outcome = Some(outcome);
                    finished = true;
                }
                StudyMessage::Done(Err(e)) => {
                    messages.error(format!("Optimisation failed: {e}"));
                    finished = true;
                }
            }
        }
        if finished {
            self.run = None;
        }
    }

    /// Writes the best point into `setup`; false when there is none.
    pub fn apply_best(&self, setup: &mut Setup) -> bool {
        let (Some(outcome), Some(spec)) = (&self.outcome, &self.running_spec) else {
            return false;
        };
        let Some(best) = &outcome.best_x else {
            return false;
        };
        for (b, v) in spec.params.iter().zip(best) {
            b.param.set(setup, *v);
        }
        true
    }
}

/// The study editor, the buttons and the live plots.
pub fn optimise_view_ui(
    ui: &mut egui::Ui,
    state: &mut OptimiseState,
    setup: &mut Setup,
    selected_curve: usize,
    metric_names: &[(String, String)],
    runner: &Arc<dyn StudyRunner>,
    messages: &mut Messages,
) {
    let running = state.is_running();
    ui.heading("Optimisation");
    ui.columns(2, |columns| {
        study_editor_ui(&mut columns[0], state, setup, selected_curve, running);
        metric_choice_ui(&mut columns[1], state, setup, metric_names, running);
    });
    ui.horizontal(|ui| {
        if ui
            .add_enabled(!running, egui::Button::new("Optimise"))
            .clicked()
            && let Err(e) = state.start(setup, runner.clone(), ui.ctx())
        {
            messages.error(e);
        }
        if ui.add_enabled(running, egui::Button::new("Stop")).clicked() {
            state.stop();
        }
        let has_best = state.outcome.as_ref().is_some_and(|o| o.best_x.is_some());
        if ui
            .add_enabled(has_best && !running, egui::Button::new("Apply best"))
            .on_hover_text("copy the best point into the editable setup (undoable)")
            .clicked()
            && state.apply_best(setup)
        {
            messages.info("Applied the best point of the study.");
        }
        if running {
            ui.spinner();
        }
        ui.label(study_status_text(state));
    });
    ui.separator();
    iteration_plots_ui(ui, state, setup);
}

fn study_status_text(state: &OptimiseState) -> String {
    let budget = state
        .running_spec
        .as_ref()
        .map_or(state.budget, |s| s.budget);
    let best = state
        .iterations
        .last()
        .map(|i| i.best)
        .filter(|b| b.is_finite())
        .map_or_else(|| "–".to_string(), |b| format!("{b:.4}"));
    match (&state.outcome, state.is_running()) {
        (_, true) => format!(
            "Iteration {}/{budget}, best J = {best}",
            state.iterations.len()
        ),
        (Some(o), false) => {
            let reason = match o.reason {
                StopReason::BudgetReached => "budget used",
                StopReason::StoppedByUser => "stopped",
                StopReason::Converged => "converged",
            };
            format!(
                "Finished: {} iterations ({reason}), best J = {best}",
                o.iterations
            )
        }
        (None, false) => "No study run yet.".to_string(),
    }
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

fn iteration_plots_ui(ui: &mut egui::Ui, state: &OptimiseState, setup: &Setup) {
    let Some(spec) = &state.running_spec else {
        ui.weak("Press \"Optimise\" to run the study; its iterations appear here live.");
        return;
    };
    let iterations = &state.iterations;
    let height = 200.0;
    ui.columns(2, |columns| {
        let ui = &mut columns[0];
        ui.strong("Parameter values per iteration");
        let lines: Vec<(String, Vec<[f64; 2]>)> = spec
            .params
            .iter()
            .enumerate()
            .map(|(k, b)| {
                let points = iterations
                    .iter()
                    .filter_map(|it| it.x.get(k).map(|v| [it.iteration as f64, *v]))
                    .collect();
                (b.param.label(setup), points)
            })
            .collect();
        Plot::new("study-params-plot")
            .height(height)
            .legend(Legend::default())
            .x_axis_label("iteration")
            .allow_scroll(false)
            .show(ui, move |plot_ui| {
                for (name, points) in lines {
                    plot_ui.line(Line::new(name, PlotPoints::from(points)));
                }
            });
        ui.strong("Cost and best so far per iteration");
        let costs: Vec<[f64; 2]> = iterations
            .iter()
            .filter_map(|it| it.cost.map(|c| [it.iteration as f64, c]))
            .collect();
        let best: Vec<[f64; 2]> = iterations
            .iter()
            .filter(|it| it.best.is_finite())
            .map(|it| [it.iteration as f64, it.best])
            .collect();
        let failed = iterations.iter().filter(|it| it.cost.is_none()).count();
        if failed > 0 {
            ui.colored_label(
                OUTSIDE_COLOUR,
                format!("{failed} iteration(s) failed or had a refused metric (no cost)."),
            );
        }
        Plot::new("study-cost-plot")
            .height(height)
            .legend(Legend::default())
            .x_axis_label("iteration")
            .y_axis_label("cost J")
            .allow_scroll(false)
            .show(ui, move |plot_ui| {
                plot_ui.points(Points::new("cost", PlotPoints::from(costs)).radius(3.0));
                plot_ui
                    .line(Line::new("best so far", PlotPoints::from(best)).color(CURRENT_COLOUR));
            });

        let ui = &mut columns[1];
        ui.strong("Surrogate mean over the parameter box");
        let surrogate = iterations.iter().rev().find_map(|it| it.surrogate.clone());
        if spec.params.len() < 2 {
            ui.weak("The heat map needs two parameters.");
            return;
        }
        if surrogate.is_none() {
            ui.weak("No surrogate yet.");
        }
        let sampled: Vec<[f64; 2]> = iterations
            .iter()
            .filter(|it| it.x.len() >= 2)
            .map(|it| [it.x[0], it.x[1]])
            .collect();
        let best_point: Option<[f64; 2]> = state
            .outcome
            .as_ref()
            .and_then(|o| o.best_x.as_ref())
            .filter(|x| x.len() >= 2)
            .map(|x| [x[0], x[1]]);
        Plot::new("study-surrogate-plot")
            .height(2.0 * height + 30.0)
            .legend(Legend::default())
            .x_axis_label(spec.params[0].param.label(setup))
            .y_axis_label(spec.params[1].param.label(setup))
            .allow_scroll(false)
            .show(ui, move |plot_ui| {
                if let Some(grid) = surrogate {
                    let (w, h) = (
                        grid.x_range.1 - grid.x_range.0,
                        grid.y_range.1 - grid.y_range.0,
                    );
                    plot_ui.add(
                        Heatmap::new(grid.values, grid.cols)
                            .at(PlotPoint::new(grid.x_range.0, grid.y_range.0))
                            .size(w as f32, h as f32)
                            .show_labels(false)
                            .name("surrogate mean"),
                    );
                }
                plot_ui.points(
                    Points::new("sampled points", PlotPoints::from(sampled))
                        .shape(MarkerShape::Circle)
                        .radius(3.5)
                        .color(egui::Color32::WHITE),
                );
                if let Some(b) = best_point {
                    plot_ui.points(
                        Points::new("best", PlotPoints::from(vec![b]))
                            .shape(MarkerShape::Diamond)
                            .radius(6.0)
                            .color(CURRENT_COLOUR),
                    );
                }
            });
    });
}
