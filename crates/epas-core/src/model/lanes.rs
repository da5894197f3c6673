//! Two f64 lanes worked together, for the Magic Formula of a pair of wheels on one axle (same
//! coefficients, each its own load and slip), and the [`Real`] trait the formula is written
//! against, so one text serves one wheel (f64) and a pair ([`F2`]).
//!
//! [`F2`] is `Sse2Pair` on x86_64 (SSE2 is part of its baseline: one instruction for both
//! lanes) and [`ScalarPair`] elsewhere. [`ScalarPair`] is compiled everywhere, so on x86_64 the
//! tests check both against the scalar code.
//! Every operation is the IEEE-754 operation of each lane, rounded the same way, with no fused
//! multiply-add, so a lane's result is the scalar code's bit for bit on any machine; the one
//! exception, the sign of a zero tie in `min_const` / `max_const`, is at [`Real::min_const`].

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
use std::arch::x86_64::{
    __m128d, _mm_add_pd, _mm_and_pd, _mm_andnot_pd, _mm_cmpgt_pd, _mm_cmple_pd, _mm_cmplt_pd,
    _mm_cmpneq_pd, _mm_div_pd, _mm_max_pd, _mm_min_pd, _mm_movemask_pd, _mm_mul_pd, _mm_or_pd,
    _mm_set_pd, _mm_set1_pd, _mm_sqrt_pd, _mm_storeu_pd, _mm_sub_pd, _mm_xor_pd,
};
use std::ops::{Add, Div, Mul, Neg, Sub};

/// The pair type the model uses on this target.
#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
pub type F2 = Sse2Pair;
/// The pair type the model uses on this target.
#[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
pub type F2 = ScalarPair;

/// What the Magic Formula and its trig need of a number: f64 for one wheel, a pair type for two.
/// Written once against this, the formula gives each lane of a pair the f64 result bit for bit.
/// Constants go on the right (`x * 0.2 + c`): IEEE addition and multiplication commute exactly,
/// so that is the same value as the scalar code's `c + 0.2 * x`.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    type Mask: Copy;
    fn splat(x: f64) -> Self;
    fn sqrt(self) -> Self;
    fn abs(self) -> Self;
    /// |self| with the sign bit of `sign`, as f64::copysign.
    fn copysign(self, sign: Self) -> Self;
    /// `x < c ? x : c` per lane, for a `c` that is not NaN: f64::min (a NaN lane gives `c`),
    /// except that a lane at ±0 against `c` the other zero gives `c` (IEEE leaves that tie
    /// open, and the tyre never meets it: its bounds are 1 and 0 against sums of fitted terms).
    fn min_const(self, c: f64) -> Self;
    /// `x > c ? x : c` per lane, as [`Real::min_const`].
    fn max_const(self, c: f64) -> Self;
    fn lt(self, other: Self) -> Self::Mask;
    fn gt(self, other: Self) -> Self::Mask;
    fn le(self, other: Self) -> Self::Mask;
    /// `!=`: true for NaN.
    fn ne(self, other: Self) -> Self::Mask;
    /// `a` where `mask`, else `b`.
    fn select(mask: Self::Mask, a: Self, b: Self) -> Self;
    /// Whether every lane's mask is set.
    fn all(mask: Self::Mask) -> bool;
    /// Whether some lane's mask is set.
    fn any(mask: Self::Mask) -> bool;
    /// `f` of each lane.
    fn map(self, f: impl Fn(f64) -> f64) -> Self;
    /// Four numbers looked up from each lane (a table row).
    fn gather4(self, f: impl Fn(f64) -> (f64, f64, f64, f64)) -> (Self, Self, Self, Self);
}

/// A pair of lanes: built from and read back to two f64s.
pub trait Pair: Real {
    fn new(lanes: [f64; 2]) -> Self;
    fn to_array(self) -> [f64; 2];
}

impl Real for f64 {
    type Mask = bool;
    #[inline]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline]
    fn copysign(self, sign: Self) -> Self {
        f64::copysign(self, sign)
    }
    #[inline]
    fn min_const(self, c: f64) -> Self {
        if self < c { self } else { c }
    }
    #[inline]
    fn max_const(self, c: f64) -> Self {
        if self > c { self } else { c }
    }
    #[inline]
    fn lt(self, other: Self) -> bool {
        self < other
    }
    #[inline]
    fn gt(self, other: Self) -> bool {
        self > other
    }
    #[inline]
    fn le(self, other: Self) -> bool {
        self <= other
    }
    #[inline]
    fn ne(self, other: Self) -> bool {
        self != other
    }
    #[inline]
    fn select(mask: bool, a: Self, b: Self) -> Self {
        if mask { a } else { b }
    }
    #[inline]
    fn all(mask: bool) -> bool {
        mask
    }
    #[inline]
    fn any(mask: bool) -> bool {
        mask
    }
    #[inline]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        f(self)
    }
    #[inline]
    fn gather4(self, f: impl Fn(f64) -> (f64, f64, f64, f64)) -> (Self, Self, Self, Self) {
        f(self)
    }
}

