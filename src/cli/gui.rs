//! `epas-tuner gui` (and no subcommand at all): opens the tuning GUI on a preset, optionally
//! with a measured run; a build without the `gui` feature says so instead.

use std::path::PathBuf;

use anyhow::anyhow;
use clap::Args;

use super::CliResult;
#[cfg(not(feature = "gui"))]
use super::bad;
#[cfg(feature = "gui")]
use super::runtime;
use super::shared::PresetArg;

/// Open the tuning GUI (the default with no subcommand).
#[derive(Debug, Default, Args)]
#[command(
    after_help = "Example:\n  epas-tuner gui --preset presets/sedan.json --measured oc100.mf4"
)]
pub(super) struct GuiArgs {
    #[command(flatten)]
    preset: PresetArg,
    /// Open this measured run (CSV, or MDF4 by `.mf4`/`.mdf`) at start, as File → Open
    /// measurement… does: matched to its plan case, drawn over the plots and correlated.
    #[arg(long, value_name = "FILE")]
    measured: Option<PathBuf>,
}

impl GuiArgs {
    #[cfg(feature = "gui")]
    pub(super) fn run(self) -> CliResult {
        let setup = self.preset.load()?;
        epas_tuner::gui::run_gui(setup, self.preset.preset, self.measured).map_err(|e| {
            runtime(anyhow!(
                "cannot open the window ({e}); without a display, use the headless subcommands (see --help)"
            ))
        })
    }

    #[cfg(not(feature = "gui"))]
    pub(super) fn run(self) -> CliResult {
        Err(bad(anyhow!(
            "this build has no GUI (built without the `gui` feature); use a subcommand, see --help"
        )))
    }
}
