//! Conditioning of a run before its metrics are extracted from measured data (docs/metrics.md §2.3):
//! one uniform time grid, each straight-ahead channel's zero offset removed (its mean over the
//! 1.0 s before the steering input starts), and a zero-phase low-pass (4th-order Butterworth
//! at 10 Hz, forward and backward) against sensor noise.
//!
//! Loggers add both: a torque sensor reads 0.05 N·m at rest, an angle sensor is zeroed half a
//! degree off, an accelerometer is mounted a little tilted. Without this step a loop read "at
//! 0 g" or "at 0°" is read at the wrong place, and a ramp's start is lost in the noise. When a
//! measurement is compared with a simulation, the simulated run passes through the same steps,
//! so a difference is the model's, never the method's.

use super::filter::Butterworth;
use super::refusal::{BlockResult, Refusal};
use crate::sim::trace::{interpolate_linear, median_step};
use crate::sim::{Trace, ch};

/// The straight-ahead stretch whose mean is each channel's offset [s].
pub const PRE_INPUT_S: f64 = 1.0;
/// Low-pass cut-off [Hz] and order of the zero-phase filter (docs/metrics.md §2.3).
pub const LOWPASS_HZ: f64 = 10.0;
pub const LOWPASS_ORDER: usize = 4;
/// The lowest sample rate docs/metrics.md §2.3 asks of a logger for RS/OC/FS [Hz]; slower runs are
/// still conditioned (the filter needs only 2.5× its cut-off) but carry a note.
pub const RECOMMENDED_RATE_HZ: f64 = 100.0;
/// The slowest sample rate the low-pass accepts, in multiples of its cut-off (Nyquist is 2×; at
/// 2.5× the digital filter is still a Butterworth and not a pole at Nyquist).
const MIN_RATE_PER_CUTOFF: f64 = 2.5;
/// Time steps that differ from the median by more than this fraction make the grid
/// non-uniform, and the run is resampled onto the median step.
const GRID_TOLERANCE: f64 = 1e-3;
/// The input has started once the low-passed SWA leaves its initial level by this [deg]...
const INPUT_DETECT_DEG: f64 = 0.5;
/// ...and it started at the last sample before that within this of the level [deg].
const INPUT_START_DEG: f64 = 0.05;
/// The initial level of the SWA: its median over this first stretch [s].
const LEVEL_S: f64 = 0.5;

/// Channels that read zero driving straight ahead at steady speed, so a mean at rest is an
/// offset. Speed and time are not among them.
pub const ZEROED: [&str; 9] = [
    ch::SWA_DEG,
    ch::SWT_NM,
    ch::AY_G,
    ch::YAW_RATE_DPS,
    ch::ROLL_DEG,
    ch::SIDESLIP_DEG,
    ch::RACK_POS_MM,
    ch::RACK_FORCE_N,
    ch::ROAD_WHEEL_ANGLE_DEG,
];

/// What conditioning did to a run, for the report.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Conditioning {
    /// The uniform step the run was resampled onto, when its own grid was not uniform [s].
    pub resampled_step_s: Option<f64>,
    /// When the steering input starts [s], if a straight-ahead second precedes it.
    pub input_start_s: Option<f64>,
    /// The offsets removed, per channel, in its own unit.
    pub offsets: Vec<(String, f64)>,
    pub lowpass_hz: f64,
    /// What the user should know: no offsets removed and why, a slow logger.
    pub notes: Vec<String>,
}

