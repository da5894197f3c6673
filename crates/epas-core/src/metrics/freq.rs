//! Frequency-response blocks for the frequency sweep (docs/metrics.md §2.4 A6): the full-record ETFE
//! (primary, for at-rest-bounded simulated records) with excitation mask, complex smoothing,
//! phase unwrapping from `f_ref`, phase delay, −3 dB bandwidth and resonance ratio; and the H1
//! Welch estimator with coherence (cross-check, and the method for measured data).
//!
//! Speed: the records are ~100 s at 1 kHz, and the band ends at 4 Hz. Both signals are first
//! block-averaged to ≥ 25× the top frequency (100 Hz for 4 Hz). Block averaging is one linear
//! filter applied identically to `x` and `y`, so its small gain droop and half-block delay
//! cancel exactly in `H = Y/X`; only aliasing from above ~50 Hz could leak in, and the boxcar's
//! nulls sit on the aliasing frequencies. The DFT bins are then Goertzel recursions (one
//! multiply-add per sample, no sin/cos per sample).

use super::refusal::{BlockResult, Refusal, require_finite, require_len, require_same_len};
use nalgebra::Complex;
use std::f64::consts::PI;

/// Lowest evaluated frequency, the steady-state surrogate and phase-unwrap origin.
pub const F_REF_HZ: f64 = 0.3;
/// Top of the evaluation band for bandwidth and resonance.
pub const F_MAX_HZ: f64 = 3.0;
/// Half-width of the complex moving average of the ETFE.
pub const SMOOTH_HALF_WIDTH_HZ: f64 = 0.03;
/// Bins with `|X| < EXCITATION_FRACTION · max|X|` are not estimated.
pub const EXCITATION_FRACTION: f64 = 0.1;
/// Length of the at-rest stretch at the start whose mean is removed as the offset.
pub const PRE_REST_S: f64 = 1.0;

/// The default evaluation grid: 0.2–4 Hz in 0.01 Hz steps (381 points).
pub fn default_grid_hz() -> Vec<f64> {
    (0..=380).map(|i| 0.2 + 0.01 * i as f64).collect()
}

/// Options of [`etfe_with`]; [`Default`] is the docs/metrics.md method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EtfeOptions {
    pub f_ref_hz: f64,
    pub smooth_half_width_hz: f64,
    pub excitation_fraction: f64,
    pub pre_rest_s: f64,
}

impl Default for EtfeOptions {
    fn default() -> Self {
        Self {
            f_ref_hz: F_REF_HZ,
            smooth_half_width_hz: SMOOTH_HALF_WIDTH_HZ,
            excitation_fraction: EXCITATION_FRACTION,
            pre_rest_s: PRE_REST_S,
        }
    }
}

/// An estimated frequency response on a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct FreqResponse {
    pub f_hz: Vec<f64>,
    /// `H(f)` after smoothing; `None` where the input did not excite the bin.
    pub h: Vec<Option<Complex<f64>>>,
    /// Unwrapped phase of `h` in degrees, continuous from `f_ref_hz` (where it is in (−180, 180]).
    pub phase_deg: Vec<Option<f64>>,
    pub f_ref_hz: f64,
    /// Why a bin of `h` is `None`, for the refusal that names it.
    pub mask: Mask,
}

/// The rule that left bins of a [`FreqResponse`] unestimated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mask {
    /// ETFE: `|X| <` this fraction of `max|X|` (the input did not excite the bin).
    Excitation(f64),
    /// H1 (Welch): coherence `γ² <` this threshold (noise or nonlinearity dominates the bin).
    Coherence(f64),
}

/// Coherence H1 bins of measured data must reach to be used (A6: ≥ 0.8 for test data), and
/// the figure T12 requires at 1 Hz in simulation too (its card: friction lowers it).
pub const MIN_COHERENCE_MEASURED: f64 = 0.8;

/// Outcome of the −3 dB bandwidth search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bandwidth {
    /// The gain fell to `|H(f_ref)|/√2` at this frequency.
    Found(f64),
    /// It did not fall that far up to this frequency: the bandwidth is "≥ f_max".
    Censored(f64),
}

impl Bandwidth {
    /// The frequency, whether found or the censoring bound.
    pub fn hz(&self) -> f64 {
        match *self {
            Self::Found(f) | Self::Censored(f) => f,
        }
    }
}

