//! The first two passes of the fused bearing update ([`super::fused`]) written with AVX2
//! intrinsics: the residual's `atan2`, the log-weight update, the running maximum, the
//! finiteness check and the innovation's sums (pass 1), and the innovation's variance with
//! the weights' exponentials (pass 2), four particles per register, one loop per pass.
//!
//! Left to itself the compiler computes both divisions of [`atan2_lane`] (it moves the
//! select of the operands below the division) and turns the four-lane partial sums of the
//! first pass into shuffles of two-lane halves; here every value is the same correctly
//! rounded IEEE operation on the same operands, lane for lane, in the same order (no
//! multiply is fused with an add, no sum is reassociated), so the passes give the same
//! bits as the portable loops of `fused.rs` (tested: see
//! `avx2_passes_give_the_same_bits_as_the_portable_ones` in `tests.rs`).
//!
//! [`atan2_lane`]: super::cloud::atan2_lane

use std::arch::x86_64::{
    __m256d, _CMP_GT_OQ, _CMP_LT_OQ, _mm256_add_epi64, _mm256_add_pd, _mm256_and_pd,
    _mm256_andnot_pd, _mm256_blendv_pd, _mm256_castpd_si256, _mm256_castsi256_pd, _mm256_cmp_pd,
    _mm256_div_pd, _mm256_loadu_pd, _mm256_max_pd, _mm256_mul_pd, _mm256_or_pd, _mm256_set1_epi64x,
    _mm256_set1_pd, _mm256_setzero_pd, _mm256_slli_epi64, _mm256_storeu_pd, _mm256_sub_epi64,
    _mm256_sub_pd,
};

use super::cloud::{EXP_LN2_HI, EXP_LN2_LO, EXP_MAGIC, EXP_TAYLOR};
use super::fused::{Pass1, Pass2};

/// `a ? b : c` lane by lane (`a` a comparison's mask).
#[inline]
#[target_feature(enable = "avx2")]
fn select(mask: __m256d, yes: __m256d, no: __m256d) -> __m256d {
    _mm256_blendv_pd(no, yes, mask)
}

/// [`super::cloud::atan2_lane`] on four lanes: the same operations (one division, the
/// selects as blends).
#[inline]
#[target_feature(enable = "avx2")]
fn atan2_x4(y: __m256d, x: __m256d) -> __m256d {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_6, PI};
    const SQRT3: f64 = 1.732_050_807_568_877_2;
    const TAN_PI_12: f64 = 0.267_949_192_431_122_7;
    let c = |k: i32| if k % 2 == 0 { 1.0 } else { -1.0 } / (2 * k + 1) as f64;
    let s = |v: f64| _mm256_set1_pd(v);
    let sign = s(-0.0);
    let zero = _mm256_setzero_pd();
    let (ax, ay) = (_mm256_andnot_pd(sign, x), _mm256_andnot_pd(sign, y));
    let swap = _mm256_cmp_pd::<_CMP_GT_OQ>(ay, ax);
    let num = select(swap, ax, ay);
    let den = select(swap, ay, ax);
    let big = _mm256_cmp_pd::<_CMP_GT_OQ>(num, _mm256_mul_pd(s(TAN_PI_12), den));
    let un = select(big, _mm256_sub_pd(_mm256_mul_pd(num, s(SQRT3)), den), num);
    let ud = select(big, _mm256_add_pd(num, _mm256_mul_pd(den, s(SQRT3))), den);
    // `if ud > 0 { un / ud } else { 0 }`: the mask's zero is +0.
    let u = _mm256_and_pd(_mm256_cmp_pd::<_CMP_GT_OQ>(ud, zero), _mm256_div_pd(un, ud));
    let base = _mm256_and_pd(big, s(FRAC_PI_6));
    let u2 = _mm256_mul_pd(u, u);
    let x2 = _mm256_mul_pd(u2, u2);
    let x4 = _mm256_mul_pd(x2, x2);
    let x8 = _mm256_mul_pd(x4, x4);
    let q = |i: i32| _mm256_add_pd(s(c(2 * i)), _mm256_mul_pd(s(c(2 * i + 1)), u2));
    let r0 = _mm256_add_pd(q(0), _mm256_mul_pd(q(1), x2));
    let r1 = _mm256_add_pd(q(2), _mm256_mul_pd(q(3), x2));
    let r2 = _mm256_add_pd(q(4), _mm256_mul_pd(q(5), x2));
    let p = _mm256_add_pd(
        _mm256_add_pd(r0, _mm256_mul_pd(r1, x4)),
        _mm256_mul_pd(_mm256_add_pd(r2, _mm256_mul_pd(s(c(12)), x4)), x8),
    );
    let a = _mm256_add_pd(base, _mm256_mul_pd(u, p));
    let a = select(swap, _mm256_sub_pd(s(FRAC_PI_2), a), a);
    let a = select(
        _mm256_cmp_pd::<_CMP_LT_OQ>(x, zero),
        _mm256_sub_pd(s(PI), a),
        a,
    );
    _mm256_or_pd(a, _mm256_and_pd(y, sign))
}

