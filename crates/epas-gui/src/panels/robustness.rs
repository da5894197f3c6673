//! Robustness over vehicle variants in the GUI: the controls above the metric bars that start
//! and stop a run over the production scatter (presets/variants.json; the session runs it:
//! [`RobustnessState`]), and the p5–p95 spread per metric that the bars draw as whiskers over
//! the target band.

use epas_core::setup::Setup;

use crate::panels::metric_bars::Whiskers;
/// The robustness run's state lives in the session.
pub use crate::session::robustness::{MAX_GUI_VARIANTS, RobustnessState};

impl RobustnessState {
    /// The whiskers to draw for `current`: `(p5, p95)` per metric id, and whether they belong
    /// to an older setup.
    pub fn whiskers(&self, current: &Setup) -> Option<Whiskers<'_>> {
        self.spread.as_ref().map(|(s, setup)| Whiskers {
            p5_p95: &s.p5_p95,
            stale: setup != current,
        })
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
