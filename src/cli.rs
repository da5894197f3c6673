//! Command-line parsing (clap) and the headless subcommands. Every error is reported once, here,
//! with its exit code: 2 for bad input, 1 for a runtime failure.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context as _, anyhow};
use clap::{Parser, Subcommand, ValueEnum};

use epas_tuner::evaluation::{EvalOptions, Evaluation, MetricResult, Progress, evaluate};
use epas_tuner::manoeuvre::inputs::{Hold, Ramp, Weave};
use epas_tuner::manoeuvre::plan::{expand, run_plan};
use epas_tuner::metrics::realism::RealismReport;
use epas_tuner::metrics::report::format_value;
use epas_tuner::setup::load::{default_setup, load_setup};
use epas_tuner::setup::{Setup, limits};
use epas_tuner::sim::engine::{Channels, Model, RunSpec, SteerInput, simulate};

#[derive(Debug, Parser)]
#[command(
    name = "epas-tuner",
    version,
    about = "Tune EPAS steering ECU parameters in simulation"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// No progress or notes on stderr (results and errors are still printed).
    #[arg(long, global = true)]
    quiet: bool,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Open the tuning GUI (the default with no subcommand).
    #[command(
        after_help = "Example:\n  epas-tuner gui --preset presets/sedan.json --measured oc100.mf4"
    )]
    Gui {
        #[arg(long)]
        preset: Option<PathBuf>,
        /// Open this measured run (CSV, or MDF4 by `.mf4`/`.mdf`) at start, as File → Open
        /// measurement… does: matched to its plan case, drawn over the plots and correlated.
        #[arg(long, value_name = "FILE")]
        measured: Option<PathBuf>,
    },
    /// Run the whole test plan and report the 32 metrics against their targets.
    #[command(
        after_help = "Example:\n  epas-tuner evaluate --preset presets/sedan.json --json --out sedan-report.json"
    )]
    Evaluate {
        #[arg(long)]
        preset: Option<PathBuf>,
        /// Print one JSON object instead of the table.
        #[arg(long)]
        json: bool,
        /// Also write the JSON report to this file.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// List the expanded test plan.
    #[command(after_help = "Example:\n  epas-tuner cases --preset presets/sedan.json")]
    Cases {
        #[arg(long)]
        preset: Option<PathBuf>,
    },
    /// Simulate one manoeuvre (or one plan case) and write its time series as CSV.
    #[command(
        after_help = "Examples:\n  epas-tuner simulate --case OC-100-ay3 --csv oc100.csv --mf4 oc100.mf4\n  epas-tuner simulate --manoeuvre weave --speed-kph 100 --amplitude-deg 20 --freq-hz 0.2 --csv weave.csv"
    )]
    Simulate {
        #[arg(long)]
        preset: Option<PathBuf>,
        /// A case of the test plan (see `cases`); replaces --manoeuvre.
        #[arg(long, conflicts_with = "manoeuvre")]
        case: Option<String>,
        #[arg(long, value_enum, required_unless_present = "case")]
        manoeuvre: Option<SimManoeuvre>,
        // Negative numbers are taken as values, so `--speed-kph -5` reaches the range check
        // ("expected a positive number") instead of clap's "unexpected argument '-5'".
        #[arg(long, allow_negative_numbers = true, required_unless_present = "case")]
        speed_kph: Option<f64>,
        /// Final angle (hold, ramp) or amplitude (weave); negative steers right first.
        #[arg(long, allow_hyphen_values = true, required_unless_present = "case")]
        amplitude_deg: Option<f64>,
        #[arg(long, allow_negative_numbers = true, default_value_t = 0.2)]
        freq_hz: f64,
        #[arg(long, allow_negative_numbers = true, default_value_t = 13.5)]
        rate_dps: f64,
        #[arg(long, allow_negative_numbers = true)]
        duration_s: Option<f64>,
        /// Write the time series as CSV.
        #[arg(long, required_unless_present = "mf4")]
        csv: Option<PathBuf>,
        /// Write the time series as ASAM MDF4 (one channel group, `t_s` its master), for the
        /// measurement tools tuners use.
        #[arg(long)]
        mf4: Option<PathBuf>,
    },
    /// Extract the metrics of one manoeuvre from a measured run (CSV or MDF4).
    ///
    /// Example: epas-tuner measure --mdf run.mf4 --manoeuvre weave --freq-hz 0.2 --speed-kph 100
    /// --channel swa_deg=SteerWhlAg*57.29578 --channel swt_nm=SteerWhlTq
    #[command(group = clap::ArgGroup::new("input").required(true).args(["csv", "mdf"]))]
    Measure {
        /// A CSV with a header row (our channel names, or any mapped with --channel).
        #[arg(long)]
        csv: Option<PathBuf>,
        /// An ASAM MDF4 file (.mf4): each channel on its group's master time, channels of
        /// different rates resampled onto the fastest common grid.
        #[arg(long)]
        mdf: Option<PathBuf>,
        /// Map a channel of the file onto ours: `target=source[*scale[+offset]]`, e.g.
        /// `swa_deg=SteerWhlAg*57.29578` for a logger in radians. Repeatable; unmapped channels
        /// are taken by their own names. Needed: t_s (CSV only), swa_deg, swt_nm.
        #[arg(long = "channel")]
        channels: Vec<String>,
        /// A JSON file of mappings, `{"swa_deg": "SteerWhlAg*57.29578", ...}`; --channel
        /// options override it.
        #[arg(long)]
        channel_map: Option<PathBuf>,
        #[arg(long, value_enum)]
        manoeuvre: MeasureManoeuvre,
        /// Nominal speed: the speed band check of docs/metrics.md A8 uses it.
        #[arg(long, allow_negative_numbers = true)]
        speed_kph: Option<f64>,
        /// Weave frequency.
        #[arg(long, allow_negative_numbers = true, default_value_t = 0.2)]
        freq_hz: f64,
        /// Highest frequency of a measured sweep (sets the loop-smoothness low-pass at 5×);
        /// the plan's sweeps end at 4 Hz.
        #[arg(long, allow_negative_numbers = true, default_value_t = 4.0)]
        sweep_end_hz: f64,
        /// Torque deadband threshold (ramp); default: the embedded preset's.
        #[arg(long)]
        deadband_torque_nm: Option<f64>,
        #[arg(long)]
        json: bool,
    },
    /// Set measured runs beside their simulated plan cases: per metric simulated, measured,
    /// difference and relative difference, and an RMS summary.
    ///
    /// Example: epas-tuner correlate --measured oc100.mf4 --measured ramp_L.csv=RS-100-L
    /// --channel-map logger_map.json
    Correlate {
        #[arg(long)]
        preset: Option<PathBuf>,
        /// A measured run (CSV or MDF4 by extension), matched to the plan case with the same
        /// manoeuvre, speed and direction; `FILE=CASE` names the case. Repeatable.
        #[arg(long, required = true)]
        measured: Vec<String>,
        /// Channel mapping, as for `measure`.
        #[arg(long = "channel")]
        channels: Vec<String>,
        #[arg(long)]
        channel_map: Option<PathBuf>,
        #[arg(long)]
        json: bool,
    },
    /// The CI gate: evaluate the preset and exit 3 when a metric weighted in the cost is
    /// outside its target or refused, a case fails, or (with --baseline) a metric moved by
    /// more than its tolerance. 0 when it passes, 1 when the run broke, 2 on bad input.
    ///
    /// Example: epas-tuner check --preset tuned.json --baseline presets/sedan.json --junit
    /// check.xml
    Check {
        #[arg(long)]
        preset: Option<PathBuf>,
        /// A baseline preset (evaluated) or a saved `evaluate --json` report.
        #[arg(long)]
        baseline: Option<PathBuf>,
        /// Write the verdict as JUnit XML (one test case per metric and per plan case).
        #[arg(long, value_name = "FILE")]
        junit: Option<PathBuf>,
        /// Write a self-contained HTML report (DIR/index.html: the hysteresis over the
        /// baseline's, the metric bars against their bands, frequency responses, SWD runs).
        #[arg(long, value_name = "DIR")]
        report: Option<PathBuf>,
        /// A metric regresses when it moves by more than this percentage of its baseline value
        /// (or 1 % of its target band, whichever is larger).
        #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
        tolerance_pct: f64,
        /// Print the whole verdict as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Fit vehicle and steering parameters to measured runs: EGO on factors of the preset's
    /// values (spec: params with label, paths, min, max; evaluations; seed), minimising the
    /// correlation's RMS of relative metric differences. Writes the fitted preset and
    /// FILE.fit.json (factors, values, costs, both correlations, history).
    ///
    /// Example: epas-tuner fit --measured oc100.mf4 --measured ramp_L.csv --params fit.json
    /// --out fitted.json
    Fit {
        #[arg(long)]
        preset: Option<PathBuf>,
        /// A measured run (CSV or MDF4), `FILE=CASE` to name its case. Repeatable.
        #[arg(long, required = true)]
        measured: Vec<String>,
        /// The fit spec (JSON).
        #[arg(long)]
        params: PathBuf,
        /// The fitted preset; the report goes beside it as FILE.fit.json.
        #[arg(long)]
        out: PathBuf,
        /// Evaluations in all (overrides the spec; design included).
        #[arg(long)]
        evaluations: Option<usize>,
        /// Channel mapping, as for `measure`.
        #[arg(long = "channel")]
        channels: Vec<String>,
        #[arg(long)]
        channel_map: Option<PathBuf>,
        /// Print the report as JSON on stdout (progress stays on stderr).
        #[arg(long)]
        json: bool,
    },
    /// One-at-a-time sensitivity of every metric to the ECU functions (seed eq. 3, Figure 12).
    #[command(
        after_help = "Example:\n  epas-tuner sensitivity --preset presets/sedan.json --steps 5 --json"
    )]
    Sensitivity {
        #[arg(long)]
        preset: Option<PathBuf>,
        /// A sensitivity spec (JSON: params with min/max, steps); default: the paper's set.
        #[arg(long)]
        spec: Option<PathBuf>,
        /// Points per parameter (overrides the spec).
        #[arg(long)]
        steps: Option<usize>,
        #[arg(long)]
        json: bool,
    },
    /// Run an EGO study (default: the seed's three-step process on T9, T10, T1) and write the
    /// tuned preset.
    #[command(
        after_help = "Example:\n  epas-tuner optimise --preset presets/sedan.json --out tuned.json"
    )]
    Optimise {
        #[arg(long)]
        preset: Option<PathBuf>,
        /// A study file (JSON, `"kind": "optimisation"` or `"three_step"`).
        #[arg(long)]
        study: Option<PathBuf>,
        /// The tuned preset; the full history goes beside it as FILE.history.json.
        #[arg(long)]
        out: PathBuf,
        /// Print the whole result (steps, weights, history) as JSON on stdout; progress goes
        /// to stderr.
        #[arg(long)]
        json: bool,
    },
    /// Evaluate many setups: one JSON line per setup in, one result line per setup out,
    /// appended as each finishes. Lines are `{"id": "...", "set": {"PATH": number, ...}}`
    /// (parameter paths patched on --preset) or `{"id": "...", "preset": {...}}` (a whole
    /// preset). Rerun with the same --out to resume: ids already there are skipped.
    #[command(
        after_help = "Example:\n  epas-tuner batch --preset presets/sedan.json --in doe.jsonl --out doe.results.jsonl --threads 2"
    )]
    Batch {
        /// The setups, JSON Lines.
        #[arg(long = "in", value_name = "FILE.jsonl")]
        input: PathBuf,
        /// The results, JSON Lines: `{"id", "cost", "metrics": {"T1": value|null, ...},
        /// "censored", "refused", "failed_cases", "error"}`, in the order they finish.
        #[arg(long, value_name = "FILE.jsonl")]
        out: PathBuf,
        /// The base preset that `set` lines patch (default: the embedded one).
        #[arg(long)]
        preset: Option<PathBuf>,
        /// Evaluations in flight, and threads for their cases (default: every core).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// One calibration over sampled vehicle variants (rack friction, tyres, mass, ...): per
    /// metric min / p5 / median / p95 / max and the share of variants within target. The spec
    /// gives each parameter a distribution (uniform, or normal truncated to bounds), sampled
    /// by a seeded Latin hypercube; default: the production scatter of presets/variants.json.
    #[command(
        after_help = "Example:\n  epas-tuner robustness --preset tuned.json --spec presets/variants.json --samples 1000 --out robustness.json"
    )]
    Robustness {
        #[arg(long)]
        preset: Option<PathBuf>,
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
        /// Evaluations in flight, and threads for their cases (default: every core).
        #[arg(long)]
        threads: Option<usize>,
        #[arg(long)]
        json: bool,
    },
    /// Calibration files for INCA / CANape: export the ECU tables and gains as DCM 2.0, or
    /// apply a DCM file to a preset.
    #[command(
        subcommand,
        after_help = "Examples:\n  epas-tuner dcm export --preset presets/sedan.json --out sedan.dcm\n  epas-tuner dcm import --preset presets/sedan.json --dcm tuned.dcm --out tuned.json"
    )]
    Dcm(dcm::DcmCommand),
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum SimManoeuvre {
    Hold,
    Ramp,
    Weave,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub(crate) enum MeasureManoeuvre {
    Weave,
    Ramp,
    Sweep,
    Swd,
}

/// A failure with its exit code.
enum Failure {
    BadInput(anyhow::Error),
    Runtime(anyhow::Error),
    /// `check` ran and its gate failed (exit 3): the verdict is already printed.
    CheckFailed,
    /// The reader of stdout went away (`epas-tuner cases | head -1`): Unix tools stop quietly
    /// with success, everything written to files is complete, so this is not an error.
    ClosedOutput,
}

/// What a failed write to stdout means: a closed pipe ends the command quietly, anything else
/// (a full disk behind a redirect) is a runtime failure.
fn stdout_failure(e: std::io::Error) -> Failure {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        Failure::ClosedOutput
    } else {
        runtime(anyhow::Error::new(e).context("cannot write to stdout"))
    }
}

