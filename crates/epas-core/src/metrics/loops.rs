//! Cycle windows and hysteresis-loop blocks for the on-centre weave (docs/metrics.md §2.4 A1, A3, A4):
//! Schmitt-trigger cycle detection, branch crossings of a cross-plot `y(x)` at a level, and local
//! per-branch OLS gradients.
//!
//! Branches are split by the sign of the abscissa rate `ẋ` (central differences in samples; with
//! uniform sampling the sample interval cancels out of the 5 % rate rule). Samples where
//! `|ẋ| < 5 % max|ẋ|` are near a reversal and are ignored.

use super::filter::rate_at;
use super::ramp::ols;
use super::refusal::{BlockResult, Refusal, require_finite, require_len, require_same_len};

/// Fraction of the amplitude used as the Schmitt-trigger band in [`cycle_window`] (A1).
pub const SCHMITT_FRACTION: f64 = 0.25;
/// Default minimum number of analysed cycles (A1, A8).
pub const MIN_CYCLES: usize = 4;
/// Samples with `|ẋ|` below this fraction of `max|ẋ|` are ignored by A3/A4 (near reversals).
pub const MIN_RATE_FRACTION: f64 = 0.05;
/// Minimum crossings per branch for A3.
pub const MIN_CROSSINGS_PER_BRANCH: usize = 3;
/// Minimum samples per branch for an A4 fit.
pub const MIN_SAMPLES_PER_BRANCH: usize = 4;
/// A crossing within this fraction of a sample interval of a sample is on that sample: far
/// above the rounding noise of an interpolated crossing (about 1e-12 samples) and far below any
/// real offset (1e-6 of 1 ms is 1 ns).
pub const ON_SAMPLE: f64 = 1e-6;

/// An integer-cycle analysis window found by [`cycle_window`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    /// First sample index (inclusive).
    pub start: usize,
    /// One past the last sample index (exclusive).
    pub end: usize,
    /// Whole cycles between `start` and `end`.
    pub cycles: usize,
    /// Frequency measured from the crossings inside the window.
    pub freq_hz: f64,
}

impl Window {
    /// The window's part of a channel sampled like the one the window was found on.
    pub fn slice<'a>(&self, x: &'a [f64]) -> BlockResult<&'a [f64]> {
        x.get(self.start..self.end).ok_or_else(|| {
            Refusal::new(format!(
                "window {}..{} does not fit a channel of {} samples",
                self.start,
                self.end,
                x.len()
            ))
        })
    }

    /// Number of samples in the window.
    pub fn len(&self) -> usize {
        self.end - self.start
    }

    /// True when the window holds no samples.
    pub fn is_empty(&self) -> bool {
        self.end <= self.start
    }
}

