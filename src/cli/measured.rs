//! The CLI of measured data: reading a measured run (CSV or MDF4, through a channel mapping),
//! `measure`, which extracts its metrics, and `correlate`, which sets measured runs beside
//! their simulated plan cases.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::anyhow;
use epas_tuner::correlation::{
    RunCorrelation, case_params, choose_case, compare, find_cases, overall_rms, simulate_cases,
};
use epas_tuner::manoeuvre::plan::{CaseInfo, ManoeuvreKind};
use epas_tuner::measured::mapping::{ChannelMap, ChannelSpec};
use epas_tuner::measured::{self, MeasuredError};
use epas_tuner::setup::Setup;
use epas_tuner::sim::Trace;
use epas_tuner::sim::engine::Model;

use epas_tuner::correlation::{RunParams, condition_run, conditioned_metrics};
use epas_tuner::evaluation::{MetricResult, report_metrics};
use epas_tuner::metrics::smoothness::{Smoothness, SmoothnessSpec, Status, check_case};
use epas_tuner::metrics::swd_profile::{SWD_FREQ_HZ, SteerDirection};
use epas_tuner::setup::load::default_setup;
use epas_tuner::sim::ch;

use super::{
    CliResult, Failure, MeasureManoeuvre, bad, base_dir, check_freq, check_range, check_speed,
    load, print_table, runtime, stdout_failure,
};

/// The mapping of `--channel` options over an optional `--channel-map` file.
pub(super) fn channel_map(
    channels: &[String],
    map_file: Option<&Path>,
) -> Result<ChannelMap, Failure> {
    let mut specs = Vec::new();
    if let Some(path) = map_file {
        let text = std::fs::read_to_string(path).map_err(|e| {
            bad(anyhow!(
                "{}: cannot read the channel map: {e}",
                path.display()
            ))
        })?;
        specs.extend(ChannelMap::parse_file_text(&text, &path.display().to_string()).map_err(bad)?);
    }
    for c in channels {
        specs.push(ChannelSpec::parse(c, "--channel").map_err(bad)?);
    }
    ChannelMap::new(specs).map_err(bad)
}

/// True for the extensions of MDF4 files.
/// A measured run: MDF4 by its extension, else CSV (the GUI picks the reader the same way). A
/// file that cannot be read or mapped is the user's input (exit 2).
pub(super) fn read_measured(path: &Path, map: &ChannelMap) -> Result<Trace, Failure> {
    measured::read_file(path, map).map_err(|e: MeasuredError| bad(e))
}

pub(super) fn read_measured_csv(path: &Path, map: &ChannelMap) -> Result<Trace, Failure> {
    measured::read_csv(path, map).map_err(|e: MeasuredError| bad(e))
}

pub(super) fn read_measured_mdf(path: &Path, map: &ChannelMap) -> Result<Trace, Failure> {
    measured::read_mdf(path, map).map_err(|e: MeasuredError| bad(e))
}

/// `FILE` or `FILE=CASE`: the case after the last `=` when the whole text is not a file.
fn split_measured(arg: &str) -> (PathBuf, Option<String>) {
    if !Path::new(arg).exists()
        && let Some((file, case)) = arg.rsplit_once('=')
        && !case.is_empty()
    {
        return (PathBuf::from(file), Some(case.to_owned()));
    }
    (PathBuf::from(arg), None)
}

/// Reads every `FILE[=CASE]` and finds its plan cases: `(label, candidates, trace)`. All files
/// are read and matched first, so a bad one is reported before minutes of simulation.
pub(super) fn read_and_match(
    setup: &Setup,
    measured_args: &[String],
    map: &ChannelMap,
) -> Result<Vec<(String, Vec<CaseInfo>, Trace)>, Failure> {
    let mut runs = Vec::new();
    for arg in measured_args {
        let (path, named) = split_measured(arg);
        let label = path.display().to_string();
        let trace = read_measured(&path, map)?;
        let candidates =
            find_cases(&setup.test_plan, &trace, named.as_deref(), &label).map_err(bad)?;
        runs.push((label, candidates, trace));
    }
    Ok(runs)
}

