//! `epas-tuner check`: the CI gate. Evaluates the preset (and a baseline preset, or reads a
//! saved `evaluate --json` report as the baseline), judges it with `epas_tuner::check`, writes
//! JUnit XML on request, and exits 3 when the gate fails, so a pipeline stops on a bad
//! calibration and still tells it apart from a broken run (1) or bad input (2).

use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::anyhow;
use clap::Args;

use epas_tuner::check::{BaselineValues, CheckReport, Tolerance, baseline_of, check, junit_xml};
use epas_tuner::evaluation::EvalOptions;
use epas_tuner::plot_data::PlotData;
use epas_tuner::setup::load::load_setup;

use super::evaluate::evaluate_with_progress;
use super::shared::{PresetArg, base_dir, check_range, truncate, write_atomic};
use super::{CliResult, Failure, bad, runtime, stdout_failure};

/// The CI gate: evaluate the preset and exit 3 when a metric weighted in the cost is
/// outside its target or refused, a case fails, or (with --baseline) a metric moved by
/// more than its tolerance. 0 when it passes, 1 when the run broke, 2 on bad input.
///
/// Example: epas-tuner check --preset tuned.json --baseline presets/sedan.json --junit
/// check.xml
#[derive(Debug, Args)]
pub(super) struct CheckArgs {
    #[command(flatten)]
    preset: PresetArg,
    /// A baseline preset (evaluated) or a saved `evaluate --json` report.
    #[arg(long)]
    baseline: Option<PathBuf>,
    /// Write the verdict as JUnit XML (one test case per metric and per plan case).
    #[arg(long, value_name = "FILE")]
    junit: Option<PathBuf>,
    /// Write a self-contained HTML report (DIR/index.html: the hysteresis over the
    /// baseline's, the metric bars against their bands, frequency responses, SWD runs).
    #[arg(long, value_name = "DIR")]
    report: Option<PathBuf>,
    /// A metric regresses when it moves by more than this percentage of its baseline value
    /// (or 1 % of its target band, whichever is larger).
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
    tolerance_pct: f64,
    /// Print the whole verdict as JSON.
    #[arg(long)]
    json: bool,
}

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
    let evaluation = evaluate_with_progress(&setup, &options, "baseline")?;
    let plots = PlotData::from_evaluation(&evaluation, &setup);
    Ok((baseline_of(&evaluation), Some(plots)))
}

impl CheckArgs {
    pub(super) fn run(self) -> CliResult {
        let tolerance_pct = self.tolerance_pct;
        check_range("--tolerance-pct", tolerance_pct, 0.0, false, 100.0, "%")?;
        let setup = self.preset.load()?;
        // The baseline first: a bad baseline file is reported before the evaluation runs.
        let baseline = self.baseline.as_deref();
        let (baseline_values, baseline_plots) = match baseline.map(read_baseline).transpose()? {
            Some((values, plots)) => (Some(values), plots),
            None => (None, None),
        };
        let options = EvalOptions {
            base_dir: self.preset.base_dir(),
            ..EvalOptions::default()
        };
        let evaluation = evaluate_with_progress(&setup, &options, "check")?;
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
        if let Some(path) = &self.junit {
            write_atomic(path, &junit_xml(&report)).map_err(runtime)?;
        }
        if let Some(dir) = &self.report {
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
        if self.json {
            outln!(
                "{}",
                serde_json::to_string_pretty(&report).map_err(runtime)?
            );
        } else {
            print_verdict(&report, tolerance_pct)?;
        }
        if report.passed {
            Ok(())
        } else {
            Err(Failure::CheckFailed)
        }
    }
}

/// The verdict as text: a line per failing metric and per failed case, then the summary.
fn print_verdict(report: &CheckReport, tolerance_pct: f64) -> CliResult {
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
    Ok(())
}