/// `println!` that returns a closed stdout as [`Failure::ClosedOutput`] instead of panicking.
macro_rules! outln {
    () => {
        writeln!(std::io::stdout()).map_err(stdout_failure)?
    };
    ($($arg:tt)*) => {
        writeln!(std::io::stdout(), $($arg)*).map_err(stdout_failure)?
    };
}

/// `print!` with the same closed-pipe handling as [`outln!`].
macro_rules! out {
    ($($arg:tt)*) => {
        write!(std::io::stdout(), $($arg)*).map_err(stdout_failure)?
    };
}

type CliResult = Result<(), Failure>;

// After the output macros, which they use.
mod batch;
mod check;
mod dcm;
mod fit;
mod measured;
mod progress;
mod robustness;
mod studies;

fn bad(e: impl Into<anyhow::Error>) -> Failure {
    Failure::BadInput(e.into())
}

fn runtime(e: impl Into<anyhow::Error>) -> Failure {
    Failure::Runtime(e.into())
}

/// Parses the arguments, runs the command, prints any error once and returns the exit code.
pub fn run() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            // Help or an error for a closed terminal has nowhere to go; the exit code says it.
            let _ = e.print();
            return if e.use_stderr() { 2 } else { 0 };
        }
    };
    progress::set_quiet(cli.quiet);
    let result = match cli.command {
        Some(Command::Sensitivity {
            preset,
            spec,
            steps,
            json,
        }) => studies::sensitivity_cmd(preset.as_deref(), spec.as_deref(), steps, json),
        Some(Command::Optimise {
            preset,
            study,
            out,
            json,
        }) => studies::optimise_cmd(preset.as_deref(), study.as_deref(), &out, json),
        Some(Command::Dcm(command)) => dcm::dcm_cmd(command),
        Some(Command::Robustness {
            preset,
            spec,
            samples,
            seed,
            out,
            threads,
            json,
        }) => robustness::robustness_cmd(
            preset.as_deref(),
            spec.as_deref(),
            samples,
            seed,
            out.as_deref(),
            threads,
            json,
        ),
        Some(Command::Batch {
            input,
            out,
            preset,
            threads,
        }) => batch::batch_cmd(&input, &out, preset.as_deref(), threads),
        None => gui(None, None),
        Some(Command::Gui { preset, measured }) => gui(preset, measured),
        Some(Command::Evaluate { preset, json, out }) => {
            evaluate_cmd(preset.as_deref(), json, out.as_deref())
        }
        Some(Command::Cases { preset }) => cases_cmd(preset.as_deref()),
        Some(Command::Simulate {
            preset,
            case,
            manoeuvre,
            speed_kph,
            amplitude_deg,
            freq_hz,
            rate_dps,
            duration_s,
            csv,
            mf4,
        }) => simulate_cmd(
            preset.as_deref(),
            case,
            manoeuvre,
            speed_kph,
            amplitude_deg,
            freq_hz,
            rate_dps,
            duration_s,
            csv.as_deref(),
            mf4.as_deref(),
        ),
        Some(Command::Check {
            preset,
            baseline,
            junit,
            report,
            tolerance_pct,
            json,
        }) => check::check_cmd(
            preset.as_deref(),
            baseline.as_deref(),
            junit.as_deref(),
            report.as_deref(),
            tolerance_pct,
            json,
        ),
        Some(Command::Fit {
            preset,
            measured,
            params,
            out,
            evaluations,
            channels,
            channel_map,
            json,
        }) => fit::fit_cmd(
            preset.as_deref(),
            &measured,
            &params,
            &out,
            &channels,
            channel_map.as_deref(),
            evaluations,
            json,
        ),
        Some(Command::Correlate {
            preset,
            measured,
            channels,
            channel_map,
            json,
        }) => measured::correlate_cmd(
            preset.as_deref(),
            &measured,
            &channels,
            channel_map.as_deref(),
            json,
        ),
        Some(Command::Measure {
            csv,
            mdf,
            channels,
            channel_map,
            manoeuvre,
            speed_kph,
            freq_hz,
            sweep_end_hz,
            deadband_torque_nm,
            json,
        }) => measured::measure_cmd(
            csv.as_deref(),
            mdf.as_deref(),
            &channels,
            channel_map.as_deref(),
            manoeuvre,
            speed_kph,
            freq_hz,
            sweep_end_hz,
            deadband_torque_nm,
            json,
        ),
    };
    // Anything still buffered goes out now: `process::exit` would drop it.
    let result = result.and_then(|()| std::io::stdout().flush().map_err(stdout_failure));
    match result {
        Ok(()) | Err(Failure::ClosedOutput) => 0,
        Err(Failure::BadInput(e)) => {
            eprintln!("error: {}", error_text(&e));
            2
        }
        Err(Failure::Runtime(e)) => {
            eprintln!("error: {}", error_text(&e));
            1
        }
        Err(Failure::CheckFailed) => 3,
    }
}

