//! One evaluation of a setup: run the test plan, extract the metrics, compare them with the
//! targets and compute the cost J (seed eq. 4). This is the function the CLI, the GUI and the
//! optimiser all call.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;

use crate::manoeuvre::plan::{
    CaseError, CaseInfo, CaseRun, ManoeuvreKind, PreEvents, expand, run_plan,
};
use crate::metrics::catalogue::{
    CATALOGUE, Extracted, SwdRun, SweepEstimator, gain_linearity, ramp_metrics, swd_metrics,
    sweep_metrics, weave_metrics,
};
use crate::metrics::realism::{RealismReport, realism_report};
use crate::metrics::refusal::Refusal;
use crate::metrics::report::decide_within;
pub use crate::metrics::report::{Censored, MetricResult, MetricValue, TargetRange};
use crate::metrics::smoothness::{Smoothness, SmoothnessSpec, check_case};
use crate::metrics::swd_profile::SteerDirection;
use crate::setup::{CaseGroup, Setup, Target, TestPlan};
pub use crate::sim::Cancel;
use crate::sim::Trace;
pub use crate::sim::engine::Channels;
use crate::sim::engine::Model;

/// What happened to one case of the plan.
#[derive(Debug, Clone, Serialize)]
pub struct CaseOutcome {
    pub id: String,
    pub manoeuvre: String,
    pub speed_kph: f64,
    pub ok: bool,
    pub error: Option<String>,
    /// The loop-smoothness verdict on the run (docs/model.md §6.3b); `None` when there is no trace.
    /// `ok` stays about the simulation: a run that ripples is still a run, but the metrics read
    /// from it are refused with the verdict's reason.
    pub smoothness: Option<Smoothness>,
    /// The recorded run (absent when the case failed). Shared, so the GUI can keep it cheaply.
    #[serde(skip)]
    pub trace: Option<Arc<Trace>>,
}

/// The whole result of one evaluation.
#[derive(Debug, Clone, Serialize)]
pub struct Evaluation {
    pub preset: String,
    /// Cost J over the metrics that have targets; `None` when a weighted metric was refused.
    pub cost: Option<f64>,
    pub metrics: Vec<MetricResult>,
    pub cases: Vec<CaseOutcome>,
    /// The metrics against the fixed realism ranges of docs/metrics.md §5.4 (not the targets).
    pub realism: RealismReport,
    pub timing: Timing,
}

/// Wall time of the evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Timing {
    pub wall_ms: f64,
}

/// Progress reported while an evaluation runs (one event per finished case).
#[derive(Debug, Clone, PartialEq)]
pub enum Progress {
    CaseFinished {
        id: String,
        ok: bool,
        done: usize,
        total: usize,
    },
}

/// Why an evaluation did not produce a result at all (single case failures are reported per case).
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    #[error("evaluation cancelled")]
    Cancelled,
    #[error("test plan: {0}")]
    Plan(String),
    #[error("model: {0}")]
    Model(#[from] crate::sim::engine::ModelError),
}

/// The evaluation a study, sensitivity or robustness run calls: [`evaluate`] by default,
/// another function in tests (e.g. the GUI's synthetic evaluator). It lives here, with the
/// evaluation it stands for, so the optimisers below it share it without reaching into each
/// other (the studies' robust tuning and the robustness run both take one).
pub type Evaluator<'a> = &'a (
        dyn Fn(&Setup, &EvalOptions, &(dyn Fn(Progress) + Sync)) -> Result<Evaluation, EvalError>
            + Sync
    );

/// How to run an evaluation.
#[derive(Debug, Clone, Default)]
pub struct EvalOptions {
    /// Cooperative cancellation; checked between cases and inside long simulations.
    pub cancel: Cancel,
    /// Run only these case groups (by group id, e.g. "OC-100-ay3"), plus the pre-events they
    /// need. `None` runs the whole plan. Metrics whose cases did not run are refused.
    pub only_groups: Option<Vec<String>>,
    /// Folder that relative `.tir` paths in the preset are resolved against.
    pub base_dir: Option<PathBuf>,
    /// Which channels the cases' traces keep: [`Channels::Required`] where only the metrics
    /// and the cost are wanted (they read nothing else), [`Channels::All`] where the traces
    /// are shown or exported.
    pub channels: Channels,
}

