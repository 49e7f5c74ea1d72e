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
    #[inline(always)]
    pub(crate) fn resample_systematic(&mut self, rng: &mut ParticleRng) {
        let n = self.len();
        let nf = n as f64;
        let step = 1.0 / nf;
        let shift = rng.uniform();
        let marks = &mut self.marks[..=n];
        marks.fill(0);
        let mut cum = 0.0;
        // `j + 1 <= n < 2^32` (the particle count is bounded far below).
        for (j, &w) in (1u32..).zip(&self.w[..n]) {
            cum += w;
            // e <= n always (the `min` only lets the compiler drop the bounds check).
            marks[(end_of(cum, nf, shift) as usize).min(n)] = j;
        }
        self.copy_marked();
        self.w.fill(step);
        self.logw.fill(-nf.ln());
        self.ess = nf;
    }

    /// The copies of resampling: new particle `k` is old particle `min(J_k, N - 1)`,
    /// `J_k = max_{e <= k} marks[e]` (see [`ParticleCloud::resample_systematic`]).
    #[inline(always)]
    fn copy_marked(&mut self) {
        let n = self.len();
        let [sx, sy, svx, svy] = &mut self.scratch;
        let (x, y, vx, vy) = (&self.x[..n], &self.y[..n], &self.vx[..n], &self.vy[..n]);
        let mut j = 0usize;
        let last = n - 1;
        let it = self.marks[..n]
            .iter()
            .zip(sx[..n].iter_mut().zip(&mut sy[..n]))
            .zip(svx[..n].iter_mut().zip(&mut svy[..n]));
        for ((&m, (a, b)), (c, d)) in it {
            j = j.max(m as usize);
            let i = j.min(last);
            *a = x[i];
            *b = y[i];
            *c = vx[i];
            *d = vy[i];
        }
        std::mem::swap(&mut self.x, sx);
        std::mem::swap(&mut self.y, sy);
        std::mem::swap(&mut self.vx, svx);
        std::mem::swap(&mut self.vy, svy);
    }

    /// The reference form of [`ParticleCloud::resample_systematic`] for the tests: the
    /// counts `marks[e] = #{j : e_j = e}` and their running sum.
    #[cfg(test)]
    pub(crate) fn resample_systematic_by_counts(&mut self, rng: &mut ParticleRng) {
        let n = self.len();
        let nf = n as f64;
        let step = 1.0 / nf;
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
        std::mem::swap(&mut self.x, sx);
        std::mem::swap(&mut self.y, sy);
        std::mem::swap(&mut self.vx, svx);
        std::mem::swap(&mut self.vy, svy);
        self.w.fill(step);
        self.logw.fill(-nf.ln());
        self.ess = nf;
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
