//! The particle filter on a line array's conical angles: one particle set over both sides
//! of the array (docs/tracking.md, *Trackers that handle both sides natively*), in the
//! structure of arrays of [`super::ParticleFilter`] (its initial draws, normalisation,
//! normals and moment sums), with the loops of `cone_soa.rs`.
//!
//! # Initiation: mirror pairs, the sides as two blocks
//!
//! In the axis frame of the first cone `beta_1` (origin at its acoustic centre, x along its
//! axis; see [`crate::tracking::ambiguity`]) the port prior is the Gaussian the Kalman
//! filters start from on the bearing `beta_1`. The first `N / 2` particles are drawn from
//! it and are *port*; particles `N / 2 .. N` are their exact mirrors in the axis (`y, v_y`
//! negated), *starboard*. All weights are `1 / N`. `N` must be even. The particles of a side
//! stay one contiguous block `0 .. split` (port), `split .. N` (starboard): systematic
//! resampling copies particles in their order, so the copies of the port block come first
//! and the side of birth needs no label.
//!
//! # A step
//!
//! 1. **Propagate** by the nearly-constant-velocity model with a draw of its process noise
//!    (with the kernel move of the last resampling drawn together with it, per side, as on
//!    bearings: `F (x + h_s D_s e) + L_Q w ~ F x + L_c e'`, `L_c L_c^T = F h_s^2 S_s F^T + Q`).
//! 2. **Weight** by the exact likelihood of the scenario's noise law: the measured cone is
//!    `fold(beta + sd(beta) n)`, `n ~ N(0, 1)`, with `beta` the particle's cone and `fold` the
//!    reflection into `[0, pi]`, so its density is the Gaussian summed over the three
//!    preimages of `z`,
//!
//!    ```text
//!    p(z | beta) = [phi((z - beta) / s) + phi((z + beta) / s) + phi((2 pi - z - beta) / s)] / s,
//!    s = sd(beta)
//!    ```
//!
//!    (`sd(beta)` at the particle's own cone). A sample in the blind sector is a
//!    propagation only.
//! 3. **Progressive correction** (Musso, Oudjane & Le Gland 2001; Oudjane &
//!    Musso 2000) when the likelihood is too peaked for the set: if the full update would
//!    leave an effective sample size below [`PC_TRIGGER`]` N`, the likelihood is applied in
//!    stages `p^lambda_1, p^lambda_2, ...` (`sum lambda = 1`), each `lambda` the largest
//!    that keeps the ESS at the resampling threshold (bisection), each stage followed by
//!    resampling and the kernel move, so that the particles move into the likelihood's
//!    peak instead of all weight falling on one particle (whose weighted covariance is
//!    singular to rounding: the overconfidence and the numerical failures of the filter
//!    without it). At most [`PC_MAX_STAGES`] stages; the last applies what is left.
//! 4. **Degeneracy is a lost track**: an ESS below [`ESS_MIN`]` = n + 1` after the update
//!    is [`Error::Degenerate`] (fewer effective particles than a full-rank 4-D covariance
//!    needs: the measurement is inconsistent with every particle).
//! 5. **Summarise** per side (weighted moments of the side's block, its weight and ESS) and
//!    merge: the probability of starboard is the starboard block's weight, the estimate the
//!    MMSE merge `m = sum W_s m_s`, `P = sum W_s (P_s + (m_s - m)(m_s - m)^T)`, the same
//!    moments as the whole set's. A side with no particle (or no weight) keeps its last
//!    estimate, with no weight.
//! 6. When the ESS is below the threshold: **resample** (systematic, Kitagawa 1996) and
//!    **regularise per side** (Musso et al. 2001; Ristic et al. 2004, ch. 6): the side with
//!    `N_s` particles after resampling gets the Gaussian kernel `h_s D_s e`, `D_s D_s^T =
//!    S_s` the side's weighted covariance before resampling (the whole set's would be as
//!    wide as the distance between the two mirror clusters), with the optimal bandwidth for
//!    its own count, `h_s = c (4 / (N_s (n + 2)))^(1 / (n + 4))`, `n = 4`. A side whose
//!    weighted covariance rests on fewer than [`ESS_MIN`] effective particles gets the
//!    jitter floor `S_s + Q(T)` (one interval's process noise: such a covariance is
//!    rank-deficient or nearly, and its particles' spread below one step's diffusion is
//!    not resolved by so few points); a side whose covariance still has no factor is not
//!    moved (its copies are separated by the next step's process noise).
//!
//! # Symmetry
//!
//! The mirror pairs make the initial set exactly symmetric; the process noise and the
//! resampling draws are not, so on a straight tow the starboard probability is 1/2 only in
//! distribution (tested: the first sample's weight is 1/2 to rounding, and over independent
//! runs the mean deviation is zero within four standard errors).
//!
//! # Randomness and cost
//!
//! All draws come from one [`ParticleRng`] seeded, as on bearings, from the run's stream
//! for the tracker's name ([`crate::tracking::TrackContext::rng_for`]). Every buffer is
//! allocated once per run; the loops are branch-free over slices, compiled a second time
//! with AVX2 and chosen at run time (the same bits either way: no fused multiply-add, no
//! reassociated sum).

