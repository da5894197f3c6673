//! The loop-smoothness checks (docs/model.md §6.3b): a stick-slip or assist-loop limit cycle, or a
//! badly damped steering mode, shows as ripple on the steering-wheel torque (SWT) that no driver
//! input explains. This module owns the figures that detect it and the verdict per run:
//!
//! * periodic runs (the weave), over the steady cycles of [`weave_cycle_window`] (the window the
//!   on-centre metrics read): [`extrema_per_cycle`], the prominent SWT extrema per cycle (a
//!   clean loop has 2, allowed ≤ 2.5), and [`harmonic_residual`], what a least-squares fit by a
//!   constant and 9 harmonics of the drive frequency leaves (allowed ≤ 3 %);
//! * non-periodic runs (ramp, sweep, sine with dwell): [`lowpass_residual`], what a zero-phase
//!   low-pass at max(2 Hz, 5 × the highest commanded frequency) leaves, net of what the
//!   commanded SWA's own residual over the same window explains (allowed r_SWA + 3 points);
//! * [`check_case`]: which figures a manoeuvre gets, over which window, and the [`Smoothness`]
//!   verdict the evaluation uses to refuse the metrics read from a rippling run.
//!
//! The figures take plain uniformly sampled slices like the other blocks, so `measure` runs the
//! same checks on measured data. Inputs that cannot be checked give a [`Refusal`].

use std::f64::consts::PI;
use std::ops::Range;

use nalgebra::{Complex, DMatrix, DVector};
use serde::Serialize;

use super::catalogue::{channel, weave_cycle_window};
use super::filter::Butterworth;
use super::fmvss::fmvss_swd;
use super::refusal::{
    BlockResult, Refusal, require_finite, require_len, require_same_len, sample_interval_s,
};
use super::swd_profile::SteerDirection;
use crate::sim::{Trace, ch};

/// Smallest prominence of an SWT extremum that counts [N·m]. Below it a wiggle is too small to
/// feel or to bend the loop visibly.
pub const PROMINENCE_NM: f64 = 0.05;
/// Cut-off of the zero-phase low-pass applied before counting extrema [Hz]. It only removes
/// numerical noise: every steering mode and limit cycle of interest lies below it.
pub const NOISE_CUTOFF_HZ: f64 = 30.0;
/// Order of each pass of that noise filter (a gentle filter keeps 5–15 Hz ripple intact).
pub const NOISE_FILTER_ORDER: usize = 2;
/// A clean loop turns twice per cycle; allow a little for a shallow second turn at a corner.
pub const MAX_EXTREMA_PER_CYCLE: f64 = 2.5;
/// Harmonics of the drive frequency in the periodic fit. Friction corners under angle control
/// are spread over ≈ 1° of SWA, so they live in these; what is left is ripple.
pub const HARMONICS: usize = 9;
/// Largest accepted harmonic residual [%], and the margin of the low-pass residual over the
/// commanded SWA's own residual [percentage points] (docs/model.md §6.3b, revised). The spec's
/// reason is the FMVSS 126 profile's rate steps, which SWT follows in any damped steering; it
/// quotes 14.9 % above 3.5 Hz, but that is the residual of the SWA *rate*: the SWA's own is
/// 1.26–1.32 % (tests/smoothness.rs against SciPy), so the rule as written still refuses the
/// default car's stable SWD runs (README, "Loop smoothness and realism"). Ramps and sweeps
/// have r_SWA ≈ 0–0.2 %.
pub const MAX_RESIDUAL_PCT: f64 = 3.0;
/// Lowest cut-off of the non-periodic residual's low-pass [Hz].
pub const MIN_LOWPASS_CUTOFF_HZ: f64 = 2.0;
/// The low-pass sits this many times above the highest commanded frequency, so the response
/// to the input (with its first harmonics) passes and only unexplained ripple is left.
pub const LOWPASS_CUTOFF_FACTOR: f64 = 5.0;
/// Order of each pass of the residual's low-pass. A flat pass band keeps the response to the
/// input out of the residual (a 2nd-order pass would leave 6 % of a component at half the
/// cut-off).
pub const LOWPASS_FILTER_ORDER: usize = 4;
/// The cut-off is clamped to this fraction of the Nyquist frequency on coarse records.
pub const MAX_CUTOFF_NYQUIST_FRACTION: f64 = 0.8;
/// |SWA| that marks the start of a ramp [deg] (the ramp metrics use the same level).
pub const RAMP_START_SWA_DEG: f64 = 0.05;
/// The SWD window ends this long after the completion of steer [s].
pub const SWD_AFTER_COS_S: f64 = 1.0;
/// An SWD run counts as stable when the yaw rate 1.75 s after the completion of steer is below
/// this share of its second peak [%] (the FMVSS 126 S5.2.2 lateral-stability limit).
pub const SWD_STABLE_YAW_RATIO_PCT: f64 = 20.0;

