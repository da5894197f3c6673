//! The cases a test plan expands to (one per ramp direction, per SWD multiplier, one per
//! sweep and weave), what running one produced, and the SWD series FMVSS 126 runs for an "A".

use std::sync::Arc;

use crate::setup::limits::MAX_SWD_RUNS;
use crate::setup::{CaseGroup, SwdSeries, SwdSpec, TestPlan};
use crate::sim::Trace;

/// Which manoeuvre a case is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ManoeuvreKind {
    RampSteer,
    FrequencySweep,
    Weave,
    SineWithDwell,
}

impl ManoeuvreKind {
    /// The plan's name for it.
    pub fn name(self) -> &'static str {
        match self {
            ManoeuvreKind::RampSteer => "ramp_steer",
            ManoeuvreKind::FrequencySweep => "frequency_sweep",
            ManoeuvreKind::Weave => "weave",
            ManoeuvreKind::SineWithDwell => "sine_with_dwell",
        }
    }
}

/// One expanded case, before its amplitude is known.
#[derive(Debug, Clone)]
pub struct CaseInfo {
    pub id: String,
    pub group: String,
    pub kind: ManoeuvreKind,
    pub speed_kph: f64,
    /// Direction sign of the first motion (+1 left).
    pub sign: f64,
    /// SWD multiplier of "A" (SWD cases only).
    pub multiplier: Option<f64>,
    pub(super) group_index: usize,
}

impl CaseInfo {
    /// A case built by hand rather than expanded from a plan, e.g. to run the metric extraction
    /// on traces recorded elsewhere. It belongs to no plan group, so [`run_plan`] (which only
    /// runs the cases it expands itself) never sees it.
    pub fn new(
        id: &str,
        group: &str,
        kind: ManoeuvreKind,
        speed_kph: f64,
        sign: f64,
        multiplier: Option<f64>,
    ) -> Self {
        Self {
            id: id.to_string(),
            group: group.to_string(),
            kind,
            speed_kph,
            sign,
            multiplier,
            group_index: usize::MAX,
        }
    }
}

/// Why a case has no trace.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CaseError {
    /// Not run, by the plan's own rule: the seed SWD series stops at its angle limit. Not a
    /// failure: the metrics read the runs that were made.
    #[error("skipped: {0}")]
    Skipped(String),
    /// Run, or tried, and failed: diverged, refused, or a pre-event it needs is missing.
    #[error("{0}")]
    Failed(String),
}

/// What running one case produced.
#[derive(Debug, Clone)]
pub struct CaseRun {
    pub info: CaseInfo,
    /// SWA amplitude used [deg] (ramps: the angle where the ramp stopped).
    pub amplitude_deg: Option<f64>,
    pub result: Result<Arc<Trace>, CaseError>,
}

/// Expands the plan's groups into cases. SWD groups expand over their multipliers; the seed
/// series' 300° stop and the full FMVSS series need "A", so they are finalised at run time.
pub fn expand(plan: &TestPlan) -> Vec<CaseInfo> {
    let mut out = Vec::new();
    for (gi, group) in plan.groups.iter().enumerate() {
        match group {
            CaseGroup::RampSteer(s) => {
                for d in &s.directions {
                    out.push(CaseInfo {
                        id: format!("{}-{}", s.id, d.letter()),
                        group: s.id.clone(),
                        kind: ManoeuvreKind::RampSteer,
                        speed_kph: s.speed_kph,
                        sign: d.sign(),
                        multiplier: None,
                        group_index: gi,
                    });
                }
            }
            CaseGroup::FrequencySweep(s) => out.push(single(
                gi,
                &s.id,
                ManoeuvreKind::FrequencySweep,
                s.speed_kph,
                s.direction.sign(),
            )),
            CaseGroup::Weave(s) => out.push(single(
                gi,
                &s.id,
                ManoeuvreKind::Weave,
                s.speed_kph,
                s.direction.sign(),
            )),
            CaseGroup::SineWithDwell(s) => {
                for (k, m) in s.multipliers.iter().enumerate() {
                    out.push(CaseInfo {
                        id: format!("{}-{:02}", s.id, k + 1),
                        group: s.id.clone(),
                        kind: ManoeuvreKind::SineWithDwell,
                        speed_kph: s.speed_kph,
                        sign: s.first_direction.sign(),
                        multiplier: Some(*m),
                        group_index: gi,
                    });
                }
            }
        }
    }
    out
}

