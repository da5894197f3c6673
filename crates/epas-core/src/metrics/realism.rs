//! The realism ranges of docs/metrics.md §5.4: for each of the 32 metrics, the range real production
//! cars show, and the count of an evaluation's metrics inside them.
//!
//! This module owns that fixed table and nothing else. The ranges are a check of the model
//! ("does the default car look like a real car?"), not a tuning goal: they are kept apart from
//! a preset's `targets` (the tuning brief) and never move to suit the car. Each range is the
//! metric card's "Typical" range (§5.2) except where §5.4 overrides it with published
//! measurements. E2 and E3 are informational (a car without ESC may fail FMVSS 126) and are not
//! counted, which leaves 30 counted metrics.

use serde::Serialize;

use super::report::{MetricResult, decide_within};

/// One metric's realism range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RealismRange {
    /// Catalogue id, e.g. "T1".
    pub id: &'static str,
    /// `(min, max)` in the metric's unit, bounds included; `None` = informational, not counted.
    pub range: Option<(f64, f64)>,
    /// Where the range comes from.
    pub source: &'static str,
}

const CARD: &str = "METRICS.md §5.2 card, Typical";

const fn card(id: &'static str, min: f64, max: f64) -> RealismRange {
    RealismRange {
        id,
        range: Some((min, max)),
        source: CARD,
    }
}

const fn published(id: &'static str, min: f64, max: f64, source: &'static str) -> RealismRange {
    RealismRange {
        id,
        range: Some((min, max)),
        source,
    }
}

/// The table of docs/metrics.md §5.4, in catalogue order.
pub const REALISM_RANGES: [RealismRange; 32] = [
    published(
        "T1",
        0.5,
        1.6,
        "§5.4: Norman 0.9, Higuchi & Sakai 1.6 N·m (51 cars); the card says 0.3–1.2",
    ),
    card("T2", 8.0, 25.0),
    published(
        "T3",
        5.0,
        15.0,
        "§5.4: unchanged; published 7.9 / 10.2 N·m/g",
    ),
    card("T4", 1.5, 3.0),
    card("T5", 0.01, 0.05),
    published(
        "T6",
        0.10,
        0.40,
        "§5.4: a published designed car gives 0.37 N·m/deg at 97 km/h; the card says 0.10–0.35",
    ),
    card("T7", 0.6, 2.4),
    card("T8", 1.0, 6.0),
    published("T9", 1.0, 6.0, "§5.4: 1–6 deg at the default T* = 1.5 N·m"),
    card("T10", 0.08, 0.25),
    card("T11", 3.0, 10.0),
    card("T12", -20.0, 30.0),
    card("R1", 2.0, 8.0),
    published(
        "R2",
        0.8,
        1.6,
        "§5.4: Balachandran & Gerdes 0.27–1.42 g/100°, Acura TSX ≈ 1.2; the card says 1.0–1.8",
    ),
    card("R3", 0.20, 0.35),
    card("R4", 0.7, 1.0),
    card("R5", 0.85, 1.0),
    card("R6", 0.03, 0.12),
    card("R7", 0.08, 0.20),
    card("R8", 0.03, 0.10),
    card("R9", 0.10, 0.20),
    card("R10", 1.5, 4.0),
    card("R11", 1.0, 1.4),
    card("S1", 55.0, 110.0),
    card("S2", -3.0, 0.0),
    card("S3", 3.0, 6.0),
    card("S4", 0.03, 0.10),
    card("S5", 1.0, 1.5),
    card("E1", 20.0, 35.0),
    RealismRange {
        id: "E2",
        range: None,
        source: "§5.4: informational (a car without ESC may fail FMVSS 126)",
    },
    RealismRange {
        id: "E3",
        range: None,
        source: "§5.4: informational (a car without ESC may fail FMVSS 126)",
    },
    published(
        "E4",
        1.83,
        4.0,
        "§5.4: FMVSS 126 minimum 1.83 m; a responsive car exceeds 3 m",
    ),
];

/// The number of metrics with a realism range (all but E2 and E3).
pub const COUNTED_METRICS: usize = 30;

/// The realism range of metric `id`, `None` for an unknown id.
pub fn realism_range(id: &str) -> Option<&'static RealismRange> {
    REALISM_RANGES.iter().find(|r| r.id == id)
}

/// A counted metric outside its realism range.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RealismOutside {
    pub id: String,
    pub value: f64,
    pub unit: String,
    pub min: f64,
    pub max: f64,
}

/// How many of the counted metrics lie inside their realism ranges. Always
/// `inside + outside.len() + undecided.len() + refused.len() == counted`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RealismReport {
    /// Counted metrics inside their range.
    pub inside: usize,
    /// Metrics with a realism range (30).
    pub counted: usize,
    /// Counted metrics with a value outside their range, in catalogue order.
    pub outside: Vec<RealismOutside>,
    /// Counted metrics with a censored value whose bound cannot place it (R10 "≥ 3 Hz" against
    /// 1.5–4 Hz): neither in nor out, and never counted as inside.
    pub undecided: Vec<String>,
    /// Counted metrics without a value (refused, or absent from the list): neither in nor out.
    pub refused: Vec<String>,
}

