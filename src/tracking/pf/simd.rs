//! The run-time choice of the particle filter's AVX2 builds: the whole step compiled a
//! second time with AVX2 enabled ([`ParticleCloud::step_bearing`]), and the one loop that
//! the compiler does not vectorise well by itself, the moment sums, written with AVX2
//! intrinsics ([`moment_sums`]). Every path gives the same bits as the portable one: the
//! operations are the same correctly rounded IEEE operations on the same lanes in the same
//! order (no multiply is fused with an add, no sum reassociated), whatever the vector width
//! (tested in `tests.rs`).

use nalgebra::Vector2;

use crate::error::Result;

use super::super::filter::Innovation;
use super::super::ncv::NearlyConstantVelocity;
use super::super::state::GaussianState;
use super::PfConfig;
use super::cloud::ParticleCloud;
use super::rng::ParticleRng;

/// The sums behind the weighted moments, four interleaved partial sums each: with the
/// offsets `d = (x - o_x, y - o_y, vx - o_vx, vy - o_vy)` of particle `i = 4j + l`, lane `l`
/// of row `k` accumulates, in particle order, `w d_k` for `k < 4` and then `w d_a d_b` for
/// the pairs `a <= b` in the order `(0,0), (0,1), (0,2), (0,3), (1,1), (1,2), (1,3), (2,2),
/// (2,3), (3,3)` (each product formed as `(w d_a) d_b`). The caller adds the lanes.
pub(crate) fn moment_sums(cols: [&[f64]; 4], w: &[f64], o: [f64; 4]) -> [[f64; 4]; 14] {
    let n = w.len();
    assert!(cols.iter().all(|c| c.len() == n));
    let n4 = n / 4 * 4;
    let mut acc = [[0.0f64; 4]; 14];
    #[cfg(target_arch = "x86_64")]
    let done = if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor supports AVX2 (checked just above); the columns have
        // `n >= n4` elements (asserted above).
        unsafe { moment_sums_avx2(cols, w, o, n4, &mut acc) };
        n4
    } else {
        0
    };
    #[cfg(not(target_arch = "x86_64"))]
    let done = 0;
    for i in done..n {
        let d = [
            cols[0][i] - o[0],
            cols[1][i] - o[1],
            cols[2][i] - o[2],
            cols[3][i] - o[3],
        ];
        add_particle(&mut acc, i % 4, d, w[i]);
    }
    acc
}

/// The normalisation of the weights fused with the moment sums (the third pass of
/// [`ParticleCloud::update_bearing`]): for every particle `w <- w inv`, `logw <- logw -
/// shift`, then the terms of [`moment_sums`] with the new weight, and, when `cums` is given,
/// the cumulative sums of the new weights into it (`cums[i] = w_0 + .. + w_i`, added in
/// that order, as systematic resampling adds them). Returns the moment sums (all particles)
/// and the four-lane partial sums of `w^2` over the first `4 floor(n / 4)` particles (the
/// caller adds the remainder's, as `dot` in `cloud.rs` does). The same bits as the separate
/// loops, with or without AVX2.
pub(crate) fn scale_and_moment_sums(
    cols: [&[f64]; 4],
    w: &mut [f64],
    logw: &mut [f64],
    (inv, shift): (f64, f64),
    o: [f64; 4],
    mut cums: Option<&mut [f64]>,
) -> ([[f64; 4]; 14], [f64; 4]) {
    let n = w.len();
    assert!(cols.iter().all(|c| c.len() == n) && logw.len() == n);
    assert!(cums.as_ref().is_none_or(|c| c.len() == n));
    let n4 = n / 4 * 4;
    let mut acc = [[0.0f64; 4]; 14];
    let mut sq = [0.0f64; 4];
    let mut cum = 0.0;
    #[cfg(target_arch = "x86_64")]
    let done = if std::arch::is_x86_feature_detected!("avx2") {
        let sums = (&mut acc, &mut sq);
        // SAFETY: the processor supports AVX2 (checked just above); the columns, `w`,
        // `logw` and the cumulative sums have `n >= n4` elements (asserted above).
        cum = unsafe {
            match cums.as_mut() {
                Some(c) => scale_and_moment_sums_avx2::<true>(
                    cols,
                    (w, logw),
                    (inv, shift),
                    o,
                    n4,
                    sums,
                    c.as_mut_ptr(),
                ),
                None => scale_and_moment_sums_avx2::<false>(
                    cols,
                    (w, logw),
                    (inv, shift),
                    o,
                    n4,
                    sums,
                    std::ptr::null_mut(),
                ),
            }
        };
        n4
    } else {
        0
    };
    #[cfg(not(target_arch = "x86_64"))]
    let done = 0;
    for i in done..n {
        w[i] *= inv;
        logw[i] -= shift;
        if let Some(c) = cums.as_mut() {
            cum += w[i];
            c[i] = cum;
        }
        if i < n4 {
            sq[i % 4] += w[i] * w[i];
        }
        let d = [
            cols[0][i] - o[0],
            cols[1][i] - o[1],
            cols[2][i] - o[2],
            cols[3][i] - o[3],
        ];
        add_particle(&mut acc, i % 4, d, w[i]);
    }
    (acc, sq)
}

