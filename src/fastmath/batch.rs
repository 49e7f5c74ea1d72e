//! [`atan2`] over slices, four lanes at a time with AVX2 when the processor has it (checked
//! at run time), for the GS-CKF's cubature points.
//!
//! The AVX2 lanes perform exactly the IEEE operations of the scalar [`atan2`], in the same
//! order: the same two divisions (`t = min / max`, then `(sqrt 3 t - 1) / (sqrt 3 + t)`),
//! the same Horner chain in `u^2` (a multiply then an add at each step, never fused), the
//! same final subtractions from `pi/2` and `pi`; the scalar branches become selects between
//! both sides, each computed with the scalar's operations. Every lane therefore has the
//! scalar's bits. A lane the scalar hands to the standard library (an infinity, a NaN, or
//! both arguments zero) is recomputed with the standard library. The portable loop
//! ([`atan2_many_portable`]) is the scalar function; `tests` checks the two paths bit for
//! bit.

use super::atan2;

/// `out[i] = atan2(y[i], x[i])` ([`atan2`], bit for bit) for `i` below the shortest of the
/// three lengths; four lanes at a time with AVX2 when the processor supports it.
#[inline]
pub fn atan2_many(y: &[f64], x: &[f64], out: &mut [f64]) {
    let n = out.len().min(y.len()).min(x.len());
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor supports AVX2 (checked just above).
        unsafe { atan2_many_avx2(&y[..n], &x[..n], &mut out[..n]) };
        return;
    }
    atan2_many_portable(&y[..n], &x[..n], &mut out[..n]);
}

/// The portable path of [`atan2_many`]: the scalar [`atan2`] element by element (over the
/// shortest of the three lengths).
pub fn atan2_many_portable(y: &[f64], x: &[f64], out: &mut [f64]) {
    for ((o, &yi), &xi) in out.iter_mut().zip(y).zip(x) {
        *o = atan2(yi, xi);
    }
}

/// [`atan2_many`] with AVX2: full groups of four loaded directly, a last partial group
/// by masked loads and store, its dead lanes computing `atan2(0, 1)`.
///
/// # Safety
/// The processor must support AVX2; `y`, `x` and `out` must have the same length.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn atan2_many_avx2(y: &[f64], x: &[f64], out: &mut [f64]) {
    use std::arch::x86_64::{_mm256_loadu_pd, _mm256_storeu_pd};
    let n = out.len();
    let mut i = 0;
    // SAFETY (the loop): each load and store touches four elements at `i + 4 <= n`, and
    // the three slices have length `n` (the caller's promise); AVX2 is available.
    while i + 4 <= n {
        unsafe {
            let yv = _mm256_loadu_pd(y.as_ptr().add(i));
            let xv = _mm256_loadu_pd(x.as_ptr().add(i));
            _mm256_storeu_pd(out.as_mut_ptr().add(i), atan2_x4(yv, xv));
        }
        i += 4;
    }
    if i < n {
        use std::arch::x86_64::{
            _mm256_blendv_pd, _mm256_castsi256_pd, _mm256_cmpgt_epi64, _mm256_maskload_pd,
            _mm256_maskstore_pd, _mm256_set1_epi64x, _mm256_set1_pd, _mm256_setr_epi64x,
        };
        // The `rest < 4` live lanes by masked loads and store (which touch no element
        // beyond the slices); the others hold `atan2(0, 1)`.
        let rest = (n - i) as i64;
        let live = _mm256_cmpgt_epi64(_mm256_set1_epi64x(rest), _mm256_setr_epi64x(0, 1, 2, 3));
        // SAFETY: the masked loads and store touch only the lanes `i + l < n` (`l < rest`)
        // of the three slices of length `n`; AVX2 is available.
        unsafe {
            let yv = _mm256_maskload_pd(y.as_ptr().add(i), live);
            let xv = _mm256_blendv_pd(
                _mm256_set1_pd(1.0),
                _mm256_maskload_pd(x.as_ptr().add(i), live),
                _mm256_castsi256_pd(live),
            );
            _mm256_maskstore_pd(out.as_mut_ptr().add(i), live, atan2_x4(yv, xv));
        }
    }
}

