//! The regularised particle filter: see [`ParticleFilter`].

use crate::error::{Error, Result};

use super::bearing::BearingMeasurement;
use super::filter::Innovation;
use super::ncv::NearlyConstantVelocity;
use super::state::GaussianState;
use super::tracker::{TrackContext, Tracker, TrackerExtras, TrackerRun};

/// State dimension `n` in the bandwidth formula.
const N_DIM: f64 = 4.0;

/// The configuration of the regularised particle filter (see [`ParticleFilter`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PfConfig {
    /// Number of particles `N` (`>= 16`); default 4096.
    pub particles: usize,
    /// Resample when the effective sample size falls below this fraction of `N`
    /// (in (0, 1]); default 0.5 (Ristic et al. 2004, sec. 3.5.1: `N_thr = N / 2`).
    pub resample_fraction: f64,
    /// The tuning factor `c` on the optimal bandwidth (`>= 0`; 0 turns the regularisation
    /// off, leaving a sampling-importance-resampling filter); default 1 (Musso et al.
    /// 2001's `h_opt`).
    pub bandwidth_factor: f64,
    /// Shrink the kernel so that it keeps the set's mean and covariance (West 1993);
    /// default `false` (Musso et al.'s kernel, which inflates the covariance by `1 + h^2`).
    pub shrink: bool,
}

impl Default for PfConfig {
    fn default() -> Self {
        PfConfig {
            particles: 4096,
            resample_fraction: 0.5,
            bandwidth_factor: 1.0,
            shrink: false,
        }
    }
}

impl PfConfig {
    /// The default configuration with `particles` particles.
    pub fn with_particles(particles: usize) -> Self {
        PfConfig {
            particles,
            ..PfConfig::default()
        }
    }

    /// `Err(Invalid)` naming the first field out of range.
    pub fn validate(&self) -> Result<()> {
        if self.particles < 16 {
            return Err(Error::invalid(
                "PfConfig",
                "particles",
                format!("need at least 16 particles (got {})", self.particles),
            ));
        }
        if !(self.resample_fraction > 0.0 && self.resample_fraction <= 1.0) {
            return Err(Error::invalid(
                "PfConfig",
                "resample_fraction",
                format!("must be in (0, 1] (got {})", self.resample_fraction),
            ));
        }
        if !(self.bandwidth_factor.is_finite() && self.bandwidth_factor >= 0.0) {
            return Err(Error::invalid(
                "PfConfig",
                "bandwidth_factor",
                format!("must be finite and >= 0 (got {})", self.bandwidth_factor),
            ));
        }
        Ok(())
    }

    /// The kernel bandwidth `h = c (4 / (N (n + 2)))^(1 / (n + 4))` with `n = 4`.
    pub fn bandwidth(&self) -> f64 {
        let n = self.particles as f64;
        self.bandwidth_factor * (4.0 / (n * (N_DIM + 2.0))).powf(1.0 / (N_DIM + 4.0))
    }
}