/// Resonance ratio `max |H| / |H(f_ref)|` over `[f_ref, f_max]` and where it occurs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resonance {
    pub ratio: f64,
    pub f_peak_hz: f64,
}

impl FreqResponse {
    /// Bracketing grid points and interpolation fraction for `f_hz`.
    fn bracket(&self, f_hz: f64) -> BlockResult<(usize, usize, f64)> {
        let n = self.f_hz.len();
        if n == 0 || !(f_hz >= self.f_hz[0] && f_hz <= self.f_hz[n - 1]) {
            return Err(Refusal::new(format!(
                "{f_hz} Hz is outside the evaluated grid [{:.3}, {:.3}] Hz",
                self.f_hz.first().copied().unwrap_or(f64::NAN),
                self.f_hz.last().copied().unwrap_or(f64::NAN)
            )));
        }
        let j = self.f_hz.partition_point(|&f| f < f_hz).min(n - 1);
        if j == 0 || self.f_hz[j] == f_hz {
            return Ok((j, j, 0.0));
        }
        let i = j - 1;
        Ok((i, j, (f_hz - self.f_hz[i]) / (self.f_hz[j] - self.f_hz[i])))
    }

    fn not_excited(&self, f_hz: f64) -> Refusal {
        Refusal::new(match self.mask {
            Mask::Excitation(fraction) => format!(
                "no estimate at {f_hz:.3} Hz: the input does not excite it (|X| < {fraction} max|X|)"
            ),
            Mask::Coherence(min) => {
                format!("no estimate at {f_hz:.3} Hz: coherence γ² is below {min}")
            }
        })
    }

    /// `|H|` at `f_hz`, interpolated linearly between grid points.
    pub fn gain_at(&self, f_hz: f64) -> BlockResult<f64> {
        let (i, j, w) = self.bracket(f_hz)?;
        match (self.h[i], self.h[j]) {
            (Some(a), Some(b)) => Ok(a.norm() + w * (b.norm() - a.norm())),
            _ => Err(self.not_excited(f_hz)),
        }
    }

    /// Unwrapped phase (deg) at `f_hz`, interpolated linearly.
    pub fn phase_at(&self, f_hz: f64) -> BlockResult<f64> {
        let (i, j, w) = self.bracket(f_hz)?;
        match (self.phase_deg[i], self.phase_deg[j]) {
            (Some(a), Some(b)) => Ok(a + w * (b - a)),
            _ => Err(self.not_excited(f_hz)),
        }
    }

    /// Phase delay `−φ(f) / (360° f)` in seconds (positive = output lags).
    pub fn delay_at(&self, f_hz: f64) -> BlockResult<f64> {
        if f_hz.is_nan() || f_hz <= 0.0 {
            return Err(Refusal::new("phase delay needs f > 0"));
        }
        Ok(-self.phase_at(f_hz)? / (360.0 * f_hz))
    }

    /// The gain samples over `[f_ref, f_max]`: `(f_ref, |H(f_ref)|)`, the grid points inside,
    /// and `(f_max, |H(f_max)|)`. Refuses if any of them is not excited.
    fn gains_between(&self, f_ref_hz: f64, f_max_hz: f64) -> BlockResult<Vec<(f64, f64)>> {
        if !(f_max_hz > f_ref_hz && f_ref_hz > 0.0) {
            return Err(Refusal::new(format!(
                "need 0 < f_ref < f_max (got {f_ref_hz}, {f_max_hz})"
            )));
        }
        let mut out = Vec::with_capacity(self.f_hz.len() + 2);
        out.push((f_ref_hz, self.gain_at(f_ref_hz)?));
        for (f, h) in self.f_hz.iter().zip(&self.h) {
            if *f > f_ref_hz && *f < f_max_hz {
                let h = h.ok_or_else(|| self.not_excited(*f))?;
                out.push((*f, h.norm()));
            }
        }
        out.push((f_max_hz, self.gain_at(f_max_hz)?));
        Ok(out)
    }

