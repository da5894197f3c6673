//! Kriging (Gaussian process), EGO ask/tell, cost J, weights, studies, sensitivity, and the
//! fit of model parameters to measured runs.

pub mod acquisition;
pub mod design;
pub mod ego;
pub mod ego_types;
pub mod fit;
pub mod gp;
pub mod problems;
pub mod robustness;

pub use ego::{
    BatchFantasy, Ego, EgoConfig, EgoError, Infill, InitialDesign, IterationReport, StopReason,
    Suggestion, SuggestionKind, Surrogate,
};
pub use gp::{Gp, GpError, Kernel, LogThetaPrior};
pub use problems::Problem;
pub mod sensitivity;
pub mod space;
pub mod study;
pub mod surrogate;