/// Four lanes of [`atan2`] (module documentation).
///
/// # Safety
/// The processor must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn atan2_x4(
    y: std::arch::x86_64::__m256d,
    x: std::arch::x86_64::__m256d,
) -> std::arch::x86_64::__m256d {
    use super::{ATAN_HORNER, ATAN_SQRT3 as SQRT3, ATAN_TAN_PI_12 as TAN_PI_12};
    use std::arch::x86_64::{
        _CMP_EQ_OQ, _CMP_GT_OQ, _CMP_LT_OQ, _mm256_add_pd, _mm256_and_pd, _mm256_andnot_pd,
        _mm256_blendv_pd, _mm256_cmp_pd, _mm256_div_pd, _mm256_movemask_pd, _mm256_mul_pd,
        _mm256_or_pd, _mm256_set1_pd, _mm256_setzero_pd, _mm256_storeu_pd, _mm256_sub_pd,
        _mm256_xor_pd,
    };
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_6, PI};
    let sign = _mm256_set1_pd(-0.0);
    let zero = _mm256_setzero_pd();
    let ax = _mm256_andnot_pd(sign, x);
    let ay = _mm256_andnot_pd(sign, y);
    // The scalar's fallback: not both finite (NaN compares false), or both zero.
    let inf = _mm256_set1_pd(f64::INFINITY);
    let finite = _mm256_and_pd(
        _mm256_cmp_pd::<_CMP_LT_OQ>(ax, inf),
        _mm256_cmp_pd::<_CMP_LT_OQ>(ay, inf),
    );
    let both_zero = _mm256_and_pd(
        _mm256_cmp_pd::<_CMP_EQ_OQ>(ax, zero),
        _mm256_cmp_pd::<_CMP_EQ_OQ>(ay, zero),
    );
    let special = _mm256_movemask_pd(_mm256_or_pd(
        _mm256_andnot_pd(finite, _mm256_set1_pd(f64::from_bits(u64::MAX))),
        both_zero,
    ));
    // t = swap ? ax / ay : ay / ax, as one division of the selected operands.
    let swap = _mm256_cmp_pd::<_CMP_GT_OQ>(ay, ax);
    let t = _mm256_div_pd(
        _mm256_blendv_pd(ay, ax, swap),
        _mm256_blendv_pd(ax, ay, swap),
    );
    let s3 = _mm256_set1_pd(SQRT3);
    let big = _mm256_cmp_pd::<_CMP_GT_OQ>(t, _mm256_set1_pd(TAN_PI_12));
    let ub = _mm256_div_pd(
        _mm256_sub_pd(_mm256_mul_pd(t, s3), _mm256_set1_pd(1.0)),
        _mm256_add_pd(t, s3),
    );
    let u = _mm256_blendv_pd(t, ub, big);
    // base = pi/6 where big, +0.0 elsewhere (the scalar's two constants).
    let base = _mm256_and_pd(big, _mm256_set1_pd(FRAC_PI_6));
    let u2 = _mm256_mul_pd(u, u);
    // The scalar's Horner chain: p = 1/25, then p = (+/-1/(2k+1)) + u^2 p for k = 11..0.
    let mut p = _mm256_set1_pd(ATAN_HORNER[0]);
    for &c in &ATAN_HORNER[1..] {
        p = _mm256_add_pd(_mm256_set1_pd(c), _mm256_mul_pd(u2, p));
    }
    let mut a = _mm256_add_pd(base, _mm256_mul_pd(u, p));
    a = _mm256_blendv_pd(a, _mm256_sub_pd(_mm256_set1_pd(FRAC_PI_2), a), swap);
    let neg_x = _mm256_cmp_pd::<_CMP_LT_OQ>(x, zero);
    a = _mm256_blendv_pd(a, _mm256_sub_pd(_mm256_set1_pd(PI), a), neg_x);
    // -a where y's sign bit is set: the negation flips the sign bit.
    a = _mm256_xor_pd(a, _mm256_and_pd(y, sign));
    if special != 0 {
        let (mut ab, mut yb, mut xb) = ([0.0; 4], [0.0; 4], [0.0; 4]);
        // SAFETY: the stores write the four elements of local arrays.
        unsafe {
            _mm256_storeu_pd(ab.as_mut_ptr(), a);
            _mm256_storeu_pd(yb.as_mut_ptr(), y);
            _mm256_storeu_pd(xb.as_mut_ptr(), x);
        }
        for l in 0..4 {
            if special & (1 << l) != 0 {
                ab[l] = yb[l].atan2(xb[l]);
            }
        }
        // SAFETY: the load reads the four elements of a local array.
        return unsafe { std::arch::x86_64::_mm256_loadu_pd(ab.as_ptr()) };
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic generator of awkward arguments: every octant and both branches of
    /// the reduction, magnitudes over many decades, signed zeros, subnormals, infinities
    /// and NaN, values on and next to the branch points (`|y| = |x|`, `t = tan(pi/12)`).
    fn arguments() -> (Vec<f64>, Vec<f64>) {
        let mut ys = Vec::new();
        let mut xs = Vec::new();
        let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        };
        for i in 0..200_000 {
            let ang = (next() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 * std::f64::consts::PI;
            let r = 10f64.powf(((i % 61) as f64 - 30.0) / 3.0);
            ys.push(r * ang.sin());
            xs.push(r * ang.cos());
        }
        let specials = crate::fastmath::atan2_specials();
        for &a in &specials {
            for &b in &specials {
                ys.push(a);
                xs.push(b);
            }
        }
        // Random bit patterns (any sign, exponent or NaN payload).
        for _ in 0..20_000 {
            ys.push(f64::from_bits(next()));
            xs.push(f64::from_bits(next()));
        }
        (ys, xs)
    }

    #[test]
    fn batch_matches_scalar_bit_for_bit() {
        let (ys, xs) = arguments();
        // Every length modulo 4 (the padded last group), at every offset.
        for cut in [ys.len(), ys.len() - 1, ys.len() - 2, ys.len() - 3, 9, 1, 0] {
            let mut fast = vec![0.0; cut];
            let mut slow = vec![0.0; cut];
            atan2_many(&ys[..cut], &xs[..cut], &mut fast);
            atan2_many_portable(&ys[..cut], &xs[..cut], &mut slow);
            for i in 0..cut {
                let want = atan2(ys[i], xs[i]);
                assert!(
                    fast[i].to_bits() == want.to_bits() && slow[i].to_bits() == want.to_bits(),
                    "atan2({:e}, {:e}): batch {:e}, portable {:e}, scalar {:e}",
                    ys[i],
                    xs[i],
                    fast[i],
                    slow[i],
                    want
                );
            }
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx2_lanes_match_scalar_bit_for_bit() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        let (ys, xs) = arguments();
        let mut out = vec![0.0; ys.len()];
        // SAFETY: AVX2 is available (checked above); the slices have the same length.
        unsafe { atan2_many_avx2(&ys, &xs, &mut out) };
        let mismatches = (0..ys.len())
            .filter(|&i| out[i].to_bits() != atan2(ys[i], xs[i]).to_bits())
            .count();
        assert_eq!(mismatches, 0);
    }

    #[test]
    fn shortest_length_is_used() {
        let mut out = [7.0; 3];
        atan2_many(&[1.0, 1.0], &[1.0, 1.0, 1.0], &mut out);
        assert_eq!(out[0].to_bits(), atan2(1.0, 1.0).to_bits());
        assert_eq!(out[2], 7.0);
    }
}