/// The error and its causes as one line, like `{e:#}`, but a cause the text already holds is
/// left out: the library's errors embed their `{source}` in the message and also expose it as
/// the source, which printed "No such file or directory (os error 2)" twice.
fn error_text(e: &anyhow::Error) -> String {
    let mut text = e.to_string();
    for cause in e.chain().skip(1) {
        let cause = cause.to_string();
        if !text.contains(&cause) {
            text.push_str(": ");
            text.push_str(&cause);
        }
    }
    text
}

fn load(preset: Option<&Path>) -> Result<Setup, Failure> {
    match preset {
        Some(p) => load_setup(p).map_err(bad),
        None => default_setup().map_err(bad),
    }
}

fn base_dir(preset: Option<&Path>) -> Option<PathBuf> {
    preset.and_then(|p| p.parent().map(Path::to_path_buf))
}

#[cfg(feature = "gui")]
fn gui(preset: Option<PathBuf>, measured: Option<PathBuf>) -> CliResult {
    let setup = load(preset.as_deref())?;
    epas_tuner::gui::run_gui(setup, preset, measured).map_err(|e| {
        runtime(anyhow!(
            "cannot open the window ({e}); without a display, use the headless subcommands (see --help)"
        ))
    })
}

#[cfg(not(feature = "gui"))]
fn gui(_preset: Option<PathBuf>, _measured: Option<PathBuf>) -> CliResult {
    Err(bad(anyhow!(
        "this build has no GUI (built without the `gui` feature); use a subcommand, see --help"
    )))
}

