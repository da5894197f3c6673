//! Measured data into a [`Trace`]: reading the files loggers and steering robots write (our CSV,
//! any CSV through a channel mapping, MDF4), mapping their channels onto ours with scale and
//! offset, and resampling channels recorded at different rates onto one grid. The metrics then
//! run on the result exactly as on a simulated trace. Writing a trace as MDF4 lives here too, so
//! simulated runs open in the tools tuners already use.

pub mod mapping;
pub mod mdf;

use epas_core::setup::limits::MAX_TRACE_BYTES;
use epas_core::sim::trace::{CsvError, Trace, ch, interpolate_linear, median_step};
use mapping::{ChannelMap, TARGETS};

/// Why a measured file could not become a trace.
#[derive(Debug, thiserror::Error)]
pub enum MeasuredError {
    #[error("{origin}: `{text}`: {why}")]
    BadMapping {
        origin: String,
        text: String,
        why: String,
    },
    #[error("{path}: not a channel mapping: {why}")]
    BadMappingFile { path: String, why: String },
    #[error(transparent)]
    Csv(#[from] CsvError),
    #[error("{path}: cannot read as MDF4: {why}")]
    Mdf { path: String, why: String },
    #[error("{path}: cannot write MDF4: {why}")]
    MdfWrite { path: String, why: String },
    #[error(
        "{path}: no channel `{source_name}` for `{target}`; the file has: {found} (map one with `--channel {target}=NAME`)"
    )]
    MissingSource {
        path: String,
        target: String,
        source_name: String,
        found: String,
    },
    #[error("{path}: channel `{name}` has no time axis (no master channel in its group)")]
    NoTime { path: String, name: String },
    #[error("{path}: channel `{name}`: time must increase strictly; sample {index} does not")]
    TimeNotIncreasing {
        path: String,
        name: String,
        index: usize,
    },
    #[error("{path}: channel `{name}`: sample {index} is not a finite number ({value})")]
    NotFinite {
        path: String,
        name: String,
        index: usize,
        value: f64,
    },
    #[error("{path}: the channels share no common time span ({detail})")]
    NoOverlap { path: String, detail: String },
    #[error("{path}: needs at least {min} samples on the common time grid, found {found}")]
    TooShort {
        path: String,
        min: usize,
        found: usize,
    },
    #[error(
        "{path}: resampling onto a {step_s} s grid needs {bytes} bytes, above the cap of {cap} bytes"
    )]
    TooLarge {
        path: String,
        step_s: f64,
        bytes: u64,
        cap: u64,
    },
    #[error(
        "{path}: `t_s` cannot be mapped for an MDF4 file: each channel's time is its group's master channel"
    )]
    MappedMdfTime { path: String },
}

/// One measured channel on its own time axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Signal {
    pub name: String,
    pub unit: Option<String>,
    pub t_s: Vec<f64>,
    pub values: Vec<f64>,
}

/// The channels every measured run needs; the others are optional, and the metrics that need a
/// missing one are refused with its name.
pub const REQUIRED: [&str; 3] = [ch::T_S, ch::SWA_DEG, ch::SWT_NM];

/// Fewest samples on the common grid for any metric to be extracted.
pub const MIN_SAMPLES: usize = 10;