/// Conditions `trace` (docs/metrics.md §2.3); see the module doc. Refuses a run without `t_s` and
/// `swa_deg`, with a non-finite sample, or too slow for the filter.
pub fn condition(trace: &Trace) -> BlockResult<(Trace, Conditioning)> {
    let Some(t) = trace.get(ch::T_S) else {
        return Err(Refusal::new("conditioning needs `t_s`"));
    };
    if trace.get(ch::SWA_DEG).is_none() {
        return Err(Refusal::new("conditioning needs `swa_deg`"));
    }
    for c in trace.channels() {
        super::refusal::require_finite(&c.name, &c.data)?;
    }
    if t.len() < 3 {
        return Err(Refusal::new(format!(
            "conditioning needs at least 3 samples, found {}",
            t.len()
        )));
    }
    let mut notes = Vec::new();
    let step_s = median_step(t);
    // Every sample is finite (checked above), so `<=` is the whole of "not increasing".
    if step_s <= 0.0 {
        return Err(Refusal::new("`t_s` does not increase"));
    }
    let uniform = t
        .windows(2)
        .all(|w| ((w[1] - w[0]) - step_s).abs() <= GRID_TOLERANCE * step_s);
    let mut columns: Vec<(String, Vec<f64>)> = if uniform {
        trace
            .channels()
            .iter()
            .map(|c| (c.name.clone(), c.data.clone()))
            .collect()
    } else {
        resample(trace, t, step_s)?
    };
    let rate_hz = 1.0 / step_s;
    if rate_hz < MIN_RATE_PER_CUTOFF * LOWPASS_HZ * (1.0 - GRID_TOLERANCE) {
        return Err(Refusal::new(format!(
            "sampled at {rate_hz:.1} Hz: the {LOWPASS_HZ} Hz low-pass of METRICS.md 2.3 needs at \
             least {} Hz ({RECOMMENDED_RATE_HZ} Hz asked)",
            MIN_RATE_PER_CUTOFF * LOWPASS_HZ
        )));
    }
    if rate_hz < RECOMMENDED_RATE_HZ * (1.0 - GRID_TOLERANCE) {
        notes.push(format!(
            "sampled at {rate_hz:.1} Hz, below the {RECOMMENDED_RATE_HZ} Hz METRICS.md 2.3 asks for"
        ));
    }
    let filter = Butterworth::lowpass(LOWPASS_ORDER, LOWPASS_HZ, rate_hz)
        .map_err(|r| r.context("the conditioning low-pass"))?;

    let column = |cols: &[(String, Vec<f64>)], name: &str| -> Option<usize> {
        cols.iter().position(|(n, _)| n == name)
    };
    let (Some(i_t), Some(i_swa)) = (column(&columns, ch::T_S), column(&columns, ch::SWA_DEG))
    else {
        return Err(Refusal::new("conditioning lost `t_s` or `swa_deg`"));
    };
    // Each end of the record is anchored on its mean over one filter time constant (1/fc).
    let anchor = (rate_hz / LOWPASS_HZ).round() as usize;
    let swa_low = filter.filtfilt_anchored(&columns[i_swa].1, anchor)?;
    let t_grid = columns[i_t].1.clone();
    let mut offsets = Vec::new();
    let input_start_s = match input_start(&t_grid, &swa_low) {
        Ok(start) => {
            let t_start = t_grid[start];
            let from = t_grid.partition_point(|&ti| ti < t_start - PRE_INPUT_S);
            if t_start - t_grid[0] + 0.5 * step_s < PRE_INPUT_S || start <= from {
                notes.push(format!(
                    "no offsets removed: the steering input starts at {:.3} s, fewer than \
                     {PRE_INPUT_S} s after the record does",
                    t_start - t_grid[0]
                ));
                None
            } else {
                for name in ZEROED {
                    if let Some(i) = column(&columns, name) {
                        let data = &mut columns[i].1;
                        let offset = data[from..start].iter().sum::<f64>() / (start - from) as f64;
                        data.iter_mut().for_each(|v| *v -= offset);
                        offsets.push((name.to_owned(), offset));
                    }
                }
                Some(t_start)
            }
        }
        Err(why) => {
            notes.push(format!("no offsets removed: {why}"));
            None
        }
    };
    for (name, data) in &mut columns {
        if name != ch::T_S {
            *data = filter
                .filtfilt_anchored(data, anchor)
                .map_err(|r| r.context(&format!("low-pass of `{name}`")))?;
        }
    }
    Ok((
        Trace::from_columns(columns),
        Conditioning {
            resampled_step_s: (!uniform).then_some(step_s),
            input_start_s,
            offsets,
            lowpass_hz: LOWPASS_HZ,
            notes,
        },
    ))
}