/// The groups the GUI runs first: the nominal ramp and on-centre weave.
pub const QUICK_GROUPS: [&str; 2] = ["RS-100", "OC-100-ay3"];

/// Runs the test plan of `setup` and extracts every metric. `progress` is called from worker
/// threads as each case finishes.
pub fn evaluate(
    setup: &Setup,
    options: &EvalOptions,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Evaluation, EvalError> {
    let started = Instant::now();
    let model = Model::new(setup, options.base_dir.as_deref())?;
    let only = options.only_groups.as_deref();
    let total = expand(&setup.test_plan)
        .iter()
        .filter(|c| only.is_none_or(|o| o.contains(&c.group)) || needed_by(setup, only, &c.group))
        .count();
    // The count and its report under one lock: with a bare atomic, two cases finishing
    // together could report 8/46 before 7/46.
    let done = Mutex::new(0usize);
    let on_case = |run: &CaseRun| {
        // A poisoned count means a progress callback panicked; that panic is the report.
        let Ok(mut count) = done.lock() else { return };
        *count += 1;
        let n = *count;
        progress(Progress::CaseFinished {
            id: run.info.id.clone(),
            ok: run.result.is_ok(),
            done: n,
            // The full FMVSS series only knows its length once "A" is known.
            total: total.max(n),
        });
    };
    let (runs, pre) = run_plan(
        &model,
        &setup.test_plan,
        only,
        options.channels,
        &options.cancel,
        &on_case,
    );
    if options.cancel.is_cancelled() {
        return Err(EvalError::Cancelled);
    }
    let smoothness = check_smoothness(&setup.test_plan, &runs);
    let extracted = extract_nominal(setup, &runs, &pre, &smoothness);
    let metrics = report_metrics(&extracted, &setup.targets);
    let cost = cost_j(&metrics, &setup.targets);
    let cases = runs
        .into_iter()
        .zip(smoothness)
        .map(|(r, smoothness)| CaseOutcome {
            id: r.info.id.clone(),
            manoeuvre: r.info.kind.name().to_string(),
            speed_kph: r.info.speed_kph,
            ok: r.result.is_ok(),
            error: r.result.as_ref().err().map(ToString::to_string),
            smoothness,
            // The error went into `error` just above; the outcome keeps the trace or none.
            trace: r.result.ok(),
        })
        .collect();
    Ok(Evaluation {
        preset: setup.name.clone(),
        cost,
        realism: realism_report(&metrics),
        metrics,
        cases,
        timing: Timing {
            wall_ms: started.elapsed().as_secs_f64() * 1e3,
        },
    })
}

/// How the loop-smoothness check reads a case of `plan` (docs/model.md §6.3b); `None` when its
/// group is not in the plan.
pub fn smoothness_spec(plan: &TestPlan, info: &CaseInfo) -> Option<SmoothnessSpec> {
    let group = plan.groups.iter().find(|g| g.id() == info.group)?;
    Some(match group {
        CaseGroup::RampSteer(_) => SmoothnessSpec::Ramp,
        CaseGroup::FrequencySweep(s) => SmoothnessSpec::Sweep {
            end_hz: s.end_hz.max(s.start_hz),
        },
        CaseGroup::Weave(s) => SmoothnessSpec::Weave { freq_hz: s.freq_hz },
        CaseGroup::SineWithDwell(s) => SmoothnessSpec::SineWithDwell {
            freq_hz: s.freq_hz,
            direction: if info.sign >= 0.0 {
                SteerDirection::Left
            } else {
                SteerDirection::Right
            },
        },
    })
}

/// The loop-smoothness verdict on every run that has a trace, in the order of `runs` (`None`
/// for a run without a trace or outside the plan). The runs are independent, so they are
/// checked in parallel.
pub fn check_smoothness(plan: &TestPlan, runs: &[CaseRun]) -> Vec<Option<Smoothness>> {
    runs.par_iter()
        .map(|r| {
            let trace = r.result.as_ref().ok()?;
            Some(check_case(smoothness_spec(plan, &r.info)?, trace))
        })
        .collect()
}

/// True when `group` is a ramp some requested group takes its amplitude from.
fn needed_by(setup: &Setup, only: Option<&[String]>, group: &str) -> bool {
    let Some(only) = only else { return true };
    setup
        .test_plan
        .groups
        .iter()
        .filter(|g| only.iter().any(|o| o == g.id()))
        .any(|g| match g {
            CaseGroup::FrequencySweep(s) => s.amplitude.from == group,
            CaseGroup::Weave(s) => s.amplitude.from == group,
            CaseGroup::SineWithDwell(s) => s.reference_from == group,
            CaseGroup::RampSteer(_) => false,
        })
}

/// Nominal cases of the catalogue (docs/metrics.md §4–5).
const NOMINAL_WEAVE: &str = "OC-100-ay3";
const NOMINAL_RAMP: &str = "RS-100";
const NOMINAL_SWEEP: &str = "FS-100-ay3";
const REFERENCE_RAMP: &str = "RS-080";
const LINEARITY_HIGH: &str = "OC-100-ay4";
const LINEARITY_LOW: &str = "OC-100-ay2";

/// The extracted metrics by id: a value (possibly censored, with details) or a refusal.
pub type ExtractedMap = BTreeMap<&'static str, Result<MetricValue, Refusal>>;

/// Extracts all 32 metrics from the plan's runs. `smoothness` holds the loop-smoothness verdict
/// of each run (same order as `runs`, see [`check_smoothness`]): a metric read from a run that
/// failed it is refused with its reason, e.g. "case OC-100-ay3: ripple: 14.2 extrema per cycle
/// (allowed 2.5)".
pub fn extract_nominal(
    setup: &Setup,
    runs: &[CaseRun],
    pre: &PreEvents,
    smoothness: &[Option<Smoothness>],
) -> ExtractedMap {
    let rippling = rippling_runs(runs, smoothness);
    let trace_of = |id: &str| -> Result<&Trace, Refusal> {
        match runs.iter().find(|r| r.info.id == id) {
            None => Err(Refusal::new(format!("case {id} was not run"))),
            Some(r) => {
                let trace = r
                    .result
                    .as_deref()
                    .map_err(|e| Refusal::new(format!("case {id} failed: {e}")))?;
                match rippling.iter().find(|(run, _)| run.info.id == id) {
                    Some((_, why)) => Err(why.clone()),
                    None => Ok(trace),
                }
            }
        }
    };
    let all_err = |ids: &[&'static str], e: Refusal| {
        ids.iter()
            .map(|id| (*id, Err(e.clone())))
            .collect::<Vec<_>>()
    };
    let weave_spec = setup.test_plan.groups.iter().find_map(|g| match g {
        CaseGroup::Weave(s) if s.id == NOMINAL_WEAVE => Some(s),
        _ => None,
    });
    // The manoeuvre groups are independent: extract them in parallel (the SWD series and the
    // sweep's four frequency responses are most of the time).
    let ((weave, ramp), (sweep, rest)) = rayon::join(
        || {
            rayon::join(
                || weave_part(&trace_of, &all_err, weave_spec),
                || ramp_part(setup, &trace_of, &all_err),
            )
        },
        || {
            rayon::join(
                || sweep_part(setup, &trace_of, &all_err),
                || fmvss_part(runs, pre, &rippling, &trace_of, &all_err, weave_spec),
            )
        },
    );
    let mut out = ExtractedMap::new();
    for (id, r) in weave.into_iter().chain(ramp).chain(sweep).chain(rest) {
        out.insert(id, r);
    }
    out
}

/// The runs that failed the loop-smoothness check, each with the refusal its metrics get.
fn rippling_runs<'a>(
    runs: &'a [CaseRun],
    smoothness: &[Option<Smoothness>],
) -> Vec<(&'a CaseRun, Refusal)> {
    runs.iter()
        .zip(smoothness)
        .filter_map(|(r, s)| {
            let why = s.as_ref()?.failure()?;
            Some((r, Refusal::new(format!("case {}: {why}", r.info.id))))
        })
        .collect()
}

