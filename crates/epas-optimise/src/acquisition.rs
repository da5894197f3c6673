//! The normal-distribution helpers and the infill criteria: EI and the numerically robust log EI
//! (Ament et al. 2023), with the derivative the infill refinement needs.

// ---------------------------------------------------------------------------------------------
// Normal distribution and (log) expected improvement

pub(crate) const INV_SQRT_PI: f64 = 0.564_189_583_547_756_3;
pub(crate) const INV_SQRT_2PI: f64 = 0.398_942_280_401_432_7;

/// Scaled complementary error function `erfcx(x) = exp(x²) erfc(x)` for `x ≥ 0`:
/// a positive-term series for erf below 2 (no cancellation there), Laplace's continued fraction
/// above (converged to rounding from 2 on with 60 terms).
pub(crate) fn erfcx_nonneg(x: f64) -> f64 {
    if x < 2.0 {
        let x2 = x * x;
        let mut term = x;
        let mut sum = x;
        let mut n = 0.0;
        while term > 1e-17 * sum {
            n += 1.0;
            term *= 2.0 * x2 / (2.0 * n + 1.0);
            sum += term;
        }
        let erf = 2.0 * INV_SQRT_PI * (-x2).exp() * sum;
        (1.0 - erf) * x2.exp()
    } else {
        let terms = if x < 4.0 { 60 } else { 25 };
        let mut t = x;
        for k in (1..=terms).rev() {
            t = x + 0.5 * k as f64 / t;
        }
        INV_SQRT_PI / t
    }
}

/// Complementary error function, accurate in relative terms for large positive x.
pub fn erfc(x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    if x >= 0.0 {
        if x > 27.3 {
            return 0.0;
        }
        (-x * x).exp() * erfcx_nonneg(x)
    } else {
        2.0 - erfc(-x)
    }
}

/// Standard normal density.
pub fn norm_pdf(z: f64) -> f64 {
    INV_SQRT_2PI * (-0.5 * z * z).exp()
}

/// Standard normal distribution function.
pub fn norm_cdf(z: f64) -> f64 {
    0.5 * erfc(-z * std::f64::consts::FRAC_1_SQRT_2)
}

/// `h(z) e^{z²/2}` for `z ≤ −1`, where `h(z) = φ(z) + zΦ(z)`. Written via erfcx so nothing
/// underflows; beyond |z| = 25 the asymptotic series (2k−1)!!/z^{2k} replaces the cancelling
/// difference (8 terms: relative truncation error < 1e-15 there).
pub(crate) fn h_scaled_neg(z: f64) -> f64 {
    let a = -z;
    if a > 25.0 {
        let inv = 1.0 / (a * a);
        let mut s = 0.0;
        let mut term = 1.0;
        for k in 1..=9 {
            s += term;
            term *= -((2 * k + 1) as f64) * inv;
        }
        INV_SQRT_2PI * inv * s
    } else {
        INV_SQRT_2PI - 0.5 * a * erfcx_nonneg(a * std::f64::consts::FRAC_1_SQRT_2)
    }
}

/// `log h(z)` with `h(z) = φ(z) + zΦ(z)`: the standardised expected improvement, finite for
/// every finite z (Ament et al. 2023 "LogEI").
pub fn log_h(z: f64) -> f64 {
    if z.is_nan() {
        return f64::NAN;
    }
    if z > -1.0 {
        (norm_pdf(z) + z * norm_cdf(z)).ln()
    } else if z == f64::NEG_INFINITY {
        f64::NEG_INFINITY
    } else {
        -0.5 * z * z + h_scaled_neg(z).ln()
    }
}

/// `d log h / dz = Φ(z) / h(z)`, computed without underflow.
pub fn d_log_h(z: f64) -> f64 {
    if z > -1.0 {
        norm_cdf(z) / (norm_pdf(z) + z * norm_cdf(z))
    } else {
        let a = -z;
        // Φ(z) e^{z²/2} = ½ erfcx(a/√2)
        let phi_scaled = if a > 25.0 {
            // erfcx(u) ≈ 1/(u√π) (1 − 1/(2u²) + 3/(4u⁴) …); with u = a/√2 that is √(2/π)/a (1 − 1/a² + 3/a⁴ …)
            let inv = 1.0 / (a * a);
            INV_SQRT_2PI / a * (1.0 - inv + 3.0 * inv * inv - 15.0 * inv * inv * inv)
        } else {
            0.5 * erfcx_nonneg(a * std::f64::consts::FRAC_1_SQRT_2)
        };
        phi_scaled / h_scaled_neg(z)
    }
}

/// Expected improvement below `best` (minimisation) of N(mean, sd²). Underflows to 0 in the
/// tail: use [`log_expected_improvement`] for search.
pub fn expected_improvement(mean: f64, sd: f64, best: f64) -> f64 {
    if sd <= 0.0 || !sd.is_finite() {
        return (best - mean).max(0.0);
    }
    let z = (best - mean) / sd;
    sd * (norm_pdf(z) + z * norm_cdf(z))
}

/// `log EI = log sd + log h(z)`, `z = (best − mean)/sd`; −∞ when sd = 0.
pub fn log_expected_improvement(mean: f64, sd: f64, best: f64) -> f64 {
    if sd <= 0.0 || !sd.is_finite() {
        return f64::NEG_INFINITY;
    }
    sd.ln() + log_h((best - mean) / sd)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erfc_matches_reference_values() {
        // Reference values from the C library's erfc.
        let cases = [
            (0.5, 0.4795001221869535),
            (1.5, 0.033894853524689274),
            (2.5, 0.0004069520174449589),
            (5.0, 1.5374597944280351e-12),
            (-1.0, 1.842700792949715),
        ];
        for (x, r) in cases {
            assert!(
                (erfc(x) / r - 1.0).abs() < 1e-13,
                "erfc({x}) = {} vs {r}",
                erfc(x)
            );
        }
    }
}
