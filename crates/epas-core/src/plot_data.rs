//! Plot-ready data derived from an [`Evaluation`]: downsampled series and the frequency response.
//! Free of any drawing library, so the GUI (built once on its worker thread when a result
//! arrives, never per frame) and the HTML report of `check` draw the same data, and it can be
//! unit-tested.

use std::sync::Arc;

use crate::evaluation::Evaluation;
use crate::metrics::catalogue::weave_discard_cycles;
use crate::metrics::loops::{MIN_CYCLES, cycle_window};
use crate::setup::{CaseGroup, Setup, TestPlan};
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

/// The time span of the steady cycles a hysteresis loop shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteadyWindow {
    /// Time of the first plotted sample [s].
    pub start_s: f64,
    /// Time of the last plotted sample [s].
    pub end_s: f64,
    /// Whole cycles in the window.
    pub cycles: usize,
}

/// Everything the plots draw for one evaluation.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PlotData {
    /// SWT [N·m] over SWA [deg] of the on-centre weave's steady cycles: the analysis window
    /// of the weave metrics (after the fade-in and the first full cycle), nothing of the start
    /// transient.
    pub hysteresis: Option<Series>,
    /// Where [`PlotData::hysteresis`] lies in time.
    pub hysteresis_window: Option<SteadyWindow>,
    /// Why the weave ran but its steady cycles could not be found (then nothing is drawn).
    pub hysteresis_refusal: Option<String>,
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
    /// Derives the plot data of `evaluation` of `setup` (call this off the UI thread).
    pub fn new(evaluation: Evaluation, setup: Arc<Setup>) -> Self {
        let plots = PlotData::from_evaluation(&evaluation, &setup);
        Self {
            evaluation: Arc::new(evaluation),
            plots: Arc::new(plots),
            setup,
        }
    }
}

