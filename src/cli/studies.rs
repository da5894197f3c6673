//! `epas-tuner sensitivity` and `epas-tuner optimise`: the seed's Figure 12 table and its EGO
//! studies from the command line, with their progress, tables and files.

use std::io::Write as _;
use std::path::Path;

use anyhow::anyhow;
use epas_tuner::evaluation::{Channels, EvalOptions};

use super::*;

/// Most points per parameter of a sensitivity sweep: each is a whole 46-case evaluation.
const MAX_SENSITIVITY_STEPS: usize = 1000;

pub(super) fn sensitivity_cmd(
    preset: Option<&Path>,
    spec: Option<&Path>,
    steps: Option<usize>,
    json: bool,
) -> CliResult {
    use epas_tuner::optimise::sensitivity::{SensitivityError, SensitivitySpec, run_sensitivity};
    let setup = load(preset)?;
    let mut spec: SensitivitySpec = match spec {
        Some(p) => read_json(p)?,
        None => SensitivitySpec::paper(),
    };
    if let Some(n) = steps {
        spec.steps = n;
    }
    if !(2..=MAX_SENSITIVITY_STEPS).contains(&spec.steps) {
        return Err(bad(anyhow!(
            "--steps = {}: expected 2 to {MAX_SENSITIVITY_STEPS} points per parameter (each is \
             a full evaluation)",
            spec.steps
        )));
    }
    // A study keeps each evaluation's metrics and cost, no trace.
    let options = EvalOptions {
        base_dir: base_dir(preset),
        channels: Channels::Required,
        ..EvalOptions::default()
    };
    // A bar on a terminal; into a pipe or a log one line per step (a carriage return there
    // ran every count together: "1/35 evaluations2/35 evaluations").
    let shown: std::sync::OnceLock<progress::Progress> = std::sync::OnceLock::new();
    let result = run_sensitivity(&setup, &spec, &options, &|done, total| {
        shown
            .get_or_init(|| progress::Progress::new("sensitivity", total as u64, "evaluations"))
            .set(done as u64, "");
    });
    if let Some(p) = shown.get() {
        p.finish();
    }
    let table = result.map_err(|e| match e {
        // The spec named something the preset cannot sweep: the user's input.
        SensitivityError::Invalid(_) => bad(e),
        SensitivityError::Cancelled => runtime(e),
    })?;
    if json {
        outln!("{}", serde_json::to_string_pretty(&table).map_err(runtime)?);
        return Ok(());
    }
    out!("{:<6}", "metric");
    for row in &table.rows {
        out!(" {:>12}", truncate(row.param.display_name(), 12));
    }
    outln!();
    for (k, def) in epas_tuner::metrics::catalogue::CATALOGUE.iter().enumerate() {
        out!("{:<6}", def.id);
        for row in &table.rows {
            let cell = &row.cells[k];
            match cell.change_pct {
                Some(c) => out!(" {:>11.1}%", c),
                None => out!(" {:>12}", "n/a"),
            }
        }
        outln!();
    }
    outln!(
        "% change = (max/min − 1)·100 over each parameter's range (seed eq. 3 gives max/min·100); n/a: refused somewhere or sign change"
    );
    for row in &table.rows {
        outln!(
            "  {}: {} from {} to {} in {} steps",
            row.param.display_name(),
            row.param.path,
            row.param.min,
            row.param.max,
            row.values.len()
        );
    }
    Ok(())
}

