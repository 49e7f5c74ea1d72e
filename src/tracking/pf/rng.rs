//! The particle filter's random numbers: [`ParticleRng`], eight xoshiro256++ generators
//! advanced in lock-step, and standard normals from them by a branch-free Box-Muller
//! transform in single precision, so that the loops that draw a step's normals vectorise
//! (eight lanes of `f32` to an AVX2 register).

use rand::Rng;

/// Generators advanced together (one SIMD lane each when the loops vectorise).
pub(crate) const LANES: usize = 8;

/// Eight xoshiro256++ generators (Blackman & Vigna, "Scrambled linear pseudorandom number
/// generators", ACM TOMS 47(4), 2021) in structure-of-arrays form, and the normals drawn
/// from them.
///
/// # The generator
///
/// Each lane keeps a 256-bit state `s0..s3` and returns `rotl(s0 + s3, 23) + s0`, then
/// advances by `t = s1 << 17; s2 ^= s0; s3 ^= s1; s1 ^= s2; s0 ^= s3; s2 ^= t;
/// s3 = rotl(s3, 45)` (period `2^256 - 1`, passes BigCrush and PractRand in all 64 bits).
/// The 32 words of state are seeded from the tracker's own ChaCha8 stream
/// ([`crate::tracking::TrackContext::rng_for`]), so the numbers depend on the study's
/// seed, the run and the tracker's name only: bit-identical on any thread and in any shard.
/// (Eight lanes seeded from a cryptographic generator do not overlap in any practical
/// sense: each has a period of `2^256 - 1` and a run draws fewer than `2^30` numbers.)
///
/// # Normals
///
/// Two standard normals from two 32-bit words `a`, `b` (the halves of the generator's
/// 64-bit outputs; Box & Muller 1958), computed in single precision:
///
/// ```text
/// R = sqrt(-2 ln u),   u = (a >> 1) 2^-31 + 2^-32   (rounded to f32: u in [2^-32, 1])
/// (z1, z2) = (R cos phi, R sin phi),   phi uniform on [0, 2 pi)
/// ```
///
/// with `phi` built from `b` without a reduction: `theta = (pi / 4) f(b)` in `[0, pi/4)`
/// (`f`: the top 23 bits of `b` as a fraction in `[0, 1)`), `(c, s) = (cos theta,
/// sin theta)`, swapped if bit 0 of `b` is set (the reflection in the diagonal, covering
/// `[0, pi/2)`), then `c` and `s` negated by bits 1 and 2 (the other quadrants): a point
/// uniform on the unit circle (to 2^-26 rad). `ln u` is `e ln 2 + ln m` with `u = 2^e m`,
/// `m` in `[sqrt(1/2), sqrt 2)`, and `ln m = 2 atanh((m - 1) / (m + 1))` by its series
/// through the 9th power (`|s| <= 0.1716`: first omitted term below `2e-9` of the sum);
/// `sin` and `cos` on `[0, pi/4]` by their Taylor series through the 9th and 10th powers
/// (first omitted terms below `2e-9`). Each normal is within `1e-6 (1 + |z|)` of the exact
/// transform of its two uniforms as single-precision numbers (tested against the
/// double-precision transform), far below anything the filter resolves (its Monte Carlo
/// error at `N` particles is of order `N^-1/2`, 1.6 % at 4096). The uniform `u` lies on
/// the grid of `f32`: relative spacing `2^-24`, so the smallest positive radius is
/// `sqrt(2^-23) = 3.5e-4` (a radius below that has probability `6e-8`), and the smallest
/// `u` is `2^-32`, so `|z| <= 6.66` (the normal's tail beyond has probability `3e-11`). Every operation is a select, not a branch, so the
/// loop vectorises (see [`ParticleRng::fill_normals_generic`]).
#[derive(Debug, Clone)]
pub(crate) struct ParticleRng {
    s: [[u64; LANES]; 4],
    /// Scratch: the 32-bit words a fill of normals transforms.
    words: Vec<u32>,
}

