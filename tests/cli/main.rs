//! The real `epas-tuner` binary as a user runs it: the JSON contract of docs/architecture.md §3, the CSV
//! of `simulate`, the `measure` round trip, and the exit code 2 with a useful message for
//! every kind of bad input. One test binary; a module per command or concern, and here the
//! fixtures they share (a temp folder, the default preset, one `evaluate` and one simulated
//! weave that several tests read).

mod bad_input;
mod console;
mod evaluate;
mod measure;
mod simulate;

use std::ffi::OsStr;
use std::fs;
use std::path::PathBuf;
use std::process::Output;
use std::sync::OnceLock;

use serde_json::Value;

use epas_tuner::setup::DEFAULT_PRESET_JSON;

#[path = "../common/metric_ids.rs"]
mod metric_ids;

#[path = "../common/bin.rs"]
mod bin;
use bin::{TempDir, assert_ok, epas, text};

/// Writes `json` as a preset file in `dir`.
fn write_preset(dir: &TempDir, name: &str, json: &Value) -> PathBuf {
    let path = dir.path(name);
    fs::write(&path, serde_json::to_string_pretty(json).unwrap()).unwrap();
    path
}

fn default_preset() -> Value {
    serde_json::from_str(DEFAULT_PRESET_JSON).unwrap()
}

/// `evaluate --json --out FILE` on the default preset: (stdout, the file's text).
fn evaluate_json() -> &'static (String, String) {
    static EVAL: OnceLock<(String, String)> = OnceLock::new();
    EVAL.get_or_init(|| {
        let dir = TempDir::new("cli", "evaluate");
        let file = dir.path("report.json");
        let out = epas(&[
            "evaluate".as_ref(),
            "--json".as_ref(),
            "--out".as_ref(),
            file.as_os_str(),
        ]);
        assert_ok(&out, "evaluate --json --out");
        let written = fs::read_to_string(&file).expect("--out wrote the report");
        (text(&out.stdout), written)
    })
}

/// The CSV of `simulate --case OC-100-ay3`.
fn oc_100_csv() -> &'static str {
    static CSV: OnceLock<String> = OnceLock::new();
    CSV.get_or_init(|| {
        let dir = TempDir::new("cli", "simulate-case");
        let file = dir.path("oc.csv");
        let out = epas(&[
            "simulate".as_ref(),
            "--case".as_ref(),
            "OC-100-ay3".as_ref(),
            "--csv".as_ref(),
            file.as_os_str(),
        ]);
        assert_ok(&out, "simulate --case OC-100-ay3");
        fs::read_to_string(&file).expect("simulate wrote the CSV")
    })
}

fn simulate(dir: &TempDir, name: &str, args: &[&str]) -> (Output, PathBuf) {
    let file = dir.path(name);
    let mut all: Vec<&OsStr> = vec!["simulate".as_ref()];
    all.extend(args.iter().map(OsStr::new));
    all.push("--csv".as_ref());
    all.push(file.as_os_str());
    (epas(&all), file)
}
