//! Correlation of the model with the car: a measured run is recognised (ramp, weave, sweep or
//! sine with dwell, its speed, direction and level), matched to the plan case with the same
//! manoeuvre and speed, and the same per-run metrics are extracted from the measurement and
//! from the simulated case with the same conditioning (docs/metrics.md §2.3: offsets, uniform grid,
//! 10 Hz zero-phase low-pass), the same extraction and the same parameters, so a difference is
//! the model's, never the method's. Also the per-run metric extraction of `measure`.

use std::collections::BTreeMap;

use epas_core::evaluation::{MetricResult, report_metrics};
use epas_core::manoeuvre::plan::{CaseInfo, ManoeuvreKind, expand, run_plan};
use epas_core::metrics::Refusal;
use epas_core::metrics::catalogue::{
    SwdRun, SweepEstimator, ramp_metrics, reference_angle_metric, swd_metrics, sweep_metrics,
    weave_metrics,
};
use epas_core::metrics::conditioning::{Conditioning, condition};
use epas_core::setup::plan::{CaseGroup, TestPlan};
use epas_core::setup::{MetricOptions, Setup};
use epas_core::sim::engine::{Channels, Model};
use epas_core::sim::{Cancel, Trace, ch};

/// Why a run could not be correlated.
#[derive(Debug, thiserror::Error)]
pub enum CorrelationError {
    #[error("{label}: {why}")]
    NotRecognised { label: String, why: String },
    #[error("{label}: no plan case matches {what}; the plan's {kind} cases: {candidates}")]
    NoMatch {
        label: String,
        what: String,
        kind: String,
        candidates: String,
    },
    #[error("{label}: unknown case `{id}`; the plan has: {known}")]
    UnknownCase {
        label: String,
        id: String,
        known: String,
    },
    #[error("{label}: the simulated case {id} failed: {why}")]
    Simulation {
        label: String,
        id: String,
        why: String,
    },
}

/// What the extraction of one run needs to know about it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunParams {
    pub kind: ManoeuvreKind,
    /// Nominal speed (the A8 speed-band checks); `None` takes the speed held in the record.
    pub speed_kph: Option<f64>,
    /// Weave frequency.
    pub freq_hz: f64,
    /// Highest frequency of a sweep (sets its loop-smoothness low-pass).
    pub sweep_end_hz: f64,
    /// First steer direction of a sine with dwell (+1 left).
    pub sign: f64,
}

/// The metrics of one run by id, each a value or why it was refused.
pub type RunMetrics =
    BTreeMap<&'static str, Result<epas_core::metrics::report::MetricValue, Refusal>>;

/// The metrics of one run: the weave, ramp, sweep or SWD block of the catalogue. Sweeps use the
/// Welch H1 estimator, made for measured data with noise, on both sides of a correlation.
pub fn run_metrics(
    trace: &Trace,
    params: &RunParams,
    metric_options: &MetricOptions,
) -> RunMetrics {
    let extracted = match params.kind {
        ManoeuvreKind::Weave => weave_metrics(trace, params.freq_hz, params.speed_kph, None),
        ManoeuvreKind::RampSteer => {
            let mut v = ramp_metrics(&[trace], metric_options, params.speed_kph);
            if params.speed_kph.is_some_and(|s| (s - 80.0).abs() < 1.0) {
                v.push(reference_angle_metric(&[trace]));
            }
            v
        }
        ManoeuvreKind::FrequencySweep => {
            sweep_metrics(trace, SweepEstimator::WelchH1, params.speed_kph)
        }
        ManoeuvreKind::SineWithDwell => swd_metrics(&[SwdRun {
            trace,
            sign: params.sign,
            multiplier: None,
        }]),
    };
    extracted.into_iter().collect()
}

