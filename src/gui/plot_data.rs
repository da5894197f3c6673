//! Plot-ready data derived from an [`Evaluation`]: downsampled series and the frequency response.
//! Built once on the worker thread when a result arrives, never per frame, and free of egui so
//! it can be unit-tested.

use std::sync::Arc;

use crate::evaluation::Evaluation;
use crate::setup::Setup;
use crate::sim::{Trace, ch};

/// At most this many points per plotted series.
pub const MAX_PLOT_POINTS: usize = 2000;

/// The case the hysteresis plot shows.
pub const WEAVE_CASE: &str = "OC-100-ay3";
/// The case the ramp plots show.
pub const RAMP_CASE: &str = "RS-100-L";
/// The case the frequency-response plots show.
pub const SWEEP_CASE: &str = "FS-100-ay3";
/// Points per sine-with-dwell run: 22 runs are drawn together, so fewer each.
pub const SWD_POINTS_PER_RUN: usize = 400;
/// Prefix of the sine-with-dwell cases.
pub const SWD_PREFIX: &str = "SWD-";

/// A named, downsampled (x, y) series.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    pub name: String,
    pub points: Vec<[f64; 2]>,
}

/// Gain and phase of a response over frequency.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FrequencyResponse {
    /// (Hz, gain) points.
    pub gain: Vec<[f64; 2]>,
    /// (Hz, phase in degrees) points.
    pub phase_deg: Vec<[f64; 2]>,
}

/// Everything the plots draw for one evaluation.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PlotData {
    /// SWT [N·m] over SWA [deg] of the on-centre weave.
    pub hysteresis: Option<Series>,
    /// SWT [N·m] over ay [g] of the ramp.
    pub ramp_swt_vs_ay: Option<Series>,
    /// SWT [N·m] over SWA [deg] of the ramp.
    pub ramp_swt_vs_swa: Option<Series>,
    /// Yaw rate per SWA [(deg/s)/deg] of the sweep.
    pub yaw_response: Option<FrequencyResponse>,
    /// Lateral acceleration per SWA [g/100 deg] of the sweep.
    pub ay_response: Option<FrequencyResponse>,
    /// Yaw rate [deg/s] over time [s], one series per sine-with-dwell run.
    pub swd_yaw_rate: Vec<Series>,
}

/// An evaluation with its plot data, shared cheaply between the worker and the UI.
#[derive(Debug, Clone)]
pub struct PreparedEvaluation {
    pub evaluation: Arc<Evaluation>,
    pub plots: Arc<PlotData>,
    /// The setup that was evaluated.
    pub setup: Arc<Setup>,
}

impl PreparedEvaluation {
    /// Derives the plot data of `evaluation` (call this off the UI thread).
    pub fn new(evaluation: Evaluation, setup: Arc<Setup>) -> Self {
        let plots = PlotData::from_evaluation(&evaluation);
        Self {
            evaluation: Arc::new(evaluation),
            plots: Arc::new(plots),
            setup,
        }
    }
}

impl PlotData {
    /// Picks the plotted cases out of the evaluation's traces.
    pub fn from_evaluation(evaluation: &Evaluation) -> Self {
        let trace = |id: &str| {
            evaluation
                .cases
                .iter()
                .find(|c| c.id == id)
                .and_then(|c| c.trace.clone())
        };
        let mut data = PlotData::default();
        if let Some(t) = trace(WEAVE_CASE) {
            data.hysteresis = xy_series(&t, ch::SWA_DEG, ch::SWT_NM, WEAVE_CASE);
        }
        if let Some(t) = trace(RAMP_CASE) {
            data.ramp_swt_vs_ay = xy_series(&t, ch::AY_G, ch::SWT_NM, RAMP_CASE);
            data.ramp_swt_vs_swa = xy_series(&t, ch::SWA_DEG, ch::SWT_NM, RAMP_CASE);
        }
        if let Some(t) = trace(SWEEP_CASE) {
            let band = sweep_band_hz();
            data.yaw_response = frequency_response(&t, ch::SWA_DEG, ch::YAW_RATE_DPS, 1.0, &band);
            data.ay_response = frequency_response(&t, ch::SWA_DEG, ch::AY_G, 100.0, &band);
        }
        for case in evaluation
            .cases
            .iter()
            .filter(|c| c.id.starts_with(SWD_PREFIX))
        {
            if let Some(t) = &case.trace
                && let Some(s) =
                    xy_series_limited(t, ch::T_S, ch::YAW_RATE_DPS, &case.id, SWD_POINTS_PER_RUN)
            {
                data.swd_yaw_rate.push(s);
            }
        }
        data
    }
}

/// Channel `y` over channel `x`, downsampled to at most [`MAX_PLOT_POINTS`].
pub fn xy_series(trace: &Trace, x: &str, y: &str, name: &str) -> Option<Series> {
    xy_series_limited(trace, x, y, name, MAX_PLOT_POINTS)
}

