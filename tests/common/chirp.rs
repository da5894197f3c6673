//! The frequency-sweep input of docs/metrics.md §3.2 as a formula, for the tests that build a
//! sweep by hand: a 90 s log chirp from 0.2 to 4 Hz with 2 s Tukey ramps and a 20° peak.

// Each test binary that includes this uses a part of it.
#![allow(dead_code)]

use std::f64::consts::PI;

/// How long the chirp lasts, ramps included.
pub const SWEEP_T_S: f64 = 90.0;
/// Its peak steering-wheel angle.
pub const SWEEP_AMPLITUDE_DEG: f64 = 20.0;

/// The steering-wheel angle (deg) `tau` seconds after the chirp starts; 0 before and after.
pub fn sweep_swa_deg(tau: f64) -> f64 {
    let (f0, f1) = (0.2_f64, 4.0_f64);
    if !(0.0..=SWEEP_T_S).contains(&tau) {
        return 0.0;
    }
    let ramp = 2.0;
    let taper = if tau < ramp {
        0.5 * (1.0 - (PI * tau / ramp).cos())
    } else if tau > SWEEP_T_S - ramp {
        0.5 * (1.0 - (PI * (SWEEP_T_S - tau) / ramp).cos())
    } else {
        1.0
    };
    let k = (f1 / f0).ln();
    let phase = 2.0 * PI * f0 * SWEEP_T_S / k * ((k * tau / SWEEP_T_S).exp() - 1.0);
    SWEEP_AMPLITUDE_DEG * taper * phase.sin()
}