type TraceOf<'a> = dyn Fn(&str) -> Result<&'a Trace, Refusal> + Sync + 'a;
type AllErr<'a> = dyn Fn(&[&'static str], Refusal) -> Vec<Extracted> + Sync + 'a;

fn weave_part<'a>(
    trace_of: &TraceOf<'a>,
    all_err: &AllErr<'a>,
    weave_spec: Option<&crate::setup::WeaveSpec>,
) -> Vec<Extracted> {
    // On-centre weave.
    const WEAVE_IDS: [&str; 14] = [
        "T1", "T2", "T3", "T4", "T5", "T6", "T7", "T8", "R1", "R2", "R3", "R4", "R6", "R7",
    ];
    match (trace_of(NOMINAL_WEAVE), weave_spec) {
        (Ok(t), Some(s)) => weave_metrics(
            t,
            s.freq_hz,
            Some(s.speed_kph),
            Some(s.amplitude.target_ay_g),
        ),
        (Err(e), _) => all_err(&WEAVE_IDS, e),
        (_, None) => all_err(
            &WEAVE_IDS,
            Refusal::new(format!("the plan has no weave {NOMINAL_WEAVE}")),
        ),
    }
}

fn ramp_part<'a>(setup: &Setup, trace_of: &TraceOf<'a>, all_err: &AllErr<'a>) -> Vec<Extracted> {
    // Ramp steer, both directions.
    let ramp_ids = [format!("{NOMINAL_RAMP}-L"), format!("{NOMINAL_RAMP}-R")];
    let ramps: Result<Vec<&Trace>, Refusal> = ramp_ids.iter().map(|id| trace_of(id)).collect();
    let speed_kph = setup.test_plan.groups.iter().find_map(|g| match g {
        CaseGroup::RampSteer(s) if s.id == NOMINAL_RAMP => Some(s.speed_kph),
        _ => None,
    });
    match ramps {
        Ok(t) => ramp_metrics(&t, &setup.metric_options, speed_kph),
        Err(e) => all_err(&["T9", "T10", "T11", "S1", "S2", "S3"], e),
    }
}

