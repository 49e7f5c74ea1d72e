//! The first two passes of the fused bearing update ([`super::fused`]) written with AVX2
//! intrinsics: the residual's `atan2`, the log-weight update, the running maximum, the
//! finiteness check and the innovation's sums (pass 1), and the innovation's variance with
//! the weights' exponentials (pass 2), four particles per register, four registers
//! interleaved step by step (then single registers for the last blocks).
//!
//! Left to itself the compiler computes both divisions of [`atan2_lane`] (it moves the
//! select of the operands below the division) and turns the four-lane partial sums of the
//! first pass into shuffles of two-lane halves; here every value is the same correctly
//! rounded IEEE operation on the same operands, lane for lane, in the same order (no
//! multiply is fused with an add, no sum is reassociated), so the passes give the same
//! bits as the portable loops of `fused.rs` (tested: see
//! `avx2_passes_give_the_same_bits_as_the_portable_ones` in `tests.rs`).
//!
//! The `atan2` and the exponential are each one long dependency chain per register; one
//! register at a time (or two) leaves the processor's floating-point scheduler full of
//! operations waiting on their chain, so four registers go through every step together.
//! Two of the selects are written with bitwise operations, and the exponential's clamp with
//! MAXPD and MINPD: the same values, with fewer of the operations that compete with the
//! multiplications for the same two execution pipes.
//!
//! [`atan2_lane`]: super::cloud::atan2_lane

use std::arch::x86_64::{
    __m256d, _CMP_GT_OQ, _CMP_LT_OQ, _mm256_add_epi64, _mm256_add_pd, _mm256_and_pd,
    _mm256_andnot_pd, _mm256_blendv_pd, _mm256_castpd_si256, _mm256_castsi256_pd, _mm256_cmp_pd,
    _mm256_div_pd, _mm256_loadu_pd, _mm256_max_pd, _mm256_min_pd, _mm256_mul_pd, _mm256_or_pd,
    _mm256_set1_epi64x, _mm256_set1_pd, _mm256_setzero_pd, _mm256_slli_epi64, _mm256_storeu_pd,
    _mm256_sub_epi64, _mm256_sub_pd,
};

use super::cloud::{EXP_LN2_HI, EXP_LN2_LO, EXP_MAGIC, EXP_TAYLOR};
use super::fused::{Pass1, Pass2};

/// Registers (of four particles) interleaved in the main loops.
const WAYS: usize = 4;

/// `W` registers of four lanes.
type V<const W: usize> = [__m256d; W];

/// `[f(0), .., f(W - 1)]`: one step on every interleaved register.
#[inline(always)]
fn each<const W: usize, F: FnMut(usize) -> __m256d>(f: F) -> V<W> {
    std::array::from_fn(f)
}

