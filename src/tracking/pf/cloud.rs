//! The particle set of the [`super::ParticleFilter`] in structure-of-arrays form and the
//! loops over it (propagation, bearing weights, moments, systematic resampling, the
//! regularisation kernel), with the branch-free `atan2` and `exp` they vectorise with.

use nalgebra::Vector2;

use crate::error::{Error, Result};

use super::super::filter::Innovation;
use super::super::models::MotionModel;
use super::super::ncv::NearlyConstantVelocity;
use super::super::state::{GaussianState, StateMatrix, StateVector, all_finite, check_spd};
use super::PfConfig;
use super::rng::ParticleRng;

/// A weighted particle set in structure-of-arrays form, with the buffers its steps reuse.
#[derive(Debug, Clone)]
pub(crate) struct ParticleCloud {
    pub(crate) x: Vec<f64>,
    pub(crate) y: Vec<f64>,
    pub(crate) vx: Vec<f64>,
    pub(crate) vy: Vec<f64>,
    /// Log-weights, normalised (`sum exp = 1`) after every update.
    pub(crate) logw: Vec<f64>,
    /// Normalised weights (after [`ParticleCloud::normalise`]).
    pub(crate) w: Vec<f64>,
    /// Standard normals for one step (4 per particle; single precision, see
    /// [`ParticleRng`]).
    noise: Vec<f32>,
    /// Scratch: residuals, and the copies made by resampling.
    pub(super) scratch: [Vec<f64>; 4],
    /// Scratch for resampling: `marks[k]` is the number of particles whose copies end at
    /// or before `k` (see [`ParticleCloud::resample_systematic`]).
    pub(super) marks: Vec<u32>,
    /// Effective sample size after the last normalisation.
    pub(crate) ess: f64,
    /// A kernel covariance `h^2 S` whose Gaussian move is still to be drawn (with the next
    /// propagation's process noise).
    pending: Option<StateMatrix>,
}

/// Fills `buf` with standard normals from `rng` (the vectorised Box-Muller transform of
/// [`ParticleRng`]).
#[inline(always)]
fn fill_normals(buf: &mut [f32], rng: &mut ParticleRng) {
    rng.fill_normals_generic(buf);
}