/// A run made ready for extraction from measured data: conditioned (docs/metrics.md §2.3) unless it
/// is a sine with dwell, whose FMVSS 126 S7.11 post-processing zeroes and filters the channels
/// by its own rule (a second filter would change what the rule measures).
pub fn condition_run(
    trace: &Trace,
    kind: ManoeuvreKind,
) -> Result<(Trace, Option<Conditioning>), Refusal> {
    match kind {
        ManoeuvreKind::SineWithDwell => Ok((trace.clone(), None)),
        _ => condition(trace).map(|(t, c)| (t, Some(c))),
    }
}

/// [`run_metrics`] of a run conditioned by [`condition_run`]; a run that cannot be conditioned
/// has every metric of its block refused with the reason.
pub fn conditioned_metrics(
    trace: &Trace,
    params: &RunParams,
    metric_options: &MetricOptions,
) -> (RunMetrics, Result<Option<Conditioning>, Refusal>) {
    match condition_run(trace, params.kind) {
        Ok((conditioned, c)) => (run_metrics(&conditioned, params, metric_options), Ok(c)),
        Err(why) => {
            let why = why.context("conditioning");
            // The ids of the block come from running it on nothing; each is refused.
            let ids = run_metrics(&Trace::default(), params, metric_options);
            (
                ids.into_keys().map(|id| (id, Err(why.clone()))).collect(),
                Err(why),
            )
        }
    }
}

/// The shape of a measured run, read from its steering-wheel angle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunShape {
    pub kind: ManoeuvreKind,
    /// Mean of `speed_kph` over the record.
    pub speed_kph: f64,
    /// Sign of the first steer (+1 left).
    pub sign: f64,
    /// Weave frequency from the angle's zero crossings.
    pub freq_hz: Option<f64>,
    /// 95th percentile of |ay| [g], the run's level.
    pub ay_level_g: Option<f64>,
}

/// Recognises a run from its angle: crossings of ±10 % of the peak angle (a hysteresis, so
/// noise does not count) — none for a ramp, one to three for a sine with dwell, more for a
/// weave (even spacing) or a sweep (spacing shrinking by more than 1.6× from the first third to
/// the last).
pub fn classify(trace: &Trace, label: &str) -> Result<RunShape, CorrelationError> {
    let bad = |why: String| CorrelationError::NotRecognised {
        label: label.to_owned(),
        why,
    };
    let (Some(t), Some(swa)) = (trace.get(ch::T_S), trace.get(ch::SWA_DEG)) else {
        return Err(bad(
            "needs `t_s` and `swa_deg` to recognise the run".to_owned()
        ));
    };
    let Some(speed) = trace.get(ch::SPEED_KPH) else {
        return Err(bad(
            "needs `speed_kph` to find the plan case (or name the case: FILE=CASE)".to_owned(),
        ));
    };
    let speed_kph = speed.iter().sum::<f64>() / speed.len().max(1) as f64;
    let peak = swa.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if peak.is_nan() || peak <= 0.5 {
        return Err(bad(format!(
            "the steering-wheel angle never leaves ±0.5° (peak {peak:.3}°): not a test run"
        )));
    }
    let threshold = 0.1 * peak;
    let mut state = 0.0;
    let mut sign = 0.0;
    let mut crossings: Vec<f64> = Vec::new();
    for (i, &a) in swa.iter().enumerate() {
        let s = if a > threshold {
            1.0
        } else if a < -threshold {
            -1.0
        } else {
            continue;
        };
        if sign == 0.0 {
            sign = s;
        }
        if state != 0.0 && s != state {
            crossings.push(t[i]);
        }
        state = s;
    }
    let ay_level_g = trace.get(ch::AY_G).map(|ay| {
        let mut abs: Vec<f64> = ay.iter().map(|v| v.abs()).collect();
        abs.sort_by(f64::total_cmp);
        abs[(abs.len() * 95 / 100).min(abs.len() - 1)]
    });
    let shape = |kind, freq_hz| RunShape {
        kind,
        speed_kph,
        sign,
        freq_hz,
        ay_level_g,
    };
    match crossings.len() {
        0 => Ok(shape(ManoeuvreKind::RampSteer, None)),
        1..=3 => Ok(shape(ManoeuvreKind::SineWithDwell, None)),
        n => {
            let gaps: Vec<f64> = crossings.windows(2).map(|w| w[1] - w[0]).collect();
            let third = (gaps.len() / 3).max(1);
            let mean = |g: &[f64]| g.iter().sum::<f64>() / g.len() as f64;
            let first = mean(&gaps[..third]);
            let last = mean(&gaps[gaps.len() - third..]);
            if first / last > 1.6 {
                Ok(shape(ManoeuvreKind::FrequencySweep, None))
            } else {
                let mut sorted = gaps.clone();
                sorted.sort_by(f64::total_cmp);
                let half_period = sorted[sorted.len() / 2];
                debug_assert!(n >= 4);
                Ok(shape(ManoeuvreKind::Weave, Some(0.5 / half_period)))
            }
        }
    }
}

