//! The message log drawn: the active toasts stacked in the window's corner and the messages
//! panel with the whole history ([`Messages`] is the log itself).

use std::time::Duration;

use crate::messages::{Level, Messages};

fn level_colour(level: Level, visuals: &egui::Visuals) -> egui::Color32 {
    match level {
        Level::Info => visuals.text_color(),
        Level::Warning => visuals.warn_fg_color,
        Level::Error => visuals.error_fg_color,
    }
}

/// Draws the active toasts stacked in the bottom-right corner.
pub fn toasts_ui(ui: &mut egui::Ui, messages: &mut Messages) {
    let active = messages.active_indices();
    if active.is_empty() {
        return;
    }
    let ctx = ui.ctx().clone();
    let mut dismissed = None;
    egui::Area::new(egui::Id::unique("epas-toasts"))
        .anchor(egui::Align2::RIGHT_BOTTOM, egui::vec2(-12.0, -12.0))
        .order(egui::Order::Foreground)
        .show(&ctx, |ui| {
            ui.set_max_width(460.0);
            for &i in active.iter().rev().take(5) {
                let message = &messages.all()[i];
                egui::Frame::popup(ui.style()).show(ui, |ui| {
                    ui.horizontal(|ui| {
                        let colour = level_colour(message.level, ui.visuals());
                        let prefix = match message.level {
                            Level::Info => "Info:",
                            Level::Warning => "Warning:",
                            Level::Error => "Error:",
                        };
                        ui.colored_label(colour, prefix);
                        ui.add(egui::Label::new(message.text.as_str()).wrap());
                        if ui.small_button("Dismiss").clicked() {
                            dismissed = Some(i);
                        }
                    });
                });
            }
        });
    if let Some(i) = dismissed {
        messages.dismiss(i);
    }
    // Info toasts expire: wake up to remove them.
    if active
        .iter()
        .any(|&i| messages.all()[i].level == Level::Info)
    {
        ctx.request_repaint_after(Duration::from_secs(1));
    }
}

/// The messages panel: the whole history, newest first.
pub fn messages_panel_ui(ui: &mut egui::Ui, messages: &mut Messages) {
    ui.horizontal(|ui| {
        ui.strong("Messages");
        if ui.small_button("Dismiss all toasts").clicked() {
            messages.dismiss_all();
        }
    });
    egui::ScrollArea::vertical()
        .id_salt("messages-scroll")
        .max_height(140.0)
        .show(ui, |ui| {
            if messages.all().is_empty() {
                ui.weak("No messages.");
            }
            for m in messages.all().iter().rev() {
                let colour = level_colour(m.level, ui.visuals());
                ui.colored_label(colour, &m.text);
            }
        });
}