impl PlotData {
    /// Picks the plotted cases out of the evaluation's traces (`setup` is the evaluated one:
    /// its test plan gives the weave's frequency).
    pub fn from_evaluation(evaluation: &Evaluation, setup: &Setup) -> Self {
        let trace = |id: &str| {
            evaluation
                .cases
                .iter()
                .find(|c| c.id == id)
                .and_then(|c| c.trace.clone())
        };
        let mut data = PlotData::default();
        if let Some(t) = trace(WEAVE_CASE) {
            match weave_hysteresis(&t, &setup.test_plan, WEAVE_CASE) {
                Ok((series, window)) => {
                    data.hysteresis = Some(series);
                    data.hysteresis_window = Some(window);
                }
                Err(why) => data.hysteresis_refusal = Some(why),
            }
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

/// The hysteresis loop of a [`WEAVE_CASE`] run (simulated or measured): its steady cycles at
/// the plan's weave frequency, named `name`; Err with the reason when they cannot be found.
pub fn weave_hysteresis(
    trace: &Trace,
    plan: &TestPlan,
    name: &str,
) -> Result<(Series, SteadyWindow), String> {
    let freq_hz = plan.groups.iter().find_map(|g| match g {
        CaseGroup::Weave(w) if w.id == WEAVE_CASE => Some(w.freq_hz),
        _ => None,
    });
    match freq_hz {
        Some(f) => steady_cycles(trace, f, name),
        None => Err(format!("the test plan has no weave {WEAVE_CASE}")),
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
    downsampled(trace.get(x)?, trace.get(y)?, name, max_points)
}

/// `ys` over `xs`, downsampled to at most `max_points` (+ the last sample); None when empty.
fn downsampled(xs: &[f64], ys: &[f64], name: &str, max_points: usize) -> Option<Series> {
    let n = xs.len().min(ys.len());
    if n == 0 {
        return None;
    }
    let stride = n.div_ceil(max_points.max(1)).max(1);
    let mut points: Vec<[f64; 2]> = (0..n).step_by(stride).map(|i| [xs[i], ys[i]]).collect();
    if !(n - 1).is_multiple_of(stride) {
        points.push([xs[n - 1], ys[n - 1]]);
    }
    Some(Series {
        name: name.to_string(),
        points,
    })
}

/// SWT over SWA of a weave's steady cycles only: the analysis window of the weave metrics
/// (`cycle_window` with [`weave_discard_cycles`] and [`MIN_CYCLES`], as the catalogue's
/// `weave_window` finds it: after the fade-in and the first full cycle, or 2 s above 0.5 Hz).
/// Err with the reason
/// when the window cannot be found; the start transient is never returned instead.
pub fn steady_cycles(
    trace: &Trace,
    freq_hz: f64,
    name: &str,
) -> Result<(Series, SteadyWindow), String> {
    let channel = |c: &str| {
        trace
            .get(c)
            .ok_or_else(|| format!("the trace has no channel {c}"))
    };
    let (t, swa, swt) = (
        channel(ch::T_S)?,
        channel(ch::SWA_DEG)?,
        channel(ch::SWT_NM)?,
    );
    let window = cycle_window(t, swa, freq_hz, weave_discard_cycles(freq_hz), MIN_CYCLES)
        .map_err(|r| r.reason)?;
    let cut = |x: &[f64]| x.get(window.start..window.end).map(<[f64]>::to_vec);
    let (Some(tw), Some(swa_w), Some(swt_w)) = (cut(t), cut(swa), cut(swt)) else {
        return Err(format!(
            "the window {}..{} does not fit the trace",
            window.start, window.end
        ));
    };
    let series = downsampled(&swa_w, &swt_w, name, MAX_PLOT_POINTS)
        .ok_or_else(|| "the steady window is empty".to_string())?;
    let (Some(&start_s), Some(&end_s)) = (tw.first(), tw.last()) else {
        return Err("the steady window is empty".into());
    };
    Ok((
        series,
        SteadyWindow {
            start_s,
            end_s,
            cycles: window.cycles,
        },
    ))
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

/// An evaluation whose only case is `trace` as a run of the [`WEAVE_CASE`] (100 km/h, no
/// metrics, no cost, no smoothness verdict): what the hysteresis plot and a measured run's
/// correlation read, for checking them on a known trace without simulating one.
pub fn weave_run_evaluation(preset: &str, trace: Arc<Trace>) -> Evaluation {
    Evaluation {
        preset: preset.to_owned(),
        cost: None,
        metrics: Vec::new(),
        realism: crate::metrics::realism::realism_report(&[]),
        cases: vec![crate::evaluation::CaseOutcome {
            id: WEAVE_CASE.into(),
            manoeuvre: "weave".into(),
            speed_kph: 100.0,
            ok: true,
            error: None,
            smoothness: None,
            trace: Some(trace),
        }],
        timing: crate::evaluation::Timing { wall_ms: 0.0 },
    }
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

    /// A weave like the plan's: `settle_s` at rest, a linear fade-in over one cycle, then
    /// steady cycles; SWT follows SWA with a friction step, and the fade-in is marked by an
    /// SWT offset of 100 N·m so any transient sample is recognisable.
    fn weave_trace(settle_s: f64, freq_hz: f64, cycles: u32) -> Trace {
        let dt = 0.001;
        let fade_s = 1.0 / freq_hz;
        let end_s = settle_s + f64::from(cycles) / freq_hz + 0.5;
        let n = (end_s / dt).round() as usize;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
        let w = std::f64::consts::TAU * freq_hz;
        let swa: Vec<f64> = t
            .iter()
            .map(|&t| {
                let tau = t - settle_s;
                if tau <= 0.0 || tau >= f64::from(cycles) / freq_hz {
                    0.0
                } else {
                    10.0 * (tau / fade_s).min(1.0) * (w * tau).sin()
                }
            })
            .collect();
        let swt: Vec<f64> = t
            .iter()
            .zip(&swa)
            .map(|(&t, a)| {
                let tau = t - settle_s;
                let rate = (w * tau).cos();
                let transient = if tau < fade_s { 100.0 } else { 0.0 };
                0.1 * a + 0.5 * rate.signum() + transient
            })
            .collect();
        Trace::from_columns(vec![
            (ch::T_S.into(), t),
            (ch::SWA_DEG.into(), swa),
            (ch::SWT_NM.into(), swt),
        ])
    }

    #[test]
    fn hysteresis_shows_the_steady_cycles_only() {
        // 3 s settle, 5 s fade-in at 0.2 Hz, 6 cycles in all (the default OC-100-ay3).
        let (settle_s, freq_hz) = (3.0, 0.2);
        let fade_end_s = settle_s + 1.0 / freq_hz;
        let trace = weave_trace(settle_s, freq_hz, 6);
        let (series, window) =
            steady_cycles(&trace, freq_hz, WEAVE_CASE).unwrap_or_else(|e| panic!("{e}"));
        // A1 accepts the fade-in's mid crossing at 5.5 s (the first band exit only arms the
        // trigger), drops one full cycle after it and starts at the next crossing: 10.5 s,
        // i.e. after the fade-in (8 s) and into the steady cycles, never before.
        assert!(window.start_s >= fade_end_s, "starts at {}", window.start_s);
        assert!(
            (window.start_s - 10.5).abs() < 0.002,
            "first plotted sample at {} s",
            window.start_s
        );
        assert_eq!(window.cycles, 4);
        assert!((window.end_s - (window.start_s + 4.0 / freq_hz)).abs() < 0.01);
        // The first plotted point is the sample at the window start, and nothing of the
        // transient (SWT offset 100 N·m) is in the series.
        let t = trace.get(ch::T_S).unwrap_or_default();
        let first = t.iter().position(|&x| x >= window.start_s - 1e-9);
        let swa = trace.get(ch::SWA_DEG).unwrap_or_default();
        assert_eq!(
            series.points.first().map(|p| p[0]),
            first.map(|i| swa[i]),
            "the first plotted sample"
        );
        assert!(series.points.iter().all(|p| p[1].abs() < 50.0));
        assert!(series.points.len() <= MAX_PLOT_POINTS + 1);
    }

    #[test]
    fn hysteresis_without_a_steady_window_says_why() {
        // Two cycles only: after dropping one there are not the four the metrics need.
        let trace = weave_trace(3.0, 0.2, 2);
        let err = steady_cycles(&trace, 0.2, WEAVE_CASE)
            .err()
            .unwrap_or_default();
        assert!(err.contains("cycles"), "{err}");
        // A trace without the channels.
        let empty = Trace::from_columns(vec![(ch::T_S.into(), vec![0.0, 0.001])]);
        assert!(steady_cycles(&empty, 0.2, WEAVE_CASE).is_err());
    }

    #[test]
    fn plot_data_uses_the_plan_frequency_and_keeps_the_reason() {
        let setup = crate::setup::load::default_setup().expect("embedded preset");
        let evaluation = |trace: Trace| weave_run_evaluation(&setup.name, Arc::new(trace));
        let good = PlotData::from_evaluation(&evaluation(weave_trace(3.0, 0.2, 6)), &setup);
        assert!(good.hysteresis.is_some() && good.hysteresis_refusal.is_none());
        assert!(good.hysteresis_window.is_some_and(|w| w.start_s >= 8.0));
        let short = PlotData::from_evaluation(&evaluation(weave_trace(3.0, 0.2, 2)), &setup);
        assert!(short.hysteresis.is_none() && short.hysteresis_window.is_none());
        assert!(short.hysteresis_refusal.is_some());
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