fn sweep_part<'a>(setup: &Setup, trace_of: &TraceOf<'a>, all_err: &AllErr<'a>) -> Vec<Extracted> {
    let speed_kph = setup.test_plan.groups.iter().find_map(|g| match g {
        CaseGroup::FrequencySweep(s) if s.id == NOMINAL_SWEEP => Some(s.speed_kph),
        _ => None,
    });
    match trace_of(NOMINAL_SWEEP) {
        // The simulated record is noise-free and bounded by rest: the ETFE is exact for it.
        Ok(t) => sweep_metrics(t, SweepEstimator::Etfe, speed_kph),
        Err(e) => all_err(&["T12", "R8", "R9", "R10", "R11", "S4", "S5"], e),
    }
}

/// Gain linearity (two weave levels), FMVSS "A" and the SWD series.
fn fmvss_part<'a>(
    runs: &'a [CaseRun],
    pre: &PreEvents,
    rippling: &[(&CaseRun, Refusal)],
    trace_of: &TraceOf<'a>,
    all_err: &AllErr<'a>,
    weave_spec: Option<&crate::setup::WeaveSpec>,
) -> Vec<Extracted> {
    let mut out: Vec<Extracted> = Vec::new();
    let mut put = |list: Vec<Extracted>| out.extend(list);
    // Gain linearity from two weave levels.
    let freq = weave_spec.map_or(0.2, |s| s.freq_hz);
    put(vec![(
        "R5",
        trace_of(LINEARITY_HIGH)
            .and_then(|hi| trace_of(LINEARITY_LOW).and_then(|lo| gain_linearity(hi, lo, freq)))
            .map(MetricValue::from),
    )]);

    // FMVSS 126: "A" and the SWD series. "A" is read from the reference ramps while the plan
    // runs, so a rippling reference ramp refuses it here.
    let rippling_in = |pick: &dyn Fn(&CaseRun) -> bool| {
        rippling
            .iter()
            .find(|(r, _)| pick(r))
            .map(|(_, why)| why.clone())
    };
    let e1 = match rippling_in(&|r| r.info.group == REFERENCE_RAMP) {
        Some(why) => Err(why),
        None => pre
            .fmvss_a_deg
            .iter()
            .find(|(g, _)| g == REFERENCE_RAMP)
            .map(|(_, a)| a.clone().map(MetricValue::from).map_err(Refusal::new))
            .unwrap_or_else(|| {
                Err(Refusal::new(format!(
                    "the plan has no ramp {REFERENCE_RAMP}"
                )))
            }),
    };
    put(vec![("E1", e1)]);
    let swd: Vec<&CaseRun> = runs
        .iter()
        .filter(|r| r.info.kind == ManoeuvreKind::SineWithDwell)
        .collect();
    if swd.is_empty() {
        put(all_err(
            &["E2", "E3", "E4"],
            Refusal::new("no sine-with-dwell case was run"),
        ));
    } else if let Some((failed, why)) = swd.iter().find_map(|r| match &r.result {
        Err(why @ CaseError::Failed(_)) => Some((r, why)),
        Ok(_) | Err(CaseError::Skipped(_)) => None,
    }) {
        put(all_err(
            &["E2", "E3", "E4"],
            Refusal::new(format!("case {} failed: {why}", failed.info.id)),
        ));
    } else if let Some(why) = rippling_in(&|r| r.info.kind == ManoeuvreKind::SineWithDwell) {
        // Only stable runs are checked (a spinning car is a result, not a limit cycle), so any
        // failure here is ripple in a run the series reads.
        put(all_err(&["E2", "E3", "E4"], why));
    } else {
        let series: Vec<SwdRun<'_>> = swd
            .iter()
            .filter_map(|r| {
                r.result.as_ref().ok().map(|t| SwdRun {
                    trace: t,
                    sign: r.info.sign,
                    multiplier: r.info.multiplier,
                })
            })
            .collect();
        put(swd_metrics(&series));
    }
    out
}

