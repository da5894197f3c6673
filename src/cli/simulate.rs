//! `epas-tuner simulate`: one manoeuvre given by its options (hold, ramp, weave), or one case
//! of the test plan, simulated and written as CSV and/or MDF4. Owns the checks of the
//! manoeuvre's options, each alone and together (the length of the run they ask for).

use std::path::PathBuf;

use anyhow::anyhow;
use clap::{Args, ValueEnum};

use epas_tuner::manoeuvre::inputs::{Hold, Ramp, Weave};
use epas_tuner::manoeuvre::plan::{expand, run_plan};
use epas_tuner::setup::{Setup, limits};
use epas_tuner::sim::Trace;
use epas_tuner::sim::engine::{Channels, Model, RunSpec, SteerInput, simulate};

use super::shared::{PresetArg, check_freq, check_range, check_speed, write_atomic};
use super::{CliResult, Failure, bad, runtime};

/// Simulate one manoeuvre (or one plan case) and write its time series as CSV.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  epas-tuner simulate --case OC-100-ay3 --csv oc100.csv --mf4 oc100.mf4\n  epas-tuner simulate --manoeuvre weave --speed-kph 100 --amplitude-deg 20 --freq-hz 0.2 --csv weave.csv"
)]
pub(super) struct SimulateArgs {
    #[command(flatten)]
    preset: PresetArg,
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
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum SimManoeuvre {
    Hold,
    Ramp,
    Weave,
}

impl SimulateArgs {
    pub(super) fn run(self) -> CliResult {
        let setup = self.preset.load()?;
        let model = Model::new(&setup, self.preset.base_dir().as_deref()).map_err(bad)?;
        let trace = match &self.case {
            Some(id) => plan_case_trace(&model, &setup, id)?,
            None => self.manoeuvre_trace(&model)?,
        };
        if let Some(csv) = &self.csv {
            write_atomic(csv, &trace.to_csv()).map_err(runtime)?;
            eprintln!("wrote {} samples to {}", trace.len(), csv.display());
        }
        if let Some(mf4) = &self.mf4 {
            epas_tuner::measured::mdf::write_trace(&trace, mf4).map_err(runtime)?;
            eprintln!("wrote {} samples to {}", trace.len(), mf4.display());
        }
        Ok(())
    }

    /// The manoeuvre the options describe, checked and simulated.
    fn manoeuvre_trace(&self, model: &Model) -> Result<Trace, Failure> {
        let (Some(m), Some(speed), Some(amp)) =
            (self.manoeuvre, self.speed_kph, self.amplitude_deg)
        else {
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
        if let Some(d) = self.duration_s {
            check_range("--duration-s", d, 0.0, true, limits::MAX_RUN_S, "s")?;
        }
        let mut input = self.steer_input(m, amp)?;
        self.check_run_length(m, amp, input.as_ref())?;
        simulate(model, &RunSpec::at_speed(speed), input.as_mut()).map_err(runtime)
    }

    /// The steering input of manoeuvre `m` to (or with amplitude) `amp` degrees, its own
    /// options checked.
    fn steer_input(&self, m: SimManoeuvre, amp: f64) -> Result<Box<dyn SteerInput>, Failure> {
        let (freq_hz, rate_dps, duration_s) = (self.freq_hz, self.rate_dps, self.duration_s);
        Ok(match m {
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
        })
    }

    /// Each option is in range, but together they may still ask for too long a run (a 720°
    /// ramp at 0.1°/s): refused here, naming them, before the engine sizes a trace.
    fn check_run_length(&self, m: SimManoeuvre, amp: f64, input: &dyn SteerInput) -> CliResult {
        let (freq_hz, rate_dps, duration_s) = (self.freq_hz, self.rate_dps, self.duration_s);
        let run_s = input.max_duration_s();
        if limits::within(run_s, 0.0, limits::MAX_RUN_S) {
            return Ok(());
        }
        let duration = duration_s.map_or(String::new(), |d| format!(", --duration-s {d}"));
        let options = match m {
            SimManoeuvre::Hold => format!("--duration-s {}", duration_s.unwrap_or(8.0)),
            SimManoeuvre::Ramp => {
                format!("--amplitude-deg {amp} at --rate-dps {rate_dps}{duration}")
            }
            SimManoeuvre::Weave => format!("--freq-hz {freq_hz}{duration}"),
        };
        Err(bad(anyhow!(
            "the {} would run {run_s:.0} s ({options}); allowed: at most {} s",
            format!("{m:?}").to_lowercase(),
            limits::MAX_RUN_S
        )))
    }
}

/// The trace of the plan case `id`, with every channel (its group is run alone).
fn plan_case_trace(model: &Model, setup: &Setup, id: &str) -> Result<Trace, Failure> {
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
        model,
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
    Ok(run
        .result
        .map_err(|e| runtime(anyhow!("case {id} failed: {e}")))?
        .as_ref()
        .clone())
}