/// The index where the steering input starts: the low-passed SWA leaves its initial level (the
/// median of the first [`LEVEL_S`]) by [`INPUT_DETECT_DEG`]; the start is the last sample
/// before that within [`INPUT_START_DEG`] of the level.
fn input_start(t: &[f64], swa_low: &[f64]) -> Result<usize, String> {
    let n_level = t.partition_point(|&ti| ti < t[0] + LEVEL_S).max(1);
    let mut first: Vec<f64> = swa_low[..n_level].to_vec();
    first.sort_by(f64::total_cmp);
    let level = first[first.len() / 2];
    let detect = swa_low
        .iter()
        .position(|v| (v - level).abs() > INPUT_DETECT_DEG)
        .ok_or_else(|| {
            format!(
                "the steering-wheel angle never leaves its initial level by {INPUT_DETECT_DEG}°"
            )
        })?;
    Ok(swa_low[..detect]
        .iter()
        .rposition(|v| (v - level).abs() <= INPUT_START_DEG)
        .unwrap_or(0))
}

/// Every channel linearly interpolated onto a uniform grid of `step_s` over the run's span.
fn resample(trace: &Trace, t: &[f64], step_s: f64) -> BlockResult<Vec<(String, Vec<f64>)>> {
    if t.windows(2).any(|w| w[1] <= w[0]) {
        return Err(Refusal::new("`t_s` must increase strictly"));
    }
    // A record whose median step is far below its mean step would ask for many more points
    // than it has samples; that is refused before anything is allocated (and before the
    // count, which may be astronomic, is converted to an integer).
    let n_f = ((t[t.len() - 1] - t[0]) / step_s + 1e-9).floor() + 1.0;
    let n = n_f as usize;
    // Finite inputs: an overflow gives +inf, which this comparison refuses too.
    if n_f > 4.0 * t.len() as f64 {
        return Err(Refusal::new(format!(
            "`t_s` is too irregular to resample: the median step {step_s} s would give {n_f:.0} \
             samples for a record of {}",
            t.len()
        )));
    }
    let grid: Vec<f64> = (0..n).map(|k| t[0] + k as f64 * step_s).collect();
    Ok(trace
        .channels()
        .iter()
        .map(|c| {
            let data = if c.name == ch::T_S {
                grid.clone()
            } else {
                interpolate_linear(t, &c.data, &grid)
            };
            (c.name.clone(), data)
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 3 s straight ahead, then a 13.5 °/s ramp to 40°, at 1 kHz; SWT follows the angle.
    fn ramp(offset_swa: f64, offset_swt: f64, noise: f64) -> Trace {
        let n = 6000;
        let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
        // A small LCG: uniform noise of ±noise, the same on every run.
        let mut rand = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2.0 * noise
        };
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
        let swa: Vec<f64> = t
            .iter()
            .map(|&t| (13.5 * (t - 3.0)).clamp(0.0, 40.0))
            .collect();
        let swt: Vec<f64> = swa.iter().map(|a| 0.05 * a).collect();
        Trace::from_columns(vec![
            (ch::T_S.into(), t),
            (
                ch::SWA_DEG.into(),
                swa.iter().map(|a| a + offset_swa + rand()).collect(),
            ),
            (
                ch::SWT_NM.into(),
                swt.iter().map(|v| v + offset_swt + rand() * 0.1).collect(),
            ),
            (ch::SPEED_KPH.into(), vec![100.0; n]),
        ])
    }

    #[test]
    fn offsets_are_the_means_of_the_second_before_the_input() {
        let (out, c) = condition(&ramp(0.3, 0.05, 0.0)).unwrap();
        let start = c.input_start_s.unwrap();
        assert!(
            (start - 3.0).abs() < 0.01,
            "input start {start} s, expected 3 s"
        );
        let get = |name: &str| c.offsets.iter().find(|(n, _)| n == name).unwrap().1;
        assert!((get(ch::SWA_DEG) - 0.3).abs() < 1e-9);
        assert!((get(ch::SWT_NM) - 0.05).abs() < 1e-9);
        // Speed is not an offset channel.
        assert!(c.offsets.iter().all(|(n, _)| n != ch::SPEED_KPH));
        assert!((out.get(ch::SPEED_KPH).unwrap()[10] - 100.0).abs() < 1e-9);
        // At rest the conditioned angle is zero; on the ramp (far from its corners) the
        // zero-phase filter leaves a straight line as it is.
        let swa = out.get(ch::SWA_DEG).unwrap();
        assert!(swa[1000].abs() < 1e-9);
        let expected = 13.5 * (4.0 - 3.0);
        assert!((swa[4000] - expected).abs() < 1e-6, "{}", swa[4000]);
    }

    #[test]
    fn the_low_pass_takes_the_noise_down() {
        let noisy = ramp(0.0, 0.0, 0.1);
        let (out, _) = condition(&noisy).unwrap();
        let rms = |x: &[f64]| (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt();
        let raw = rms(&noisy.get(ch::SWA_DEG).unwrap()[100..2900]);
        let conditioned = rms(&out.get(ch::SWA_DEG).unwrap()[100..2900]);
        // Uniform noise of ±0.1 has an RMS of 0.1/√3 = 0.0577. White noise at 1 kHz spreads
        // over 500 Hz; a 10 Hz low-pass keeps about √(10/500) ≈ 0.14 of its RMS.
        assert!((raw - 0.1 / 3f64.sqrt()).abs() < 0.003, "raw RMS {raw}");
        assert!(conditioned < raw / 5.0, "conditioned RMS {conditioned}");
    }

    #[test]
    fn a_run_without_a_straight_second_keeps_its_offsets_and_says_so() {
        let full = ramp(0.3, 0.05, 0.0);
        let cut: Vec<(String, Vec<f64>)> = full
            .channels()
            .iter()
            .map(|c| (c.name.clone(), c.data[2500..].to_vec()))
            .collect();
        let (_, c) = condition(&Trace::from_columns(cut)).unwrap();
        assert!(c.offsets.is_empty());
        assert_eq!(c.input_start_s, None);
        assert!(
            c.notes.iter().any(|n| n.contains("no offsets removed")),
            "{:?}",
            c.notes
        );
    }

    #[test]
    fn an_irregular_grid_is_resampled_onto_its_median_step() {
        let full = ramp(0.0, 0.0, 0.0);
        // Drop every tenth sample: the steps are 1 ms and 2 ms, the median 1 ms.
        let keep: Vec<usize> = (0..full.len()).filter(|i| i % 10 != 5).collect();
        let cols: Vec<(String, Vec<f64>)> = full
            .channels()
            .iter()
            .map(|c| (c.name.clone(), keep.iter().map(|&i| c.data[i]).collect()))
            .collect();
        let (out, c) = condition(&Trace::from_columns(cols)).unwrap();
        assert!(c.resampled_step_s.is_some_and(|s| (s - 1e-3).abs() < 1e-12));
        assert_eq!(out.len(), full.len());
        let swa = out.get(ch::SWA_DEG).unwrap();
        assert!((swa[4005] - 13.5 * 1.005).abs() < 1e-6, "{}", swa[4005]);
    }

    #[test]
    fn too_slow_a_logger_is_refused_and_a_slow_one_noted() {
        let full = ramp(0.0, 0.0, 0.0);
        let every = |k: usize| -> Trace {
            Trace::from_columns(
                full.channels()
                    .iter()
                    .map(|c| (c.name.clone(), c.data.iter().step_by(k).copied().collect()))
                    .collect(),
            )
        };
        // 20 Hz: the 10 Hz filter would sit at Nyquist.
        let err = condition(&every(50)).unwrap_err();
        assert!(err.reason.contains("needs at least 25 Hz"), "{err}");
        // 50 Hz: conditioned, with a note.
        let (_, c) = condition(&every(20)).unwrap();
        assert!(
            c.notes.iter().any(|n| n.contains("50.0 Hz")),
            "{:?}",
            c.notes
        );
    }
}
