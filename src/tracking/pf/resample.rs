//! Systematic resampling of the [`super::ParticleFilter`]'s particle set (step 5 of its
//! algorithm), without a data-dependent branch and without a read-modify-write chain
//! through memory.

use super::cloud::ParticleCloud;
use super::rng::ParticleRng;

impl ParticleCloud {
    /// Systematic resampling (Kitagawa 1996): one uniform `u0 ~ U[0, 1/N)`; the `k`-th new
    /// particle is the first `j` whose cumulative weight `C_j` exceeds `u0 + k/N`. Every
    /// particle is copied `floor(N w^j)` or `ceil(N w^j)` times. Weights become `1/N`.
    ///
    /// Without a data-dependent branch: the copies of particle `j` end at
    /// `e_j = ceil(N C_j - N u0)` (clamped to `[0, N]`: the number of `k >= 0` with
    /// `u0 + k/N < C_j`), so the `k`-th new particle is `J_k = #{j : e_j <= k}`. The
    /// weights are non-negative, so `C_j`, and with it `e_j`, never decreases with `j`
    /// (every step from `C_j` to `e_j` is a monotone rounding or clamp): the `j` with
    /// `e_j <= k` are the first `J_k`, and `J_k = max {j + 1 : e_j <= k}` (0 if there is
    /// none). So the first loop only stores `marks[e_j] = j + 1` (the last store to an
    /// entry, that of the largest `j`, stays), and the second takes the running maximum of
    /// `marks`: the counts `#{j : e_j = e}` summed in a running sum (the form this replaces,
    /// kept in the tests as the reference) give the same `J_k`, but their increments of
    /// `marks[e_j]` chain through memory whenever consecutive particles share an `e_j`
    /// (every particle of negligible weight does).
    ///
    /// `cums_ready`: the normalisation (pass 3 of [`ParticleCloud::update_bearing`]) stored
    /// the cumulative weights `C_j` in `scratch[0]` (the same sums); the ends are then
    /// computed from them without the chain of additions, four at a time ([`mark_ends`]).
    #[inline(always)]
    pub(crate) fn resample_systematic(&mut self, rng: &mut ParticleRng, cums_ready: bool) {
        let n = self.len();
        let nf = n as f64;
        let shift = rng.uniform();
        let marks = &mut self.marks[..=n];
        marks.fill(0);
        if cums_ready {
            mark_ends(&self.scratch[0][..n], shift, marks);
        } else {
            let mut cum = 0.0;
            // `j + 1 <= n < 2^32` (the particle count is bounded far below).
            for (j, &w) in (1u32..).zip(&self.w[..n]) {
                cum += w;
                // e <= n always (the `min` only lets the compiler drop the bounds check).
                marks[(end_of(cum, nf, shift) as usize).min(n)] = j;
            }
        }
        self.copy_marked();
        self.take_copies_with_equal_weights();
    }

    /// The copies of resampling: new particle `k` is old particle `min(J_k, N - 1)`,
    /// `J_k = max_{e <= k} marks[e]` (see [`ParticleCloud::resample_systematic`]): with
    /// AVX2 intrinsics where the processor has them (`copy_marked_avx2`, four at a time),
    /// then the portable loop for the rest.
    #[inline(always)]
    fn copy_marked(&mut self) {
        let n = self.len();
        let [sx, sy, svx, svy] = &mut self.scratch;
        let (x, y, vx, vy) = (&self.x[..n], &self.y[..n], &self.vx[..n], &self.vy[..n]);
        let marks = &self.marks[..n];
        #[cfg(target_arch = "x86_64")]
        let (mut j, done) = if std::arch::is_x86_feature_detected!("avx2") && n < 1 << 31 {
            let dst = [&mut sx[..n], &mut sy[..n], &mut svx[..n], &mut svy[..n]];
            // SAFETY: the processor supports AVX2 (checked just above); every slice has `n`
            // elements, `n < 2^31`.
            unsafe { copy_marked_avx2(marks, [x, y, vx, vy], dst) }
        } else {
            (0, 0)
        };
        #[cfg(not(target_arch = "x86_64"))]
        let (mut j, done) = (0usize, 0usize);
        let last = n - 1;
        let it = marks[done..]
            .iter()
            .zip(sx[done..n].iter_mut().zip(&mut sy[done..n]))
            .zip(svx[done..n].iter_mut().zip(&mut svy[done..n]));
        for ((&m, (a, b)), (c, d)) in it {
            j = j.max(m as usize);
            let i = j.min(last);
            *a = x[i];
            *b = y[i];
            *c = vx[i];
            *d = vy[i];
        }
    }

