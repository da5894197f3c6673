//! Validation of `tyres.front` and `tyres.rear`: a `.tir` path, or Magic Formula
//! coefficients that the tyre model accepts.

use super::super::tyre::{CoefficientProblem, MfCoefficients, TyreSource, tir_name};
use super::checker::{Checker, at};

/// One axle's tyre source.
pub(super) fn check_tyre(c: &mut Checker, prefix: &str, source: &TyreSource) {
    match source {
        TyreSource::TirFile(path) => {
            if path.trim().is_empty() {
                c.push(
                    &at(prefix, "tir_file"),
                    "the path of a .tir file",
                    "an empty string",
                );
            }
        }
        TyreSource::Coefficients(mf) => check_mf(c, &at(prefix, "coefficients"), mf),
    }
}

/// Magic Formula coefficients: every one finite, the divisors positive, and then the
/// conditions the tyre model itself sets.
fn check_mf(c: &mut Checker, p: &str, mf: &MfCoefficients) {
    let before = c.problems.len();
    for key in MfCoefficients::KEYS {
        if let Some(v) = mf.get(key) {
            // Bounded fields get their range from the checks below, once.
            c.finite_unbounded(&at(p, key), v);
        }
    }
    c.positive(&at(p, "fnomin_n"), mf.fnomin);
    c.positive(&at(p, "unloaded_radius_m"), mf.unloaded_radius);
    c.positive(&at(p, "PCY1"), mf.pcy1);
    c.positive(&at(p, "PDY1"), mf.pdy1);
    // LFZO scales the nominal load, which divides in dfz.
    c.positive(&at(p, "LFZO"), mf.lfzo);
    c.positive(&at(p, "vxlow_mps"), mf.vxlow);
    c.positive(&at(p, "longvl_mps"), mf.longvl);
    for key in [
        "lateral_stiffness_n_per_m",
        "vertical_stiffness_n_per_m",
        "nompres_pa",
        "inflpres_pa",
    ] {
        if let Some(v) = mf.get(key) {
            c.non_negative(&at(p, key), v);
        }
    }
    // The tyre model's own conditions (the signs and factors its formulas divide by, the
    // relaxation inputs of the version), so that a preset that validates also builds a model:
    // a PKY1 > 0 used to pass here and fail only when a run started. Only when the checks above
    // found nothing, so that one field is not reported twice.
    if c.problems.len() == before
        && let Some(CoefficientProblem {
            key,
            value,
            why,
            not_finite: false,
        }) = mf.model_problem()
    {
        let field = MfCoefficients::KEYS
            .iter()
            .find(|k| tir_name(k) == key)
            .map_or(key, |k| *k);
        c.push(
            &at(p, field),
            format!("a value the tyre model accepts ({why})"),
            value.to_string(),
        );
    }
}
