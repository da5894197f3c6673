//! The csv target: a mutated CSV parsed as `measure` parses it and run through the metric
//! extraction `measure` runs, whose every row must be a finite value or a refusal.

use epas_tuner::evaluation::report_metrics;
use epas_tuner::metrics::catalogue::{
    SwdRun, SweepEstimator, ramp_metrics, reference_angle_metric, swd_metrics, sweep_metrics,
    weave_metrics,
};
use epas_tuner::metrics::smoothness::{SmoothnessSpec, check_case};
use epas_tuner::metrics::swd_profile::{SWD_FREQ_HZ, SteerDirection};
use epas_tuner::sim::{Trace, ch};

use super::guard::{guarded, variant};
use super::rng::Rng;
use super::stats::{Config, Stats, Target};

/// The options of one `measure` run: which extraction, and the figures it is told.
struct Measure {
    /// 0 weave, 1 ramp, 2 sweep, 3 SWD.
    manoeuvre: usize,
    freq_hz: f64,
    sweep_end_hz: f64,
    speed_kph: Option<f64>,
    deadband: f64,
}

impl Measure {
    /// Random options, mostly the extraction that fits a real run (`hint`) and then mostly
    /// the options it was made with.
    fn random(hint: Option<usize>, rng: &mut Rng) -> Self {
        let manoeuvre = match hint {
            Some(m) if rng.chance(0.8) => m,
            _ => rng.below(4),
        };
        let any_freq = rng.range(0.01, 20.0);
        let mut freq_hz = *rng.pick(&[0.2, 0.2, 0.2, 0.5, 1.0, 0.01, 20.0, any_freq]);
        let sweep_end_hz = *rng.pick(&[4.0, 0.01, 20.0]);
        let mut speed_kph = *rng.pick(&[None, Some(100.0), Some(80.0), Some(250.0), Some(1e-9)]);
        // A real run mostly gets the options it was made with, so that its extraction reaches
        // the metric code (the A8 speed checks refuse a wrong --speed-kph before it).
        if hint.is_some() && rng.chance(0.6) {
            freq_hz = 0.2;
            speed_kph = None;
        }
        let deadband = *rng.pick(&[1.0, 0.5, 1e-9, 20.0]);
        Measure {
            manoeuvre,
            freq_hz,
            sweep_end_hz,
            speed_kph,
            deadband,
        }
    }

    /// The extraction and smoothness check on `trace`: its outcome class, and the broken
    /// invariants (a report row that is neither a finite value nor a refusal with a reason, a
    /// smoothness figure that is not a number and passed).
    fn run(&self, trace: &Trace) -> (String, Vec<String>) {
        let sign = trace
            .get(ch::SWA_DEG)
            .and_then(|s| s.iter().find(|v| v.abs() > 5.0))
            .map_or(1.0, |v| v.signum());
        let options = epas_tuner::setup::MetricOptions {
            deadband_torque_nm: self.deadband,
            ..Default::default()
        };
        let (freq_hz, speed_kph) = (self.freq_hz, self.speed_kph);
        let (name, spec, extracted) = match self.manoeuvre {
            0 => (
                "weave",
                SmoothnessSpec::Weave { freq_hz },
                weave_metrics(trace, freq_hz, speed_kph, None),
            ),
            1 => {
                let mut v = ramp_metrics(&[trace], &options, speed_kph);
                v.push(reference_angle_metric(&[trace]));
                ("ramp", SmoothnessSpec::Ramp, v)
            }
            2 => (
                "sweep",
                SmoothnessSpec::Sweep {
                    end_hz: self.sweep_end_hz,
                },
                sweep_metrics(trace, SweepEstimator::WelchH1, speed_kph),
            ),
            _ => (
                "swd",
                SmoothnessSpec::SineWithDwell {
                    freq_hz: SWD_FREQ_HZ,
                    direction: if sign >= 0.0 {
                        SteerDirection::Left
                    } else {
                        SteerDirection::Right
                    },
                },
                swd_metrics(&[SwdRun {
                    trace,
                    sign,
                    multiplier: None,
                }]),
            ),
        };
        let smooth = check_case(spec, trace);
        // The contract is what `measure` reports: `report_metrics` turns a non-finite block
        // result into a refusal, so every row is a finite value or a refusal with a reason.
        let map = extracted.iter().cloned().collect();
        let rows = report_metrics(&map, &Default::default());
        let mut broken = Vec::new();
        let mut values = 0;
        for (id, _) in &extracted {
            let Some(row) = rows.iter().find(|r| r.id == *id) else {
                broken.push(format!("metric {id} is not in the report"));
                continue;
            };
            match (row.value, &row.refused) {
                (Some(v), None) if v.is_finite() => values += 1,
                (None, Some(reason)) if !reason.is_empty() => {}
                other => broken.push(format!("metric {id}: {other:?}")),
            }
        }
        // A figure that is not a number must fail the check, never pass it.
        for c in &smooth.checks {
            if c.passed && !c.value.is_finite() {
                broken.push(format!("smoothness figure passed: {}", c.describe()));
            }
        }
        let class = format!(
            "{name}: {values}/{} values, smoothness {:?}",
            extracted.len(),
            smooth.status
        );
        (class, broken)
    }
}

/// Parses a CSV as `measure` does and runs the metric extraction `measure` runs on it.
pub(super) fn run_csv(
    text: &str,
    hint: Option<usize>,
    rng: &mut Rng,
    stats: &mut Stats,
    cfg: &Config,
    index: u64,
) {
    const LABEL: &str = "fuzz.csv";
    // One in 16 goes through the file reader itself; the rest through the same parser in
    // memory, which keeps the run fast.
    let via_file = index.is_multiple_of(16);
    let measure = Measure::random(hint, rng);
    let path = cfg
        .out_dir
        .join(format!("csv-input-{}.csv", std::process::id()));
    if via_file {
        let _ = std::fs::create_dir_all(&cfg.out_dir);
        let _ = std::fs::write(&path, text);
    }
    let outcome = guarded(|| -> Result<(String, Vec<String>), String> {
        let trace = if via_file {
            Trace::read_csv(&path, &ch::REQUIRED)
        } else {
            Trace::from_csv_str(text, LABEL)
                .and_then(|t| t.require(&ch::REQUIRED, LABEL).map(|()| t))
        }
        .map_err(|e| format!("E{}\n{e}", variant(&e)))?;
        Ok(measure.run(&trace))
    });
    match outcome {
        Ok(Ok((class, broken))) => {
            if !broken.is_empty() {
                stats.finding(
                    cfg,
                    Target::Csv,
                    index,
                    "non-finite-metric",
                    &broken.join("\n"),
                    text,
                );
            }
            stats.class(class);
        }
        Ok(Err(e)) => {
            let (class, message) = e.split_once('\n').unwrap_or((&e, ""));
            let label = if via_file {
                path.display().to_string()
            } else {
                LABEL.to_owned()
            };
            if !message.contains(&label) {
                stats.finding(cfg, Target::Csv, index, "error-without-file", message, text);
            }
            stats.class(format!("error {}", &class[1..]));
        }
        Err(p) => stats.finding(cfg, Target::Csv, index, "panic", &p, text),
    }
    if via_file {
        let _ = std::fs::remove_file(&path);
    }
}