    /// −3 dB bandwidth: the smallest `f ≥ f_ref` with `|H(f)| ≤ |H(f_ref)|/√2`, interpolated in
    /// dB over log f; [`Bandwidth::Censored`] when the gain stays above up to `f_max`.
    pub fn bandwidth(&self, f_ref_hz: f64, f_max_hz: f64) -> BlockResult<Bandwidth> {
        let g = self.gains_between(f_ref_hz, f_max_hz)?;
        let g_ref = g[0].1;
        if g_ref.is_nan() || g_ref <= 0.0 {
            return Err(Refusal::new(format!("|H({f_ref_hz} Hz)| is zero")));
        }
        let thr_db = 20.0 * (g_ref / std::f64::consts::SQRT_2).log10();
        for w in g.windows(2) {
            let ((fa, ga), (fb, gb)) = (w[0], w[1]);
            if gb <= g_ref / std::f64::consts::SQRT_2 {
                let (da, db) = (20.0 * ga.log10(), 20.0 * gb.max(1e-300).log10());
                let s = if da == db {
                    1.0
                } else {
                    (thr_db - da) / (db - da)
                };
                let f = (fa.ln() + s.clamp(0.0, 1.0) * (fb.ln() - fa.ln())).exp();
                return Ok(Bandwidth::Found(f));
            }
        }
        Ok(Bandwidth::Censored(f_max_hz))
    }

    /// Resonance ratio over `[f_ref, f_max]` (grid resolution for `f_peak`).
    pub fn resonance_ratio(&self, f_ref_hz: f64, f_max_hz: f64) -> BlockResult<Resonance> {
        let g = self.gains_between(f_ref_hz, f_max_hz)?;
        let g_ref = g[0].1;
        if g_ref.is_nan() || g_ref <= 0.0 {
            return Err(Refusal::new(format!("|H({f_ref_hz} Hz)| is zero")));
        }
        let (f_peak_hz, g_max) =
            g.iter().copied().fold(
                (f_ref_hz, g_ref),
                |best, p| if p.1 > best.1 { p } else { best },
            );
        Ok(Resonance {
            ratio: g_max / g_ref,
            f_peak_hz,
        })
    }
}

/// Checks and conditions a record: equal lengths, finite, uniform `t`, enough samples. Returns
/// the block-averaged `x`, `y` (pre-rest means removed) and their sample interval.
fn decimated_pair(
    t_s: &[f64],
    x: &[f64],
    y: &[f64],
    f_top_hz: f64,
    pre_rest_s: f64,
) -> BlockResult<(Vec<f64>, Vec<f64>, f64)> {
    require_same_len("t_s", t_s, "x", x)?;
    require_same_len("x", x, "y", y)?;
    require_len("x", x, 16)?;
    require_finite("x", x)?;
    require_finite("y", y)?;
    let dt = super::refusal::sample_interval_s(t_s)?;
    let m = ((1.0 / dt) / (25.0 * f_top_hz)).floor().max(1.0) as usize;
    let n_pre = ((pre_rest_s / dt).round() as usize).clamp(1, x.len());
    let x0 = x[..n_pre].iter().sum::<f64>() / n_pre as f64;
    let y0 = y[..n_pre].iter().sum::<f64>() / n_pre as f64;
    let blocks = x.len() / m;
    let avg = |v: &[f64], off: f64| -> Vec<f64> {
        v.chunks_exact(m)
            .map(|c| c.iter().sum::<f64>() / m as f64 - off)
            .collect()
    };
    let (xd, yd) = (avg(x, x0), avg(y, y0));
    if blocks < 16 {
        return Err(Refusal::new(format!(
            "record too short for a frequency response ({} samples)",
            x.len()
        )));
    }
    Ok((xd, yd, dt * m as f64))
}

/// Frequencies evaluated together by [`goertzel_lanes`]: independent recursions interleave, so the
/// loop is bound by throughput rather than by the latency of one recursion.
const LANES: usize = 4;

