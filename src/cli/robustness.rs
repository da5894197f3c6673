//! `epas-tuner robustness`: one calibration over sampled vehicle variants, printed as a table
//! of each metric's spread and share within target, or as JSON, and optionally written whole
//! (every variant's sample and metrics) to a file the GUI can open.

use std::io::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::anyhow;
use clap::Args;

use epas_tuner::evaluation::{Channels, EvalOptions, evaluate};
use epas_tuner::metrics::report::format_value;
use epas_tuner::optimise::robustness::{
    RobustnessError, RobustnessReport, RobustnessSpec, run_robustness,
};

use super::evaluate::fmt_target;
use super::shared::{PresetArg, ThreadsArg, read_json, size_pool, write_atomic};
use super::{CliResult, bad, progress, runtime, stdout_failure};

/// One calibration over sampled vehicle variants (rack friction, tyres, mass, ...): per
/// metric min / p5 / median / p95 / max and the share of variants within target. The spec
/// gives each parameter a distribution (uniform, or normal truncated to bounds), sampled
/// by a seeded Latin hypercube; default: the production scatter of presets/variants.json.
#[derive(Debug, Args)]
#[command(
    after_help = "Example:\n  epas-tuner robustness --preset tuned.json --spec presets/variants.json --samples 1000 --out robustness.json"
)]
pub(super) struct RobustnessArgs {
    #[command(flatten)]
    preset: PresetArg,
    /// The variants (JSON: params with paths, distribution, factor, min, max, mean, sd;
    /// samples; seed).
    #[arg(long)]
    spec: Option<PathBuf>,
    /// Variants (overrides the spec).
    #[arg(long)]
    samples: Option<usize>,
    /// Latin hypercube seed (overrides the spec).
    #[arg(long)]
    seed: Option<u64>,
    /// Write the whole report (every variant's sample and metrics) as JSON.
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    threads: ThreadsArg,
    #[arg(long)]
    json: bool,
}

impl RobustnessArgs {
    pub(super) fn run(self) -> CliResult {
        let setup = self.preset.load()?;
        let mut spec: RobustnessSpec = match &self.spec {
            Some(p) => read_json(p)?,
            None => RobustnessSpec::production().map_err(runtime)?,
        };
        if let Some(n) = self.samples {
            spec.samples = n;
        }
        if let Some(s) = self.seed {
            spec.seed = s;
        }
        let spec_label = self
            .spec
            .as_ref()
            .map_or("the production variants".to_owned(), |p| {
                p.display().to_string()
            });
        spec.check(&setup)
            .map_err(|e| bad(anyhow!("{spec_label}: {e}")))?;
        let threads = self.threads.count()?;
        size_pool(threads)?;
        // The study keeps each variant's metrics, no trace.
        let options = EvalOptions {
            base_dir: self.preset.base_dir(),
            channels: Channels::Required,
            ..EvalOptions::default()
        };
        let bar = progress::Progress::new("robustness", spec.samples as u64, "variants");
        let started = Instant::now();
        let result = run_robustness(
            &setup,
            &spec,
            &evaluate,
            &options,
            threads,
            &mut |done, _| {
                bar.set(done as u64, "");
            },
        );
        bar.finish();
        let report = result.map_err(|e| match e {
            RobustnessError::Invalid(_) => bad(anyhow!("{spec_label}: {e}")),
            RobustnessError::Cancelled => runtime(e),
        })?;
        let wall_s = started.elapsed().as_secs_f64();
        progress::note(&format!(
            "robustness: {} variants in {wall_s:.1} s ({:.2} evaluations/s on {threads} threads), \
             {} failed",
            report.samples,
            report.samples as f64 / wall_s.max(1e-9),
            report.failed
        ));
        let text = serde_json::to_string_pretty(&report).map_err(runtime)?;
        if let Some(path) = &self.out {
            write_atomic(path, &text).map_err(runtime)?;
        }
        if self.json {
            outln!("{text}");
            return Ok(());
        }
        print_report(&report)
    }
}

/// The spread of every metric over the variants, its share within target, and the cost's.
fn print_report(report: &RobustnessReport) -> CliResult {
    outln!(
        "{} variants (seed {}) of: {}",
        report.samples,
        report.seed,
        report.params.join(", ")
    );
    outln!(
        "{:<4} {:<12} {:>10} {:>10} {:>10} {:>10} {:>10} {:>8} {:>19}",
        "id",
        "unit",
        "min",
        "p5",
        "median",
        "p95",
        "max",
        "within",
        "target"
    );
    let num = |v: Option<f64>| v.map_or_else(|| "-".to_owned(), format_value);
    for m in &report.metrics {
        let within = m
            .within_share
            .map_or_else(String::new, |s| format!("{:.0} %", 100.0 * s));
        let target = match (m.target_min, m.target_max) {
            (None, None) => String::new(),
            (lo, hi) => fmt_target(lo.unwrap_or(f64::NEG_INFINITY), hi.unwrap_or(f64::INFINITY)),
        };
        outln!(
            "{:<4} {:<12} {:>10} {:>10} {:>10} {:>10} {:>10} {:>8} {:>19}",
            m.id,
            m.unit,
            num(m.spread.min),
            num(m.spread.p5),
            num(m.spread.median),
            num(m.spread.p95),
            num(m.spread.max),
            within,
            target
        );
        if m.refused > 0 {
            outln!(
                "     └ refused in {} of {} variants",
                m.refused,
                report.samples
            );
        }
    }
    let c = &report.cost;
    outln!(
        "cost J over the variants: median {}, p95 {}, max {} ({} of {} with a cost)",
        num(c.median),
        num(c.p95),
        num(c.max),
        c.values,
        report.samples
    );
    Ok(())
}