/// The report rows in catalogue order, with targets and within flags (a censored value claims
/// only what its bound decides, see [`decide_within`]).
pub fn report_metrics(
    extracted: &ExtractedMap,
    targets: &BTreeMap<String, Target>,
) -> Vec<MetricResult> {
    CATALOGUE
        .iter()
        .map(|def| {
            let r = extracted
                .get(def.id)
                .cloned()
                .unwrap_or_else(|| Err(Refusal::new("not extracted")));
            let r = r.and_then(|v| {
                if v.value.is_finite() {
                    Ok(v)
                } else {
                    Err(Refusal::new(format!("non-finite value {}", v.value)))
                }
            });
            let target = targets.get(def.id);
            let (value, refused) = match r {
                Ok(v) => (Some(v), None),
                Err(e) => (None, Some(e.reason)),
            };
            MetricResult {
                id: def.id.to_string(),
                name: def.name.to_string(),
                unit: def.unit.to_string(),
                value: value.as_ref().map(|v| v.value),
                censored: value.as_ref().and_then(|v| v.censored),
                refused,
                target: target.map(TargetRange::from),
                within: match (&value, target) {
                    (Some(v), Some(t)) => decide_within(v.value, v.censored, t.min, t.max),
                    _ => None,
                },
                details: value
                    .map(|v| {
                        v.details
                            .into_iter()
                            .map(|(k, x)| (k.to_string(), x))
                            .collect()
                    })
                    .unwrap_or_default(),
            }
        })
        .collect()
}

