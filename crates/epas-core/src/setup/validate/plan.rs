//! Validation of the `test_plan` section: group ids, and per manoeuvre its speeds, rates,
//! frequencies and durations, the length of the run they make, and the ramp a group reads
//! its amplitude or "A" from.

use std::collections::HashSet;

use super::super::limits::{self, MAX_SWD_RUNS};
use super::super::plan::{
    AmplitudeSpec, CaseGroup, Direction, RampSpec, SwdSpec, SweepSpec, TestPlan, WeaveSpec,
};
use super::checker::{Checker, at};

/// The plan: ids unique and non-empty, then each group by its manoeuvre.
pub(super) fn check_plan(c: &mut Checker, plan: &TestPlan) {
    let ramps = RampIds(
        plan.groups
            .iter()
            .filter(|g| matches!(g, CaseGroup::RampSteer(_)))
            .map(|g| g.id())
            .collect(),
    );
    let mut seen = HashSet::new();
    for (i, group) in plan.groups.iter().enumerate() {
        let p = format!("test_plan.groups[{i}]");
        let id = group.id();
        if id.trim().is_empty() {
            c.push(&at(&p, "id"), "a non-empty id", format!("{id:?}"));
        } else if !seen.insert(id) {
            c.push(
                &at(&p, "id"),
                "an id not used by another group",
                format!("{id:?} (used twice)"),
            );
        }
        match group {
            CaseGroup::RampSteer(s) => check_ramp(c, &p, s),
            CaseGroup::FrequencySweep(s) => check_sweep(c, &p, s, &ramps),
            CaseGroup::Weave(s) => check_weave(c, &p, s, &ramps),
            CaseGroup::SineWithDwell(s) => check_swd(c, &p, s, &ramps),
        }
    }
}

/// The ids of the plan's ramp_steer groups, which the other groups read their amplitude or
/// "A" from.
struct RampIds<'a>(HashSet<&'a str>);

impl RampIds<'_> {
    /// `from` (at `<p>.<key>`) names a ramp group; the message lists the ones there are.
    fn check_ref(&self, c: &mut Checker, p: &str, key: &str, from: &str) {
        if !self.0.contains(from) {
            let mut known: Vec<&str> = self.0.iter().copied().collect();
            known.sort_unstable();
            c.push(
                &at(p, key),
                format!("the id of a ramp_steer group ({})", known.join(", ")),
                format!("{from:?}"),
            );
        }
    }
}

/// A ramp steer: speed, rate, stop level, angle limit, durations, and each direction once.
fn check_ramp(c: &mut Checker, p: &str, s: &RampSpec) {
    c.speed(&at(p, "speed_kph"), s.speed_kph);
    let rate_ok = c.range(
        &at(p, "rate_dps"),
        s.rate_dps,
        limits::MIN_SWA_RATE_DPS,
        false,
        limits::MAX_SWA_RATE_DPS,
        "deg/s",
    );
    c.range(
        &at(p, "stop_ay_g"),
        s.stop_ay_g,
        0.0,
        true,
        limits::MAX_AY_G,
        "g",
    );
    let swa_ok = c.range(
        &at(p, "max_swa_deg"),
        s.max_swa_deg,
        0.0,
        true,
        limits::MAX_SWA_DEG,
        "deg",
    );
    let settle_ok = c.duration(&at(p, "settle_s"), s.settle_s);
    if c.duration(&at(p, "hold_s"), s.hold_s) && settle_ok && rate_ok && swa_ok {
        c.run_length(
            p,
            s.settle_s + s.max_swa_deg / s.rate_dps + s.hold_s,
            "settle_s + max_swa_deg / rate_dps + hold_s",
        );
    }
    if s.directions.is_empty() {
        c.push(
            &at(p, "directions"),
            "at least one of \"left\", \"right\"",
            "an empty list",
        );
    }
    let left = s
        .directions
        .iter()
        .filter(|d| **d == Direction::Left)
        .count();
    let right = s.directions.len() - left;
    if left > 1 || right > 1 {
        c.push(
            &at(p, "directions"),
            "each direction at most once (case ids would repeat)",
            format!("{:?}", s.directions),
        );
    }
}

/// A frequency sweep: speed, record interval against the top frequency, the band, the
/// sweep and its tapers, durations, and its amplitude.
fn check_sweep(c: &mut Checker, p: &str, s: &SweepSpec, ramps: &RampIds<'_>) {
    c.speed(&at(p, "speed_kph"), s.speed_kph);
    c.require(
        s.record_interval_s.is_finite()
            && s.record_interval_s >= 0.001 - 1e-12
            && s.record_interval_s * 2.0 * s.end_hz <= 0.5,
        &at(p, "record_interval_s"),
        format!(
            "between 0.001 s and 1/(4·end_hz) = {:.4} s (four samples per cycle at the top frequency)",
            0.25 / s.end_hz
        ),
        s.record_interval_s,
    );
    if c.freq(&at(p, "start_hz"), s.start_hz) && c.freq(&at(p, "end_hz"), s.end_hz) {
        c.require(
            s.end_hz > s.start_hz,
            &at(p, "end_hz"),
            format!("a frequency > start_hz ({})", s.start_hz),
            s.end_hz,
        );
    }
    let sweep_ok = c.range(
        &at(p, "sweep_s"),
        s.sweep_s,
        0.0,
        true,
        limits::MAX_RUN_S,
        "s",
    );
    if sweep_ok && c.non_negative(&at(p, "taper_s"), s.taper_s) {
        c.require(
            2.0 * s.taper_s <= s.sweep_s,
            &at(p, "taper_s"),
            format!("at most half of sweep_s ({})", s.sweep_s),
            s.taper_s,
        );
    }
    let settle_ok = c.duration(&at(p, "settle_s"), s.settle_s);
    if c.duration(&at(p, "rest_s"), s.rest_s) && settle_ok && sweep_ok {
        c.run_length(
            p,
            s.settle_s + s.sweep_s + s.rest_s,
            "settle_s + sweep_s + rest_s",
        );
    }
    check_amplitude(c, &at(p, "amplitude"), &s.amplitude);
    ramps.check_ref(c, p, "amplitude.from", &s.amplitude.from);
}

