//! Inlinable sin, cos, sin_cos and atan for the per-step model (the Magic Formula's
//! sin(C·atan) and cos(C·atan), the wheel steer, the heading). The glibc calls they replace were
//! a sixth of a 1 ms step, most of it call overhead and dispatch, not arithmetic; [`atan`] has
//! its own method, in its doc. [`atan_lanes`], [`sin_lanes`] and [`cos_lanes`] are the same
//! functions for a pair of lanes (`lanes::Real`), each lane bit for bit the scalar's.
//!
//! Method: reduce by the nearest multiple n of π/2, with π/2 split in three parts (Cody and
//! Waite) so the reduced argument r = x − n·π/2 carries no cancellation error for |x| below
//! 2¹⁹·π/2; then the Taylor series of sin and cos on |r| ≤ π/4 to the terms r¹⁷ and r¹⁶, whose
//! truncation errors (below 1e-19 and 3e-18) are far under an ulp, evaluated in powers of r⁴
//! so the two halves of each polynomial run side by side. The low part of r enters to first
//! order. The results are within two ulps of std (the tests sweep the model's ranges, the
//! multiples of π/2, ±0, NaN and ∞). Beyond the reduction's range, and for NaN and ±∞, std
//! answers, exactly.
//!
//! Pure f64 arithmetic, no fused multiply-add and no platform intrinsics, so a result is the
//! same on any machine and thread count.

use std::f64::consts::FRAC_PI_4;

use super::atan_table::ATAN_CELLS;
use super::lanes::Real;

/// Below this |x|, n·P1 is exact (|n| < 2²⁰ with a 33-bit P1).
const MAX_REDUCED: f64 = 524_288.0 * std::f64::consts::FRAC_PI_2;

/// π/2 in three parts: P1 and P2 have 33 significant bits, so n·P1 and n·P2 are exact.
const P1: f64 = 1.570_796_326_734_125_6;
const P2: f64 = 6.077_100_506_303_966e-11;
const P3: f64 = 2.022_266_248_795_950_6e-21;
/// Adding and removing 1.5·2⁵² rounds to the nearest integer in plain f64 arithmetic.
const TO_INT: f64 = 1.5 / f64::EPSILON;

/// sin r on |r| ≤ π/4: r + r³·Σ (−1)ᵏ r²⁽ᵏ⁻¹⁾/(2k+1)!, k = 1..8. Generic so a pair of lanes
/// gets the same ops (constants on the right: IEEE + and × commute exactly).
#[inline]
fn sin_poly<T: Real>(r: T) -> T {
    let z = r * r;
    let w = z * z;
    // Coefficient k is (−1)ᵏ/(2k+1)!.
    let a = z * 8.333_333_333_333_333e-3 + -1.666_666_666_666_666_6e-1;
    let b = z * 2.755_731_922_398_589_3e-6 + -1.984_126_984_126_984e-4;
    let c = z * 1.605_904_383_682_161_3e-10 + -2.505_210_838_544_172e-8;
    let d = z * 2.811_457_254_345_520_6e-15 + -7.647_163_731_819_816e-13;
    let p = w * (w * (w * d + c) + b) + a;
    r * z * p + r
}

/// cos r on |r| ≤ π/4: 1 − r²/2 + r⁴·Σ (−1)ᵏ r²⁽ᵏ⁻²⁾/(2k)!, k = 2..8. Generic as
/// [`sin_poly`].
#[inline]
fn cos_poly<T: Real>(r: T) -> T {
    let z = r * r;
    let w = z * z;
    // Coefficient k is (−1)ᵏ/(2k)!.
    let a = z * -1.388_888_888_888_889e-3 + 4.166_666_666_666_666_4e-2;
    let b = z * -2.755_731_922_398_589e-7 + 2.480_158_730_158_73e-5;
    let c = z * -1.147_074_559_772_972_5e-11 + 2.087_675_698_786_81e-9;
    let d = 4.779_477_332_387_385e-14;
    let p = w * (w * (w * d + c) + b) + a;
    -(z * 0.5 - w * p) + 1.0
}

