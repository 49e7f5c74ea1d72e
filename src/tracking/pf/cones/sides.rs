//! The sides of the line-array particle filter's set ([`super::ConeCloud`]): resampling
//! with the sides kept as blocks, the regularisation kernel per side, the sides' moments
//! and the output point with their MMSE merge (module documentation of [`super`], steps 5
//! and 6).

use crate::error::Error;

use super::super::super::ambiguity::{AxisFrame, SidePoint};
use super::super::super::filter::Innovation;
use super::super::super::state::{Chol, GaussianState, StateMatrix, StateVector, check_spd};
use super::super::PfConfig;
use super::super::cloud::{dot, sum};
use super::super::cone_soa::resample_split;
use super::super::rng::ParticleRng;
use super::{ConeCloud, ESS_MIN, N_DIM, SIDE_WEIGHT_MIN, SideMoments};

impl ConeCloud {
    /// When the effective sample size is below the threshold (step 6): resample, and set
    /// each side's kernel from its moments before resampling, to be drawn with the next
    /// propagation.
    pub(super) fn resample_if_due(&mut self, config: &PfConfig, rng: &mut ParticleRng) {
        if self.cloud.ess < config.resample_fraction * self.cloud.len() as f64 {
            let before = self.sides;
            self.resample(rng);
            self.kernel(&before, config, rng, true);
        }
    }

    /// Systematic resampling with the sides kept as blocks; weights `1 / N`.
    #[inline(always)]
    pub(super) fn resample(&mut self, rng: &mut ParticleRng) {
        let c = &mut self.cloud;
        let nf = c.len() as f64;
        let shift = rng.uniform();
        let [sx, sy, svx, svy] = &mut self.scratch;
        self.split = resample_split(
            [&c.x, &c.y, &c.vx, &c.vy],
            &c.w,
            shift,
            self.split,
            &mut self.marks,
            [sx, sy, svx, svy],
        );
        std::mem::swap(&mut c.x, sx);
        std::mem::swap(&mut c.y, sy);
        std::mem::swap(&mut c.vx, svx);
        std::mem::swap(&mut c.vy, svy);
        c.w.fill(1.0 / nf);
        c.logw.fill(-nf.ln());
        c.ess = nf;
    }

    /// The kernel per side (step 6): bandwidth `h_s` for the side's count, covariance from
    /// `before[s]` (with the jitter floor below [`ESS_MIN`]), the shrinkage applied now;
    /// the Gaussian move drawn with the next propagation (`deferred`) or now.
    #[inline(always)]
    pub(super) fn kernel(
        &mut self,
        before: &[Option<SideMoments>; 2],
        config: &PfConfig,
        rng: &mut ParticleRng,
        deferred: bool,
    ) {
        let mut moves: [Option<StateMatrix>; 2] = [None, None];
        for s in 0..2 {
            let r = self.range(s);
            let Some(m) = before[s] else { continue };
            if r.is_empty() {
                continue;
            }
            let h = bandwidth(config.bandwidth_factor, r.len());
            if h <= 0.0 {
                continue;
            }
            let mut cov = m.state.cov;
            if m.ess < ESS_MIN {
                cov += self.q_last;
            }
            if Chol::new(&cov).is_none() {
                continue;
            }
            if config.shrink {
                let a = (1.0 - h * h).max(0.0).sqrt();
                let c = &mut self.cloud;
                let cols = [&mut c.x, &mut c.y, &mut c.vx, &mut c.vy];
                for (k, col) in cols.into_iter().enumerate() {
                    let b = (1.0 - a) * m.state.mean[k];
                    for v in &mut col[r.clone()] {
                        *v = a * *v + b;
                    }
                }
            }
            moves[s] = Some(cov * (h * h));
        }
        if deferred {
            self.pending = moves;
            return;
        }
        let factors = moves.map(|k| k.and_then(|k| Chol::new(&k)));
        if factors.iter().any(Option::is_some) {
            rng.fill_normals(&mut self.normals);
            for (s, f) in factors.iter().enumerate() {
                if let Some(f) = f {
                    self.move_block(s, f.l());
                }
            }
        }
    }