/// The first `n4` particles of [`scale_and_moment_sums`] with AVX2 (as
/// [`moment_sums_avx2`], one register per row), and with `CUM` the cumulative sums of the
/// new weights into `cums` (one by one, the same additions in the same order); returns the
/// last of them (zero without `CUM`).
///
/// # Safety
/// The processor must support AVX2, and every column, `w` and `logw` (and with `CUM`,
/// `cums`) must have at least `n4` elements, `n4` a multiple of 4.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn scale_and_moment_sums_avx2<const CUM: bool>(
    cols: [&[f64]; 4],
    (w, logw): (&mut [f64], &mut [f64]),
    (inv, shift): (f64, f64),
    o: [f64; 4],
    n4: usize,
    (out, sq): (&mut [[f64; 4]; 14], &mut [f64; 4]),
    cums: *mut f64,
) -> f64 {
    use std::arch::x86_64::{
        __m256d, _mm_add_sd, _mm_cvtsd_f64, _mm_setzero_pd, _mm_unpackhi_pd, _mm_unpacklo_pd,
        _mm256_add_pd, _mm256_castpd256_pd128, _mm256_extractf128_pd, _mm256_loadu_pd,
        _mm256_mul_pd, _mm256_set_m128d, _mm256_set1_pd, _mm256_setzero_pd, _mm256_storeu_pd,
        _mm256_sub_pd,
    };
    // SAFETY (the whole body): AVX2 is available (the caller's promise), and every load and
    // store touches four elements at `j < n4 <= len`.
    unsafe {
        let ov: [__m256d; 4] = std::array::from_fn(|k| _mm256_set1_pd(o[k]));
        let (invv, shiftv) = (_mm256_set1_pd(inv), _mm256_set1_pd(shift));
        let mut acc = [_mm256_setzero_pd(); 14];
        let mut sqv = _mm256_setzero_pd();
        let mut cum = _mm_setzero_pd();
        let mut j = 0;
        while j < n4 {
            let wv = _mm256_mul_pd(_mm256_loadu_pd(w.as_ptr().add(j)), invv);
            _mm256_storeu_pd(w.as_mut_ptr().add(j), wv);
            if CUM {
                // `cum += w` particle by particle.
                let (lo, hi) = (_mm256_castpd256_pd128(wv), _mm256_extractf128_pd::<1>(wv));
                let c0 = _mm_add_sd(cum, lo);
                let c1 = _mm_add_sd(c0, _mm_unpackhi_pd(lo, lo));
                let c2 = _mm_add_sd(c1, hi);
                cum = _mm_add_sd(c2, _mm_unpackhi_pd(hi, hi));
                let cv = _mm256_set_m128d(_mm_unpacklo_pd(c2, cum), _mm_unpacklo_pd(c0, c1));
                _mm256_storeu_pd(cums.add(j), cv);
            }
            let lv = _mm256_sub_pd(_mm256_loadu_pd(logw.as_ptr().add(j)), shiftv);
            _mm256_storeu_pd(logw.as_mut_ptr().add(j), lv);
            sqv = _mm256_add_pd(sqv, _mm256_mul_pd(wv, wv));
            let d: [__m256d; 4] = std::array::from_fn(|k| {
                _mm256_sub_pd(_mm256_loadu_pd(cols[k].as_ptr().add(j)), ov[k])
            });
            let wd: [__m256d; 4] = std::array::from_fn(|k| _mm256_mul_pd(wv, d[k]));
            for k in 0..4 {
                acc[k] = _mm256_add_pd(acc[k], wd[k]);
            }
            let mut k = 4;
            for (a, &wa) in wd.iter().enumerate() {
                for &db in &d[a..] {
                    acc[k] = _mm256_add_pd(acc[k], _mm256_mul_pd(wa, db));
                    k += 1;
                }
            }
            j += 4;
        }
        for (row, v) in out.iter_mut().zip(acc) {
            _mm256_storeu_pd(row.as_mut_ptr(), v);
        }
        _mm256_storeu_pd(sq.as_mut_ptr(), sqv);
        _mm_cvtsd_f64(cum)
    }
}

