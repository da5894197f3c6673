//! The reported form of one metric: its value or refusal, its target range and whether it lies
//! inside. The evaluation builds these rows and re-exports the types; they live in `metrics`
//! because the realism check (also a metrics concern) reads them, and a lower layer must not
//! import an upper one.

use serde::Serialize;

use crate::setup::Target;

/// A metric's outcome: a value, or a refusal with its reason (never a silent zero).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MetricResult {
    /// Stable id, e.g. "T1".
    pub id: String,
    /// Stable name, e.g. "Friction feel (SWT at 0 g)".
    pub name: String,
    pub unit: String,
    pub value: Option<f64>,
    pub refused: Option<String>,
    pub target: Option<TargetRange>,
    pub within: Option<bool>,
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