/// A1: the analysis window of a periodic record.
///
/// Zero crossings of `x` about its mid-range `(max+min)/2` are accepted only when `x` then leaves
/// the band ±25 % of the amplitude on the other side (Schmitt trigger), and are interpolated
/// linearly. The first band exit only sets the trigger state, so a record that starts mid-cycle
/// or at rest is handled. The window drops `discard_cycles` full cycles after the first accepted
/// crossing and keeps the largest whole number of cycles after that. The frequency is measured
/// from those crossings and must lie within ±20 % of `freq_hint_hz`.
pub fn cycle_window(
    t_s: &[f64],
    x: &[f64],
    freq_hint_hz: f64,
    discard_cycles: usize,
    min_cycles: usize,
) -> BlockResult<Window> {
    require_same_len("t_s", t_s, "x", x)?;
    require_len("x", x, 8)?;
    require_finite("x", x)?;
    let dt = super::refusal::sample_interval_s(t_s)?;
    if !(freq_hint_hz.is_finite() && freq_hint_hz > 0.0) {
        return Err(Refusal::new(format!(
            "frequency hint {freq_hint_hz} Hz is not positive"
        )));
    }
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
            (l.min(v), h.max(v))
        });
    let centre = 0.5 * (hi + lo);
    let amplitude = 0.5 * (hi - lo);
    if amplitude <= 0.0 {
        return Err(Refusal::new("the signal is constant; no cycles"));
    }
    let band = SCHMITT_FRACTION * amplitude;

    // Accepted crossing times (in samples, fractional), in order.
    let mut crossings: Vec<f64> = Vec::new();
    let mut state: i8 = 0; // +1 above the band, −1 below, 0 not yet known
    let mut last_centre_crossing: Option<f64> = None;
    for i in 0..x.len() {
        let d = x[i] - centre;
        if i > 0 {
            let dp = x[i - 1] - centre;
            if (dp < 0.0) != (d < 0.0) {
                last_centre_crossing = Some((i - 1) as f64 + dp / (dp - d));
            }
        }
        let side = if d > band {
            1
        } else if d < -band {
            -1
        } else {
            0
        };
        if side != 0 && side != state {
            if state != 0
                && let Some(c) = last_centre_crossing
            {
                crossings.push(c);
            }
            state = side;
        }
    }

    let first = 2 * discard_cycles;
    let available = crossings.len().saturating_sub(first + 1) / 2;
    if available < min_cycles.max(1) {
        return Err(Refusal::new(format!(
            "only {available} whole cycles after discarding {discard_cycles} \
             ({} accepted crossings); at least {} are needed",
            crossings.len(),
            min_cycles.max(1)
        )));
    }
    let c0 = crossings[first];
    let c1 = crossings[first + 2 * available];
    let freq_hz = available as f64 / ((c1 - c0) * dt);
    if (freq_hz / freq_hint_hz - 1.0).abs() > 0.2 {
        return Err(Refusal::new(format!(
            "measured frequency {freq_hz:.4} Hz is more than 20 % from the expected \
             {freq_hint_hz:.4} Hz"
        )));
    }
    // A crossing on a sample (a simulated weave of whole-millisecond half periods crosses
    // exactly at one, up to rounding) would otherwise start the window at that sample or the
    // next by the sign of a 1e-15 rounding error; the window starts after it either way.
    let start = (c0 + ON_SAMPLE).ceil() as usize;
    let n_samples = (available as f64 / (freq_hz * dt)).round() as usize;
    let end = (start + n_samples).min(x.len());
    Ok(Window {
        start,
        end,
        cycles: available,
        freq_hz,
    })
}

/// A3 result: mean ordinate of each branch where the loop crosses the level `x0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossings {
    /// Mean `y` at the crossings with `ẋ > 0`.
    pub rising_mean: f64,
    /// Mean `y` at the crossings with `ẋ < 0`.
    pub falling_mean: f64,
    /// `rising_mean − falling_mean` (signed; > 0 when `y` leads `x`).
    pub width: f64,
    /// `|width| / 2`.
    pub half_width: f64,
    /// `(rising_mean + falling_mean) / 2`.
    pub midline: f64,
    pub n_rising: usize,
    pub n_falling: usize,
}

/// Tunables of the branch rules (A3/A4); [`Default`] is the docs/metrics.md rule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BranchRule {
    /// Ignore samples with `|ẋ| < min_rate_fraction · max|ẋ|`.
    pub min_rate_fraction: f64,
    /// Refuse with fewer crossings (A3) per branch.
    pub min_crossings: usize,
    /// Refuse with fewer samples (A4) per branch.
    pub min_samples: usize,
}

impl Default for BranchRule {
    fn default() -> Self {
        Self {
            min_rate_fraction: MIN_RATE_FRACTION,
            min_crossings: MIN_CROSSINGS_PER_BRANCH,
            min_samples: MIN_SAMPLES_PER_BRANCH,
        }
    }
}

fn check_loop_inputs(x: &[f64], y: &[f64]) -> BlockResult<f64> {
    require_same_len("x", x, "y", y)?;
    require_len("x", x, 3)?;
    require_finite("x", x)?;
    require_finite("y", y)?;
    let rate_max = (0..x.len())
        .map(|i| rate_at(x, i).abs())
        .fold(0.0_f64, f64::max);
    if rate_max <= 0.0 {
        return Err(Refusal::new(
            "the abscissa is constant; the loop has no branches",
        ));
    }
    Ok(rate_max)
}

