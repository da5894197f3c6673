//! User-visible messages: errors and notices shown as toasts in the window corner and kept in a
//! messages panel. Nothing the GUI does fails silently; everything ends up here. The log is
//! egui-free (the session keeps it); `panels::messages` draws it.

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

    /// Indices into [`Messages::all`] of the toasts shown now, oldest first.
    pub fn active_indices(&self) -> Vec<usize> {
        (0..self.items.len())
            .filter(|&i| is_active(&self.items[i]))
            .collect()
    }

    /// Dismisses the toast at `index` of [`Messages::all`] (it stays in the history).
    pub fn dismiss(&mut self, index: usize) {
        if let Some(m) = self.items.get_mut(index) {
            m.dismissed = true;
        }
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

pub use crate::panels::messages::{messages_panel_ui, toasts_ui};
