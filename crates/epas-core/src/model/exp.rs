//! Inlinable exp, eˣ − 1 and tanh for the per-step model (the slip lag's and the rack
//! friction's decays, the power-law boost, the friction compensation: six to eight calls a
//! step): glibc's exp was 7 % of a step and its tanh with expm1 4 %, most of it the calls and
//! their dispatch.
//!
//! Method: x = (64·m + j)·ln 2/64 + r with |r| ≤ ln 2/128, so eˣ = 2ᵐ · 2^(j/64) · eʳ.
//! - ln 2/64 is in two parts, the first of 32 bits, so k·L1 is exact and x − k·L1 cancels
//!   without error.
//! - 2^(j/64) comes from a table in two parts (`exp_table.rs`, generated from exact integer
//!   roots by `tools/exp_table.py`).
//! - eʳ − 1 is its Taylor series to r⁶ (truncation below 3e-20), evaluated as three short
//!   products side by side (Estrin) rather than one Horner chain, so the terms do not wait on
//!   one another.
//! - The scale 2ᵐ comes from its bits.
//!
//! Within two ulps of std over the range the model uses and beyond (the tests sweep
//! |x| ≤ 700); outside |x| < 700, and for NaN, std answers, exactly.
//!
//! Pure f64 arithmetic, no fused multiply-add and no platform intrinsics, so a result is the
//! same on any machine and thread count.

use super::exp_table::EXP2_SIXTY_FOURTHS;
use super::lanes::Real;

/// 64/ln 2.
const SIXTY_FOUR_OVER_LN2: f64 = 92.332_482_616_893_66;
/// ln 2/64 in two parts: L1 has 32 significant bits, so k·L1 is exact for |k| < 2²¹.
const L1: f64 = 0.693_147_180_601_954_5 / 64.0;
const L2: f64 = -4.200_915_072_681_084_6e-11 / 64.0;
/// Adding and removing 1.5·2⁵² rounds to the nearest integer in plain f64 arithmetic.
const TO_INT: f64 = 1.5 / f64::EPSILON;

/// eʳ − 1 on |r| ≤ ln 2/128: Σ rⁿ/n!, n = 1..6, as r + r²·(1/2 + r/6) + r⁴·(1/24 + r/120 +
/// r²/720).
/// Written once for f64 and the pairs of [`Real`], constants on the right (IEEE addition and
/// multiplication commute exactly, so each lane is the f64 result bit for bit).
#[inline]
fn expm1_poly<T: Real>(r: T) -> T {
    let z = r * r;
    let low = r * 1.666_666_666_666_666_6e-1 + 0.5;
    let high =
        (r * 8.333_333_333_333_333e-3 + 4.166_666_666_666_666_4e-2) + z * 1.388_888_888_888_889e-3;
    r + (z * low + (z * z) * high)
}

/// x = k·ln 2/64 + r with k the nearest integer to x·64/ln 2 (as an integer-valued number) and
/// |r| ≲ ln 2/128, for |x| < 700 (|k| < 2¹⁷, so k·L1 is exact and x − k·L1 cancels without
/// error). Generic, so a pair of lanes reduces with the same operations.
#[inline]
fn reduce<T: Real>(x: T) -> (T, T) {
    let k = (x * SIXTY_FOUR_OVER_LN2 + TO_INT) - TO_INT;
    (k, (x - k * L1) - k * L2)
}

/// 2ᵐ for |m| ≤ 1010, from its exponent bits (the normal range).
#[inline]
fn pow2(m: i64) -> f64 {
    f64::from_bits(((m + 1023) as u64) << 52)
}

/// The table row 2^(j/64) (hi, lo) and the scale 2ᵐ of k = 64·m + j: j = k mod 64 in 0..64,
/// m = ⌊k/64⌋ (an arithmetic shift rounds toward −∞).
#[inline]
fn table_and_scale(k: i64) -> (f64, f64, f64) {
    let (hi, lo) = EXP2_SIXTY_FOURTHS[(k & 63) as usize];
    (hi, lo, pow2(k >> 6))
}

/// eˣ for |x| < 700, each lane: the reduction and the polynomial in the lanes, the table row
/// and the scale looked up per lane.
#[inline]
fn exp_in_range<T: Real>(x: T) -> T {
    let (k, r) = reduce(x);
    let (hi, lo, scale, _) = k.gather4(|k| {
        let (hi, lo, scale) = table_and_scale(k as i64);
        (hi, lo, scale, 0.0)
    });
    (hi + (hi * expm1_poly(r) + lo)) * scale
}

/// eˣ, within two ulps of std; exp(0) = 1 exactly.
#[inline]
pub fn exp(x: f64) -> f64 {
    // NaN fails this test too, and goes to std.
    let in_range = x.abs() < 700.0;
    if !in_range {
        return x.exp();
    }
    exp_in_range(x)
}

/// [`exp`] of each lane, bit for bit (the same [`exp_in_range`]). A lane outside |x| < 700 (or
/// NaN) sends the pair through [`exp`] lane by lane.
#[inline]
pub fn exp_lanes<T: Real>(x: T) -> T {
    if !T::all(x.abs().lt(T::splat(700.0))) {
        return x.map(exp);
    }
    exp_in_range(x)
}

/// eˣ − 1 for |x| < 700 without the cancellation of exp(x) − 1 near 0:
/// 2ᵐ·2^(j/64)·eʳ − 1 = (2ᵐ·hi − 1) + 2ᵐ·(hi·(eʳ − 1) + lo). The first part is exact where it
/// is small (Sterbenz), and for k = 0 it is 0, leaving eʳ − 1 itself.
#[inline]
fn expm1_reduced(x: f64) -> f64 {
    let (k, r) = reduce(x);
    let (hi, lo, scale) = table_and_scale(k as i64);
    (scale * hi - 1.0) + scale * (hi * expm1_poly(r) + lo)
}

