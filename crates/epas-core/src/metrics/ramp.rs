//! Ramp-steer blocks (docs/metrics.md §2.4 A5, A7): first passage of a level with linear interpolation,
//! ordinary least squares, band-limited range gradients and local gradients, plus the linear
//! interpolation helpers the other blocks share.

use super::refusal::{BlockResult, Refusal, require_finite, require_same_len, sample_interval_s};

/// Half-width of the band of a local ramp gradient (A7): ±0.03 g around `ay0`.
pub const LOCAL_GRADIENT_HALF_WIDTH_G: f64 = 0.03;
/// Minimum samples in a regression band.
pub const MIN_FIT_SAMPLES: usize = 4;

/// An OLS straight line `y = intercept + slope·x`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearFit {
    pub slope: f64,
    pub intercept: f64,
    /// Samples used.
    pub n: usize,
}

impl LinearFit {
    /// The abscissa at which the line reaches `y` (refuses for a flat line).
    pub fn x_at(&self, y: f64) -> BlockResult<f64> {
        if self.slope == 0.0 {
            return Err(Refusal::new("the fitted line is flat; cannot invert it"));
        }
        Ok((y - self.intercept) / self.slope)
    }
}

/// OLS of `(x, y)` pairs (two passes about the means, for accuracy with large offsets).
///
/// Takes an iterator so callers select samples without allocating; it is cloned once.
pub fn ols<I>(pairs: I) -> BlockResult<LinearFit>
where
    I: Iterator<Item = (f64, f64)> + Clone,
{
    let (mut n, mut sx, mut sy) = (0usize, 0.0, 0.0);
    for (x, y) in pairs.clone() {
        n += 1;
        sx += x;
        sy += y;
    }
    if n < 2 {
        return Err(Refusal::new(format!(
            "a straight-line fit needs at least 2 samples, got {n}"
        )));
    }
    let (mx, my) = (sx / n as f64, sy / n as f64);
    let (mut sxx, mut sxy) = (0.0, 0.0);
    for (x, y) in pairs {
        let dx = x - mx;
        sxx += dx * dx;
        sxy += dx * (y - my);
    }
    if sxx.is_nan() || sxx <= 0.0 || !sxy.is_finite() {
        return Err(Refusal::new(
            "the abscissa does not vary over the fit samples; no slope",
        ));
    }
    let slope = sxy / sxx;
    Ok(LinearFit {
        slope,
        intercept: my - slope * mx,
        n,
    })
}

/// OLS of `y` on `x` over two slices.
pub fn ols_slices(x: &[f64], y: &[f64]) -> BlockResult<LinearFit> {
    require_same_len("x", x, "y", y)?;
    require_finite("x", x)?;
    require_finite("y", y)?;
    ols(x.iter().copied().zip(y.iter().copied()))
}

/// OLS of `y` on `x` over the samples whose selector `sel` lies in `[lo, hi]`.
///
/// The selector may be the abscissa itself ([`range_gradient`]) or another channel (FMVSS "A":
/// `ay` on `δH`, selected by `ay`). Refuses when fewer than [`MIN_FIT_SAMPLES`] are selected or
/// when the selected samples cover less than half of the band (the level was not reached).
pub fn range_fit(sel: &[f64], x: &[f64], y: &[f64], lo: f64, hi: f64) -> BlockResult<LinearFit> {
    require_same_len("selector", sel, "x", x)?;
    require_same_len("x", x, "y", y)?;
    require_finite("selector", sel)?;
    require_finite("x", x)?;
    require_finite("y", y)?;
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Err(Refusal::new(format!("band [{lo}, {hi}] is empty")));
    }
    let inside = |i: &usize| sel[*i] >= lo && sel[*i] <= hi;
    let (mut n, mut smin, mut smax) = (0usize, f64::INFINITY, f64::NEG_INFINITY);
    for i in (0..sel.len()).filter(inside) {
        n += 1;
        smin = smin.min(sel[i]);
        smax = smax.max(sel[i]);
    }
    if n < MIN_FIT_SAMPLES {
        return Err(Refusal::new(format!(
            "only {n} samples in the band [{lo}, {hi}]; at least {MIN_FIT_SAMPLES} are needed \
             (level not reached?)"
        )));
    }
    if smax - smin < 0.5 * (hi - lo) {
        return Err(Refusal::new(format!(
            "the samples cover only [{smin:.4}, {smax:.4}] of the band [{lo}, {hi}] \
             (level not reached)"
        )));
    }
    ols((0..sel.len()).filter(inside).map(|i| (x[i], y[i])))
}

