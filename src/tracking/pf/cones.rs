//! The particle filter on a line array's conical angles: one particle set over both sides
//! of the array (docs/tracking.md, *Towed line arrays*), beside the bearing path of
//! [`super::ParticleFilter`] (whose propagation, normalisation and moments it reuses).
//!
//! # Initiation: mirror pairs
//!
//! In the axis frame of the first cone `beta_1` (origin at its acoustic centre, x along its
//! axis; see [`crate::tracking::ambiguity`]) the port prior is the Gaussian the Kalman
//! filters start from on the bearing `beta_1`. The first `N / 2` particles are drawn from
//! it and labelled *port*; particles `N / 2 .. N` are their exact mirrors in the axis
//! (`y, v_y` negated), labelled *starboard*. All weights are `1 / N`, so each side starts
//! with half the mass. `N` must be even.
//!
//! # A step
//!
//! Propagation is the bearing filter's (process noise drawn per particle). A cone `z`
//! weights particle `i` by the exact likelihood of the scenario's noise law: the measured
//! cone is `fold(beta + sd(beta) n)`, `n ~ N(0, 1)`, with `beta` the particle's true cone
//! and `fold` the reflection into `[0, pi]`, so its density is the Gaussian summed over the
//! three preimages of `z`,
//!
//! ```text
//! p(z | beta) = [phi((z - beta) / s) + phi((z + beta) / s) + phi((2 pi - z - beta) / s)] / s,
//! s = sd(beta)
//! ```
//!
//! (`sd(beta)` at the particle's own cone: for the law constant in `cos beta` the spread
//! depends on where the target is). A sample in the blind sector is a propagation only.
//! Then normalisation, the summary (weighted moments of the whole set), and, when the
//! effective sample size is below the threshold, systematic resampling (Kitagawa 1996)
//! that carries every particle's side label with it, followed by the Gaussian kernel move
//! `x += h D_s e`, *per side*: `D_s D_s^T` the weighted covariance of the side's particles
//! before resampling (the whole set's would be as wide as the distance between the two
//! mirror clusters, and throw particles across), `h` the bandwidth of [`super::PfConfig`],
//! optionally shrunk towards the side's mean as on bearings; drawn at once (the bearing
//! path defers it into the next propagation; the distribution is the same).
//!
//! The probability of the starboard side is the total weight of the particles labelled
//! starboard, and each side's estimate is the weighted moments of its particles (a side
//! with no particle left keeps its last estimate, with no weight).
//!
//! # Symmetry
//!
//! The mirror pairs make the initial set exactly symmetric; the process noise and the
//! resampling draws are not, so on a straight tow the starboard probability is 1/2 only in
//! distribution: its deviation from 1/2 is Monte Carlo noise with mean zero (a target and
//! its mirror are indistinguishable), shrinking with `N`. The tests assert exactly that:
//! the first sample's weight is 1/2 to rounding, and over independent runs the mean
//! deviation is zero within four standard errors.
//!
//! # Randomness
//!
//! All draws come from one [`ParticleRng`] seeded, as on bearings, from the run's stream
//! for the tracker's name ([`crate::tracking::TrackContext::rng_for`]).

use nalgebra::{Vector1, Vector2};
use rand::Rng;

use crate::error::Error;
use crate::sensor::SensorPose;

use super::super::ambiguity::{AxisFrame, ConeObservation, SidePoint};
use super::super::filter::Innovation;
use super::super::init::BearingPrior;
use super::super::line_array::{ConeNoise, LineArrayModel};
use super::super::ncv::NearlyConstantVelocity;
use super::super::run::{FilterFailure, time_step};
use super::super::state::{GaussianState, StateMatrix, StateVector, cholesky};
use super::cloud::ParticleCloud;
use super::rng::ParticleRng;
use super::{ParticleFilter, PfConfig};

/// `ln p(z | beta)` of the folded Gaussian (module documentation), `s = sd(beta)`.
pub fn folded_log_likelihood(z: f64, beta: f64, s: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let a = (z - beta) / s;
    let b = (z + beta) / s;
    let c = (TAU - z - beta) / s;
    let (qa, qb, qc) = (-0.5 * a * a, -0.5 * b * b, -0.5 * c * c);
    let m = qa.max(qb).max(qc);
    m + ((qa - m).exp() + (qb - m).exp() + (qc - m).exp()).ln() - s.ln() - 0.5 * (2.0 * PI).ln()
}