/// [`super::cloud::exp_neg`] on four lanes: the same operations (the clamp as two
/// compare-and-blends, so that a NaN stays a NaN as with `f64::clamp`).
#[inline]
#[target_feature(enable = "avx2")]
fn exp_neg_x4(x: __m256d) -> __m256d {
    const LN2_HI: f64 = EXP_LN2_HI;
    const LN2_LO: f64 = EXP_LN2_LO;
    const MAGIC: f64 = EXP_MAGIC;
    const C: [f64; 14] = EXP_TAYLOR;
    let s = |v: f64| _mm256_set1_pd(v);
    let (lo, hi) = (s(-700.0), s(0.0));
    let x = select(_mm256_cmp_pd::<_CMP_LT_OQ>(x, lo), lo, x);
    let x = select(_mm256_cmp_pd::<_CMP_GT_OQ>(x, hi), hi, x);
    let magic = s(MAGIC);
    let t = _mm256_add_pd(_mm256_mul_pd(x, s(std::f64::consts::LOG2_E)), magic);
    let kf = _mm256_sub_pd(t, magic);
    let k = _mm256_sub_epi64(
        _mm256_castpd_si256(t),
        _mm256_set1_epi64x(MAGIC.to_bits() as i64),
    );
    let r = _mm256_sub_pd(
        _mm256_sub_pd(x, _mm256_mul_pd(kf, s(LN2_HI))),
        _mm256_mul_pd(kf, s(LN2_LO)),
    );
    let r2 = _mm256_mul_pd(r, r);
    let r4 = _mm256_mul_pd(r2, r2);
    let r8 = _mm256_mul_pd(r4, r4);
    let q = |i: usize| _mm256_add_pd(s(C[2 * i]), _mm256_mul_pd(s(C[2 * i + 1]), r));
    let s0 = _mm256_add_pd(q(0), _mm256_mul_pd(q(1), r2));
    let s1 = _mm256_add_pd(q(2), _mm256_mul_pd(q(3), r2));
    let s2 = _mm256_add_pd(q(4), _mm256_mul_pd(q(5), r2));
    let p = _mm256_add_pd(
        _mm256_add_pd(s0, _mm256_mul_pd(s1, r4)),
        _mm256_mul_pd(_mm256_add_pd(s2, _mm256_mul_pd(q(6), r4)), r8),
    );
    let scale = _mm256_castsi256_pd(_mm256_slli_epi64::<52>(_mm256_add_epi64(
        k,
        _mm256_set1_epi64x(1023),
    )));
    _mm256_mul_pd(p, scale)
}