/// Channel `y` over channel `x`, downsampled to at most `max_points` (+ the last sample).
pub fn xy_series_limited(
    trace: &Trace,
    x: &str,
    y: &str,
    name: &str,
    max_points: usize,
) -> Option<Series> {
    let (xs, ys) = (trace.get(x)?, trace.get(y)?);
    let n = xs.len().min(ys.len());
    if n == 0 {
        return None;
    }
    let stride = n.div_ceil(max_points.max(1)).max(1);
    let mut points: Vec<[f64; 2]> = (0..n).step_by(stride).map(|i| [xs[i], ys[i]]).collect();
    if (n - 1) % stride != 0 {
        points.push([xs[n - 1], ys[n - 1]]);
    }
    Some(Series {
        name: name.to_string(),
        points,
    })
}

/// 40 log-spaced frequencies over 0.3–3 Hz, the evaluation band of the sweep.
pub fn sweep_band_hz() -> Vec<f64> {
    let (count, f0, f1) = (40, 0.3f64, 3.0f64);
    (0..count)
        .map(|k| f0 * (f1 / f0).powf(k as f64 / (count - 1) as f64))
        .collect()
}

/// Empirical transfer function output/input at `frequencies_hz`, by single-bin Fourier sums
/// over the whole record. `scale` multiplies the gain (e.g. 100 for g per 100 deg).
pub fn frequency_response(
    trace: &Trace,
    input: &str,
    output: &str,
    scale: f64,
    frequencies_hz: &[f64],
) -> Option<FrequencyResponse> {
    let (t, u, y) = (trace.get(ch::T_S)?, trace.get(input)?, trace.get(output)?);
    let n = t.len().min(u.len()).min(y.len());
    if n < 16 {
        return None;
    }
    // Block averages to ~100 Hz: the band ends at 3 Hz, and 10× fewer samples keep this cheap.
    let dt = (t[n - 1] - t[0]) / (n - 1) as f64;
    let block = ((0.01 / dt.max(1e-9)).round() as usize).max(1);
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (mut tb, mut ub, mut yb) = (Vec::new(), Vec::new(), Vec::new());
    for start in (0..n).step_by(block) {
        let end = (start + block).min(n);
        tb.push(mean(&t[start..end]));
        ub.push(mean(&u[start..end]));
        yb.push(mean(&y[start..end]));
    }
    let (u_mean, y_mean) = (mean(&ub), mean(&yb));
    let mut response = FrequencyResponse::default();
    for &f in frequencies_hz {
        let w = std::f64::consts::TAU * f;
        let (mut ur, mut ui, mut yr, mut yi) = (0.0, 0.0, 0.0, 0.0);
        for i in 0..tb.len() {
            let (c, s) = ((w * tb[i]).cos(), (w * tb[i]).sin());
            ur += (ub[i] - u_mean) * c;
            ui -= (ub[i] - u_mean) * s;
            yr += (yb[i] - y_mean) * c;
            yi -= (yb[i] - y_mean) * s;
        }
        let denominator = ur * ur + ui * ui;
        if denominator <= 1e-18 {
            continue;
        }
        // H = Y / U
        let hr = (yr * ur + yi * ui) / denominator;
        let hi = (yi * ur - yr * ui) / denominator;
        response.gain.push([f, scale * hr.hypot(hi)]);
        response.phase_deg.push([f, hi.atan2(hr).to_degrees()]);
    }
    (!response.gain.is_empty()).then_some(response)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sine_trace(f: f64, gain: f64, delay_s: f64) -> Trace {
        let n = 60_000;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.001).collect();
        let u: Vec<f64> = t
            .iter()
            .map(|t| (std::f64::consts::TAU * f * t).sin())
            .collect();
        let y: Vec<f64> = t
            .iter()
            .map(|t| gain * (std::f64::consts::TAU * f * (t - delay_s)).sin())
            .collect();
        Trace::from_columns(vec![
            (ch::T_S.into(), t),
            (ch::SWA_DEG.into(), u),
            (ch::YAW_RATE_DPS.into(), y),
        ])
    }

    #[test]
    fn downsampling_keeps_the_ends_and_the_limit() {
        let trace = sine_trace(1.0, 1.0, 0.0);
        let s = xy_series(&trace, ch::T_S, ch::SWA_DEG, "x");
        let points = s.map(|s| s.points).unwrap_or_default();
        assert!(points.len() <= MAX_PLOT_POINTS + 1 && points.len() > 1000);
        assert_eq!(points.last().map(|p| p[0]), Some(59.999));
    }

    #[test]
    fn single_sine_gives_its_gain_and_delay_at_its_frequency() {
        // A pure 1 Hz sine with gain 0.5 and 50 ms delay: −18° of phase at 1 Hz.
        let trace = sine_trace(1.0, 0.5, 0.05);
        let fr = frequency_response(&trace, ch::SWA_DEG, ch::YAW_RATE_DPS, 1.0, &[1.0]);
        let fr = fr.unwrap_or_default();
        assert_eq!(fr.gain.len(), 1);
        assert!((fr.gain[0][1] - 0.5).abs() < 0.01, "gain {:?}", fr.gain);
        assert!(
            (fr.phase_deg[0][1] + 18.0).abs() < 0.5,
            "phase {:?}",
            fr.phase_deg
        );
        assert_eq!(sweep_band_hz().len(), 40);
    }
}
