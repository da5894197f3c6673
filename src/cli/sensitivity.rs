//! `epas-tuner sensitivity`: the seed's Figure 12 table from the command line, one-at-a-time
//! sweeps of the ECU functions with their progress, printed as a table or JSON.

use std::io::Write as _;
use std::path::PathBuf;

use anyhow::anyhow;
use clap::Args;

use epas_tuner::evaluation::{Channels, EvalOptions};
use epas_tuner::optimise::sensitivity::{
    SensitivityError, SensitivitySpec, SensitivityTable, run_sensitivity,
};

use super::shared::{PresetArg, read_json, truncate};
use super::{CliResult, bad, progress, runtime, stdout_failure};

/// Most points per parameter of a sensitivity sweep: each is a whole 46-case evaluation.
const MAX_SENSITIVITY_STEPS: usize = 1000;

/// One-at-a-time sensitivity of every metric to the ECU functions (seed eq. 3, Figure 12).
#[derive(Debug, Args)]
#[command(
    after_help = "Example:\n  epas-tuner sensitivity --preset presets/sedan.json --steps 5 --json"
)]
pub(super) struct SensitivityArgs {
    #[command(flatten)]
    preset: PresetArg,
    /// A sensitivity spec (JSON: params with min/max, steps); default: the paper's set.
    #[arg(long)]
    spec: Option<PathBuf>,
    /// Points per parameter (overrides the spec).
    #[arg(long)]
    steps: Option<usize>,
    #[arg(long)]
    json: bool,
}

impl SensitivityArgs {
    pub(super) fn run(self) -> CliResult {
        let setup = self.preset.load()?;
        let mut spec: SensitivitySpec = match &self.spec {
            Some(p) => read_json(p)?,
            None => SensitivitySpec::paper(),
        };
        if let Some(n) = self.steps {
            spec.steps = n;
        }
        if !(2..=MAX_SENSITIVITY_STEPS).contains(&spec.steps) {
            return Err(bad(anyhow!(
                "--steps = {}: expected 2 to {MAX_SENSITIVITY_STEPS} points per parameter (each \
                 is a full evaluation)",
                spec.steps
            )));
        }
        // A study keeps each evaluation's metrics and cost, no trace.
        let options = EvalOptions {
            base_dir: self.preset.base_dir(),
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
        if self.json {
            outln!("{}", serde_json::to_string_pretty(&table).map_err(runtime)?);
            return Ok(());
        }
        print_table(&table)
    }
}

/// The % change of every metric (a row) over each parameter's range (a column), then the
/// ranges.
fn print_table(table: &SensitivityTable) -> CliResult {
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