/// Builds our trace from measured signals: each of [`TARGETS`] taken from its mapped source (or
/// a source of the same name), scaled and offset, on one time grid. When every used signal has
/// the same time axis it is kept sample for sample; otherwise the signals are linearly
/// interpolated onto the fastest rate among them over the span they all cover.
pub fn assemble(signals: &[Signal], map: &ChannelMap, label: &str) -> Result<Trace, MeasuredError> {
    let found = || {
        signals
            .iter()
            .map(|s| s.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut used: Vec<(&str, &Signal, f64, f64)> = Vec::new();
    for target in TARGETS.iter().filter(|t| **t != ch::T_S) {
        let spec = map.source_of(target);
        match signals.iter().find(|s| s.name == spec.source) {
            Some(signal) => used.push((target, signal, spec.scale, spec.offset)),
            None if map.is_explicit(target) || REQUIRED.contains(target) => {
                return Err(MeasuredError::MissingSource {
                    path: label.to_owned(),
                    target: (*target).to_owned(),
                    source_name: spec.source,
                    found: found(),
                });
            }
            None => {}
        }
    }
    for (_, s, _, _) in &used {
        check_signal(s, label)?;
    }
    let first_t = &used[0].1.t_s;
    let same_axis = used.iter().all(|(_, s, _, _)| s.t_s == *first_t);
    let grid: Vec<f64> = if same_axis {
        first_t.clone()
    } else {
        common_grid(&used, label)?
    };
    if grid.len() < MIN_SAMPLES {
        return Err(MeasuredError::TooShort {
            path: label.to_owned(),
            min: MIN_SAMPLES,
            found: grid.len(),
        });
    }
    let mut columns = vec![(ch::T_S.to_owned(), grid.clone())];
    for (target, signal, scale, offset) in &used {
        let raw = if same_axis {
            signal.values.clone()
        } else {
            interpolate_linear(&signal.t_s, &signal.values, &grid)
        };
        let data = raw.into_iter().map(|v| v * scale + offset).collect();
        columns.push(((*target).to_owned(), data));
    }
    Ok(Trace::from_columns(columns))
}

/// Times strictly increasing and every value finite (a logger's invalid sample is NaN).
fn check_signal(s: &Signal, label: &str) -> Result<(), MeasuredError> {
    for (index, &value) in s.values.iter().chain(&s.t_s).enumerate() {
        if !value.is_finite() {
            return Err(MeasuredError::NotFinite {
                path: label.to_owned(),
                name: s.name.clone(),
                index: index % s.values.len().max(1),
                value,
            });
        }
    }
    // Finite from here, so `<=` is the whole of "not increasing".
    for (i, w) in s.t_s.windows(2).enumerate() {
        if w[1] <= w[0] {
            return Err(MeasuredError::TimeNotIncreasing {
                path: label.to_owned(),
                name: s.name.clone(),
                index: i + 1,
            });
        }
    }
    if s.t_s.len() != s.values.len() || s.t_s.len() < 2 {
        return Err(MeasuredError::TooShort {
            path: label.to_owned(),
            min: MIN_SAMPLES,
            found: s.t_s.len().min(s.values.len()),
        });
    }
    Ok(())
}

/// The fastest median sample interval of the used signals, over the span all of them cover.
fn common_grid(used: &[(&str, &Signal, f64, f64)], label: &str) -> Result<Vec<f64>, MeasuredError> {
    let start = used
        .iter()
        .map(|(_, s, _, _)| s.t_s[0])
        .fold(f64::NEG_INFINITY, f64::max);
    let end = used
        .iter()
        .map(|(_, s, _, _)| s.t_s[s.t_s.len() - 1])
        .fold(f64::INFINITY, f64::min);
    // The signals are finite (checked first), so `<=` is the whole of "no overlap".
    if end <= start {
        let spans: Vec<String> = used
            .iter()
            .map(|(_, s, _, _)| format!("{} {}–{} s", s.name, s.t_s[0], s.t_s[s.t_s.len() - 1]))
            .collect();
        return Err(MeasuredError::NoOverlap {
            path: label.to_owned(),
            detail: spans.join(", "),
        });
    }
    let step_s = used
        .iter()
        .map(|(_, s, _, _)| median_step(&s.t_s))
        .fold(f64::INFINITY, f64::min);
    let n = ((end - start) / step_s + 1e-9).floor() as u64 + 1;
    let bytes = n.saturating_mul(8).saturating_mul(used.len() as u64 + 1);
    if bytes > MAX_TRACE_BYTES {
        return Err(MeasuredError::TooLarge {
            path: label.to_owned(),
            step_s,
            bytes,
            cap: MAX_TRACE_BYTES,
        });
    }
    // Multiplied, not accumulated, so the grid does not drift over a long run.
    Ok((0..n).map(|k| start + k as f64 * step_s).collect())
}

/// The signals of a CSV file: every column but the time column, on the time column (`t_s`, or
/// the source the map gives for `t_s`, scaled and offset).
pub fn csv_signals(
    trace: &Trace,
    map: &ChannelMap,
    label: &str,
) -> Result<Vec<Signal>, MeasuredError> {
    let time = map.source_of(ch::T_S);
    let Some(t_raw) = trace.get(&time.source) else {
        return Err(MeasuredError::MissingSource {
            path: label.to_owned(),
            target: ch::T_S.to_owned(),
            source_name: time.source,
            found: trace
                .channels()
                .iter()
                .map(|c| c.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
        });
    };
    let t_s: Vec<f64> = t_raw.iter().map(|v| v * time.scale + time.offset).collect();
    Ok(trace
        .channels()
        .iter()
        .filter(|c| c.name != time.source)
        .map(|c| Signal {
            name: c.name.clone(),
            unit: None,
            t_s: t_s.clone(),
            values: c.data.clone(),
        })
        .collect())
}

/// A CSV file through a channel mapping (the columns may have any names).
pub fn read_csv(path: &std::path::Path, map: &ChannelMap) -> Result<Trace, MeasuredError> {
    let label = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| CsvError::Io {
        path: label.clone(),
        source,
    })?;
    let raw = Trace::from_csv_str(&text, &label)?;
    assemble(&csv_signals(&raw, map, &label)?, map, &label)
}

/// An MDF4 file through a channel mapping.
pub fn read_mdf(path: &std::path::Path, map: &ChannelMap) -> Result<Trace, MeasuredError> {
    let label = path.display().to_string();
    if map.is_explicit(ch::T_S) {
        return Err(MeasuredError::MappedMdfTime { path: label });
    }
    let signals = mdf::read_signals(path)?;
    assemble(&signals, map, &label)
}

/// True for the extensions of MDF4 files (`.mf4`, `.mdf`, any case).
pub fn is_mdf(path: &std::path::Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("mf4") || e.eq_ignore_ascii_case("mdf"))
}

/// A measured run: MDF4 by its extension ([`is_mdf`]), else CSV.
pub fn read_file(path: &std::path::Path, map: &ChannelMap) -> Result<Trace, MeasuredError> {
    if is_mdf(path) {
        read_mdf(path, map)
    } else {
        read_csv(path, map)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mapping::ChannelSpec;

    fn signal(name: &str, t: Vec<f64>, f: impl Fn(f64) -> f64) -> Signal {
        let values = t.iter().map(|&x| f(x)).collect();
        Signal {
            name: name.to_owned(),
            unit: None,
            t_s: t,
            values,
        }
    }

    fn grid(start: f64, step: f64, n: usize) -> Vec<f64> {
        (0..n).map(|k| start + k as f64 * step).collect()
    }

    #[test]
    fn channels_at_different_rates_meet_on_the_fastest_grid_over_the_common_span() {
        // Linear signals interpolate exactly, so the resampled values are known.
        let fast = signal("SteerWhlAg", grid(0.0, 0.001, 2001), |t| 0.5 * t);
        let slow = signal("SteerWhlTq", grid(0.1, 0.01, 150), |t| 3.0 - t);
        let map = ChannelMap::new(vec![
            ChannelSpec::parse("swa_deg=SteerWhlAg*57.29577951308232", "--channel").unwrap(),
            ChannelSpec::parse("swt_nm=SteerWhlTq*2+1", "--channel").unwrap(),
        ])
        .unwrap();
        let trace = assemble(&[fast, slow], &map, "run.mf4").unwrap();
        let t = trace.get(ch::T_S).unwrap();
        assert!((t[0] - 0.1).abs() < 1e-12 && (t[1] - t[0] - 0.001).abs() < 1e-12);
        assert!((t[t.len() - 1] - 1.59).abs() < 1e-9, "{}", t[t.len() - 1]);
        let swa = trace.get(ch::SWA_DEG).unwrap();
        let swt = trace.get(ch::SWT_NM).unwrap();
        for i in 0..t.len() {
            assert!((swa[i] - 0.5 * t[i] * 57.29577951308232).abs() < 1e-9);
            assert!((swt[i] - ((3.0 - t[i]) * 2.0 + 1.0)).abs() < 1e-9);
        }
        assert!(
            trace.get(ch::AY_G).is_none(),
            "an absent optional channel stays absent"
        );
    }

    #[test]
    fn one_shared_axis_is_kept_sample_for_sample() {
        let t = vec![
            0.0, 0.013, 0.02, 0.031, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09, 0.1,
        ];
        let a = signal("swa_deg", t.clone(), |x| x.sin());
        let b = signal("swt_nm", t.clone(), |x| x.cos());
        let trace = assemble(&[a.clone(), b], &ChannelMap::default(), "x").unwrap();
        assert_eq!(trace.get(ch::T_S).unwrap(), &t[..]);
        assert_eq!(trace.get(ch::SWA_DEG).unwrap(), &a.values[..]);
    }

    #[test]
    fn missing_bad_and_disjoint_channels_are_named() {
        let t = grid(0.0, 0.01, 20);
        let swa = signal("swa_deg", t.clone(), |x| x);
        let e = assemble(
            std::slice::from_ref(&swa),
            &ChannelMap::default(),
            "run.mf4",
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("`swt_nm`") && e.contains("the file has: swa_deg"),
            "{e}"
        );

        let map =
            ChannelMap::new(vec![ChannelSpec::parse("ay_g=AccY", "--channel").unwrap()]).unwrap();
        let swt = signal("swt_nm", t.clone(), |x| x);
        let e = assemble(&[swa.clone(), swt.clone()], &map, "run.mf4")
            .unwrap_err()
            .to_string();
        assert!(e.contains("`AccY` for `ay_g`"), "{e}");

        let mut nan = swt.clone();
        nan.values[7] = f64::NAN;
        let e = assemble(&[swa.clone(), nan], &ChannelMap::default(), "run.mf4")
            .unwrap_err()
            .to_string();
        assert!(e.contains("`swt_nm`: sample 7"), "{e}");

        let late = signal("swt_nm", grid(5.0, 0.01, 20), |x| x);
        let e = assemble(&[swa.clone(), late], &ChannelMap::default(), "run.mf4")
            .unwrap_err()
            .to_string();
        assert!(e.contains("no common time span"), "{e}");

        let mut back = swt;
        back.t_s[4] = back.t_s[3];
        let e = assemble(&[swa, back], &ChannelMap::default(), "run.mf4")
            .unwrap_err()
            .to_string();
        assert!(e.contains("sample 4 does not"), "{e}");
    }
}