pub(super) fn optimise_cmd(
    preset: Option<&Path>,
    study: Option<&Path>,
    out: &Path,
    json: bool,
) -> CliResult {
    use epas_tuner::optimise::study::{
        StudyError, StudyEvent, StudySpec, ThreeStepSpec, run_study,
    };
    use epas_tuner::setup::load::save_setup_atomic;
    let setup = load(preset)?;
    let spec: StudySpec = match study {
        Some(p) => read_json(p)?,
        None => StudySpec::ThreeStep(ThreeStepSpec::paper()),
    };
    // A study keeps each evaluation's metrics and cost, no trace.
    let options = EvalOptions {
        base_dir: base_dir(preset),
        channels: Channels::Required,
        ..EvalOptions::default()
    };
    let started = std::time::Instant::now();
    let stdout_closed = AtomicBool::new(false);
    let progress = |event: StudyEvent| {
        let line = match event {
            StudyEvent::StepStarted { step, params } => {
                format!("== step {step}: {}", params.join(", "))
            }
            StudyEvent::Iteration { record, .. } => {
                let x: Vec<String> = record.x.iter().map(|v| format!("{v:.5}")).collect();
                let cost = record.cost.map_or_else(
                    || format!("failed ({})", record.failure.clone().unwrap_or_default()),
                    |c| format!("{c:.5}"),
                );
                let best = record
                    .best_cost
                    .map_or_else(|| "-".to_string(), |c| format!("{c:.5}"));
                let guard = if record.guard_lost.is_empty() {
                    String::new()
                } else {
                    format!(
                        "  guard lost: {} (+{:.5})",
                        record.guard_lost.join(", "),
                        record.guard_penalty
                    )
                };
                format!(
                    "step {:<10} iter {:>3}  x [{}]  cost {cost}  best {best}{guard}",
                    record.step,
                    record.iteration,
                    x.join(", ")
                )
            }
            StudyEvent::StepFinished {
                step,
                best_x,
                best_cost,
            } => {
                format!("== {step} done: best x {best_x:?}, cost {best_cost:?}")
            }
        };
        if progress::quiet() {
        } else if json {
            progress::note(&line)
        } else if !stdout_closed.load(Ordering::Relaxed)
            && writeln!(std::io::stdout(), "{line}").is_err()
        {
            // The study must still finish and write its preset when the reader of the progress
            // has gone: the first failed write stops the progress lines, and the summary's
            // write reports the failure (quietly for a closed pipe).
            stdout_closed.store(true, Ordering::Relaxed);
        }
    };
    let result = run_study(&setup, &spec, &options, &progress).map_err(|e| match e {
        // The study file or preset asked for something impossible: the user's input.
        StudyError::Invalid(_) | StudyError::Param(_) => bad(e),
        _ => runtime(e),
    })?;
    // Two files cannot be renamed as one, so the order decides what a kill between the two
    // renames leaves: the history first. It holds the tuned setup in full, so a new history
    // beside the old preset loses nothing and shows as stale (its `tuned` differs from the
    // preset); a new preset is only ever seen with its own history.
    let history_text = serde_json::to_string_pretty(&result).map_err(runtime)?;
    let history_path = out.with_extension("history.json");
    write_atomic(&history_path, &history_text).map_err(runtime)?;
    save_setup_atomic(&result.tuned, out).map_err(runtime)?;
    if json {
        outln!("{history_text}");
        return Ok(());
    }
    outln!();
    for step in &result.steps {
        let x: Vec<String> = step
            .params
            .iter()
            .zip(&step.best_x)
            .map(|(p, v)| format!("{} = {v:.4}", p.display_name()))
            .collect();
        outln!(
            "{:<12} {}  cost {}",
            step.step,
            x.join(", "),
            step.best_cost.map_or("-".into(), |c| format!("{c:.5}"))
        );
        for m in &step.best_metrics {
            let v = m.value.map_or("refused".into(), |v| format!("{v:.4}"));
            let range = match (m.target_min, m.target_max) {
                (Some(a), Some(b)) => format!("[{a}, {b}]"),
                (None, Some(b)) => format!("≤ {b}"),
                (Some(a), None) => format!("≥ {a}"),
                (None, None) => "-".into(),
            };
            let within = match m.within {
                Some(true) => "within",
                Some(false) => "OUTSIDE",
                None => "",
            };
            let dev = m.deviation_band_pct.map_or(String::new(), |d| {
                format!("{d:+.2} % of the band from its middle")
            });
            outln!("    {:<4} {v:>10} {range:<14} {within:<8} {dev}", m.id);
        }
        if !step.on_edge.is_empty() {
            outln!(
                "    best on the box edge: {} (the optimum may lie beyond it)",
                step.on_edge.join(", ")
            );
        }
    }
    if let Some(choice) = &result.global_choice {
        print_global_choice(choice)?;
    }
    let g = &result.guard;
    if g.enabled {
        let ids: Vec<&str> = g.metrics.iter().map(|m| m.id.as_str()).collect();
        outln!(
            "guard: {} metrics kept within their targets ({}); not guarded (outside or refused at the start): {}; {} candidates rejected, {} guard evaluations",
            ids.len(),
            ids.join(", "),
            if g.outside_at_start.is_empty() {
                "none".to_string()
            } else {
                g.outside_at_start.join(", ")
            },
            g.rejected,
            g.evaluations
        );
    } else {
        outln!("guard: off");
    }
    if !result.weights.is_empty() {
        let w: Vec<String> = result
            .weights
            .iter()
            .map(|w| format!("ω_{} = {:.4}", w.id, w.weight))
            .collect();
        outln!("eq. 7 weights: {}", w.join(", "));
    }
    outln!(
        "{} evaluations in {:.1} s{}; tuned preset: {}; history: {}",
        result.evaluations,
        started.elapsed().as_secs_f64(),
        if result.stopped {
            " (stopped early)"
        } else {
            ""
        },
        out.display(),
        history_path.display()
    );
    Ok(())
}

/// The global step's choice as one line: each candidate with its box, score and verdict.
fn print_global_choice(choice: &epas_tuner::optimise::study::GlobalChoice) -> CliResult {
    let rows: Vec<String> = choice
        .rows
        .iter()
        .map(|r| {
            let mark = match (&r.failure, r.chosen) {
                (Some(why), _) => format!(" (failed: {why})"),
                (None, true) => " (chosen)".to_string(),
                (None, false) => String::new(),
            };
            format!(
                "{} [{}, {}] {:.3}{mark}",
                r.param.display_name(),
                r.param.min,
                r.param.max,
                r.score,
            )
        })
        .collect();
    outln!(
        "global step's parameters, by their effect over the box on {} (|ΔM| / target band): {}",
        choice.metrics.join(", "),
        rows.join(", ")
    );
    Ok(())
}
