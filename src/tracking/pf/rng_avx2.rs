//! The Box-Muller transform of [`super::rng::ParticleRng`] (32-bit words to standard normals)
//! written with AVX2 intrinsics: eight pairs per register, eight registers interleaved
//! instruction by instruction.
//!
//! The compiler vectorises the portable loop eight lanes wide by itself, but it emits the
//! transform of one register as one long dependency chain (the logarithm's division, its
//! polynomial, the square root, then the products), so the processor's schedulers hold the
//! operations of little more than one register at a time and wait on that chain. Here the
//! chains of eight registers are interleaved, step by step. Every value is the same
//! correctly rounded IEEE single-precision operation on the same operands, lane for lane,
//! in the same order as [`super::rng::ln_unit_f32`], [`super::rng::sin_cos_octant_f32`]
//! and the radius and direction of `rng.rs` (no multiply fused with an add, no constant
//! rounded differently: each constant is the same `f32` expression), so the normals are the
//! same bits as the portable loop's (tested: see
//! `avx2_transform_gives_the_same_bits_as_the_portable_one` in `rng.rs`).

use std::arch::x86_64::{
    __m256i, _CMP_GT_OQ, _mm256_add_epi32, _mm256_add_ps, _mm256_and_si256, _mm256_blendv_ps,
    _mm256_castps_si256, _mm256_castsi256_ps, _mm256_cmp_ps, _mm256_cvtepi32_ps, _mm256_div_ps,
    _mm256_loadu_si256, _mm256_mul_ps, _mm256_or_si256, _mm256_set1_epi32, _mm256_set1_ps,
    _mm256_slli_epi32, _mm256_sqrt_ps, _mm256_srli_epi32, _mm256_storeu_ps, _mm256_sub_epi32,
    _mm256_sub_ps, _mm256_xor_si256,
};

/// Registers transformed together (interleaved).
const WAYS: usize = 8;

/// `[f(0), .., f(WAYS - 1)]`.
#[inline(always)]
fn each<T, F: FnMut(usize) -> T>(f: F) -> [T; WAYS] {
    std::array::from_fn(f)
}