/// [`super::cloud::atan2_lane`] on `W` registers of four lanes: the same operations (one
/// division, the selects as blends, except the two of the `pi/12` reduction, written with
/// bitwise operations that give the same bits).
///
/// The bitwise forms: with `big` the mask of `num > tan(pi/12) den` and `kc = big ? sqrt3 :
/// 1`, `un = num kc - (big ? den : 0)` and `ud = (big ? num : 0) + den kc` are the values of
/// both branches: where `big` holds, the same operations on the same operands; elsewhere
/// `num 1 - 0 = num` and `0 + den 1 = den` exactly (both are `+0`, positive, `+inf` or a
/// quiet NaN, which the operations pass through unchanged).
#[inline]
#[target_feature(enable = "avx2")]
fn atan2_w<const W: usize>(y: V<W>, x: V<W>) -> V<W> {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_6, PI};
    const SQRT3: f64 = 1.732_050_807_568_877_2;
    const TAN_PI_12: f64 = 0.267_949_192_431_122_7;
    let c = |k: i32| if k % 2 == 0 { 1.0 } else { -1.0 } / (2 * k + 1) as f64;
    let s = |v: f64| _mm256_set1_pd(v);
    let sign = s(-0.0);
    let zero = _mm256_setzero_pd();
    let ax: V<W> = each(|w| _mm256_andnot_pd(sign, x[w]));
    let ay: V<W> = each(|w| _mm256_andnot_pd(sign, y[w]));
    let swap: V<W> = each(|w| _mm256_cmp_pd::<_CMP_GT_OQ>(ay[w], ax[w]));
    let num: V<W> = each(|w| _mm256_blendv_pd(ay[w], ax[w], swap[w]));
    let den: V<W> = each(|w| _mm256_blendv_pd(ax[w], ay[w], swap[w]));
    let big: V<W> =
        each(|w| _mm256_cmp_pd::<_CMP_GT_OQ>(num[w], _mm256_mul_pd(s(TAN_PI_12), den[w])));
    let kc: V<W> = each(|w| {
        _mm256_or_pd(
            _mm256_and_pd(big[w], s(SQRT3)),
            _mm256_andnot_pd(big[w], s(1.0)),
        )
    });
    let un: V<W> =
        each(|w| _mm256_sub_pd(_mm256_mul_pd(num[w], kc[w]), _mm256_and_pd(big[w], den[w])));
    let ud: V<W> =
        each(|w| _mm256_add_pd(_mm256_and_pd(big[w], num[w]), _mm256_mul_pd(den[w], kc[w])));
    // `if ud > 0 { un / ud } else { 0 }`: the mask's zero is +0.
    let u: V<W> = each(|w| {
        _mm256_and_pd(
            _mm256_cmp_pd::<_CMP_GT_OQ>(ud[w], zero),
            _mm256_div_pd(un[w], ud[w]),
        )
    });
    let u2: V<W> = each(|w| _mm256_mul_pd(u[w], u[w]));
    let x2: V<W> = each(|w| _mm256_mul_pd(u2[w], u2[w]));
    let x4: V<W> = each(|w| _mm256_mul_pd(x2[w], x2[w]));
    let x8: V<W> = each(|w| _mm256_mul_pd(x4[w], x4[w]));
    let q = |i: i32, w: usize| _mm256_add_pd(s(c(2 * i)), _mm256_mul_pd(s(c(2 * i + 1)), u2[w]));
    let r0: V<W> = each(|w| _mm256_add_pd(q(0, w), _mm256_mul_pd(q(1, w), x2[w])));
    let r1: V<W> = each(|w| _mm256_add_pd(q(2, w), _mm256_mul_pd(q(3, w), x2[w])));
    let r2: V<W> = each(|w| _mm256_add_pd(q(4, w), _mm256_mul_pd(q(5, w), x2[w])));
    let p: V<W> = each(|w| {
        _mm256_add_pd(
            _mm256_add_pd(r0[w], _mm256_mul_pd(r1[w], x4[w])),
            _mm256_mul_pd(_mm256_add_pd(r2[w], _mm256_mul_pd(s(c(12)), x4[w])), x8[w]),
        )
    });
    let a: V<W> = each(|w| {
        _mm256_add_pd(
            _mm256_and_pd(big[w], s(FRAC_PI_6)),
            _mm256_mul_pd(u[w], p[w]),
        )
    });
    let a: V<W> = each(|w| _mm256_blendv_pd(a[w], _mm256_sub_pd(s(FRAC_PI_2), a[w]), swap[w]));
    let a: V<W> = each(|w| {
        let neg = _mm256_cmp_pd::<_CMP_LT_OQ>(x[w], zero);
        _mm256_blendv_pd(a[w], _mm256_sub_pd(s(PI), a[w]), neg)
    });
    each(|w| _mm256_or_pd(a[w], _mm256_and_pd(y[w], sign)))
}