// ---------------------------------------------------------------- extrema and prominence

/// The local maxima of `x` as `scipy.signal.find_peaks` finds them: a sample higher than its
/// left neighbour and than the first differing sample to its right; for a flat top the middle
/// sample (rounded down). The first and last samples never qualify: a record that ends on a
/// slope has no extremum there.
pub fn local_maxima(x: &[f64]) -> Vec<usize> {
    let mut peaks = Vec::new();
    let n = x.len();
    if n < 3 {
        return peaks;
    }
    let mut i = 1;
    while i < n - 1 {
        if x[i - 1] < x[i] {
            let mut ahead = i + 1;
            while ahead < n - 1 && x[ahead] == x[i] {
                ahead += 1;
            }
            if x[ahead] < x[i] {
                peaks.push((i + ahead - 1) / 2);
                i = ahead;
            }
        }
        i += 1;
    }
    peaks
}

/// For each of `peaks` (ascending), the minimum of `x` between the peak and the nearest strictly
/// higher sample on one side (or the end of the record): the left side when `forward`, else the
/// right side.
///
/// One pass with a stack of strictly decreasing values, each with the minimum of the stretch it
/// closes, so the whole record costs O(n) instead of a scan per peak (which on a plateau of
/// noise would be O(n²)).
fn base_minima(x: &[f64], peaks: &[usize], forward: bool) -> Vec<f64> {
    let n = x.len();
    let mut out = vec![f64::NAN; peaks.len()];
    // Peaks still to be read, in visiting order: `next` counts them from the visited end.
    let mut next = 0usize;
    let mut stack: Vec<(f64, f64)> = Vec::new();
    for step in 0..n {
        let i = if forward { step } else { n - 1 - step };
        let mut low = x[i];
        while let Some(&(value, stretch_min)) = stack.last() {
            if value > x[i] {
                break;
            }
            low = low.min(stretch_min);
            stack.pop();
        }
        stack.push((x[i], low));
        let k = if forward {
            next
        } else {
            peaks.len().wrapping_sub(next + 1)
        };
        if peaks.get(k) == Some(&i) {
            out[k] = low;
            next += 1;
        }
    }
    out
}

/// The local maxima of `x` with their prominence, as `scipy.signal.peak_prominences` defines
/// it: on each side, the lowest sample between the peak and the nearest strictly higher sample
/// (or the end of the record); the prominence is the height of the peak above the higher of
/// those two minima.
pub fn peak_prominences(x: &[f64]) -> Vec<(usize, f64)> {
    let peaks = local_maxima(x);
    let left = base_minima(x, &peaks, true);
    let right = base_minima(x, &peaks, false);
    peaks
        .iter()
        .zip(left.iter().zip(&right))
        .map(|(&p, (l, r))| (p, x[p] - l.max(*r)))
        .collect()
}

/// Indices (ascending) of the maxima and minima of `x` whose prominence is at least
/// `min_prominence` (minima are the maxima of `−x`).
pub fn prominent_extrema(x: &[f64], min_prominence: f64) -> Vec<usize> {
    // The maxima and the minima are independent passes over the record: side by side, as this
    // check sits on the serial tail of every study candidate (after its weave, before EGO).
    let (maxima, minima) = rayon::join(
        || peak_prominences(x),
        || {
            let negated: Vec<f64> = x.iter().map(|v| -v).collect();
            peak_prominences(&negated)
        },
    );
    let mut out: Vec<usize> = maxima
        .into_iter()
        .chain(minima)
        .filter(|(_, p)| *p >= min_prominence)
        .map(|(i, _)| i)
        .collect();
    out.sort_unstable();
    out
}

