//! Validation of a `targets.<id>` entry: its bounds and weight.

use super::super::params::Target;
use super::checker::Checker;

/// A target: at least one bound (an open one is −∞/+∞), min < max, and both bounds when it is
/// weighted, because eq. 4 measures the distance from the middle of the range.
pub(super) fn check_target(c: &mut Checker, p: &str, t: &Target) {
    let (min_path, max_path) = (format!("{p}.min"), format!("{p}.max"));
    // JSON cannot write ±∞, so an infinity here is an open side; only the wrong one is an error.
    let min_ok = c.require(
        !t.min.is_nan() && t.min != f64::INFINITY,
        &min_path,
        "a finite number, or absent/null for no lower bound",
        t.min,
    );
    let max_ok = c.require(
        !t.max.is_nan() && t.max != f64::NEG_INFINITY,
        &max_path,
        "a finite number, or absent/null for no upper bound",
        t.max,
    );
    if min_ok && max_ok {
        match (t.lower(), t.upper()) {
            (None, None) => c.push(p, "at least one of min and max", "neither"),
            (Some(lo), Some(hi)) => {
                c.require(lo < hi, &max_path, format!("greater than min ({lo})"), hi);
            }
            (None, Some(_)) if t.weight > 0.0 => c.push(
                &min_path,
                "a lower bound: a target with weight > 0 needs both (eq. 4 uses the middle)",
                "none",
            ),
            (Some(_), None) if t.weight > 0.0 => c.push(
                &max_path,
                "an upper bound: a target with weight > 0 needs both (eq. 4 uses the middle)",
                "none",
            ),
            _ => {}
        }
    }
    c.non_negative(&format!("{p}.weight"), t.weight);
}
