//! Zero-phase filtering for the metric pipeline (docs/metrics.md §2.3): digital Butterworth low-pass
//! design (bilinear transform with pre-warping, second-order sections), forward filtering,
//! forward–backward `filtfilt` with odd-reflection padding (the SciPy `sosfiltfilt` convention),
//! a centred moving average and central differences.
//!
//! A 6th-order design run through [`Butterworth::filtfilt`] is the FMVSS 126 "12-pole phaseless"
//! filter (commonly used interpretation, docs/metrics.md §8 item 5).

use super::refusal::{BlockResult, Refusal, require_finite};
use nalgebra::Complex;
use std::f64::consts::PI;

/// One biquad `H(z) = (b0 + b1 z⁻¹ + b2 z⁻²) / (1 + a1 z⁻¹ + a2 z⁻²)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Biquad {
    pub b: [f64; 3],
    /// `a[0]` is the normalised leading coefficient 1 and is not stored.
    pub a: [f64; 2],
}

impl Biquad {
    /// Transposed direct-form-II states for a constant input `u` (steady state), so filtering
    /// starts without a step transient.
    fn steady_state(&self, u: f64) -> [f64; 2] {
        let gain = (self.b[0] + self.b[1] + self.b[2]) / (1.0 + self.a[0] + self.a[1]);
        let y = gain * u;
        let z2 = self.b[2] * u - self.a[1] * y;
        let z1 = self.b[1] * u - self.a[0] * y + z2;
        [z1, z2]
    }

    fn dc_gain(&self) -> f64 {
        (self.b[0] + self.b[1] + self.b[2]) / (1.0 + self.a[0] + self.a[1])
    }

    /// Frequency response at `omega` rad/sample.
    fn response(&self, omega: f64) -> Complex<f64> {
        let z1 = Complex::from_polar(1.0, -omega);
        let z2 = z1 * z1;
        let num = Complex::new(self.b[0], 0.0) + z1 * self.b[1] + z2 * self.b[2];
        let den = Complex::new(1.0, 0.0) + z1 * self.a[0] + z2 * self.a[1];
        num / den
    }
}

/// A digital Butterworth low-pass as a cascade of second-order sections.
#[derive(Debug, Clone, PartialEq)]
pub struct Butterworth {
    pub order: usize,
    pub cutoff_hz: f64,
    pub sample_rate_hz: f64,
    pub sections: Vec<Biquad>,
}

impl Butterworth {
    /// Designs an order-`order` low-pass with its −3 dB point at `cutoff_hz`.
    ///
    /// Pre-warping `K = tan(π fc / fs)` puts the digital −3 dB point exactly at `cutoff_hz`;
    /// odd orders get one first-order section (stored as a biquad with zero `z⁻²` terms).
    pub fn lowpass(order: usize, cutoff_hz: f64, sample_rate_hz: f64) -> BlockResult<Self> {
        if order == 0 || order > 20 {
            return Err(Refusal::new(format!(
                "Butterworth order {order} is outside 1..=20"
            )));
        }
        if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
            return Err(Refusal::new(format!(
                "sample rate {sample_rate_hz} Hz is not positive"
            )));
        }
        if !(cutoff_hz.is_finite() && cutoff_hz > 0.0 && cutoff_hz < 0.5 * sample_rate_hz) {
            return Err(Refusal::new(format!(
                "cut-off {cutoff_hz} Hz must lie in (0, {}) Hz (Nyquist at {sample_rate_hz} Hz)",
                0.5 * sample_rate_hz
            )));
        }
        let k = (PI * cutoff_hz / sample_rate_hz).tan();
        let k2 = k * k;
        let mut sections = Vec::with_capacity(order.div_ceil(2));
        for i in 0..order / 2 {
            // Analog prototype pole pair s² + a1·s + 1 with a1 = 2 sin((2i+1)π / 2N).
            let a1 = 2.0 * (PI * (2 * i + 1) as f64 / (2 * order) as f64).sin();
            let a0 = 1.0 + a1 * k + k2;
            sections.push(Biquad {
                b: [k2 / a0, 2.0 * k2 / a0, k2 / a0],
                a: [2.0 * (k2 - 1.0) / a0, (1.0 - a1 * k + k2) / a0],
            });
        }
        if order % 2 == 1 {
            sections.push(Biquad {
                b: [k / (1.0 + k), k / (1.0 + k), 0.0],
                a: [(k - 1.0) / (k + 1.0), 0.0],
            });
        }
        Ok(Self {
            order,
            cutoff_hz,
            sample_rate_hz,
            sections,
        })
    }

    /// Complex frequency response of one forward pass at `f_hz`.
    pub fn response(&self, f_hz: f64) -> Complex<f64> {
        let omega = 2.0 * PI * f_hz / self.sample_rate_hz;
        self.sections
            .iter()
            .fold(Complex::new(1.0, 0.0), |acc, s| acc * s.response(omega))
    }

    /// One causal forward pass from rest (zero initial state). Has the Butterworth phase lag.
    pub fn filter(&self, x: &[f64]) -> Vec<f64> {
        let mut y = x.to_vec();
        for s in &self.sections {
            run_section(s, &mut y, [0.0, 0.0]);
        }
        y
    }

    /// Samples of odd-reflection padding at each end: `3·(2·sections + 1)`, as SciPy's
    /// `sosfiltfilt` (minus its correction for first-order sections, which changes nothing here).
    pub fn pad_len(&self) -> usize {
        3 * (2 * self.sections.len() + 1)
    }

    /// Zero-phase forward–backward filtering (magnitude |H|², no phase, no delay).
    ///
    /// Edges: odd reflection about the end samples (preserves value and slope there), then each
    /// pass starts from the steady state for its first padded sample, so a signal that starts
    /// at an offset does not ring. Refuses on non-finite input or fewer than `pad_len() + 1`
    /// samples.
    pub fn filtfilt(&self, x: &[f64]) -> BlockResult<Vec<f64>> {
        self.filtfilt_anchored(x, 1)
    }

    /// [`Self::filtfilt`] with each end reflected about the mean of its `anchor` end samples
    /// instead of the end sample alone. On measured data the end sample carries its noise,
    /// and odd reflection keeps it: the filtered record would start at a noise spike. The mean
    /// of a stretch as long as the filter's time constant starts it at the signal. `anchor`
    /// 1 is plain `filtfilt`; it is clamped to the record's length.
    pub fn filtfilt_anchored(&self, x: &[f64], anchor: usize) -> BlockResult<Vec<f64>> {
        require_finite("filter input", x)?;
        let pad = self.pad_len();
        let n = x.len();
        if n <= pad {
            return Err(Refusal::new(format!(
                "zero-phase filter needs more than {pad} samples, got {n}"
            )));
        }
        let mut ext = Vec::with_capacity(n + 2 * pad);
        let k = anchor.clamp(1, n);
        let mean = |s: &[f64]| s.iter().sum::<f64>() / s.len() as f64;
        let (first, last) = if k == 1 {
            (x[0], x[n - 1])
        } else {
            (mean(&x[..k]), mean(&x[n - k..]))
        };
        ext.extend((1..=pad).rev().map(|i| 2.0 * first - x[i]));
        ext.extend_from_slice(x);
        ext.extend((1..=pad).map(|i| 2.0 * last - x[n - 1 - i]));

        self.run_with_steady_start(&mut ext);
        ext.reverse();
        self.run_with_steady_start(&mut ext);
        ext.reverse();
        ext.truncate(pad + n);
        ext.drain(..pad);
        Ok(ext)
    }

    fn run_with_steady_start(&self, y: &mut [f64]) {
        let mut level = y.first().copied().unwrap_or(0.0);
        for s in &self.sections {
            let zi = s.steady_state(level);
            run_section(s, y, zi);
            level *= s.dc_gain();
        }
    }
}

