//! A short deterministic slice of the fuzzer (`examples/fuzz.rs`, README "Fuzzing"): a few
//! thousand inputs through the same mutators and entry points, so `cargo test` fails on a
//! panic or a broken invariant that the slice reaches, and on mutators that stopped reaching
//! the outcomes they are meant to reach.

#[path = "common/fuzz/mod.rs"]
mod fuzz;

use std::path::PathBuf;
use std::time::Duration;

use fuzz::{Config, Stats, Target, run_target};

fn config(seed: u64) -> Config {
    Config {
        seed,
        out_dir: std::env::temp_dir().join(format!("epas-fuzz-slice-{}", std::process::id())),
        bin: Some(PathBuf::from(env!("CARGO_BIN_EXE_epas-tuner"))),
        cli_timeout: Duration::from_secs(10),
        sim_limit: Duration::from_secs(60),
    }
}

fn clean(target: Target, stats: &Stats) {
    println!("{}", stats.report(target));
    assert_eq!(
        stats.panics, 0,
        "{target:?}: panics, see {:?}",
        stats.findings
    );
    assert_eq!(
        stats.bugs, 0,
        "{target:?}: broken invariants, see {:?}",
        stats.findings
    );
}

fn count(stats: &Stats, prefix: &str) -> u64 {
    stats
        .classes
        .iter()
        .filter(|(c, _)| c.starts_with(prefix))
        .map(|(_, n)| n)
        .sum()
}

#[test]
fn mutated_presets_are_refused_with_their_path_or_load_and_save_again() {
    let stats = run_target(Target::Preset, &config(7), 1500, None);
    clean(Target::Preset, &stats);
    assert_eq!(stats.inputs, 1500);
    assert_eq!(stats.parsed, 1500);
    // The mutators reach every layer: broken JSON, the schema, the format probe, validation,
    // and presets that are still valid.
    for class in ["Json", "Parse", "Format", "Invalid", "valid"] {
        assert!(
            count(&stats, class) > 0,
            "no `{class}` outcome: {:?}",
            stats.classes
        );
    }
}

#[test]
fn the_slice_is_deterministic() {
    let a = run_target(Target::Preset, &config(3), 200, None);
    let b = run_target(Target::Preset, &config(3), 200, None);
    assert_eq!(a.classes, b.classes);
    let c = run_target(Target::Preset, &config(4), 200, None);
    assert_ne!(a.classes, c.classes, "another seed gives other inputs");
}

#[test]
fn mutated_tir_files_convert_or_are_refused_with_the_file() {
    let stats = run_target(Target::Tir, &config(7), 1500, None);
    clean(Target::Tir, &stats);
    assert!(count(&stats, "tyre ok") > 0, "{:?}", stats.classes);
    assert!(count(&stats, "error NotANumber") > 0, "{:?}", stats.classes);
    assert!(count(&stats, "error MissingKey") > 0, "{:?}", stats.classes);
}

#[test]
fn mutated_csvs_are_refused_or_measured_without_non_finite_metrics() {
    let stats = run_target(Target::Csv, &config(7), 800, None);
    clean(Target::Csv, &stats);
    assert!(count(&stats, "error TooShort") + count(&stats, "error NotANumber") > 0);
    assert!(
        count(&stats, "error MissingColumn") > 0,
        "{:?}",
        stats.classes
    );
    assert!(
        count(&stats, "error TimeNotIncreasing") > 0,
        "{:?}",
        stats.classes
    );
    // Every extraction `measure` runs gets data it accepts, not only refusals.
    for m in ["weave", "ramp", "sweep", "swd"] {
        let with_values = stats
            .classes
            .keys()
            .any(|c| c.starts_with(&format!("{m}: ")) && !c.starts_with(&format!("{m}: 0/")));
        assert!(with_values, "no {m} values: {:?}", stats.classes);
    }
}

#[test]
fn valid_mutated_presets_simulate_or_report_why_not() {
    let stats = run_target(Target::Sim, &config(7), 12, None);
    clean(Target::Sim, &stats);
    assert_eq!(stats.sims, 12);
    assert!(count(&stats, "ran") > 0, "{:?}", stats.classes);
}

#[test]
fn random_command_lines_exit_0_1_or_2_without_a_panic() {
    let stats = run_target(Target::Cli, &config(7), 40, None);
    clean(Target::Cli, &stats);
    assert!(count(&stats, "measure: exit 2") > 0, "{:?}", stats.classes);
    assert!(
        stats.classes.keys().any(|c| c.ends_with("exit 0")),
        "{:?}",
        stats.classes
    );
}
