//! Fuzzing on stable Rust (issue 10 item 6), shared by the full run (`examples/fuzz.rs`) and the
//! short deterministic slice of `cargo test` (`tests/fuzz_slice.rs`).
//!
//! A seeded RNG, mutators for presets, `.tir` files, CSV traces and CLI argument vectors, and
//! one driver per target that pushes each input through the real entry points under
//! `catch_unwind`. A driver counts panics, broken invariants ("bugs" that are not panics: an
//! error that does not name its file, a validated preset that does not load again after a
//! save, a metric value that is not finite, an exit code outside 0/1/2) and the distinct
//! outcome classes, so a run shows what it reached, not only that nothing broke.
//!
//! Every input is a pure function of (seed, target, index): a finding of a long run is
//! replayed alone with `--replay INDEX`, and the file written for it holds the input.

// Each includer (the example, the test) uses a different part of this module.
#![allow(dead_code)]

mod cli;
mod cli_args;
mod csv;
mod guard;
mod json_tree;
mod measure;
mod preset;
#[path = "../rng.rs"]
mod rng;
mod sim;
mod stats;
mod tir;

// What the includers name; the rest is reached through `run_target`.
pub use stats::{Config, Stats, Target};

use std::time::Instant;

use cli::run_cli;
use cli_args::CliFiles;
use csv::mutated_csv_hinted;
use measure::run_csv;
use preset::{check_preset, mutated_preset, preset_base};
use sim::run_sim;
use stats::input_rng;
use tir::{mutated_tir, run_tir};

/// Runs `inputs` inputs of `target` (or only input `replay`), single-threaded.
pub fn run_target(target: Target, cfg: &Config, inputs: u64, replay: Option<u64>) -> Stats {
    let mut stats = Stats::default();
    let started = Instant::now();
    let base = preset_base();
    let files = (target == Target::Cli).then(|| CliFiles::new(cfg));
    let bin = cfg.bin.clone();
    let indices: Box<dyn Iterator<Item = u64>> = match replay {
        Some(i) => Box::new(std::iter::once(i)),
        None => Box::new(0..inputs),
    };
    for index in indices {
        let mut rng = input_rng(cfg.seed, target, index);
        stats.inputs += 1;
        match target {
            Target::Preset => {
                // One in 8 is mild, so valid presets (and their round trip) are covered too.
                let text = mutated_preset(&base, &mut rng, index % 8 == 0);
                check_preset(&text, &mut stats, cfg, target, index);
            }
            Target::Tir => {
                let text = mutated_tir(&mut rng);
                run_tir(&text, &mut stats, cfg, index);
            }
            Target::Csv => {
                let (text, hint) = mutated_csv_hinted(&mut rng);
                run_csv(&text, hint, &mut rng, &mut stats, cfg, index);
            }
            Target::Sim => run_sim(&base, &mut rng, &mut stats, cfg, index),
            Target::Cli => {
                let (Some(bin), Some(files)) = (&bin, &files) else {
                    stats.class("skipped: no binary");
                    continue;
                };
                run_cli(bin, files, &mut rng, &mut stats, cfg, index);
            }
        }
    }
    stats.elapsed_s = started.elapsed().as_secs_f64();
    stats
}