/// The result of [`extrema_per_cycle`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExtremaCount {
    /// Prominent extrema (maxima and minima) inside the window.
    pub extrema: usize,
    /// Cycles of the drive frequency the window spans.
    pub cycles: f64,
    /// `extrema / cycles`.
    pub per_cycle: f64,
}

/// SWT with the numerical noise removed: a zero-phase low-pass at [`NOISE_CUTOFF_HZ`]. A record
/// sampled at ≤ 60 Hz holds nothing above the cut-off, so it is returned as it is.
fn noise_filtered(swt_nm: &[f64], dt_s: f64) -> BlockResult<Vec<f64>> {
    let fs = 1.0 / dt_s;
    if NOISE_CUTOFF_HZ >= 0.5 * fs {
        return Ok(swt_nm.to_vec());
    }
    Butterworth::lowpass(NOISE_FILTER_ORDER, NOISE_CUTOFF_HZ, fs)?.filtfilt(swt_nm)
}

/// Prominent SWT extrema per cycle of `freq_hz` over the whole record (pass the analysis
/// window's slices, an integer number of cycles).
pub fn extrema_per_cycle(t_s: &[f64], swt_nm: &[f64], freq_hz: f64) -> BlockResult<ExtremaCount> {
    extrema_per_cycle_in(t_s, swt_nm, freq_hz, 0..swt_nm.len())
}

/// Prominent SWT extrema per cycle, counted inside `window` (sample indices) of a longer record.
///
/// The noise filter and the prominences see the whole record, so an extremum near a window
/// edge is judged on its real neighbourhood, not on a cut; only its position decides whether it
/// is counted. Over a half-open window of whole cycles a periodic signal gives exactly its
/// extrema per period. Refuses on unequal lengths, NaN, non-uniform sampling, a frequency that
/// is not positive, or a window outside the record or shorter than one cycle.
pub fn extrema_per_cycle_in(
    t_s: &[f64],
    swt_nm: &[f64],
    freq_hz: f64,
    window: Range<usize>,
) -> BlockResult<ExtremaCount> {
    require_same_len("t_s", t_s, "swt_nm", swt_nm)?;
    require_len("swt_nm", swt_nm, 3)?;
    require_finite("swt_nm", swt_nm)?;
    let dt = sample_interval_s(t_s)?;
    require_frequency(freq_hz)?;
    require_window(&window, swt_nm.len())?;
    let cycles = window.len() as f64 * dt * freq_hz;
    require_one_cycle(cycles)?;
    let smooth = noise_filtered(swt_nm, dt)?;
    let extrema = prominent_extrema(&smooth, PROMINENCE_NM)
        .into_iter()
        .filter(|i| window.contains(i))
        .count();
    Ok(ExtremaCount {
        extrema,
        cycles,
        per_cycle: extrema as f64 / cycles,
    })
}

// ---------------------------------------------------------------- residuals

/// RMS of what a model of SWT leaves, against the RMS of SWT.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Residual {
    /// RMS of SWT minus the model [N·m].
    pub residual_rms_nm: f64,
    /// RMS of SWT itself (about zero, not about its mean) [N·m].
    pub signal_rms_nm: f64,
    /// `residual_rms_nm / signal_rms_nm`, as a fraction.
    pub ratio: f64,
}

impl Residual {
    /// The ratio in percent.
    pub fn pct(&self) -> f64 {
        100.0 * self.ratio
    }
}

fn residual_of(sum_residual_sq: f64, sum_signal_sq: f64, n: usize) -> BlockResult<Residual> {
    if sum_signal_sq <= 0.0 {
        return Err(Refusal::new(
            "SWT is zero throughout the window; there is nothing to compare the ripple with",
        ));
    }
    let n = n as f64;
    Ok(Residual {
        residual_rms_nm: (sum_residual_sq / n).sqrt(),
        signal_rms_nm: (sum_signal_sq / n).sqrt(),
        ratio: (sum_residual_sq / sum_signal_sq).sqrt(),
    })
}

