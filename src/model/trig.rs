//! Inlinable sin, cos and sin_cos for the per-step model (Magic Formula sin(C·atan) and
//! cos(C·atan), wheel steer, heading): the glibc calls they replace were a sixth of a step,
//! most of it call overhead and the accurate-path dispatch, not arithmetic.
//!
//! The algorithm and coefficients are fdlibm's (Sun Microsystems, freely redistributable): a
//! Cody–Waite reduction by π/2 and the minimax kernels on [−π/4, π/4], within one ulp of the
//! true value, so they differ from glibc only by rounding (the tests sweep the ranges the model
//! uses and assert the error against std).
//!
//! Pure f64 arithmetic and bit tests, no fused multiply-add and no platform intrinsics, so a
//! result is the same on any machine and thread count. Where fdlibm would need its large-
//! argument reduction (|x| ≥ 2²⁰·π/2 ≈ 1.6e6 rad, never reached by a model angle), and for
//! NaN and ±∞, they hand over to std, which keeps std's answer there exactly.
//!
//! atan stays std's: fdlibm's atan measured no faster than glibc's in the step, and a
//! branch-free variant (two divisions for every argument) made the step 30 % slower.
// The constants are fdlibm's to the digit, π-like ones included.
#![allow(clippy::excessive_precision, clippy::approx_constant)]

/// The upper 32 bits of `x` without the sign: the exponent and the leading mantissa bits, what
/// fdlibm's range tests compare.
#[inline]
fn high_word_abs(x: f64) -> u32 {
    ((x.to_bits() >> 32) as u32) & 0x7fff_ffff
}

/// sin(x) on [−π/4, π/4] with a reduction tail `y` (x + y is the reduced argument).
#[inline]
fn kernel_sin(x: f64, y: f64) -> f64 {
    const S1: f64 = -1.66666666666666324348e-01;
    const S2: f64 = 8.33333333332248946124e-03;
    const S3: f64 = -1.98412698298579493134e-04;
    const S4: f64 = 2.75573137070700676789e-06;
    const S5: f64 = -2.50507602534068634195e-08;
    const S6: f64 = 1.58969099521155010221e-10;
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * x;
    if y == 0.0 {
        // No tail: fdlibm's shorter form, one rounding less.
        x + v * (S1 + z * r)
    } else {
        x - ((z * (0.5 * y - v * r) - y) - v * S1)
    }
}

/// cos(x) on [−π/4, π/4] with a reduction tail `y`.
#[inline]
fn kernel_cos(x: f64, y: f64) -> f64 {
    const C1: f64 = 4.16666666666666019037e-02;
    const C2: f64 = -1.38888888888741095749e-03;
    const C3: f64 = 2.48015872894767294178e-05;
    const C4: f64 = -2.75573143513906633035e-07;
    const C5: f64 = 2.08757232129817482790e-09;
    const C6: f64 = -1.13596475577881948265e-11;
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + (z * r - x * y))
}

/// x = n·π/2 + (y0 + y1), |y0 + y1| ≤ π/4 (to rounding), for π/4 < |x| < 2²⁰·π/2; `None`
/// outside (fdlibm's medium case only: its large-argument path is not worth carrying here).
#[inline]
fn reduce_half_pi(x: f64) -> Option<(i64, f64, f64)> {
    const INV_PIO2: f64 = 6.36619772367581382433e-01;
    // π/2 in three 33-bit pieces, each with the tail that follows it.
    const PIO2_1: f64 = 1.57079632673412561417e+00;
    const PIO2_1T: f64 = 6.07710050650619224932e-11;
    const PIO2_2: f64 = 6.07710050630396597660e-11;
    const PIO2_2T: f64 = 2.02226624879595063154e-21;
    const PIO2_3: f64 = 2.02226624871116645580e-21;
    const PIO2_3T: f64 = 8.47842766036889956997e-32;
    // Adding and removing 1.5·2⁵² rounds to the nearest integer in plain f64 arithmetic.
    const TO_INT: f64 = 1.5 / f64::EPSILON;

    let ix = high_word_abs(x);
    if ix >= 0x4139_21fb {
        return None;
    }
    let fn_ = (x * INV_PIO2 + TO_INT) - TO_INT;
    let n = fn_ as i64;
    // fn_·PIO2_1 is exact (|n| < 2²⁰, 33-bit constant), so r carries no rounding error.
    let mut r = x - fn_ * PIO2_1;
    let mut w = fn_ * PIO2_1T;
    let mut y0 = r - w;
    let ex = (ix >> 20) as i32;
    let exponent = |v: f64| ((v.to_bits() >> 52) & 0x7ff) as i32;
    if ex - exponent(y0) > 16 {
        // x is close to a multiple of π/2: the first tail was not enough bits.
        let t = r;
        w = fn_ * PIO2_2;
        r = t - w;
        w = fn_ * PIO2_2T - ((t - r) - w);
        y0 = r - w;
        if ex - exponent(y0) > 49 {
            let t = r;
            w = fn_ * PIO2_3;
            r = t - w;
            w = fn_ * PIO2_3T - ((t - r) - w);
            y0 = r - w;
        }
    }
    let y1 = (r - y0) - w;
    Some((n, y0, y1))
}

/// sin(x), within one ulp; sin(±0) = ±0.
#[inline]
pub fn sin(x: f64) -> f64 {
    let ix = high_word_abs(x);
    if ix <= 0x3fe9_21fb {
        // |x| ≲ π/4; below 2⁻²⁶ sin x rounds to x.
        return if ix < 0x3e50_0000 {
            x
        } else {
            kernel_sin(x, 0.0)
        };
    }
    match reduce_half_pi(x) {
        Some((n, y0, y1)) => match n & 3 {
            0 => kernel_sin(y0, y1),
            1 => kernel_cos(y0, y1),
            2 => -kernel_sin(y0, y1),
            _ => -kernel_cos(y0, y1),
        },
        None => x.sin(),
    }
}

