//! An inlinable exp for the per-step model (the slip lag's and the rack friction's decays, six
//! calls a step): glibc's exp was 7 % of a step, most of it the call and its dispatch.
//!
//! Method: x = k·ln 2 + r with ln 2 in two parts (the first of 32 bits, so k·L1 is exact and
//! x − k·L1 cancels without error), |r| ≤ ln 2 / 2; the Taylor series of eʳ to r¹³ (truncation
//! below 6e-17 of the value), evaluated in powers of r² so its two halves run side by side;
//! then the scale 2ᵏ from its bits. Within two ulps of std over the range the model uses and
//! beyond (the tests sweep |x| ≤ 700); outside |x| < 700, and for NaN, std answers, exactly.
//!
//! Pure f64 arithmetic, no fused multiply-add and no platform intrinsics, so a result is the
//! same on any machine and thread count.

/// ln 2 in two parts: L1 has 32 significant bits, so k·L1 is exact for |k| < 2²¹.
const L1: f64 = 0.693_147_180_601_954_5;
const L2: f64 = -4.200_915_072_681_084_6e-11;
/// Adding and removing 1.5·2⁵² rounds to the nearest integer in plain f64 arithmetic.
const TO_INT: f64 = 1.5 / f64::EPSILON;

/// eʳ on |r| ≤ ln 2 / 2: Σ rⁿ/n!, n = 0..13.
#[inline]
fn exp_poly(r: f64) -> f64 {
    let z = r * r;
    // Odd and even terms side by side: e^r = E(z) + r·O(z).
    let even = 1.0
        + z * (0.5
            + z * (4.166_666_666_666_666_4e-2
                + z * (1.388_888_888_888_889e-3
                    + z * (2.480_158_730_158_73e-5
                        + z * (2.755_731_922_398_589e-7 + z * 2.087_675_698_786_81e-9)))));
    let odd = 1.0
        + z * (1.666_666_666_666_666_6e-1
            + z * (8.333_333_333_333_333e-3
                + z * (1.984_126_984_126_984e-4
                    + z * (2.755_731_922_398_589_3e-6
                        + z * (2.505_210_838_544_172e-8 + z * 1.605_904_383_682_161_3e-10)))));
    even + r * odd
}

/// eˣ, within two ulps of std; exp(0) = 1 exactly.
#[inline]
pub fn exp(x: f64) -> f64 {
    // NaN fails this test too, and goes to std.
    let in_range = x.abs() < 700.0;
    if !in_range {
        return x.exp();
    }
    let k = (x * std::f64::consts::LOG2_E + TO_INT) - TO_INT;
    let r = (x - k * L1) - k * L2;
    // 2ᵏ from its exponent bits: |k| ≤ 1010 stays in the normal range.
    let scale = f64::from_bits(((k as i64 + 1023) as u64) << 52);
    exp_poly(r) * scale
}

#[cfg(test)]
mod tests {
    use super::*;

    /// |a − b| in units of b's ulp.
    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        (a - b).abs() / (b.abs() * f64::EPSILON)
    }

    #[test]
    fn exp_matches_std_within_two_ulps() {
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = || {
            state ^= state >> 12;
            state ^= state << 25;
            state ^= state >> 27;
            (state.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut worst: f64 = 0.0;
        // The decays: −|v|·h/σ from −1e-9 to −40; then the whole range.
        for (lo, hi, points) in [(-40.0, 0.0, 2_000_000), (-700.0, 700.0, 1_000_000)] {
            for _ in 0..points {
                let x = lo + (hi - lo) * next();
                let u = ulps(exp(x), x.exp());
                worst = worst.max(u);
                assert!(u <= 2.0, "exp({x:e}): {u} ulps");
            }
        }
        for i in 0..1_000_000 {
            let m = (1e-15_f64.ln() + next() * (1e15_f64).ln()).exp().min(1.0);
            let x = if i % 2 == 0 { -m } else { m };
            assert!(ulps(exp(x), x.exp()) <= 2.0, "exp({x:e})");
        }
        assert!(worst > 0.0, "the sweep compared something");
    }

    #[test]
    fn exp_edges_are_exact_or_std() {
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(-0.0), 1.0);
        for x in [700.0, -700.0, 709.7, -745.0, -1e5, 1e300] {
            assert_eq!(exp(x).to_bits(), x.exp().to_bits(), "{x:e}");
        }
        assert!(exp(f64::NAN).is_nan());
        assert_eq!(exp(f64::INFINITY), f64::INFINITY);
        assert_eq!(exp(f64::NEG_INFINITY), 0.0);
    }
}