/// What a least-squares fit of SWT by a constant plus `harmonics` harmonics of `freq_hz`
/// (cos and sin of k·2πf·t, k = 1..=harmonics, t from the first sample) leaves, over the whole
/// record (pass the analysis window's slices; over whole cycles the basis is nearly orthogonal
/// and the fit well posed).
///
/// The normal equations are solved by Cholesky. On the uniform grid the blocks assume, their
/// Gram matrix needs only the sums of e^{ijθ} for j = 0..=2·harmonics (product-to-sum
/// identities), which are Dirichlet kernels in closed form; the data enter only through
/// Σ y·e^{ikθ}, so one pass costs O(harmonics) per sample, and the residual energy is
/// ‖y‖² − βᵀXᵀy. Refuses on unequal lengths, NaN, non-uniform sampling, fewer than one cycle, a
/// highest harmonic at or above the Nyquist frequency, a singular basis, or SWT zero throughout.
pub fn harmonic_residual(
    t_s: &[f64],
    swt_nm: &[f64],
    freq_hz: f64,
    harmonics: usize,
) -> BlockResult<Residual> {
    require_same_len("t_s", t_s, "swt_nm", swt_nm)?;
    let p = 2 * harmonics + 1;
    require_len("swt_nm", swt_nm, p + 1)?;
    require_finite("swt_nm", swt_nm)?;
    let dt = sample_interval_s(t_s)?;
    require_frequency(freq_hz)?;
    let n = swt_nm.len();
    require_one_cycle(n as f64 * dt * freq_hz)?;
    if harmonics as f64 * freq_hz >= 0.5 / dt {
        return Err(Refusal::new(format!(
            "harmonic {harmonics} of {freq_hz} Hz is at or above the Nyquist frequency {} Hz",
            0.5 / dt
        )));
    }
    // Phase step per sample of the fundamental.
    let phi = 2.0 * PI * freq_hz * dt;
    // Σ_{i<n} e^{ijφi} = e^{ijφ(n−1)/2}·sin(jnφ/2)/sin(jφ/2). Below Nyquist, jφ/2 < π for every
    // j ≤ 2·harmonics, so the denominator is not zero.
    let top = 2 * harmonics;
    let sums: Vec<Complex<f64>> = (0..=top)
        .map(|j| {
            if j == 0 {
                Complex::new(n as f64, 0.0)
            } else {
                let a = j as f64 * phi;
                Complex::from_polar(
                    (0.5 * a * n as f64).sin() / (0.5 * a).sin(),
                    0.5 * a * (n - 1) as f64,
                )
            }
        })
        .collect();
    // Σ y·e^{ikφi}: one rotating phasor per harmonic, reset from sin_cos every 1024 samples so
    // the rotation's rounding cannot drift.
    let steps: Vec<Complex<f64>> = (0..=harmonics)
        .map(|k| Complex::from_polar(1.0, k as f64 * phi))
        .collect();
    let mut phasors = steps.clone();
    let mut projections = vec![Complex::new(0.0, 0.0); harmonics + 1];
    let (mut sum_y, mut sum_yy) = (0.0, 0.0);
    for (i, &y) in swt_nm.iter().enumerate() {
        if i % 1024 == 0 {
            for (k, ph) in phasors.iter_mut().enumerate() {
                *ph = Complex::from_polar(1.0, (k * i) as f64 * phi);
            }
        }
        sum_y += y;
        sum_yy += y * y;
        for ((proj, ph), step) in projections.iter_mut().zip(&mut phasors).zip(&steps).skip(1) {
            *proj += *ph * y;
            *ph *= step;
        }
    }
    let c = |j: usize| sums[j].re;
    // sin is odd: Σ sin(−jθ) = −Σ sin(jθ).
    let s = |j: isize| {
        let v = sums[j.unsigned_abs()].im;
        if j >= 0 { v } else { -v }
    };
    // Column 0 is the constant, 2k−1 is cos(kθ), 2k is sin(kθ): (harmonic, is_sin).
    let col = |i: usize| (i.div_ceil(2), i > 0 && i.is_multiple_of(2));
    let gram = DMatrix::from_fn(p, p, |r, q| {
        let ((k, k_sin), (m, m_sin)) = (col(r), col(q));
        let (diff, sum) = (k.abs_diff(m), k + m);
        match (k_sin, m_sin) {
            // cos kθ cos mθ = ½[cos (k−m)θ + cos (k+m)θ]
            (false, false) => 0.5 * (c(diff) + c(sum)),
            // sin kθ sin mθ = ½[cos (k−m)θ − cos (k+m)θ]
            (true, true) => 0.5 * (c(diff) - c(sum)),
            // cos kθ sin mθ = ½[sin (k+m)θ + sin (m−k)θ]
            (false, true) => 0.5 * (s(sum as isize) + s(m as isize - k as isize)),
            (true, false) => 0.5 * (s(sum as isize) + s(k as isize - m as isize)),
        }
    });
    let rhs = DVector::from_fn(p, |r, _| {
        let (k, is_sin) = col(r);
        match (k, is_sin) {
            (0, _) => sum_y,
            (_, false) => projections[k].re,
            (_, true) => projections[k].im,
        }
    });
    let beta = gram
        .cholesky()
        .ok_or_else(|| {
            Refusal::new(format!(
                "the {harmonics}-harmonic basis is singular on this window ({n} samples)"
            ))
        })?
        .solve(&rhs);
    // ‖y − Xβ‖² = ‖y‖² − βᵀXᵀy at the least-squares solution; rounding may leave it a hair
    // below zero for an exact fit.
    let sum_res = (sum_yy - beta.dot(&rhs)).max(0.0);
    residual_of(sum_res, sum_yy, n)
}