/// Writes text to a file atomically ([`epas_tuner::setup::atomic`]).
fn write_atomic(path: &Path, text: &str) -> anyhow::Result<()> {
    epas_tuner::setup::atomic::write_atomic(path, text.as_bytes())
        .with_context(|| format!("cannot write {}", path.display()))
}

/// [`evaluate`] with its progress on stderr, one step per finished case (the total is known
/// from the first case on: the full FMVSS series grows once "A" is known).
fn evaluate_with_progress(
    setup: &Setup,
    options: &EvalOptions,
    label: &str,
) -> Result<epas_tuner::evaluation::Evaluation, Failure> {
    let shown: std::sync::OnceLock<progress::Progress> = std::sync::OnceLock::new();
    let result = evaluate(setup, options, &|p: Progress| match p {
        Progress::CaseFinished {
            id,
            ok,
            done,
            total,
            ..
        } => {
            let p = shown.get_or_init(|| progress::Progress::new(label, total as u64, "cases"));
            p.set_total(total as u64);
            p.set(done as u64, &if ok { id } else { format!("{id} failed") });
        }
    });
    if let Some(p) = shown.get() {
        p.finish();
    }
    result.map_err(runtime)
}

fn evaluate_cmd(preset: Option<&Path>, json: bool, out: Option<&Path>) -> CliResult {
    let setup = load(preset)?;
    // The output holds metrics, cost and verdicts, no trace.
    let options = EvalOptions {
        base_dir: base_dir(preset),
        channels: Channels::Required,
        ..EvalOptions::default()
    };
    let eval = evaluate_with_progress(&setup, &options, "evaluate")?;
    let text = serde_json::to_string_pretty(&eval).map_err(runtime)?;
    if let Some(path) = out {
        write_atomic(path, &text).map_err(runtime)?;
    }
    if json {
        outln!("{text}");
    } else {
        print_table(&eval.metrics)?;
        outln!("{}", realism_line(&eval.realism));
        print_cases(&eval)?;
        match eval.cost {
            Some(j) => outln!("cost J = {j:.5} (seed eq. 4 over the weighted targets)"),
            None => outln!("cost J: not available (a weighted metric was refused)"),
        }
        outln!("wall time {:.0} ms", eval.timing.wall_ms);
    }
    Ok(())
}