/// DFTs of two equally long series at up to [`LANES`] frequencies (rad/sample) by Goertzel
/// recursions. Phase reference: the first sample. Lanes beyond `omegas.len()` stay zero.
fn goertzel_lanes(a: &[f64], b: &[f64], omegas: &[f64]) -> [(Complex<f64>, Complex<f64>); LANES] {
    let mut coeff = [0.0; LANES];
    for (c, w) in coeff.iter_mut().zip(omegas) {
        *c = 2.0 * w.cos();
    }
    let (mut a1, mut a2, mut b1, mut b2) = ([0.0; LANES], [0.0; LANES], [0.0; LANES], [0.0; LANES]);
    for (&u, &v) in a.iter().zip(b) {
        for l in 0..LANES {
            let a0 = u + coeff[l] * a1[l] - a2[l];
            let b0 = v + coeff[l] * b1[l] - b2[l];
            a2[l] = a1[l];
            a1[l] = a0;
            b2[l] = b1[l];
            b1[l] = b0;
        }
    }
    // X = e^{−jω(N−1)} (s[N−1] − e^{−jω} s[N−2])
    let n = a.len().saturating_sub(1) as f64;
    let zero = Complex::new(0.0, 0.0);
    let mut out = [(zero, zero); LANES];
    for (l, w) in omegas.iter().enumerate().take(LANES) {
        let back = Complex::from_polar(1.0, -w);
        let rot = Complex::from_polar(1.0, -w * n);
        out[l] = (
            rot * (Complex::new(a1[l], 0.0) - back * a2[l]),
            rot * (Complex::new(b1[l], 0.0) - back * b2[l]),
        );
    }
    out
}

/// DFTs of `a` and `b` at every `omega` (rad/sample).
fn dft_pair(a: &[f64], b: &[f64], omegas: &[f64]) -> Vec<(Complex<f64>, Complex<f64>)> {
    let mut out = Vec::with_capacity(omegas.len());
    for chunk in omegas.chunks(LANES) {
        let r = goertzel_lanes(a, b, chunk);
        out.extend_from_slice(&r[..chunk.len()]);
    }
    out
}

/// A6 ETFE with the default options (`f_ref` = 0.3 Hz, ±0.03 Hz smoothing, 10 % excitation
/// mask, 1 s pre-rest offset). `f_grid_hz` must increase strictly.
pub fn etfe(t_s: &[f64], x: &[f64], y: &[f64], f_grid_hz: &[f64]) -> BlockResult<FreqResponse> {
    etfe_with(t_s, x, y, f_grid_hz, EtfeOptions::default())
}

/// A6 full-record ETFE `H(f) = Y(f)/X(f)`. The record must start at rest (its first
/// `pre_rest_s` give the offsets) and end at rest (the response must have decayed), which makes
/// the estimate exact for an LTI system.
pub fn etfe_with(
    t_s: &[f64],
    x: &[f64],
    y: &[f64],
    f_grid_hz: &[f64],
    opts: EtfeOptions,
) -> BlockResult<FreqResponse> {
    check_grid(f_grid_hz)?;
    let f_top = f_grid_hz[f_grid_hz.len() - 1];
    let (xd, yd, dtd) = decimated_pair(t_s, x, y, f_top, opts.pre_rest_s)?;
    if f_top >= 0.5 / dtd {
        return Err(Refusal::new(format!(
            "grid top {f_top} Hz is above the Nyquist frequency {:.3} Hz",
            0.5 / dtd
        )));
    }
    let omegas: Vec<f64> = f_grid_hz.iter().map(|f| 2.0 * PI * f * dtd).collect();
    let spectra = dft_pair(&xd, &yd, &omegas);
    let x_max = spectra.iter().map(|s| s.0.norm()).fold(0.0, f64::max);
    if x_max.is_nan() || x_max <= 0.0 {
        return Err(Refusal::new("the input has no content on the grid"));
    }
    let raw: Vec<Option<Complex<f64>>> = spectra
        .iter()
        .map(|(sx, sy)| (sx.norm() >= opts.excitation_fraction * x_max).then(|| sy / sx))
        .collect();

    // Complex moving average over ±half-width (only excited bins, window clipped at the ends).
    let n = f_grid_hz.len();
    let hw = opts.smooth_half_width_hz + 1e-9;
    let h: Vec<Option<Complex<f64>>> = (0..n)
        .map(|i| {
            raw[i]?;
            let (mut acc, mut cnt) = (Complex::new(0.0, 0.0), 0usize);
            let lo = f_grid_hz.partition_point(|&f| f < f_grid_hz[i] - hw);
            for j in lo..n {
                if f_grid_hz[j] > f_grid_hz[i] + hw {
                    break;
                }
                if let Some(v) = raw[j] {
                    acc += v;
                    cnt += 1;
                }
            }
            Some(acc / cnt as f64)
        })
        .collect();

    let phase_deg = unwrap_from(f_grid_hz, &h, opts.f_ref_hz)?;
    Ok(FreqResponse {
        f_hz: f_grid_hz.to_vec(),
        h,
        phase_deg,
        f_ref_hz: opts.f_ref_hz,
        mask: Mask::Excitation(opts.excitation_fraction),
    })
}

