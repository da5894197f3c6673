//! Catalogue-level known answers: for each of the 32 metrics a synthetic trace with an analytic
//! answer goes through the catalogue function that `evaluate` and `measure` call
//! (`weave_metrics`, `ramp_metrics`, `reference_angle_metric`, `sweep_metrics`, `swd_metrics`,
//! `gain_linearity`), so the wiring of channels, levels, signs and units is checked, not only
//! the blocks. Each answer is derived by hand in the comment above its assertion.
//!
//! One test binary; a module per manoeuvre (its synthetic trace and its answers), and here
//! the trace builders and result readers they share.

mod ramp;
mod swd;
mod sweep;
mod weave;

#[path = "../common/chirp.rs"]
mod chirp;

use epas_tuner::evaluation::MetricValue;
use epas_tuner::metrics::BlockResult;
use epas_tuner::metrics::catalogue::Extracted;
use epas_tuner::sim::Trace;

const G: f64 = 9.80665;

fn times(dt_s: f64, duration_s: f64) -> Vec<f64> {
    (0..=(duration_s / dt_s).round() as usize)
        .map(|i| i as f64 * dt_s)
        .collect()
}

fn trace(columns: Vec<(&str, Vec<f64>)>) -> Trace {
    Trace::from_columns(
        columns
            .into_iter()
            .map(|(n, v)| (n.to_string(), v))
            .collect(),
    )
}

fn get(list: &[Extracted], id: &str) -> BlockResult<MetricValue> {
    list.iter()
        .find(|(i, _)| *i == id)
        .map(|(_, r)| r.clone())
        .unwrap_or_else(|| panic!("{id} was not extracted"))
}

fn value(list: &[Extracted], id: &str) -> f64 {
    match get(list, id) {
        Ok(v) => v.value,
        Err(e) => panic!("{id} refused: {}", e.reason),
    }
}

fn detail(list: &[Extracted], id: &str, name: &str) -> f64 {
    let v = get(list, id).unwrap_or_else(|e| panic!("{id} refused: {}", e.reason));
    v.details
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, x)| *x)
        .unwrap_or_else(|| panic!("{id} has no detail {name}: {:?}", v.details))
}

fn refusal(list: &[Extracted], id: &str) -> String {
    match get(list, id) {
        Ok(v) => panic!("{id} should be refused, got {v:?}"),
        Err(e) => e.reason,
    }
}

#[track_caller]
fn assert_rel(actual: f64, expected: f64, tol: f64, what: &str) {
    let err = ((actual - expected) / expected).abs();
    assert!(
        err <= tol,
        "{what}: {actual} vs the analytic {expected} (relative error {err:.2e} > {tol:.0e})"
    );
}