/// x = n·π/2 + (r + r_lo) with |r| ≲ π/4, or `None` where the reduction is not exact enough.
#[inline]
fn reduce(x: f64) -> Option<(i64, f64, f64)> {
    // NaN fails this test too, and goes to std.
    let in_range = x.abs() < MAX_REDUCED;
    if !in_range {
        return None;
    }
    let n = (x * std::f64::consts::FRAC_2_PI + TO_INT) - TO_INT;
    // Exact: n·P1 has at most 53 bits and x − n·P1 cancels (Sterbenz).
    let r1 = x - n * P1;
    let t = n * P2;
    let r2 = r1 - t;
    // The rounding error of r1 − t, recovered exactly (Fast2Sum: |r1| ≥ |t|), with n·P3.
    let lo = ((r1 - r2) - t) - n * P3;
    let r = r2 + lo;
    Some((n as i64, r, (r2 - r) + lo))
}

/// sin(x) on the reduced argument, from the quadrant.
#[inline]
fn sin_of(n: i64, r: f64, lo: f64) -> f64 {
    match n & 3 {
        0 => sin_poly(r) + lo * (1.0 - 0.5 * r * r),
        1 => cos_poly(r) - lo * r,
        2 => -(sin_poly(r) + lo * (1.0 - 0.5 * r * r)),
        _ => -(cos_poly(r) - lo * r),
    }
}

/// sin(x), within two ulps of std; sin(±0) = ±0.
#[inline]
pub fn sin(x: f64) -> f64 {
    let a = x.abs();
    if a <= FRAC_PI_4 {
        // No reduction needed (most Magic Formula arguments on centre). Below 1e-8,
        // sin x = x − x³/6 rounds to x; that also keeps the sign of zero.
        return if a < 1e-8 { x } else { sin_poly(x) };
    }
    match reduce(x) {
        Some((n, r, lo)) => sin_of(n, r, lo),
        None => x.sin(),
    }
}

/// cos(x), within two ulps of std.
#[inline]
pub fn cos(x: f64) -> f64 {
    if x.abs() <= FRAC_PI_4 {
        return cos_poly(x);
    }
    match reduce(x) {
        // cos x = sin(x + π/2): one quadrant on.
        Some((n, r, lo)) => sin_of(n + 1, r, lo),
        None => x.cos(),
    }
}

/// (sin x, cos x) from one reduction; each equals [`sin`] and [`cos`] bit for bit.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let a = x.abs();
    if a <= FRAC_PI_4 {
        return (if a < 1e-8 { x } else { sin_poly(x) }, cos_poly(x));
    }
    match reduce(x) {
        Some((n, r, lo)) => (sin_of(n, r, lo), sin_of(n + 1, r, lo)),
        None => x.sin_cos(),
    }
}

/// Bits of |x| above the top three of the mantissa: the exponent and those three bits, so one
/// step per eighth of an octave.
const CELL_SHIFT: u32 = 49;
/// The cell index of 2⁻⁶ (biased exponent 1017, mantissa bits 000), the first cell of the table.
const FIRST_CELL: i64 = 1017 << 3;

/// atan(x), within two ulps of std (the worst of 2·10⁷ random points in ±4 and 10⁻²⁰…10²⁰ was
/// 1.0 ulp); atan(±0) = ±0, atan(±∞) = ±π/2, NaN gives NaN.
///
/// Why not libm's: glibc's atan is a call that spills the caller's registers, and the Magic
/// Formula makes five a tyre, twenty a step, in chains (atan → atan → sin). Inlined, the four
/// tyres' chains can overlap.
///
/// Method: one reduction with one division. The exponent and the top three mantissa bits of
/// |x| pick a cell of [2⁻⁶, 2⁶) (an eighth of an octave), or the cell of 0 below it or of ∞
/// above it; with the cell's direction (C, S), S/C its centre c, atan|x| = atan c +
/// atan t, t = (|x|·C − S)/(C + |x|·S), so |t| ≤ 1/32 (for c = 0, t = |x|; for ∞, t = −1/|x|).
/// |x| − c is exact (Sterbenz). Then the Taylor series of atan t to t¹¹ (truncation below 1e-19
/// of the value) and atan c from a two-part table computed with exact rationals
/// (`tools/atan_table.py`).
#[inline]
pub fn atan(x: f64) -> f64 {
    atan_lanes(x)
}

