//! First-harmonic analysis (docs/metrics.md §2.4 A2): a single-bin DFT of input and output over an
//! integer-cycle window, giving gain, phase and time lag at the excitation frequency.
//!
//! A DFT rather than peak picking, because peak times quantise at 0.2 Hz; over whole cycles the
//! means and all other harmonics drop out exactly.

use super::refusal::{BlockResult, Refusal, require_finite, require_len, require_same_len};
use nalgebra::Complex;
use std::f64::consts::PI;

/// First-harmonic response of `y` to `x`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Harmonic {
    /// `Y/X` (complex).
    pub h: Complex<f64>,
    /// `|Y/X|`.
    pub gain: f64,
    /// `∠(Y/X)` in (−180°, 180°].
    pub phase_deg: f64,
    /// `−phase / (360° f)`: positive when `y` lags `x`.
    pub lag_s: f64,
    /// First-harmonic amplitude of `x`.
    pub x_amplitude: f64,
    /// First-harmonic amplitude of `y`.
    pub y_amplitude: f64,
}

/// `(2/N) Σ (v_n − v̄) e^{−j2πf n dt}` by phasor rotation (no sin/cos per sample).
///
/// The phase reference is the first sample; it cancels in `Y/X`.
pub fn single_bin(v: &[f64], f_hz: f64, dt_s: f64) -> Complex<f64> {
    let n = v.len();
    if n == 0 {
        return Complex::new(0.0, 0.0);
    }
    let mean = v.iter().sum::<f64>() / n as f64;
    let step = Complex::from_polar(1.0, -2.0 * PI * f_hz * dt_s);
    let mut phasor = Complex::new(1.0, 0.0);
    let mut acc = Complex::new(0.0, 0.0);
    for (k, &s) in v.iter().enumerate() {
        acc += phasor * (s - mean);
        phasor *= step;
        // Renormalise now and then: the rotation's rounding drift would otherwise grow with n.
        if k % 1024 == 1023 {
            phasor /= phasor.norm();
        }
    }
    acc * (2.0 / n as f64)
}

/// A2: first harmonic of `y` relative to `x` at `f_hz` over the samples given (pass the A1
/// window's slices). Refuses on NaN, fewer than one cycle, or when `x` has no component at `f_hz`.
pub fn first_harmonic(t_s: &[f64], x: &[f64], y: &[f64], f_hz: f64) -> BlockResult<Harmonic> {
    require_same_len("t_s", t_s, "x", x)?;
    require_same_len("x", x, "y", y)?;
    require_len("x", x, 4)?;
    require_finite("x", x)?;
    require_finite("y", y)?;
    let dt = super::refusal::sample_interval_s(t_s)?;
    if !(f_hz.is_finite() && f_hz > 0.0) {
        return Err(Refusal::new(format!("frequency {f_hz} Hz is not positive")));
    }
    let span_cycles = x.len() as f64 * dt * f_hz;
    if span_cycles < 0.999 {
        return Err(Refusal::new(format!(
            "the window spans {span_cycles:.3} cycles at {f_hz} Hz; at least one is needed"
        )));
    }
    let bx = single_bin(x, f_hz, dt);
    let by = single_bin(y, f_hz, dt);
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let rms = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / x.len() as f64).sqrt();
    // A pure sine has |X| = √2·rms; far less means x is not excited at f.
    let x_content = bx.norm();
    if x_content.is_nan() || x_content == 0.0 || x_content <= 0.01 * std::f64::consts::SQRT_2 * rms
    {
        return Err(Refusal::new(format!(
            "x has no first-harmonic content at {f_hz} Hz (|X| = {:.3e}, rms {rms:.3e})",
            bx.norm()
        )));
    }
    let h = by / bx;
    let phase_deg = phase_deg_half_open(h);
    Ok(Harmonic {
        h,
        gain: h.norm(),
        phase_deg,
        lag_s: -phase_deg / (360.0 * f_hz),
        x_amplitude: bx.norm(),
        y_amplitude: by.norm(),
    })
}

/// The argument in degrees mapped into (−180°, 180°].
pub fn phase_deg_half_open(h: Complex<f64>) -> f64 {
    let p = h.arg().to_degrees();
    if p <= -180.0 { p + 360.0 } else { p }
}