/// `x` in `[1, 2)` from the top 52 bits of `w`, minus one: a fraction in `[0, 1)` with 52
/// random bits.
#[inline(always)]
fn fraction(w: u64) -> f64 {
    f64::from_bits(0x3ff0_0000_0000_0000 | (w >> 12)) - 1.0
}

/// `ln u` for `u` in `(0, 1]` (normal numbers), single precision, branch-free (see
/// [`ParticleRng`]); within a few `f32` ulp of the exact value.
#[inline(always)]
pub(crate) fn ln_unit_f32(u: f32) -> f32 {
    // ln 2 = LN2_HI + LN2_LO: LN2_HI = 355/512 has 9 significant bits, so e LN2_HI is
    // exact for the exponents here (|e| <= 33).
    const LN2_HI: f32 = 355.0 / 512.0;
    const LN2_LO: f32 = -2.121_944_4e-4;
    let bits = u.to_bits();
    let m = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    let big = m > std::f32::consts::SQRT_2;
    let m = if big { 0.5 * m } else { m };
    let e = ((bits >> 23) as i32 - if big { 126 } else { 127 }) as f32;
    let s = (m - 1.0) / (m + 1.0);
    let s2 = s * s;
    // atanh s = s (1 + s^2/3 + s^4/5 + s^6/7 + s^8/9).
    let p = s2 * (1.0 / 9.0) + 1.0 / 7.0;
    let p = s2 * p + 1.0 / 5.0;
    let p = s2 * p + 1.0 / 3.0;
    let p = s2 * p + 1.0;
    let ln_m = 2.0 * s * p;
    e * LN2_HI + (e * LN2_LO + ln_m)
}

/// `(sin t, cos t)` for `t` in `[0, pi/4]`, single precision, by their Taylor series (see
/// [`ParticleRng`]).
#[inline(always)]
pub(crate) fn sin_cos_octant_f32(t: f32) -> (f32, f32) {
    let t2 = t * t;
    let sp = t2 * (1.0 / 362_880.0) + -1.0 / 5040.0;
    let sp = t2 * sp + 1.0 / 120.0;
    let sp = t2 * sp + -1.0 / 6.0;
    let s = t * t2 * sp + t;
    let cp = t2 * (-1.0 / 3_628_800.0) + 1.0 / 40_320.0;
    let cp = t2 * cp + -1.0 / 720.0;
    let cp = t2 * cp + 1.0 / 24.0;
    let c = t2 * t2 * cp + (1.0 - 0.5 * t2);
    (s, c)
}

impl ParticleRng {
    /// The generator seeded with 32 words from `seeder` (a lane whose state came out all
    /// zero, which has probability `2^-256`, is set to a fixed non-zero state).
    pub(crate) fn from_rng<R: Rng + ?Sized>(seeder: &mut R) -> Self {
        let mut s = [[0u64; LANES]; 4];
        for lane in 0..LANES {
            for word in s.iter_mut() {
                word[lane] = seeder.next_u64();
            }
            if (0..4).all(|k| s[k][lane] == 0) {
                s[0][lane] = 1;
            }
        }
        ParticleRng {
            s,
            words: Vec::new(),
        }
    }

    /// The generator with the given lane states (`s[k][lane]`), for tests.
    #[cfg(test)]
    pub(crate) fn from_state(s: [[u64; LANES]; 4]) -> Self {
        ParticleRng {
            s,
            words: Vec::new(),
        }
    }

