//! What a fuzz run is and what it records: the targets, the configuration, the generator of
//! each input, and the statistics (outcome classes, panics, broken invariants) with a file for
//! each finding.

use super::rng::Rng;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Duration;

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Target {
    Preset,
    Tir,
    Csv,
    Sim,
    Cli,
}

impl Target {
    pub const ALL: [Target; 5] = [
        Target::Preset,
        Target::Tir,
        Target::Csv,
        Target::Sim,
        Target::Cli,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Target::Preset => "preset",
            Target::Tir => "tir",
            Target::Csv => "csv",
            Target::Sim => "sim",
            Target::Cli => "cli",
        }
    }

    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|t| t.name() == s)
    }

    /// Inputs of a full run (README "Fuzzing"): enough for ≥ 100 000 presets through parse and
    /// validation and ≥ 2 000 simulations, in a few minutes on one slow core.
    pub fn default_inputs(self) -> u64 {
        match self {
            Target::Preset => 100_000,
            Target::Tir => 50_000,
            Target::Csv => 5_000,
            Target::Sim => 2_000,
            Target::Cli => 600,
        }
    }
}

/// The generator of input `index` of `target`: independent of every other input.
pub fn input_rng(seed: u64, target: Target, index: u64) -> Rng {
    let mut rng = Rng(seed
        ^ (target as u64 + 1).wrapping_mul(0xA076_1D64_78BD_642F)
        ^ index.wrapping_mul(0xE703_7ED1_A0B4_28DB));
    rng.next();
    rng
}

/// Where the inputs go and how long a single one may take.
#[derive(Debug, Clone)]
pub struct Config {
    pub seed: u64,
    /// Findings (panics, broken invariants) are written here, one file each.
    pub out_dir: PathBuf,
    /// The `epas-tuner` binary for the CLI target.
    pub bin: Option<PathBuf>,
    /// Wall time after which a CLI run is killed (counted as `timeout`, not a bug).
    pub cli_timeout: Duration,
    /// Wall time after which a simulation is cancelled (counted as `slow`, not a bug).
    pub sim_limit: Duration,
}

/// What one target's run did.
#[derive(Debug, Default, Clone)]
pub struct Stats {
    pub inputs: u64,
    /// Presets that went through `parse_setup` (parse and validation), all targets.
    pub parsed: u64,
    /// Simulations run (sim target).
    pub sims: u64,
    pub panics: u64,
    /// Broken invariants that are not panics.
    pub bugs: u64,
    pub classes: BTreeMap<String, u64>,
    pub elapsed_s: f64,
    /// Files written for findings.
    pub findings: Vec<PathBuf>,
}

impl Stats {
    pub(super) fn class(&mut self, c: impl Into<String>) {
        *self.classes.entry(c.into()).or_default() += 1;
    }

    /// Records a panic or a broken invariant with the input that caused it.
    pub(super) fn finding(
        &mut self,
        cfg: &Config,
        target: Target,
        index: u64,
        kind: &str,
        detail: &str,
        input: &str,
    ) {
        if kind == "panic" {
            self.panics += 1;
        } else {
            self.bugs += 1;
        }
        self.class(format!("BUG {kind}"));
        let _ = std::fs::create_dir_all(&cfg.out_dir);
        let path = cfg.out_dir.join(format!(
            "{}-{kind}-seed{}-{index}.txt",
            target.name(),
            cfg.seed
        ));
        let text = format!(
            "target {} seed {} index {index}: {kind}\n{detail}\n--- input ---\n{input}",
            target.name(),
            cfg.seed
        );
        if std::fs::write(&path, text).is_ok() {
            eprintln!("finding: {}", path.display());
            self.findings.push(path);
        }
    }

    /// One line per target: inputs, time, panics, bugs, then the outcome classes.
    pub fn report(&self, target: Target) -> String {
        let mut s = format!(
            "{:<7} inputs {:>7}  time {:>7.1} s  panics {}  bugs {}",
            target.name(),
            self.inputs,
            self.elapsed_s,
            self.panics,
            self.bugs
        );
        if self.parsed > 0 {
            let _ = write!(s, "  parse+validate {}", self.parsed);
        }
        if self.sims > 0 {
            let _ = write!(s, "  simulations {}", self.sims);
        }
        let _ = write!(s, "\n        {} outcome classes:", self.classes.len());
        for (c, n) in &self.classes {
            let _ = write!(s, "\n          {n:>7}  {c}");
        }
        s
    }
}