/// What a zero-phase low-pass at `cutoff_hz` leaves of SWT, over the whole record.
pub fn lowpass_residual(t_s: &[f64], swt_nm: &[f64], cutoff_hz: f64) -> BlockResult<Residual> {
    lowpass_residual_in(t_s, swt_nm, cutoff_hz, 0..swt_nm.len())
}

/// What a zero-phase low-pass at `cutoff_hz` (Butterworth of order [`LOWPASS_FILTER_ORDER`],
/// forward and backward) leaves of SWT, over `window` (sample indices). The whole record is
/// filtered, so the window edges carry no filter start-up. Refuses on unequal lengths, NaN,
/// non-uniform sampling, a cut-off outside (0, Nyquist), a record too short for the filter, a
/// window outside the record, or SWT zero throughout the window.
pub fn lowpass_residual_in(
    t_s: &[f64],
    swt_nm: &[f64],
    cutoff_hz: f64,
    window: Range<usize>,
) -> BlockResult<Residual> {
    require_same_len("t_s", t_s, "swt_nm", swt_nm)?;
    require_len("swt_nm", swt_nm, 2)?;
    require_finite("swt_nm", swt_nm)?;
    let dt = sample_interval_s(t_s)?;
    require_window(&window, swt_nm.len())?;
    let smooth =
        Butterworth::lowpass(LOWPASS_FILTER_ORDER, cutoff_hz, 1.0 / dt)?.filtfilt(swt_nm)?;
    let (mut sum_res, mut sum_sig) = (0.0, 0.0);
    for i in window.clone() {
        sum_res += (swt_nm[i] - smooth[i]).powi(2);
        sum_sig += swt_nm[i] * swt_nm[i];
    }
    residual_of(sum_res, sum_sig, window.len())
}

/// The non-periodic residual's cut-off for a run whose highest commanded frequency is
/// `highest_commanded_hz`: max(2 Hz, 5 × that).
pub fn lowpass_cutoff_hz(highest_commanded_hz: f64) -> f64 {
    (LOWPASS_CUTOFF_FACTOR * highest_commanded_hz).max(MIN_LOWPASS_CUTOFF_HZ)
}

fn require_frequency(freq_hz: f64) -> BlockResult<()> {
    if freq_hz.is_finite() && freq_hz > 0.0 {
        Ok(())
    } else {
        Err(Refusal::new(format!(
            "drive frequency {freq_hz} Hz is not positive"
        )))
    }
}

fn require_window(window: &Range<usize>, n: usize) -> BlockResult<()> {
    if window.start < window.end && window.end <= n {
        Ok(())
    } else {
        Err(Refusal::new(format!(
            "window {}..{} is empty or does not fit a record of {n} samples",
            window.start, window.end
        )))
    }
}

fn require_one_cycle(cycles: f64) -> BlockResult<()> {
    // A window of whole cycles rounded to samples may fall short of one by a sample.
    if cycles >= 1.0 - 1e-3 {
        Ok(())
    } else {
        Err(Refusal::new(format!(
            "the window spans {cycles:.3} cycles; at least one is needed"
        )))
    }
}

