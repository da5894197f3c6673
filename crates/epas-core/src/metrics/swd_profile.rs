//! The FMVSS 126 sine-with-dwell steering profile (docs/metrics.md §3.4) and its timing constants.
//! Used by the manoeuvre module to drive the robot and by the SWD known-answer tests.
//!
//! Sign: ISO 8855, positive SWA = counter-clockwise = left. The profile's first half goes in
//! `dir`; the dwell sits at `−dir·A`.

use std::f64::consts::PI;

/// Nominal SWD frequency (FMVSS 126 S7.9).
pub const SWD_FREQ_HZ: f64 = 0.7;
/// Nominal dwell at the second peak.
pub const SWD_DWELL_S: f64 = 0.5;

/// Initial steering direction of a manoeuvre.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum SteerDirection {
    /// Counter-clockwise first: positive SWA (ISO 8855).
    Left,
    /// Clockwise first: negative SWA.
    Right,
}

impl SteerDirection {
    /// +1 for left (CCW), −1 for right (CW).
    pub fn sign(self) -> f64 {
        match self {
            Self::Left => 1.0,
            Self::Right => -1.0,
        }
    }
}

/// Timing of one profile, relative to the steer start (τ = 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwdTiming {
    /// End of the first 3/4 sine (the dwell starts here): `3/(4f)`.
    pub dwell_start_s: f64,
    /// `3/(4f) + dwell`.
    pub dwell_end_s: f64,
    /// Nominal completion of steer: `3/(4f) + dwell + 1/(4f)` (1.9286 s at 0.7 Hz, 0.5 s).
    pub completion_s: f64,
}

/// The phase boundaries of the profile for `freq_hz` and `dwell_s`.
pub fn swd_timing(freq_hz: f64, dwell_s: f64) -> SwdTiming {
    let dwell_start_s = 3.0 / (4.0 * freq_hz);
    SwdTiming {
        dwell_start_s,
        dwell_end_s: dwell_start_s + dwell_s,
        completion_s: dwell_start_s + dwell_s + 1.0 / (4.0 * freq_hz),
    }
}

/// Steer time after the start at which `|SWA|` first reaches `level_deg` (BOS for 5°):
/// `asin(level/A) / (2πf)`; `None` if `level_deg > amplitude_deg`.
pub fn swd_time_to_level_s(amplitude_deg: f64, level_deg: f64, freq_hz: f64) -> Option<f64> {
    (level_deg.abs() <= amplitude_deg.abs() && amplitude_deg != 0.0)
        .then(|| (level_deg.abs() / amplitude_deg.abs()).asin() / (2.0 * PI * freq_hz))
}

/// SWA (deg) and its analytic rate (deg/s) at steer time `tau_s` (0 before the start and after
/// completion).
pub fn swd_profile(
    tau_s: f64,
    amplitude_deg: f64,
    freq_hz: f64,
    dwell_s: f64,
    dir: SteerDirection,
) -> (f64, f64) {
    let timing = swd_timing(freq_hz, dwell_s);
    let a = dir.sign() * amplitude_deg;
    let w = 2.0 * PI * freq_hz;
    if tau_s < 0.0 || tau_s >= timing.completion_s {
        (0.0, 0.0)
    } else if tau_s < timing.dwell_start_s {
        (a * (w * tau_s).sin(), a * w * (w * tau_s).cos())
    } else if tau_s < timing.dwell_end_s {
        (-a, 0.0)
    } else {
        let p = w * (tau_s - dwell_s);
        (a * p.sin(), a * w * p.cos())
    }
}
