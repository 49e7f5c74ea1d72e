//! Two `f64` lanes computed together, for kernels that run the same scalar arithmetic on
//! two independent inputs (the two hypotheses of a line-array tracker): [`Lanes`], its
//! portable implementation [`F2`] (two plain `f64`s) and, on x86-64, [`F2Sse2`] (one SSE2
//! register), with [`atan2_lanes`], [`atan2`](super::atan2) lane by lane.
//!
//! **Bit for bit.** Every operation is an IEEE-754 basic operation (`+ - * /`, `sqrt`,
//! `|x|`, a sign copy, an ordered comparison, a select), correctly rounded lane by lane in
//! SSE2 exactly as in scalar code (Rust never contracts `a * b + c` into a fused
//! multiply-add, and the packed instructions round to nearest like the scalar ones), so a
//! kernel written once over [`Lanes`] gives in each lane the bits of the same scalar
//! operations on that lane's inputs, with either implementation. Branches of the scalar
//! code become both sides computed and a [`Lanes::select`]; a NaN may only arise in a
//! side that is not selected, or in a lane the kernel then rejects. `tests` checks both
//! implementations against the scalar functions bit for bit.
//!
//! SSE2 is part of every x86-64 target's baseline, so [`F2Sse2`] exists whenever the
//! compiler targets it (`cfg(target_feature = "sse2")`, a compile-time guarantee: no
//! run-time detection is needed); [`Best`] names it there and [`F2`] elsewhere.

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Not, Sub};

use std::f64::consts::{FRAC_PI_2, FRAC_PI_6, PI};

/// Two `f64` lanes with the IEEE basic operations lane by lane (module docs).
pub trait Lanes:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    /// A per-lane boolean, from the comparisons.
    type Mask: LaneMask;
    /// Both lanes `v`.
    fn splat(v: f64) -> Self;
    /// Lane 0 `a`, lane 1 `b`.
    fn new(a: f64, b: f64) -> Self;
    /// `[lane 0, lane 1]`.
    fn to_array(self) -> [f64; 2];
    /// Lane 0 written to `lane0`, lane 1 to `lane1`.
    fn store(self, lane0: &mut f64, lane1: &mut f64);
    /// `sqrt` per lane (correctly rounded, as `f64::sqrt`).
    fn sqrt(self) -> Self;
    /// `|x|` per lane (the sign bit cleared, as `f64::abs`).
    fn abs(self) -> Self;
    /// `1.0` with the sign bit of each lane (`f64::signum` for a non-NaN lane).
    fn signum(self) -> Self;
    /// Each lane with its sign bit flipped where `of`'s lane has its sign bit set (`-x`
    /// there, `x` elsewhere).
    fn neg_where_negative(self, of: Self) -> Self;
    /// `self < o` per lane (false for a NaN).
    fn lt(self, o: Self) -> Self::Mask;
    /// `self <= o` per lane (false for a NaN).
    fn le(self, o: Self) -> Self::Mask;
    /// `self > o` per lane (false for a NaN).
    fn gt(self, o: Self) -> Self::Mask;
    /// `self == o` per lane (false for a NaN; `+0 == -0`).
    fn eq(self, o: Self) -> Self::Mask;
    /// `a` where `m` holds, `b` elsewhere, lane by lane.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
}

/// A per-lane boolean of [`Lanes`].
pub trait LaneMask:
    Copy + BitAnd<Output = Self> + BitOr<Output = Self> + Not<Output = Self>
{
    /// True if both lanes hold.
    fn all(self) -> bool;
    /// Bit `l` set where lane `l` holds.
    fn bits(self) -> u32;
}

/// The portable [`Lanes`]: two `f64`s, each operation the scalar one per lane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct F2(pub [f64; 2]);

/// The mask of [`F2`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct M2(pub [bool; 2]);

impl LaneMask for M2 {
    #[inline(always)]
    fn all(self) -> bool {
        self.0[0] && self.0[1]
    }
    #[inline(always)]
    fn bits(self) -> u32 {
        u32::from(self.0[0]) | (u32::from(self.0[1]) << 1)
    }
}

macro_rules! portable_ops {
    ($ty:ident, $( $tr:ident $f:ident $op:tt ),*) => {$(
        impl $tr for $ty {
            type Output = $ty;
            #[inline(always)]
            fn $f(self, o: $ty) -> $ty {
                $ty([self.0[0] $op o.0[0], self.0[1] $op o.0[1]])
            }
        }
    )*};
}
portable_ops!(F2, Add add +, Sub sub -, Mul mul *, Div div /);
portable_ops!(M2, BitAnd bitand &, BitOr bitor |);

impl Not for M2 {
    type Output = M2;
    #[inline(always)]
    fn not(self) -> M2 {
        M2([!self.0[0], !self.0[1]])
    }
}

