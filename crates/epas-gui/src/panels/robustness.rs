//! Robustness over vehicle variants in the GUI: the state of a run over the production scatter
//! (presets/variants.json) started from the metric bars, run on a background thread, and the
//! p5–p95 spread per metric that the bars draw as whiskers over the target band.

use std::sync::Arc;
use std::sync::mpsc::Receiver;

use epas_core::evaluation::Cancel;
use epas_core::setup::Setup;

use crate::backend::{RobustnessRunner, RobustnessSpread};
use crate::messages::Messages;
use crate::panels::metric_bars::Whiskers;
use crate::worker::{JobMessage, spawn_job};

/// Most variants the GUI offers: each is a whole evaluation (the CLI takes more).
pub const MAX_GUI_VARIANTS: usize = 1000;

struct RobustnessRun {
    cancel: Cancel,
    rx: Receiver<JobMessage<RobustnessSpread>>,
    setup: Setup,
}

/// What the robustness controls keep.
pub struct RobustnessState {
    /// Variants per run.
    pub samples: usize,
    /// The last finished run's spread, and the setup it was run on (whiskers of an older
    /// setup are drawn faded).
    pub spread: Option<(RobustnessSpread, Setup)>,
    pub progress: (usize, usize),
    run: Option<RobustnessRun>,
}

impl Default for RobustnessState {
    fn default() -> Self {
        Self {
            samples: 30,
            spread: None,
            progress: (0, 0),
            run: None,
        }
    }
}

impl RobustnessState {
    pub fn is_running(&self) -> bool {
        self.run.is_some()
    }

    /// The whiskers to draw for `current`: `(p5, p95)` per metric id, and whether they belong
    /// to an older setup.
    pub fn whiskers(&self, current: &Setup) -> Option<Whiskers<'_>> {
        self.spread.as_ref().map(|(s, setup)| Whiskers {
            p5_p95: &s.p5_p95,
            stale: setup != current,
        })
    }

    /// Starts a run over `samples` variants of `setup` on a background thread.
    pub fn start(
        &mut self,
        setup: &Setup,
        runner: Arc<dyn RobustnessRunner>,
        ctx: &egui::Context,
    ) -> Result<(), String> {
        if self.run.is_some() {
            return Err("a robustness run is already going".into());
        }
        if !(2..=MAX_GUI_VARIANTS).contains(&self.samples) {
            return Err(format!(
                "robustness: {} variants; expected 2 to {MAX_GUI_VARIANTS}",
                self.samples
            ));
        }
        let cancel = Cancel::default();
        let samples = self.samples;
        let (thread_setup, thread_cancel) = (setup.clone(), cancel.clone());
        let rx = spawn_job("epas-gui-robustness", "robustness", ctx, move |progress| {
            runner.run(&thread_setup, samples, &thread_cancel, progress)
        })?;
        self.run = Some(RobustnessRun {
            cancel,
            rx,
            setup: setup.clone(),
        });
        self.progress = (0, samples);
        Ok(())
    }

    pub fn stop(&mut self) {
        if let Some(run) = &self.run {
            run.cancel.cancel();
        }
    }

    /// Takes the thread's messages; errors go to `messages`.
    pub fn poll(&mut self, messages: &mut Messages) {
        let Some(run) = &self.run else { return };
        let mut finished = None;
        while let Ok(message) = run.rx.try_recv() {
            match message {
                JobMessage::Progress(done, total) => self.progress = (done, total),
                JobMessage::Done(result) => finished = Some(result),
            }
        }
        if let Some(result) = finished
            && let Some(run) = self.run.take()
        {
            match result {
                Ok(spread) => self.spread = Some((spread, run.setup)),
                Err(e) => messages.error(e),
            }
        }
    }
}

/// What the user asked for in the controls; the app carries it out after drawing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RobustnessAction {
    Run,
    Stop,
}

/// The controls above the metric bars: variants (edited in `samples`), run / stop, progress,
/// and what the whiskers show.
pub fn robustness_controls_ui(
    ui: &mut egui::Ui,
    state: &RobustnessState,
    samples: &mut usize,
    setup: &Setup,
) -> Option<RobustnessAction> {
    let mut action = None;
    ui.horizontal(|ui| {
        let running = state.is_running();
        ui.label("Variants:");
        ui.add_enabled(
            !running,
            egui::DragValue::new(samples).range(2..=MAX_GUI_VARIANTS),
        )
        .on_hover_text(
            "Production scatter of presets/variants.json: rack friction, cornering stiffness, \
             loading, torsion bar; a seeded Latin hypercube",
        );
        if ui
            .add_enabled(!running, egui::Button::new("Run robustness"))
            .clicked()
        {
            action = Some(RobustnessAction::Run);
        }
        if running {
            if ui.button("Stop robustness").clicked() {
                action = Some(RobustnessAction::Stop);
            }
            ui.spinner();
            let (done, total) = state.progress;
            ui.label(format!("Robustness: {done}/{total} variants"));
        } else if let Some((spread, for_setup)) = &state.spread {
            let note = if for_setup == setup {
                ""
            } else {
                " (of an earlier setup)"
            };
            ui.small(format!(
                "whiskers: p5–p95 over {} variants{note}",
                spread.samples
            ));
        }
    });
    action
}
