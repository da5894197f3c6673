//! The CI gate (`epas-tuner check`): an evaluation judged against its preset's targets and,
//! optionally, against a baseline's metrics (a regression gate), and the verdict as JUnit XML
//! for Jenkins and GitLab. Pure data in, data out: the CLI runs the evaluations.
//!
//! A check fails on: a metric with a weight > 0 in the cost (eq. 7) outside its target or
//! refused; a plan case that failed; with a baseline, any metric that moved by more than its
//! tolerance, or that had a value in the baseline and has none now. Metrics with weight 0 are
//! reported, never gating: the preset says they are not tuned for.

use std::collections::BTreeMap;

use serde::Serialize;

use epas_core::evaluation::Evaluation;
use epas_core::metrics::report::MetricResult;
use epas_core::setup::Setup;

/// How far a metric may move against the baseline before it is a regression: the larger of
/// `relative` × |baseline value| and `band_fraction` × the width of its target band (so a
/// metric near zero is not held to a tolerance of nothing).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Tolerance {
    pub relative: f64,
    pub band_fraction: f64,
}

impl Default for Tolerance {
    fn default() -> Self {
        Self {
            relative: 0.02,
            band_fraction: 0.01,
        }
    }
}

/// One metric's verdict.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MetricCheck {
    pub id: String,
    pub name: String,
    pub unit: String,
    pub value: Option<f64>,
    pub target_min: Option<f64>,
    pub target_max: Option<f64>,
    pub weight: f64,
    pub within: Option<bool>,
    pub refused: Option<String>,
    pub baseline: Option<f64>,
    /// `value − baseline`.
    pub change: Option<f64>,
    /// The tolerance the change was held to, in the metric's unit.
    pub tolerance: Option<f64>,
    /// Why the metric fails the gate (empty when it passes).
    pub failures: Vec<String>,
    /// Extra figures a reader wants beside the value (T9 at its other thresholds, see
    /// [`MetricResult::threshold_note`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

/// One plan case's verdict.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseCheck {
    pub id: String,
    pub manoeuvre: String,
    pub ok: bool,
    pub error: Option<String>,
}

/// The verdict of a check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CheckReport {
    pub preset: String,
    pub baseline: Option<String>,
    pub tolerance: Tolerance,
    pub cost: Option<f64>,
    pub metrics: Vec<MetricCheck>,
    pub cases: Vec<CaseCheck>,
    pub failed_metrics: usize,
    pub failed_cases: usize,
    pub passed: bool,
}

/// The baseline's metric values by id (a baseline preset's evaluation, or a saved
/// `evaluate --json` report); `None` for a metric it has no value of.
pub type BaselineValues = BTreeMap<String, Option<f64>>;

/// The baseline values of an evaluation.
pub fn baseline_of(evaluation: &Evaluation) -> BaselineValues {
    evaluation
        .metrics
        .iter()
        .map(|m| (m.id.clone(), m.value))
        .collect()
}

/// Judges `evaluation` of `setup` (see the module doc).
pub fn check(
    evaluation: &Evaluation,
    setup: &Setup,
    baseline: Option<(&str, &BaselineValues)>,
    tolerance: Tolerance,
) -> CheckReport {
    let metrics: Vec<MetricCheck> = evaluation
        .metrics
        .iter()
        .map(|m| metric_check(m, setup, baseline.map(|(_, b)| b), tolerance))
        .collect();
    let cases: Vec<CaseCheck> = evaluation
        .cases
        .iter()
        .map(|c| CaseCheck {
            id: c.id.clone(),
            manoeuvre: c.manoeuvre.clone(),
            ok: c.ok,
            error: c.error.clone(),
        })
        .collect();
    let failed_metrics = metrics.iter().filter(|m| !m.failures.is_empty()).count();
    let failed_cases = cases.iter().filter(|c| !c.ok).count();
    CheckReport {
        preset: evaluation.preset.clone(),
        baseline: baseline.map(|(label, _)| label.to_owned()),
        tolerance,
        cost: evaluation.cost,
        metrics,
        cases,
        failed_metrics,
        failed_cases,
        passed: failed_metrics == 0 && failed_cases == 0,
    }
}