// ---------------------------------------------------------------- the verdict per run

/// What a run was checked for, and how the run is windowed (docs/model.md §6.3b).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SmoothnessSpec {
    /// On-centre weave at the drive frequency: extrema per cycle and harmonic residual over
    /// the steady cycles.
    Weave { freq_hz: f64 },
    /// Ramp steer: low-pass residual at 2 Hz from the ramp start to the end of the record.
    Ramp,
    /// Frequency sweep ending at `end_hz`: low-pass residual at 5 × `end_hz` over the record.
    Sweep { end_hz: f64 },
    /// Sine with dwell: low-pass residual at max(2 Hz, 5 × `freq_hz`) from the beginning of
    /// steer to 1 s after the completion of steer, in runs where the car stays stable.
    SineWithDwell {
        freq_hz: f64,
        direction: SteerDirection,
    },
}

/// Which figure a check is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Check {
    ExtremaPerCycle,
    HarmonicResidual,
    LowpassResidual,
}

/// One figure of a run against its limit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CheckFigure {
    pub check: Check,
    /// Extrema per cycle, or a residual in percent.
    pub value: f64,
    /// `"1/cycle"` or `"%"`.
    pub unit: &'static str,
    /// Largest value that passes.
    pub limit: f64,
    pub passed: bool,
    /// The low-pass cut-off the residual was taken against (low-pass residual only).
    pub cutoff_hz: Option<f64>,
    /// The commanded SWA's own residual over the same window and cut-off [%] (low-pass
    /// residual only): the limit is this plus [`MAX_RESIDUAL_PCT`].
    pub input_pct: Option<f64>,
}

impl CheckFigure {
    fn new(check: Check, value: f64, limit: f64, cutoff_hz: Option<f64>) -> Self {
        Self {
            check,
            value,
            unit: match check {
                Check::ExtremaPerCycle => "1/cycle",
                Check::HarmonicResidual | Check::LowpassResidual => "%",
            },
            limit,
            passed: value <= limit,
            cutoff_hz,
            input_pct: None,
        }
    }

    /// A low-pass residual judged net of the input's own: the limit is `input_pct` +
    /// [`MAX_RESIDUAL_PCT`].
    fn lowpass_net(value: f64, input_pct: f64, cutoff_hz: f64) -> Self {
        Self {
            input_pct: Some(input_pct),
            ..Self::new(
                Check::LowpassResidual,
                value,
                input_pct + MAX_RESIDUAL_PCT,
                Some(cutoff_hz),
            )
        }
    }

    /// The figure as a report reads it, e.g. "14.2 extrema per cycle (allowed 2.5)".
    pub fn describe(&self) -> String {
        let (v, l) = (figure(self.value), figure(self.limit));
        match self.check {
            Check::ExtremaPerCycle => format!("{v} extrema per cycle (allowed {l})"),
            Check::HarmonicResidual => format!("harmonic residual {v} % (allowed {l} %)"),
            Check::LowpassResidual => match self.input_pct {
                Some(input) => format!(
                    "low-pass residual {v} % against {} Hz (allowed {l} %: the commanded SWA's \
                     own {} % + {})",
                    figure(self.cutoff_hz.unwrap_or(f64::NAN)),
                    figure(input),
                    figure(MAX_RESIDUAL_PCT)
                ),
                None => format!(
                    "low-pass residual {v} % against {} Hz (allowed {l} %)",
                    figure(self.cutoff_hz.unwrap_or(f64::NAN))
                ),
            },
        }
    }
}

/// Up to two decimals, without trailing zeros: 14.2, 2.75, 3.
fn figure(v: f64) -> String {
    let s = format!("{v:.2}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// The verdict on one run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    Passed,
    /// A figure exceeds its limit: the metrics read from this run are refused.
    Failed,
    /// The run could not be checked, or is not checked by design (a spinning SWD run).
    NotChecked,
}

/// The loop-smoothness verdict on one run (JSON: see README, `evaluate --json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Smoothness {
    pub status: Status,
    /// The figures computed (empty when not checked).
    pub checks: Vec<CheckFigure>,
    /// The analysed window on the record's clock, `[start, end]` [s].
    pub window_s: Option<[f64; 2]>,
    /// Why the run failed ("ripple: …") or was not checked ("not checked: …"); `None` when it
    /// passed.
    pub reason: Option<String>,
    /// How the check was adapted to the record, e.g. a cut-off clamped below Nyquist.
    pub note: Option<String>,
}