    /// The next word of every lane.
    #[inline(always)]
    pub(crate) fn next_block(&mut self) -> [u64; LANES] {
        let [s0, s1, s2, s3] = &mut self.s;
        let mut out = [0u64; LANES];
        for l in 0..LANES {
            out[l] = s0[l]
                .wrapping_add(s3[l])
                .rotate_left(23)
                .wrapping_add(s0[l]);
            let t = s1[l] << 17;
            s2[l] ^= s0[l];
            s3[l] ^= s1[l];
            s1[l] ^= s2[l];
            s0[l] ^= s3[l];
            s2[l] ^= t;
            s3[l] = s3[l].rotate_left(45);
        }
        out
    }

    /// `R = sqrt(-2 ln u)` from the 32-bit word `a` (see [`ParticleRng`]).
    #[inline(always)]
    fn radius(a: u32) -> f32 {
        // (a >> 1) < 2^31 converts as a signed integer (one instruction on every SIMD set).
        let u = ((a >> 1) as i32) as f32 * (1.0 / 2_147_483_648.0) + 1.0 / 4_294_967_296.0;
        (-2.0 * ln_unit_f32(u)).sqrt()
    }

    /// The point `(cos phi, sin phi)` uniform on the circle from the 32-bit word `b` (see
    /// [`ParticleRng`]).
    #[inline(always)]
    fn direction(b: u32) -> (f32, f32) {
        let f = f32::from_bits(0x3f80_0000 | (b >> 9)) - 1.0;
        let (s, c) = sin_cos_octant_f32(std::f32::consts::FRAC_PI_4 * f);
        let swap = b & 1 != 0;
        let (c, s) = if swap { (s, c) } else { (c, s) };
        let c = f32::from_bits(c.to_bits() ^ ((b >> 1) & 1) << 31);
        let s = f32::from_bits(s.to_bits() ^ ((b >> 2) & 1) << 31);
        (c, s)
    }