/// cos(x), within one ulp.
#[inline]
pub fn cos(x: f64) -> f64 {
    let ix = high_word_abs(x);
    if ix <= 0x3fe9_21fb {
        return if ix < 0x3e46_a09e {
            1.0
        } else {
            kernel_cos(x, 0.0)
        };
    }
    match reduce_half_pi(x) {
        Some((n, y0, y1)) => match n & 3 {
            0 => kernel_cos(y0, y1),
            1 => -kernel_sin(y0, y1),
            2 => -kernel_cos(y0, y1),
            _ => kernel_sin(y0, y1),
        },
        None => x.cos(),
    }
}

/// (sin x, cos x) from one reduction; each equals [`sin`] and [`cos`] bit for bit.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let ix = high_word_abs(x);
    if ix <= 0x3fe9_21fb {
        let s = if ix < 0x3e50_0000 {
            x
        } else {
            kernel_sin(x, 0.0)
        };
        let c = if ix < 0x3e46_a09e {
            1.0
        } else {
            kernel_cos(x, 0.0)
        };
        return (s, c);
    }
    match reduce_half_pi(x) {
        Some((n, y0, y1)) => {
            let (s, c) = (kernel_sin(y0, y1), kernel_cos(y0, y1));
            match n & 3 {
                0 => (s, c),
                1 => (c, -s),
                2 => (-s, -c),
                _ => (-c, s),
            }
        }
        None => x.sin_cos(),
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

    /// Distance in ulps of `a` from `b` (at b's magnitude; 0 when bit-identical).
    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        let ulp = (b.abs().max(f64::MIN_POSITIVE) * f64::EPSILON).max(f64::from_bits(1));
        (a - b).abs() / ulp
    }

    /// Max absolute difference of `f` from `g` over `points` arguments of `sample`.
    fn sweep(
        points: usize,
        sample: impl Fn(usize) -> f64,
        f: fn(f64) -> f64,
        g: fn(f64) -> f64,
    ) -> f64 {
        (0..points)
            .map(|i| {
                let x = sample(i);
                (f(x) - g(x)).abs()
            })
            .fold(0.0, f64::max)
    }

    /// Log-uniform magnitudes from 1e-12 to `max`, both signs.
    fn log_uniform(rng: &mut Rng, max: f64) -> f64 {
        let m = (1e-12_f64.ln() + rng.next() * (max / 1e-12).ln()).exp();
        if rng.next() < 0.5 { -m } else { m }
    }

    #[test]
    fn sin_and_cos_match_std_within_one_ulp_of_the_unit() {
        // Angles the model meets (Magic Formula C·atan ≤ ~3 rad, steer, heading after hours of
        // circling), then up to the end of the medium reduction, then near multiples of π/2.
        for (span, points) in [(4.0, 2_000_000), (2000.0, 2_000_000), (1.6e6, 1_000_000)] {
            let mut rng = Rng(span as u64 + 3);
            let xs: Vec<f64> = (0..points)
                .map(|_| span * (2.0 * rng.next() - 1.0))
                .collect();
            let abs_s = sweep(points, |i| xs[i], sin, f64::sin);
            let abs_c = sweep(points, |i| xs[i], cos, f64::cos);
            assert!(
                abs_s <= 2.3e-16 && abs_c <= 2.3e-16,
                "span {span}: sin {abs_s:e}, cos {abs_c:e}"
            );
        }
        for k in 1..20_000 {
            let x = k as f64 * std::f64::consts::FRAC_PI_2;
            for x in [
                x,
                f64::from_bits(x.to_bits() + 1),
                f64::from_bits(x.to_bits() - 1),
                -x,
            ] {
                // Near a zero the result is tiny: compare in absolute terms there.
                assert!((sin(x) - x.sin()).abs() <= 2.3e-16, "sin {x:e}");
                assert!((cos(x) - x.cos()).abs() <= 2.3e-16, "cos {x:e}");
            }
        }
    }

    #[test]
    fn sin_cos_edges_and_agreement() {
        let mut rng = Rng(5);
        for _ in 0..1_000_000 {
            let x = log_uniform(&mut rng, 1e7);
            let (s, c) = sin_cos(x);
            assert_eq!(
                (s.to_bits(), c.to_bits()),
                (sin(x).to_bits(), cos(x).to_bits()),
                "{x:e}"
            );
            assert!(
                ulps(s, x.sin()) <= 1.0 || (s - x.sin()).abs() <= 2.3e-16,
                "sin {x:e}"
            );
        }
        assert_eq!(sin(-0.0).to_bits(), (-0.0_f64).to_bits());
        assert_eq!(sin(0.0).to_bits(), 0.0_f64.to_bits());
        assert_eq!(cos(-0.0), 1.0);
        assert_eq!(sin(1e-300), 1e-300);
        assert_eq!(sin_cos(-0.0).0.to_bits(), (-0.0_f64).to_bits());
        // Beyond the medium reduction: std's answer, exactly.
        for x in [1e7, -3.3e12, 1e300, f64::MAX] {
            assert_eq!((sin(x), cos(x)), (x.sin(), x.cos()), "{x:e}");
        }
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert!(
                sin(x).is_nan()
                    && cos(x).is_nan()
                    && sin_cos(x).0.is_nan()
                    && sin_cos(x).1.is_nan()
            );
        }
    }
}