/// The particle set of a line-array run with its side labels and the buffers of its
/// resampling and kernel move.
struct ConeCloud {
    cloud: ParticleCloud,
    /// `true` for a particle born starboard.
    starboard: Vec<bool>,
    scratch: [Vec<f64>; 4],
    labels: Vec<bool>,
    normals: Vec<f32>,
    residual: Vec<f64>,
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
    let mut cloud =
        ParticleCloud::from_gaussian(&port0, n, &mut rng).map_err(|e| fail(0, first.t_s, e))?;
    let half = n / 2;
    for i in 0..half {
        cloud.x[half + i] = cloud.x[i];
        cloud.y[half + i] = 0.0 - cloud.y[i];
        cloud.vx[half + i] = cloud.vx[i];
        cloud.vy[half + i] = 0.0 - cloud.vy[i];
    }
    let mut cc = ConeCloud {
        cloud,
        starboard: (0..n).map(|i| i >= half).collect(),
        scratch: [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]],
        labels: vec![false; n],
        normals: vec![0.0; 4 * n],
        residual: vec![0.0; n],
    };
    let mut last = [port0, super::super::ambiguity::mirror_state(&port0)];
    out.push(
        cc.point(&frame, first.t_s, None, &mut last)
            .map_err(|e| fail(0, first.t_s, e))?,
    );
    let mut t = first.t_s;
    for (k, o) in obs.iter().enumerate().skip(1) {
        let dt = time_step(t, o.t_s).map_err(|e| fail(k, o.t_s, e))?;
        let pose = frame.pose(&o.pose);
        let inn = cc
            .step(motion, noise, dt, o, &pose, &mut rng)
            .map_err(|e| fail(k, o.t_s, e))?;
        t = o.t_s;
        out.push(
            cc.point(&frame, t, inn, &mut last)
                .map_err(|e| fail(k, o.t_s, e))?,
        );
        cc.resample_if_due(&config, &mut rng)
            .map_err(|e| fail(k, o.t_s, e))?;
    }
    Ok(())
}

impl ConeCloud {
    /// Propagate, and with a cone weight and normalise. Returns the innovation of the
    /// predicted-cone moments (as on bearings).
    fn step(
        &mut self,
        motion: &NearlyConstantVelocity,
        noise: &ConeNoise,
        dt: f64,
        o: &ConeObservation,
        pose: &SensorPose,
        rng: &mut ParticleRng,
    ) -> crate::Result<Option<Innovation<1>>> {
        let (cone, target_depth_m) = (o.cone, o.target_depth_m);
        self.cloud.propagate(motion, dt, rng);
        let Some(z) = cone else {
            return Ok(None);
        };
        if !z.is_finite() {
            return Err(Error::NonFinite {
                context: "line-array particle filter: cone".into(),
            });
        }
        let model = LineArrayModel::new(pose, target_depth_m, noise.sd_at(z))?;
        let c = &mut self.cloud;
        // Residuals z - beta_i and their moments under the predicted weights.
        for ((r, x), y) in self.residual.iter_mut().zip(&c.x).zip(&c.y) {
            *r = z - model.cone_to(&Vector2::new(*x, *y));
        }
        let m1: f64 = self.residual.iter().zip(&c.w).map(|(r, w)| r * w).sum();
        let m2: f64 = self
            .residual
            .iter()
            .zip(&c.w)
            .map(|(r, w)| w * (r - m1) * (r - m1))
            .sum();
        let s = m2 + model.sd_rad * model.sd_rad;
        for (l, r) in c.logw.iter_mut().zip(&self.residual) {
            let beta = z - r;
            *l += folded_log_likelihood(z, beta, noise.sd_at(beta));
        }
        let nis = m1 * m1 / s;
        if !(nis.is_finite() && s.is_finite()) {
            return Err(Error::NonFinite {
                context: "line-array particle filter: predicted cone moments".into(),
            });
        }
        c.normalise()?;
        Ok(Some(Innovation {
            value: Vector1::new(m1),
            cov: nalgebra::Matrix1::new(s),
            nis,
        }))
    }

    /// When the effective sample size is below the threshold: resample with the labels and
    /// move each side's particles by the kernel of that side's weighted moments before
    /// resampling (a kernel of the whole set's moments would be as wide as the distance
    /// between the two mirror clusters).
    fn resample_if_due(&mut self, config: &PfConfig, rng: &mut ParticleRng) -> crate::Result<()> {
        if self.cloud.ess < config.resample_fraction * self.cloud.len() as f64 {
            let before = [self.side_moments(false), self.side_moments(true)];
            self.resample(rng);
            let h = config.bandwidth();
            if h > 0.0 {
                self.kernel(&before, h, config.shrink, rng)?;
            }
        }
        Ok(())
    }

    /// Systematic resampling (one uniform `u ~ U[0, 1)`; the `k`-th copy is the first
    /// particle whose cumulative weight reaches `(u + k) / N`), labels carried along.
    fn resample(&mut self, rng: &mut ParticleRng) {
        let c = &mut self.cloud;
        let n = c.len();
        let nf = n as f64;
        let u = rng.uniform();
        let mut j = 0;
        let mut cum = c.w[0];
        let [sx, sy, svx, svy] = &mut self.scratch;
        for k in 0..n {
            let target = (u + k as f64) / nf;
            while cum < target && j + 1 < n {
                j += 1;
                cum += c.w[j];
            }
            sx[k] = c.x[j];
            sy[k] = c.y[j];
            svx[k] = c.vx[j];
            svy[k] = c.vy[j];
            self.labels[k] = self.starboard[j];
        }
        std::mem::swap(&mut c.x, sx);
        std::mem::swap(&mut c.y, sy);
        std::mem::swap(&mut c.vx, svx);
        std::mem::swap(&mut c.vy, svy);
        std::mem::swap(&mut self.starboard, &mut self.labels);
        c.w.fill(1.0 / nf);
        c.logw.fill(-nf.ln());
        c.ess = nf;
    }

