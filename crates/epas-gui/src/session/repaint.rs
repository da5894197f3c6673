//! [`Repaint`]: how background work wakes the window when it has something new to show,
//! without the session knowing what the window is (the app makes one from its egui context,
//! tests and scripts may use [`Repaint::none`]).

use std::sync::Arc;

/// A cheap, cloneable "please draw again" callback; [`Repaint::none`] does nothing.
#[derive(Clone, Default)]
pub struct Repaint(Option<Arc<dyn Fn() + Send + Sync>>);

impl Repaint {
    /// Calls `wake` whenever background work has news.
    pub fn new(wake: impl Fn() + Send + Sync + 'static) -> Self {
        Self(Some(Arc::new(wake)))
    }

    /// Wakes nobody (no window yet, or none at all).
    pub fn none() -> Self {
        Self(None)
    }

    /// Asks for the next frame.
    pub fn request(&self) {
        if let Some(wake) = &self.0 {
            wake();
        }
    }
}

impl std::fmt::Debug for Repaint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.is_some() {
            "Repaint(wakes the window)"
        } else {
            "Repaint(none)"
        })
    }
}