/// The regularised particle filter (Musso, Oudjane & Le Gland 2001; Ristic, Arulampalam &
/// Gordon, *Beyond the Kalman Filter*, 2004, sec. 3.5.3 and ch. 6).
///
/// # The algorithm
///
/// A set of `N` particles `x^i` with log-weights `l^i` represents the posterior. At the first
/// bearing the particles are drawn from the Gaussian the Kalman filters start from
/// ([`BearingPrior::initiate`](super::BearingPrior::initiate)), with equal weights. Each
/// later bearing `z` (taken from the sensor position `s` its model carries):
///
/// 1. **Propagate** every particle through the nearly-constant-velocity model with a draw
///    of its process noise: `x^i <- F(T) x^i + L_Q w^i`, `w^i ~ N(0, I)`, where per axis
///    `L_Q = [[sqrt(q T^3 / 3), 0], [sqrt(3 q T) / 2, sqrt(q T) / 2]]` is the Cholesky factor
///    of `q [[T^3/3, T^2/2], [T^2/2, T]]`.
/// 2. **Weight** by the bearing likelihood: `l^i <- l^i - (nu^i)^2 / (2 sd^2)` with the
///    wrapped residual `nu^i = wrap(z - atan2(y^i - s_y, x^i - s_x))`, computed directly in
///    (-pi, pi] as `atan2(d x u, d . u)` with `d` the particle's offset from the sensor and
///    `u = (cos z, sin z)` (no separate wrap).
/// 3. **Normalise** stably: `w^i = exp(l^i - max_j l^j) / sum_j exp(l^j - max_j l^j)`, and
///    `l^i <- ln w^i`; the effective sample size is `ESS = 1 / sum_i (w^i)^2`.
/// 4. **Summarise**: the weighted mean and covariance of the set (two-pass).
/// 5. If `ESS < threshold N` (default `N / 2`): **resample** systematically (Kitagawa
///    1996; one uniform `u ~ U[0, 1/N)`, particle `j` copied for every `u + k/N` in its
///    cumulative-weight interval), then **regularise**: move every particle by a draw of the
///    Gaussian kernel, `x^i <- x^i + h D e^i`, `e^i ~ N(0, I)`, with `D` the lower Cholesky
///    factor of the weighted covariance before resampling (step 4) and the bandwidth
///
///    ```text
///    h = c (4 / (N (n + 2)))^(1 / (n + 4)),    n = 4
///    ```
///
///    the asymptotically optimal bandwidth of the Gaussian kernel for a Gaussian density
///    (Musso et al. 2001, eq. (2.7); Ristic et al. 2004, eq. (3.38)) times a tuning factor
///    `c` (default 1). Optionally the kernel is **shrunk** (West 1993; Liu & West 2001):
///    `x^i <- a x^i + (1 - a) m + h D e^i` with `a = sqrt(1 - h^2)` and `m` the weighted
///    mean, which keeps the set's mean and covariance unchanged instead of inflating the
///    covariance by `1 + h^2`.
///
/// The summary reported for the sample is the one of step 4 (before resampling and the
/// kernel move, which only add Monte Carlo noise). The kernel move is drawn together with
/// the next step's process noise: `F (x + h D e) + L_Q w` has the distribution of
/// `F x + L_c e'` with `L_c L_c^T = F (h^2 D D^T) F^T + Q`, so one draw of four normals per
/// particle does both (the particles reach the next weighting with exactly the
/// distribution of the two separate moves; nothing observes them in between).
///
/// # The innovation (NIS)
///
/// A particle filter has no single innovation. The one reported is built from the moments
/// of the predicted measurement under the predicted particle set (propagated particles,
/// weights before the update): `nu = sum_i w^i nu^i` (the mean residual, i.e. `z` minus the
/// circular-safe mean of the predicted bearings about `z`),
/// `S = sum_i w^i (nu^i - nu)^2 + sd^2`, `NIS = nu^2 / S`: the NIS of the Gaussian
/// approximation of the predictive density of the bearing, chi-square with one degree of
/// freedom for a consistent filter.
///
/// # Randomness, layout and cost
///
/// Every random number comes from eight xoshiro256++ generators seeded from
/// [`TrackContext::rng_for`] with the tracker's name (a ChaCha8 stream keyed by the study's
/// seed, the run and the name): the filter is bit-identical on any thread, in any shard,
/// whichever other trackers run. The normals are drawn sixteen at a time by a branch-free
/// Box-Muller transform in single precision (each normal within `1e-6 (1 + |z|)` of the
/// exact transform of its uniforms, `|z| <= 6.66`), eight lanes wide (AVX2 intrinsics,
/// eight registers interleaved, where the processor has them: `src/tracking/pf/rng_avx2.rs`;
/// else a loop the compiler vectorises; the same bits); the generator and the transform
/// are described in
/// `src/tracking/pf/rng.rs`. Single precision is ample there: the normals only scale the
/// process noise and the kernel move, whose errors of `1e-6` relative are four orders
/// below the filter's own Monte Carlo error (`N^-1/2`, 1.6 % at 4096 particles); the
/// particles, weights and moments stay in double precision. The particles
/// are stored as a structure of arrays (`x`, `y`, `vx`, `vy`, log-weights: separate
/// `Vec<f64>`s), and the normals a step needs are drawn into a buffer first, so that the
/// propagation, weighting and kernel loops are plain loops over slices that the compiler
/// vectorises; the moment sums are written with AVX2 intrinsics where the processor has
/// them (`src/tracking/pf/simd.rs`; the same bits as the portable loop); steps 2 to 4 run
/// as three passes over the set (`src/tracking/pf/fused.rs`: the residuals with the
/// log-weights, their maximum and the innovation's mean; the innovation's variance with
/// the exponentials; the normalisation with the ESS and the moment sums; the first two
/// with AVX2 intrinsics where the processor has them, `src/tracking/pf/fused_avx2.rs`), the
/// same bits as one loop per quantity; every buffer is allocated once per run. The exponential of the weights is a
/// branch-free polynomial (`exp_neg`, relative error below 1e-15) and the bearing uses
/// [`crate::fastmath::atan2`] (2 ulp of the C library's, far below the 1e-3 rad of any
/// bearing noise).
#[derive(Debug, Clone, PartialEq)]
pub struct ParticleFilter {
    name: String,
    config: PfConfig,
}