/// Adds one particle's terms to lane `l` (see [`moment_sums`]).
#[inline(always)]
fn add_particle(acc: &mut [[f64; 4]; 14], l: usize, d: [f64; 4], w: f64) {
    let wd = [w * d[0], w * d[1], w * d[2], w * d[3]];
    for k in 0..4 {
        acc[k][l] += wd[k];
    }
    let mut k = 4;
    for (a, &wa) in wd.iter().enumerate() {
        for &db in &d[a..] {
            acc[k][l] += wa * db;
            k += 1;
        }
    }
}

/// The first `n4` particles of [`moment_sums`] with AVX2 (one register per row: lane `l`
/// of the register is lane `l` of the row).
///
/// # Safety
/// The processor must support AVX2, and every column and `w` must have at least `n4`
/// elements, `n4` a multiple of 4.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn moment_sums_avx2(
    cols: [&[f64]; 4],
    w: &[f64],
    o: [f64; 4],
    n4: usize,
    out: &mut [[f64; 4]; 14],
) {
    use std::arch::x86_64::{
        __m256d, _mm256_add_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_set1_pd, _mm256_setzero_pd,
        _mm256_storeu_pd, _mm256_sub_pd,
    };
    // SAFETY (the whole body): AVX2 is available (the caller's promise), and every load
    // reads four elements at `j < n4 <= len`.
    unsafe {
        let ov: [__m256d; 4] = std::array::from_fn(|k| _mm256_set1_pd(o[k]));
        let mut acc = [_mm256_setzero_pd(); 14];
        let mut j = 0;
        while j < n4 {
            let wv = _mm256_loadu_pd(w.as_ptr().add(j));
            let d: [__m256d; 4] = std::array::from_fn(|k| {
                _mm256_sub_pd(_mm256_loadu_pd(cols[k].as_ptr().add(j)), ov[k])
            });
            let wd: [__m256d; 4] = std::array::from_fn(|k| _mm256_mul_pd(wv, d[k]));
            for k in 0..4 {
                acc[k] = _mm256_add_pd(acc[k], wd[k]);
            }
            let mut k = 4;
            for (a, &wa) in wd.iter().enumerate() {
                for &db in &d[a..] {
                    acc[k] = _mm256_add_pd(acc[k], _mm256_mul_pd(wa, db));
                    k += 1;
                }
            }
            j += 4;
        }
        for (row, v) in out.iter_mut().zip(acc) {
            _mm256_storeu_pd(row.as_mut_ptr(), v);
        }
    }
}

/// The portable [`moment_sums`], for the tests: the scalar loop over every particle.
#[cfg(test)]
pub(crate) fn moment_sums_portable(cols: [&[f64]; 4], w: &[f64], o: [f64; 4]) -> [[f64; 4]; 14] {
    let mut acc = [[0.0f64; 4]; 14];
    for i in 0..w.len() {
        let d: [f64; 4] = std::array::from_fn(|k| cols[k][i] - o[k]);
        add_particle(&mut acc, i % 4, d, w[i]);
    }
    acc
}

impl ParticleCloud {
    /// One update of the filter with the bearing `z` taken at `sensor` (noise `sd`) after
    /// `dt`: propagate, weight, normalise, summarise, and resample and regularise when due
    /// (steps 1 to 5 of [`super::ParticleFilter`]). Returns the innovation and the summary.
    ///
    /// On x86-64 processors with AVX2 the same code is compiled a second time with AVX2
    /// enabled (four doubles per register instead of two) and chosen at run time. The
    /// results are the same bits either way: the loops use integer operations and
    /// correctly rounded IEEE operations on separate lanes only (Rust never fuses a
    /// multiply and an add, and no sum is reassociated), whatever the vector width
    /// (tested).
    pub(crate) fn step_bearing(
        &mut self,
        config: &PfConfig,
        motion: &NearlyConstantVelocity,
        dt: f64,
        (z, sensor, sd): (f64, &Vector2<f64>, f64),
        rng: &mut ParticleRng,
    ) -> Result<(Innovation<1>, GaussianState)> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor supports AVX2 (checked just above).
            return unsafe { self.step_bearing_avx2(config, motion, dt, (z, sensor, sd), rng) };
        }
        self.step_bearing_generic(config, motion, dt, (z, sensor, sd), rng)
    }

    /// [`ParticleCloud::step_bearing`] compiled with AVX2 (an `unsafe fn`: the caller
    /// checks that the processor supports AVX2).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn step_bearing_avx2(
        &mut self,
        config: &PfConfig,
        motion: &NearlyConstantVelocity,
        dt: f64,
        bearing: (f64, &Vector2<f64>, f64),
        rng: &mut ParticleRng,
    ) -> Result<(Innovation<1>, GaussianState)> {
        self.step_bearing_generic(config, motion, dt, bearing, rng)
    }
}