/// `map` and `gather4` of a pair, through its two f64s.
macro_rules! pair_lookups {
    () => {
        #[inline]
        fn map(self, f: impl Fn(f64) -> f64) -> Self {
            let [a, b] = self.to_array();
            Self::new([f(a), f(b)])
        }
        #[inline]
        fn gather4(self, f: impl Fn(f64) -> (f64, f64, f64, f64)) -> (Self, Self, Self, Self) {
            let [a, b] = self.to_array();
            let (p, q) = (f(a), f(b));
            (
                Self::new([p.0, q.0]),
                Self::new([p.1, q.1]),
                Self::new([p.2, q.2]),
                Self::new([p.3, q.3]),
            )
        }
    };
}

/// `pair op f64` and `f64 op pair`, as the scalar code writes them.
macro_rules! scalar_operands {
    ($pair:ty, $trait:ident, $method:ident) => {
        impl $trait<f64> for $pair {
            type Output = $pair;
            #[inline]
            fn $method(self, rhs: f64) -> $pair {
                self.$method(<$pair as Real>::splat(rhs))
            }
        }
        impl $trait<$pair> for f64 {
            type Output = $pair;
            #[inline]
            fn $method(self, rhs: $pair) -> $pair {
                <$pair as Real>::splat(self).$method(rhs)
            }
        }
    };
}

// ------------------------------------------------------------------ the portable pair

/// Two f64 lanes as two scalars: the pair on targets without SSE2, and the reference the SSE2
/// pair is tested against.
#[derive(Clone, Copy, Debug)]
pub struct ScalarPair([f64; 2]);

impl ScalarPair {
    #[inline]
    fn each(self, f: impl Fn(f64) -> f64) -> Self {
        ScalarPair([f(self.0[0]), f(self.0[1])])
    }
    #[inline]
    fn each2(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        ScalarPair([f(self.0[0], other.0[0]), f(self.0[1], other.0[1])])
    }
    #[inline]
    fn test(self, other: Self, f: impl Fn(f64, f64) -> bool) -> [bool; 2] {
        [f(self.0[0], other.0[0]), f(self.0[1], other.0[1])]
    }
}

macro_rules! scalar_pair_op {
    ($trait:ident, $method:ident, $op:tt) => {
        impl $trait for ScalarPair {
            type Output = ScalarPair;
            #[inline]
            fn $method(self, rhs: ScalarPair) -> ScalarPair {
                self.each2(rhs, |a, b| a $op b)
            }
        }
        scalar_operands!(ScalarPair, $trait, $method);
    };
}
scalar_pair_op!(Add, add, +);
scalar_pair_op!(Sub, sub, -);
scalar_pair_op!(Mul, mul, *);
scalar_pair_op!(Div, div, /);

impl Neg for ScalarPair {
    type Output = ScalarPair;
    #[inline]
    fn neg(self) -> ScalarPair {
        self.each(|x| -x)
    }
}

impl Pair for ScalarPair {
    #[inline]
    fn new(lanes: [f64; 2]) -> Self {
        ScalarPair(lanes)
    }
    #[inline]
    fn to_array(self) -> [f64; 2] {
        self.0
    }
}

impl Real for ScalarPair {
    type Mask = [bool; 2];
    #[inline]
    fn splat(x: f64) -> Self {
        ScalarPair([x, x])
    }
    #[inline]
    fn sqrt(self) -> Self {
        self.each(f64::sqrt)
    }
    #[inline]
    fn abs(self) -> Self {
        self.each(f64::abs)
    }
    #[inline]
    fn copysign(self, sign: Self) -> Self {
        self.each2(sign, f64::copysign)
    }
    #[inline]
    fn min_const(self, c: f64) -> Self {
        self.each(|x| Real::min_const(x, c))
    }
    #[inline]
    fn max_const(self, c: f64) -> Self {
        self.each(|x| Real::max_const(x, c))
    }
    #[inline]
    fn lt(self, other: Self) -> [bool; 2] {
        self.test(other, |a, b| a < b)
    }
    #[inline]
    fn gt(self, other: Self) -> [bool; 2] {
        self.test(other, |a, b| a > b)
    }
    #[inline]
    fn le(self, other: Self) -> [bool; 2] {
        self.test(other, |a, b| a <= b)
    }
    #[inline]
    fn ne(self, other: Self) -> [bool; 2] {
        self.test(other, |a, b| a != b)
    }
    #[inline]
    fn select(mask: [bool; 2], a: Self, b: Self) -> Self {
        ScalarPair([
            if mask[0] { a.0[0] } else { b.0[0] },
            if mask[1] { a.0[1] } else { b.0[1] },
        ])
    }
    #[inline]
    fn all(mask: [bool; 2]) -> bool {
        mask[0] && mask[1]
    }
    #[inline]
    fn any(mask: [bool; 2]) -> bool {
        mask[0] || mask[1]
    }
    pair_lookups!();
}