/// A7 range gradient: OLS slope `dy/dx` over the samples with `x ∈ [lo, hi]` (e.g. `x = |ay|`).
pub fn range_gradient(x_by: &[f64], y: &[f64], lo: f64, hi: f64) -> BlockResult<f64> {
    range_fit(x_by, x_by, y, lo, hi).map(|f| f.slope)
}

/// A7 local gradient at `x0`: [`range_gradient`] over `x0 ± half_width`
/// (use [`LOCAL_GRADIENT_HALF_WIDTH_G`] in the ay domain).
pub fn local_gradient(x_by: &[f64], y: &[f64], x0: f64, half_width: f64) -> BlockResult<f64> {
    range_gradient(x_by, y, x0 - half_width, x0 + half_width)
}

/// Where a first passage happened: between samples `index` and `index + 1`, at `frac ∈ [0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Passage {
    /// Interpolated time of the passage.
    pub t_s: f64,
    pub index: usize,
    pub frac: f64,
}

impl Passage {
    /// The value of another channel (same sampling) at the passage, linearly interpolated.
    pub fn value_of(&self, x: &[f64]) -> BlockResult<f64> {
        match (x.get(self.index), x.get(self.index + 1)) {
            (Some(a), Some(b)) => Ok(a + self.frac * (b - a)),
            (Some(a), None) if self.frac == 0.0 => Ok(*a),
            _ => Err(Refusal::new(format!(
                "passage at sample {} is outside a channel of {} samples",
                self.index,
                x.len()
            ))),
        }
    }
}

/// A5: the first instant with `|y − y0| ≥ threshold`, linearly interpolated between samples.
///
/// Refuses when the level is already exceeded at the first sample (offset not removed?) or is
/// never reached.
pub fn first_passage(t_s: &[f64], y: &[f64], y0: f64, threshold: f64) -> BlockResult<Passage> {
    require_same_len("t_s", t_s, "y", y)?;
    require_finite("y", y)?;
    sample_interval_s(t_s)?;
    if !(threshold.is_finite() && threshold > 0.0 && y0.is_finite()) {
        return Err(Refusal::new(format!(
            "first passage needs a finite level and a threshold > 0 (got {y0}, {threshold})"
        )));
    }
    if (y[0] - y0).abs() >= threshold {
        return Err(Refusal::new(format!(
            "|y − y0| = {:.4} already reaches the threshold {threshold} at the first sample",
            (y[0] - y0).abs()
        )));
    }
    let Some(i) = y.iter().position(|v| (v - y0).abs() >= threshold) else {
        let peak = y.iter().map(|v| (v - y0).abs()).fold(0.0, f64::max);
        return Err(Refusal::new(format!(
            "level not reached: max |y − y0| = {peak:.4} < threshold {threshold}"
        )));
    };
    let (da, db) = (y[i - 1] - y0, y[i] - y0);
    let target = threshold.copysign(db);
    let frac = ((target - da) / (db - da)).clamp(0.0, 1.0);
    Ok(Passage {
        t_s: t_s[i - 1] + frac * (t_s[i] - t_s[i - 1]),
        index: i - 1,
        frac,
    })
}

/// Linear interpolation of a uniformly sampled channel at time `t_query_s` (no extrapolation).
pub fn value_at_time(t_s: &[f64], x: &[f64], t_query_s: f64) -> BlockResult<f64> {
    require_same_len("t_s", t_s, "x", x)?;
    let n = t_s.len();
    if n < 2 || !t_query_s.is_finite() || t_query_s < t_s[0] || t_query_s > t_s[n - 1] {
        return Err(Refusal::new(format!(
            "time {t_query_s:.4} s is outside the record [{:.4}, {:.4}] s",
            t_s.first().copied().unwrap_or(f64::NAN),
            t_s.last().copied().unwrap_or(f64::NAN)
        )));
    }
    let dt = (t_s[n - 1] - t_s[0]) / (n - 1) as f64;
    let pos = (t_query_s - t_s[0]) / dt;
    let i = (pos.floor() as usize).min(n - 2);
    let frac = pos - i as f64;
    Ok(x[i] + frac * (x[i + 1] - x[i]))
}