/// tanh x, within three ulps of std, as glibc forms it from eˣ − 1: below |x| = 1,
/// −t/(t + 2) with t = e^(−2|x|) − 1; from 1 on, 1 − 2/(t + 2) with t = e^(2|x|) − 1. The
/// ECU's friction compensation and the column friction call it every step; std's tanh with its
/// expm1 was 4 % of a step. Beyond |x| = 22 it is ±1 (the next double below 1 is 1 − 1.1e-16,
/// tanh 22 = 1 − 1.6e-19); below 2⁻²⁸ it is x (the cubic term is under 1e-17 of it); NaN
/// stays NaN.
#[inline]
pub fn tanh(x: f64) -> f64 {
    let a = x.abs();
    if a.is_nan() {
        return x;
    }
    if a >= 22.0 {
        return 1.0_f64.copysign(x);
    }
    if a < TANH_LINEAR_BELOW {
        return x;
    }
    let z = if a < 1.0 {
        let t = expm1_reduced(-2.0 * a);
        -t / (t + 2.0)
    } else {
        1.0 - 2.0 / (expm1_reduced(2.0 * a) + 2.0)
    };
    z.copysign(x)
}

/// 2⁻²⁸: below it tanh x rounds to x.
const TANH_LINEAR_BELOW: f64 = 3.725_290_298_461_914e-9;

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

    /// `exp_lanes` against `exp`, to the bit, for both pair types: the slip lag's decays, the
    /// whole reduced range, its edges at ±700 and beyond (one lane in range beside one out),
    /// ±0, ±∞ and NaN.
    #[test]
    fn exp_lanes_equal_exp_bit_for_bit() {
        use crate::model::lanes::{F2, ScalarPair, tests::assert_lanes_match};
        let mut state = 0x5851_f42d_4c95_7f2d_u64;
        let mut xs: Vec<f64> = vec![
            0.0,
            -0.0,
            699.999,
            -699.999,
            700.0,
            -700.0,
            745.2,
            -800.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        xs.extend((0..40_000).map(|i| {
            let u = uniform(&mut state);
            if i % 2 == 0 {
                -40.0 * u
            } else {
                1400.0 * u - 700.0
            }
        }));
        assert_lanes_match::<F2>(exp_lanes, exp, "exp", &xs);
        assert_lanes_match::<ScalarPair>(exp_lanes, exp, "exp", &xs);
    }

    /// A xorshift in [0, 1): the sweeps are the same on every run.
    fn uniform(state: &mut u64) -> f64 {
        *state ^= *state >> 12;
        *state ^= *state << 25;
        *state ^= *state >> 27;
        (state.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn expm1_matches_std_within_two_ulps_without_cancellation() {
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        // tanh's arguments (|2x| ≤ 44), then magnitudes from 1e-300 to 44 of both signs,
        // where exp(x) − 1 would lose every digit near 0.
        for _ in 0..2_000_000 {
            let x = -44.0 + 88.0 * uniform(&mut state);
            let u = ulps(expm1_reduced(x), x.exp_m1());
            assert!(u <= 2.0, "expm1({x:e}): {u} ulps");
        }
        for i in 0..2_000_000 {
            let m = (1e-300_f64.ln() + uniform(&mut state) * (44e300_f64).ln()).exp();
            let x = if i % 2 == 0 { -m } else { m };
            let u = ulps(expm1_reduced(x), x.exp_m1());
            assert!(u <= 2.0, "expm1({x:e}): {u} ulps");
        }
        assert_eq!(expm1_reduced(0.0), 0.0);
    }

    #[test]
    fn tanh_matches_std_within_three_ulps() {
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut worst: f64 = 0.0;
        // Around the switch at |x| = 1, then up to saturation, then magnitudes from 1e-12 (a
        // rate of 1e-13 rad/s over the 0.1 rad/s scale) to 30 of both signs.
        for (lo, hi, points) in [(0.9, 1.1, 500_000), (-25.0, 25.0, 1_500_000)] {
            for _ in 0..points {
                let x = lo + (hi - lo) * uniform(&mut state);
                let u = ulps(tanh(x), x.tanh());
                worst = worst.max(u);
                assert!(u <= 3.0, "tanh({x:e}): {u} ulps");
            }
        }
        for i in 0..2_000_000 {
            let m = (1e-12_f64.ln() + uniform(&mut state) * (30e12_f64).ln()).exp();
            let x = if i % 2 == 0 { -m } else { m };
            assert!(ulps(tanh(x), x.tanh()) <= 3.0, "tanh({x:e})");
        }
        assert!(worst > 0.0, "the sweep compared something");
    }

    #[test]
    fn tanh_edges() {
        for x in [
            0.0,
            -0.0,
            TANH_LINEAR_BELOW,
            -TANH_LINEAR_BELOW,
            f64::from_bits(TANH_LINEAR_BELOW.to_bits() - 1),
            22.0,
            -22.0,
            f64::from_bits(22.0_f64.to_bits() - 1),
            1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE,
        ] {
            assert_eq!(tanh(x).to_bits(), x.tanh().to_bits(), "{x:e}");
        }
        for x in [1.0, -1.0, f64::from_bits(1.0_f64.to_bits() - 1)] {
            assert!(ulps(tanh(x), x.tanh()) <= 3.0, "{x:e}");
        }
        assert!(tanh(f64::NAN).is_nan());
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