/// [`super::cloud::exp_neg`] on `W` registers of four lanes: the same operations (the
/// clamp `x < lo ? lo : x` as MAXPD(lo, x) and `x > hi ? hi : x` as MINPD(hi, x), which
/// return their second operand unless the first compares greater, resp. smaller: a NaN
/// stays a NaN as with `f64::clamp`).
#[inline]
#[target_feature(enable = "avx2")]
fn exp_neg_w<const W: usize>(x: V<W>) -> V<W> {
    const LN2_HI: f64 = EXP_LN2_HI;
    const LN2_LO: f64 = EXP_LN2_LO;
    const MAGIC: f64 = EXP_MAGIC;
    const C: [f64; 14] = EXP_TAYLOR;
    let s = |v: f64| _mm256_set1_pd(v);
    let x: V<W> = each(|w| _mm256_min_pd(s(0.0), _mm256_max_pd(s(-700.0), x[w])));
    let magic = s(MAGIC);
    let t: V<W> = each(|w| _mm256_add_pd(_mm256_mul_pd(x[w], s(std::f64::consts::LOG2_E)), magic));
    let kf: V<W> = each(|w| _mm256_sub_pd(t[w], magic));
    let r: V<W> = each(|w| {
        _mm256_sub_pd(
            _mm256_sub_pd(x[w], _mm256_mul_pd(kf[w], s(LN2_HI))),
            _mm256_mul_pd(kf[w], s(LN2_LO)),
        )
    });
    let r2: V<W> = each(|w| _mm256_mul_pd(r[w], r[w]));
    let r4: V<W> = each(|w| _mm256_mul_pd(r2[w], r2[w]));
    let r8: V<W> = each(|w| _mm256_mul_pd(r4[w], r4[w]));
    let q = |i: usize, w: usize| _mm256_add_pd(s(C[2 * i]), _mm256_mul_pd(s(C[2 * i + 1]), r[w]));
    let s0: V<W> = each(|w| _mm256_add_pd(q(0, w), _mm256_mul_pd(q(1, w), r2[w])));
    let s1: V<W> = each(|w| _mm256_add_pd(q(2, w), _mm256_mul_pd(q(3, w), r2[w])));
    let s2: V<W> = each(|w| _mm256_add_pd(q(4, w), _mm256_mul_pd(q(5, w), r2[w])));
    let p: V<W> = each(|w| {
        _mm256_add_pd(
            _mm256_add_pd(s0[w], _mm256_mul_pd(s1[w], r4[w])),
            _mm256_mul_pd(_mm256_add_pd(s2[w], _mm256_mul_pd(q(6, w), r4[w])), r8[w]),
        )
    });
    each(|w| {
        // The low bits of t hold k (two's complement) exactly.
        let k = _mm256_sub_epi64(
            _mm256_castpd_si256(t[w]),
            _mm256_set1_epi64x(MAGIC.to_bits() as i64),
        );
        let scale = _mm256_castsi256_pd(_mm256_slli_epi64::<52>(_mm256_add_epi64(
            k,
            _mm256_set1_epi64x(1023),
        )));
        _mm256_mul_pd(p[w], scale)
    })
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
    let mut acc = Pass1Acc {
        m1: _mm256_setzero_pd(),
        mx: s(f64::NEG_INFINITY),
        fin: _mm256_setzero_pd(),
    };
    // `W` registers of four particles from `j`: the residuals, then (in particle order, so
    // that the sums take the particles lane by lane as the portable loop does) the
    // log-weights and the sums. Safety: `j + 4 W <= n4 <= len` for every slice.
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn blocks<const W: usize>(
        j: usize,
        (x, y, w): (&[f64], &[f64], &[f64]),
        logw: &mut [f64],
        res: &mut [f64],
        [sxv, syv, uxv, uyv, kv]: [__m256d; 5],
        acc: &mut Pass1Acc,
    ) {
        // SAFETY: AVX2 is enabled here, and every load and store touches four elements at
        // `j + 4 v < j + 4 W <= len` (the caller's promise).
        unsafe {
            let dx: V<W> = each(|v| _mm256_sub_pd(_mm256_loadu_pd(x.as_ptr().add(j + 4 * v)), sxv));
            let dy: V<W> = each(|v| _mm256_sub_pd(_mm256_loadu_pd(y.as_ptr().add(j + 4 * v)), syv));
            let r = atan2_w::<W>(
                each(|v| _mm256_sub_pd(_mm256_mul_pd(dx[v], uyv), _mm256_mul_pd(dy[v], uxv))),
                each(|v| _mm256_add_pd(_mm256_mul_pd(dx[v], uxv), _mm256_mul_pd(dy[v], uyv))),
            );
            for (v, &r) in r.iter().enumerate() {
                let i = j + 4 * v;
                _mm256_storeu_pd(res.as_mut_ptr().add(i), r);
                let l = _mm256_add_pd(
                    _mm256_loadu_pd(logw.as_ptr().add(i)),
                    _mm256_mul_pd(_mm256_mul_pd(kv, r), r),
                );
                _mm256_storeu_pd(logw.as_mut_ptr().add(i), l);
                let wj = _mm256_loadu_pd(w.as_ptr().add(i));
                acc.m1 = _mm256_add_pd(acc.m1, _mm256_mul_pd(r, wj));
                // `if l > mx { l } else { mx }`: MAXPD returns its first operand where it
                // is greater, the second otherwise (also for equal values and NaNs).
                acc.mx = _mm256_max_pd(l, acc.mx);
                acc.fin = _mm256_add_pd(acc.fin, _mm256_sub_pd(l, l));
            }
        }
    }
    let consts = [sxv, syv, uxv, uyv, kv];
    let mut j = 0;
    // SAFETY (the calls): `j + 4 W <= n4`, and every slice has `n4` elements (asserted).
    while j + 4 * WAYS <= n4 {
        unsafe { blocks::<WAYS>(j, (x, y, w), logw, res, consts, &mut acc) };
        j += 4 * WAYS;
    }
    while j < n4 {
        unsafe { blocks::<1>(j, (x, y, w), logw, res, consts, &mut acc) };
        j += 4;
    }
    Pass1 {
        m1: out(acc.m1),
        mx: out(acc.mx),
        fin: out(acc.fin),
    }
}

