//! `epas-tuner cases`: the preset's test plan expanded into its cases, one line each.

use std::io::Write as _;

use clap::Args;

use epas_tuner::manoeuvre::plan::expand;

use super::shared::PresetArg;
use super::{CliResult, stdout_failure};

/// List the expanded test plan.
#[derive(Debug, Args)]
#[command(after_help = "Example:\n  epas-tuner cases --preset presets/sedan.json")]
pub(super) struct CasesArgs {
    #[command(flatten)]
    preset: PresetArg,
}

impl CasesArgs {
    pub(super) fn run(self) -> CliResult {
        let setup = self.preset.load()?;
        let cases = expand(&setup.test_plan);
        outln!(
            "{:<14} {:<16} {:>10} {:<5} {:>10}",
            "id",
            "manoeuvre",
            "speed_kph",
            "dir",
            "x A"
        );
        for c in &cases {
            let dir = if c.sign > 0.0 { "L" } else { "R" };
            let mult = c.multiplier.map_or_else(String::new, |m| format!("{m:.1}"));
            outln!(
                "{:<14} {:<16} {:>10.1} {:<5} {:>10}",
                c.id,
                c.kind.name(),
                c.speed_kph,
                dir,
                mult
            );
        }
        outln!("{} cases", cases.len());
        Ok(())
    }
}