/// [`atan`] of each lane: the same ops, so each lane's result is [`atan`]'s bit for bit.
#[inline]
pub fn atan_lanes<T: Real>(x: T) -> T {
    // ∞ would make ∞·0 in the last cell; 1e300 gives π/2 just the same. NaN stays NaN (the
    // comparison is false) and its cell's division returns it.
    let abs = x.abs();
    let a = T::select(abs.gt(T::splat(1e300)), T::splat(1e300), abs);
    let (c, s, atan_hi, atan_lo) = a.gather4(|a| {
        let cell = ((a.to_bits() >> CELL_SHIFT) as i64 - FIRST_CELL + 1).clamp(0, 97) as usize;
        ATAN_CELLS[cell]
    });
    let t = (a * c - s) / (a * s + c);
    let u = t * t;
    let u2 = u * u;
    // atan t = t + t·u·P(u), P(u) = Σ (−1)ⁿ uⁿ⁻¹/(2n+1), n = 1..5, in powers of u².
    let p = (u * 0.2 + -1.0 / 3.0) + u2 * ((u * (1.0 / 9.0) + -1.0 / 7.0) + u2 * (-1.0 / 11.0));
    (atan_hi + (t + (atan_lo + t * u * p))).copysign(x)
}

/// [`sin`] of each lane, bit for bit: the polynomial side by side where every lane needs no
/// reduction (most Magic Formula angles), else [`sin`] lane by lane.
#[inline]
pub fn sin_lanes<T: Real>(x: T) -> T {
    let a = x.abs();
    if T::all(a.le(T::splat(FRAC_PI_4))) {
        T::select(a.lt(T::splat(1e-8)), x, sin_poly(x))
    } else {
        x.map(sin)
    }
}