use nalgebra::{Vector1, Vector2};
use rand::Rng;

use crate::error::Error;
use crate::sensor::SensorPose;

use super::super::ambiguity::{ConeObservation, SidePoint};
use super::super::filter::Innovation;
use super::super::init::BearingPrior;
use super::super::line_array::{ConeNoise, LineArrayModel};
use super::super::models::MotionModel;
use super::super::ncv::NearlyConstantVelocity;
use super::super::run::{FilterFailure, time_step};
use super::super::state::{Chol, GaussianState, StateMatrix, StateVector, all_finite};
use super::cloud::{ParticleCloud, dot, weighted_sq_dev};
use super::cone_soa::{ConeSample, LoopLaw, add_correlated, cone_log_likelihood, tempered_ess};
use super::rng::ParticleRng;
use super::{ParticleFilter, PfConfig};

mod sides;

/// State dimension `n`.
const N_DIM: usize = 4;

/// Progressive correction starts when the full update would leave an ESS below this
/// fraction of `N` (410 of 4096 particles: a weighted mean and covariance from fewer
/// effective particles carry more than 5 % Monte Carlo error, `1 / sqrt(ESS)`, and the step
/// from there to a single particle is a few sigma of likelihood).
pub const PC_TRIGGER: f64 = 0.1;

/// The most stages of progressive correction in one update (the last applies what is left
/// of the likelihood whatever the ESS). Each stage costs one likelihood, one resampling and
/// one kernel move over the set.
pub const PC_MAX_STAGES: usize = 8;

/// Bisection steps for a stage's exponent (to `2^-12` of the exponent left: the stage's ESS
/// need only be near the target, and each step is a pass of `exp` over the set).
const PC_BISECTION: usize = 12;

/// The smallest ESS after an update (`n + 1`: below it the weighted covariance of the
/// 4-D state is singular or nearly), and the ESS of a side below which its kernel gets the
/// jitter floor.
pub const ESS_MIN: f64 = (N_DIM + 1) as f64;

/// A side whose total weight is below this carries nothing (its relative weights would be
/// subnormal): its moments are not formed.
const SIDE_WEIGHT_MIN: f64 = 1e-280;

/// `ln p(z | beta)` of the folded Gaussian (module documentation), `s = sd(beta)`: the
/// reference the vectorised loop (`cone_soa.rs`) is tested against.
#[cfg(test)]
pub(crate) fn folded_log_likelihood(z: f64, beta: f64, s: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let a = (z - beta) / s;
    let b = (z + beta) / s;
    let c = (TAU - z - beta) / s;
    let (qa, qb, qc) = (-0.5 * a * a, -0.5 * b * b, -0.5 * c * c);
    let m = qa.max(qb).max(qc);
    m + ((qa - m).exp() + (qb - m).exp() + (qc - m).exp()).ln() - s.ln() - 0.5 * (2.0 * PI).ln()
}

/// One side's weighted moments.
#[derive(Debug, Clone, Copy)]
struct SideMoments {
    /// Total weight of the side's particles.
    weight: f64,
    /// Their effective sample size `W^2 / sum w^2`.
    ess: f64,
    /// Mean and covariance under the side's renormalised weights.
    state: GaussianState,
}

