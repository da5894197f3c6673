//! Validation of the `options` section: the plant step and the record interval, both tied to
//! the ECU's 1 ms tick.

use super::super::limits;
use super::super::params::ModelOptions;
use super::checker::{Checker, at};

/// The model options: step and record interval.
pub(super) fn check_options(c: &mut Checker, o: &ModelOptions) {
    let p = "options";
    // At most 100 plant steps per 1 ms ECU tick: a 1e-9 s step would be a million per tick and
    // a run of days.
    let step_ok = c.range(
        &at(p, "step_s"),
        o.step_s,
        limits::MIN_STEP_S,
        false,
        0.001,
        "s",
    );
    if step_ok {
        // The ECU runs at 1 kHz on the plant's clock.
        let ratio = 0.001 / o.step_s;
        c.require(
            ratio >= 1.0 - 1e-9 && (ratio - ratio.round()).abs() <= 1e-9,
            &at(p, "step_s"),
            "a step that divides 1 ms (0.001 / step_s an integer)",
            o.step_s,
        );
    }
    if c.positive(&at(p, "record_interval_s"), o.record_interval_s) {
        c.require(
            o.record_interval_s >= 0.001 - 1e-12,
            &at(p, "record_interval_s"),
            "at least 0.001 s",
            o.record_interval_s,
        );
        if step_ok {
            let ratio = o.record_interval_s / o.step_s;
            c.require(
                (ratio - ratio.round()).abs() <= 1e-9 * ratio.max(1.0),
                &at(p, "record_interval_s"),
                format!("a multiple of step_s ({})", o.step_s),
                o.record_interval_s,
            );
        }
    }
}
