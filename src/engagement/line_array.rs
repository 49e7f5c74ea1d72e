//! A line-array engagement: the scenario's run drawn as conical angles at the true array,
//! the two-hypothesis trackers told the array pose by an [`ArrayPoseModel`], and what they
//! resolved (docs/tracking.md, *Towed line arrays*).
//!
//! A run's cones use the *same* standard normals as its bearings (`draw.noise`), so a run's
//! truth, noise and prior draws are those of the bearing scenario; the `compass` model's
//! heading noise comes from a stream of its own ([`crate::tracking::TrackContext::rng_for`]
//! under the name `compass heading`), so adding it changes no other draw.

use nalgebra::Vector2;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::error::{Error, Result};
use crate::metrics::{self, RunMetrics};
use crate::scenario::{ConeNoiseLaw, Scenario};
use crate::sensor::{
    ArrayPoseModel, SensorPose, array_axis, compass_poses, cone_geometry, line_of_sight,
};
use crate::tracking::ambiguity::{ConeObservation, SideBankConfig, SidePoint};
use crate::tracking::{
    ConeNoise, FilterFailure, LineArrayModel, MeasurementModel, Side, StateMatrix, TrackPoint,
    spd_inverse, truth,
};
use crate::units;

use super::{Engagement, RunDraw};

/// The line-array settings of an engagement, in radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineArraySetup {
    /// The cone's noise law.
    pub noise: ConeNoise,
    /// Half-width of the endfire blind sectors, rad (0: none).
    pub blind_rad: f64,
    /// The compass model's heading noise, rad.
    pub heading_sd_rad: f64,
    /// The compass model's heading bias, mathematical radians (counter-clockwise positive;
    /// the scenario's nautical `heading_bias_deg` with its sign flipped).
    pub heading_bias_rad: f64,
    /// The per-side range banks of `rpekf` and `rpukf` (`[tracker.bank]`).
    pub bank: SideBankConfig,
    /// The target's depth, m (`[target] depth_m`): the truth's cones are taken to a target
    /// at this depth, and the trackers are given it as a known parameter.
    pub target_depth_m: f64,
}

impl LineArraySetup {
    /// The setup of a line-array scenario; `None` for a bearing sensor.
    pub fn from_scenario(sc: &Scenario) -> Result<Option<LineArraySetup>> {
        let s = sc.sensor_spec()?;
        if !s.is_line_array() {
            return Ok(None);
        }
        let la = s.line_array();
        let sd = units::deg_to_rad(la.sigma_deg);
        let noise = match la.law {
            ConeNoiseLaw::Constant => ConeNoise::Constant { sd_rad: sd },
            ConeNoiseLaw::Cosine => ConeNoise::Cosine {
                sd_u: sd,
                cap_rad: units::deg_to_rad(la.cap_deg),
            },
        };
        noise.validate()?;
        Ok(Some(LineArraySetup {
            noise,
            blind_rad: units::deg_to_rad(la.blind_deg),
            heading_sd_rad: units::deg_to_rad(la.heading_sigma_deg),
            heading_bias_rad: units::nautical_delta_deg_to_math_rad(la.heading_bias_deg),
            bank: {
                let b = super::registry::bank_config(sc);
                SideBankConfig {
                    components: b.components,
                    span: b.span,
                    weights: b.initial_weights,
                }
            },
            target_depth_m: sc.target_spec()?.depth_m,
        }))
    }

    /// True when a cone `beta` lies in an endfire blind sector.
    pub fn blind(&self, beta: f64) -> bool {
        self.blind_rad > 0.0
            && (beta < self.blind_rad || beta > std::f64::consts::PI - self.blind_rad)
    }
}

/// The true conical angle of a target at horizontal position `target`, depth
/// `target_depth_m`, from an array at `pose` (its 3-D axis and depth:
/// [`crate::sensor::cone_geometry`]).
pub fn true_cone(pose: &SensorPose, target: &Vector2<f64>, target_depth_m: f64) -> f64 {
    cone_geometry(pose, target, target_depth_m)
}

/// The side of the array axis a target at `target` is on, seen from `pose` (`None` on the
/// axis).
pub fn true_side(pose: &SensorPose, target: &Vector2<f64>) -> Option<Side> {
    Side::of(&array_axis(pose), &line_of_sight(pose, target))
}

/// One line-array tracker x array-pose model run.
#[derive(Debug, Clone)]
pub struct ConeOutcome {
    /// The two-hypothesis track (empty when the tracker failed at initiation).
    pub points: Vec<SidePoint>,
    /// The side the target started on, seen from the true array.
    pub true_side: Side,
    /// The metrics of the merged estimate, or the failure (a lost track).
    pub metrics: std::result::Result<RunMetrics, FilterFailure>,
}

impl ConeOutcome {
    /// The posterior probability of the true side at each sample.
    pub fn p_true(&self) -> Vec<f64> {
        self.points
            .iter()
            .map(|p| p.p_side(self.true_side))
            .collect()
    }

    /// The first sample index from which the true side stays above `level` to the end, or
    /// `None` if it is not above it at the end (or the run failed).
    pub fn resolved_from(&self, level: f64) -> Option<usize> {
        if self.metrics.is_err() {
            return None;
        }
        let p = self.p_true();
        let mut k = p.len();
        while k > 0 && p[k - 1] > level {
            k -= 1;
        }
        (k < p.len()).then_some(k)
    }

    /// True when the track is lost (final error above the threshold, or a failure).
    pub fn lost(&self) -> bool {
        self.metrics.as_ref().map_or(true, |m| m.lost)
    }
}

pub use super::cone_trackers::CONE_FILTERS;

