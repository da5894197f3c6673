//! `epas-tuner check`: the CI gate. Evaluates the preset (and a baseline preset, or reads a
//! saved `evaluate --json` report as the baseline), judges it with `epas_tuner::check`, writes
//! JUnit XML on request, and exits 3 when the gate fails, so a pipeline stops on a bad
//! calibration and still tells it apart from a broken run (1) or bad input (2).

use std::io::Write as _;
use std::path::Path;

use anyhow::anyhow;
use epas_tuner::check::{BaselineValues, Tolerance, baseline_of, check, junit_xml};
use epas_tuner::evaluation::EvalOptions;
use epas_tuner::plot_data::PlotData;
use epas_tuner::setup::load::load_setup;

use super::{
    CliResult, Failure, bad, base_dir, check_range, load, runtime, stdout_failure, truncate,
    write_atomic,
};

/// The baseline: a saved report (a JSON object with a `metrics` list of `{id, value}`) or a
/// preset, which is evaluated (then its plots are drawn under the checked ones in the report).
fn read_baseline(path: &Path) -> Result<(BaselineValues, Option<PlotData>), Failure> {
    let label = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| bad(anyhow!("{label}: cannot read the baseline: {e}")))?;
    let json: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| bad(anyhow!("{label}: the baseline is not JSON: {e}")))?;
    if let Some(metrics) = json
        .get("metrics")
        .filter(|_| json.get("vehicle").is_none())
    {
        let list = metrics.as_array().ok_or_else(|| {
            bad(anyhow!(
                "{label}: `metrics` must be a list of {{\"id\", \"value\"}}"
            ))
        })?;
        let mut values = BaselineValues::new();
        for (i, m) in list.iter().enumerate() {
            let id = m
                .get("id")
                .and_then(|v| v.as_str())
                .ok_or_else(|| bad(anyhow!("{label}: `metrics[{i}].id` must be a string")))?;
            let value = match m.get("value") {
                None | Some(serde_json::Value::Null) => None,
                Some(v) => Some(v.as_f64().ok_or_else(|| {
                    bad(anyhow!(
                        "{label}: `metrics[{i}].value` must be a number or null, found {v}"
                    ))
                })?),
            };
            values.insert(id.to_owned(), value);
        }
        return Ok((values, None));
    }
    let setup = load_setup(path).map_err(bad)?;
    let options = EvalOptions {
        base_dir: base_dir(Some(path)),
        ..EvalOptions::default()
    };
    let evaluation = super::evaluate_with_progress(&setup, &options, "baseline")?;
    let plots = PlotData::from_evaluation(&evaluation, &setup);
    Ok((baseline_of(&evaluation), Some(plots)))
}

pub(super) fn check_cmd(
    preset: Option<&Path>,
    baseline: Option<&Path>,
    junit: Option<&Path>,
    report_dir: Option<&Path>,
    tolerance_pct: f64,
    json: bool,
) -> CliResult {
    check_range("--tolerance-pct", tolerance_pct, 0.0, false, 100.0, "%")?;
    let setup = load(preset)?;
    // The baseline first: a bad baseline file is reported before the evaluation runs.
    let (baseline_values, baseline_plots) = match baseline.map(read_baseline).transpose()? {
        Some((values, plots)) => (Some(values), plots),
        None => (None, None),
    };
    let options = EvalOptions {
        base_dir: base_dir(preset),
        ..EvalOptions::default()
    };
    let evaluation = super::evaluate_with_progress(&setup, &options, "check")?;
    let label = baseline.map(|p| p.display().to_string());
    let tolerance = Tolerance {
        relative: tolerance_pct / 100.0,
        ..Tolerance::default()
    };
    let report = check(
        &evaluation,
        &setup,
        label.as_deref().zip(baseline_values.as_ref()),
        tolerance,
    );
    if let Some(path) = junit {
        write_atomic(path, &junit_xml(&report)).map_err(runtime)?;
    }
    if let Some(dir) = report_dir {
        std::fs::create_dir_all(dir).map_err(|e| {
            runtime(anyhow!(
                "{}: cannot create the report folder: {e}",
                dir.display()
            ))
        })?;
        let plots = PlotData::from_evaluation(&evaluation, &setup);
        let page = epas_tuner::report::html(&report, &plots, baseline_plots.as_ref());
        write_atomic(&dir.join("index.html"), &page).map_err(runtime)?;
    }
    if json {
        outln!(
            "{}",
            serde_json::to_string_pretty(&report).map_err(runtime)?
        );
    } else {
        for m in report.metrics.iter().filter(|m| !m.failures.is_empty()) {
            outln!(
                "FAIL {:<4} {:<44} {}",
                m.id,
                truncate(&m.name, 44),
                m.failures.join("; ")
            );
        }
        for c in report.cases.iter().filter(|c| !c.ok) {
            outln!(
                "FAIL case {:<12} {}",
                c.id,
                c.error.as_deref().unwrap_or("the case failed")
            );
        }
        let gated = report.metrics.iter().filter(|m| m.weight > 0.0).count();
        outln!(
            "check {}: {} of {} metrics fail ({gated} weighted in the cost{}), {} of {} cases fail; J = {}",
            if report.passed { "passed" } else { "FAILED" },
            report.failed_metrics,
            report.metrics.len(),
            report.baseline.as_ref().map_or(String::new(), |b| format!(
                "; every metric against {b} within ±{tolerance_pct} % or 1 % of its target band"
            )),
            report.failed_cases,
            report.cases.len(),
            report.cost.map_or("—".to_owned(), |c| format!("{c:.5}"))
        );
    }
    if report.passed {
        Ok(())
    } else {
        Err(Failure::CheckFailed)
    }
}
