//! The bearing update of the [`super::ParticleFilter`] (steps 2 to 4 of its algorithm:
//! weight, normalise, summarise) in three passes over the particles instead of eleven:
//!
//! 1. the residuals `nu^i`, their weighted sum (the innovation's mean), the log-weight
//!    update, the largest log-weight and the finiteness check;
//! 2. the weighted squared deviations of the residuals (the innovation's variance, under
//!    the predicted weights) and the exponentials of the shifted log-weights with their sum
//!    (and the sum of their squares, which predicts whether the step resamples);
//! 3. the normalisation of the weights and log-weights, the sum of the squared weights (the
//!    ESS) and the moment sums of the summary ([`super::simd::scale_and_moment_sums`]), and,
//!    when the step is predicted to resample, the cumulative sums of the weights that the
//!    resampling needs (their chain of additions, one particle after the other, then runs
//!    beside the moment sums instead of alone in the resampling's loop).
//!
//! Every sum keeps the lanes and the order of the separate loops of `cloud.rs` (four
//! interleaved partial sums over the particles in blocks of four, the remainder after
//! them), and every value is the same correctly rounded operation on the same operands, so
//! the update gives the same bits as the separate passes (passes 1 and 2 run with AVX2
//! intrinsics where the processor has them, `fused_avx2.rs`, the same bits again) (tested against them: see
//! `fused_update_gives_the_same_bits_as_the_separate_passes` in `tests.rs`). What it saves
//! is the memory traffic: at 4096 particles the particle set and its buffers (about
//! 400 kB) do not fit the first-level cache, so every pass over them is a sweep of the
//! second-level cache.

use nalgebra::Vector2;

use crate::error::{Error, Result};

use super::super::filter::Innovation;
use super::super::state::GaussianState;
use super::PfConfig;
use super::cloud::{ParticleCloud, atan2_lane, exp_neg};
use super::rng::ParticleRng;

/// Particles per tile of the first two passes (a multiple of four; 4 kB per array).
const TILE: usize = 512;

/// The four-lane results of pass 1 over the first `4 floor(n / 4)` particles: the
/// partial sums of `w nu` (the innovation's mean), the running maxima of the updated
/// log-weights and the partial sums of `logw - logw` (zero exactly when every log-weight is
/// finite: `+0` for a finite one, NaN for an infinite one or a NaN; a subtraction rather than
/// the product `logw 0`, which competes with the other products for the multipliers).
#[derive(Debug, Clone, Copy)]
pub(super) struct Pass1 {
    pub(super) m1: [f64; 4],
    pub(super) mx: [f64; 4],
    pub(super) fin: [f64; 4],
}

/// The four-lane results of pass 2 over the first `4 floor(n / 4)` particles: the partial
/// sums of `w (nu - m1)^2` (predicted weights), of the new weights `exp(logw - max)` and of
/// their squares (which only predict whether the step resamples: see
/// [`ParticleCloud::update_bearing`]).
#[derive(Debug, Clone, Copy)]
pub(super) struct Pass2 {
    pub(super) m2: [f64; 4],
    pub(super) total: [f64; 4],
    pub(super) sq: [f64; 4],
}

/// Pass 1 over the first `n4` particles (`n4` a multiple of four): `res <- nu` (the
/// residual of the bearing with unit vector `u = (ux, uy)` from the sensor `s`),
/// `logw <- logw + k nu^2`, and the sums of [`Pass1`]. With AVX2 intrinsics where the
/// processor has them ([`super::fused_avx2::pass1_avx2`]), else [`pass1_portable`]: the
/// same bits.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn pass1(
    (x, y, w): (&[f64], &[f64], &[f64]),
    logw: &mut [f64],
    res: &mut [f64],
    s: (f64, f64),
    u: (f64, f64),
    k: f64,
    n4: usize,
) -> Pass1 {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor supports AVX2 (checked just above); the lengths are
        // asserted inside.
        return unsafe { super::fused_avx2::pass1_avx2(x, y, w, logw, res, s, u, k, n4) };
    }
    pass1_portable((x, y, w), logw, res, s, u, k, n4)
}

/// Pass 2 over the first `n4` particles: the sums of [`Pass2`], and `w <- exp(logw -
/// max)` (after its use in the first sum). AVX2 or portable as [`pass1`].
#[inline(always)]
pub(super) fn pass2(
    res: &[f64],
    logw: &[f64],
    w: &mut [f64],
    m1: f64,
    max: f64,
    n4: usize,
) -> Pass2 {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: as in `pass1`.
        return unsafe { super::fused_avx2::pass2_avx2(res, logw, w, m1, max, n4) };
    }
    pass2_portable(res, logw, w, m1, max, n4)
}

