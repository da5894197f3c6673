//! `epas-tuner measure`: the metrics of one manoeuvre extracted from a measured run (CSV or
//! MDF4), conditioned as docs/metrics.md §2.3 says, with its loop-smoothness verdict.

use std::io::Write as _;
use std::path::PathBuf;

use anyhow::anyhow;
use clap::{Args, ValueEnum};

use epas_tuner::correlation::{RunParams, condition_run, conditioned_metrics};
use epas_tuner::evaluation::{MetricResult, report_metrics};
use epas_tuner::manoeuvre::plan::ManoeuvreKind;
use epas_tuner::metrics::smoothness::{Smoothness, SmoothnessSpec, Status, check_case};
use epas_tuner::metrics::swd_profile::{SWD_FREQ_HZ, SteerDirection};
use epas_tuner::setup::load::default_setup;
use epas_tuner::sim::ch;

use super::evaluate::print_table;
use super::measured::{channel_map, describe_conditioning, read_measured_csv, read_measured_mdf};
use super::shared::{check_freq, check_range, check_speed};
use super::{CliResult, Failure, bad, runtime, stdout_failure};

/// Extract the metrics of one manoeuvre from a measured run (CSV or MDF4).
///
/// Example: epas-tuner measure --mdf run.mf4 --manoeuvre weave --freq-hz 0.2 --speed-kph 100
/// --channel swa_deg=SteerWhlAg*57.29578 --channel swt_nm=SteerWhlTq
#[derive(Debug, Args)]
#[command(group = clap::ArgGroup::new("input").required(true).args(["csv", "mdf"]))]
pub(super) struct MeasureArgs {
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
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum MeasureManoeuvre {
    Weave,
    Ramp,
    Sweep,
    Swd,
}

impl MeasureArgs {
    pub(super) fn run(self) -> CliResult {
        if let Some(v) = self.speed_kph {
            check_speed("--speed-kph", v)?;
        }
        let mut metric_options = default_setup().map_err(runtime)?.metric_options;
        if let Some(t) = self.deadband_torque_nm {
            check_range("--deadband-torque-nm", t, 0.0, true, 20.0, "N·m")?;
            metric_options.deadband_torque_nm = t;
        }
        let map = channel_map(&self.channels, self.channel_map.as_deref())?;
        let (file, trace) = match (&self.csv, &self.mdf) {
            (Some(path), _) => (path, read_measured_csv(path, &map)?),
            (None, Some(path)) => (path, read_measured_mdf(path, &map)?),
            (None, None) => return Err(bad(anyhow!("one of --csv or --mdf is required"))),
        };
        // The first clear steer's side (a sine with dwell is judged per direction).
        let swd_sign = trace
            .get(ch::SWA_DEG)
            .and_then(|s| s.iter().find(|v| v.abs() > 5.0))
            .map_or(1.0, |v| v.signum());
        let smoothness_spec = self.smoothness_spec(swd_sign)?;
        let params = RunParams {
            kind: match self.manoeuvre {
                MeasureManoeuvre::Weave => ManoeuvreKind::Weave,
                MeasureManoeuvre::Ramp => ManoeuvreKind::RampSteer,
                MeasureManoeuvre::Sweep => ManoeuvreKind::FrequencySweep,
                MeasureManoeuvre::Swd => ManoeuvreKind::SineWithDwell,
            },
            speed_kph: self.speed_kph,
            freq_hz: self.freq_hz,
            sweep_end_hz: self.sweep_end_hz,
            sign: swd_sign,
        };
        let (map, conditioning) = conditioned_metrics(&trace, &params, &metric_options);
        // The smoothness of the run as the metrics saw it (sensor noise filtered,
        // docs/metrics.md §2.3).
        let smoothness = match condition_run(&trace, params.kind) {
            Ok((conditioned, _)) => check_case(smoothness_spec, &conditioned),
            Err(_) => check_case(smoothness_spec, &trace),
        };
        let conditioning_text = describe_conditioning(&conditioning);
        let rows: Vec<MetricResult> = report_metrics(&map, &Default::default())
            .into_iter()
            .filter(|m| map.contains_key(m.id.as_str()))
            .collect();
        if self.json {
            outln!(
                "{}",
                serde_json::to_string_pretty(&serde_json::json!({
                    "file": file.display().to_string(),
                    "format": if self.mdf.is_some() { "mdf4" } else { "csv" },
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

    /// The loop-smoothness check of the measured run: reported, never a refusal, because a
    /// measured car's ripple is a finding about that car, not a fault of the tool.
    fn smoothness_spec(&self, swd_sign: f64) -> Result<SmoothnessSpec, Failure> {
        Ok(match self.manoeuvre {
            MeasureManoeuvre::Weave => {
                check_freq("--freq-hz", self.freq_hz)?;
                SmoothnessSpec::Weave {
                    freq_hz: self.freq_hz,
                }
            }
            MeasureManoeuvre::Ramp => SmoothnessSpec::Ramp,
            MeasureManoeuvre::Sweep => {
                check_freq("--sweep-end-hz", self.sweep_end_hz)?;
                SmoothnessSpec::Sweep {
                    end_hz: self.sweep_end_hz,
                }
            }
            MeasureManoeuvre::Swd => SmoothnessSpec::SineWithDwell {
                freq_hz: SWD_FREQ_HZ,
                direction: if swd_sign >= 0.0 {
                    SteerDirection::Left
                } else {
                    SteerDirection::Right
                },
            },
        })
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