pub(super) fn correlate_cmd(
    preset: Option<&Path>,
    measured_args: &[String],
    channels: &[String],
    map_file: Option<&Path>,
    json: bool,
) -> CliResult {
    let setup = load(preset)?;
    let model = Model::new(&setup, base_dir(preset).as_deref()).map_err(bad)?;
    let map = channel_map(channels, map_file)?;
    let runs = read_and_match(&setup, measured_args, &map)?;
    let cases: Vec<_> = runs
        .iter()
        .flat_map(|(_, c, _)| c.iter().cloned())
        .collect();
    let simulated = simulate_cases(&model, &setup, &cases, &Default::default());
    let mut results: Vec<RunCorrelation> = Vec::new();
    for (label, candidates, trace) in &runs {
        let case = choose_case(trace, candidates, &simulated);
        let sim = match simulated.get(&case.id) {
            Some(Ok(t)) => t,
            Some(Err(why)) => {
                return Err(runtime(anyhow!(
                    "{label}: the simulated case {} failed: {why}",
                    case.id
                )));
            }
            None => return Err(runtime(anyhow!("{label}: case {} did not run", case.id))),
        };
        let params = case_params(&setup.test_plan, case);
        results.push(compare(
            label,
            case,
            &params,
            sim,
            trace,
            &setup.metric_options,
        ));
    }
    let overall = overall_rms(&results);
    if json {
        outln!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "preset": preset.map_or("(default)".to_owned(), |p| p.display().to_string()),
                "runs": results,
                "rms_relative": overall,
            }))
            .map_err(runtime)?
        );
        return Ok(());
    }
    for run in &results {
        outln!(
            "{} → case {} ({}, {:.0} km/h)",
            run.measured,
            run.case,
            run.manoeuvre,
            run.speed_kph
        );
        match &run.measured_conditioning {
            Some(c) => outln!("  measured {}", describe_conditioning(&Ok(Some(c.clone())))),
            None if run.manoeuvre == ManoeuvreKind::SineWithDwell.name() => {
                outln!("  measured {}", describe_conditioning(&Ok(None)))
            }
            None => outln!("  measured conditioning: refused (the reason is on each metric)"),
        }
        outln!(
            "  {:<4} {:<44} {:>11} {:>11} {:>11} {:>8}  {}",
            "id",
            "metric",
            "simulated",
            "measured",
            "sim − meas",
            "rel.",
            "unit"
        );
        for m in &run.metrics {
            let num = |v: Option<f64>| v.map_or("—".to_owned(), |v| format!("{v:.4}"));
            let name: String = m.name.chars().take(44).collect();
            out!(
                "  {:<4} {:<44} {:>11} {:>11} {:>11} {:>8}  {}",
                m.id,
                name,
                num(m.simulated),
                num(m.measured),
                num(m.difference),
                m.relative
                    .map_or("—".to_owned(), |r| format!("{:+.1} %", 100.0 * r)),
                m.unit
            );
            if let Some(why) = &m.refused {
                out!("  ({why})");
            }
            outln!();
        }
        outln!(
            "  RMS of the relative differences: {}",
            run.rms_relative
                .map_or("— (no metric on both sides)".to_owned(), |r| format!(
                    "{:.2} %",
                    100.0 * r
                ))
        );
        outln!();
    }
    outln!(
        "overall RMS of the relative differences ({} runs): {}",
        results.len(),
        overall.map_or("—".to_owned(), |r| format!("{:.2} %", 100.0 * r))
    );
    Ok(())
}