    /// The regularisation kernel, per side: `x += h D_s e` (or the shrunk form
    /// `a x + (1 - a) m_s + h D_s e`, `a = sqrt(1 - h^2)`), `D_s D_s^T` the covariance and
    /// `m_s` the mean of `before[s]` (port, starboard) for the particles labelled `s`. A
    /// side without moments (no weight) has no particle left; one whose covariance has no
    /// factor (a handful of particles) is not moved.
    fn kernel(
        &mut self,
        before: &[Option<GaussianState>; 2],
        h: f64,
        shrink: bool,
        rng: &mut ParticleRng,
    ) -> crate::Result<()> {
        let factors: [Option<(StateMatrix, StateVector)>; 2] = std::array::from_fn(|s| {
            before[s].and_then(|g| {
                cholesky(g.cov, "line-array particle filter: kernel covariance")
                    .ok()
                    .map(|c| (c.l() * h, g.mean))
            })
        });
        let c = &mut self.cloud;
        let n = c.len();
        rng.fill_normals(&mut self.normals);
        let (e0, rest) = self.normals.split_at(n);
        let (e1, rest) = rest.split_at(n);
        let (e2, e3) = rest.split_at(n);
        let a_shrink = (1.0 - h * h).max(0.0).sqrt();
        for i in 0..n {
            let Some((l, m)) = &factors[usize::from(self.starboard[i])] else {
                continue;
            };
            if shrink {
                c.x[i] = a_shrink * c.x[i] + (1.0 - a_shrink) * m[0];
                c.y[i] = a_shrink * c.y[i] + (1.0 - a_shrink) * m[1];
                c.vx[i] = a_shrink * c.vx[i] + (1.0 - a_shrink) * m[2];
                c.vy[i] = a_shrink * c.vy[i] + (1.0 - a_shrink) * m[3];
            }
            let (a, b, cc, d) = (
                f64::from(e0[i]),
                f64::from(e1[i]),
                f64::from(e2[i]),
                f64::from(e3[i]),
            );
            c.x[i] += l[(0, 0)] * a;
            c.y[i] += l[(1, 0)] * a + l[(1, 1)] * b;
            c.vx[i] += l[(2, 0)] * a + l[(2, 1)] * b + l[(2, 2)] * cc;
            c.vy[i] += l[(3, 0)] * a + l[(3, 1)] * b + l[(3, 2)] * cc + l[(3, 3)] * d;
        }
        Ok(())
    }

    /// The weighted mean and covariance of the particles with label `starboard` (weights
    /// renormalised over them), or `None` if they carry no weight.
    fn side_moments(&self, starboard: bool) -> Option<GaussianState> {
        let c = &self.cloud;
        let mut wsum = 0.0;
        let mut mean = StateVector::zeros();
        for i in 0..c.len() {
            if self.starboard[i] == starboard {
                let w = c.w[i];
                wsum += w;
                mean += StateVector::new(c.x[i], c.y[i], c.vx[i], c.vy[i]) * w;
            }
        }
        if wsum.is_nan() || wsum <= 0.0 {
            return None;
        }
        mean /= wsum;
        let mut cov = StateMatrix::zeros();
        for i in 0..c.len() {
            if self.starboard[i] == starboard {
                let d = StateVector::new(c.x[i], c.y[i], c.vx[i], c.vy[i]) - mean;
                cov += d * d.transpose() * (c.w[i] / wsum);
            }
        }
        let g = GaussianState { mean, cov };
        g.check_finite("line-array particle filter: side moments")
            .ok()
            .map(|()| g)
    }

    /// The output point: weights, side moments (the last ones kept for a side with no
    /// weight), the moments of the whole set, in east-north.
    fn point(
        &self,
        frame: &AxisFrame,
        t_s: f64,
        innovation: Option<Innovation<1>>,
        last: &mut [GaussianState; 2],
    ) -> crate::Result<SidePoint> {
        let c = &self.cloud;
        let p_starboard: f64 =
            c.w.iter()
                .zip(&self.starboard)
                .filter(|(_, s)| **s)
                .map(|(w, _)| w)
                .sum::<f64>()
                .clamp(0.0, 1.0);
        if let Some(g) = self.side_moments(false) {
            last[0] = g;
        }
        if let Some(g) = self.side_moments(true) {
            last[1] = g;
        }
        let merged = c.moments("line-array particle filter: weighted moments")?;
        Ok(SidePoint {
            t_s,
            merged: frame.world_of(&merged),
            port: frame.world_of(&last[0]),
            starboard: frame.world_of(&last[1]),
            p_starboard,
            innovation,
        })
    }
}
