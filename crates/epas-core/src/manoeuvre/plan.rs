//! Runs a test plan: expands the case groups, runs the ramp pre-events, derives the amplitudes
//! (SWA for a target ay, FMVSS "A"), runs the dependent cases in parallel, and returns the
//! outcomes in plan order so the result is deterministic whatever the thread count.

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use super::inputs::{Ramp, SineWithDwell, Sweep, Weave};
use crate::metrics::fmvss::fmvss_a_deg;
use crate::setup::limits::MAX_SWD_RUNS;
use crate::setup::{AmplitudeSpec, CaseGroup, RampSpec, SwdSeries, SwdSpec, TestPlan};
use crate::sim::engine::{
    Channels, Model, RunSpec, SettledStart, SpeedMode, settle, settle_steps, simulate_from,
};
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

/// Runs the whole plan, each trace keeping `channels`. `on_case` is called (from worker
/// threads) as each case finishes.
pub fn run_plan(
    model: &Model,
    plan: &TestPlan,
    only_groups: Option<&[String]>,
    channels: Channels,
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
        channels,
    };
    let finish_as = |info: &CaseInfo, amplitude: Option<f64>, r: Result<Trace, CaseError>| {
        let run = CaseRun {
            info: info.clone(),
            amplitude_deg: amplitude,
            result: r.map(Arc::new),
        };
        on_case(&run);
        run
    };
    let finish = |info: &CaseInfo, amplitude: Option<f64>, r: Result<Trace, String>| {
        finish_as(info, amplitude, r.map_err(CaseError::Failed))
    };

    // Stage 0: the straight-ahead settle every case starts with, once per speed.
    let settles = Settles::new(model, plan, &cases, &wanted, &run_spec);

    // Stage 1: ramps.
    let ramps: Vec<&CaseInfo> = cases
        .iter()
        .filter(|c| c.kind == ManoeuvreKind::RampSteer && wanted[c.group_index])
        .collect();
    let ramp_runs: Vec<CaseRun> = queue_map(&ramps, &|c: &&CaseInfo| {
        let c = *c;
        let CaseGroup::RampSteer(spec) = &plan.groups[c.group_index] else {
            return finish(c, None, Err("internal: not a ramp".into()));
        };
        let mut input = ramp_input(spec, c.sign);
        let spec = run_spec(c.speed_kph, SpeedMode::Hold);
        let r = simulate_from(model, &spec, &mut input, settles.at(c.speed_kph))
            .map_err(|e| e.to_string());
        let amplitude = input.stopped_at().map(|(_, a)| a.abs().to_degrees());
        finish(c, amplitude, r)
    });
    let ramp_traces = |group: &str| -> Vec<&Trace> {
        ramp_runs
            .iter()
            .filter(|r| r.info.group == group)
            // A failed ramp keeps its error in its CaseRun; "A" and the amplitudes that need it
            // are then refused ("no ramp runs"), naming the group that needs them.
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
    let mut others: Vec<(usize, CaseRun)> = queue_map(&rest, &|c: &&CaseInfo| {
        let c = *c;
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
                    }
                    .input();
                    let r = simulate_from(
                        model,
                        &RunSpec {
                            record_interval_s: Some(s.record_interval_s),
                            ..run_spec(c.speed_kph, SpeedMode::Hold)
                        },
                        &mut input,
                        settles.at(c.speed_kph),
                    );
                    finish(c, Some(a), r.map_err(|e| e.to_string()))
                }
            },
            CaseGroup::Weave(s) => match amplitude_for(&s.amplitude) {
                Err(e) => finish(c, None, Err(e)),
                Ok(a0) => {
                    let (a, r) = run_weave(
                        model,
                        s,
                        a0,
                        &run_spec(c.speed_kph, SpeedMode::Hold),
                        settles.at(c.speed_kph),
                    );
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
                    let series = swd_multipliers(s, a);
                    if let Err(e) = series {
                        finish(c, Some(m * a), Err(e))
                    } else if !series.iter().flatten().any(|x| (x - m).abs() < 1e-9)
                        && s.series == SwdSeries::Seed
                    {
                        finish_as(
                            c,
                            Some(m * a),
                            Err(CaseError::Skipped(format!(
                                "{m}·A = {:.1}° exceeds the {}° stop",
                                m * a,
                                s.stop_at_deg
                            ))),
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
                        let spec = run_spec(c.speed_kph, SpeedMode::CoastFrom { t_s: s.settle_s });
                        finish(
                            c,
                            Some(m * a),
                            simulate_from(model, &spec, &mut input, settles.at(c.speed_kph))
                                .map_err(|e| e.to_string()),
                        )
                    }
                }
            },
            CaseGroup::RampSteer(_) => finish(c, None, Err("internal: ramp in stage 3".into())),
        };
        (order, run)
    });
    others.sort_by_key(|(order, _)| *order);
    let mut all: Vec<CaseRun> = ramp_runs;
    all.extend(others.into_iter().map(|(_, r)| r));
    let position = |id: &str| cases.iter().position(|c| c.id == id).unwrap_or(usize::MAX);
    all.sort_by_key(|r| position(&r.info.id));
    (all, pre)
}