    /// Fills `words` (of even length) with the generator's output as 32-bit halves, low
    /// half first, `LANES` 64-bit words (one per lane) at a time; a partial last block is
    /// drawn whole and cut.
    #[inline(always)]
    fn fill_words(&mut self, words: &mut [u32]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor supports AVX2 (checked just above).
            unsafe { self.fill_words_avx2(words) };
            return;
        }
        self.fill_words_generic(words);
    }

    /// [`ParticleRng::fill_words`] in AVX2 intrinsics: the eight lanes in two registers of
    /// four 64-bit words per state word, the rotations as two shifts and an or (AVX2 has no
    /// 64-bit rotate, and the compiler, left to itself, moves each lane out to a scalar
    /// rotate and back). The same operations on the same lanes as
    /// [`ParticleRng::fill_words_generic`], so the same bits (tested); a 64-bit word stored
    /// little-endian is its low 32-bit half then its high one, the order `fill_words` gives.
    /// An `unsafe fn`: the caller checks that the processor supports AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn fill_words_avx2(&mut self, words: &mut [u32]) {
        use std::arch::x86_64::{
            __m256i, _mm256_add_epi64, _mm256_loadu_si256, _mm256_or_si256, _mm256_setzero_si256,
            _mm256_slli_epi64, _mm256_srli_epi64, _mm256_storeu_si256, _mm256_xor_si256,
        };
        const H: usize = LANES / 4;
        let mut s = [[_mm256_setzero_si256(); H]; 4];
        for (k, word) in self.s.iter().enumerate() {
            for (h, reg) in s[k].iter_mut().enumerate() {
                // SAFETY: `word` holds LANES = 4 H u64 values; an unaligned load of four.
                *reg = unsafe { _mm256_loadu_si256(word.as_ptr().add(4 * h).cast::<__m256i>()) };
            }
        }
        let mut block = [0u64; LANES];
        let mut chunks = words.chunks_exact_mut(2 * LANES);
        let mut step = |out: *mut __m256i| {
            // `h` indexes the four state words' registers and the output together.
            #[allow(clippy::needless_range_loop)]
            for h in 0..H {
                let (s0, s1, s2, s3) = (s[0][h], s[1][h], s[2][h], s[3][h]);
                let x = _mm256_add_epi64(s0, s3);
                let x = _mm256_or_si256(_mm256_slli_epi64::<23>(x), _mm256_srli_epi64::<41>(x));
                let r = _mm256_add_epi64(x, s0);
                // SAFETY: `out` points to LANES u64 (or 2 LANES u32) values; unaligned.
                unsafe { _mm256_storeu_si256(out.add(h), r) };
                let t = _mm256_slli_epi64::<17>(s1);
                let s2 = _mm256_xor_si256(s2, s0);
                let s3 = _mm256_xor_si256(s3, s1);
                let s1 = _mm256_xor_si256(s1, s2);
                let s0 = _mm256_xor_si256(s0, s3);
                let s2 = _mm256_xor_si256(s2, t);
                let s3 = _mm256_or_si256(_mm256_slli_epi64::<45>(s3), _mm256_srli_epi64::<19>(s3));
                (s[0][h], s[1][h], s[2][h], s[3][h]) = (s0, s1, s2, s3);
            }
        };
        for chunk in &mut chunks {
            step(chunk.as_mut_ptr().cast::<__m256i>());
        }
        let rest = chunks.into_remainder();
        if !rest.is_empty() {
            step(block.as_mut_ptr().cast::<__m256i>());
            for (k, pair) in rest.chunks_exact_mut(2).enumerate() {
                pair[0] = block[k] as u32;
                pair[1] = (block[k] >> 32) as u32;
            }
        }
        for (k, word) in self.s.iter_mut().enumerate() {
            for (h, reg) in s[k].iter().enumerate() {
                // SAFETY: as for the load.
                unsafe {
                    _mm256_storeu_si256(word.as_mut_ptr().add(4 * h).cast::<__m256i>(), *reg)
                };
            }
        }
    }

    /// The portable body of [`ParticleRng::fill_words`].
    #[inline(always)]
    pub(crate) fn fill_words_generic(&mut self, words: &mut [u32]) {
        let mut chunks = words.chunks_exact_mut(2 * LANES);
        for chunk in &mut chunks {
            let w = self.next_block();
            for k in 0..LANES {
                chunk[2 * k] = w[k] as u32;
                chunk[2 * k + 1] = (w[k] >> 32) as u32;
            }
        }
        let rest = chunks.into_remainder();
        if !rest.is_empty() {
            let w = self.next_block();
            for (k, pair) in rest.chunks_exact_mut(2).enumerate() {
                pair[0] = w[k] as u32;
                pair[1] = (w[k] >> 32) as u32;
            }
        }
    }

    /// Fills `buf` with independent standard normals.
    ///
    /// On x86-64 processors with AVX2 the same code is compiled a second time with AVX2
    /// enabled (eight floats per register instead of four) and chosen at run time. The
    /// numbers are the same bits either way: the code uses only integer operations and
    /// correctly rounded IEEE operations on separate lanes (Rust never fuses a multiply and
    /// an add, and no sum is reassociated), whatever the vector width (tested).
    pub(crate) fn fill_normals(&mut self, buf: &mut [f32]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor supports AVX2 (checked just above).
            unsafe { self.fill_normals_avx2(buf) };
            return;
        }
        self.fill_normals_generic(buf);
    }

    /// [`ParticleRng::fill_normals`] compiled with AVX2 (an `unsafe fn`: the caller checks
    /// that the processor supports AVX2).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn fill_normals_avx2(&mut self, buf: &mut [f32]) {
        self.fill_normals_generic(buf);
    }

    /// The portable body of [`ParticleRng::fill_normals`]: in two passes over the buffer
    /// (the words, then the transform, [`ParticleRng::transform`]: AVX2 intrinsics where
    /// the processor has them, else a short loop that the compiler vectorises).
    /// With `m = ceil(len / 2)` pairs, pair `i` takes the 32-bit words `i` and `m + i` and
    /// gives the normals `i` and `m + i` (the last one dropped for an odd length).
    #[inline(always)]
    pub(crate) fn fill_normals_generic(&mut self, buf: &mut [f32]) {
        let m = buf.len().div_ceil(2);
        let mut words = std::mem::take(&mut self.words);
        words.resize(2 * m, 0);
        self.fill_words(&mut words);
        let (a, b) = words.split_at(m);
        let (z0, z1) = buf.split_at_mut(m);
        // For an odd length the last pair's second normal has no place in `z1`.
        let full = z1.len();
        Self::transform(&a[..full], &b[..full], &mut z0[..full], z1);
        if full < m {
            z0[full] = Self::radius(a[full]) * Self::direction(b[full]).0;
        }
        self.words = words;
    }

    /// The normals of the pairs `(a[i], b[i])` into `z0[i]` (`R cos phi`) and `z1[i]`
    /// (`R sin phi`), for `i` below the shortest length: with AVX2 intrinsics where the
    /// processor has them (`rng_avx2.rs`, then [`ParticleRng::transform_portable`] for the
    /// last few pairs), else [`ParticleRng::transform_portable`]. The same bits either way.
    #[inline(always)]
    fn transform(a: &[u32], b: &[u32], z0: &mut [f32], z1: &mut [f32]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor supports AVX2 (checked just above).
            let done = unsafe { super::rng_avx2::transform_avx2(a, b, z0, z1) };
            let (a, b) = (&a[done..], &b[done..]);
            Self::transform_portable(a, b, &mut z0[done..], &mut z1[done..]);
            return;
        }
        Self::transform_portable(a, b, z0, z1);
    }

    /// The portable [`ParticleRng::transform`]: a loop that the compiler vectorises.
    #[inline(always)]
    pub(crate) fn transform_portable(a: &[u32], b: &[u32], z0: &mut [f32], z1: &mut [f32]) {
        let it = z0.iter_mut().zip(z1.iter_mut());
        for ((z0, z1), (&a, &b)) in it.zip(a.iter().zip(b)) {
            let r = Self::radius(a);
            let (c, s) = Self::direction(b);
            *z0 = r * c;
            *z1 = r * s;
        }
    }

    /// A uniform number in `[0, 1)` (52 random bits; lane 0 of the next block).
    pub(crate) fn uniform(&mut self) -> f64 {
        fraction(self.next_block()[0])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// The reference implementation's first outputs from the state `{1, 2, 3, 4}` (the
    /// test vector `rand_xoshiro` checks against the authors' C code), in every lane.
    #[test]
    fn xoshiro256pp_matches_the_reference_outputs() {
        let mut g = ParticleRng::from_state([[1; LANES], [2; LANES], [3; LANES], [4; LANES]]);
        let want: [u64; 6] = [
            41_943_041,
            58_720_359,
            3_588_806_011_781_223,
            3_591_011_842_654_386,
            9_228_616_714_210_784_205,
            9_973_669_472_204_895_162,
        ];
        for w in want {
            assert_eq!(g.next_block(), [w; LANES]);
        }
    }

    /// The AVX2 fill of 32-bit words gives the portable fill's words and leaves the same
    /// state, for whole blocks, a partial last block and none.
    #[test]
    fn avx2_words_match_the_portable_ones() {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            let mut seeder = rand_chacha::ChaCha8Rng::seed_from_u64(7);
            let g = ParticleRng::from_rng(&mut seeder);
            for len in [0usize, 2, 14, 16, 18, 30, 4096, 4098] {
                let (mut a, mut b) = (g.clone(), g.clone());
                let (mut wa, mut wb) = (vec![0u32; len], vec![1u32; len]);
                a.fill_words_generic(&mut wa);
                // SAFETY: the processor supports AVX2 (checked above).
                unsafe { b.fill_words_avx2(&mut wb) };
                assert_eq!(wa, wb, "len {len}");
                assert_eq!(a.s, b.s, "state after len {len}");
                assert_eq!(a.next_block(), b.next_block());
            }
        }
    }

    /// The AVX2 transform (where the processor has it) gives the portable loop's normals
    /// bit for bit: over random words, the words at the ends of the uniform's range (0, 1,
    /// the largest) and every combination of the direction's low bits (swap and signs),
    /// for lengths that leave every remainder of the interleaved registers.
    #[test]
    fn avx2_transform_gives_the_same_bits_as_the_portable_one() {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            let mut g = ParticleRng::from_rng(&mut rand_chacha::ChaCha8Rng::seed_from_u64(3));
            let n = 1 << 14;
            let mut words = vec![0u32; 2 * n];
            g.fill_words_generic(&mut words);
            let (a, b) = words.split_at_mut(n);
            let specials = [
                0u32,
                1,
                2,
                3,
                u32::MAX,
                u32::MAX - 1,
                1 << 31,
                (1 << 31) - 1,
            ];
            for (k, &s) in specials.iter().enumerate() {
                for low in 0..8u32 {
                    a[8 * k + low as usize] = s;
                    b[8 * k + low as usize] = (s & !7) | low;
                    b[100 + 8 * k + low as usize] = s;
                }
            }
            for len in [
                0usize, 1, 7, 8, 15, 16, 17, 31, 32, 33, 63, 64, 65, 127, 128, 129, 1000, n,
            ] {
                let (mut p0, mut p1) = (vec![0.0f32; len], vec![0.0f32; len]);
                let (mut q0, mut q1) = (vec![1.0f32; len], vec![1.0f32; len]);
                ParticleRng::transform_portable(&a[..len], &b[..len], &mut p0, &mut p1);
                // SAFETY: the processor supports AVX2 (checked above).
                let done = unsafe {
                    super::super::rng_avx2::transform_avx2(&a[..len], &b[..len], &mut q0, &mut q1)
                };
                assert_eq!(done, len / 64 * 64);
                let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&p0[..done]), bits(&q0[..done]), "len {len}");
                assert_eq!(bits(&p1[..done]), bits(&q1[..done]), "len {len}");
                ParticleRng::transform(&a[..len], &b[..len], &mut q0, &mut q1);
                assert_eq!(bits(&p0), bits(&q0), "len {len}");
                assert_eq!(bits(&p1), bits(&q1), "len {len}");
            }
        }
    }

    /// The single-precision `ln` and `sin`/`cos` against the standard library's
    /// double-precision ones: within a few `f32` ulp (`2^-23 = 1.2e-7`).
    #[test]
    fn ln_and_sin_cos_match_std() {
        let mut worst_ln = 0.0f64;
        for i in 1..=400_000u64 {
            // Arguments over the whole range of u: 2^-32 .. 1.
            let u = ((i as f64 / 400_000.0).powi(60) as f32).max(2f32.powi(-32));
            let want = f64::from(u).ln();
            let e = (f64::from(ln_unit_f32(u)) - want).abs() / want.abs().max(1.0);
            worst_ln = worst_ln.max(e);
        }
        assert_eq!(ln_unit_f32(1.0), 0.0);
        assert!(worst_ln < 3e-7, "ln: worst {worst_ln:e}");
        let mut worst = 0.0f64;
        for i in 0..=100_000 {
            let t = std::f32::consts::FRAC_PI_4 * i as f32 / 100_000.0;
            let (s, c) = sin_cos_octant_f32(t);
            let t = f64::from(t);
            worst = worst
                .max((f64::from(s) - t.sin()).abs())
                .max((f64::from(c) - t.cos()).abs());
        }
        assert!(worst < 2e-7, "sin/cos: worst {worst:e}");
    }

    /// Every normal within `1e-6 (1 + |z|)` of the double-precision Box-Muller transform of
    /// the same two single-precision uniforms (the bound the documentation states), over
    /// 2^20 normals.
    #[test]
    fn normals_match_the_double_precision_transform() {
        let mut g = ParticleRng::from_rng(&mut rand_chacha::ChaCha8Rng::seed_from_u64(9));
        let mut words = g.clone();
        let n = 1usize << 20;
        let m = n / 2;
        let mut z = vec![0.0f32; n];
        g.fill_normals(&mut z);
        let mut w = vec![0u32; 2 * m];
        words.fill_words(&mut w);
        let (wa, wb) = w.split_at(m);
        let mut worst = 0.0f64;
        for i in 0..m {
            // The uniform as the transform takes it: rounded to single precision.
            let u = ((wa[i] >> 1) as f32 * (1.0 / 2_147_483_648.0) + 1.0 / 4_294_967_296.0) as f64;
            let r = (-2.0 * u.ln()).sqrt();
            let b = wb[i];
            let mut phi = std::f64::consts::FRAC_PI_4 * f64::from(b >> 9) / 8_388_608.0;
            if b & 1 != 0 {
                phi = std::f64::consts::FRAC_PI_2 - phi;
            }
            let (mut s, mut c) = phi.sin_cos();
            if b & 2 != 0 {
                c = -c;
            }
            if b & 4 != 0 {
                s = -s;
            }
            for (got, want) in [(z[i], r * c), (z[m + i], r * s)] {
                worst = worst.max((f64::from(got) - want).abs() / (1.0 + want.abs()));
            }
        }
        assert!(worst < 1e-6, "worst {worst:e}");
    }

    /// 2^20 normals against N(0, 1): the mean, variance and fourth moment within 5 of
    /// their standard errors (1/sqrt(n), sqrt(2/n), sqrt(96/n)), the Kolmogorov-Smirnov
    /// statistic below its 0.1 % critical value 1.95/sqrt(n), and the lag-one correlation
    /// of the sequence (the buffer order the filter uses) within 5/sqrt(n) of zero.
    #[test]
    fn normals_are_standard_normal() {
        let n = 1usize << 20;
        let mut g = ParticleRng::from_rng(&mut rand_chacha::ChaCha8Rng::seed_from_u64(7));
        let mut z32 = vec![0.0f32; n + 3];
        g.fill_normals(&mut z32);
        let z: Vec<f64> = z32[..n].iter().map(|&v| f64::from(v)).collect();
        let nf = n as f64;
        let m1 = z.iter().sum::<f64>() / nf;
        let m2 = z.iter().map(|v| v * v).sum::<f64>() / nf;
        let m4 = z.iter().map(|v| v.powi(4)).sum::<f64>() / nf;
        assert!(m1.abs() < 5.0 / nf.sqrt(), "mean {m1}");
        assert!((m2 - 1.0).abs() < 5.0 * (2.0 / nf).sqrt(), "variance {m2}");
        assert!(
            (m4 - 3.0).abs() < 5.0 * (96.0 / nf).sqrt(),
            "fourth moment {m4}"
        );
        let lag1 = z.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / nf;
        assert!(lag1.abs() < 5.0 / nf.sqrt(), "lag-one correlation {lag1}");
        let normal = statrs::distribution::Normal::new(0.0, 1.0).unwrap();
        use statrs::distribution::ContinuousCDF;
        let mut s = z.clone();
        s.sort_by(f64::total_cmp);
        let ks = s
            .iter()
            .enumerate()
            .map(|(i, &v)| {
                let f = normal.cdf(v);
                (f - i as f64 / nf)
                    .abs()
                    .max(((i + 1) as f64 / nf - f).abs())
            })
            .fold(0.0, f64::max);
        assert!(ks < 1.95 / nf.sqrt(), "KS statistic {ks}");
        assert!(z.iter().all(|v| v.abs() <= 6.67));
        let u = g.uniform();
        assert!((0.0..1.0).contains(&u));
    }
}
