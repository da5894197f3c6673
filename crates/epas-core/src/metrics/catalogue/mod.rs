//! The 32-metric catalogue (docs/metrics.md §5): stable ids, names and units, and the extraction of
//! each metric from the traces of its manoeuvre, built on the blocks A1–A8. Extraction is per
//! manoeuvre type, so `measure` runs the same code on a measured CSV.
//!
//! | job | module |
//! |---|---|
//! | the table of the 32 metrics (id, name, unit, source case) | [`table`] |
//! | on-centre weave: T1–T8, R1–R7 and its window | [`weave`] |
//! | ramp steer: T9–T11, S1–S3, E1 | [`ramp`] |
//! | frequency sweep: T12, R8–R11, S4, S5 | [`sweep`] |
//! | sine with dwell: E2–E4 | [`swd`] |
//!
//! This module keeps what the families share: the [`Extracted`] row, a trace's channel and the
//! A8 speed-band check. Every item stays reachable as `catalogue::<name>`.

mod ramp;
mod swd;
mod sweep;
mod table;
mod weave;

pub use ramp::{DEADBAND_THRESHOLDS_NM, ramp_metrics, reference_angle_metric};
pub use swd::{SWD_START_SPEED_KPH, SWD_START_SPEED_TOLERANCE_KPH, SwdRun, swd_metrics};
pub use sweep::{SWEEP_MAX_AY_G, SweepEstimator, T12_FREQ_HZ, sweep_metrics};
pub use table::{CATALOGUE, MetricDef, definition};
pub use weave::{
    OC_MAX_AY_G, WEAVE_DISCARD_CYCLES, WEAVE_DISCARD_MIN_S, WEAVE_MIN_CYCLES, WeaveWindow,
    gain_linearity, weave_cycle_window, weave_discard_cycles, weave_metrics, weave_window,
};

use super::refusal::{BlockResult, Refusal};
use super::report::MetricValue;
use crate::sim::Trace;

/// One extracted metric: its id and a value (possibly censored, with details) or a refusal.
pub type Extracted = (&'static str, BlockResult<MetricValue>);

/// A metric whose value is a plain number.
fn plain(id: &'static str, r: BlockResult<f64>) -> Extracted {
    (id, r.map(MetricValue::from))
}

/// Speed band of the ramp and sweep analysis windows (A8): V_target ± 1 km/h.
pub const SPEED_TOLERANCE_KPH: f64 = 1.0;

/// A8: refuses when a sample of `speed_kph` leaves `target ± tolerance` (names the worst one).
fn require_speed_band(
    speed_kph: &[f64],
    target_kph: f64,
    tolerance_kph: f64,
    window: &str,
) -> BlockResult<()> {
    let worst = speed_kph
        .iter()
        .copied()
        .max_by(|a, b| (a - target_kph).abs().total_cmp(&(b - target_kph).abs()));
    match worst {
        Some(v) if (v - target_kph).abs() > tolerance_kph => Err(Refusal::new(format!(
            "speed {v:.2} km/h leaves {target_kph} ± {tolerance_kph} km/h in {window}"
        ))),
        _ => Ok(()),
    }
}

/// The mean of `values[range]`, for the speed held before a manoeuvre starts.
fn mean_over(values: &[f64], range: std::ops::Range<usize>) -> f64 {
    let part = values.get(range).unwrap_or(&[]);
    part.iter().sum::<f64>() / part.len().max(1) as f64
}

/// A channel of `trace`, or a refusal naming it.
pub(crate) fn channel<'a>(trace: &'a Trace, name: &str) -> BlockResult<&'a [f64]> {
    trace
        .get(name)
        .ok_or_else(|| Refusal::new(format!("the trace has no `{name}` channel")))
}