/// Maps `f` over `items` on the pool's workers, each taking the next item from one shared queue
/// in the items' order, and returns the results in that order whatever worker ran them. With
/// the items longest first this is the longest-processing-time schedule. A plain `par_iter`
/// is not: it splits the slice into contiguous pieces up front, so one worker ran all eight
/// ramps while the other waited, and one got the sweeps while the other ran the short SWDs
/// and then idled at the end (75 ms of 650 on the default plan).
pub fn queue_map<T: Sync, R: Send>(items: &[T], f: &(dyn Fn(&T) -> R + Sync)) -> Vec<R> {
    let next = AtomicUsize::new(0);
    let workers = rayon::current_num_threads().clamp(1, items.len().max(1));
    let mut done: Vec<(usize, R)> = (0..workers)
        .into_par_iter()
        .with_max_len(1)
        .flat_map_iter(|_| {
            let mut mine = Vec::new();
            loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(item) = items.get(i) else { break };
                mine.push((i, f(item)));
            }
            mine
        })
        .collect();
    done.sort_by_key(|(i, _)| *i);
    done.into_iter().map(|(_, r)| r).collect()
}

/// The shared settles of a plan's runs: per speed, the longest straight-ahead start that every
/// wanted case at that speed begins with (its `settle_s`, and for a sine with dwell the steps
/// before it coasts). A speed whose settle fails has none; its cases then run from rest and
/// report the failure themselves.
struct Settles<'m>(Vec<SettledStart<'m>>);

impl<'m> Settles<'m> {
    fn new(
        model: &'m Model,
        plan: &TestPlan,
        cases: &[CaseInfo],
        wanted: &[bool],
        run_spec: &(dyn Fn(f64, SpeedMode) -> RunSpec + Sync),
    ) -> Self {
        let h = model.options().step_s;
        let mut per_speed: Vec<(f64, usize)> = Vec::new();
        for c in cases.iter().filter(|c| wanted[c.group_index]) {
            let steps = match &plan.groups[c.group_index] {
                CaseGroup::RampSteer(s) => settle_steps(h, s.settle_s, None),
                CaseGroup::FrequencySweep(s) => settle_steps(h, s.settle_s, None),
                CaseGroup::Weave(s) => settle_steps(h, s.settle_s, None),
                CaseGroup::SineWithDwell(s) => settle_steps(h, s.settle_s, Some(s.settle_s)),
            };
            match per_speed
                .iter_mut()
                .find(|(v, _)| v.to_bits() == c.speed_kph.to_bits())
            {
                Some((_, n)) => *n = (*n).min(steps),
                None => per_speed.push((c.speed_kph, steps)),
            }
        }
        Self(
            per_speed
                .par_iter()
                .filter(|(_, steps)| *steps > 0)
                .filter_map(|&(speed, steps)| {
                    settle(model, &run_spec(speed, SpeedMode::Hold), steps).ok()
                })
                .collect(),
        )
    }

