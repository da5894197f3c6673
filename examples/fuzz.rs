//! Fuzzing on stable Rust (issue 10 item 6): mutated presets, `.tir` files, measured CSVs,
//! short simulations of mutated presets and random command lines against the real binary, all
//! deterministic from a seed. The mutators and drivers live in `tests/common/fuzz/`, shared
//! with the short slice that `cargo test` runs (`tests/fuzz_slice.rs`).
//!
//! ```text
//! cargo build --release --no-default-features
//! cargo run --release --no-default-features --example fuzz -- [--seed S] [--inputs N]
//!     [--target preset|tir|csv|cli|sim|all] [--replay INDEX] [--out-dir DIR] [--bin PATH]
//! ```
//!
//! `--inputs` is per target (default: each target's full-run count). Exit code 1 if anything
//! panicked or broke an invariant; each finding is written to `--out-dir` with its input.

#[path = "../tests/common/fuzz/mod.rs"]
mod fuzz;

use std::path::PathBuf;
use std::time::Duration;

use fuzz::{Config, Target, run_target};

fn main() {
    let mut seed = 1_u64;
    let mut inputs: Option<u64> = None;
    let mut targets = Target::ALL.to_vec();
    let mut replay = None;
    let mut out_dir = std::env::temp_dir().join("epas-fuzz");
    // The binary beside this example's folder: target/release/epas-tuner.
    let mut bin = std::env::current_exe()
        .ok()
        .and_then(|p| Some(p.parent()?.parent()?.join("epas-tuner")));
    let mut args = std::env::args().skip(1);
    let usage = "usage: fuzz [--seed S] [--inputs N] [--target preset|tir|csv|cli|sim|all] \
                 [--replay INDEX] [--out-dir DIR] [--bin PATH]";
    while let Some(a) = args.next() {
        let mut value = || {
            args.next().unwrap_or_else(|| {
                eprintln!("{a} needs a value\n{usage}");
                std::process::exit(2)
            })
        };
        let number = |v: String| -> u64 {
            v.parse().unwrap_or_else(|_| {
                eprintln!("expected a whole number, found {v:?}\n{usage}");
                std::process::exit(2)
            })
        };
        match a.as_str() {
            "--seed" => seed = number(value()),
            "--inputs" => inputs = Some(number(value())),
            "--replay" => replay = Some(number(value())),
            "--out-dir" => out_dir = PathBuf::from(value()),
            "--bin" => bin = Some(PathBuf::from(value())),
            "--target" => {
                let v = value();
                targets = if v == "all" {
                    Target::ALL.to_vec()
                } else {
                    match Target::from_name(&v) {
                        Some(t) => vec![t],
                        None => {
                            eprintln!("unknown target {v:?}\n{usage}");
                            std::process::exit(2)
                        }
                    }
                };
            }
            _ => {
                eprintln!("{usage}");
                std::process::exit(2)
            }
        }
    }
    if targets.contains(&Target::Cli) && !bin.as_ref().is_some_and(|b| b.is_file()) {
        eprintln!(
            "the cli target needs the binary ({}): run `cargo build --release \
             --no-default-features` first, or give --bin",
            bin.as_ref().map_or("?".into(), |b| b.display().to_string())
        );
        std::process::exit(2);
    }
    let cfg = Config {
        seed,
        out_dir,
        bin,
        cli_timeout: Duration::from_secs(3),
        sim_limit: Duration::from_secs(20),
    };
    println!("seed {seed}; findings go to {}", cfg.out_dir.display());
    let mut failed = false;
    let (mut parsed, mut sims) = (0, 0);
    for t in targets {
        let n = inputs.unwrap_or_else(|| t.default_inputs());
        let stats = run_target(t, &cfg, n, replay);
        println!("{}", stats.report(t));
        parsed += stats.parsed;
        sims += stats.sims;
        failed |= stats.panics > 0 || stats.bugs > 0;
    }
    println!("total: {parsed} presets through parse + validate, {sims} simulations");
    if failed {
        std::process::exit(1);
    }
}
