//! Runs a test plan: expands the case groups, runs the ramp pre-events, derives the amplitudes
//! (SWA for a target ay, FMVSS "A"), runs the dependent cases in parallel, and returns the
//! outcomes in plan order so the result is deterministic whatever the thread count.
//!
//! | job | module |
//! |---|---|
//! | the stages of [`run_plan`] and the run of each case | this one |
//! | the cases a plan expands to, their outcomes, the SWD series | [`cases`] |
//! | the pre-events: FMVSS "A", the amplitudes read from the ramps, the weave's correction | [`pre_events`] |
//! | the parallel runs: one shared queue ([`queue_map`]), the settles the cases share | [`schedule`] |

mod cases;
mod pre_events;
mod schedule;

pub use cases::{CaseError, CaseInfo, CaseRun, ManoeuvreKind, expand, swd_multipliers};
pub use pre_events::{PreEvents, swa_at_ay};
pub use schedule::queue_map;

use std::sync::Arc;

use super::inputs::{Ramp, SineWithDwell, Sweep};
use crate::setup::{CaseGroup, RampSpec, SwdSeries, SwdSpec, SweepSpec, TestPlan, WeaveSpec};
use crate::sim::engine::{Channels, Model, RunSpec, SpeedMode, simulate_from};
use crate::sim::{Cancel, Trace};
use cases::expand_full_swd_series;
use pre_events::{amplitude_for, pre_events, run_weave};
use schedule::Settles;

/// Runs the whole plan, each trace keeping `channels`. `on_case` is called (from worker
/// threads) as each case finishes.
///
/// The stages: the shared settles; the ramps (the pre-events); "A" and the amplitudes read
/// from them, and the full FMVSS series expanded for its "A"; every other case in parallel;
/// the outcomes put back in the order of the expanded cases.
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
    let specs = RunSpecs { cancel, channels };

    // Stage 0: the straight-ahead settle every case starts with, once per speed.
    let settles = Settles::new(model, plan, &cases, &wanted, &specs);
    let runner = CaseRunner {
        model,
        plan,
        specs,
        settles,
        on_case,
    };

    // Stage 1: ramps.
    let ramp_runs = runner.run_ramps(&cases, &wanted);

    // Stage 2: amplitudes from the pre-events.
    let pre = pre_events(plan, &ramp_runs);

    // The full FMVSS 126 series depends on "A": its runs are expanded now that A is known.
    let cases = expand_full_swd_series(plan, cases, &|group| pre.a_for(group));

    // Stage 3: everything else, longest first for load balance, reduced in plan order.
    let others = runner.run_dependent(&cases, &wanted, &ramp_runs, &pre);
    (in_case_order(&cases, ramp_runs, others), pre)
}

/// The run settings every case of a plan shares: its cancel flag and the channels it keeps.
struct RunSpecs<'a> {
    cancel: &'a Cancel,
    channels: Channels,
}

impl RunSpecs<'_> {
    /// The run of a case at `speed_kph` in `mode`: the vehicle's rack load, assist on, the
    /// model's record interval.
    fn at(&self, speed_kph: f64, mode: SpeedMode) -> RunSpec {
        RunSpec {
            speed_kph,
            speed_mode: mode,
            rack_load: crate::sim::engine::RackLoad::Vehicle,
            assist: true,
            cancel: Some(self.cancel.clone()),
            record_interval_s: None,
            channels: self.channels,
        }
    }
}

/// What running one case needs: the model, the plan, the shared settles, and `on_case` to
/// report each finished case.
struct CaseRunner<'a> {
    model: &'a Model,
    plan: &'a TestPlan,
    specs: RunSpecs<'a>,
    settles: Settles<'a>,
    on_case: &'a (dyn Fn(&CaseRun) + Sync),
}

