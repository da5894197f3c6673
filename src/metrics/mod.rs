//! Objective steering metrics: extraction blocks (loops, harmonics, frequency response,
//! FMVSS 126 post-processing) and the 32-metric catalogue. Works on `Trace`s only.
//!
//! The blocks (METRICS.md §2.4 A1–A8) take plain uniformly sampled `&[f64]` slices, so they run
//! on simulated and measured data alike, and return `Result<_, Refusal>`: a block that cannot
//! produce a trustworthy value says why instead of returning a silent zero.

pub mod filter;
pub mod freq;
pub mod harmonic;
pub mod loops;
pub mod ramp;
pub mod refusal;

pub use filter::{Biquad, Butterworth, central_diff, moving_average_centered};
pub use freq::{
    Bandwidth, EtfeOptions, FreqResponse, Resonance, WelchOptions, WelchResponse, default_grid_hz,
    etfe, etfe_with, welch_h1,
};
pub use harmonic::{Harmonic, first_harmonic, single_bin};
pub use loops::{
    BranchRule, BranchSlopes, Crossings, SymmetricGradient, Window, branch_crossings,
    branch_crossings_with, branch_gradient, branch_gradient_symmetric, branch_slopes, cycle_window,
};
pub use ramp::{
    LinearFit, Passage, first_passage, local_gradient, ols, ols_slices, range_fit, range_gradient,
    value_at_time,
};
pub use refusal::{BlockResult, Refusal, sample_interval_s};