// ------------------------------------------------------------------ the SSE2 pair

/// An SSE2 intrinsic call. SAFETY: the intrinsics are `unsafe` only because they need the CPU
/// feature; this code is compiled only where `sse2` is enabled for the whole build (the x86_64
/// baseline), so every CPU that runs it has the feature. The one memory access,
/// `_mm_storeu_pd`, is checked where it is used.
#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
macro_rules! sse2 {
    ($e:expr) => {
        unsafe { $e }
    };
}

/// Two f64 lanes in one SSE2 register.
#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
#[derive(Clone, Copy, Debug)]
pub struct Sse2Pair(__m128d);

/// Per-lane truth of an SSE2 comparison (all bits of a lane set, or none).
#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
#[derive(Clone, Copy, Debug)]
pub struct Sse2Mask(__m128d);

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
macro_rules! sse2_op {
    ($trait:ident, $method:ident, $intrinsic:ident) => {
        impl $trait for Sse2Pair {
            type Output = Sse2Pair;
            #[inline]
            fn $method(self, rhs: Sse2Pair) -> Sse2Pair {
                sse2!(Sse2Pair($intrinsic(self.0, rhs.0)))
            }
        }
        scalar_operands!(Sse2Pair, $trait, $method);
    };
}
#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
sse2_op!(Add, add, _mm_add_pd);
#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
sse2_op!(Sub, sub, _mm_sub_pd);
#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
sse2_op!(Mul, mul, _mm_mul_pd);
#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
sse2_op!(Div, div, _mm_div_pd);

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
impl Neg for Sse2Pair {
    type Output = Sse2Pair;
    #[inline]
    fn neg(self) -> Sse2Pair {
        sse2!(Sse2Pair(_mm_xor_pd(self.0, _mm_set1_pd(-0.0))))
    }
}

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
impl Pair for Sse2Pair {
    #[inline]
    fn new(lanes: [f64; 2]) -> Self {
        sse2!(Sse2Pair(_mm_set_pd(lanes[1], lanes[0])))
    }
    #[inline]
    fn to_array(self) -> [f64; 2] {
        let mut out = [0.0; 2];
        // SAFETY: `out` holds two f64s, the unaligned store writes exactly those 16 bytes (and
        // sse2 is enabled, see `sse2!`).
        unsafe { _mm_storeu_pd(out.as_mut_ptr(), self.0) };
        out
    }
}

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
impl Real for Sse2Pair {
    type Mask = Sse2Mask;
    #[inline]
    fn splat(x: f64) -> Self {
        sse2!(Sse2Pair(_mm_set1_pd(x)))
    }
    #[inline]
    fn sqrt(self) -> Self {
        sse2!(Sse2Pair(_mm_sqrt_pd(self.0)))
    }
    #[inline]
    fn abs(self) -> Self {
        sse2!(Sse2Pair(_mm_andnot_pd(_mm_set1_pd(-0.0), self.0)))
    }
    #[inline]
    fn copysign(self, sign: Self) -> Self {
        sse2!({
            let sign_bit = _mm_set1_pd(-0.0);
            Sse2Pair(_mm_or_pd(
                _mm_andnot_pd(sign_bit, self.0),
                _mm_and_pd(sign_bit, sign.0),
            ))
        })
    }
    /// `minpd` is `x < c ? x : c` lane by lane.
    #[inline]
    fn min_const(self, c: f64) -> Self {
        sse2!(Sse2Pair(_mm_min_pd(self.0, _mm_set1_pd(c))))
    }
    /// `maxpd` is `x > c ? x : c` lane by lane.
    #[inline]
    fn max_const(self, c: f64) -> Self {
        sse2!(Sse2Pair(_mm_max_pd(self.0, _mm_set1_pd(c))))
    }
    #[inline]
    fn lt(self, other: Self) -> Sse2Mask {
        sse2!(Sse2Mask(_mm_cmplt_pd(self.0, other.0)))
    }
    #[inline]
    fn gt(self, other: Self) -> Sse2Mask {
        sse2!(Sse2Mask(_mm_cmpgt_pd(self.0, other.0)))
    }
    #[inline]
    fn le(self, other: Self) -> Sse2Mask {
        sse2!(Sse2Mask(_mm_cmple_pd(self.0, other.0)))
    }
    #[inline]
    fn ne(self, other: Self) -> Sse2Mask {
        sse2!(Sse2Mask(_mm_cmpneq_pd(self.0, other.0)))
    }
    #[inline]
    fn select(mask: Sse2Mask, a: Self, b: Self) -> Self {
        sse2!(Sse2Pair(_mm_or_pd(
            _mm_and_pd(mask.0, a.0),
            _mm_andnot_pd(mask.0, b.0)
        )))
    }
    #[inline]
    fn all(mask: Sse2Mask) -> bool {
        sse2!(_mm_movemask_pd(mask.0) == 0b11)
    }
    #[inline]
    fn any(mask: Sse2Mask) -> bool {
        sse2!(_mm_movemask_pd(mask.0) != 0)
    }
    pair_lookups!();
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    const SPECIAL: [f64; 12] = [
        0.0,
        -0.0,
        1.0,
        -2.5,
        1e-310,
        -1e300,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        0.1,
        3.0,
        -7.25e-5,
    ];