/// The particle set of a line-array run, its sides as two blocks, and its buffers.
struct ConeCloud {
    cloud: ParticleCloud,
    /// Particles `0 .. split` were born port, `split .. N` starboard.
    split: usize,
    normals: Vec<f32>,
    residual: Vec<f64>,
    loglik: Vec<f64>,
    scratch: [Vec<f64>; 4],
    marks: Vec<u32>,
    /// Kernel covariances `h_s^2 S_s` still to be drawn (with the next propagation).
    pending: [Option<StateMatrix>; 2],
    /// The sides' moments after the last update.
    sides: [Option<SideMoments>; 2],
    /// The process noise of the last interval (the jitter floor).
    q_last: StateMatrix,
}

/// Runs the particle filter `pf` as one two-sided particle set over the cones `obs` (time
/// order) into `out` (cleared first; one [`SidePoint`] per observation): module
/// documentation. `seeder` seeds its generator (the run's stream for its name). The first
/// observation must carry a cone.
pub fn run_pf_cones<R: Rng + ?Sized>(
    pf: &ParticleFilter,
    seeder: &mut R,
    motion: &NearlyConstantVelocity,
    prior: &BearingPrior,
    noise: &ConeNoise,
    obs: &[ConeObservation],
    out: &mut Vec<SidePoint>,
) -> std::result::Result<(), FilterFailure> {
    out.clear();
    let fail = |step: usize, t_s: f64, error: Error| FilterFailure { step, t_s, error };
    let crate::tracking::gsckf::cones::ConeStart {
        first,
        beta1,
        frame,
        prior,
        ..
    } = crate::tracking::gsckf::cones::ConeStart::of(obs, prior, noise)?;
    let config = *pf.config();
    let n = config.particles;
    if n % 2 != 0 {
        return Err(fail(
            0,
            first.t_s,
            Error::invalid(
                "tracker.pf",
                "particles",
                format!("must be even on conical angles (mirror pairs; got {n})"),
            ),
        ));
    }
    let port0 = prior
        .initiate(beta1, &Vector2::zeros())
        .map_err(|e| fail(0, first.t_s, e))?;
    let mut rng = ParticleRng::from_rng(seeder);
    let mut cc = ConeCloud::new(&port0, n, &mut rng).map_err(|e| fail(0, first.t_s, e))?;
    let mut last = [port0, super::super::ambiguity::mirror_state(&port0)];
    out.push(
        cc.point(&frame, first.t_s, None, &mut last)
            .map_err(|e| fail(0, first.t_s, e))?,
    );
    let mut t = first.t_s;
    let law = match *noise {
        ConeNoise::Constant { sd_rad } => LoopLaw::Constant { sd: sd_rad },
        ConeNoise::Cosine { sd_u, cap_rad } => LoopLaw::Cosine {
            sd: sd_u,
            sin_min: sd_u / cap_rad,
        },
    };
    for (k, o) in obs.iter().enumerate().skip(1) {
        let dt = time_step(t, o.t_s).map_err(|e| fail(k, o.t_s, e))?;
        let pose = frame.pose(&o.pose);
        let inn = cc
            .step(&config, motion, (noise, law), dt, o, &pose, &mut rng)
            .map_err(|e| fail(k, o.t_s, e))?;
        t = o.t_s;
        out.push(
            cc.point(&frame, t, inn, &mut last)
                .map_err(|e| fail(k, o.t_s, e))?,
        );
        cc.resample_if_due(&config, &mut rng);
    }
    Ok(())
}

impl ConeCloud {
    /// The mirror pairs of `port0` (`n` even) and the buffers.
    fn new(port0: &GaussianState, n: usize, rng: &mut ParticleRng) -> crate::Result<ConeCloud> {
        let mut cloud = ParticleCloud::from_gaussian(port0, n, rng)?;
        let half = n / 2;
        for i in 0..half {
            cloud.x[half + i] = cloud.x[i];
            cloud.y[half + i] = 0.0 - cloud.y[i];
            cloud.vx[half + i] = cloud.vx[i];
            cloud.vy[half + i] = 0.0 - cloud.vy[i];
        }
        let buf = |len: usize| crate::limits::try_vec(len, "particle filter: particles");
        let filled = |len: usize| -> crate::Result<Vec<f64>> {
            let mut v = buf(len)?;
            v.resize(len, 0.0);
            Ok(v)
        };
        let mut normals = crate::limits::try_vec(4 * n, "particle filter: particles")?;
        normals.resize(4 * n, 0.0f32);
        let mut marks = crate::limits::try_vec(n + 1, "particle filter: particles")?;
        marks.resize(n + 1, 0u32);
        let mut cc = ConeCloud {
            cloud,
            split: half,
            normals,
            residual: filled(n)?,
            loglik: filled(n)?,
            scratch: [filled(n)?, filled(n)?, filled(n)?, filled(n)?],
            marks,
            pending: [None, None],
            sides: [None, None],
            q_last: StateMatrix::zeros(),
        };
        cc.sides = [cc.side_moments(0), cc.side_moments(1)];
        Ok(cc)
    }

