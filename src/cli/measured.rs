//! Reading measured runs for `measure`, `correlate` and `fit`: the channel mapping of
//! `--channel` options over a `--channel-map` file, a CSV or MDF4 file read through it, each
//! `FILE[=CASE]` matched to its plan cases, and one line on what conditioning did to a run.

use std::path::{Path, PathBuf};

use anyhow::anyhow;
use clap::Args;

use epas_tuner::correlation::find_cases;
use epas_tuner::manoeuvre::plan::CaseInfo;
use epas_tuner::measured::mapping::{ChannelMap, ChannelSpec};
use epas_tuner::measured::{self, MeasuredError};
use epas_tuner::setup::Setup;
use epas_tuner::sim::Trace;

use super::{Failure, bad};

/// `--channel` and `--channel-map` of `correlate` and `fit` (`measure` explains them in its
/// own help).
#[derive(Debug, Args)]
pub(super) struct ChannelArgs {
    /// Channel mapping, as for `measure`.
    #[arg(long = "channel")]
    channels: Vec<String>,
    #[arg(long)]
    channel_map: Option<PathBuf>,
}

impl ChannelArgs {
    pub(super) fn map(&self) -> Result<ChannelMap, Failure> {
        channel_map(&self.channels, self.channel_map.as_deref())
    }
}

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

/// One line on what conditioning (docs/metrics.md §2.3) did to a measured run.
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