impl F2 {
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> F2 {
        F2([f(self.0[0]), f(self.0[1])])
    }
    #[inline(always)]
    fn test(self, o: F2, f: impl Fn(f64, f64) -> bool) -> M2 {
        M2([f(self.0[0], o.0[0]), f(self.0[1], o.0[1])])
    }
}

impl Lanes for F2 {
    type Mask = M2;
    #[inline(always)]
    fn splat(v: f64) -> F2 {
        F2([v, v])
    }
    #[inline(always)]
    fn new(a: f64, b: f64) -> F2 {
        F2([a, b])
    }
    #[inline(always)]
    fn to_array(self) -> [f64; 2] {
        self.0
    }
    #[inline(always)]
    fn store(self, lane0: &mut f64, lane1: &mut f64) {
        *lane0 = self.0[0];
        *lane1 = self.0[1];
    }
    #[inline(always)]
    fn sqrt(self) -> F2 {
        self.map(f64::sqrt)
    }
    #[inline(always)]
    fn abs(self) -> F2 {
        self.map(f64::abs)
    }
    #[inline(always)]
    fn signum(self) -> F2 {
        self.map(|x| 1.0f64.copysign(x))
    }
    #[inline(always)]
    fn neg_where_negative(self, of: F2) -> F2 {
        F2([0, 1].map(|l| {
            if of.0[l].is_sign_negative() {
                -self.0[l]
            } else {
                self.0[l]
            }
        }))
    }
    #[inline(always)]
    fn lt(self, o: F2) -> M2 {
        self.test(o, |a, b| a < b)
    }
    #[inline(always)]
    fn le(self, o: F2) -> M2 {
        self.test(o, |a, b| a <= b)
    }
    #[inline(always)]
    fn gt(self, o: F2) -> M2 {
        self.test(o, |a, b| a > b)
    }
    #[inline(always)]
    fn eq(self, o: F2) -> M2 {
        self.test(o, |a, b| a == b)
    }
    #[inline(always)]
    fn select(m: M2, a: F2, b: F2) -> F2 {
        F2([0, 1].map(|l| if m.0[l] { a.0[l] } else { b.0[l] }))
    }
}

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
mod sse2;
#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
pub use sse2::{F2Sse2, M2Sse2};

/// The fastest [`Lanes`] of the target: [`F2Sse2`] on x86-64, [`F2`] elsewhere.
#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
pub type Best = F2Sse2;
/// The fastest [`Lanes`] of the target: [`F2Sse2`] on x86-64, [`F2`] elsewhere.
#[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
pub type Best = F2;

/// [`atan2`](super::atan2) in each lane, bit for bit: the scalar function's operations in
/// its order (the octant reduction's division of the selected operands, the
/// `tan(pi/12)` reduction, the Horner chain in `u^2`, the subtractions from `pi/2` and
/// `pi`, the sign of `y`), its branches as selects. A lane the scalar function hands to
/// the standard library (an infinity, a NaN, or both arguments zero) is recomputed with
/// it.
#[inline(always)]
pub fn atan2_lanes<L: Lanes>(y: L, x: L) -> L {
    use super::{ATAN_HORNER, ATAN_SQRT3 as SQRT3, ATAN_TAN_PI_12 as TAN_PI_12};
    let zero = L::splat(0.0);
    let (ax, ay) = (x.abs(), y.abs());
    let inf = L::splat(f64::INFINITY);
    let special = !(ax.lt(inf) & ay.lt(inf)) | (ax.eq(zero) & ay.eq(zero));
    let swap = ay.gt(ax);
    let t = L::select(swap, ax, ay) / L::select(swap, ay, ax);
    let big = t.gt(L::splat(TAN_PI_12));
    let s3 = L::splat(SQRT3);
    let u = L::select(big, (t * s3 - L::splat(1.0)) / (t + s3), t);
    let base = L::select(big, L::splat(FRAC_PI_6), zero);
    let u2 = u * u;
    let mut p = L::splat(ATAN_HORNER[0]);
    for &c in &ATAN_HORNER[1..] {
        p = L::splat(c) + u2 * p;
    }
    let mut a = base + u * p;
    a = L::select(swap, L::splat(FRAC_PI_2) - a, a);
    a = L::select(x.lt(zero), L::splat(PI) - a, a);
    a = a.neg_where_negative(y);
    let sp = special.bits();
    if sp != 0 {
        let (mut ab, yb, xb) = (a.to_array(), y.to_array(), x.to_array());
        for l in 0..2 {
            if sp & (1 << l) != 0 {
                ab[l] = yb[l].atan2(xb[l]);
            }
        }
        return L::new(ab[0], ab[1]);
    }
    a
}

#[cfg(test)]
mod tests;
