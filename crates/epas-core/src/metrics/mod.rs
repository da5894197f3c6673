//! Objective steering metrics: extraction blocks (loops, harmonics, frequency response,
//! FMVSS 126 post-processing) and the 32-metric catalogue. Works on `Trace`s only.
//!
//! The blocks (docs/metrics.md §2.4 A1–A8) take plain uniformly sampled `&[f64]` slices, so they run
//! on simulated and measured data alike, and return `Result<_, Refusal>`: a block that cannot
//! produce a trustworthy value says why instead of returning a silent zero.
//!
//! | block | module |
//! |---|---|
//! | A1 cycle window, A3 branch crossings, A4 branch gradients | [`loops`] |
//! | A2 first harmonic | [`harmonic`] |
//! | A5 first passage, A7 ramp regression, interpolation | [`ramp`] |
//! | A6 ETFE, bandwidth, resonance, H1 Welch | [`freq`] |
//! | Butterworth, `filtfilt`, moving average | [`filter`] |
//! | offsets, uniform grid and low-pass of measured runs (docs/metrics.md §2.3) | [`conditioning`] |
//! | FMVSS 126 S7.11 post-processing | [`fmvss`] |
//! | SWD steering profile generator | [`swd_profile`] |
//! | loop-smoothness checks (docs/model.md §6.3b) | [`smoothness`] |
//! | A8 refusals and input checks | [`refusal`] |
//! | realism ranges of docs/metrics.md §5.4 and the count inside them | [`realism`] |
//! | the reported row of one metric (value or refusal, target, within) | [`report`] |

pub mod catalogue;
pub mod conditioning;
pub mod filter;
pub mod fmvss;
pub mod freq;
pub mod harmonic;
pub mod loops;
pub mod ramp;
pub mod realism;
pub mod refusal;
pub mod report;
pub mod smoothness;
pub mod swd_profile;

pub use filter::{Biquad, Butterworth, central_diff, moving_average_centered};
pub use fmvss::{SwdResult, double_integral, fmvss_swd};
pub use freq::{
    Bandwidth, EtfeOptions, FreqResponse, MIN_COHERENCE_MEASURED, Mask, Resonance, WelchOptions,
    WelchResponse, default_grid_hz, etfe, etfe_with, welch_h1,
};
pub use harmonic::{Harmonic, first_harmonic, single_bin};
pub use loops::{
    BranchRule, BranchSlopes, Crossings, SymmetricGradient, Window, branch_crossings,
    branch_crossings_levels, branch_crossings_with, branch_gradient, branch_gradient_symmetric,
    branch_slopes, branch_slopes_selected, cycle_window,
};
pub use ramp::{
    LinearFit, Passage, first_passage, local_gradient, ols, ols_slices, range_fit, range_gradient,
    value_at_time,
};
pub use refusal::{BlockResult, Refusal, sample_interval_s};
pub use report::{Censored, MetricResult, MetricValue, TargetRange, decide_within};
pub use smoothness::{
    Check, CheckFigure, ExtremaCount, Residual, Smoothness, SmoothnessSpec, Status, check_case,
    extrema_per_cycle, extrema_per_cycle_in, harmonic_residual, lowpass_residual,
    lowpass_residual_in, peak_prominences, prominent_extrema,
};
pub use swd_profile::{SteerDirection, SwdTiming, swd_profile, swd_time_to_level_s, swd_timing};