/// [`cos`] of each lane, bit for bit, as [`sin_lanes`].
#[inline]
pub fn cos_lanes<T: Real>(x: T) -> T {
    if T::all(x.abs().le(T::splat(FRAC_PI_4))) {
        cos_poly(x)
    } else {
        x.map(cos)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic generator of uniform numbers in [0, 1) (xorshift64*).
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// |a − b| in units of b's ulp (at least the smallest normal's, so zeros compare sanely).
    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        let ulp = b.abs().max(f64::MIN_POSITIVE) * f64::EPSILON;
        (a - b).abs() / ulp
    }

    /// Largest error against std over `xs`: in ulps, or absolute near the zeros (|value| < 0.5,
    /// where the reduced argument's absolute error dominates).
    fn worst(xs: &[f64], f: fn(f64) -> f64, g: fn(f64) -> f64) -> (f64, f64) {
        let mut worst_ulps: f64 = 0.0;
        let mut worst_abs: f64 = 0.0;
        for &x in xs {
            let (a, b) = (f(x), g(x));
            if b.abs() >= 0.5 {
                worst_ulps = worst_ulps.max(ulps(a, b));
            } else {
                worst_abs = worst_abs.max((a - b).abs());
            }
        }
        (worst_ulps, worst_abs)
    }

    #[test]
    fn sin_and_cos_match_std_over_the_model_ranges() {
        // Magic Formula C·atan (|x| ≤ ~3 rad) and steer angles, headings of a long run, then
        // up to the end of the reduction.
        for (span, points) in [(4.0, 2_000_000), (2000.0, 1_000_000), (5e5, 500_000)] {
            let mut rng = Rng(span as u64 + 3);
            let xs: Vec<f64> = (0..points)
                .map(|_| span * (2.0 * rng.next() - 1.0))
                .collect();
            for (name, f, g) in [
                ("sin", sin as fn(f64) -> f64, f64::sin as fn(f64) -> f64),
                ("cos", cos, f64::cos),
            ] {
                let (u, a) = worst(&xs, f, g);
                assert!(
                    u <= 2.0 && a <= 2.3e-16,
                    "span {span}: {name} {u} ulps, {a:e} abs"
                );
            }
        }
        // Small angles in log steps (the rear-wheel steer is micro-radians).
        let mut rng = Rng(11);
        let xs: Vec<f64> = (0..1_000_000)
            .map(|_| {
                let m = (1e-12_f64.ln() + rng.next() * (1e12_f64).ln()).exp();
                if rng.next() < 0.5 { -m } else { m }
            })
            .collect();
        for x in &xs {
            assert!(ulps(sin(*x), x.sin()) <= 2.0, "sin {x:e}");
            assert!(ulps(cos(*x), x.cos()) <= 2.0, "cos {x:e}");
        }
    }

    #[test]
    fn near_multiples_of_half_pi_the_reduction_keeps_its_accuracy() {
        for k in 1..20_000 {
            let x = k as f64 * std::f64::consts::FRAC_PI_2;
            for x in [
                x,
                f64::from_bits(x.to_bits() + 1),
                f64::from_bits(x.to_bits() - 1),
                -x,
            ] {
                assert!((sin(x) - x.sin()).abs() <= 2.3e-16, "sin {x:e}");
                assert!((cos(x) - x.cos()).abs() <= 2.3e-16, "cos {x:e}");
            }
        }
    }

    #[test]
    fn sin_cos_is_sin_and_cos_and_the_edges_are_std() {
        let mut rng = Rng(5);
        for _ in 0..1_000_000 {
            let x = 1e6 * (2.0 * rng.next() - 1.0) * rng.next().powi(6);
            let (s, c) = sin_cos(x);
            assert_eq!(
                (s.to_bits(), c.to_bits()),
                (sin(x).to_bits(), cos(x).to_bits()),
                "{x:e}"
            );
        }
        assert_eq!(sin(-0.0).to_bits(), (-0.0_f64).to_bits());
        assert_eq!(sin(0.0).to_bits(), 0.0_f64.to_bits());
        assert_eq!(sin_cos(-0.0).0.to_bits(), (-0.0_f64).to_bits());
        assert_eq!(cos(0.0), 1.0);
        assert_eq!(cos(-0.0), 1.0);
        assert_eq!(sin(1e-300), 1e-300);
        // Beyond the reduction: std's answer, exactly.
        for x in [1e6, -3.3e12, 1e300, f64::MAX] {
            assert_eq!((sin(x), cos(x)), (x.sin(), x.cos()), "{x:e}");
            assert_eq!(sin_cos(x), x.sin_cos(), "{x:e}");
        }
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert!(sin(x).is_nan() && cos(x).is_nan());
            assert!(sin_cos(x).0.is_nan() && sin_cos(x).1.is_nan());
        }
    }

    #[test]
    fn atan_matches_std_within_two_ulps() {
        // The Magic Formula's arguments (|x| up to ~60 in a skid), then wide and tiny ones in
        // log steps, each sign.
        let mut rng = Rng(17);
        let mut worst: f64 = 0.0;
        for (span, points) in [(2.0, 2_000_000), (80.0, 1_000_000)] {
            for _ in 0..points {
                let x = span * (2.0 * rng.next() - 1.0);
                let u = ulps(atan(x), x.atan());
                worst = worst.max(u);
                assert!(u <= 2.0, "atan({x:e}): {u} ulps");
            }
        }
        for _ in 0..1_000_000 {
            let m = (1e-300_f64.ln() + rng.next() * 600.0 * std::f64::consts::LN_10).exp();
            let x = if rng.next() < 0.5 { -m } else { m };
            let u = ulps(atan(x), x.atan());
            assert!(u <= 2.0, "atan({x:e}): {u} ulps");
        }
        // The cells' edges (every eighth of an octave from 2⁻⁷ to 2⁷) and their neighbours.
        for e in -7..7 {
            for j in 0..8 {
                let edge = 2f64.powi(e) * (1.0 + f64::from(j) / 8.0);
                let bits = edge.to_bits();
                for x in [edge, f64::from_bits(bits + 1), f64::from_bits(bits - 1)] {
                    for x in [x, -x] {
                        assert!(ulps(atan(x), x.atan()) <= 2.0, "atan({x:e})");
                    }
                }
            }
        }
        assert!(worst > 0.0, "the sweep compared something");
    }

    #[test]
    fn atan_edges() {
        assert_eq!(atan(0.0).to_bits(), 0.0_f64.to_bits());
        assert_eq!(atan(-0.0).to_bits(), (-0.0_f64).to_bits());
        assert_eq!(atan(1e-300), 1e-300);
        assert_eq!(atan(f64::MIN_POSITIVE / 4.0), f64::MIN_POSITIVE / 4.0);
        assert_eq!(atan(1.0), std::f64::consts::FRAC_PI_4);
        for x in [1e17, 1e300, f64::MAX, f64::INFINITY] {
            assert_eq!(atan(x), std::f64::consts::FRAC_PI_2, "{x:e}");
            assert_eq!(atan(-x), -std::f64::consts::FRAC_PI_2, "{x:e}");
        }
        assert!(atan(f64::NAN).is_nan());
        assert!(atan(-f64::NAN).is_nan());
    }

    /// atan is pinned to the bits of the scalar code before it was written for lanes
    /// (a284572), for the reason given at the tyre's pinned forces: 200 000 points over ±0.01,
    /// ±0.5, ±4, ±90 and ±1e6 (every cell, the cell of 0 and the cell of ∞).
    #[test]
    fn atan_keeps_the_bits_of_the_scalar_code() {
        let values = (0..200_000_u32).map(|k| {
            let x = (f64::from(k) * 0.618_033_988_749_895).fract();
            atan((x * 2.0 - 1.0) * [0.01, 0.5, 4.0, 90.0, 1e6][(k % 5) as usize])
        });
        assert_eq!(
            crate::model::tyre::tests::fnv_of_bits(values),
            0xb8fb_92db_c4ac_27df
        );
    }

    /// The lane versions against the scalar functions, to the bit, for both pair types, with
    /// the two lanes on different paths (no reduction beside a reduction, a cell beside
    /// another) and the awkward values: ±0, ±∞, NaN, 1e300.
    #[test]
    fn lanes_equal_the_scalar_functions_bit_for_bit() {
        use crate::model::lanes::{F2, Pair, ScalarPair, tests::assert_lanes_match};
        let mut rng = Rng(0x0123_4567_89ab_cdef);
        let mut xs: Vec<f64> = vec![
            0.0,
            -0.0,
            1e-9,
            FRAC_PI_4,
            -FRAC_PI_4,
            f64::from_bits(FRAC_PI_4.to_bits() + 1),
            1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        xs.extend((0..20_000).map(|i| {
            let m = [0.05, 0.7, 2.2, 40.0][i % 4];
            (rng.next() * 2.0 - 1.0) * m
        }));
        fn check<P: Pair>(xs: &[f64]) {
            assert_lanes_match::<P>(atan_lanes, atan, "atan", xs);
            assert_lanes_match::<P>(sin_lanes, sin, "sin", xs);
            assert_lanes_match::<P>(cos_lanes, cos, "cos", xs);
        }
        check::<F2>(&xs);
        check::<ScalarPair>(&xs);
    }
}