fn metric_check(
    m: &MetricResult,
    setup: &Setup,
    baseline: Option<&BaselineValues>,
    tolerance: Tolerance,
) -> MetricCheck {
    let target = setup.targets.get(&m.id);
    let weight = target.map_or(0.0, |t| t.weight);
    let finite = |v: f64| v.is_finite().then_some(v);
    let (target_min, target_max) = (
        target.and_then(|t| finite(t.min)),
        target.and_then(|t| finite(t.max)),
    );
    let mut failures = Vec::new();
    if weight > 0.0 {
        match (&m.refused, m.within) {
            (Some(why), _) => failures.push(format!("refused: {why}")),
            (None, Some(false)) => failures.push(format!(
                "{} {} is outside its target {}",
                m.value
                    .map_or("—".to_owned(), |v| format!("{}{v:.4}", m.bound_mark())),
                m.unit,
                band_text(target_min, target_max)
            )),
            (None, None) => failures.push(
                "undecided: the censored value does not show whether it meets the target"
                    .to_owned(),
            ),
            (None, Some(true)) => {}
        }
    }
    let base = baseline.and_then(|b| b.get(&m.id).copied().flatten());
    let mut change = None;
    let mut allowed = None;
    if let Some(b) = base {
        let band = match (target_min, target_max) {
            (Some(lo), Some(hi)) => hi - lo,
            _ => 0.0,
        };
        let tol = (tolerance.relative * b.abs()).max(tolerance.band_fraction * band);
        allowed = Some(tol);
        match m.value {
            Some(v) => {
                let d = v - b;
                change = Some(d);
                if d.abs() > tol {
                    failures.push(format!(
                        "moved {d:+.4} {} from the baseline's {b:.4} (tolerance ±{tol:.4})",
                        m.unit
                    ));
                }
            }
            None => failures.push(format!(
                "the baseline has {b:.4} {}, this evaluation none ({})",
                m.unit,
                m.refused.as_deref().unwrap_or("no value")
            )),
        }
    }
    MetricCheck {
        id: m.id.clone(),
        name: m.name.clone(),
        unit: m.unit.clone(),
        value: m.value,
        target_min,
        target_max,
        weight,
        within: m.within,
        refused: m.refused.clone(),
        baseline: base,
        change,
        tolerance: allowed,
        failures,
        note: m.threshold_note(),
    }
}

fn band_text(min: Option<f64>, max: Option<f64>) -> String {
    match (min, max) {
        (Some(a), Some(b)) => format!("[{a}, {b}]"),
        (Some(a), None) => format!("≥ {a}"),
        (None, Some(b)) => format!("≤ {b}"),
        (None, None) => "(none)".to_owned(),
    }
}

/// Text with the five XML special characters escaped (attribute-safe), and control characters
/// other than tab and newline dropped (XML 1.0 cannot carry them). The HTML report uses it too.
pub fn xml_escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' | '\n' => out.push(c),
            c if (c as u32) < 0x20 => {}
            c => out.push(c),
        }
    }
    out
}

/// The report as JUnit XML: a suite `metrics` with one test case per metric (classname
/// `epas-tuner.metrics`), a suite `cases` with one per plan case; a failing metric or case
/// carries a `<failure>` with its reasons.
pub fn junit_xml(report: &CheckReport) -> String {
    let mut xml = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let tests = report.metrics.len() + report.cases.len();
    let failures = report.failed_metrics + report.failed_cases;
    xml.push_str(&format!(
        "<testsuites name=\"epas-tuner check {}\" tests=\"{tests}\" failures=\"{failures}\">\n",
        xml_escape(&report.preset)
    ));
    xml.push_str(&format!(
        "  <testsuite name=\"metrics\" tests=\"{}\" failures=\"{}\">\n",
        report.metrics.len(),
        report.failed_metrics
    ));
    for m in &report.metrics {
        let name = format!("{} {}", m.id, m.name);
        let value = m
            .value
            .map_or_else(|| "refused".to_owned(), |v| format!("{v} {}", m.unit));
        xml.push_str(&format!(
            "    <testcase classname=\"epas-tuner.metrics\" name=\"{}\">\n      <system-out>{}</system-out>\n",
            xml_escape(&name),
            xml_escape(&format!(
                "value {value}; target {}; weight {}",
                band_text(m.target_min, m.target_max),
                m.weight
            ))
        ));
        if !m.failures.is_empty() {
            let text = m.failures.join("; ");
            xml.push_str(&format!(
                "      <failure message=\"{}\">{}</failure>\n",
                xml_escape(&text),
                xml_escape(&text)
            ));
        }
        xml.push_str("    </testcase>\n");
    }
    xml.push_str("  </testsuite>\n");
    xml.push_str(&format!(
        "  <testsuite name=\"cases\" tests=\"{}\" failures=\"{}\">\n",
        report.cases.len(),
        report.failed_cases
    ));
    for c in &report.cases {
        xml.push_str(&format!(
            "    <testcase classname=\"epas-tuner.cases.{}\" name=\"{}\">\n",
            xml_escape(&c.manoeuvre),
            xml_escape(&c.id)
        ));
        if !c.ok {
            let why = c.error.as_deref().unwrap_or("the case failed");
            xml.push_str(&format!(
                "      <failure message=\"{}\">{}</failure>\n",
                xml_escape(why),
                xml_escape(why)
            ));
        }
        xml.push_str("    </testcase>\n");
    }
    xml.push_str("  </testsuite>\n</testsuites>\n");
    xml
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xml_special_characters_and_controls_are_escaped() {
        assert_eq!(
            xml_escape("a<b & \"c\" > 'd'\u{1}\n"),
            "a&lt;b &amp; &quot;c&quot; &gt; &apos;d&apos;\n"
        );
    }
}