    /// The index range of side `s` (0 port, 1 starboard).
    fn range(&self, s: usize) -> std::ops::Range<usize> {
        if s == 0 {
            0..self.split
        } else {
            self.split..self.cloud.len()
        }
    }

    /// Propagate, and with a cone weight (with progressive correction when due), normalise
    /// and summarise the sides. Returns the innovation of the predicted-cone moments (as on
    /// bearings). On x86-64 with AVX2 the same code compiled with AVX2.
    #[allow(clippy::too_many_arguments)]
    fn step(
        &mut self,
        config: &PfConfig,
        motion: &NearlyConstantVelocity,
        noise: (&ConeNoise, LoopLaw),
        dt: f64,
        o: &ConeObservation,
        pose: &SensorPose,
        rng: &mut ParticleRng,
    ) -> crate::Result<Option<Innovation<1>>> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor supports AVX2 (checked just above).
            return unsafe { self.step_avx2(config, motion, noise, dt, o, pose, rng) };
        }
        self.step_generic(config, motion, noise, dt, o, pose, rng)
    }

    /// [`ConeCloud::step`] compiled with AVX2 (the caller checks the processor has it).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[allow(clippy::too_many_arguments)]
    unsafe fn step_avx2(
        &mut self,
        config: &PfConfig,
        motion: &NearlyConstantVelocity,
        noise: (&ConeNoise, LoopLaw),
        dt: f64,
        o: &ConeObservation,
        pose: &SensorPose,
        rng: &mut ParticleRng,
    ) -> crate::Result<Option<Innovation<1>>> {
        self.step_generic(config, motion, noise, dt, o, pose, rng)
    }

    /// The body of [`ConeCloud::step`].
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn step_generic(
        &mut self,
        config: &PfConfig,
        motion: &NearlyConstantVelocity,
        (noise, law): (&ConeNoise, LoopLaw),
        dt: f64,
        o: &ConeObservation,
        pose: &SensorPose,
        rng: &mut ParticleRng,
    ) -> crate::Result<Option<Innovation<1>>> {
        self.propagate(motion, dt, rng);
        let Some(z) = o.cone else {
            self.sides = [self.side_moments(0), self.side_moments(1)];
            return Ok(None);
        };
        if !z.is_finite() {
            return Err(Error::NonFinite {
                context: "line-array particle filter: cone".into(),
            });
        }
        let model = LineArrayModel::new(pose, o.target_depth_m, noise.sd_at(z))?;
        let sample = ConeSample {
            axis: [model.axis.x, model.axis.y, model.axis.z],
            sensor: [model.sensor.x, model.sensor.y],
            dz: model.target_depth_m - model.sensor_depth_m,
            z,
        };
        self.weigh(&sample, law)?;
        // The predicted-cone moments under the predicted weights.
        let c = &self.cloud;
        let m1 = dot(&self.residual, &c.w);
        let m2 = weighted_sq_dev(&self.residual, &c.w, m1);
        let s = m2 + model.sd_rad * model.sd_rad;
        let nis = m1 * m1 / s;
        if !(nis.is_finite() && s.is_finite()) {
            return Err(Error::NonFinite {
                context: "line-array particle filter: predicted cone moments".into(),
            });
        }
        self.correct(config, &sample, law, rng)?;
        if self.cloud.ess < ESS_MIN {
            return Err(Error::Degenerate {
                context: "line-array particle filter: update".into(),
                ess: self.cloud.ess,
                min: ESS_MIN,
            });
        }
        self.sides = [self.side_moments(0), self.side_moments(1)];
        Ok(Some(Innovation {
            value: Vector1::new(m1),
            cov: nalgebra::Matrix1::new(s),
            nis,
        }))
    }

    /// The residuals and log-likelihoods of every particle; `Err(NonFinite)` for a NaN.
    #[inline(always)]
    fn weigh(&mut self, sample: &ConeSample, law: LoopLaw) -> crate::Result<()> {
        let c = &self.cloud;
        cone_log_likelihood(
            sample,
            law,
            &c.x,
            &c.y,
            &mut self.residual,
            &mut self.loglik,
        );
        if !all_finite(&self.loglik) {
            return Err(Error::NonFinite {
                context: "line-array particle filter: cone likelihood".into(),
            });
        }
        Ok(())
    }

    /// Applies the log-likelihoods in `loglik` (module documentation, steps 3 and 4):
    /// at once, or by progressive correction.
    #[inline(always)]
    fn correct(
        &mut self,
        config: &PfConfig,
        sample: &ConeSample,
        law: LoopLaw,
        rng: &mut ParticleRng,
    ) -> crate::Result<()> {
        let nf = self.cloud.len() as f64;
        let target = config.resample_fraction * nf;
        // The full update first (the common case); the log-weights before it are kept, so
        // that progressive correction starts from them exactly.
        self.scratch[0].copy_from_slice(&self.cloud.logw);
        self.apply(1.0)?;
        if self.cloud.ess >= PC_TRIGGER * nf {
            return Ok(());
        }
        self.cloud.logw.copy_from_slice(&self.scratch[0]);
        let mut left = 1.0;
        for _ in 0..PC_MAX_STAGES {
            if tempered_ess(&self.cloud.logw, &self.loglik, left) >= target {
                break;
            }
            // The largest exponent in (0, left) keeping the ESS at the target.
            let (mut lo, mut hi) = (0.0, left);
            for _ in 0..PC_BISECTION {
                let mid = 0.5 * (lo + hi);
                if tempered_ess(&self.cloud.logw, &self.loglik, mid) >= target {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let lambda = if lo > 0.0 { lo } else { hi };
            self.apply(lambda)?;
            left -= lambda;
            self.sides = [self.side_moments(0), self.side_moments(1)];
            let before = self.sides;
            self.resample(rng);
            self.kernel(&before, config, rng, false);
            self.weigh(sample, law)?;
        }
        self.apply(left)
    }

    /// `logw += s loglik`, normalised.
    #[inline(always)]
    fn apply(&mut self, s: f64) -> crate::Result<()> {
        for (l, v) in self.cloud.logw.iter_mut().zip(&self.loglik) {
            *l += s * v;
        }
        self.cloud.normalise().map(|_| ())
    }

    /// Step 1: `x += T v`, then per side the Gaussian of `F K_s F^T + Q` (`K_s` the pending
    /// kernel covariance, zero without one).
    #[inline(always)]
    fn propagate(&mut self, motion: &NearlyConstantVelocity, dt: f64, rng: &mut ParticleRng) {
        let dt = dt.max(0.0);
        let c = &mut self.cloud;
        for (p, v) in c.x.iter_mut().zip(&c.vx) {
            *p += dt * v;
        }
        for (p, v) in c.y.iter_mut().zip(&c.vy) {
            *p += dt * v;
        }
        let zero = StateVector::zeros();
        self.q_last = motion.predict_covariance(&zero, &StateMatrix::zeros(), dt);
        let factors: [Option<Chol<4>>; 2] = std::array::from_fn(|s| {
            let k = self.pending[s].take().unwrap_or_else(StateMatrix::zeros);
            Chol::new(&motion.predict_covariance(&zero, &k, dt))
        });
        if factors.iter().any(Option::is_some) {
            rng.fill_normals(&mut self.normals);
            for (s, f) in factors.iter().enumerate() {
                if let Some(f) = f {
                    self.move_block(s, f.l());
                }
            }
        }
    }

    /// `x^i += L e^i` for the particles of side `s`, `e` the normals buffer.
    #[inline(always)]
    fn move_block(&mut self, s: usize, l: &StateMatrix) {
        let r = self.range(s);
        let n = self.cloud.len();
        let e: [&[f32]; 4] = std::array::from_fn(|k| &self.normals[k * n + r.start..k * n + r.end]);
        let c = &mut self.cloud;
        add_correlated(
            [
                &mut c.x[r.clone()],
                &mut c.y[r.clone()],
                &mut c.vx[r.clone()],
                &mut c.vy[r.clone()],
            ],
            e,
            l,
        );
    }
}
