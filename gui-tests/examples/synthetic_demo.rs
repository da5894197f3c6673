//! Opens the real window with the SYNTHETIC core of this package (made-up numbers), to look at
//! the plots before the real evaluation lands: `cargo run -p epas-tuner-gui-tests --example
//! synthetic_demo`. State files go to a temp folder, not the real home.

use std::process::ExitCode;
use std::time::Duration;

use epas_tuner::gui::backend::{Backend, default_setup};
use epas_tuner::gui::persist::AppPaths;
use epas_tuner::gui::{AppOptions, run_gui_with};
use epas_tuner_gui_tests::Synthetic;

fn main() -> ExitCode {
    let synthetic = Synthetic {
        case_delay: Duration::from_millis(30),
        panic: false,
    };
    let options = AppOptions {
        paths: AppPaths::in_dir(&std::env::temp_dir().join("epas-tuner-synthetic-demo")),
        backend: Backend::with_evaluate(synthetic.evaluate_fn()),
        native_dialogs: true,
    };
    let setup = match default_setup() {
        Ok(s) => s,
        Err(e) => {
            eprintln!("synthetic_demo: {e}");
            return ExitCode::FAILURE;
        }
    };
    match run_gui_with(setup, None, None, options) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("synthetic_demo: the window could not be opened: {e}");
            ExitCode::FAILURE
        }
    }
}