/// A3 with the default rule: branch crossings of the loop `y(x)` at `x = x0`.
pub fn branch_crossings(x: &[f64], y: &[f64], x0: f64) -> BlockResult<Crossings> {
    branch_crossings_with(x, y, x0, BranchRule::default())
}

/// A3: every sample pair straddling `x0` with mean `|ẋ|` ≥ the rate rule gives one interpolated
/// `y*`; its branch is the sign of `x[i+1] − x[i]`. Pass the analysis window's slices.
pub fn branch_crossings_with(
    x: &[f64],
    y: &[f64],
    x0: f64,
    rule: BranchRule,
) -> BlockResult<Crossings> {
    let rate_max = check_loop_inputs(x, y)?;
    crossings_checked(x, y, x0, rule, rate_max)
}

/// A3 at each of `levels` of one loop, in order: what [`branch_crossings_with`] gives at each,
/// the first refusal included, with the inputs checked once instead of once a level (R4 reads
/// 21 levels of the same weave window).
pub fn branch_crossings_levels(
    x: &[f64],
    y: &[f64],
    levels: &[f64],
    rule: BranchRule,
) -> BlockResult<Vec<Crossings>> {
    let rate_max = check_loop_inputs(x, y)?;
    levels
        .iter()
        .map(|&x0| crossings_checked(x, y, x0, rule, rate_max))
        .collect()
}

/// A3 on inputs [`check_loop_inputs`] passed, `rate_max` being what it returned.
fn crossings_checked(
    x: &[f64],
    y: &[f64],
    x0: f64,
    rule: BranchRule,
    rate_max: f64,
) -> BlockResult<Crossings> {
    let min_rate = rule.min_rate_fraction * rate_max;
    let (mut sum_up, mut n_up, mut sum_down, mut n_down) = (0.0, 0usize, 0.0, 0usize);
    let last = x.len() - 1;
    for i in 0..last {
        let a = x[i] - x0;
        let b = x[i + 1] - x0;
        if (a < 0.0) == (b < 0.0) || x[i + 1] == x[i] {
            continue;
        }
        if 0.5 * (rate_at(x, i).abs() + rate_at(x, i + 1).abs()) < min_rate {
            continue;
        }
        let f = (x0 - x[i]) / (x[i + 1] - x[i]);
        // A crossing on the first or last sample of the slice is on the window's edge: whether
        // the pair straddles x0 there is the sign of that sample's rounding error, so it is
        // left out either way (inside the slice each crossing has both of its pairs, and exactly
        // one of them straddles, whatever the rounding).
        if (i == 0 && f < ON_SAMPLE) || (i + 1 == last && f > 1.0 - ON_SAMPLE) {
            continue;
        }
        let yc = y[i] + f * (y[i + 1] - y[i]);
        if x[i + 1] > x[i] {
            sum_up += yc;
            n_up += 1;
        } else {
            sum_down += yc;
            n_down += 1;
        }
    }
    for (name, n) in [("rising", n_up), ("falling", n_down)] {
        if n < rule.min_crossings {
            return Err(Refusal::new(format!(
                "fewer than {} crossings of x = {x0} on the {name} branch (found {n})",
                rule.min_crossings
            )));
        }
    }
    let rising_mean = sum_up / n_up as f64;
    let falling_mean = sum_down / n_down as f64;
    let width = rising_mean - falling_mean;
    Ok(Crossings {
        rising_mean,
        falling_mean,
        width,
        half_width: 0.5 * width.abs(),
        midline: 0.5 * (rising_mean + falling_mean),
        n_rising: n_up,
        n_falling: n_down,
    })
}

/// A4 per-branch slopes at one level.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BranchSlopes {
    /// OLS slope `dy/dx` on the `ẋ > 0` branch.
    pub rising: f64,
    /// OLS slope `dy/dx` on the `ẋ < 0` branch.
    pub falling: f64,
    /// Mean of the two.
    pub mean: f64,
    pub n_rising: usize,
    pub n_falling: usize,
}

/// A4 with the default rule: mean of the two branch slopes of `y(x)` over `|x − x0| ≤ dx`.
pub fn branch_gradient(x: &[f64], y: &[f64], x0: f64, dx: f64) -> BlockResult<f64> {
    branch_slopes(x, y, x0, dx, BranchRule::default()).map(|s| s.mean)
}

