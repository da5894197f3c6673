//! User-visible messages: errors and notices shown as toasts in the window corner and kept in a
//! messages panel. Nothing the GUI does fails silently; everything ends up here.

use std::time::{Duration, Instant};

/// How serious a message is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    Info,
    Warning,
    Error,
}

/// One message.
#[derive(Debug, Clone)]
pub struct Message {
    pub level: Level,
    pub text: String,
    pub created: Instant,
    /// Dismissed toasts stay in the panel's history.
    pub dismissed: bool,
}

/// Info toasts fade after this; warnings and errors stay until dismissed.
const INFO_TOAST_LIFETIME: Duration = Duration::from_secs(6);
/// The panel keeps this many messages.
const HISTORY_LIMIT: usize = 200;

/// The message log.
#[derive(Debug, Default)]
pub struct Messages {
    items: Vec<Message>,
}

impl Messages {
    /// Adds a message (repeats of the newest active one are not duplicated).
    pub fn push(&mut self, level: Level, text: impl Into<String>) {
        let text = text.into();
        if let Some(last) = self.items.last_mut()
            && !last.dismissed
            && last.text == text
        {
            last.created = Instant::now();
            return;
        }
        self.items.push(Message {
            level,
            text,
            created: Instant::now(),
            dismissed: false,
        });
        if self.items.len() > HISTORY_LIMIT {
            self.items.remove(0);
        }
    }

    /// Adds an error.
    pub fn error(&mut self, text: impl Into<String>) {
        self.push(Level::Error, text);
    }

    /// Adds a notice.
    pub fn info(&mut self, text: impl Into<String>) {
        self.push(Level::Info, text);
    }

    /// All messages, oldest first.
    pub fn all(&self) -> &[Message] {
        &self.items
    }

    /// The texts of the toasts currently shown.
    pub fn active_texts(&self) -> Vec<&str> {
        self.items
            .iter()
            .filter(|m| is_active(m))
            .map(|m| m.text.as_str())
            .collect()
    }

    /// Dismisses every toast.
    pub fn dismiss_all(&mut self) {
        for m in &mut self.items {
            m.dismissed = true;
        }
    }
}

fn is_active(m: &Message) -> bool {
    !m.dismissed && (m.level != Level::Info || m.created.elapsed() < INFO_TOAST_LIFETIME)
}

fn level_colour(level: Level, visuals: &egui::Visuals) -> egui::Color32 {
    match level {
        Level::Info => visuals.text_color(),
        Level::Warning => visuals.warn_fg_color,
        Level::Error => visuals.error_fg_color,
    }
}

/// Draws the active toasts stacked in the bottom-right corner.
pub fn toasts_ui(ui: &mut egui::Ui, messages: &mut Messages) {
    let active: Vec<usize> = (0..messages.items.len())
        .filter(|&i| is_active(&messages.items[i]))
        .collect();
    if active.is_empty() {
        return;
    }
    let ctx = ui.ctx().clone();
    egui::Area::new(egui::Id::unique("epas-toasts"))
        .anchor(egui::Align2::RIGHT_BOTTOM, egui::vec2(-12.0, -12.0))
        .order(egui::Order::Foreground)
        .show(&ctx, |ui| {
            ui.set_max_width(460.0);
            for &i in active.iter().rev().take(5) {
                let message = &mut messages.items[i];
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
                            message.dismissed = true;
                        }
                    });
                });
            }
        });
    // Info toasts expire: wake up to remove them.
    if active
        .iter()
        .any(|&i| messages.items[i].level == Level::Info)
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
            if messages.items.is_empty() {
                ui.weak("No messages.");
            }
            for m in messages.items.iter().rev() {
                let colour = level_colour(m.level, ui.visuals());
                ui.colored_label(colour, &m.text);
            }
        });
}