fn single(gi: usize, id: &str, kind: ManoeuvreKind, speed_kph: f64, sign: f64) -> CaseInfo {
    CaseInfo {
        id: id.to_string(),
        group: id.to_string(),
        kind,
        speed_kph,
        sign,
        multiplier: None,
        group_index: gi,
    }
}

/// The SWD multipliers actually run for a given "A" (docs/metrics.md §3.4). Refuses an "A" that is
/// not a positive finite angle or that would expand the series beyond [`MAX_SWD_RUNS`] runs.
pub fn swd_multipliers(spec: &SwdSpec, a_deg: f64) -> Result<Vec<f64>, String> {
    if !(a_deg.is_finite() && a_deg > 0.0) {
        return Err(format!(
            "FMVSS \"A\" = {a_deg}°: expected a positive angle (SWA at 0.3 g on the reference ramp)"
        ));
    }
    match spec.series {
        SwdSeries::Seed => Ok(spec
            .multipliers
            .iter()
            .copied()
            .filter(|m| m * a_deg <= spec.stop_at_deg + 1e-9)
            .collect()),
        SwdSeries::Fmvss126Full => {
            let final_deg = if 6.5 * a_deg > 300.0 {
                300.0
            } else {
                (6.5 * a_deg).clamp(270.0, 300.0)
            };
            // 1.5·A, 2.0·A, … below the final angle, then the final angle itself.
            let steps = ((final_deg / a_deg - 1.5) / 0.5 - 1e-9).ceil().max(0.0);
            if steps >= MAX_SWD_RUNS as f64 {
                return Err(format!(
                    "FMVSS \"A\" = {a_deg}°: the series to {final_deg}° would need {steps} runs \
                     (at most {MAX_SWD_RUNS}); a car's A is 10–50°"
                ));
            }
            let mut out: Vec<f64> = (0..steps as usize).map(|k| 1.5 + 0.5 * k as f64).collect();
            out.push(final_deg / a_deg);
            Ok(out)
        }
    }
}

/// Replaces the listed multipliers of every `fmvss126_full` SWD group by the series S7.9.4
/// gives for its "A" (when A is known), keeping the plan order.
pub(super) fn expand_full_swd_series(
    plan: &TestPlan,
    cases: Vec<CaseInfo>,
    a_for: &dyn Fn(&str) -> Result<f64, String>,
) -> Vec<CaseInfo> {
    let mut out: Vec<CaseInfo> = Vec::with_capacity(cases.len());
    let mut done: Vec<usize> = Vec::new();
    for c in cases {
        let CaseGroup::SineWithDwell(spec) = &plan.groups[c.group_index] else {
            out.push(c);
            continue;
        };
        let Ok(a) = a_for(&spec.reference_from) else {
            out.push(c);
            continue;
        };
        if spec.series != SwdSeries::Fmvss126Full {
            out.push(c);
            continue;
        }
        if done.contains(&c.group_index) {
            continue;
        }
        // An "A" the series refuses leaves the case as it is: it runs and fails with the reason.
        let Ok(series) = swd_multipliers(spec, a) else {
            out.push(c);
            continue;
        };
        done.push(c.group_index);
        for (k, m) in series.into_iter().enumerate() {
            out.push(CaseInfo {
                id: format!("{}-{:02}", spec.id, k + 1),
                multiplier: Some(m),
                ..c.clone()
            });
        }
    }
    out
}