impl CaseRunner<'_> {
    /// The outcome of case `info`, reported to `on_case`.
    fn finish_as(
        &self,
        info: &CaseInfo,
        amplitude: Option<f64>,
        r: Result<Trace, CaseError>,
    ) -> CaseRun {
        let run = CaseRun {
            info: info.clone(),
            amplitude_deg: amplitude,
            result: r.map(Arc::new),
        };
        (self.on_case)(&run);
        run
    }

    /// [`Self::finish_as`] for a case that ran, or failed with `r`'s error.
    fn finish(&self, info: &CaseInfo, amplitude: Option<f64>, r: Result<Trace, String>) -> CaseRun {
        self.finish_as(info, amplitude, r.map_err(CaseError::Failed))
    }

    /// Stage 1: the wanted ramps, in case order.
    fn run_ramps(&self, cases: &[CaseInfo], wanted: &[bool]) -> Vec<CaseRun> {
        let ramps: Vec<&CaseInfo> = cases
            .iter()
            .filter(|c| c.kind == ManoeuvreKind::RampSteer && wanted[c.group_index])
            .collect();
        queue_map(&ramps, &|c: &&CaseInfo| self.ramp_case(c))
    }

    /// One ramp steer; its amplitude is the angle where the ramp stopped.
    fn ramp_case(&self, c: &CaseInfo) -> CaseRun {
        let CaseGroup::RampSteer(spec) = &self.plan.groups[c.group_index] else {
            return self.finish(c, None, Err("internal: not a ramp".into()));
        };
        let mut input = ramp_input(spec, c.sign);
        let spec = self.specs.at(c.speed_kph, SpeedMode::Hold);
        let r = simulate_from(self.model, &spec, &mut input, self.settles.at(c.speed_kph))
            .map_err(|e| e.to_string());
        let amplitude = input.stopped_at().map(|(_, a)| a.abs().to_degrees());
        self.finish(c, amplitude, r)
    }

    /// Stage 3: every wanted case but the ramps, sweeps first, then weaves, then the rest
    /// (longest first for load balance). Each outcome comes with its index in `cases`.
    fn run_dependent(
        &self,
        cases: &[CaseInfo],
        wanted: &[bool],
        ramp_runs: &[CaseRun],
        pre: &PreEvents,
    ) -> Vec<(usize, CaseRun)> {
        let mut rest: Vec<&CaseInfo> = cases
            .iter()
            .filter(|c| c.kind != ManoeuvreKind::RampSteer && wanted[c.group_index])
            .collect();
        rest.sort_by_key(|c| match c.kind {
            ManoeuvreKind::FrequencySweep => 0,
            ManoeuvreKind::Weave => 1,
            _ => 2,
        });
        queue_map(&rest, &|c: &&CaseInfo| {
            let c = *c;
            let order = cases
                .iter()
                .position(|x| x.id == c.id)
                .unwrap_or(usize::MAX);
            let run = match &self.plan.groups[c.group_index] {
                CaseGroup::FrequencySweep(s) => self.sweep_case(c, s, ramp_runs),
                CaseGroup::Weave(s) => self.weave_case(c, s, ramp_runs),
                CaseGroup::SineWithDwell(s) => self.swd_case(c, s, pre),
                CaseGroup::RampSteer(_) => {
                    self.finish(c, None, Err("internal: ramp in stage 3".into()))
                }
            };
            (order, run)
        })
    }

    /// A frequency sweep at the amplitude its ramp gives, recorded at its own interval.
    fn sweep_case(&self, c: &CaseInfo, s: &SweepSpec, ramp_runs: &[CaseRun]) -> CaseRun {
        match amplitude_for(ramp_runs, &s.amplitude) {
            Err(e) => self.finish(c, None, Err(e)),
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
                    self.model,
                    &RunSpec {
                        record_interval_s: Some(s.record_interval_s),
                        ..self.specs.at(c.speed_kph, SpeedMode::Hold)
                    },
                    &mut input,
                    self.settles.at(c.speed_kph),
                );
                self.finish(c, Some(a), r.map_err(|e| e.to_string()))
            }
        }
    }

    /// A weave, its amplitude corrected from the ramp's first guess ([`run_weave`]).
    fn weave_case(&self, c: &CaseInfo, s: &WeaveSpec, ramp_runs: &[CaseRun]) -> CaseRun {
        match amplitude_for(ramp_runs, &s.amplitude) {
            Err(e) => self.finish(c, None, Err(e)),
            Ok(a0) => {
                let (a, r) = run_weave(
                    self.model,
                    s,
                    a0,
                    &self.specs.at(c.speed_kph, SpeedMode::Hold),
                    self.settles.at(c.speed_kph),
                );
                self.finish(c, Some(a), r)
            }
        }
    }

    /// One sine with dwell at its multiple of "A", coasting from the end of its settle; a seed
    /// series' run beyond the angle stop is skipped.
    fn swd_case(&self, c: &CaseInfo, s: &SwdSpec, pre: &PreEvents) -> CaseRun {
        let a = match pre.a_for(&s.reference_from) {
            Err(e) => {
                return self.finish(
                    c,
                    None,
                    Err(format!("FMVSS \"A\" from {}: {e}", s.reference_from)),
                );
            }
            Ok(a) => a,
        };
        let m = c.multiplier.unwrap_or(1.0);
        let series = swd_multipliers(s, a);
        if let Err(e) = series {
            self.finish(c, Some(m * a), Err(e))
        } else if !series.iter().flatten().any(|x| (x - m).abs() < 1e-9)
            && s.series == SwdSeries::Seed
        {
            self.finish_as(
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
            let spec = self
                .specs
                .at(c.speed_kph, SpeedMode::CoastFrom { t_s: s.settle_s });
            self.finish(
                c,
                Some(m * a),
                simulate_from(self.model, &spec, &mut input, self.settles.at(c.speed_kph))
                    .map_err(|e| e.to_string()),
            )
        }
    }
}

/// The reduction: the ramps' and the other cases' outcomes in the order of `cases`, whatever
/// order the workers finished them in.
fn in_case_order(
    cases: &[CaseInfo],
    ramp_runs: Vec<CaseRun>,
    mut others: Vec<(usize, CaseRun)>,
) -> Vec<CaseRun> {
    others.sort_by_key(|(order, _)| *order);
    let mut all: Vec<CaseRun> = ramp_runs;
    all.extend(others.into_iter().map(|(_, r)| r));
    let position = |id: &str| cases.iter().position(|c| c.id == id).unwrap_or(usize::MAX);
    all.sort_by_key(|r| position(&r.info.id));
    all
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
mod tests;
