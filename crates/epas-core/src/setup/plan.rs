//! The test plan as data (docs/metrics.md §4): a list of case groups. A group expands into one or
//! more cases (e.g. a ramp in both directions, or an SWD series of multipliers).

use serde::de::{self, DeserializeOwned, MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize};
use std::fmt;

/// The manoeuvres of one evaluation, in execution order of their dependencies.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TestPlan {
    pub groups: Vec<CaseGroup>,
}

impl TestPlan {
    /// Number of cases the plan expands to when every SWD multiplier runs.
    ///
    /// A ramp gives one case per direction, an SWD group one per multiplier (the real count can
    /// be lower: the seed series stops at `stop_at_deg`, which needs "A" from the ramps), the
    /// other manoeuvres one each. The default plan gives 46.
    pub fn nominal_case_count(&self) -> usize {
        self.groups
            .iter()
            .map(|group| match group {
                CaseGroup::RampSteer(s) => s.directions.len(),
                CaseGroup::SineWithDwell(s) => s.multipliers.len(),
                CaseGroup::FrequencySweep(_) | CaseGroup::Weave(_) => 1,
            })
            .sum()
    }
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

/// Which sine-with-dwell amplitude series to run (docs/metrics.md §3.4).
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
///
/// JSON: `{ "manoeuvre": "weave", "id": ..., ... }` (internally tagged). Deserialize is written
/// by hand (`CaseGroupVisitor`) so errors inside a group keep their full field path.
#[derive(Debug, Clone, PartialEq, Serialize)]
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

/// The values of the `manoeuvre` tag.
#[derive(Deserialize)]
#[serde(rename_all = "snake_case")]
enum ManoeuvreTag {
    RampSteer,
    FrequencySweep,
    Weave,
    SineWithDwell,
}

impl<'de> Deserialize<'de> for CaseGroup {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_map(CaseGroupVisitor)
    }
}

/// Reads a case group without losing the field path of errors inside it.
///
/// serde's derived internally tagged enums buffer the whole object before choosing the variant,
/// so `serde_path_to_error` only sees `test_plan.groups[3]` for a bad key deep inside. (The
/// variant structs' `deny_unknown_fields` does work there; only the path is lost.) When the tag
/// comes first, as the serializer writes it, the rest of the map is handed on unbuffered and
/// errors keep their full path, e.g. `test_plan.groups[3].amplitude.tolerance`. Otherwise the
/// object is buffered and the inner path goes into the message.
struct CaseGroupVisitor;

impl<'de> Visitor<'de> for CaseGroupVisitor {
    type Value = CaseGroup;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a case group object with a `manoeuvre` key")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<CaseGroup, A::Error> {
        let Some(first) = map.next_key::<String>()? else {
            return Err(de::Error::missing_field("manoeuvre"));
        };
        if first == "manoeuvre" {
            let tag: ManoeuvreTag = map.next_value()?;
            let rest = de::value::MapAccessDeserializer::new(map);
            return match tag {
                ManoeuvreTag::RampSteer => RampSpec::deserialize(rest).map(CaseGroup::RampSteer),
                ManoeuvreTag::FrequencySweep => {
                    SweepSpec::deserialize(rest).map(CaseGroup::FrequencySweep)
                }
                ManoeuvreTag::Weave => WeaveSpec::deserialize(rest).map(CaseGroup::Weave),
                ManoeuvreTag::SineWithDwell => {
                    SwdSpec::deserialize(rest).map(CaseGroup::SineWithDwell)
                }
            };
        }
        let mut object = serde_json::Map::new();
        object.insert(first, map.next_value()?);
        while let Some(key) = map.next_key::<String>()? {
            let value = map.next_value()?;
            object.insert(key, value);
        }
        let tag = object
            .remove("manoeuvre")
            .ok_or_else(|| de::Error::missing_field("manoeuvre"))?;
        let tag = ManoeuvreTag::deserialize(tag)
            .map_err(|e| de::Error::custom(inner_path_message("manoeuvre", &e)))?;
        let rest = serde_json::Value::Object(object);
        match tag {
            ManoeuvreTag::RampSteer => buffered(rest).map(CaseGroup::RampSteer),
            ManoeuvreTag::FrequencySweep => buffered(rest).map(CaseGroup::FrequencySweep),
            ManoeuvreTag::Weave => buffered(rest).map(CaseGroup::Weave),
            ManoeuvreTag::SineWithDwell => buffered(rest).map(CaseGroup::SineWithDwell),
        }
    }
}