/// The portable [`pass1`]: tiles of `TILE` particles (a multiple of four, so every
/// particle keeps its lane), each tile through plain loops that vectorise, while the
/// tile's data stays in the first-level cache.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn pass1_portable(
    (x, y, w): (&[f64], &[f64], &[f64]),
    logw: &mut [f64],
    res: &mut [f64],
    (sx, sy): (f64, f64),
    (ux, uy): (f64, f64),
    k: f64,
    n4: usize,
) -> Pass1 {
    let mut m1 = [0.0f64; 4];
    let mut mx = [f64::NEG_INFINITY; 4];
    let mut fin = [0.0f64; 4];
    let mut t0 = 0;
    while t0 < n4 {
        let t1 = (t0 + TILE).min(n4);
        let res = &mut res[t0..t1];
        let (x, y) = (&x[t0..t1], &y[t0..t1]);
        for ((r, x), y) in res.iter_mut().zip(x).zip(y) {
            let dx = x - sx;
            let dy = y - sy;
            // z - atan2(dy, dx), wrapped: the angle from d to u.
            *r = atan2_lane(dx * uy - dy * ux, dx * ux + dy * uy);
        }
        let w = &w[t0..t1];
        for (a, b) in res.chunks_exact(4).zip(w.chunks_exact(4)) {
            for q in 0..4 {
                m1[q] += a[q] * b[q];
            }
        }
        let logw = &mut logw[t0..t1];
        for (l, r) in logw.iter_mut().zip(res.iter()) {
            *l += k * r * r;
        }
        for c in logw.chunks_exact(4) {
            for q in 0..4 {
                mx[q] = if c[q] > mx[q] { c[q] } else { mx[q] };
                fin[q] += zero_if_finite(c[q]);
            }
        }
        t0 = t1;
    }
    Pass1 { m1, mx, fin }
}

/// The portable [`pass2`] (tiles as [`pass1_portable`]).
#[inline(always)]
pub(super) fn pass2_portable(
    res: &[f64],
    logw: &[f64],
    w: &mut [f64],
    m1: f64,
    max: f64,
    n4: usize,
) -> Pass2 {
    let mut m2 = [0.0f64; 4];
    let mut total = [0.0f64; 4];
    let mut sq = [0.0f64; 4];
    let mut t0 = 0;
    while t0 < n4 {
        let t1 = (t0 + TILE).min(n4);
        let (r, l) = (&res[t0..t1], &logw[t0..t1]);
        let w = &mut w[t0..t1];
        for (a, b) in r.chunks_exact(4).zip(w.chunks_exact(4)) {
            for q in 0..4 {
                let d = a[q] - m1;
                m2[q] += b[q] * d * d;
            }
        }
        for (w, l) in w.iter_mut().zip(l) {
            *w = exp_neg(l - max);
        }
        for c in w.chunks_exact(4) {
            for q in 0..4 {
                total[q] += c[q];
                sq[q] += c[q] * c[q];
            }
        }
        t0 = t1;
    }
    Pass2 { m2, total, sq }
}

/// `x - x`: `+0` for a finite `x`, NaN for an infinite one or a NaN (the terms of pass 1's
/// finiteness sums, [`Pass1`]).
#[inline(always)]
#[allow(clippy::eq_op)]
fn zero_if_finite(x: f64) -> f64 {
    x - x
}

/// `(a0 + a1) + (a2 + a3)`: the lanes of a four-lane partial sum, as `cloud.rs` adds them.
#[inline(always)]
fn lanes(a: [f64; 4]) -> f64 {
    (a[0] + a[1]) + (a[2] + a[3])
}