fn check_grid(f_grid_hz: &[f64]) -> BlockResult<()> {
    require_len("frequency grid", f_grid_hz, 2)?;
    require_finite("frequency grid", f_grid_hz)?;
    if f_grid_hz[0] <= 0.0 || f_grid_hz.windows(2).any(|w| w[1] <= w[0]) {
        return Err(Refusal::new(
            "the frequency grid must be positive and strictly increasing",
        ));
    }
    Ok(())
}

/// Unwraps the phase outwards from the excited grid point nearest `f_ref_hz`, whose phase is
/// taken in (−180°, 180°]; each step is chosen within ±180° of the previous excited point.
fn unwrap_from(
    f_hz: &[f64],
    h: &[Option<Complex<f64>>],
    f_ref_hz: f64,
) -> BlockResult<Vec<Option<f64>>> {
    let reference = (0..f_hz.len())
        .filter(|&i| h[i].is_some())
        .min_by(|&a, &b| {
            (f_hz[a] - f_ref_hz)
                .abs()
                .total_cmp(&(f_hz[b] - f_ref_hz).abs())
        })
        .ok_or_else(|| Refusal::new("no grid point is excited by the input"))?;
    let mut out: Vec<Option<f64>> = vec![None; f_hz.len()];
    let wrap = |prev: f64, v: Complex<f64>| {
        let p = v.arg().to_degrees();
        p + 360.0 * ((prev - p) / 360.0).round()
    };
    let start = h[reference].map(super::harmonic::phase_deg_half_open);
    out[reference] = start;
    let mut prev = start.unwrap_or(0.0);
    for i in reference + 1..f_hz.len() {
        if let Some(v) = h[i] {
            prev = wrap(prev, v);
            out[i] = Some(prev);
        }
    }
    prev = start.unwrap_or(0.0);
    for i in (0..reference).rev() {
        if let Some(v) = h[i] {
            prev = wrap(prev, v);
            out[i] = Some(prev);
        }
    }
    Ok(out)
}

/// Options of [`welch_h1`]; [`Default`] is the docs/metrics.md method (20 s Hann segments, 75 %
/// overlap, bins 0.2–4 Hz).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WelchOptions {
    pub segment_s: f64,
    pub overlap: f64,
    pub f_min_hz: f64,
    pub f_max_hz: f64,
}

impl Default for WelchOptions {
    fn default() -> Self {
        Self {
            segment_s: 20.0,
            overlap: 0.75,
            f_min_hz: 0.2,
            f_max_hz: 4.0,
        }
    }
}

/// H1 estimate `Ĝxy/Ĝxx` and coherence on the segment's DFT bins.
#[derive(Debug, Clone, PartialEq)]
pub struct WelchResponse {
    pub f_hz: Vec<f64>,
    /// `None` where `x` or `y` has no power in the bin.
    pub h: Vec<Option<Complex<f64>>>,
    /// `γ² = |Ĝxy|² / (Ĝxx Ĝyy)` in [0, 1]; accept bins ≥ 0.9 (simulation) or ≥ 0.8 (test data).
    pub coherence: Vec<f64>,
    pub segments: usize,
}

impl WelchResponse {
    /// Index of the bin nearest `f_hz`.
    pub fn nearest_bin(&self, f_hz: f64) -> Option<usize> {
        (0..self.f_hz.len()).min_by(|&a, &b| {
            (self.f_hz[a] - f_hz)
                .abs()
                .total_cmp(&(self.f_hz[b] - f_hz).abs())
        })
    }

    /// Coherence γ² at the bin nearest `f_hz`; refuses when the bin is more than half a bin
    /// spacing away (the frequency lies outside the analysed band).
    pub fn coherence_at(&self, f_hz: f64) -> BlockResult<f64> {
        let spacing = match self.f_hz.as_slice() {
            [a, b, ..] => b - a,
            _ => f64::INFINITY,
        };
        self.nearest_bin(f_hz)
            .filter(|&i| (self.f_hz[i] - f_hz).abs() <= 0.5 * spacing + 1e-9)
            .map(|i| self.coherence[i])
            .ok_or_else(|| Refusal::new(format!("{f_hz} Hz lies outside the Welch bins")))
    }