/// `sum_i a_i b_i` with four partial sums (so that the loop vectorises; the order of the
/// additions is fixed, so the result is the same on every machine).
#[inline(always)]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    let tail: f64 = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// `sum_i w_i (a_i - m)^2` with four partial sums (see [`dot`]).
#[inline(always)]
pub(crate) fn weighted_sq_dev(a: &[f64], w: &[f64], m: f64) -> f64 {
    let mut acc = [0.0f64; 4];
    let (ca, cw) = (a.chunks_exact(4), w.chunks_exact(4));
    let (ra, rw) = (ca.remainder(), cw.remainder());
    for (x, y) in ca.zip(cw) {
        for k in 0..4 {
            let d = x[k] - m;
            acc[k] += y[k] * d * d;
        }
    }
    let tail: f64 = ra.iter().zip(rw).map(|(x, y)| y * (x - m) * (x - m)).sum();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// `sum_i a_i` with four partial sums (see [`dot`]).
#[inline(always)]
pub(crate) fn sum(a: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let c = a.chunks_exact(4);
    let r = c.remainder();
    for x in c {
        for k in 0..4 {
            acc[k] += x[k];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + r.iter().sum::<f64>()
}

/// `max_i a_i` with four running maxima (NaN-free input; see [`dot`]).
#[inline(always)]
fn max(a: &[f64]) -> f64 {
    let mut acc = [f64::NEG_INFINITY; 4];
    let c = a.chunks_exact(4);
    let r = c.remainder();
    for x in c {
        for k in 0..4 {
            acc[k] = if x[k] > acc[k] { x[k] } else { acc[k] };
        }
    }
    let m = acc[0].max(acc[1]).max(acc[2].max(acc[3]));
    r.iter().fold(m, |a, &b| a.max(b))
}

/// `atan2(y, x)` in [-pi, pi] for finite arguments, branch-free (so that loops over it
/// vectorise): the reduction and series of [`crate::fastmath::atan2`] with every branch a
/// select, and `atan2(0, 0) = 0`. Agrees with the standard library to a few 1e-16.
#[inline(always)]
pub(crate) fn atan2_lane(y: f64, x: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_6, PI};
    const SQRT3: f64 = 1.732_050_807_568_877_2;
    const TAN_PI_12: f64 = 0.267_949_192_431_122_7;
    let (ax, ay) = (x.abs(), y.abs());
    let swap = ay > ax;
    let (num, den) = if swap { (ax, ay) } else { (ay, ax) };
    // t = num / den; for t > tan(pi/12), u = (sqrt3 t - 1) / (t + sqrt3)
    // = (sqrt3 num - den) / (num + sqrt3 den): one division either way.
    let big = num > TAN_PI_12 * den;
    let (un, ud) = if big {
        (num * SQRT3 - den, num + den * SQRT3)
    } else {
        (num, den)
    };
    let u = if ud > 0.0 { un / ud } else { 0.0 };
    let base = if big { FRAC_PI_6 } else { 0.0 };
    let u2 = u * u;
    // atan u = u (1 - u^2/3 + u^4/5 - ... + u^24/25): the polynomial in x = u^2 by
    // Estrin's scheme (pairs, then pairs of pairs: a dependency chain of four
    // multiply-adds instead of Horner's twelve, which bounded the loop by latency).
    let c = |k: i32| if k % 2 == 0 { 1.0 } else { -1.0 } / (2 * k + 1) as f64;
    let (x2, x4) = (u2 * u2, (u2 * u2) * (u2 * u2));
    let x8 = x4 * x4;
    let q: [f64; 6] = std::array::from_fn(|i| c(2 * i as i32) + c(2 * i as i32 + 1) * u2);
    let r0 = q[0] + q[1] * x2;
    let r1 = q[2] + q[3] * x2;
    let r2 = q[4] + q[5] * x2;
    let p = (r0 + r1 * x4) + (r2 + c(12) * x4) * x8;
    let mut a = base + u * p;
    a = if swap { FRAC_PI_2 - a } else { a };
    a = if x < 0.0 { PI - a } else { a };
    f64::from_bits(a.to_bits() | (y.to_bits() & (1u64 << 63)))
}

impl ParticleCloud {
    /// `n` particles drawn from `state` (mean + L e, L the Cholesky factor of the
    /// covariance), equal weights.
    pub(crate) fn from_gaussian(
        state: &GaussianState,
        n: usize,
        rng: &mut ParticleRng,
    ) -> Result<Self> {
        let chol = super::super::state::cholesky(state.cov, "particle filter: prior covariance")?;
        // Fallible: a particle count allowed past its limit is a typed error when the
        // memory is not there, never the allocator's abort.
        let filled = |len: usize, v: f64| -> Result<Vec<f64>> {
            let mut b = crate::limits::try_vec(len, "particle filter: particles")?;
            b.resize(len, v);
            Ok(b)
        };
        let mut c = ParticleCloud {
            x: filled(n, 0.0)?,
            y: filled(n, 0.0)?,
            vx: filled(n, 0.0)?,
            vy: filled(n, 0.0)?,
            logw: filled(n, -(n as f64).ln())?,
            w: filled(n, 1.0 / n as f64)?,
            noise: {
                let len = n.saturating_mul(4);
                let mut b = crate::limits::try_vec(len, "particle filter: particles")?;
                b.resize(len, 0.0f32);
                b
            },
            scratch: [
                filled(n, 0.0)?,
                filled(n, 0.0)?,
                filled(n, 0.0)?,
                filled(n, 0.0)?,
            ],
            marks: {
                let mut m =
                    crate::limits::try_vec(n.saturating_add(1), "particle filter: particles")?;
                m.resize(n + 1, 0);
                m
            },
            ess: n as f64,
            pending: None,
        };
        rng.fill_normals(&mut c.noise);
        c.x.fill(state.mean[0]);
        c.y.fill(state.mean[1]);
        c.vx.fill(state.mean[2]);
        c.vy.fill(state.mean[3]);
        c.add_correlated_noise(chol.l(), 1.0);
        Ok(c)
    }

    /// Number of particles.
    pub(crate) fn len(&self) -> usize {
        self.x.len()
    }

    /// `x^i += s L e^i` with `e^i` the normals in the noise buffer (column `k` of the
    /// noise for component `k`) and `L` lower triangular.
    #[inline(always)]
    fn add_correlated_noise(&mut self, l: &StateMatrix, s: f64) {
        self.add_correlated_noise_after(&(l * s), None);
    }

    /// `x^i += L e^i` as [`ParticleCloud::add_correlated_noise`] (with `s = 1`), after the
    /// deterministic transition `x^i <- F(dt) x^i` when `dt` is given (position += `dt`
    /// velocity, then the noise: the two moves in one pass).
    #[inline(always)]
    fn add_correlated_noise_after(&mut self, l: &StateMatrix, dt: Option<f64>) {
        let n = self.len();
        let (e0, rest) = self.noise.split_at(n);
        let (e1, rest) = rest.split_at(n);
        let (e2, e3) = rest.split_at(n);
        let (l00, l10, l11) = (l[(0, 0)], l[(1, 0)], l[(1, 1)]);
        let (l20, l21, l22) = (l[(2, 0)], l[(2, 1)], l[(2, 2)]);
        let (l30, l31, l32, l33) = (l[(3, 0)], l[(3, 1)], l[(3, 2)], l[(3, 3)]);
        let it = self
            .x
            .iter_mut()
            .zip(self.y.iter_mut())
            .zip(self.vx.iter_mut().zip(self.vy.iter_mut()))
            .zip(e0.iter().zip(e1).zip(e2.iter().zip(&e3[..n])));
        for (((x, y), (vx, vy)), ((&a, &b), (&c, &d))) in it {
            let (a, b, c, d) = (f64::from(a), f64::from(b), f64::from(c), f64::from(d));
            // The positions in registers between the two moves (stored once; the same
            // operations in the same order).
            let (mut px, mut py) = (*x, *y);
            if let Some(dt) = dt {
                px += dt * *vx;
                py += dt * *vy;
            }
            *x = px + l00 * a;
            *y = py + (l10 * a + l11 * b);
            *vx += l20 * a + l21 * b + l22 * c;
            *vy += l30 * a + l31 * b + l32 * c + l33 * d;
        }
    }

    /// Propagates every particle over `dt` through the NCV model with a draw of its process
    /// noise (step 1 of the algorithm of [`ParticleFilter`]).
    #[inline(always)]
    pub(crate) fn propagate(
        &mut self,
        motion: &NearlyConstantVelocity,
        dt: f64,
        rng: &mut ParticleRng,
    ) {
        let q = motion.q;
        let n = self.len();
        let dt = dt.max(0.0);
        if let Some(kernel) = self.pending.take() {
            // The deferred kernel move and the process noise in one draw:
            // F (x + h D e) + L_Q w ~ F x + L_c e', L_c L_c^T = F (h^2 S) F^T + Q.
            let c = motion.predict_covariance(&StateVector::zeros(), &kernel, dt);
            if let Some(chol) = super::super::state::Chol::new(&c) {
                fill_normals(&mut self.noise, rng);
                // x <- F x, then x += L_c e: one pass (the same operations per particle).
                self.add_correlated_noise_after(chol.l(), Some(dt));
                return;
            }
            for (p, v) in self.x.iter_mut().zip(&self.vx) {
                *p += dt * v;
            }
            for (p, v) in self.y.iter_mut().zip(&self.vy) {
                *p += dt * v;
            }
            // A kernel covariance without a factor (it had one when it was set, so only
            // through rounding): fall back to the process noise alone.
        }
        if q > 0.0 && dt > 0.0 {
            fill_normals(&mut self.noise, rng);
        } else {
            self.noise.fill(0.0);
        }
        // Per axis: L_Q = [[sqrt(q T^3 / 3), 0], [sqrt(3 q T) / 2, sqrt(q T) / 2]].
        let l11 = (q * dt * dt * dt / 3.0).sqrt();
        let l21 = (3.0 * q * dt).sqrt() / 2.0;
        let l22 = (q * dt).sqrt() / 2.0;
        let (e0, rest) = self.noise.split_at(n);
        let (e1, rest) = rest.split_at(n);
        let (e2, e3) = rest.split_at(n);
        for (((p, v), &a), &b) in self.x.iter_mut().zip(self.vx.iter_mut()).zip(e0).zip(e1) {
            let (a, b) = (f64::from(a), f64::from(b));
            *p += dt * *v + l11 * a;
            *v += l21 * a + l22 * b;
        }
        for (((p, v), &a), &b) in self.y.iter_mut().zip(self.vy.iter_mut()).zip(e2).zip(e3) {
            let (a, b) = (f64::from(a), f64::from(b));
            *p += dt * *v + l11 * a;
            *v += l21 * a + l22 * b;
        }
    }

    /// Adds the bearing log-likelihood of `z` (taken at `sensor`, noise `sd`) to every
    /// log-weight (step 2), and returns the innovation from the predicted-measurement
    /// moments (as [`ParticleFilter`] describes). Does not normalise. The reference for
    /// the fused update ([`ParticleCloud::update_bearing`]), which the filter runs.
    #[cfg(test)]
    pub(crate) fn weight_bearing(
        &mut self,
        z: f64,
        sensor: &Vector2<f64>,
        sd: f64,
    ) -> Result<Innovation<1>> {
        if !(z.is_finite() && sd.is_finite() && sd > 0.0) {
            return Err(Error::NonFinite {
                context: "particle filter: bearing or its noise".to_string(),
            });
        }
        let (uy, ux) = crate::fastmath::sin_cos(z);
        let (sx, sy) = (sensor.x, sensor.y);
        let res = &mut self.scratch[0];
        for ((r, x), y) in res.iter_mut().zip(&self.x).zip(&self.y) {
            let dx = x - sx;
            let dy = y - sy;
            // z - atan2(dy, dx), wrapped: the angle from d to u.
            *r = atan2_lane(dx * uy - dy * ux, dx * ux + dy * uy);
        }
        // Predicted-measurement moments under the predicted weights.
        let m1 = dot(res, &self.w);
        let m2 = weighted_sq_dev(res, &self.w, m1);
        let s = m2 + sd * sd;
        let k = -0.5 / (sd * sd);
        for (l, r) in self.logw.iter_mut().zip(res.iter()) {
            *l += k * r * r;
        }
        let nis = m1 * m1 / s;
        if !(nis.is_finite() && s.is_finite()) {
            return Err(Error::NonFinite {
                context: "particle filter: predicted bearing moments".to_string(),
            });
        }
        Ok(Innovation {
            value: nalgebra::Vector1::new(m1),
            cov: nalgebra::Matrix1::new(s),
            nis,
        })
    }

    /// The portable body of [`ParticleCloud::step_bearing`].
    #[inline(always)]
    pub(crate) fn step_bearing_generic(
        &mut self,
        config: &PfConfig,
        motion: &NearlyConstantVelocity,
        dt: f64,
        (z, sensor, sd): (f64, &Vector2<f64>, f64),
        rng: &mut ParticleRng,
    ) -> Result<(Innovation<1>, GaussianState)> {
        self.propagate(motion, dt, rng);
        self.update_bearing(config, (z, sensor, sd), rng)
    }

    /// Adds `loglik(x, y, vx, vy)` to every log-weight (a general likelihood; the tests'
    /// linear-Gaussian problem).
    #[cfg(test)]
    pub(crate) fn weight_with<F: Fn(f64, f64, f64, f64) -> f64>(&mut self, loglik: F) {
        let it = self
            .logw
            .iter_mut()
            .zip(self.x.iter().zip(&self.y))
            .zip(self.vx.iter().zip(&self.vy));
        for ((l, (x, y)), (vx, vy)) in it {
            *l += loglik(*x, *y, *vx, *vy);
        }
    }

    /// Normalises the log-weights (step 3) into `w` and `logw`; returns the ESS.
    /// `Err(NonFinite)` if a log-weight is NaN or every weight vanished.
    #[inline(always)]
    pub(crate) fn normalise(&mut self) -> Result<f64> {
        if !all_finite(&self.logw) {
            return Err(Error::NonFinite {
                context: "particle filter: log-weights".to_string(),
            });
        }
        let max = max(&self.logw);
        for (w, l) in self.w.iter_mut().zip(&self.logw) {
            *w = exp_neg(l - max);
        }
        // The largest weight is exp(0) = 1, so 1 <= sum <= N.
        let total = sum(&self.w);
        let inv = 1.0 / total;
        let shift = max + total.ln();
        for (w, l) in self.w.iter_mut().zip(self.logw.iter_mut()) {
            *w *= inv;
            *l -= shift;
        }
        self.ess = 1.0 / dot(&self.w, &self.w);
        Ok(self.ess)
    }

    /// The weighted mean and covariance, checked finite and positive definite: one pass
    /// over the particles accumulating `sum w d` and `sum w d d^T` of the offsets `d` from
    /// the first particle (a shift inside the cloud, so the subtraction
    /// `E[d d^T] - E[d] E[d]^T` loses only a digit or two).
    #[inline(always)]
    pub(crate) fn moments(&self, context: &str) -> Result<GaussianState> {
        let o = [self.x[0], self.y[0], self.vx[0], self.vy[0]];
        let cols = [&self.x[..], &self.y[..], &self.vx[..], &self.vy[..]];
        let acc = super::simd::moment_sums(cols, &self.w, o);
        Self::moments_from_sums(&acc, o, context)
    }

    /// The weighted mean and covariance from the lanes of [`super::simd::moment_sums`]
    /// about the origin `o` (the first particle), checked as [`ParticleCloud::moments`]
    /// describes.
    #[inline(always)]
    pub(super) fn moments_from_sums(
        acc: &[[f64; 4]; 14],
        [x0, y0, u0, v0]: [f64; 4],
        context: &str,
    ) -> Result<GaussianState> {
        let s: [f64; 14] =
            std::array::from_fn(|k| (acc[k][0] + acc[k][1]) + (acc[k][2] + acc[k][3]));
        let m = [s[0], s[1], s[2], s[3]];
        let second = [
            [s[4], s[5], s[6], s[7]],
            [s[5], s[8], s[9], s[10]],
            [s[6], s[9], s[11], s[12]],
            [s[7], s[10], s[12], s[13]],
        ];
        let cov = StateMatrix::from_fn(|i, j| second[i][j] - m[i] * m[j]);
        let state = GaussianState {
            mean: StateVector::new(x0 + m[0], y0 + m[1], u0 + m[2], v0 + m[3]),
            cov,
        };
        state.check_finite(context)?;
        check_spd(&state.cov, context)?;
        Ok(state)
    }

    /// Steps 3 to 5 after the weighting: normalise, summarise, and resample and regularise
    /// if the ESS is below the threshold. Returns the summary (step 4). (The bearing
    /// filter runs the fused [`ParticleCloud::update_bearing`].)
    #[cfg(test)]
    pub(crate) fn finish_update(
        &mut self,
        config: &PfConfig,
        rng: &mut ParticleRng,
    ) -> Result<GaussianState> {
        self.normalise()?;
        let summary = self.moments("particle filter: weighted moments")?;
        self.resample_if_due(config, &summary, rng, false)?;
        Ok(summary)
    }

    /// Step 5: resample and regularise if the ESS is below the threshold (`summary`: the
    /// weighted moments before resampling; `cums_ready`: see
    /// [`ParticleCloud::resample_systematic`]).
    #[inline(always)]
    pub(super) fn resample_if_due(
        &mut self,
        config: &PfConfig,
        summary: &GaussianState,
        rng: &mut ParticleRng,
        cums_ready: bool,
    ) -> Result<()> {
        if self.ess < config.resample_fraction * self.len() as f64 {
            self.resample_systematic(rng, cums_ready);
            let h = config.bandwidth();
            if h > 0.0 {
                self.regularise(summary, h, config.shrink)?;
            }
        }
        Ok(())
    }

    /// The kernel move of step 5: `x^i += h D e^i` (or the shrunk form), `D D^T` the
    /// covariance of `before` (the weighted set before resampling). The shrinkage is
    /// applied now; the Gaussian move is deferred to the next propagation, where it is drawn
    /// together with the process noise (see [`ParticleCloud::propagate`]): the particles
    /// reach the next weighting with the same distribution, from four normals each instead
    /// of eight.
    #[inline(always)]
    fn regularise(&mut self, before: &GaussianState, h: f64, shrink: bool) -> Result<()> {
        // The factor must exist (checked here, so that a degenerate set is an error now).
        super::super::state::cholesky(before.cov, "particle filter: kernel covariance")?;
        if shrink {
            let a = (1.0 - h * h).max(0.0).sqrt();
            let m = before.mean;
            let cols = [&mut self.x, &mut self.y, &mut self.vx, &mut self.vy];
            for (k, c) in cols.into_iter().enumerate() {
                let b = (1.0 - a) * m[k];
                for v in c.iter_mut() {
                    *v = a * *v + b;
                }
            }
        }
        self.pending = Some(before.cov * (h * h));
        Ok(())
    }
}

/// fdlibm's split of ln 2 for [`exp_neg`] (and its AVX2 form): `EXP_LN2_HI` has 32
/// significant bits, so `k EXP_LN2_HI` is exact.
pub(super) const EXP_LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
/// The low part of ln 2 (`ln 2 - EXP_LN2_HI`).
pub(super) const EXP_LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
/// `1.5 * 2^52`: adding it rounds to an integer held in the low mantissa bits.
pub(super) const EXP_MAGIC: f64 = 6_755_399_441_055_744.0;
/// The Taylor coefficients `1 / k!`, `k = 0..13`, of [`exp_neg`]'s polynomial.
pub(super) const EXP_TAYLOR: [f64; 14] = [
    1.0,
    1.0,
    0.5,
    1.0 / 6.0,
    1.0 / 24.0,
    1.0 / 120.0,
    1.0 / 720.0,
    1.0 / 5040.0,
    1.0 / 40_320.0,
    1.0 / 362_880.0,
    1.0 / 3_628_800.0,
    1.0 / 39_916_800.0,
    1.0 / 479_001_600.0,
    1.0 / 6_227_020_800.0,
];

/// `exp(x)` for `x <= 0`, branch-free (so that loops over it vectorise): `x` is clamped to
/// `[-700, 0]` (weights below `e^-700` are zero for every purpose here), split as
/// `x = k ln 2 + r` with `|r| <= ln 2 / 2` (two-part Cody-Waite constant), `e^r` by its
/// Taylor polynomial through `r^13` (first omitted term below 2e-17; Estrin's scheme), and `2^k` built in
/// the exponent bits. Relative error below 1e-15 (tested against `f64::exp`).
#[inline(always)]
pub(crate) fn exp_neg(x: f64) -> f64 {
    const LN2_HI: f64 = EXP_LN2_HI;
    const LN2_LO: f64 = EXP_LN2_LO;
    const MAGIC: f64 = EXP_MAGIC;
    let x = x.clamp(-700.0, 0.0);
    let t = x * std::f64::consts::LOG2_E + MAGIC;
    let kf = t - MAGIC;
    // The low bits of t hold k (two's complement) exactly.
    let k = (t.to_bits() as i64).wrapping_sub(MAGIC.to_bits() as i64);
    let r = (x - kf * LN2_HI) - kf * LN2_LO;
    // e^r = sum_k r^k / k! (k = 0..13) by Estrin's scheme: pairs, then pairs of pairs (a
    // dependency chain of four multiply-adds instead of Horner's thirteen).
    const C: [f64; 14] = EXP_TAYLOR;
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let q: [f64; 7] = std::array::from_fn(|i| C[2 * i] + C[2 * i + 1] * r);
    let s0 = q[0] + q[1] * r2;
    let s1 = q[2] + q[3] * r2;
    let s2 = q[4] + q[5] * r2;
    let p = (s0 + s1 * r4) + (s2 + q[6] * r4) * r8;
    let scale = f64::from_bits(((k + 1023) as u64) << 52);
    p * scale
}