/// Checks `metrics` against the realism table.
pub fn realism_report(metrics: &[MetricResult]) -> RealismReport {
    let mut report = RealismReport {
        inside: 0,
        counted: 0,
        outside: Vec::new(),
        undecided: Vec::new(),
        refused: Vec::new(),
    };
    for entry in &REALISM_RANGES {
        let Some((min, max)) = entry.range else {
            continue;
        };
        report.counted += 1;
        let metric = metrics.iter().find(|m| m.id == entry.id);
        let Some((m, v)) = metric.and_then(|m| m.value.map(|v| (m, v))) else {
            report.refused.push(entry.id.to_string());
            continue;
        };
        match decide_within(v, m.censored, min, max) {
            Some(true) => report.inside += 1,
            Some(false) => report.outside.push(RealismOutside {
                id: entry.id.to_string(),
                value: v,
                unit: m.unit.clone(),
                min,
                max,
            }),
            None => report.undecided.push(entry.id.to_string()),
        }
    }
    report
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::catalogue::CATALOGUE;

    fn metric(id: &str, unit: &str, value: Option<f64>) -> MetricResult {
        MetricResult {
            unit: unit.into(),
            value,
            refused: value.is_none().then(|| "its case did not run".to_string()),
            ..MetricResult::without_value(id, "", None)
        }
    }

    #[test]
    fn a_censored_value_is_inside_only_where_its_bound_decides() {
        use crate::metrics::report::Censored;
        let censored = |id: &str, v: f64| MetricResult {
            censored: Some(Censored::Above),
            ..metric(id, "Hz", Some(v))
        };
        // R10 "≥ 3 Hz" against 1.5–4 Hz: the true value may lie above 4 Hz.
        let r = realism_report(&[censored("R10", 3.0)]);
        assert_eq!(
            (r.inside, r.undecided.clone()),
            (0, vec!["R10".to_string()])
        );
        // "≥ 5 Hz" is already above the 4 Hz top: outside for certain.
        let r = realism_report(&[censored("R10", 5.0)]);
        assert_eq!(r.outside.len(), 1);
        assert_eq!(
            r.inside + r.outside.len() + r.undecided.len() + r.refused.len(),
            r.counted
        );
    }

    #[test]
    fn the_table_covers_the_catalogue_in_order_and_counts_30() {
        let ids: Vec<&str> = REALISM_RANGES.iter().map(|r| r.id).collect();
        let catalogue: Vec<&str> = CATALOGUE.iter().map(|d| d.id).collect();
        assert_eq!(ids, catalogue);
        let counted: Vec<&str> = REALISM_RANGES
            .iter()
            .filter(|r| r.range.is_some())
            .map(|r| r.id)
            .collect();
        assert_eq!(counted.len(), COUNTED_METRICS);
        assert!(!counted.contains(&"E2") && !counted.contains(&"E3"));
        for r in &REALISM_RANGES {
            if let Some((lo, hi)) = r.range {
                assert!(lo < hi, "{}: [{lo}, {hi}]", r.id);
            }
        }
    }

    #[test]
    fn section_5_4_overrides_the_cards() {
        let range = |id: &str| realism_range(id).and_then(|r| r.range);
        assert_eq!(range("T1"), Some((0.5, 1.6)));
        assert_eq!(range("T3"), Some((5.0, 15.0)));
        assert_eq!(range("T6"), Some((0.10, 0.40)));
        assert_eq!(range("T9"), Some((1.0, 6.0)));
        assert_eq!(range("R2"), Some((0.8, 1.6)));
        assert_eq!(range("E4"), Some((1.83, 4.0)));
        assert_eq!(range("T12"), Some((-20.0, 30.0)));
        assert_eq!(range("S2"), Some((-3.0, 0.0)));
        assert_eq!(range("E2"), None);
        assert!(realism_range("X9").is_none());
    }

    #[test]
    fn the_report_counts_inside_outside_and_refused() {
        let metrics = vec![
            metric("T1", "N·m", Some(0.9)),      // inside
            metric("T6", "N·m/deg", Some(0.48)), // above 0.40
            metric("T9", "deg", Some(1.0)),      // on the lower bound: inside
            metric("R2", "g/100deg", Some(1.7)), // above 1.6 (the card's 1.8 no longer applies)
            metric("S2", "deg/g", Some(-1.7)),   // inside a negative range
            metric("E2", "%", Some(700.0)),      // informational: not counted
            metric("E4", "m", None),             // refused
        ];
        let r = realism_report(&metrics);
        assert_eq!(r.counted, 30);
        assert_eq!(r.inside, 3);
        let out: Vec<(&str, f64)> = r.outside.iter().map(|o| (o.id.as_str(), o.value)).collect();
        assert_eq!(out, vec![("T6", 0.48), ("R2", 1.7)]);
        assert_eq!(
            (
                r.outside[0].min,
                r.outside[0].max,
                r.outside[0].unit.as_str()
            ),
            (0.10, 0.40, "N·m/deg")
        );
        // The 25 counted metrics not in the list and the refused E4 are neither in nor out.
        assert_eq!(r.refused.len(), 25);
        assert!(r.refused.contains(&"E4".to_string()));
        assert!(!r.refused.contains(&"E2".to_string()));
        assert!(r.undecided.is_empty());
        assert_eq!(
            r.inside + r.outside.len() + r.undecided.len() + r.refused.len(),
            r.counted
        );
    }
}