/// A weave: speed, frequency, cycles and fade-in, durations, and its amplitude.
fn check_weave(c: &mut Checker, p: &str, s: &WeaveSpec, ramps: &RampIds<'_>) {
    c.speed(&at(p, "speed_kph"), s.speed_kph);
    let freq_ok = c.freq(&at(p, "freq_hz"), s.freq_hz);
    let cycles_ok = (1..=limits::MAX_COUNT).contains(&(s.cycles as usize));
    if !cycles_ok {
        c.push(
            &at(p, "cycles"),
            format!("1 to {} cycles", limits::MAX_COUNT),
            s.cycles.to_string(),
        );
    }
    if s.fade_in_cycles > s.cycles {
        c.push(
            &at(p, "fade_in_cycles"),
            format!("at most cycles ({})", s.cycles),
            s.fade_in_cycles.to_string(),
        );
    }
    if c.duration(&at(p, "settle_s"), s.settle_s) && freq_ok && cycles_ok {
        c.run_length(
            p,
            s.settle_s + f64::from(s.cycles) / s.freq_hz,
            "settle_s + cycles / freq_hz",
        );
    }
    check_amplitude(c, &at(p, "amplitude"), &s.amplitude);
    ramps.check_ref(c, p, "amplitude.from", &s.amplitude.from);
}

/// A sine with dwell: speed, frequency, dwell, the multipliers of "A", the angle stop, the ramp
/// "A" comes from, and durations.
fn check_swd(c: &mut Checker, p: &str, s: &SwdSpec, ramps: &RampIds<'_>) {
    c.speed(&at(p, "speed_kph"), s.speed_kph);
    let freq_ok = c.freq(&at(p, "freq_hz"), s.freq_hz);
    let dwell_ok = c.duration(&at(p, "dwell_s"), s.dwell_s);
    if s.multipliers.len() > MAX_SWD_RUNS {
        c.push(
            &at(p, "multipliers"),
            format!("at most {MAX_SWD_RUNS} multipliers"),
            format!("{} multipliers", s.multipliers.len()),
        );
    }
    if s.multipliers.is_empty() {
        c.push(
            &at(p, "multipliers"),
            "at least one multiplier",
            "an empty list",
        );
    }
    for (k, &m) in s.multipliers.iter().enumerate() {
        let mp = format!("{p}.multipliers[{k}]");
        if c.range(&mp, m, 0.0, true, MAX_SWD_MULTIPLIER, "× A")
            && k > 0
            && s.multipliers[k - 1].is_finite()
            && m <= s.multipliers[k - 1]
        {
            c.push(
                &mp,
                format!(
                    "strictly increasing multipliers (greater than {})",
                    s.multipliers[k - 1]
                ),
                m.to_string(),
            );
        }
    }
    c.range(
        &at(p, "stop_at_deg"),
        s.stop_at_deg,
        0.0,
        true,
        limits::MAX_SWA_DEG,
        "deg",
    );
    ramps.check_ref(c, p, "reference_from", &s.reference_from);
    let settle_ok = c.duration(&at(p, "settle_s"), s.settle_s);
    if c.duration(&at(p, "after_s"), s.after_s) && settle_ok && freq_ok && dwell_ok {
        // The steer is 1.5 sine cycles plus the dwell (FMVSS 126 S7.9).
        c.run_length(
            p,
            s.settle_s + 1.5 / s.freq_hz + s.dwell_s + s.after_s,
            "settle_s + 1.5 / freq_hz + dwell_s + after_s",
        );
    }
}

/// Largest SWD multiplier of "A": FMVSS 126 stops at 6.5·A or 270–300°; 50·A is no test.
const MAX_SWD_MULTIPLIER: f64 = 50.0;
/// Most pilot corrections of a weave or sweep amplitude (each is a short run; 2–3 converge).
const MAX_AMPLITUDE_CORRECTIONS: u32 = 20;

/// An amplitude read from a ramp: the target ay, the pilot corrections and their tolerance.
fn check_amplitude(c: &mut Checker, p: &str, a: &AmplitudeSpec) {
    c.range(
        &at(p, "target_ay_g"),
        a.target_ay_g,
        0.0,
        true,
        limits::MAX_AY_G,
        "g",
    );
    if a.correct_iterations > MAX_AMPLITUDE_CORRECTIONS {
        c.push(
            &at(p, "correct_iterations"),
            format!("at most {MAX_AMPLITUDE_CORRECTIONS} pilot corrections"),
            a.correct_iterations.to_string(),
        );
    }
    c.require(
        a.tolerance > 0.0 && a.tolerance < 1.0,
        &at(p, "tolerance"),
        "a relative error in (0, 1)",
        a.tolerance,
    );
}
