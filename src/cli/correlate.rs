//! `epas-tuner correlate`: measured runs beside their simulated plan cases, per metric
//! simulated, measured and their differences, with the RMS of the relative differences per
//! run and over all runs.

use std::io::Write as _;

use anyhow::anyhow;
use clap::Args;

use epas_tuner::correlation::{
    RunCorrelation, case_params, choose_case, compare, overall_rms, simulate_cases,
};
use epas_tuner::manoeuvre::plan::ManoeuvreKind;
use epas_tuner::sim::engine::Model;

use super::measured::{ChannelArgs, describe_conditioning, read_and_match};
use super::shared::PresetArg;
use super::{CliResult, bad, runtime, stdout_failure};

/// Set measured runs beside their simulated plan cases: per metric simulated, measured,
/// difference and relative difference, and an RMS summary.
///
/// Example: epas-tuner correlate --measured oc100.mf4 --measured ramp_L.csv=RS-100-L
/// --channel-map logger_map.json
#[derive(Debug, Args)]
pub(super) struct CorrelateArgs {
    #[command(flatten)]
    preset: PresetArg,
    /// A measured run (CSV or MDF4 by extension), matched to the plan case with the same
    /// manoeuvre, speed and direction; `FILE=CASE` names the case. Repeatable.
    #[arg(long, required = true)]
    measured: Vec<String>,
    #[command(flatten)]
    channels: ChannelArgs,
    #[arg(long)]
    json: bool,
}

impl CorrelateArgs {
    pub(super) fn run(self) -> CliResult {
        let setup = self.preset.load()?;
        let model = Model::new(&setup, self.preset.base_dir().as_deref()).map_err(bad)?;
        let map = self.channels.map()?;
        let runs = read_and_match(&setup, &self.measured, &map)?;
        let cases: Vec<_> = runs
            .iter()
            .flat_map(|(_, c, _)| c.iter().cloned())
            .collect();
        let simulated = simulate_cases(&model, &setup, &cases, &Default::default());
        let mut results: Vec<RunCorrelation> = Vec::new();
        for (label, candidates, trace) in &runs {
            let case = choose_case(trace, candidates, &simulated);
            let sim = match simulated.get(&case.id) {
                Some(Ok(t)) => t,
                Some(Err(why)) => {
                    return Err(runtime(anyhow!(
                        "{label}: the simulated case {} failed: {why}",
                        case.id
                    )));
                }
                None => return Err(runtime(anyhow!("{label}: case {} did not run", case.id))),
            };
            let params = case_params(&setup.test_plan, case);
            results.push(compare(
                label,
                case,
                &params,
                sim,
                trace,
                &setup.metric_options,
            ));
        }
        let overall = overall_rms(&results);
        if self.json {
            let preset = self.preset.path();
            outln!(
                "{}",
                serde_json::to_string_pretty(&serde_json::json!({
                    "preset": preset.map_or("(default)".to_owned(), |p| p.display().to_string()),
                    "runs": results,
                    "rms_relative": overall,
                }))
                .map_err(runtime)?
            );
            return Ok(());
        }
        for run in &results {
            print_run(run)?;
        }
        outln!(
            "overall RMS of the relative differences ({} runs): {}",
            results.len(),
            overall.map_or("—".to_owned(), |r| format!("{:.2} %", 100.0 * r))
        );
        Ok(())
    }
}

/// One measured run against its case: the conditioning, a row per metric, the run's RMS.
fn print_run(run: &RunCorrelation) -> CliResult {
    outln!(
        "{} → case {} ({}, {:.0} km/h)",
        run.measured,
        run.case,
        run.manoeuvre,
        run.speed_kph
    );
    match &run.measured_conditioning {
        Some(c) => outln!("  measured {}", describe_conditioning(&Ok(Some(c.clone())))),
        None if run.manoeuvre == ManoeuvreKind::SineWithDwell.name() => {
            outln!("  measured {}", describe_conditioning(&Ok(None)))
        }
        None => outln!("  measured conditioning: refused (the reason is on each metric)"),
    }
    outln!(
        "  {:<4} {:<44} {:>11} {:>11} {:>11} {:>8}  {}",
        "id",
        "metric",
        "simulated",
        "measured",
        "sim − meas",
        "rel.",
        "unit"
    );
    for m in &run.metrics {
        let num = |v: Option<f64>| v.map_or("—".to_owned(), |v| format!("{v:.4}"));
        let name: String = m.name.chars().take(44).collect();
        out!(
            "  {:<4} {:<44} {:>11} {:>11} {:>11} {:>8}  {}",
            m.id,
            name,
            num(m.simulated),
            num(m.measured),
            num(m.difference),
            m.relative
                .map_or("—".to_owned(), |r| format!("{:+.1} %", 100.0 * r)),
            m.unit
        );
        if let Some(why) = &m.refused {
            out!("  ({why})");
        }
        outln!();
    }
    outln!(
        "  RMS of the relative differences: {}",
        run.rms_relative
            .map_or("— (no metric on both sides)".to_owned(), |r| format!(
                "{:.2} %",
                100.0 * r
            ))
    );
    outln!();
    Ok(())
}
