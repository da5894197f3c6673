//! Runs a test plan: expands the case groups, runs the ramp pre-events, derives the amplitudes
//! (SWA for a target ay, FMVSS "A"), runs the dependent cases in parallel, and returns the
//! outcomes in plan order so the result is deterministic whatever the thread count.

use std::sync::Arc;

use rayon::prelude::*;

use super::inputs::{Ramp, SineWithDwell, Sweep, Weave};
use crate::metrics::fmvss::fmvss_a_deg;
use crate::setup::{AmplitudeSpec, CaseGroup, RampSpec, SwdSeries, SwdSpec, TestPlan};
use crate::sim::engine::{Model, RunSpec, SpeedMode, simulate};
use crate::sim::{Cancel, Trace, ch};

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
    group_index: usize,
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

/// What running one case produced.
#[derive(Debug, Clone)]
pub struct CaseRun {
    pub info: CaseInfo,
    /// SWA amplitude used [deg] (ramps: the angle where the ramp stopped).
    pub amplitude_deg: Option<f64>,
    pub result: Result<Arc<Trace>, String>,
}

/// Pre-event results other cases and metrics need.
#[derive(Debug, Clone, Default)]
pub struct PreEvents {
    /// FMVSS 126 "A" [deg] per ramp group id, when the ramp reached 0.3 g in both directions.
    pub fmvss_a_deg: Vec<(String, Result<f64, String>)>,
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

/// The SWD multipliers actually run for a given "A" (METRICS.md §3.4).
pub fn swd_multipliers(spec: &SwdSpec, a_deg: f64) -> Vec<f64> {
    match spec.series {
        SwdSeries::Seed => spec
            .multipliers
            .iter()
            .copied()
            .filter(|m| m * a_deg <= spec.stop_at_deg + 1e-9)
            .collect(),
        SwdSeries::Fmvss126Full => {
            let mut out = Vec::new();
            let final_deg = if 6.5 * a_deg > 300.0 {
                300.0
            } else {
                (6.5 * a_deg).clamp(270.0, 300.0)
            };
            let mut m = 1.5;
            while m * a_deg < final_deg - 1e-9 {
                out.push(m);
                m += 0.5;
            }
            out.push(final_deg / a_deg);
            out
        }
    }
}

/// Quasi-steady SWA [deg] at |ay| = `ay_g` on a ramp trace (first passage, interpolated).
pub fn swa_at_ay(trace: &Trace, ay_g: f64) -> Option<f64> {
    let ay = trace.get(ch::AY_G)?;
    let swa = trace.get(ch::SWA_DEG)?;
    for i in 1..ay.len() {
        if ay[i].abs() >= ay_g && ay[i - 1].abs() < ay_g {
            let f = (ay_g - ay[i - 1].abs()) / (ay[i].abs() - ay[i - 1].abs());
            return Some(swa[i - 1].abs() + f * (swa[i].abs() - swa[i - 1].abs()));
        }
    }
    None
}

/// Peak |ay| [g] of a weave between the starts of cycles `from_cycle` and `to_cycle`.
fn weave_peak_ay(
    trace: &Trace,
    settle_s: f64,
    freq_hz: f64,
    from_cycle: u32,
    to_cycle: u32,
) -> f64 {
    let (Some(t), Some(ay)) = (trace.get(ch::T_S), trace.get(ch::AY_G)) else {
        return 0.0;
    };
    let start = settle_s + f64::from(from_cycle) / freq_hz;
    let end = settle_s + f64::from(to_cycle) / freq_hz;
    t.iter()
        .zip(ay)
        .filter(|(ti, _)| **ti >= start && **ti <= end)
        .fold(0.0, |m, (_, a)| m.max(a.abs()))
}

/// Runs the whole plan. `on_case` is called (from worker threads) as each case finishes.
pub fn run_plan(
    model: &Model,
    plan: &TestPlan,
    only_groups: Option<&[String]>,
    cancel: &Cancel,
    on_case: &(dyn Fn(&CaseRun) + Sync),
) -> (Vec<CaseRun>, PreEvents) {
    let cases = expand(plan);
    let wanted = needed_groups(plan, only_groups);
    let run_spec = |speed_kph: f64, mode: SpeedMode| RunSpec {
        speed_kph,
        speed_mode: mode,
        rack_load: crate::sim::engine::RackLoad::Vehicle,
        assist: true,
        cancel: Some(cancel.clone()),
        record_interval_s: None,
    };
    let finish = |info: &CaseInfo, amplitude: Option<f64>, r: Result<Trace, String>| {
        let run = CaseRun {
            info: info.clone(),
            amplitude_deg: amplitude,
            result: r.map(Arc::new),
        };
        on_case(&run);
        run
    };

    // Stage 1: ramps.
    let ramp_runs: Vec<CaseRun> = cases
        .par_iter()
        .filter(|c| c.kind == ManoeuvreKind::RampSteer && wanted[c.group_index])
        .map(|c| {
            let CaseGroup::RampSteer(spec) = &plan.groups[c.group_index] else {
                return finish(c, None, Err("internal: not a ramp".into()));
            };
            let mut input = ramp_input(spec, c.sign);
            let r = simulate(model, &run_spec(c.speed_kph, SpeedMode::Hold), &mut input)
                .map_err(|e| e.to_string());
            let amplitude = input.stopped_at().map(|(_, a)| a.abs().to_degrees());
            finish(c, amplitude, r)
        })
        .collect();
    let ramp_traces = |group: &str| -> Vec<&Trace> {
        ramp_runs
            .iter()
            .filter(|r| r.info.group == group)
            .filter_map(|r| r.result.as_ref().ok().map(|t| t.as_ref()))
            .collect()
    };

    // Stage 2: amplitudes from the pre-events.
    let mut pre = PreEvents::default();
    for g in &plan.groups {
        if let CaseGroup::RampSteer(s) = g {
            let traces = ramp_traces(&s.id);
            let a = if traces.is_empty() {
                Err(format!("ramp {} did not run", s.id))
            } else {
                fmvss_a_deg(&traces).map_err(|r| r.reason)
            };
            pre.fmvss_a_deg.push((s.id.clone(), a));
        }
    }
    let amplitude_for = |spec: &AmplitudeSpec| -> Result<f64, String> {
        let traces = ramp_traces(&spec.from);
        if traces.is_empty() {
            return Err(format!("pre-event {} has no successful run", spec.from));
        }
        let mut sum = 0.0;
        for t in &traces {
            let reached = t
                .get(ch::AY_G)
                .map_or(0.0, |ay| ay.iter().fold(0.0, |m: f64, a| m.max(a.abs())));
            sum += swa_at_ay(t, spec.target_ay_g).ok_or_else(|| {
                format!(
                    "pre-event {} reached only {reached:.3} g; target {:.3} g cannot be reached",
                    spec.from, spec.target_ay_g
                )
            })?;
        }
        Ok(sum / traces.len() as f64)
    };
    let a_for = |group: &str| -> Result<f64, String> {
        pre.fmvss_a_deg
            .iter()
            .find(|(g, _)| g == group)
            .map(|(_, a)| a.clone())
            .unwrap_or_else(|| Err(format!("no ramp group {group}")))
    };

    // The full FMVSS 126 series depends on "A": its runs are expanded now that A is known.
    let cases = expand_full_swd_series(plan, cases, &a_for);

    // Stage 3: everything else, longest first for load balance, reduced in plan order.
    let mut rest: Vec<&CaseInfo> = cases
        .iter()
        .filter(|c| c.kind != ManoeuvreKind::RampSteer && wanted[c.group_index])
        .collect();
    rest.sort_by_key(|c| match c.kind {
        ManoeuvreKind::FrequencySweep => 0,
        ManoeuvreKind::Weave => 1,
        _ => 2,
    });
    let mut others: Vec<(usize, CaseRun)> = rest
        .par_iter()
        .map(|c| {
            let order = cases
                .iter()
                .position(|x| x.id == c.id)
                .unwrap_or(usize::MAX);
            let run = match &plan.groups[c.group_index] {
                CaseGroup::FrequencySweep(s) => match amplitude_for(&s.amplitude) {
                    Err(e) => finish(c, None, Err(e)),
                    Ok(a) => {
                        let mut input = Sweep {
                            amplitude_deg: s.direction.sign() * a,
                            start_hz: s.start_hz,
                            end_hz: s.end_hz,
                            sweep_s: s.sweep_s,
                            taper_s: s.taper_s,
                            settle_s: s.settle_s,
                            rest_s: s.rest_s,
                        };
                        let r = simulate(
                            model,
                            &RunSpec {
                                record_interval_s: Some(s.record_interval_s),
                                ..run_spec(c.speed_kph, SpeedMode::Hold)
                            },
                            &mut input,
                        );
                        finish(c, Some(a), r.map_err(|e| e.to_string()))
                    }
                },
                CaseGroup::Weave(s) => match amplitude_for(&s.amplitude) {
                    Err(e) => finish(c, None, Err(e)),
                    Ok(a0) => {
                        let (a, r) =
                            run_weave(model, s, a0, &run_spec(c.speed_kph, SpeedMode::Hold));
                        finish(c, Some(a), r)
                    }
                },
                CaseGroup::SineWithDwell(s) => match a_for(&s.reference_from) {
                    Err(e) => finish(
                        c,
                        None,
                        Err(format!("FMVSS \"A\" from {}: {e}", s.reference_from)),
                    ),
                    Ok(a) => {
                        let m = c.multiplier.unwrap_or(1.0);
                        if !swd_multipliers(s, a).iter().any(|x| (x - m).abs() < 1e-9)
                            && s.series == SwdSeries::Seed
                        {
                            finish(
                                c,
                                Some(m * a),
                                Err(format!(
                                    "skipped: {m}·A = {:.1}° exceeds the {}° stop",
                                    m * a,
                                    s.stop_at_deg
                                )),
                            )
                        } else {
                            let mut input = SineWithDwell {
                                amplitude_deg: m * a,
                                sign: c.sign,
                                freq_hz: s.freq_hz,
                                dwell_s: s.dwell_s,
                                settle_s: s.settle_s,
                                after_s: s.after_s,
                            };
                            let spec =
                                run_spec(c.speed_kph, SpeedMode::CoastFrom { t_s: s.settle_s });
                            finish(
                                c,
                                Some(m * a),
                                simulate(model, &spec, &mut input).map_err(|e| e.to_string()),
                            )
                        }
                    }
                },
                CaseGroup::RampSteer(_) => finish(c, None, Err("internal: ramp in stage 3".into())),
            };
            (order, run)
        })
        .collect();
    others.sort_by_key(|(order, _)| *order);
    let mut all: Vec<CaseRun> = ramp_runs;
    all.extend(others.into_iter().map(|(_, r)| r));
    let position = |id: &str| cases.iter().position(|c| c.id == id).unwrap_or(usize::MAX);
    all.sort_by_key(|r| position(&r.info.id));
    (all, pre)
}

/// Replaces the listed multipliers of every `fmvss126_full` SWD group by the series S7.9.4
/// gives for its "A" (when A is known), keeping the plan order.
fn expand_full_swd_series(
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
        done.push(c.group_index);
        for (k, m) in swd_multipliers(spec, a).into_iter().enumerate() {
            out.push(CaseInfo {
                id: format!("{}-{:02}", spec.id, k + 1),
                multiplier: Some(m),
                ..c.clone()
            });
        }
    }
    out
}