    /// The end of resampling: the copies made in `scratch` become the particles, each of
    /// weight `1/N`.
    #[inline(always)]
    fn take_copies_with_equal_weights(&mut self) {
        let nf = self.len() as f64;
        let [sx, sy, svx, svy] = &mut self.scratch;
        std::mem::swap(&mut self.x, sx);
        std::mem::swap(&mut self.y, sy);
        std::mem::swap(&mut self.vx, svx);
        std::mem::swap(&mut self.vy, svy);
        self.w.fill(1.0 / nf);
        self.logw.fill(-nf.ln());
        self.ess = nf;
    }

    /// The reference form of [`ParticleCloud::resample_systematic`] for the tests: the
    /// counts `marks[e] = #{j : e_j = e}` and their running sum.
    #[cfg(test)]
    pub(crate) fn resample_systematic_by_counts(&mut self, rng: &mut ParticleRng) {
        let n = self.len();
        let nf = n as f64;
        let shift = rng.uniform();
        let marks = &mut self.marks[..=n];
        marks.fill(0);
        let mut cum = 0.0;
        for &w in &self.w[..n] {
            cum += w;
            marks[(end_of(cum, nf, shift) as usize).min(n)] += 1;
        }
        let mut j = 0usize;
        let [sx, sy, svx, svy] = &mut self.scratch;
        for k in 0..n {
            j += marks[k] as usize;
            let i = j.min(n - 1);
            (sx[k], sy[k], svx[k], svy[k]) = (self.x[i], self.y[i], self.vx[i], self.vy[i]);
        }
        self.take_copies_with_equal_weights();
    }
}

/// A particle's end `e_j = ceil(clamp(C_j N - u0, 0, N))` in systematic resampling, from its
/// cumulative weight `cum`, `nf = N` and the shift `u0` ([`ParticleCloud::resample_systematic`]):
/// the truncation, plus one if it was inexact.
#[inline(always)]
fn end_of(cum: f64, nf: f64, shift: f64) -> u32 {
    let y = (cum * nf - shift).clamp(0.0, nf);
    let t = y as u32;
    t + u32::from((t as f64) < y)
}

/// `marks[e_j] = j + 1` for every particle `j` (in order: a later particle's mark replaces
/// an earlier one's), `e_j = end_of(cums[j], N, shift)` with `N = cums.len()` and `marks`
/// of `N + 1` entries: the first loop of [`ParticleCloud::resample_systematic`] from
/// cumulative weights already summed. With AVX2 intrinsics where the processor has them
/// (`mark_ends_avx2`, four ends at a time, then this loop for the last few), the same marks.
pub(super) fn mark_ends(cums: &[f64], shift: f64, marks: &mut [u32]) {
    let n = cums.len();
    if marks.len() != n + 1 {
        return;
    }
    #[cfg(target_arch = "x86_64")]
    let done = if std::arch::is_x86_feature_detected!("avx2") && n < 1 << 31 {
        // SAFETY: the processor supports AVX2 (checked just above), `marks` has `n + 1`
        // entries (checked above) and `n < 2^31`.
        unsafe { mark_ends_avx2(cums, shift, marks) }
    } else {
        0
    };
    #[cfg(not(target_arch = "x86_64"))]
    let done = 0;
    mark_ends_portable(cums, shift, marks, done);
}

/// The portable [`mark_ends`] from particle `from` on.
#[inline(always)]
pub(super) fn mark_ends_portable(cums: &[f64], shift: f64, marks: &mut [u32], from: usize) {
    let n = cums.len();
    let nf = n as f64;
    // `j + 1 <= n < 2^32` (the particle count is bounded far below).
    for (j, &c) in (from..n).zip(&cums[from..]) {
        // e <= n always (the `min` only lets the compiler drop the bounds check).
        marks[(end_of(c, nf, shift) as usize).min(n)] = j as u32 + 1;
    }
}

