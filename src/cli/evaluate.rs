//! `epas-tuner evaluate`: the whole test plan against the 32 metrics' targets, as a table or
//! JSON. Also owns what other subcommands print the same way: the metric table (`measure`),
//! a target as text (`robustness`), and an evaluation with its progress on stderr (`check`).

use std::io::Write as _;
use std::path::PathBuf;

use clap::Args;

use epas_tuner::evaluation::{EvalOptions, Evaluation, MetricResult, Progress, evaluate};
use epas_tuner::metrics::realism::RealismReport;
use epas_tuner::metrics::report::format_value;
use epas_tuner::setup::Setup;
use epas_tuner::sim::engine::Channels;

use super::shared::{PresetArg, write_atomic};
use super::{CliResult, Failure, progress, runtime, stdout_failure};

/// Run the whole test plan and report the 32 metrics against their targets.
#[derive(Debug, Args)]
#[command(
    after_help = "Example:\n  epas-tuner evaluate --preset presets/sedan.json --json --out sedan-report.json"
)]
pub(super) struct EvaluateArgs {
    #[command(flatten)]
    preset: PresetArg,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
    /// Also write the JSON report to this file.
    #[arg(long)]
    out: Option<PathBuf>,
}

impl EvaluateArgs {
    pub(super) fn run(self) -> CliResult {
        let setup = self.preset.load()?;
        // The output holds metrics, cost and verdicts, no trace.
        let options = EvalOptions {
            base_dir: self.preset.base_dir(),
            channels: Channels::Required,
            ..EvalOptions::default()
        };
        let eval = evaluate_with_progress(&setup, &options, "evaluate")?;
        let text = serde_json::to_string_pretty(&eval).map_err(runtime)?;
        if let Some(path) = &self.out {
            write_atomic(path, &text).map_err(runtime)?;
        }
        if self.json {
            outln!("{text}");
        } else {
            print_table(&eval.metrics)?;
            outln!("{}", realism_line(&eval.realism));
            print_cases(&eval)?;
            match eval.cost {
                Some(j) => outln!("cost J = {j:.5} (seed eq. 4 over the weighted targets)"),
                None => outln!("cost J: not available (a weighted metric was refused)"),
            }
            outln!("wall time {:.0} ms", eval.timing.wall_ms);
        }
        Ok(())
    }
}

/// [`evaluate`] with its progress on stderr, one step per finished case (the total is known
/// from the first case on: the full FMVSS series grows once "A" is known).
pub(super) fn evaluate_with_progress(
    setup: &Setup,
    options: &EvalOptions,
    label: &str,
) -> Result<Evaluation, Failure> {
    let shown: std::sync::OnceLock<progress::Progress> = std::sync::OnceLock::new();
    let result = evaluate(setup, options, &|p: Progress| match p {
        Progress::CaseFinished {
            id,
            ok,
            done,
            total,
            ..
        } => {
            let p = shown.get_or_init(|| progress::Progress::new(label, total as u64, "cases"));
            p.set_total(total as u64);
            p.set(done as u64, &if ok { id } else { format!("{id} failed") });
        }
    });
    if let Some(p) = shown.get() {
        p.finish();
    }
    result.map_err(runtime)
}

/// A target as text: `a .. b`, or `≤ b` / `≥ a` for a one-sided one (never ±inf).
pub(super) fn fmt_target(min: f64, max: f64) -> String {
    match (min.is_finite(), max.is_finite()) {
        (true, true) => format!("{} .. {}", format_value(min), format_value(max)),
        (false, true) => format!("≤ {}", format_value(max)),
        (true, false) => format!("≥ {}", format_value(min)),
        (false, false) => "any".to_string(),
    }
}

/// `realism: 27/30 inside (outside: T6 0.4840 N·m/deg [0.1, 0.4], …; refused: E4) (…)`.
fn realism_line(r: &RealismReport) -> String {
    let mut notes = Vec::new();
    if !r.outside.is_empty() {
        let list: Vec<String> = r
            .outside
            .iter()
            .map(|o| {
                format!(
                    "{} {} {} [{}, {}]",
                    o.id,
                    format_value(o.value),
                    o.unit,
                    o.min,
                    o.max
                )
            })
            .collect();
        notes.push(format!("outside: {}", list.join(", ")));
    }
    if !r.undecided.is_empty() {
        notes.push(format!(
            "undecided (censored beyond the analysed band): {}",
            r.undecided.join(", ")
        ));
    }
    if !r.refused.is_empty() {
        notes.push(format!("refused: {}", r.refused.join(", ")));
    }
    let notes = if notes.is_empty() {
        String::new()
    } else {
        format!(" ({})", notes.join("; "))
    };
    format!(
        "realism: {}/{} inside{notes} (METRICS.md §5.4 ranges, not the targets)",
        r.inside, r.counted
    )
}

pub(super) fn print_table(metrics: &[MetricResult]) -> CliResult {
    outln!(
        "{:<4} {:<52} {:>10} {:<12} {:>21} {:<6}",
        "id",
        "metric",
        "value",
        "unit",
        "target",
        "within"
    );
    for m in metrics {
        // "≥ 3.000" for a value censored at the analysed band's edge (R10).
        let value = m.value.map_or_else(
            || "refused".to_string(),
            |v| format!("{}{}", m.bound_mark(), format_value(v)),
        );
        let target = m
            .target
            .map_or_else(String::new, |t| fmt_target(t.min, t.max));
        let within = match m.within {
            Some(true) => "yes",
            Some(false) => "NO",
            None => "",
        };
        outln!(
            "{:<4} {:<52} {:>10} {:<12} {:>21} {:<6}",
            m.id,
            m.name,
            value,
            m.unit,
            target,
            within
        );
        if let Some(reason) = &m.refused {
            outln!("     └ refused: {reason}");
        }
        if let Some(note) = m.threshold_note() {
            outln!("     └ {note}");
        }
    }
    Ok(())
}

fn print_cases(eval: &Evaluation) -> CliResult {
    let failed: Vec<_> = eval.cases.iter().filter(|c| !c.ok).collect();
    outln!(
        "{} cases, {} ok",
        eval.cases.len(),
        eval.cases.len() - failed.len()
    );
    for c in failed {
        outln!(
            "  case {} failed: {}",
            c.id,
            c.error.as_deref().unwrap_or("?")
        );
    }
    let rippling: Vec<_> = eval
        .cases
        .iter()
        .filter_map(|c| Some((c, c.smoothness.as_ref()?.failure()?)))
        .collect();
    outln!(
        "loop smoothness: {} of {} runs with a trace fail (MODEL.md §6.3b)",
        rippling.len(),
        eval.cases.iter().filter(|c| c.smoothness.is_some()).count()
    );
    for (c, why) in rippling {
        outln!("  case {}: {why}", c.id);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_realism_line_names_an_undecided_censored_metric() {
        let report = RealismReport {
            inside: 28,
            counted: 30,
            outside: Vec::new(),
            undecided: vec!["R10".to_string()],
            refused: vec!["E4".to_string()],
        };
        let line = realism_line(&report);
        assert!(
            line.contains("undecided (censored beyond the analysed band): R10; refused: E4"),
            "{line}"
        );
    }
}