impl ParticleFilter {
    /// A particle filter called `name` (its row label and the key of its random stream);
    /// `Err(Invalid)` for a bad configuration.
    pub fn new(name: impl Into<String>, config: PfConfig) -> Result<Self> {
        config.validate()?;
        Ok(ParticleFilter {
            name: name.into(),
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &PfConfig {
        &self.config
    }
}

impl Tracker for ParticleFilter {
    fn name(&self) -> &str {
        &self.name
    }

    fn start<'a>(
        &'a self,
        ctx: TrackContext<'a>,
        first: &BearingMeasurement,
    ) -> Result<Box<dyn TrackerRun + 'a>> {
        let prior = ctx.prior.initiate(first.value[0], &first.model.sensor)?;
        let mut rng = ParticleRng::from_rng(&mut ctx.rng_for(&self.name));
        let cloud = ParticleCloud::from_gaussian(&prior, self.config.particles, &mut rng)?;
        let summary = cloud.moments("particle filter: initial moments")?;
        Ok(Box::new(PfRun {
            config: self.config,
            motion: *ctx.motion,
            rng,
            cloud,
            t_s: first.t_s,
            summary,
            innovation: None,
        }))
    }
}

struct PfRun {
    config: PfConfig,
    motion: NearlyConstantVelocity,
    rng: ParticleRng,
    cloud: ParticleCloud,
    t_s: f64,
    summary: GaussianState,
    innovation: Option<Innovation<1>>,
}

impl TrackerRun for PfRun {
    fn step(&mut self, m: &BearingMeasurement) -> Result<()> {
        let dt = m.t_s - self.t_s;
        let bearing = (m.value[0], &m.model.sensor, m.model.sd_rad);
        let (innovation, summary) =
            self.cloud
                .step_bearing(&self.config, &self.motion, dt, bearing, &mut self.rng)?;
        self.summary = summary;
        self.innovation = Some(innovation);
        self.t_s = m.t_s;
        Ok(())
    }

    fn summary(&self) -> GaussianState {
        self.summary
    }

    fn innovation(&self) -> Option<Innovation<1>> {
        self.innovation
    }

    fn extras(&self) -> TrackerExtras {
        TrackerExtras {
            particles: Some(self.cloud.len()),
            effective_sample_size: Some(self.cloud.ess),
            ..TrackerExtras::default()
        }
    }
}

mod cloud;
mod cone_soa;
pub mod cones;
mod fused;
#[cfg(target_arch = "x86_64")]
mod fused_avx2;
mod resample;
mod rng;
#[cfg(target_arch = "x86_64")]
mod rng_avx2;
mod simd;
use cloud::ParticleCloud;
#[cfg(test)]
use cloud::{atan2_lane, exp_neg};
pub use cones::run_pf_cones;
use rng::ParticleRng;

#[cfg(test)]
mod cone_tests;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_resample;