/// A4: OLS `y = a + k·x` per branch over the samples with `|x − x0| ≤ dx` and
/// `|ẋ| ≥ rule.min_rate_fraction · max|ẋ|`. Refuses with fewer than `rule.min_samples` per branch.
pub fn branch_slopes(
    x: &[f64],
    y: &[f64],
    x0: f64,
    dx: f64,
    rule: BranchRule,
) -> BlockResult<BranchSlopes> {
    branch_slopes_selected(x, y, x, x0, dx, rule)
}

/// A4 with the samples chosen on another channel: OLS `y = a + k·x` per branch of `x` (the sign
/// of `ẋ`, with the rate rule) over the samples with `|select − s0| ≤ ds`. R2 needs it: its
/// card fits ay on δH per δ̇H branch over the samples near ay = ±0.1 g.
pub fn branch_slopes_selected(
    x: &[f64],
    y: &[f64],
    select: &[f64],
    s0: f64,
    ds: f64,
    rule: BranchRule,
) -> BlockResult<BranchSlopes> {
    let rate_max = check_loop_inputs(x, y)?;
    require_same_len("x", x, "select", select)?;
    require_finite("select", select)?;
    if !(ds.is_finite() && ds > 0.0) {
        return Err(Refusal::new(format!("half-window {ds} is not positive")));
    }
    let min_rate = rule.min_rate_fraction * rate_max;
    let mut slopes = [0.0; 2];
    let mut counts = [0usize; 2];
    for (k, sign) in [1.0_f64, -1.0].into_iter().enumerate() {
        let selected = |i: &usize| {
            let r = rate_at(x, *i);
            (select[*i] - s0).abs() <= ds && r * sign > 0.0 && r.abs() >= min_rate
        };
        let n = (0..x.len()).filter(selected).count();
        let name = if sign > 0.0 { "rising" } else { "falling" };
        if n < rule.min_samples {
            return Err(Refusal::new(format!(
                "fewer than {} samples within {s0} ± {ds} on the {name} branch (found {n})",
                rule.min_samples
            )));
        }
        let fit = ols((0..x.len()).filter(selected).map(|i| (x[i], y[i])))
            .map_err(|r| r.context(&format!("{name} branch at {s0}")))?;
        slopes[k] = fit.slope;
        counts[k] = n;
    }
    Ok(BranchSlopes {
        rising: slopes[0],
        falling: slopes[1],
        mean: 0.5 * (slopes[0] + slopes[1]),
        n_rising: counts[0],
        n_falling: counts[1],
    })
}

/// A4 symmetric variant: the four slopes at `+x0` and `−x0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SymmetricGradient {
    /// Mean of the four slopes (2 branches × 2 sides).
    pub mean: f64,
    /// Mean branch slope at `+x0`.
    pub right: f64,
    /// Mean branch slope at `−x0`.
    pub left: f64,
    /// `right − left` (0 for a symmetric loop).
    pub asymmetry: f64,
    /// Loading branches (|x| increasing): rising at `+x0`, falling at `−x0`, averaged.
    pub loading: f64,
    /// Unloading branches (|x| decreasing), averaged.
    pub unloading: f64,
}

/// A4 at `±x0` (`x0 > 0`), e.g. the SWT gradient at ±0.1 g.
pub fn branch_gradient_symmetric(
    x: &[f64],
    y: &[f64],
    x0: f64,
    dx: f64,
) -> BlockResult<SymmetricGradient> {
    if !(x0.is_finite() && x0 > 0.0) {
        return Err(Refusal::new(format!(
            "symmetric gradient needs a level x0 > 0, got {x0}"
        )));
    }
    let rule = BranchRule::default();
    let right = branch_slopes(x, y, x0, dx, rule)?;
    let left = branch_slopes(x, y, -x0, dx, rule)?;
    Ok(SymmetricGradient {
        mean: 0.5 * (right.mean + left.mean),
        right: right.mean,
        left: left.mean,
        asymmetry: right.mean - left.mean,
        loading: 0.5 * (right.rising + left.falling),
        unloading: 0.5 * (right.falling + left.rising),
    })
}