/// Pass 1 over the first `n4` particles (see [`super::fused::pass1_portable`], the same
/// arguments and results).
///
/// # Safety
/// The processor must support AVX2; every slice must have at least `n4` elements, `n4` a
/// multiple of 4.
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
pub(super) unsafe fn pass1_avx2(
    x: &[f64],
    y: &[f64],
    w: &[f64],
    logw: &mut [f64],
    res: &mut [f64],
    (sx, sy): (f64, f64),
    (ux, uy): (f64, f64),
    k: f64,
    n4: usize,
) -> Pass1 {
    assert!(x.len() >= n4 && y.len() >= n4 && w.len() >= n4);
    assert!(logw.len() >= n4 && res.len() >= n4 && n4 % 4 == 0);
    let s = |v: f64| _mm256_set1_pd(v);
    let (sxv, syv, uxv, uyv, kv) = (s(sx), s(sy), s(ux), s(uy), s(k));
    let (mut m1, mut mx, mut fin) = (
        _mm256_setzero_pd(),
        s(f64::NEG_INFINITY),
        _mm256_setzero_pd(),
    );
    let zero = _mm256_setzero_pd();
    // The residuals and updated log-weights of the four particles at `j`.
    // SAFETY (the closure's loads and stores): AVX2 is available (the caller's promise),
    // and every load and store touches four elements at `j < n4 <= len` (asserted above).
    let mut block = |j: usize| unsafe {
        let dx = _mm256_sub_pd(_mm256_loadu_pd(x.as_ptr().add(j)), sxv);
        let dy = _mm256_sub_pd(_mm256_loadu_pd(y.as_ptr().add(j)), syv);
        let r = atan2_x4(
            _mm256_sub_pd(_mm256_mul_pd(dx, uyv), _mm256_mul_pd(dy, uxv)),
            _mm256_add_pd(_mm256_mul_pd(dx, uxv), _mm256_mul_pd(dy, uyv)),
        );
        _mm256_storeu_pd(res.as_mut_ptr().add(j), r);
        let l = _mm256_add_pd(
            _mm256_loadu_pd(logw.as_ptr().add(j)),
            _mm256_mul_pd(_mm256_mul_pd(kv, r), r),
        );
        _mm256_storeu_pd(logw.as_mut_ptr().add(j), l);
        (r, l)
    };
    // Two blocks of four per iteration: two independent chains (the atan2 is a long
    // dependency chain, and one block at a time leaves the processor waiting on it); the
    // sums still take the particles in order, lane by lane.
    let mut add = |(r, l): (__m256d, __m256d), j: usize| {
        // SAFETY: as in `block`.
        let wj = unsafe { _mm256_loadu_pd(w.as_ptr().add(j)) };
        m1 = _mm256_add_pd(m1, _mm256_mul_pd(r, wj));
        // `if l > mx { l } else { mx }`: MAXPD returns its first operand where it is
        // greater, the second otherwise (also for equal values and NaNs).
        mx = _mm256_max_pd(l, mx);
        fin = _mm256_add_pd(fin, _mm256_mul_pd(l, zero));
    };
    let mut j = 0;
    while j + 8 <= n4 {
        let (a, b) = (block(j), block(j + 4));
        add(a, j);
        add(b, j + 4);
        j += 8;
    }
    if j < n4 {
        add(block(j), j);
    }
    let out = |v: __m256d| {
        let mut a = [0.0f64; 4];
        // SAFETY: four f64 into a four-element array.
        unsafe { _mm256_storeu_pd(a.as_mut_ptr(), v) };
        a
    };
    Pass1 {
        m1: out(m1),
        mx: out(mx),
        fin: out(fin),
    }
}

/// Pass 2 over the first `n4` particles (see [`super::fused::pass2_portable`], the same
/// arguments and results).
///
/// # Safety
/// The processor must support AVX2; every slice must have at least `n4` elements, `n4` a
/// multiple of 4.
#[target_feature(enable = "avx2")]
pub(super) unsafe fn pass2_avx2(
    res: &[f64],
    logw: &[f64],
    w: &mut [f64],
    m1: f64,
    max: f64,
    n4: usize,
) -> Pass2 {
    assert!(res.len() >= n4 && logw.len() >= n4 && w.len() >= n4 && n4 % 4 == 0);
    let (m1v, maxv) = (_mm256_set1_pd(m1), _mm256_set1_pd(max));
    let (mut m2, mut total) = (_mm256_setzero_pd(), _mm256_setzero_pd());
    // The terms of the four particles at `j` (two blocks per iteration, as in
    // `pass1_avx2`).
    // SAFETY (the closure's loads and stores): as in `pass1_avx2`.
    let mut block = |j: usize| unsafe {
        let d = _mm256_sub_pd(_mm256_loadu_pd(res.as_ptr().add(j)), m1v);
        let wj = _mm256_loadu_pd(w.as_ptr().add(j));
        let dev = _mm256_mul_pd(_mm256_mul_pd(wj, d), d);
        let e = exp_neg_x4(_mm256_sub_pd(_mm256_loadu_pd(logw.as_ptr().add(j)), maxv));
        _mm256_storeu_pd(w.as_mut_ptr().add(j), e);
        (dev, e)
    };
    let mut add = |(dev, e): (__m256d, __m256d)| {
        m2 = _mm256_add_pd(m2, dev);
        total = _mm256_add_pd(total, e);
    };
    let mut j = 0;
    while j + 8 <= n4 {
        let (a, b) = (block(j), block(j + 4));
        add(a);
        add(b);
        j += 8;
    }
    if j < n4 {
        add(block(j));
    }
    let out = |v: __m256d| {
        let mut a = [0.0f64; 4];
        // SAFETY: four f64 into a four-element array.
        unsafe { _mm256_storeu_pd(a.as_mut_ptr(), v) };
        a
    };
    Pass2 {
        m2: out(m2),
        total: out(total),
    }
}