/// The running four-lane sums of pass 1 (see [`Pass1`]).
struct Pass1Acc {
    m1: __m256d,
    mx: __m256d,
    fin: __m256d,
}

/// The four lanes of `v`.
#[inline]
#[target_feature(enable = "avx2")]
fn out(v: __m256d) -> [f64; 4] {
    let mut a = [0.0f64; 4];
    // SAFETY: four f64 into a four-element array (AVX2 is enabled on this function).
    unsafe { _mm256_storeu_pd(a.as_mut_ptr(), v) };
    a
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
    let consts = [_mm256_set1_pd(m1), _mm256_set1_pd(max)];
    let mut acc = [_mm256_setzero_pd(); 3];
    // `W` registers of four particles from `j`: the exponentials, then the sums in
    // particle order (as in `pass1_avx2`). Safety: as there.
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn blocks<const W: usize>(
        j: usize,
        (res, logw): (&[f64], &[f64]),
        w: &mut [f64],
        [m1v, maxv]: [__m256d; 2],
        [m2, total, sq]: &mut [__m256d; 3],
    ) {
        // SAFETY: as in `pass1_avx2`.
        unsafe {
            let e = exp_neg_w::<W>(each(|v| {
                _mm256_sub_pd(_mm256_loadu_pd(logw.as_ptr().add(j + 4 * v)), maxv)
            }));
            for (v, &e) in e.iter().enumerate() {
                let i = j + 4 * v;
                let d = _mm256_sub_pd(_mm256_loadu_pd(res.as_ptr().add(i)), m1v);
                let wj = _mm256_loadu_pd(w.as_ptr().add(i));
                *m2 = _mm256_add_pd(*m2, _mm256_mul_pd(_mm256_mul_pd(wj, d), d));
                _mm256_storeu_pd(w.as_mut_ptr().add(i), e);
                *total = _mm256_add_pd(*total, e);
                *sq = _mm256_add_pd(*sq, _mm256_mul_pd(e, e));
            }
        }
    }
    let mut j = 0;
    // SAFETY (the calls): as in `pass1_avx2`.
    while j + 4 * WAYS <= n4 {
        unsafe { blocks::<WAYS>(j, (res, logw), w, consts, &mut acc) };
        j += 4 * WAYS;
    }
    while j < n4 {
        unsafe { blocks::<1>(j, (res, logw), w, consts, &mut acc) };
        j += 4;
    }
    Pass2 {
        m2: out(acc[0]),
        total: out(acc[1]),
        sq: out(acc[2]),
    }
}
