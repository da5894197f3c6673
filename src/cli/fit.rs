//! `epas-tuner fit`: fits factors on vehicle and steering parameters to measured runs (EGO on
//! the correlation RMS) and writes the fitted preset, with the fit's report beside it.

use std::io::Write as _;
use std::path::Path;
use std::sync::Arc;

use anyhow::anyhow;
use epas_tuner::optimise::fit::{FitError, FitIteration, FitRun, FitSpec, fit};
use epas_tuner::setup::load::save_setup_atomic;

use super::measured::{channel_map, read_and_match};
use super::{CliResult, bad, base_dir, load, read_json, runtime, stdout_failure, write_atomic};

#[allow(clippy::too_many_arguments)]
pub(super) fn fit_cmd(
    preset: Option<&Path>,
    measured_args: &[String],
    params: &Path,
    out: &Path,
    channels: &[String],
    map_file: Option<&Path>,
    evaluations: Option<usize>,
    json: bool,
) -> CliResult {
    let setup = load(preset)?;
    let mut spec: FitSpec = read_json(params)?;
    if let Some(n) = evaluations {
        spec.evaluations = n;
    }
    let map = channel_map(channels, map_file)?;
    let runs: Vec<FitRun> = read_and_match(&setup, measured_args, &map)?
        .into_iter()
        .map(|(label, candidates, trace)| FitRun {
            label,
            trace: Arc::new(trace),
            candidates,
        })
        .collect();
    let labels: Vec<String> = spec.params.iter().map(|p| p.label.clone()).collect();
    let shown = super::progress::Progress::new("fit", spec.evaluations as u64, "evaluations");
    let progress = |it: &FitIteration| {
        let factors: Vec<String> = labels
            .iter()
            .zip(&it.factors)
            .map(|(l, f)| format!("{l} ×{f:.4}"))
            .collect();
        let cost = match (it.cost, &it.failure) {
            (Some(c), _) => format!("{:.3} %", 100.0 * c),
            (None, Some(why)) => format!("failed ({why})"),
            (None, None) => "failed".to_owned(),
        };
        let best = it
            .best_cost
            .map_or("—".to_owned(), |c| format!("{:.3} %", 100.0 * c));
        shown.set(
            it.iteration as u64 + 1,
            &format!("RMS {cost:<10} best {best:<10} {}", factors.join(", ")),
        );
    };
    let result = fit(
        &setup,
        base_dir(preset).as_deref(),
        &spec,
        &runs,
        &Default::default(),
        &progress,
    );
    shown.finish();
    let result = result.map_err(|e| match e {
        FitError::Invalid(_) | FitError::Param(_) => bad(anyhow!("{}: {e}", params.display())),
        _ => runtime(e),
    })?;
    // The report first, then the preset: a kill between the two leaves a new report beside
    // the old preset (the report names every fitted value), never a fitted preset without it.
    let report = serde_json::to_string_pretty(&result).map_err(runtime)?;
    let report_path = out.with_extension("fit.json");
    write_atomic(&report_path, &report).map_err(runtime)?;
    save_setup_atomic(&result.fitted, out).map_err(runtime)?;
    if json {
        outln!("{report}");
        return Ok(());
    }
    outln!(
        "{:<28} {:>8}  {:<44} {:>12} {:>12}",
        "parameter",
        "factor",
        "path",
        "preset",
        "fitted"
    );
    for p in &result.params {
        for (i, (path, before, after)) in p.values.iter().enumerate() {
            let (label, factor) = if i == 0 {
                (p.label.as_str(), format!("{:.4}", p.factor))
            } else {
                ("", String::new())
            };
            outln!("{label:<28} {factor:>8}  {path:<44} {before:>12.6} {after:>12.6}");
        }
    }
    outln!(
        "correlation RMS of relative differences over {} metrics: {:.3} % at the preset → {:.3} % fitted ({} evaluations{})",
        result.metrics.len(),
        100.0 * result.cost_start,
        100.0 * result.cost_best,
        result.history.len(),
        if result.stopped {
            ", stopped early"
        } else {
            ""
        }
    );
    outln!(
        "wrote {} (fitted preset) and {} (report)",
        out.display(),
        report_path.display()
    );
    Ok(())
}
