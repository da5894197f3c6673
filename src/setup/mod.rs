//! Preset types (serde), validation with field paths, load/save (atomic), `.tir` reader.

pub mod params;
pub mod plan;
pub mod tir;
pub mod tyre;

pub use params::*;
pub use plan::*;
pub use tyre::{MfCoefficients, MfVersion, TyreSource};