    pub(crate) fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    /// `lanes` of each two neighbours of `xs` equals `scalar` of each, bit for bit, in both
    /// lanes: every value is seen once in each lane, beside a different one.
    pub(crate) fn assert_lanes_match<P: Pair>(
        lanes: fn(P) -> P,
        scalar: fn(f64) -> f64,
        name: &str,
        xs: &[f64],
    ) {
        for pair in xs.windows(2) {
            let got = lanes(P::new([pair[0], pair[1]])).to_array();
            for k in 0..2 {
                assert!(
                    same(got[k], scalar(pair[k])),
                    "{name}({:e}) in lane {k}: {} vs {}",
                    pair[k],
                    got[k],
                    scalar(pair[k])
                );
            }
        }
    }

    /// Each lane operation of `P` against its scalar, over pairs of awkward values.
    fn operations_match<P: Pair>() {
        for &x in &SPECIAL {
            for &y in &SPECIAL {
                let v = P::new([x, y]);
                let w = P::new([y, x]);
                let results: [(P, [f64; 2]); 9] = [
                    (v + w, [x + y, y + x]),
                    (v - w, [x - y, y - x]),
                    (v * w, [x * y, y * x]),
                    (v / w, [x / y, y / x]),
                    (v / 3.0, [x / 3.0, y / 3.0]),
                    (-v, [-x, -y]),
                    (v.abs(), [x.abs(), y.abs()]),
                    (v.sqrt(), [x.sqrt(), y.sqrt()]),
                    (v.copysign(w), [x.copysign(y), y.copysign(x)]),
                ];
                for (got, want) in results {
                    let got = got.to_array();
                    assert!(
                        same(got[0], want[0]) && same(got[1], want[1]),
                        "({x}, {y}): {got:?} vs {want:?}"
                    );
                }
                let pick = |mask: P::Mask| P::select(mask, P::splat(1.0), P::splat(2.0));
                let want = |t: bool| if t { 1.0 } else { 2.0 };
                assert_eq!(pick(v.lt(w)).to_array(), [want(x < y), want(y < x)]);
                assert_eq!(pick(v.gt(w)).to_array(), [want(x > y), want(y > x)]);
                assert_eq!(pick(v.le(w)).to_array(), [want(x <= y), want(y <= x)]);
                assert_eq!(pick(v.ne(w)).to_array(), [want(x != y), want(y != x)]);
                assert_eq!(P::all(v.lt(w)), x < y && y < x);
                assert_eq!(P::any(v.lt(w)), x < y || y < x);
                // Masks set in both lanes, in neither and in one: `all` and `any` must tell
                // them apart, or the functions would silently take their lane-by-lane
                // fallback on every call.
                // x ≤ x holds exactly when x is not NaN.
                assert_eq!(P::all(v.le(v)), !x.is_nan() && !y.is_nan());
                assert_eq!(P::any(v.le(v)), !x.is_nan() || !y.is_nan());
                assert_eq!(P::all(v.ne(v)), x.is_nan() && y.is_nan());
                assert_eq!(P::any(v.ne(v)), x.is_nan() || y.is_nan());
            }
            // Against the constants the tyre uses; a zero lane against 0 is the documented tie.
            for c in [1.0, 0.5, -3.0, 0.0] {
                if x == 0.0 && c == 0.0 {
                    continue;
                }
                // x in each lane beside another value, so a lane mix-up shows.
                for (lanes, k) in [([x, 0.75], 0), ([-0.75, x], 1)] {
                    let got = P::new(lanes).min_const(c).to_array()[k];
                    assert!(same(got, x.min(c)), "min({x}, {c}) in lane {k}: {got}");
                    let got = P::new(lanes).max_const(c).to_array()[k];
                    assert!(same(got, x.max(c)), "max({x}, {c}) in lane {k}: {got}");
                }
            }
        }
    }

    #[test]
    fn lanes_equal_their_scalar_operations_bit_for_bit() {
        operations_match::<F2>();
        operations_match::<ScalarPair>();
    }
}
