//! The test plan as data (METRICS.md §4): a list of case groups. A group expands into one or
//! more cases (e.g. a ramp in both directions, or an SWD series of multipliers).

use serde::{Deserialize, Serialize};

/// The manoeuvres of one evaluation, in execution order of their dependencies.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TestPlan {
    pub groups: Vec<CaseGroup>,
}

/// Steering direction of the first motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// Counter-clockwise, positive SWA (ISO 8855).
    Left,
    /// Clockwise, negative SWA.
    Right,
}

impl Direction {
    /// +1 for left, −1 for right.
    pub fn sign(self) -> f64 {
        match self {
            Direction::Left => 1.0,
            Direction::Right => -1.0,
        }
    }
    /// "L" or "R", for case ids.
    pub fn letter(self) -> &'static str {
        match self {
            Direction::Left => "L",
            Direction::Right => "R",
        }
    }
}

/// Which sine-with-dwell amplitude series to run (METRICS.md §3.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SwdSeries {
    /// The paper's: 1.5A … 6.5A in 0.5A steps, stopping early at `stop_at_deg`.
    #[default]
    Seed,
    /// FMVSS 126 S7.9.4: continue to the greater of 6.5A or 270°, capped at 300°.
    Fmvss126Full,
}

/// One group of cases. `id` is the case id, or the prefix when the group expands.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "manoeuvre", rename_all = "snake_case")]
pub enum CaseGroup {
    /// Slowly increasing steer; expands to `{id}-L` / `{id}-R` per direction.
    RampSteer(RampSpec),
    /// Log chirp with Tukey taper and rest afterwards.
    FrequencySweep(SweepSpec),
    /// On-centre sine weave.
    Weave(WeaveSpec),
    /// FMVSS 126 sine with dwell; expands to `{id}-01` … per multiplier.
    SineWithDwell(SwdSpec),
}

impl CaseGroup {
    /// The group's id (prefix for expanding groups).
    pub fn id(&self) -> &str {
        match self {
            CaseGroup::RampSteer(s) => &s.id,
            CaseGroup::FrequencySweep(s) => &s.id,
            CaseGroup::Weave(s) => &s.id,
            CaseGroup::SineWithDwell(s) => &s.id,
        }
    }
}

/// Ramp steer (METRICS.md §3.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RampSpec {
    pub id: String,
    pub speed_kph: f64,
    pub rate_dps: f64,
    /// Stop the ramp when |ay| reaches this.
    pub stop_ay_g: f64,
    /// …or when |SWA| reaches this.
    pub max_swa_deg: f64,
    pub settle_s: f64,
    pub hold_s: f64,
    pub directions: Vec<Direction>,
}

/// Where an amplitude comes from: the ramp at the same speed, for a target ay, then corrected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AmplitudeSpec {
    /// Ramp group id (e.g. "RS-100") whose SWA-vs-ay curve gives the first guess.
    pub from: String,
    pub target_ay_g: f64,
    /// Re-runs that scale the amplitude by target/achieved.
    pub correct_iterations: u32,
    /// Accepted relative error of the achieved peak ay.
    pub tolerance: f64,
}

/// Frequency sweep (METRICS.md §3.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    pub id: String,
    pub speed_kph: f64,
    pub start_hz: f64,
    pub end_hz: f64,
    pub sweep_s: f64,
    pub taper_s: f64,
    pub settle_s: f64,
    pub rest_s: f64,
    pub direction: Direction,
    pub amplitude: AmplitudeSpec,
}

/// On-centre weave (METRICS.md §3.3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeaveSpec {
    pub id: String,
    pub speed_kph: f64,
    pub freq_hz: f64,
    pub cycles: u32,
    pub fade_in_cycles: u32,
    pub settle_s: f64,
    pub direction: Direction,
    pub amplitude: AmplitudeSpec,
}

/// Sine with dwell (METRICS.md §3.4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwdSpec {
    pub id: String,
    pub speed_kph: f64,
    pub freq_hz: f64,
    pub dwell_s: f64,
    pub first_direction: Direction,
    #[serde(default)]
    pub series: SwdSeries,
    /// Multipliers of "A" for the seed series.
    pub multipliers: Vec<f64>,
    pub stop_at_deg: f64,
    /// Ramp group id for "A" (FMVSS S7.6.1), e.g. "RS-080".
    pub reference_from: String,
    pub settle_s: f64,
    /// Simulated time after the completion of steer.
    pub after_s: f64,
}
