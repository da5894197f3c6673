//! The sensitivity view: the seed paper's Figure 12 table (normalised one-at-a-time
//! sensitivity of every metric to every chosen parameter), coloured by sign and size, run in
//! the background from a button.

use std::sync::Arc;
use std::sync::mpsc::Receiver;

use epas_core::evaluation::Cancel;
use epas_core::setup::Setup;

use crate::backend::{SensitivityRequest, SensitivityRunner, SensitivityView, TunableParam};
use crate::messages::Messages;
use crate::worker::{JobMessage, spawn_job};

struct SensitivityRun {
    cancel: Cancel,
    rx: Receiver<JobMessage<SensitivityView>>,
}

/// What the sensitivity view keeps.
pub struct SensitivityState {
    /// Candidate parameters and whether each is ticked.
    pub params: Vec<(TunableParam, bool)>,
    /// Points per parameter over its range (seed eq. 3 sweep).
    pub steps: usize,
    pub table: Option<SensitivityView>,
    pub progress: (usize, usize),
    run: Option<SensitivityRun>,
}

impl Default for SensitivityState {
    fn default() -> Self {
        Self {
            params: vec![
                (
                    TunableParam::BstA {
                        curve: epas_optimise::space::PAPER_BST_CURVE,
                    },
                    true,
                ),
                (
                    TunableParam::BstB {
                        curve: epas_optimise::space::PAPER_BST_CURVE,
                    },
                    true,
                ),
                (TunableParam::ActiveReturnGain, true),
                (TunableParam::ActiveDampingGain, true),
                (TunableParam::ActiveDampingFadeTorque, false),
                (TunableParam::ActiveReturnFadeTorque, false),
            ],
            steps: 5,
            table: None,
            progress: (0, 0),
            run: None,
        }
    }
}

impl SensitivityState {
    /// True while a sensitivity study runs.
    pub fn is_running(&self) -> bool {
        self.run.is_some()
    }

    /// Starts the study on a background thread.
    pub fn start(
        &mut self,
        setup: &Setup,
        runner: Arc<dyn SensitivityRunner>,
        ctx: &egui::Context,
    ) -> Result<(), String> {
        if self.run.is_some() {
            return Err("a sensitivity study is already running".into());
        }
        let spec = SensitivityRequest {
            params: self
                .params
                .iter()
                .filter(|(_, on)| *on)
                .map(|(p, _)| *p)
                .collect(),
            steps: self.steps,
        };
        if spec.params.is_empty() {
            return Err("sensitivity: tick at least one parameter".into());
        }
        let cancel = Cancel::default();
        let (setup, thread_cancel) = (setup.clone(), cancel.clone());
        let rx = spawn_job(
            "epas-gui-sensitivity",
            "sensitivity",
            ctx,
            move |progress| runner.run(&setup, &spec, &thread_cancel, progress),
        )?;
        self.run = Some(SensitivityRun { cancel, rx });
        self.progress = (0, 0);
        Ok(())
    }

    /// Asks the running study to stop.
    pub fn stop(&mut self) {
        if let Some(run) = &self.run {
            run.cancel.cancel();
        }
    }

    /// Takes the thread's messages; errors go to `messages`.
    pub fn poll(&mut self, messages: &mut Messages) {
        let Some(run) = &self.run else { return };
        let mut finished = false;
        while let Ok(message) = run.rx.try_recv() {
            match message {
                JobMessage::Progress(done, total) => self.progress = (done, total),
                JobMessage::Done(Ok(table)) => {
                    self.table = Some(table);
                    finished = true;
                }
                JobMessage::Done(Err(e)) => {
                    messages.error(e);
                    finished = true;
                }
            }
        }
        if finished {
            self.run = None;
        }
    }
}

/// A diverging colour: blue for negative, red for positive, stronger with |s| (saturating at 1).
/// The paper's Figure 12 scale: no colour at 0 %, full colour at 15 % and above.
fn sensitivity_colour(change_pct: f64) -> egui::Color32 {
    let strength = (change_pct.abs() / 15.0).min(1.0) as f32;
    egui::Color32::TRANSPARENT
        .lerp_to_gamma(egui::Color32::from_rgb(220, 60, 50), 0.05 + 0.95 * strength)
}

/// The controls and the table.
pub fn sensitivity_view_ui(
    ui: &mut egui::Ui,
    state: &mut SensitivityState,
    setup: &Setup,
    selected_curve: usize,
    runner: &Arc<dyn SensitivityRunner>,
    messages: &mut Messages,
) {
    ui.heading("Sensitivity (as the paper's Figure 12)");
    ui.label(
        "One parameter at a time is raised by the relative step; each cell is the normalised \
         sensitivity (ΔM/M)/(ΔP/P). Red: the metric rises with the parameter, blue: it falls.",
    );
    let running = state.is_running();
    for (param, on) in &mut state.params {
        if let TunableParam::BstA { curve } | TunableParam::BstB { curve } = param
            && !running
        {
            *curve = selected_curve;
        }
        ui.add_enabled(!running, egui::Checkbox::new(on, param.label(setup)));
    }
    ui.horizontal(|ui| {
        let label = ui.label("Points per parameter [-]");
        ui.add_enabled(
            !running,
            egui::DragValue::new(&mut state.steps)
                .range(2..=21)
                .speed(0.1),
        )
        .labelled_by(label.id);
    });
    ui.horizontal(|ui| {
        if ui
            .add_enabled(!running, egui::Button::new("Run sensitivity"))
            .clicked()
            && let Err(e) = state.start(setup, runner.clone(), ui.ctx())
        {
            messages.error(e);
        }
        if ui
            .add_enabled(running, egui::Button::new("Stop sensitivity"))
            .clicked()
        {
            state.stop();
        }
        if running {
            ui.spinner();
            let (done, total) = state.progress;
            ui.label(format!("Sensitivity: {done}/{total} evaluations"));
        }
    });
    ui.separator();
    let Some(table) = &state.table else {
        ui.weak("No sensitivity table yet: press \"Run sensitivity\".");
        return;
    };
    egui::ScrollArea::both()
        .id_salt("sensitivity-scroll")
        .show(ui, |ui| {
            egui::Grid::new("sensitivity-grid")
                .striped(true)
                .spacing([6.0, 2.0])
                .show(ui, |ui| {
                    ui.strong("metric");
                    for label in &table.param_labels {
                        ui.strong(label);
                    }
                    ui.end_row();
                    for (row, (id, name, unit)) in table.metrics.iter().enumerate() {
                        ui.label(format!("{id} {name} [{unit}]"));
                        for col in 0..table.param_labels.len() {
                            let value = table
                                .values
                                .get(row)
                                .and_then(|r| r.get(col))
                                .copied()
                                .flatten();
                            match value {
                                Some(s) => {
                                    egui::Frame::new()
                                        .fill(sensitivity_colour(s))
                                        .inner_margin(egui::Margin::symmetric(6, 1))
                                        .show(ui, |ui| {
                                            ui.label(format!("{s:.1} %"));
                                        });
                                }
                                None => {
                                    ui.weak("n/a").on_hover_text(
                                        "refused somewhere in the sweep, or the metric changes sign",
                                    );
                                }
                            }
                        }
                        ui.end_row();
                    }
                });
        });
}