/// Deserializes a buffered group body, putting the path inside the group into the message.
fn buffered<T: DeserializeOwned, E: de::Error>(value: serde_json::Value) -> Result<T, E> {
    serde_path_to_error::deserialize(value)
        .map_err(|e| E::custom(inner_path_message(&e.path().to_string(), e.inner())))
}

const INNER_PATH_START: &str = "at `";
const INNER_PATH_END: &str = "` inside the group: ";

fn inner_path_message(path: &str, error: &dyn fmt::Display) -> String {
    format!("{INNER_PATH_START}{path}{INNER_PATH_END}{error}")
}

/// Splits a buffered group error into the path inside the group and the rest of the message,
/// so the loader can report one complete path (`test_plan.groups[3].amplitude.tolerance`).
pub(crate) fn split_inner_path(message: &str) -> Option<(&str, &str)> {
    let rest = message.strip_prefix(INNER_PATH_START)?;
    let end = rest.find(INNER_PATH_END)?;
    Some((&rest[..end], &rest[end + INNER_PATH_END.len()..]))
}

/// Ramp steer (docs/metrics.md §3.1).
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

/// Frequency sweep (docs/metrics.md §3.2).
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
    /// Trace sample interval. The analysis band ends at 4 Hz, so 100 Hz loses nothing and
    /// keeps a 98 s record at 1.3 MB instead of 13 MB.
    #[serde(default = "sweep_record_interval")]
    pub record_interval_s: f64,
}

fn sweep_record_interval() -> f64 {
    0.01
}

/// On-centre weave (docs/metrics.md §3.3).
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

/// Sine with dwell (docs/metrics.md §3.4).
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

#[cfg(test)]
mod tests {
    use super::*;

    const WEAVE: &str = r#"{"groups":[{"manoeuvre":"weave","id":"OC","speed_kph":100,"freq_hz":0.2,
        "cycles":6,"fade_in_cycles":1,"settle_s":3,"direction":"left",
        "amplitude":{"from":"RS","target_ay_g":0.2,"correct_iterations":1,"tolerance":0.15}}]}"#;

    fn parse(json: &str) -> Result<TestPlan, String> {
        let de = &mut serde_json::Deserializer::from_str(json);
        serde_path_to_error::deserialize(de).map_err(|e| format!("{} | {}", e.path(), e.inner()))
    }

    #[test]
    fn weave_round_trips_with_the_tag_first() {
        let plan = parse(WEAVE).unwrap();
        let json = serde_json::to_string(&plan).unwrap();
        assert!(
            json.starts_with(r#"{"groups":[{"manoeuvre":"weave","#),
            "{json}"
        );
        assert_eq!(parse(&json).unwrap(), plan);
        assert_eq!(plan.nominal_case_count(), 1);
    }

    #[test]
    fn unknown_key_in_a_weave_is_rejected_with_its_path() {
        let bad = WEAVE.replace(r#""tolerance":0.15"#, r#""tolerance":0.15,"extra":1"#);
        let err = parse(&bad).unwrap_err();
        assert!(
            err.starts_with("groups[0].amplitude.extra | unknown field `extra`"),
            "{err}"
        );
    }

    #[test]
    fn tag_not_first_still_rejects_unknown_keys_and_names_the_inner_path() {
        let bad = WEAVE
            .replace(
                r#""manoeuvre":"weave","id":"OC""#,
                r#""id":"OC","manoeuvre":"weave""#,
            )
            .replace(r#""cycles""#, r#""cyclez""#);
        let err = parse(&bad).unwrap_err();
        assert!(
            err.starts_with("groups[0] | at `cyclez` inside the group: unknown field"),
            "{err}"
        );
        let ok = WEAVE.replace(
            r#""manoeuvre":"weave","id":"OC""#,
            r#""id":"OC","manoeuvre":"weave""#,
        );
        assert_eq!(parse(&ok).unwrap(), parse(WEAVE).unwrap());
    }

    #[test]
    fn unknown_or_missing_manoeuvre_is_rejected() {
        let err = parse(&WEAVE.replace(r#""weave""#, r#""weav""#)).unwrap_err();
        assert!(
            err.starts_with("groups[0].manoeuvre | unknown variant `weav`"),
            "{err}"
        );
        let err = parse(&WEAVE.replace(r#""manoeuvre":"weave","#, "")).unwrap_err();
        assert!(err.contains("missing field `manoeuvre`"), "{err}");
    }
}