/// Seed eq. 4: J = √((1/n) Σ ω_i ((M_a − M_d)/M_a)²) over the metrics with a target and a
/// positive weight, M_d the middle of the target range. `None` when a weighted metric has no
/// value (a refused metric is infeasible, never zero) or a one-sided target (no middle;
/// validation rejects a weighted one, so this only meets unvalidated setups).
pub fn cost_j(metrics: &[MetricResult], targets: &BTreeMap<String, Target>) -> Option<f64> {
    let mut sum = 0.0;
    let mut n = 0usize;
    for m in metrics {
        let Some(t) = targets.get(&m.id) else {
            continue;
        };
        if t.weight <= 0.0 {
            continue;
        }
        let actual = m.value?;
        if actual.abs() < 1e-12 {
            return None;
        }
        let desired = t.middle()?;
        sum += t.weight * ((actual - desired) / actual).powi(2);
        n += 1;
    }
    (n > 0).then(|| (sum / n as f64).sqrt())
}

/// The case groups a metric is read from (its nominal cases), so a study can run only those.
pub fn groups_for_metric(id: &str) -> Vec<String> {
    let groups: &[&str] = match id {
        "T1" | "T2" | "T3" | "T4" | "T5" | "T6" | "T7" | "T8" | "R1" | "R2" | "R3" | "R4"
        | "R6" | "R7" => &[NOMINAL_WEAVE],
        "T9" | "T10" | "T11" | "S1" | "S2" | "S3" => &[NOMINAL_RAMP],
        "T12" | "R8" | "R9" | "R10" | "R11" | "S4" | "S5" => &[NOMINAL_SWEEP],
        "R5" => &[LINEARITY_HIGH, LINEARITY_LOW],
        "E1" => &[REFERENCE_RAMP],
        "E2" | "E3" | "E4" => &["SWD-L", "SWD-R"],
        _ => &[],
    };
    groups.iter().map(|g| (*g).to_string()).collect()
}

/// The union of the groups of several metrics, in a stable order.
pub fn groups_for_metrics<S: AsRef<str>>(ids: &[S]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for id in ids {
        for g in groups_for_metric(id.as_ref()) {
            if !out.contains(&g) {
                out.push(g);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn targets() -> BTreeMap<String, Target> {
        BTreeMap::from([
            ("T1".to_string(), Target::between(0.8, 1.0, 1.0)),
            ("E2".to_string(), Target::at_most(35.0, 0.0)),
            ("E4".to_string(), Target::at_least(1.83, 0.0)),
        ])
    }

    fn extracted(t1: f64, e2: f64, e4: f64) -> ExtractedMap {
        BTreeMap::from([
            ("T1", Ok(t1.into())),
            ("E2", Ok(e2.into())),
            ("E4", Ok(e4.into())),
        ])
    }

    #[test]
    fn one_sided_targets_report_within_and_stay_out_of_j() {
        let t = targets();
        let metrics = report_metrics(&extracted(1.2, 700.0, 3.2), &t);
        let within = |id: &str| metrics.iter().find(|m| m.id == id).and_then(|m| m.within);
        assert_eq!(within("E2"), Some(false));
        assert_eq!(within("E4"), Some(true));
        // J over the weighted T1 alone: √(((1.2 − 0.9)/1.2)²) = 0.25.
        let j = cost_j(&metrics, &t).expect("J");
        assert!((j - 0.25).abs() < 1e-12, "{j}");
        // A weighted one-sided target (rejected by validation) gives no J rather than a NaN.
        let mut weighted = t.clone();
        weighted.insert("E4".into(), Target::at_least(1.83, 1.0));
        assert_eq!(cost_j(&metrics, &weighted), None);
    }

    #[test]
    fn an_open_side_is_null_in_the_json() {
        let metrics = report_metrics(&extracted(0.9, 12.0, 2.5), &targets());
        let json = serde_json::to_value(&metrics).expect("serialises");
        let target = |id: &str| {
            json.as_array()
                .and_then(|a| a.iter().find(|m| m["id"] == id))
                .map(|m| m["target"].clone())
        };
        assert_eq!(
            target("E2"),
            Some(serde_json::json!({"min": null, "max": 35.0}))
        );
        assert_eq!(
            target("E4"),
            Some(serde_json::json!({"min": 1.83, "max": null}))
        );
        assert_eq!(
            target("T1"),
            Some(serde_json::json!({"min": 0.8, "max": 1.0}))
        );
    }
}