/// Runs one biquad in place (transposed direct form II).
fn run_section(s: &Biquad, y: &mut [f64], zi: [f64; 2]) {
    let [b0, b1, b2] = s.b;
    let [a1, a2] = s.a;
    let [mut z1, mut z2] = zi;
    for v in y.iter_mut() {
        let u = *v;
        let out = b0 * u + z1;
        z1 = b1 * u - a1 * out + z2;
        z2 = b2 * u - a2 * out;
        *v = out;
    }
}

/// Centred moving average over `window_s` (odd number of samples, `2·round(window_s/2/dt)+1`).
///
/// Centred so it adds no delay; at the record ends the window shrinks to the samples available.
pub fn moving_average_centered(x: &[f64], dt_s: f64, window_s: f64) -> BlockResult<Vec<f64>> {
    if !(dt_s.is_finite() && dt_s > 0.0 && window_s.is_finite() && window_s >= 0.0) {
        return Err(Refusal::new(format!(
            "moving average needs dt > 0 and window ≥ 0 (got dt {dt_s} s, window {window_s} s)"
        )));
    }
    require_finite("moving-average input", x)?;
    let half = (0.5 * window_s / dt_s).round() as usize;
    let n = x.len();
    let mut prefix = Vec::with_capacity(n + 1);
    prefix.push(0.0);
    let mut acc = 0.0;
    for &v in x {
        acc += v;
        prefix.push(acc);
    }
    Ok((0..n)
        .map(|i| {
            let lo = i.saturating_sub(half);
            let hi = (i + half + 1).min(n);
            (prefix[hi] - prefix[lo]) / (hi - lo) as f64
        })
        .collect())
}

/// Central-difference derivative `(x[i+1] − x[i−1]) / 2dt`, one-sided at the ends.
pub fn central_diff(x: &[f64], dt_s: f64) -> Vec<f64> {
    let n = x.len();
    (0..n).map(|i| rate_at(x, i) / dt_s).collect()
}

/// Central difference of `x` at `i` in units per sample (one-sided at the ends, 0 if n < 2).
#[inline]
pub(crate) fn rate_at(x: &[f64], i: usize) -> f64 {
    let n = x.len();
    if n < 2 {
        0.0
    } else if i == 0 {
        x[1] - x[0]
    } else if i + 1 >= n {
        x[n - 1] - x[n - 2]
    } else {
        0.5 * (x[i + 1] - x[i - 1])
    }
}