/// A target as text: `a .. b`, or `≤ b` / `≥ a` for a one-sided one (never ±inf).
fn fmt_target(min: f64, max: f64) -> String {
    match (min.is_finite(), max.is_finite()) {
        (true, true) => format!("{} .. {}", format_value(min), format_value(max)),
        (false, true) => format!("≤ {}", format_value(max)),
        (true, false) => format!("≥ {}", format_value(min)),
        (false, false) => "any".to_string(),
    }
}

/// `realism: 27/30 inside (outside: T6 0.4840 N·m/deg [0.1, 0.4], …; refused: E4) (…)`.
fn realism_line(r: &RealismReport) -> String {
    let mut notes = Vec::new();
    if !r.outside.is_empty() {
        let list: Vec<String> = r
            .outside
            .iter()
            .map(|o| {
                format!(
                    "{} {} {} [{}, {}]",
                    o.id,
                    format_value(o.value),
                    o.unit,
                    o.min,
                    o.max
                )
            })
            .collect();
        notes.push(format!("outside: {}", list.join(", ")));
    }
    if !r.undecided.is_empty() {
        notes.push(format!(
            "undecided (censored beyond the analysed band): {}",
            r.undecided.join(", ")
        ));
    }
    if !r.refused.is_empty() {
        notes.push(format!("refused: {}", r.refused.join(", ")));
    }
    let notes = if notes.is_empty() {
        String::new()
    } else {
        format!(" ({})", notes.join("; "))
    };
    format!(
        "realism: {}/{} inside{notes} (METRICS.md §5.4 ranges, not the targets)",
        r.inside, r.counted
    )
}