impl Smoothness {
    fn judged(checks: Vec<CheckFigure>, window_s: [f64; 2], note: Option<String>) -> Self {
        let failed: Vec<String> = checks
            .iter()
            .filter(|c| !c.passed)
            .map(CheckFigure::describe)
            .collect();
        let (status, reason) = if failed.is_empty() {
            (Status::Passed, None)
        } else {
            (
                Status::Failed,
                Some(format!("ripple: {}", failed.join(", "))),
            )
        };
        Self {
            status,
            checks,
            window_s: Some(window_s),
            reason,
            note,
        }
    }

    fn not_checked(why: impl std::fmt::Display) -> Self {
        Self {
            status: Status::NotChecked,
            checks: Vec::new(),
            window_s: None,
            reason: Some(format!("not checked: {why}")),
            note: None,
        }
    }

    /// The reason when the run failed (the metrics that use it are refused with it).
    pub fn failure(&self) -> Option<&str> {
        match self.status {
            Status::Failed => self.reason.as_deref(),
            Status::Passed | Status::NotChecked => None,
        }
    }
}

/// Checks one run for ripple as `spec` says (docs/model.md §6.3b). Never panics on a bad trace: a
/// run that cannot be checked says why (`Status::NotChecked`).
pub fn check_case(spec: SmoothnessSpec, trace: &Trace) -> Smoothness {
    match check_inner(spec, trace) {
        Ok(s) => s,
        Err(r) => Smoothness::not_checked(r),
    }
}

fn check_inner(spec: SmoothnessSpec, trace: &Trace) -> BlockResult<Smoothness> {
    let t = channel(trace, ch::T_S)?;
    let swt = channel(trace, ch::SWT_NM)?;
    let span = |w: &Range<usize>| -> [f64; 2] { [t[w.start], t[w.end - 1]] };
    match spec {
        SmoothnessSpec::Weave { freq_hz } => {
            let w = weave_cycle_window(trace, freq_hz)?;
            let window = w.start..w.end;
            // The frequency at which the window holds exactly its whole cycles: the drive
            // frequency on simulated data (to a fraction of a sample), and it follows a measured
            // driver who is a little off the hint. Counting per exact cycle keeps a clean loop
            // at 2.0, not 2.0001.
            let freq = w.cycles as f64 / (w.len() as f64 * sample_interval_s(t)?);
            // Two independent figures of the same cycles, side by side (see prominent_extrema);
            // a refusal of the first still wins over one of the second.
            let (extrema, fit) = rayon::join(
                || extrema_per_cycle_in(t, swt, freq, window.clone()),
                || harmonic_residual(w.slice(t)?, w.slice(swt)?, freq, HARMONICS),
            );
            let (extrema, fit) = (extrema?, fit?);
            Ok(Smoothness::judged(
                vec![
                    CheckFigure::new(
                        Check::ExtremaPerCycle,
                        extrema.per_cycle,
                        MAX_EXTREMA_PER_CYCLE,
                        None,
                    ),
                    CheckFigure::new(Check::HarmonicResidual, fit.pct(), MAX_RESIDUAL_PCT, None),
                ],
                span(&window),
                None,
            ))
        }
        SmoothnessSpec::Ramp => {
            let swa = channel(trace, ch::SWA_DEG)?;
            let start = swa
                .iter()
                .position(|v| v.abs() > RAMP_START_SWA_DEG)
                .ok_or_else(|| {
                    Refusal::new(format!(
                        "the ramp never starts (|SWA| stays below {RAMP_START_SWA_DEG}°)"
                    ))
                })?;
            let signals = Signals { t, swt, swa };
            lowpass_verdict(signals, lowpass_cutoff_hz(0.0), start..swt.len(), None)
        }
        SmoothnessSpec::Sweep { end_hz } => {
            let signals = Signals {
                t,
                swt,
                swa: channel(trace, ch::SWA_DEG)?,
            };
            lowpass_verdict(signals, lowpass_cutoff_hz(end_hz), 0..swt.len(), None)
        }
        SmoothnessSpec::SineWithDwell { freq_hz, direction } => {
            let swa = channel(trace, ch::SWA_DEG)?;
            let swd = fmvss_swd(
                t,
                swa,
                channel(trace, ch::YAW_RATE_DPS)?,
                channel(trace, ch::AY_G)?,
                direction,
            )
            .map_err(|r| r.context("SWD timing"))?;
            // A spinning car is a result (E2/E3), not a limit cycle: its tyre saturation and the
            // SWT that comes with it are real, so only stable runs are checked.
            if swd.yrr_1_75_pct.abs() >= SWD_STABLE_YAW_RATIO_PCT {
                return Err(Refusal::new(format!(
                    "the car spun (yaw rate 1.75 s after completion of steer is {:.0} % of its \
                     second peak; a stable run stays below {SWD_STABLE_YAW_RATIO_PCT} %)",
                    swd.yrr_1_75_pct
                )));
            }
            let end_s = swd.t_cos_s + SWD_AFTER_COS_S;
            let start = t.partition_point(|&x| x < swd.t_bos_s);
            let end = t.partition_point(|&x| x <= end_s);
            if t[t.len() - 1] < end_s {
                return Err(Refusal::new(format!(
                    "the record ends {:.2} s after completion of steer; the window needs \
                     {SWD_AFTER_COS_S} s",
                    t[t.len() - 1] - swd.t_cos_s
                )));
            }
            let note = "window from the beginning of steer (BOS) to 1 s after completion of \
                        steer (COS), FMVSS 126 S7.11";
            lowpass_verdict(
                Signals { t, swt, swa },
                lowpass_cutoff_hz(freq_hz),
                start..end,
                Some(note.to_string()),
            )
        }
    }
}

