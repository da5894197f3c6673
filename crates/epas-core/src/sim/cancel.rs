//! Cooperative cancellation shared by the engine, the test plan, the evaluation and the GUI.
//!
//! It lives here, at the bottom of the stack, because the engine polls it inside long runs: the
//! layers above re-export it, so no lower layer has to import an upper one.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// A cancellation flag shared between the caller and the running evaluation.
#[derive(Debug, Clone, Default)]
pub struct Cancel(Arc<AtomicBool>);

impl Cancel {
    /// Asks the evaluation to stop as soon as possible.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::Relaxed);
    }
    /// True once `cancel` was called.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}