fn print_table(metrics: &[MetricResult]) -> CliResult {
    outln!(
        "{:<4} {:<52} {:>10} {:<12} {:>21} {:<6}",
        "id",
        "metric",
        "value",
        "unit",
        "target",
        "within"
    );
    for m in metrics {
        // "≥ 3.000" for a value censored at the analysed band's edge (R10).
        let value = m.value.map_or_else(
            || "refused".to_string(),
            |v| format!("{}{}", m.bound_mark(), format_value(v)),
        );
        let target = m
            .target
            .map_or_else(String::new, |t| fmt_target(t.min, t.max));
        let within = match m.within {
            Some(true) => "yes",
            Some(false) => "NO",
            None => "",
        };
        outln!(
            "{:<4} {:<52} {:>10} {:<12} {:>21} {:<6}",
            m.id,
            m.name,
            value,
            m.unit,
            target,
            within
        );
        if let Some(reason) = &m.refused {
            outln!("     └ refused: {reason}");
        }
        if let Some(note) = m.threshold_note() {
            outln!("     └ {note}");
        }
    }
    Ok(())
}

fn print_cases(eval: &Evaluation) -> CliResult {
    let failed: Vec<_> = eval.cases.iter().filter(|c| !c.ok).collect();
    outln!(
        "{} cases, {} ok",
        eval.cases.len(),
        eval.cases.len() - failed.len()
    );
    for c in failed {
        outln!(
            "  case {} failed: {}",
            c.id,
            c.error.as_deref().unwrap_or("?")
        );
    }
    let rippling: Vec<_> = eval
        .cases
        .iter()
        .filter_map(|c| Some((c, c.smoothness.as_ref()?.failure()?)))
        .collect();
    outln!(
        "loop smoothness: {} of {} runs with a trace fail (MODEL.md §6.3b)",
        rippling.len(),
        eval.cases.iter().filter(|c| c.smoothness.is_some()).count()
    );
    for (c, why) in rippling {
        outln!("  case {}: {why}", c.id);
    }
    Ok(())
}