/// The normals of the pairs `(a[i], b[i])`, `i < 8 WAYS floor(len / (8 WAYS))`, into
/// `z0[i]` (`R cos phi`) and `z1[i]` (`R sin phi`); returns the number of pairs done (the
/// caller transforms the rest). The same bits as the portable loop of
/// [`super::rng::ParticleRng::fill_normals_generic`].
///
/// # Safety
/// The processor must support AVX2.
#[target_feature(enable = "avx2")]
pub(super) unsafe fn transform_avx2(a: &[u32], b: &[u32], z0: &mut [f32], z1: &mut [f32]) -> usize {
    let len = a.len().min(b.len()).min(z0.len()).min(z1.len());
    let step = 8 * WAYS;
    let done = len / step * step;
    let f = _mm256_set1_ps;
    let i = _mm256_set1_epi32;
    let mut j = 0;
    while j < done {
        // SAFETY: AVX2 is available (the caller's promise); every load and store touches
        // eight elements at `j + 8 w < done <= len`.
        unsafe {
            let av: [__m256i; WAYS] =
                each(|w| _mm256_loadu_si256(a.as_ptr().add(j + 8 * w).cast::<__m256i>()));
            let bv: [__m256i; WAYS] =
                each(|w| _mm256_loadu_si256(b.as_ptr().add(j + 8 * w).cast::<__m256i>()));
            // radius: u = (a >> 1) 2^-31 + 2^-32, then ln u (ln_unit_f32).
            let u = each(|w| {
                let t = _mm256_cvtepi32_ps(_mm256_srli_epi32::<1>(av[w]));
                _mm256_add_ps(
                    _mm256_mul_ps(t, f(1.0 / 2_147_483_648.0)),
                    f(1.0 / 4_294_967_296.0),
                )
            });
            let bits = each(|w| _mm256_castps_si256(u[w]));
            let m = each(|w| {
                _mm256_castsi256_ps(_mm256_or_si256(
                    _mm256_and_si256(bits[w], i(0x007f_ffff)),
                    i(0x3f80_0000),
                ))
            });
            let big = each(|w| _mm256_cmp_ps::<_CMP_GT_OQ>(m[w], f(std::f32::consts::SQRT_2)));
            let m = each(|w| _mm256_blendv_ps(m[w], _mm256_mul_ps(f(0.5), m[w]), big[w]));
            // (bits >> 23) - (big ? 126 : 127): the mask is -1 where big.
            let e = each(|w| {
                _mm256_cvtepi32_ps(_mm256_sub_epi32(
                    _mm256_srli_epi32::<23>(bits[w]),
                    _mm256_add_epi32(i(127), _mm256_castps_si256(big[w])),
                ))
            });
            let s =
                each(|w| _mm256_div_ps(_mm256_sub_ps(m[w], f(1.0)), _mm256_add_ps(m[w], f(1.0))));
            let s2 = each(|w| _mm256_mul_ps(s[w], s[w]));
            let p = each(|w| _mm256_add_ps(_mm256_mul_ps(s2[w], f(1.0 / 9.0)), f(1.0 / 7.0)));
            let p = each(|w| _mm256_add_ps(_mm256_mul_ps(s2[w], p[w]), f(1.0 / 5.0)));
            let p = each(|w| _mm256_add_ps(_mm256_mul_ps(s2[w], p[w]), f(1.0 / 3.0)));
            let p = each(|w| _mm256_add_ps(_mm256_mul_ps(s2[w], p[w]), f(1.0)));
            let ln_m = each(|w| _mm256_mul_ps(_mm256_mul_ps(f(2.0), s[w]), p[w]));
            let ln = each(|w| {
                _mm256_add_ps(
                    _mm256_mul_ps(e[w], f(LN2_HI)),
                    _mm256_add_ps(_mm256_mul_ps(e[w], f(LN2_LO)), ln_m[w]),
                )
            });
            let r = each(|w| _mm256_sqrt_ps(_mm256_mul_ps(f(-2.0), ln[w])));
            // direction: theta = (pi / 4) f(b), its sine and cosine (sin_cos_octant_f32).
            let t = each(|w| {
                // f(b) = (1 + k 2^-23) - 1 = k 2^-23 exactly (k = b >> 9 < 2^23), and
                // (pi/4) (k 2^-23) rounds as k ((pi/4) 2^-23) does (a power-of-two scale,
                // far from the subnormals): one conversion and one product.
                let k = _mm256_cvtepi32_ps(_mm256_srli_epi32::<9>(bv[w]));
                _mm256_mul_ps(k, f(std::f32::consts::FRAC_PI_4 / 8_388_608.0))
            });
            let t2 = each(|w| _mm256_mul_ps(t[w], t[w]));
            let sp =
                each(|w| _mm256_add_ps(_mm256_mul_ps(t2[w], f(1.0 / 362_880.0)), f(-1.0 / 5040.0)));
            let cp = each(|w| {
                _mm256_add_ps(
                    _mm256_mul_ps(t2[w], f(-1.0 / 3_628_800.0)),
                    f(1.0 / 40_320.0),
                )
            });
            let sp = each(|w| _mm256_add_ps(_mm256_mul_ps(t2[w], sp[w]), f(1.0 / 120.0)));
            let cp = each(|w| _mm256_add_ps(_mm256_mul_ps(t2[w], cp[w]), f(-1.0 / 720.0)));
            let sp = each(|w| _mm256_add_ps(_mm256_mul_ps(t2[w], sp[w]), f(-1.0 / 6.0)));
            let cp = each(|w| _mm256_add_ps(_mm256_mul_ps(t2[w], cp[w]), f(1.0 / 24.0)));
            let sn =
                each(|w| _mm256_add_ps(_mm256_mul_ps(_mm256_mul_ps(t[w], t2[w]), sp[w]), t[w]));
            let cs = each(|w| {
                _mm256_add_ps(
                    _mm256_mul_ps(_mm256_mul_ps(t2[w], t2[w]), cp[w]),
                    _mm256_sub_ps(f(1.0), _mm256_mul_ps(f(0.5), t2[w])),
                )
            });
            // Bit 0 swaps cosine and sine; bits 1 and 2 flip their signs.
            // BLENDVPS reads only the sign bit of the mask: bit 0 shifted there.
            let swap = each(|w| _mm256_castsi256_ps(_mm256_slli_epi32::<31>(bv[w])));
            let c = each(|w| _mm256_blendv_ps(cs[w], sn[w], swap[w]));
            let sv = each(|w| _mm256_blendv_ps(sn[w], cs[w], swap[w]));
            let c = each(|w| {
                let flip = _mm256_slli_epi32::<31>(_mm256_srli_epi32::<1>(bv[w]));
                _mm256_castsi256_ps(_mm256_xor_si256(_mm256_castps_si256(c[w]), flip))
            });
            let sv = each(|w| {
                let flip = _mm256_slli_epi32::<31>(_mm256_srli_epi32::<2>(bv[w]));
                _mm256_castsi256_ps(_mm256_xor_si256(_mm256_castps_si256(sv[w]), flip))
            });
            for w in 0..WAYS {
                _mm256_storeu_ps(z0.as_mut_ptr().add(j + 8 * w), _mm256_mul_ps(r[w], c[w]));
                _mm256_storeu_ps(z1.as_mut_ptr().add(j + 8 * w), _mm256_mul_ps(r[w], sv[w]));
            }
        }
        j += step;
    }
    done
}

/// `ln 2`'s high part in [`super::rng::ln_unit_f32`] (the same constant).
const LN2_HI: f32 = 355.0 / 512.0;
/// `ln 2`'s low part in [`super::rng::ln_unit_f32`] (the same constant).
const LN2_LO: f32 = -2.121_944_4e-4;
