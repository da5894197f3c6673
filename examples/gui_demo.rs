//! Opens the GUI with the built-in default setup, or with the preset given as the first
//! argument, for manual testing until the CLI's `gui` subcommand is wired:
//! `cargo run --example gui_demo -- [PRESET.json]`.

use std::path::PathBuf;
use std::process::ExitCode;

use epas_tuner::gui::backend::{default_setup, load_setup};

fn main() -> ExitCode {
    let preset_path = std::env::args_os().nth(1).map(PathBuf::from);
    let setup = match &preset_path {
        Some(path) => match load_setup(path) {
            Ok(setup) => setup,
            Err(e) => {
                eprintln!("{e}");
                return ExitCode::from(2);
            }
        },
        None => default_setup(),
    };
    match epas_tuner::gui::run_gui(setup, preset_path) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("epas-tuner: the window could not be opened: {e}");
            ExitCode::FAILURE
        }
    }
}