impl ParticleCloud {
    /// Steps 2 to 5 of the algorithm of [`super::ParticleFilter`] for the bearing `z`
    /// taken at `sensor` (noise `sd`): weight, normalise, summarise, and resample and
    /// regularise if the ESS is below the threshold. Returns the innovation (from the
    /// predicted-measurement moments) and the summary. The same bits as
    /// [`ParticleCloud::weight_bearing`] followed by [`ParticleCloud::finish_update`], with
    /// the same errors in the same order.
    #[inline(always)]
    pub(crate) fn update_bearing(
        &mut self,
        config: &PfConfig,
        (z, sensor, sd): (f64, &Vector2<f64>, f64),
        rng: &mut ParticleRng,
    ) -> Result<(Innovation<1>, GaussianState)> {
        if !(z.is_finite() && sd.is_finite() && sd > 0.0) {
            return Err(Error::NonFinite {
                context: "particle filter: bearing or its noise".to_string(),
            });
        }
        let (uy, ux) = crate::fastmath::sin_cos(z);
        let (sx, sy) = (sensor.x, sensor.y);
        let k = -0.5 / (sd * sd);
        let n = self.len();
        let n4 = n / 4 * 4;

        // Pass 1: residuals, their weighted sum, log-weights, their maximum and finiteness
        // (the first `n4` particles in `pass1`, the remainder here); pass 2 (after the
        // remainder's sums): the residuals' weighted squared deviations (predicted
        // weights), then the weights' exponentials and their sum.
        let (res, logw) = (&mut self.scratch[0], &mut self.logw);
        let p1 = pass1(
            (&self.x, &self.y, &self.w),
            logw,
            res,
            (sx, sy),
            (ux, uy),
            k,
            n4,
        );
        let (m1, mx, fin) = (p1.m1, p1.mx, p1.fin);
        let mut fin_tail = 0.0;
        for i in n4..n {
            let dx = self.x[i] - sx;
            let dy = self.y[i] - sy;
            let r = atan2_lane(dx * uy - dy * ux, dx * ux + dy * uy);
            self.scratch[0][i] = r;
            self.logw[i] += k * r * r;
            fin_tail += zero_if_finite(self.logw[i]);
        }
        let res = &self.scratch[0];
        let m1 = lanes(m1)
            + res[n4..]
                .iter()
                .zip(&self.w[n4..])
                .map(|(x, y)| x * y)
                .sum::<f64>();
        let max = self.logw[n4..]
            .iter()
            .fold(mx[0].max(mx[1]).max(mx[2].max(mx[3])), |a, &b| a.max(b));
        let finite = lanes(fin) + fin_tail == 0.0;

        let m2_tail: f64 = res[n4..]
            .iter()
            .zip(&self.w[n4..])
            .map(|(x, y)| y * (x - m1) * (x - m1))
            .sum();
        let p2 = pass2(res, &self.logw, &mut self.w, m1, max, n4);
        let (m2, total, sq2) = (p2.m2, p2.total, p2.sq);
        for i in n4..n {
            self.w[i] = exp_neg(self.logw[i] - max);
        }
        let m2 = lanes(m2) + m2_tail;
        let s = m2 + sd * sd;
        let nis = m1 * m1 / s;
        if !(nis.is_finite() && s.is_finite()) {
            return Err(Error::NonFinite {
                context: "particle filter: predicted bearing moments".to_string(),
            });
        }
        let innovation = Innovation {
            value: nalgebra::Vector1::new(m1),
            cov: nalgebra::Matrix1::new(s),
            nis,
        };
        if !finite {
            return Err(Error::NonFinite {
                context: "particle filter: log-weights".to_string(),
            });
        }
        // The largest weight is exp(0) = 1, so 1 <= sum <= N.
        let total = lanes(total) + self.w[n4..].iter().sum::<f64>();
        let inv = 1.0 / total;
        let shift = max + total.ln();

        // Whether this step will resample, predicted from the weights before their
        // normalisation: ESS = total^2 / sum e^2 up to rounding (the exact test below uses
        // the normalised weights). If so, pass 3 also stores the cumulative sums of the
        // normalised weights that the resampling needs (into the residuals' buffer, free
        // by then), where their chain of additions costs little beside the moment sums;
        // whatever the prediction, the resampling then finds or makes the same sums.
        let sq2 = lanes(sq2) + self.w[n4..].iter().map(|e| e * e).sum::<f64>();
        let threshold = config.resample_fraction * n as f64;
        let cums_ready = total * total < threshold * (1.0 + 1e-6) * sq2;
        let cums = cums_ready.then_some(&mut self.scratch[0][..]);

        // Pass 3: normalise, the sum of squared weights and the moment sums (and the
        // cumulative sums).
        let o = [self.x[0], self.y[0], self.vx[0], self.vy[0]];
        let cols = [&self.x[..], &self.y[..], &self.vx[..], &self.vy[..]];
        let (acc, sq) = super::simd::scale_and_moment_sums(
            cols,
            &mut self.w,
            &mut self.logw,
            (inv, shift),
            o,
            cums,
        );
        let sq = lanes(sq)
            + self.w[n4..]
                .iter()
                .zip(&self.w[n4..])
                .map(|(x, y)| x * y)
                .sum::<f64>();
        self.ess = 1.0 / sq;
        let summary = Self::moments_from_sums(&acc, o, "particle filter: weighted moments")?;
        self.resample_if_due(config, &summary, rng, cums_ready)?;
        Ok((innovation, summary))
    }
}
