//! [`F2Sse2`]: the [`Lanes`] of one SSE2 register (x86-64), lane 0 the low half.
//!
//! Every method is one or two SSE2 instructions: `addpd`, `subpd`, `mulpd`, `divpd`,
//! `sqrtpd` (IEEE-754 correctly rounded per lane, as the scalar `addsd` ... `sqrtsd`), the
//! ordered comparisons `cmpltpd`, `cmplepd`, `cmpeqpd` (false for a NaN, as Rust's `<`,
//! `<=`, `==`), and bitwise `and`, `andnot`, `or`, `xor` for `|x|`, the sign copies and the
//! selects.
//!
//! SAFETY (every `unsafe` block of this file): the intrinsics called are SSE2 instructions
//! on register values (no memory access, but for [`Lanes::store`]'s, through references),
//! and this module is compiled only with
//! `cfg(target_feature = "sse2")` (part of every x86-64 target's baseline), so the
//! processor running the code has them.

use std::arch::x86_64::{
    __m128d, _mm_add_pd, _mm_and_pd, _mm_andnot_pd, _mm_cmpeq_pd, _mm_cmple_pd, _mm_cmplt_pd,
    _mm_cvtsd_f64, _mm_div_pd, _mm_movemask_pd, _mm_mul_pd, _mm_or_pd, _mm_set1_pd, _mm_setr_pd,
    _mm_sqrt_pd, _mm_storeh_pd, _mm_storel_pd, _mm_sub_pd, _mm_unpackhi_pd, _mm_xor_pd,
};
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Not, Sub};

use super::{LaneMask, Lanes};

/// Two `f64` lanes in one SSE2 register.
#[derive(Debug, Clone, Copy)]
pub struct F2Sse2(__m128d);

/// The mask of [`F2Sse2`]: all bits set in a lane that holds, clear elsewhere.
#[derive(Debug, Clone, Copy)]
pub struct M2Sse2(__m128d);

macro_rules! binary {
    ($ty:ident, $( $tr:ident $f:ident $intr:ident ),*) => {$(
        impl $tr for $ty {
            type Output = $ty;
            #[inline(always)]
            fn $f(self, o: $ty) -> $ty {
                // SAFETY: module docs.
                $ty(unsafe { $intr(self.0, o.0) })
            }
        }
    )*};
}
binary!(F2Sse2, Add add _mm_add_pd, Sub sub _mm_sub_pd, Mul mul _mm_mul_pd, Div div _mm_div_pd);
binary!(M2Sse2, BitAnd bitand _mm_and_pd, BitOr bitor _mm_or_pd);

/// All bits set.
#[inline(always)]
fn ones() -> __m128d {
    // SAFETY: module docs.
    unsafe { _mm_set1_pd(f64::from_bits(u64::MAX)) }
}

/// The sign bits.
#[inline(always)]
fn sign_bits() -> __m128d {
    // SAFETY: module docs.
    unsafe { _mm_set1_pd(-0.0) }
}

impl Not for M2Sse2 {
    type Output = M2Sse2;
    #[inline(always)]
    fn not(self) -> M2Sse2 {
        // SAFETY: module docs.
        M2Sse2(unsafe { _mm_xor_pd(self.0, ones()) })
    }
}

impl LaneMask for M2Sse2 {
    #[inline(always)]
    fn all(self) -> bool {
        self.bits() == 3
    }
    #[inline(always)]
    fn bits(self) -> u32 {
        // SAFETY: module docs.
        unsafe { _mm_movemask_pd(self.0) as u32 }
    }
}

impl Lanes for F2Sse2 {
    type Mask = M2Sse2;
    #[inline(always)]
    fn splat(v: f64) -> F2Sse2 {
        // SAFETY: module docs.
        F2Sse2(unsafe { _mm_set1_pd(v) })
    }
    #[inline(always)]
    fn new(a: f64, b: f64) -> F2Sse2 {
        // SAFETY: module docs.
        F2Sse2(unsafe { _mm_setr_pd(a, b) })
    }
    #[inline(always)]
    fn to_array(self) -> [f64; 2] {
        // SAFETY: module docs.
        unsafe {
            [
                _mm_cvtsd_f64(self.0),
                _mm_cvtsd_f64(_mm_unpackhi_pd(self.0, self.0)),
            ]
        }
    }
    #[inline(always)]
    fn store(self, lane0: &mut f64, lane1: &mut f64) {
        // SAFETY: SSE2 (module docs); the two stores write one `f64` each through
        // references, valid for writes.
        unsafe {
            _mm_storel_pd(lane0, self.0);
            _mm_storeh_pd(lane1, self.0);
        }
    }
    #[inline(always)]
    fn sqrt(self) -> F2Sse2 {
        // SAFETY: module docs.
        F2Sse2(unsafe { _mm_sqrt_pd(self.0) })
    }
    #[inline(always)]
    fn abs(self) -> F2Sse2 {
        // SAFETY: module docs.
        F2Sse2(unsafe { _mm_andnot_pd(sign_bits(), self.0) })
    }
    #[inline(always)]
    fn signum(self) -> F2Sse2 {
        // SAFETY: module docs.
        F2Sse2(unsafe { _mm_or_pd(_mm_and_pd(self.0, sign_bits()), _mm_set1_pd(1.0)) })
    }
    #[inline(always)]
    fn neg_where_negative(self, of: F2Sse2) -> F2Sse2 {
        // SAFETY: module docs.
        F2Sse2(unsafe { _mm_xor_pd(self.0, _mm_and_pd(of.0, sign_bits())) })
    }
    #[inline(always)]
    fn lt(self, o: F2Sse2) -> M2Sse2 {
        // SAFETY: module docs.
        M2Sse2(unsafe { _mm_cmplt_pd(self.0, o.0) })
    }
    #[inline(always)]
    fn le(self, o: F2Sse2) -> M2Sse2 {
        // SAFETY: module docs.
        M2Sse2(unsafe { _mm_cmple_pd(self.0, o.0) })
    }
    #[inline(always)]
    fn gt(self, o: F2Sse2) -> M2Sse2 {
        // SAFETY: module docs (`a > b` is `b < a`, both false for a NaN).
        M2Sse2(unsafe { _mm_cmplt_pd(o.0, self.0) })
    }
    #[inline(always)]
    fn eq(self, o: F2Sse2) -> M2Sse2 {
        // SAFETY: module docs.
        M2Sse2(unsafe { _mm_cmpeq_pd(self.0, o.0) })
    }
    #[inline(always)]
    fn select(m: M2Sse2, a: F2Sse2, b: F2Sse2) -> F2Sse2 {
        // SAFETY: module docs.
        F2Sse2(unsafe { _mm_or_pd(_mm_and_pd(m.0, a.0), _mm_andnot_pd(m.0, b.0)) })
    }
}
