//! The fixed-step engine that advances the model under an imposed steering-wheel angle, and the
//! `Trace` it records.

pub mod cancel;
pub mod channels;
pub mod engine;
mod step;
pub mod trace;

pub use cancel::Cancel;
pub use trace::{Trace, ch};