/// Speed difference within which a run belongs to a case [km/h].
const SPEED_MATCH_KPH: f64 = 3.0;
/// Relative weave-frequency difference within which a run belongs to a case.
const FREQ_MATCH: f64 = 0.2;

/// The plan cases a run may belong to, best first: same manoeuvre, speed within 3 km/h, same
/// direction (ramps, SWD), weave frequency within 20 %; ordered by how near the case's target
/// lateral acceleration is to the run's (the levels of weaves and sweeps). The cases of an SWD
/// series differ by amplitude, which only the simulation knows ("A" comes from the ramp
/// pre-event): [`choose_case`] picks among them.
pub fn match_cases(
    plan: &TestPlan,
    shape: &RunShape,
    label: &str,
) -> Result<Vec<CaseInfo>, CorrelationError> {
    let cases = expand(plan);
    let group_of = |c: &CaseInfo| plan.groups.iter().find(|g| g.id() == c.group);
    let target_ay = |c: &CaseInfo| match group_of(c) {
        Some(CaseGroup::Weave(w)) => Some(w.amplitude.target_ay_g),
        Some(CaseGroup::FrequencySweep(s)) => Some(s.amplitude.target_ay_g),
        _ => None,
    };
    let weave_freq = |c: &CaseInfo| match group_of(c) {
        Some(CaseGroup::Weave(w)) => Some(w.freq_hz),
        _ => None,
    };
    let same_kind: Vec<&CaseInfo> = cases.iter().filter(|c| c.kind == shape.kind).collect();
    let fits = |c: &&CaseInfo| {
        (c.speed_kph - shape.speed_kph).abs() <= SPEED_MATCH_KPH
            && match shape.kind {
                ManoeuvreKind::RampSteer | ManoeuvreKind::SineWithDwell => c.sign == shape.sign,
                ManoeuvreKind::Weave => match (weave_freq(c), shape.freq_hz) {
                    (Some(f_case), Some(f)) => (f - f_case).abs() <= FREQ_MATCH * f_case,
                    _ => false,
                },
                ManoeuvreKind::FrequencySweep => true,
            }
    };
    let mut candidates: Vec<CaseInfo> = same_kind.iter().copied().filter(fits).cloned().collect();
    if let Some(level) = shape.ay_level_g {
        let distance = |c: &CaseInfo| target_ay(c).map_or(0.0, |t| (t - level).abs());
        candidates.sort_by(|a, b| distance(a).total_cmp(&distance(b)));
    }
    if candidates.is_empty() {
        return Err(CorrelationError::NoMatch {
            label: label.to_owned(),
            what: describe(shape),
            kind: shape.kind.name().to_owned(),
            candidates: if same_kind.is_empty() {
                "none".to_owned()
            } else {
                same_kind
                    .iter()
                    .map(|c| c.id.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            },
        });
    }
    if shape.kind != ManoeuvreKind::SineWithDwell {
        candidates.truncate(1);
    }
    Ok(candidates)
}

/// The largest |SWA| of a trace [deg].
fn peak_swa_deg(trace: &Trace) -> f64 {
    trace
        .get(ch::SWA_DEG)
        .map_or(0.0, |s| s.iter().fold(0.0_f64, |m, v| m.max(v.abs())))
}

/// Of the candidate cases, the one whose simulated peak steering-wheel angle is nearest the
/// measured run's (the amplitude of an SWD series); the first when only one ran.
pub fn choose_case<'a>(
    measured: &Trace,
    candidates: &'a [CaseInfo],
    simulated: &BTreeMap<String, Result<std::sync::Arc<Trace>, String>>,
) -> &'a CaseInfo {
    let peak = peak_swa_deg(measured);
    candidates
        .iter()
        .filter_map(|c| match simulated.get(&c.id) {
            Some(Ok(t)) => Some((c, (peak_swa_deg(t) - peak).abs())),
            _ => None,
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map_or(&candidates[0], |(c, _)| c)
}

fn describe(shape: &RunShape) -> String {
    let mut text = format!(
        "a {} at {:.1} km/h, first steer {}",
        shape.kind.name(),
        shape.speed_kph,
        if shape.sign >= 0.0 { "left" } else { "right" }
    );
    if let Some(f) = shape.freq_hz {
        text.push_str(&format!(", {f:.3} Hz"));
    }
    if let Some(ay) = shape.ay_level_g {
        text.push_str(&format!(", |ay| p95 {ay:.3} g"));
    }
    text
}

/// The extraction parameters of a plan case.
pub fn case_params(plan: &TestPlan, case: &CaseInfo) -> RunParams {
    let group = plan.groups.iter().find(|g| g.id() == case.group);
    RunParams {
        kind: case.kind,
        speed_kph: Some(case.speed_kph),
        freq_hz: match group {
            Some(CaseGroup::Weave(w)) => w.freq_hz,
            _ => 0.0,
        },
        sweep_end_hz: match group {
            Some(CaseGroup::FrequencySweep(s)) => s.end_hz,
            _ => 0.0,
        },
        sign: case.sign,
    }
}

/// One metric of a correlated run. `difference` = simulated − measured, `relative` = the
/// difference over |measured| (none when measured is 0 or either side is refused).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MetricCorrelation {
    pub id: String,
    pub name: String,
    pub unit: String,
    pub simulated: Option<f64>,
    pub measured: Option<f64>,
    pub difference: Option<f64>,
    pub relative: Option<f64>,
    /// Why a side has no value (`"simulated: …"`, `"measured: …"`).
    pub refused: Option<String>,
}