    /// The settle at `speed_kph`, if there is one.
    fn at(&self, speed_kph: f64) -> Option<&SettledStart<'m>> {
        self.0
            .iter()
            .find(|s| s.speed_kph().to_bits() == speed_kph.to_bits())
    }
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
    start: Option<&SettledStart<'_>>,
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
    // The pilot is read for its peak ay only, then dropped.
    let pilot_run = RunSpec {
        channels: Channels::Required,
        ..run.clone()
    };
    for _ in 0..s.amplitude.correct_iterations {
        let trace = match simulate_from(
            model,
            &pilot_run,
            &mut weave(amplitude, pilot_cycles),
            start,
        ) {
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
    let trace = match simulate_from(model, run, &mut weave(amplitude, s.cycles), start) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::setup::Direction;

    fn full_series() -> SwdSpec {
        SwdSpec {
            id: "SWD".into(),
            speed_kph: 80.0,
            freq_hz: 0.7,
            dwell_s: 0.5,
            first_direction: Direction::Left,
            series: SwdSeries::Fmvss126Full,
            multipliers: Vec::new(),
            stop_at_deg: 270.0,
            reference_from: "RS-080".into(),
            settle_s: 2.0,
            after_s: 2.3,
        }
    }

    /// The second worker must take item 1 while the first is still on item 0: a contiguous split
    /// of the slice (what `par_iter` does) would give it item n/2 instead, and item 0 waits for
    /// item 1 in vain here. The results come back in item order.
    #[test]
    fn queue_map_hands_out_items_in_order_and_returns_them_in_order() {
        use std::sync::Mutex;
        use std::time::{Duration, Instant};
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .expect("a pool");
        let started = Mutex::new(Vec::new());
        let items: Vec<usize> = (0..12).collect();
        let item_1_ran_beside_item_0 = std::sync::atomic::AtomicBool::new(false);
        let out = pool.install(|| {
            queue_map(&items, &|&i: &usize| {
                started.lock().expect("not poisoned").push(i);
                if i == 0 {
                    let deadline = Instant::now() + Duration::from_secs(10);
                    while Instant::now() < deadline {
                        if started.lock().expect("not poisoned").contains(&1) {
                            item_1_ran_beside_item_0.store(true, Ordering::Relaxed);
                            break;
                        }
                        std::thread::sleep(Duration::from_millis(1));
                    }
                }
                i * 10
            })
        });
        assert!(item_1_ran_beside_item_0.load(Ordering::Relaxed));
        assert_eq!(out, (0..12).map(|i| i * 10).collect::<Vec<_>>());
        let mut seen = started.into_inner().expect("not poisoned");
        seen.sort_unstable();
        assert_eq!(seen, items, "every item exactly once");
        assert!(queue_map(&[] as &[usize], &|&i: &usize| i).is_empty());
    }

    #[test]
    fn the_full_fmvss_series_steps_by_half_an_a_to_the_final_angle() {
        // A = 27°: 6.5·A = 175.5° < 270°, so the series ends at 270° = 10·A after 1.5…9.5·A.
        let m = swd_multipliers(&full_series(), 27.0).expect("a car's A");
        let expected: Vec<f64> = (0..17)
            .map(|k| 1.5 + 0.5 * k as f64)
            .chain([10.0])
            .collect();
        assert_eq!(m, expected);
        // A = 25°: 10.5·A = 262.5° is the last step below 270° = 10.8·A.
        let m = swd_multipliers(&full_series(), 25.0).expect("a car's A");
        assert_eq!(m.len(), 20);
        assert_eq!(m[18], 10.5);
        assert!((m[19] - 10.8).abs() < 1e-12);
    }

    #[test]
    fn an_a_no_car_has_is_refused_instead_of_looping() {
        for a in [0.0, -5.0, f64::NAN, f64::INFINITY] {
            let e = swd_multipliers(&full_series(), a).expect_err("refused");
            assert!(e.contains("expected a positive angle"), "{a}: {e}");
        }
        // 1e-9° would need 1.35e11 runs: refused by the count, not run.
        let e = swd_multipliers(&full_series(), 1e-9).expect_err("refused");
        assert!(e.contains("at most 200"), "{e}");
    }
}