impl Engagement {
    /// The line-array setup, or an error saying the scenario measures bearings.
    pub fn line_array_setup(&self) -> Result<&LineArraySetup> {
        self.line_array.as_ref().ok_or_else(|| {
            Error::invalid(
                "scenario",
                "sensor.measurement",
                "this scenario measures bearings; conical angles need measurement = \"line_array\"",
            )
        })
    }

    /// The run's measured cones at the true array (rad, in `[0, pi]`; `None` in a blind
    /// sector): `fold(beta + sd(beta) n_k)` with the run's bearing normals `n_k`, `beta` the
    /// 3-D cone of the true array pose (depth, pitch) to the target at its depth.
    pub fn cones_of<R>(&self, draw: &RunDraw<R>) -> Result<Vec<Option<f64>>> {
        let la = self.line_array_setup()?;
        Ok(draw
            .truth
            .iter()
            .zip(&self.geometry.truth)
            .zip(&draw.noise)
            .map(|((x, p), n)| {
                let beta = true_cone(p, &Vector2::new(x[0], x[1]), la.target_depth_m);
                (!la.blind(beta)).then(|| la.noise.noisy(beta, *n))
            })
            .collect())
    }

    /// The array poses `model` tells a tracker in this run (the compass's noise drawn from
    /// the run's `compass heading` stream).
    pub fn array_poses<R: Rng + Clone>(
        &self,
        draw: &RunDraw<R>,
        model: ArrayPoseModel,
    ) -> Result<Vec<SensorPose>> {
        let la = self.line_array_setup()?;
        let base = self.geometry.poses(model.position_model()).to_vec();
        if model != ArrayPoseModel::Compass {
            return Ok(base);
        }
        let mut rng = self.context(&self.prior, draw).rng_for("compass heading");
        let normals: Vec<f64> = (0..base.len())
            .map(|_| StandardNormal.sample(&mut rng))
            .collect();
        Ok(compass_poses(
            &base,
            &self.geometry.truth,
            la.heading_sd_rad,
            la.heading_bias_rad,
            &normals,
        ))
    }

    /// Runs the two-hypothesis tracker `filter` ([`CONE_FILTERS`], configured from the
    /// scenario) told the array pose by `model`, and scores its
    /// merged estimate.
    pub fn evaluate_cones<R: Rng + Clone>(
        &self,
        draw: &RunDraw<R>,
        filter: &str,
        model: ArrayPoseModel,
    ) -> Result<ConeOutcome> {
        let la = self.line_array_setup()?;
        let cones = self.cones_of(draw)?;
        let poses = self.array_poses(draw, model)?;
        let x0 = &draw.truth[0];
        let true_side =
            true_side(&self.geometry.truth[0], &Vector2::new(x0[0], x0[1])).unwrap_or(Side::Port);
        let obs: Vec<ConeObservation> = poses
            .iter()
            .zip(&cones)
            .map(|(p, c)| ConeObservation {
                t_s: p.t,
                pose: *p,
                target_depth_m: la.target_depth_m,
                cone: *c,
            })
            .collect();
        let prior = self.prior_for(draw, model.position_model())?;
        let mut points = Vec::with_capacity(obs.len());
        let run =
            self.run_cone_filter(filter, "tracker", &prior, &obs, draw.stream, &mut points)?;
        let metrics = run.and_then(|()| {
            let track: Vec<TrackPoint<1>> = points
                .iter()
                .map(|p| TrackPoint {
                    t_s: p.t_s,
                    state: p.merged,
                    innovation: p.innovation,
                })
                .collect();
            metrics::evaluate_run(&track, &draw.truth, &self.loss).map_err(|error| FilterFailure {
                step: track.len().saturating_sub(1),
                t_s: track.last().map_or(f64::NAN, |p| p.t_s),
                error,
            })
        });
        Ok(ConeOutcome {
            points,
            true_side,
            metrics,
        })
    }

    /// The PCRLB of the conical-angle measurement with the side known, along the nominal
    /// truth: the information `H^T H / sd(beta_k)^2` of the cone's 3-D Jacobian
    /// ([`crate::tracking::LineArrayModel`], true array pose and target depth) at the true
    /// cone, zero at the first sample (its information is in `J_0`) and at blind samples.
    pub fn nominal_cone_pcrlb(&self) -> Result<Vec<metrics::PcrlbSample>> {
        let la = self.line_array_setup()?;
        let nominal = truth::nominal_trajectory(&self.truth_motion, &self.target0, &self.times);
        let info: Vec<StateMatrix> = nominal
            .iter()
            .zip(&self.geometry.truth)
            .enumerate()
            .map(|(k, (x, p))| {
                let beta = true_cone(p, &Vector2::new(x[0], x[1]), la.target_depth_m);
                if k == 0 || la.blind(beta) {
                    return Ok(StateMatrix::zeros());
                }
                let sd = la.noise.sd_at(beta);
                let h = LineArrayModel::new(p, la.target_depth_m, sd)?.jacobian(x);
                Ok(h.transpose() * h / (sd * sd))
            })
            .collect::<Result<_>>()?;
        let j0 = {
            let s = self.geometry.truth[0].position;
            let p = Vector2::new(self.target0[0], self.target0[1]);
            let z = truth::true_bearing(&p, &s);
            let beta = true_cone(&self.geometry.truth[0], &p, la.target_depth_m);
            let prior = crate::tracking::BearingPrior {
                bearing_sd_rad: la.noise.sd_at(beta),
                ..self.prior.with_range_speed(
                    (p - s).norm(),
                    self.target0[2]
                        .hypot(self.target0[3])
                        .max(f64::MIN_POSITIVE),
                )
            };
            spd_inverse(&prior.initiate(z, &s)?.cov, "cone PCRLB: J0 = P0^-1")?
        };
        metrics::pcrlb_recursion(&j0, &self.truth_motion, &self.times, &nominal, &info)
    }
}