/// A measured run against its simulated case.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RunCorrelation {
    pub measured: String,
    pub case: String,
    pub manoeuvre: String,
    pub speed_kph: f64,
    pub metrics: Vec<MetricCorrelation>,
    /// RMS of the relative differences over the metrics with both values.
    pub rms_relative: Option<f64>,
    /// What conditioning did to the measured run (offsets removed, resampling, notes); `None`
    /// for a sine with dwell (its own FMVSS processing) or when it could not be conditioned
    /// (then every measured metric is refused with the reason).
    pub measured_conditioning: Option<Conditioning>,
}

/// Compares the metrics of a measured run with those of its simulated case, both conditioned
/// alike and extracted with the case's parameters.
pub fn compare(
    label: &str,
    case: &CaseInfo,
    params: &RunParams,
    simulated: &Trace,
    measured: &Trace,
    metric_options: &MetricOptions,
) -> RunCorrelation {
    let (sim, _) = conditioned_metrics(simulated, params, metric_options);
    let (meas, measured_conditioning) = conditioned_metrics(measured, params, metric_options);
    let none = BTreeMap::new();
    let sim_rows = report_metrics(&sim, &none);
    let meas_rows = report_metrics(&meas, &none);
    let mut metrics = Vec::new();
    for (s, m) in sim_rows.iter().zip(&meas_rows) {
        if !sim.contains_key(s.id.as_str()) && !meas.contains_key(m.id.as_str()) {
            continue;
        }
        metrics.push(metric_row(s, m));
    }
    let rel: Vec<f64> = metrics.iter().filter_map(|m| m.relative).collect();
    let rms_relative = (!rel.is_empty())
        .then(|| (rel.iter().map(|r| r * r).sum::<f64>() / rel.len() as f64).sqrt());
    RunCorrelation {
        measured: label.to_owned(),
        case: case.id.clone(),
        manoeuvre: case.kind.name().to_owned(),
        speed_kph: case.speed_kph,
        metrics,
        rms_relative,
        measured_conditioning: measured_conditioning.ok().flatten(),
    }
}