#[allow(clippy::too_many_arguments)]
pub(super) fn measure_cmd(
    csv: Option<&Path>,
    mdf: Option<&Path>,
    channels: &[String],
    channel_map: Option<&Path>,
    manoeuvre: MeasureManoeuvre,
    speed_kph: Option<f64>,
    freq_hz: f64,
    sweep_end_hz: f64,
    deadband_torque_nm: Option<f64>,
    json: bool,
) -> CliResult {
    if let Some(v) = speed_kph {
        check_speed("--speed-kph", v)?;
    }
    let mut metric_options = default_setup().map_err(runtime)?.metric_options;
    if let Some(t) = deadband_torque_nm {
        check_range("--deadband-torque-nm", t, 0.0, true, 20.0, "N·m")?;
        metric_options.deadband_torque_nm = t;
    }
    let map = self::channel_map(channels, channel_map)?;
    let (file, trace) = match (csv, mdf) {
        (Some(path), _) => (path, read_measured_csv(path, &map)?),
        (None, Some(path)) => (path, read_measured_mdf(path, &map)?),
        (None, None) => return Err(bad(anyhow!("one of --csv or --mdf is required"))),
    };
    let swd_sign = || {
        trace
            .get(ch::SWA_DEG)
            .and_then(|s| s.iter().find(|v| v.abs() > 5.0))
            .map_or(1.0, |v| v.signum())
    };
    // The loop-smoothness check of the measured run: reported, never a refusal, because a
    // measured car's ripple is a finding about that car, not a fault of the tool.
    let smoothness_spec = match manoeuvre {
        MeasureManoeuvre::Weave => {
            check_freq("--freq-hz", freq_hz)?;
            SmoothnessSpec::Weave { freq_hz }
        }
        MeasureManoeuvre::Ramp => SmoothnessSpec::Ramp,
        MeasureManoeuvre::Sweep => {
            check_freq("--sweep-end-hz", sweep_end_hz)?;
            SmoothnessSpec::Sweep {
                end_hz: sweep_end_hz,
            }
        }
        MeasureManoeuvre::Swd => SmoothnessSpec::SineWithDwell {
            freq_hz: SWD_FREQ_HZ,
            direction: if swd_sign() >= 0.0 {
                SteerDirection::Left
            } else {
                SteerDirection::Right
            },
        },
    };
    let params = RunParams {
        kind: match manoeuvre {
            MeasureManoeuvre::Weave => ManoeuvreKind::Weave,
            MeasureManoeuvre::Ramp => ManoeuvreKind::RampSteer,
            MeasureManoeuvre::Sweep => ManoeuvreKind::FrequencySweep,
            MeasureManoeuvre::Swd => ManoeuvreKind::SineWithDwell,
        },
        speed_kph,
        freq_hz,
        sweep_end_hz,
        sign: swd_sign(),
    };
    let (map, conditioning) = conditioned_metrics(&trace, &params, &metric_options);
    // The smoothness of the run as the metrics saw it (sensor noise filtered, docs/metrics.md 2.3).
    let smoothness = match condition_run(&trace, params.kind) {
        Ok((conditioned, _)) => check_case(smoothness_spec, &conditioned),
        Err(_) => check_case(smoothness_spec, &trace),
    };
    let conditioning_text = describe_conditioning(&conditioning);
    let rows: Vec<MetricResult> = report_metrics(&map, &Default::default())
        .into_iter()
        .filter(|m| map.contains_key(m.id.as_str()))
        .collect();
    if json {
        outln!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "file": file.display().to_string(),
                "format": if mdf.is_some() { "mdf4" } else { "csv" },
                "metrics": rows,
                "smoothness": smoothness,
                "conditioning": match &conditioning {
                    Ok(c) => serde_json::to_value(c).map_err(runtime)?,
                    Err(why) => serde_json::json!({ "refused": why.reason }),
                },
            }))
            .map_err(runtime)?
        );
    } else {
        outln!("{conditioning_text}");
        print_table(&rows)?;
        outln!("loop smoothness: {}", describe_smoothness(&smoothness));
    }
    Ok(())
}

/// One line on what conditioning (docs/metrics.md 2.3) did to a measured run.
pub(super) fn describe_conditioning(
    c: &Result<
        Option<epas_tuner::metrics::conditioning::Conditioning>,
        epas_tuner::metrics::Refusal,
    >,
) -> String {
    match c {
        Err(why) => format!("conditioning: refused ({why}); every metric is refused"),
        Ok(None) => {
            "conditioning: none (a sine with dwell is zeroed and filtered by FMVSS 126 S7.11)"
                .to_owned()
        }
        Ok(Some(c)) => {
            let mut text = format!("conditioning: {} Hz zero-phase low-pass", c.lowpass_hz);
            if let Some(step) = c.resampled_step_s {
                text.push_str(&format!(", resampled onto a uniform {step} s grid"));
            }
            if let Some(start) = c.input_start_s {
                let offsets: Vec<String> = c
                    .offsets
                    .iter()
                    .map(|(name, v)| format!("{name} {v:+.4}"))
                    .collect();
                text.push_str(&format!(
                    "; offsets (mean of the 1 s before the input at {start:.3} s) removed: {}",
                    offsets.join(", ")
                ));
            }
            for note in &c.notes {
                text.push_str(&format!("; {note}"));
            }
            text
        }
    }
}

/// One line for a smoothness verdict: the figures, then the reason or note if any.
fn describe_smoothness(s: &Smoothness) -> String {
    let figures: Vec<String> = s.checks.iter().map(|c| c.describe()).collect();
    let mut out = match s.status {
        Status::Passed => format!("passed ({})", figures.join(", ")),
        Status::Failed | Status::NotChecked => s.reason.clone().unwrap_or_default(),
    };
    if let Some(note) = &s.note {
        out.push_str(&format!(" [{note}]"));
    }
    out
}
