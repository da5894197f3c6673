//! The pre-events and what is read from them: FMVSS 126 "A" of each ramp group, the SWA
//! amplitude of a weave or sweep for its target ay, and the weave's amplitude corrected on
//! short pilot runs.

use super::cases::CaseRun;
use crate::manoeuvre::inputs::Weave;
use crate::metrics::fmvss::fmvss_a_deg;
use crate::setup::{AmplitudeSpec, CaseGroup, TestPlan, WeaveSpec};
use crate::sim::engine::{Channels, Model, RunSpec, SettledStart, simulate_from};
use crate::sim::{Trace, ch};

/// Pre-event results other cases and metrics need.
#[derive(Debug, Clone, Default)]
pub struct PreEvents {
    /// FMVSS 126 "A" [deg] per ramp group id, when the ramp reached 0.3 g in both directions.
    pub fmvss_a_deg: Vec<(String, Result<f64, String>)>,
}

/// The traces of the ramps of `group` that ran. A failed ramp keeps its error in its CaseRun;
/// "A" and the amplitudes that need it are then refused ("no ramp runs"), naming the group
/// that needs them.
fn ramp_traces<'r>(ramp_runs: &'r [CaseRun], group: &str) -> Vec<&'r Trace> {
    ramp_runs
        .iter()
        .filter(|r| r.info.group == group)
        .filter_map(|r| r.result.as_ref().ok().map(|t| t.as_ref()))
        .collect()
}

/// Stage 2: FMVSS 126 "A" of every ramp group, in plan order.
pub(super) fn pre_events(plan: &TestPlan, ramp_runs: &[CaseRun]) -> PreEvents {
    let mut pre = PreEvents::default();
    for g in &plan.groups {
        if let CaseGroup::RampSteer(s) = g {
            let traces = ramp_traces(ramp_runs, &s.id);
            let a = if traces.is_empty() {
                Err(format!("ramp {} did not run", s.id))
            } else {
                fmvss_a_deg(&traces).map_err(|r| r.reason)
            };
            pre.fmvss_a_deg.push((s.id.clone(), a));
        }
    }
    pre
}

impl PreEvents {
    /// "A" of ramp group `group`, or why there is none.
    pub(super) fn a_for(&self, group: &str) -> Result<f64, String> {
        self.fmvss_a_deg
            .iter()
            .find(|(g, _)| g == group)
            .map(|(_, a)| a.clone())
            .unwrap_or_else(|| Err(format!("no ramp group {group}")))
    }
}

/// The SWA amplitude [deg] of a weave or sweep: the mean over its ramp's runs of the SWA where
/// |ay| first reaches the target.
pub(super) fn amplitude_for(ramp_runs: &[CaseRun], spec: &AmplitudeSpec) -> Result<f64, String> {
    let traces = ramp_traces(ramp_runs, &spec.from);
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

/// Runs a weave at the amplitude that gives the target peak ay. The ramp's quasi-static first
/// guess is 3–50 % high at 0.2 Hz (lag and friction), so each correction is measured on a short
/// pilot (fade-in plus one full cycle, that one read) instead of a whole weave; the final run
/// is the full weave, and it fails when its error exceeds the spec's tolerance.
pub(super) fn run_weave(
    model: &Model,
    s: &WeaveSpec,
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