    /// The weighted moments of side `s` (weights renormalised over it), or `None` if it
    /// has no particle, no weight, or non-finite moments.
    pub(super) fn side_moments(&self, s: usize) -> Option<SideMoments> {
        let r = self.range(s);
        if r.is_empty() {
            return None;
        }
        let c = &self.cloud;
        let w = &c.w[r.clone()];
        let weight = sum(w);
        if weight.is_nan() || weight < SIDE_WEIGHT_MIN {
            return None;
        }
        let ess = weight * weight / dot(w, w);
        let i0 = r.start;
        let o = [c.x[i0], c.y[i0], c.vx[i0], c.vy[i0]];
        let cols = [
            &c.x[r.clone()],
            &c.y[r.clone()],
            &c.vx[r.clone()],
            &c.vy[r.clone()],
        ];
        let acc = super::super::simd::moment_sums(cols, w, o);
        let inv = 1.0 / weight;
        let v: [f64; 14] =
            std::array::from_fn(|k| ((acc[k][0] + acc[k][1]) + (acc[k][2] + acc[k][3])) * inv);
        let m = [v[0], v[1], v[2], v[3]];
        let second = [
            [v[4], v[5], v[6], v[7]],
            [v[5], v[8], v[9], v[10]],
            [v[6], v[9], v[11], v[12]],
            [v[7], v[10], v[12], v[13]],
        ];
        let state = GaussianState {
            mean: StateVector::new(o[0] + m[0], o[1] + m[1], o[2] + m[2], o[3] + m[3]),
            cov: StateMatrix::from_fn(|i, j| second[i][j] - m[i] * m[j]),
        };
        state
            .check_finite("line-array particle filter: side moments")
            .ok()
            .map(|()| SideMoments { weight, ess, state })
    }

    /// The output point: the starboard block's weight, the side moments (the last ones
    /// kept for a side with no weight), their MMSE merge (checked positive definite), in
    /// east-north.
    pub(super) fn point(
        &self,
        frame: &AxisFrame,
        t_s: f64,
        innovation: Option<Innovation<1>>,
        last: &mut [GaussianState; 2],
    ) -> crate::Result<SidePoint> {
        let [port, stbd] = self.sides;
        let wp = port.map_or(0.0, |m| m.weight);
        let ws = stbd.map_or(0.0, |m| m.weight);
        let total = wp + ws;
        if total.is_nan() || total <= 0.0 {
            return Err(Error::NonFinite {
                context: "line-array particle filter: side weights".into(),
            });
        }
        let mut merged_mean = StateVector::zeros();
        for m in self.sides.iter().flatten() {
            merged_mean += m.state.mean * (m.weight / total);
        }
        let mut merged_cov = StateMatrix::zeros();
        for m in self.sides.iter().flatten() {
            let d = m.state.mean - merged_mean;
            merged_cov += (m.state.cov + d * d.transpose()) * (m.weight / total);
        }
        let merged = GaussianState {
            mean: merged_mean,
            cov: merged_cov,
        };
        merged.check_finite("line-array particle filter: weighted moments")?;
        check_spd(&merged.cov, "line-array particle filter: weighted moments")?;
        if let Some(m) = port {
            last[0] = m.state;
        }
        if let Some(m) = stbd {
            last[1] = m.state;
        }
        Ok(SidePoint::in_frame(
            frame,
            t_s,
            &merged,
            *last,
            (ws / total).clamp(0.0, 1.0),
            innovation,
        ))
    }
}

/// The optimal bandwidth of the Gaussian kernel for `count` particles in `n = 4`
/// dimensions, times `factor`: `factor (4 / (count (n + 2)))^(1 / (n + 4))` (Musso et al.
/// 2001, eq. (2.7); Ristic et al. 2004, eq. (3.38)).
pub(super) fn bandwidth(factor: f64, count: usize) -> f64 {
    let n = N_DIM as f64;
    factor * (4.0 / (count as f64 * (n + 2.0))).powf(1.0 / (n + 4.0))
}