fn cases_cmd(preset: Option<&Path>) -> CliResult {
    let setup = load(preset)?;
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

#[allow(clippy::too_many_arguments)]
fn simulate_cmd(
    preset: Option<&Path>,
    case: Option<String>,
    manoeuvre: Option<SimManoeuvre>,
    speed_kph: Option<f64>,
    amplitude_deg: Option<f64>,
    freq_hz: f64,
    rate_dps: f64,
    duration_s: Option<f64>,
    csv: Option<&Path>,
    mf4: Option<&Path>,
) -> CliResult {
    let setup = load(preset)?;
    let model = Model::new(&setup, base_dir(preset).as_deref()).map_err(bad)?;
    let trace = if let Some(id) = case {
        let cases = expand(&setup.test_plan);
        let Some(info) = cases.iter().find(|c| c.id == id) else {
            let known: Vec<&str> = cases.iter().map(|c| c.id.as_str()).collect();
            return Err(bad(anyhow!(
                "unknown case `{id}`; the plan has: {}",
                known.join(", ")
            )));
        };
        let only = vec![info.group.clone()];
        let (runs, _) = run_plan(
            &model,
            &setup.test_plan,
            Some(&only),
            Channels::All,
            &Default::default(),
            &|_| {},
        );
        let run = runs
            .into_iter()
            .find(|r| r.info.id == id)
            .ok_or_else(|| runtime(anyhow!("case {id} did not run")))?;
        run.result
            .map_err(|e| runtime(anyhow!("case {id} failed: {e}")))?
            .as_ref()
            .clone()
    } else {
        let (Some(m), Some(speed), Some(amp)) = (manoeuvre, speed_kph, amplitude_deg) else {
            return Err(bad(anyhow!(
                "--manoeuvre, --speed-kph and --amplitude-deg are required without --case"
            )));
        };
        check_speed("--speed-kph", speed)?;
        check_range(
            "--amplitude-deg",
            amp,
            -limits::MAX_SWA_DEG,
            false,
            limits::MAX_SWA_DEG,
            "deg",
        )?;
        if let Some(d) = duration_s {
            check_range("--duration-s", d, 0.0, true, limits::MAX_RUN_S, "s")?;
        }
        let mut input: Box<dyn SteerInput> = match m {
            SimManoeuvre::Hold => Box::new(Hold::new(amp, duration_s.unwrap_or(8.0))),
            SimManoeuvre::Ramp => {
                check_range(
                    "--rate-dps",
                    rate_dps,
                    limits::MIN_SWA_RATE_DPS,
                    false,
                    limits::MAX_SWA_RATE_DPS,
                    "deg/s",
                )?;
                // Ramp to |A| at R deg/s (no ay stop), then hold 2 s; a duration cuts it short.
                let mut r = Ramp::new(amp.signum(), rate_dps, 3.0, f64::INFINITY, amp.abs(), 2.0);
                if let Some(d) = duration_s {
                    r.hold_s = (d - 3.0 - amp.abs() / rate_dps).max(0.0);
                }
                Box::new(r)
            }
            SimManoeuvre::Weave => {
                check_freq("--freq-hz", freq_hz)?;
                let cycles = duration_s.map_or(6.0, |d| ((d - 3.0) * freq_hz).floor().max(1.0));
                Box::new(Weave {
                    amplitude_deg: amp,
                    freq_hz,
                    cycles: cycles as u32,
                    fade_in_cycles: 1,
                    settle_s: 3.0,
                })
            }
        };
        // Each option is in range, but together they may still ask for too long a run
        // (a 720° ramp at 0.1°/s): refused here, naming them, before the engine sizes a trace.
        let run_s = input.max_duration_s();
        if !limits::within(run_s, 0.0, limits::MAX_RUN_S) {
            let duration = duration_s.map_or(String::new(), |d| format!(", --duration-s {d}"));
            let options = match m {
                SimManoeuvre::Hold => format!("--duration-s {}", duration_s.unwrap_or(8.0)),
                SimManoeuvre::Ramp => {
                    format!("--amplitude-deg {amp} at --rate-dps {rate_dps}{duration}")
                }
                SimManoeuvre::Weave => format!("--freq-hz {freq_hz}{duration}"),
            };
            return Err(bad(anyhow!(
                "the {} would run {run_s:.0} s ({options}); allowed: at most {} s",
                format!("{m:?}").to_lowercase(),
                limits::MAX_RUN_S
            )));
        }
        simulate(&model, &RunSpec::at_speed(speed), input.as_mut()).map_err(runtime)?
    };
    if let Some(csv) = csv {
        write_atomic(csv, &trace.to_csv()).map_err(runtime)?;
        eprintln!("wrote {} samples to {}", trace.len(), csv.display());
    }
    if let Some(mf4) = mf4 {
        epas_tuner::measured::mdf::write_trace(&trace, mf4).map_err(runtime)?;
        eprintln!("wrote {} samples to {}", trace.len(), mf4.display());
    }
    Ok(())
}

/// `lo ≤ v ≤ hi` (or `lo < v` when `lo_open`), else bad input naming the option, the value,
/// the allowed range and its unit.
fn check_range(name: &str, v: f64, lo: f64, lo_open: bool, hi: f64, unit: &str) -> CliResult {
    if limits::in_range(v, lo, lo_open, hi) {
        return Ok(());
    }
    Err(bad(anyhow!(
        "{name} = {v}: expected {}",
        limits::range_text(lo, lo_open, hi, unit)
    )))
}

fn check_speed(name: &str, v: f64) -> CliResult {
    check_range(name, v, 0.0, true, limits::MAX_SPEED_KPH, "km/h")
}

fn check_freq(name: &str, v: f64) -> CliResult {
    check_range(
        name,
        v,
        limits::MIN_FREQ_HZ,
        false,
        limits::MAX_FREQ_HZ,
        "Hz",
    )
}

/// Reads a JSON file into `T`, naming the file and the field path of any problem.
fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, Failure> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| bad(anyhow!("{}: cannot read: {e}", path.display())))?;
    let mut de = serde_json::Deserializer::from_str(&text);
    serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let at = e.path().to_string();
        bad(anyhow!("{}: at `{at}`: {}", path.display(), e.into_inner()))
    })
}

fn truncate(s: &str, n: usize) -> String {
    s.chars().take(n).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_realism_line_names_an_undecided_censored_metric() {
        let report = RealismReport {
            inside: 28,
            counted: 30,
            outside: Vec::new(),
            undecided: vec!["R10".to_string()],
            refused: vec!["E4".to_string()],
        };
        let line = realism_line(&report);
        assert!(
            line.contains("undecided (censored beyond the analysed band): R10; refused: E4"),
            "{line}"
        );
    }
}
