//! The bearing update of the [`super::ParticleFilter`] (steps 2 to 4 of its algorithm:
//! weight, normalise, summarise) in three passes over the particles instead of eleven:
//!
//! 1. the residuals `nu^i`, their weighted sum (the innovation's mean), the log-weight
//!    update, the largest log-weight and the finiteness check;
//! 2. the weighted squared deviations of the residuals (the innovation's variance, under
//!    the predicted weights) and the exponentials of the shifted log-weights with their sum;
//! 3. the normalisation of the weights and log-weights, the sum of the squared weights (the
//!    ESS) and the moment sums of the summary ([`super::simd::scale_and_moment_sums`]).
//!
//! Every sum keeps the lanes and the order of the separate loops of `cloud.rs` (four
//! interleaved partial sums over the particles in blocks of four, the remainder after
//! them), and every value is the same correctly rounded operation on the same operands, so
//! the update gives the same bits as the separate passes (tested against them: see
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

        // Pass 1: residuals, their weighted sum, log-weights, their maximum and finiteness;
        // pass 2: the residuals' weighted squared deviations (predicted weights), then the
        // weights' exponentials and their sum. Each pass runs over tiles of `TILE`
        // particles (a multiple of four, so every particle keeps its lane), each tile
        // through the plain loops that vectorise, while the tile's data stays in the
        // first-level cache.
        let mut m1 = [0.0f64; 4];
        let mut mx = [f64::NEG_INFINITY; 4];
        let mut fin = [0.0f64; 4];
        let mut t0 = 0;
        while t0 < n4 {
            let t1 = (t0 + TILE).min(n4);
            let res = &mut self.scratch[0][t0..t1];
            let (x, y) = (&self.x[t0..t1], &self.y[t0..t1]);
            for ((r, x), y) in res.iter_mut().zip(x).zip(y) {
                let dx = x - sx;
                let dy = y - sy;
                // z - atan2(dy, dx), wrapped: the angle from d to u.
                *r = atan2_lane(dx * uy - dy * ux, dx * ux + dy * uy);
            }
            let w = &self.w[t0..t1];
            for (a, b) in res.chunks_exact(4).zip(w.chunks_exact(4)) {
                for q in 0..4 {
                    m1[q] += a[q] * b[q];
                }
            }
            let logw = &mut self.logw[t0..t1];
            for (l, r) in logw.iter_mut().zip(res.iter()) {
                *l += k * r * r;
            }
            for c in logw.chunks_exact(4) {
                for q in 0..4 {
                    mx[q] = if c[q] > mx[q] { c[q] } else { mx[q] };
                    fin[q] += c[q] * 0.0;
                }
            }
            t0 = t1;
        }
        let mut fin_tail = 0.0;
        for i in n4..n {
            let dx = self.x[i] - sx;
            let dy = self.y[i] - sy;
            let r = atan2_lane(dx * uy - dy * ux, dx * ux + dy * uy);
            self.scratch[0][i] = r;
            self.logw[i] += k * r * r;
            fin_tail += self.logw[i] * 0.0;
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

        let mut m2 = [0.0f64; 4];
        let mut total = [0.0f64; 4];
        let m2_tail: f64 = res[n4..]
            .iter()
            .zip(&self.w[n4..])
            .map(|(x, y)| y * (x - m1) * (x - m1))
            .sum();
        let mut t0 = 0;
        while t0 < n4 {
            let t1 = (t0 + TILE).min(n4);
            let (r, l) = (&res[t0..t1], &self.logw[t0..t1]);
            let w = &mut self.w[t0..t1];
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
                }
            }
            t0 = t1;
        }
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

        // Pass 3: normalise, the sum of squared weights and the moment sums.
        let o = [self.x[0], self.y[0], self.vx[0], self.vy[0]];
        let cols = [&self.x[..], &self.y[..], &self.vx[..], &self.vy[..]];
        let (acc, sq) =
            super::simd::scale_and_moment_sums(cols, &mut self.w, &mut self.logw, inv, shift, o);
        let sq = lanes(sq)
            + self.w[n4..]
                .iter()
                .zip(&self.w[n4..])
                .map(|(x, y)| x * y)
                .sum::<f64>();
        self.ess = 1.0 / sq;
        let summary = Self::moments_from_sums(&acc, o, "particle filter: weighted moments")?;
        self.resample_if_due(config, &summary, rng)?;
        Ok((innovation, summary))
    }
}