fn metric_row(s: &MetricResult, m: &MetricResult) -> MetricCorrelation {
    let difference = match (s.value, m.value) {
        (Some(a), Some(b)) => Some(a - b),
        _ => None,
    };
    let relative = match (difference, m.value) {
        (Some(d), Some(b)) if b != 0.0 => Some(d / b.abs()),
        (Some(0.0), Some(_)) => Some(0.0),
        _ => None,
    };
    let refused = match (&s.refused, &m.refused) {
        (Some(a), Some(b)) => Some(format!("simulated: {a}; measured: {b}")),
        (Some(a), None) => Some(format!("simulated: {a}")),
        (None, Some(b)) => Some(format!("measured: {b}")),
        (None, None) => None,
    };
    MetricCorrelation {
        id: s.id.clone(),
        name: s.name.clone(),
        unit: s.unit.clone(),
        simulated: s.value,
        measured: m.value,
        difference,
        relative,
        refused,
    }
}

/// The cases a measured run may belong to: the named one, or those [`classify`] and
/// [`match_cases`] find.
pub fn find_cases(
    plan: &TestPlan,
    measured: &Trace,
    named: Option<&str>,
    label: &str,
) -> Result<Vec<CaseInfo>, CorrelationError> {
    match named {
        Some(id) => {
            let cases = expand(plan);
            match cases.iter().find(|c| c.id == id) {
                Some(c) => Ok(vec![c.clone()]),
                None => Err(CorrelationError::UnknownCase {
                    label: label.to_owned(),
                    id: id.to_owned(),
                    known: cases
                        .iter()
                        .map(|c| c.id.as_str())
                        .collect::<Vec<_>>()
                        .join(", "),
                }),
            }
        }
        None => match_cases(plan, &classify(measured, label)?, label),
    }
}

/// Simulates the plan cases of `cases` (their groups, pre-events included) and returns each
/// case's trace, or why it failed.
pub fn simulate_cases(
    model: &Model,
    setup: &Setup,
    cases: &[CaseInfo],
    cancel: &Cancel,
) -> BTreeMap<String, Result<std::sync::Arc<Trace>, String>> {
    let mut groups: Vec<String> = cases.iter().map(|c| c.group.clone()).collect();
    groups.sort();
    groups.dedup();
    // Every channel: the comparison and its plots read the diagnostics too.
    let (runs, _) = run_plan(
        model,
        &setup.test_plan,
        Some(&groups),
        Channels::All,
        cancel,
        &|_| {},
    );
    let mut out = BTreeMap::new();
    for case in cases {
        let result = match runs.iter().find(|r| r.info.id == case.id) {
            Some(run) => run.result.clone().map_err(|e| e.to_string()),
            None => Err("the case did not run".to_owned()),
        };
        out.insert(case.id.clone(), result);
    }
    out
}

/// The RMS of the relative differences over every metric of every run with both values.
pub fn overall_rms(runs: &[RunCorrelation]) -> Option<f64> {
    let rel: Vec<f64> = runs
        .iter()
        .flat_map(|r| r.metrics.iter().filter_map(|m| m.relative))
        .collect();
    (!rel.is_empty()).then(|| (rel.iter().map(|r| r * r).sum::<f64>() / rel.len() as f64).sqrt())
}