fn ramp_input(spec: &RampSpec, sign: f64) -> Ramp {
    Ramp::new(
        sign,
        spec.rate_dps,
        spec.settle_s,
        spec.stop_ay_g,
        spec.max_swa_deg,
        spec.hold_s,
    )
}

/// Runs a weave at the amplitude that gives the target peak ay. The ramp's quasi-static first
/// guess is 3–50 % high at 0.2 Hz (lag and friction), so each correction is measured on a short
/// pilot (fade-in plus one full cycle, that one read) instead of a whole weave; the final run
/// is the full weave, and it fails when its error exceeds the spec's tolerance.
fn run_weave(
    model: &Model,
    s: &crate::setup::WeaveSpec,
    first_guess_deg: f64,
    run: &RunSpec,
) -> (f64, Result<Trace, String>) {
    let target = s.amplitude.target_ay_g;
    let weave = |amplitude: f64, cycles: u32| Weave {
        amplitude_deg: s.direction.sign() * amplitude,
        freq_hz: s.freq_hz,
        cycles,
        fade_in_cycles: s.fade_in_cycles,
        settle_s: s.settle_s,
    };
    let mut amplitude = first_guess_deg;
    let pilot_cycles = s.fade_in_cycles + 1;
    for _ in 0..s.amplitude.correct_iterations {
        let trace = match simulate(model, run, &mut weave(amplitude, pilot_cycles)) {
            Ok(t) => t,
            Err(e) => return (amplitude, Err(e.to_string())),
        };
        let achieved = weave_peak_ay(
            &trace,
            s.settle_s,
            s.freq_hz,
            pilot_cycles - 1,
            pilot_cycles,
        );
        if achieved <= 0.0 {
            break;
        }
        let error = (achieved - target) / target;
        if error.abs() <= 0.02 {
            break;
        }
        amplitude *= target / achieved;
    }
    let trace = match simulate(model, run, &mut weave(amplitude, s.cycles)) {
        Ok(t) => t,
        Err(e) => return (amplitude, Err(e.to_string())),
    };
    let achieved = weave_peak_ay(
        &trace,
        s.settle_s,
        s.freq_hz,
        s.fade_in_cycles.max(1),
        s.cycles,
    );
    let error = (achieved - target) / target;
    if error.is_nan() || error.abs() > s.amplitude.tolerance {
        return (
            amplitude,
            Err(format!(
                "weave reached {achieved:.3} g against a target of {target:.3} g (tolerance {:.0} %): the target cannot be reached",
                s.amplitude.tolerance * 100.0
            )),
        );
    }
    (amplitude, Ok(trace))
}

/// Marks the groups to run: the requested ones plus the ramps they depend on.
fn needed_groups(plan: &TestPlan, only: Option<&[String]>) -> Vec<bool> {
    let Some(only) = only else {
        return vec![true; plan.groups.len()];
    };
    let mut wanted: Vec<bool> = plan
        .groups
        .iter()
        .map(|g| only.iter().any(|o| o == g.id()))
        .collect();
    let deps: Vec<String> = plan
        .groups
        .iter()
        .zip(&wanted)
        .filter(|(_, w)| **w)
        .filter_map(|(g, _)| match g {
            CaseGroup::FrequencySweep(s) => Some(s.amplitude.from.clone()),
            CaseGroup::Weave(s) => Some(s.amplitude.from.clone()),
            CaseGroup::SineWithDwell(s) => Some(s.reference_from.clone()),
            CaseGroup::RampSteer(_) => None,
        })
        .collect();
    for (i, g) in plan.groups.iter().enumerate() {
        if deps.iter().any(|d| d == g.id()) {
            wanted[i] = true;
        }
    }
    wanted
}