/// The clock, SWT and commanded SWA of one non-periodic run.
#[derive(Clone, Copy)]
struct Signals<'a> {
    t: &'a [f64],
    swt: &'a [f64],
    swa: &'a [f64],
}

/// The low-pass residual verdict, net of the commanded SWA's own residual over the same
/// window and cut-off (docs/model.md §6.3b, revised), with the cut-off clamped below Nyquist on
/// coarse records.
fn lowpass_verdict(
    Signals { t, swt, swa }: Signals<'_>,
    cutoff_hz: f64,
    window: Range<usize>,
    note: Option<String>,
) -> BlockResult<Smoothness> {
    let dt = sample_interval_s(t)?;
    let highest = MAX_CUTOFF_NYQUIST_FRACTION * 0.5 / dt;
    let (cutoff, clamp_note) = if cutoff_hz > highest {
        (
            highest,
            Some(format!(
                "cut-off clamped from {} Hz to {} Hz: the record is sampled at {} Hz, and a \
                 low-pass at or above the Nyquist frequency would leave no residual to judge",
                figure(cutoff_hz),
                figure(highest),
                figure(1.0 / dt)
            )),
        )
    } else {
        (cutoff_hz, None)
    };
    require_window(&window, swt.len())?;
    let r = lowpass_residual_in(t, swt, cutoff, window.clone())?;
    let input_pct = input_residual_pct(t, swa, cutoff, window.clone())?;
    let note = match (note, clamp_note) {
        (Some(a), Some(b)) => Some(format!("{a}; {b}")),
        (a, b) => a.or(b),
    };
    Ok(Smoothness::judged(
        vec![CheckFigure::lowpass_net(r.pct(), input_pct, cutoff)],
        [t[window.start], t[window.end - 1]],
        note,
    ))
}

/// The commanded SWA's own low-pass residual over `window` [%]: what of SWT's residual the
/// input's shape explains. An SWA that stays at zero in the window explains nothing (0 %).
fn input_residual_pct(
    t: &[f64],
    swa: &[f64],
    cutoff_hz: f64,
    window: Range<usize>,
) -> BlockResult<f64> {
    require_same_len("t_s", t, "swa_deg", swa)?;
    require_window(&window, swa.len())?;
    if swa[window.clone()].iter().all(|&v| v == 0.0) {
        return Ok(0.0);
    }
    lowpass_residual_in(t, swa, cutoff_hz, window)
        .map(|r| r.pct())
        .map_err(|r| r.context("the commanded SWA's residual"))
}
