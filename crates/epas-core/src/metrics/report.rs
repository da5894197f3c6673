//! The reported form of one metric: its value or refusal, its target range and whether it lies
//! inside. The evaluation builds these rows and re-exports the types; they live in `metrics`
//! because the realism check (also a metrics concern) reads them, and a lower layer must not
//! import an upper one.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::setup::Target;

/// Which side of a reported value the true one lies on when the analysis could not see it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Censored {
    /// The true value is at or above the reported one, e.g. a bandwidth beyond the analysed
    /// band: the report holds the band's top, "≥ 3 Hz".
    Above,
}

/// What a catalogue function extracts for one metric: the value, whether it is only a bound,
/// and extra named figures a report shows beside it (T9's left and right runs, say).
#[derive(Debug, Clone, PartialEq)]
pub struct MetricValue {
    pub value: f64,
    pub censored: Option<Censored>,
    /// `(name with unit, value)`, e.g. `("left_deg", 3.2)`; in report order.
    pub details: Vec<(&'static str, f64)>,
}

impl MetricValue {
    /// A value the true one may lie above (see [`Censored::Above`]).
    pub fn censored_above(bound: f64) -> Self {
        Self {
            value: bound,
            censored: Some(Censored::Above),
            details: Vec::new(),
        }
    }

    /// The same value with one more named figure.
    #[must_use]
    pub fn with_detail(mut self, name: &'static str, value: f64) -> Self {
        self.details.push((name, value));
        self
    }
}

impl From<f64> for MetricValue {
    fn from(value: f64) -> Self {
        Self {
            value,
            censored: None,
            details: Vec::new(),
        }
    }
}

/// Whether `value` lies in `[min, max]`, claimed only where the evidence decides it. A value
/// censored above is a lower bound of the true one: it is within when it reaches `min` and
/// nothing caps the range, outside when it already exceeds `max`, and undecided (`None`)
/// otherwise, because the true value could lie on either side of a bound.
pub fn decide_within(value: f64, censored: Option<Censored>, min: f64, max: f64) -> Option<bool> {
    match censored {
        None => Some(min <= value && value <= max),
        Some(Censored::Above) if value > max => Some(false),
        Some(Censored::Above) if value >= min && max == f64::INFINITY => Some(true),
        Some(Censored::Above) => None,
    }
}

/// A metric's outcome: a value, or a refusal with its reason (never a silent zero).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MetricResult {
    /// Stable id, e.g. "T1".
    pub id: String,
    /// Stable name, e.g. "Friction feel (SWT at 0 g)".
    pub name: String,
    pub unit: String,
    pub value: Option<f64>,
    /// `"above"` when `value` is only a lower bound of the true value (R10 beyond the analysed
    /// band); `null` for an ordinary value. `within` then claims only what the bound decides.
    pub censored: Option<Censored>,
    pub refused: Option<String>,
    pub target: Option<TargetRange>,
    pub within: Option<bool>,
    /// Extra named figures (unit in the name), e.g. T9's `left_deg`; absent from JSON when empty.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub details: BTreeMap<String, f64>,
}

/// A metric value as every table, bar and report prints it: 1 decimal from 100 up, 3 from 1,
/// 4 below (the digits a tuner reads; the JSON keeps the full value).
pub fn format_value(value: f64) -> String {
    let magnitude = value.abs();
    if magnitude >= 100.0 {
        format!("{value:.1}")
    } else if magnitude >= 1.0 {
        format!("{value:.3}")
    } else {
        format!("{value:.4}")
    }
}

impl MetricResult {
    /// The mark a table prints before the value: "≥" for a value censored above, else "".
    pub fn bound_mark(&self) -> &'static str {
        match self.censored {
            Some(Censored::Above) => "≥",
            None => "",
        }
    }

    /// T9's threshold and its value at the card's other thresholds, as a table prints it
    /// under the value: "at T* = 1.5 N·m; at 0.5 N·m 0.4200 deg, at 1.0 N·m 0.9309 deg";
    /// `None` for other metrics.
    pub fn threshold_note(&self) -> Option<String> {
        let threshold = self.details.get("threshold_nm")?;
        let mut note = format!("at T* = {threshold} N·m");
        let others: Vec<String> = super::catalogue::DEADBAND_THRESHOLDS_NM
            .iter()
            .filter_map(|&(threshold_nm, key)| {
                let v = self.details.get(key)?;
                Some(format!("at {threshold_nm:.1} N·m {v:.4} {}", self.unit))
            })
            .collect();
        if !others.is_empty() {
            note.push_str("; ");
            note.push_str(&others.join(", "));
        }
        Some(note)
    }

    /// A row without a value, e.g. for a metric not evaluated yet.
    pub fn without_value(
        id: impl Into<String>,
        reason: impl Into<String>,
        target: Option<TargetRange>,
    ) -> Self {
        Self {
            id: id.into(),
            name: String::new(),
            unit: String::new(),
            value: None,
            censored: None,
            refused: Some(reason.into()),
            target,
            within: None,
            details: BTreeMap::new(),
        }
    }
}

/// A target range as reported. An open side is ±∞ here (so `min <= v && v <= max` is the
/// range test) and `null` in JSON, e.g. `{"min": null, "max": 35.0}` for E2 ≤ 35 %.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TargetRange {
    #[serde(serialize_with = "open_as_null")]
    pub min: f64,
    #[serde(serialize_with = "open_as_null")]
    pub max: f64,
}

/// Writes an open (infinite) bound as `null`: JSON has no infinities.
fn open_as_null<S: serde::Serializer>(bound: &f64, s: S) -> Result<S::Ok, S::Error> {
    if bound.is_finite() {
        s.serialize_some(bound)
    } else {
        s.serialize_none()
    }
}

impl From<&Target> for TargetRange {
    fn from(t: &Target) -> Self {
        Self {
            min: t.min,
            max: t.max,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t9(details: &[(&str, f64)]) -> MetricResult {
        MetricResult {
            id: "T9".into(),
            name: "Torque deadband (ramp)".into(),
            unit: "deg".into(),
            value: Some(3.1),
            censored: None,
            refused: None,
            target: None,
            within: None,
            details: details.iter().map(|(k, v)| (k.to_string(), *v)).collect(),
        }
    }

    #[test]
    fn values_print_with_the_digits_for_their_size() {
        assert_eq!(format_value(123.456), "123.5");
        assert_eq!(format_value(-100.0), "-100.0");
        assert_eq!(format_value(2.91749), "2.917");
        assert_eq!(format_value(0.092271), "0.0923");
        assert_eq!(format_value(-0.5), "-0.5000");
    }

    #[test]
    fn the_threshold_note_names_t_star_and_the_other_thresholds_it_reached() {
        let full = t9(&[
            ("threshold_nm", 1.5),
            ("mean_at_0_5_nm_deg", 0.25),
            ("mean_at_1_0_nm_deg", 0.5),
        ]);
        assert_eq!(
            full.threshold_note().as_deref(),
            Some("at T* = 1.5 N·m; at 0.5 N·m 0.2500 deg, at 1.0 N·m 0.5000 deg")
        );
        // A threshold the ramp never reached is left out; a metric without T* has no note.
        let part = t9(&[("threshold_nm", 1.5), ("mean_at_0_5_nm_deg", 0.25)]);
        assert_eq!(
            part.threshold_note().as_deref(),
            Some("at T* = 1.5 N·m; at 0.5 N·m 0.2500 deg")
        );
        assert_eq!(t9(&[("left_deg", 3.0)]).threshold_note(), None);
    }
}