    /// The H1 estimate as a [`FreqResponse`] for the same phase, delay, bandwidth and resonance
    /// readings as the ETFE: bins with `γ² < min_coherence` are left out (A8 refuses what reads
    /// them), and the phase is unwrapped from `f_ref_hz`. No extra smoothing: the segment
    /// average already is one.
    pub fn to_freq_response(&self, min_coherence: f64, f_ref_hz: f64) -> BlockResult<FreqResponse> {
        let h: Vec<Option<Complex<f64>>> = self
            .h
            .iter()
            .zip(&self.coherence)
            .map(|(h, g2)| h.filter(|_| *g2 >= min_coherence))
            .collect();
        let phase_deg = unwrap_from(&self.f_hz, &h, f_ref_hz)?;
        Ok(FreqResponse {
            f_hz: self.f_hz.clone(),
            h,
            phase_deg,
            f_ref_hz,
            mask: Mask::Coherence(min_coherence),
        })
    }
}

/// A6 cross-check: H1 (Welch) with Hann-windowed, mean-removed segments.
pub fn welch_h1(
    t_s: &[f64],
    x: &[f64],
    y: &[f64],
    opts: WelchOptions,
) -> BlockResult<WelchResponse> {
    if !(opts.segment_s > 0.0
        && (0.0..0.95).contains(&opts.overlap)
        && opts.f_max_hz > opts.f_min_hz
        && opts.f_min_hz >= 0.0)
    {
        return Err(Refusal::new(format!("invalid Welch options {opts:?}")));
    }
    let (xd, yd, dtd) = decimated_pair(t_s, x, y, opts.f_max_hz, 0.0)?;
    let len = (opts.segment_s / dtd).round() as usize;
    if len < 16 || len > xd.len() {
        return Err(Refusal::new(format!(
            "Welch segment of {} s does not fit a record of {:.1} s",
            opts.segment_s,
            xd.len() as f64 * dtd
        )));
    }
    let step = (((1.0 - opts.overlap) * len as f64).round() as usize).max(1);
    let segments = (xd.len() - len) / step + 1;
    let df = 1.0 / (len as f64 * dtd);
    let k_lo = (opts.f_min_hz / df).ceil().max(1.0) as usize;
    let k_hi = ((opts.f_max_hz / df).floor() as usize).min(len / 2 - 1);
    if k_hi < k_lo {
        return Err(Refusal::new("no Welch bin inside the requested band"));
    }
    let window: Vec<f64> = (0..len)
        .map(|i| 0.5 * (1.0 - (2.0 * PI * i as f64 / len as f64).cos()))
        .collect();
    let nb = k_hi - k_lo + 1;
    let omegas: Vec<f64> = (k_lo..=k_hi)
        .map(|k| 2.0 * PI * k as f64 / len as f64)
        .collect();
    let (mut gxx, mut gyy) = (vec![0.0; nb], vec![0.0; nb]);
    let mut gxy = vec![Complex::new(0.0, 0.0); nb];
    let (mut wx, mut wy) = (vec![0.0; len], vec![0.0; len]);
    for s in 0..segments {
        let (sx, sy) = (&xd[s * step..s * step + len], &yd[s * step..s * step + len]);
        let (mx, my) = (
            sx.iter().sum::<f64>() / len as f64,
            sy.iter().sum::<f64>() / len as f64,
        );
        for i in 0..len {
            wx[i] = window[i] * (sx[i] - mx);
            wy[i] = window[i] * (sy[i] - my);
        }
        for (b, (fx, fy)) in dft_pair(&wx, &wy, &omegas).into_iter().enumerate() {
            gxx[b] += fx.norm_sqr();
            gyy[b] += fy.norm_sqr();
            gxy[b] += fx.conj() * fy;
        }
    }
    let mut h = Vec::with_capacity(nb);
    let mut coherence = Vec::with_capacity(nb);
    for b in 0..nb {
        if gxx[b] > 0.0 && gyy[b] > 0.0 {
            h.push(Some(gxy[b] / gxx[b]));
            coherence.push((gxy[b].norm_sqr() / (gxx[b] * gyy[b])).min(1.0));
        } else {
            h.push(None);
            coherence.push(0.0);
        }
    }
    Ok(WelchResponse {
        f_hz: (k_lo..=k_hi).map(|k| k as f64 * df).collect(),
        h,
        coherence,
        segments,
    })
}