/// The first `4 floor(N / 4)` particles of [`mark_ends`] with AVX2: `y = min(N, max(0,
/// C N - u0))` (MAXPD(0, x) is `x < 0 ? 0 : x` and MINPD(N, x) `x > N ? N : x`: the clamp's
/// order and its NaN, which is then zeroed as the conversion to an integer does), its
/// truncation `t` (exact: `0 <= y <= N < 2^31`), and `t + 1` where `t < y`, formed exactly
/// in double precision: the values of `end_of`. Returns the number of particles done.
///
/// # Safety
/// The processor must support AVX2, `marks` must have `cums.len() + 1` entries and
/// `cums.len() < 2^31`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn mark_ends_avx2(cums: &[f64], shift: f64, marks: &mut [u32]) -> usize {
    use std::arch::x86_64::{
        _CMP_LT_OQ, _CMP_ORD_Q, _mm_cvtsi128_si32, _mm_extract_epi32, _mm_min_epi32,
        _mm_set1_epi32, _mm256_add_pd, _mm256_and_pd, _mm256_cmp_pd, _mm256_cvtepi32_pd,
        _mm256_cvttpd_epi32, _mm256_loadu_pd, _mm256_max_pd, _mm256_min_pd, _mm256_mul_pd,
        _mm256_set1_pd, _mm256_setzero_pd, _mm256_sub_pd,
    };
    let n = cums.len();
    let n4 = n / 4 * 4;
    let nf = n as f64;
    let (nfv, u0v, one) = (
        _mm256_set1_pd(nf),
        _mm256_set1_pd(shift),
        _mm256_set1_pd(1.0),
    );
    let nv = _mm_set1_epi32(n as i32);
    let p = marks.as_mut_ptr();
    let mut j = 0;
    while j < n4 {
        // SAFETY: four loads at `j < n4 <= n`; every store is at an index `<= n` (the
        // `min` with `n`), and `marks` has `n + 1` entries (the caller's promise).
        unsafe {
            let y = _mm256_sub_pd(
                _mm256_mul_pd(_mm256_loadu_pd(cums.as_ptr().add(j)), nfv),
                u0v,
            );
            let y = _mm256_min_pd(nfv, _mm256_max_pd(_mm256_setzero_pd(), y));
            let y = _mm256_and_pd(_mm256_cmp_pd::<_CMP_ORD_Q>(y, y), y);
            let t = _mm256_cvtepi32_pd(_mm256_cvttpd_epi32(y));
            let up = _mm256_and_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(t, y), one);
            let e = _mm_min_epi32(_mm256_cvttpd_epi32(_mm256_add_pd(t, up)), nv);
            let k = j as u32;
            *p.add(_mm_cvtsi128_si32(e) as u32 as usize) = k + 1;
            *p.add(_mm_extract_epi32::<1>(e) as u32 as usize) = k + 2;
            *p.add(_mm_extract_epi32::<2>(e) as u32 as usize) = k + 3;
            *p.add(_mm_extract_epi32::<3>(e) as u32 as usize) = k + 4;
        }
        j += 4;
    }
    n4
}

/// The first `4 floor(N / 4)` copies of [`ParticleCloud::copy_marked`] with AVX2, `N =
/// marks.len()`: the running maximum `J_k` four marks at a time (within the four by two
/// shifted maxima, then with the last maximum so far: the same maxima of the same unsigned
/// integers), `min(J_k, N - 1)`, and each column's four entries gathered into one register
/// and stored together. Returns `J` after the last copy done and the number done.
///
/// # Safety
/// The processor must support AVX2; every slice must have `N` elements, `1 <= N < 2^31`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn copy_marked_avx2(
    marks: &[u32],
    src: [&[f64]; 4],
    mut dst: [&mut [f64]; 4],
) -> (usize, usize) {
    use std::arch::x86_64::{
        __m128i, _mm_cvtsi128_si32, _mm_extract_epi32, _mm_load_sd, _mm_loadh_pd, _mm_loadu_si128,
        _mm_max_epu32, _mm_min_epu32, _mm_set1_epi32, _mm_setzero_si128, _mm_shuffle_epi32,
        _mm_slli_si128, _mm256_set_m128d, _mm256_storeu_pd,
    };
    let n = marks.len();
    let n4 = n / 4 * 4;
    let lastv = _mm_set1_epi32((n - 1) as i32);
    let mut carry = _mm_setzero_si128();
    let mut k = 0;
    while k < n4 {
        // SAFETY: the loads of marks and the stores touch four elements at `k < n4 <= n`;
        // every gathered index is at most `N - 1` (the `min`), in every column of `N`.
        unsafe {
            let m = _mm_loadu_si128(marks.as_ptr().add(k).cast::<__m128i>());
            let m = _mm_max_epu32(m, _mm_slli_si128::<4>(m));
            let m = _mm_max_epu32(m, _mm_slli_si128::<8>(m));
            let m = _mm_max_epu32(m, carry);
            carry = _mm_shuffle_epi32::<0xff>(m);
            let idx = _mm_min_epu32(m, lastv);
            let i = [
                _mm_cvtsi128_si32(idx) as u32 as usize,
                _mm_extract_epi32::<1>(idx) as u32 as usize,
                _mm_extract_epi32::<2>(idx) as u32 as usize,
                _mm_extract_epi32::<3>(idx) as u32 as usize,
            ];
            for (s, d) in src.iter().zip(dst.iter_mut()) {
                let p = s.as_ptr();
                let lo = _mm_loadh_pd(_mm_load_sd(p.add(i[0])), p.add(i[1]));
                let hi = _mm_loadh_pd(_mm_load_sd(p.add(i[2])), p.add(i[3]));
                _mm256_storeu_pd(d.as_mut_ptr().add(k), _mm256_set_m128d(hi, lo));
            }
        }
        k += 4;
    }
    (_mm_cvtsi128_si32(carry) as u32 as usize, n4)
}
