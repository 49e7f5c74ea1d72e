//! The batch MAP on a line array's conical angles: two hypotheses, one MAP per side, each
//! on the cone model (docs/tracking.md, *Towed line arrays*).
//!
//! In the axis frame of the first cone `beta_1` (see [`crate::tracking::ambiguity`]) the
//! port hypothesis is the batch MAP of [`super::BatchMap`] started on the bearing
//! `beta_1` (its prior, grid and minimum range as on bearings) and fed every later cone
//! with the conical-angle model ([`LineArrayModel`]: residual `z - beta(x)`, Jacobian the
//! bearing's with the sign of the side). The starboard hypothesis is the same MAP on the
//! mirrored problem (its poses mirrored in the first axis, its estimates mirrored back), so
//! that on a straight tow the two compute the same numbers bit for bit and the weights
//! stay exactly 1/2 (tested). A sample in the blind sector is not added to the batches
//! (the next cone's transition spans it, which the NCV model composes exactly); each side
//! reports its last MAP estimate predicted to the sample.
//!
//! # The weights: Laplace evidence
//!
//! Each side's weight is its **Laplace evidence** given every cone so far,
//! `w_s ∝ p(z_1..k | s) ~ prod_j N(nu_j; 0, S_j)`, the prediction error decomposition of the
//! problem linearised at the side's current MAP trajectory (the forward Kalman pass that
//! gives the Laplace covariance; for the linearised, Gaussian problem it *is* the evidence,
//! `exp(-J*) det(2 pi A^-1)^(1/2)` up to a constant shared by the sides, `A` the
//! Gauss-Newton Hessian). `p_starboard = 1 / (1 + exp(E_port - E_stbd))`.
//!
//! Why not the product of one-step predictive likelihoods (the filters' rule)? A MAP
//! re-solves the whole trajectory at every sample; its evidence should too. The
//! predictive product would freeze, for ever, the likelihoods of the early cones
//! evaluated at the early, poorly ranged estimates (before the turn the range is barely
//! observable and the one-step predictive Gaussians are crude), while the Laplace evidence
//! re-linearises every cone at the current, better solution. Its cost is nil: the forward
//! pass is run at the solution anyway for the covariance.

use crate::error::Error;
use crate::sensor::SensorPose;

use super::super::ambiguity::{AxisFrame, ConeObservation, SidePoint, mirror_state};
use super::super::filter::Innovation;
use super::super::gsckf::cones::{ConeStart, mirror_pose};
use super::super::init::BearingPrior;
use super::super::line_array::{ConeNoise, LineArrayModel};
use super::super::ncv::NearlyConstantVelocity;
use super::super::run::{FilterFailure, time_step};
use super::super::state::{GaussianState, symmetrise};
use super::{MapConfig, MapRun, SampleModel};

/// One side's MAP, `None` once it failed.
struct SideMap<'a> {
    run: Option<MapRun<'a>>,
    /// The last reported estimate (in the side's own frame) and its time.
    state: GaussianState,
    t_s: f64,
}

/// Runs the two-hypothesis batch MAP of `config` over the cones `obs` (time order) into
/// `out` (cleared first; one [`SidePoint`] per observation): module documentation. The
/// first observation must carry a cone. A side whose solver fails is dropped (weight
/// zero); when both are, the run fails, naming the sample.
pub fn run_map_cones(
    config: &MapConfig,
    motion: &NearlyConstantVelocity,
    prior: &BearingPrior,
    noise: &ConeNoise,
    obs: &[ConeObservation],
    out: &mut Vec<SidePoint>,
) -> std::result::Result<(), FilterFailure> {
    out.clear();
    let fail = |step: usize, t_s: f64, error: Error| FilterFailure { step, t_s, error };
    config.validate().map_err(|e| fail(0, f64::NAN, e))?;
    let ConeStart {
        first,
        frame,
        prior,
        first_bearing,
        ..
    } = ConeStart::of(obs, prior, noise)?;
    let mut sides = Vec::with_capacity(2);
    for _ in 0..2 {
        let run = MapRun::new(config, &prior, motion, &first_bearing)
            .map_err(|e| fail(0, first.t_s, e))?;
        sides.push(SideMap {
            state: run.summary,
            run: Some(run),
            t_s: first.t_s,
        });
    }
    out.push(point(&frame, first.t_s, &sides, None));
    for (k, o) in obs.iter().enumerate().skip(1) {
        time_step(sides[0].t_s.min(sides[1].t_s), o.t_s).map_err(|e| fail(k, o.t_s, e))?;
        let pose = frame.pose(&o.pose);
        let mut last_err = None;
        let mut innovations = [None, None];
        for (i, side) in sides.iter_mut().enumerate() {
            let Some(run) = side.run.as_mut() else {
                continue;
            };
            let pose_s: SensorPose = if i == 0 { pose } else { mirror_pose(&pose) };
            let res = match o.cone {
                Some(z) => LineArrayModel::new(&pose_s, o.target_depth_m, noise.sd_at(z))
                    .and_then(|m| run.add_sample(o.t_s, z, SampleModel::Cone(m)))
                    .map(|()| {
                        innovations[i] = run.innovation;
                        run.summary
                    }),
                None => {
                    let dt = o.t_s - run.t_s;
                    let f = NearlyConstantVelocity::transition(dt);
                    let s = run.summary;
                    let g = GaussianState::new(
                        f * s.mean,
                        symmetrise(&(f * s.cov * f.transpose() + motion.noise(dt))),
                    );
                    g.check_finite("line-array MAP: prediction").map(|()| g)
                }
            };
            match res {
                Ok(g) => {
                    side.state = g;
                    side.t_s = o.t_s;
                }
                Err(e) => {
                    side.run = None;
                    last_err = Some(e);
                }
            }
        }
        if sides.iter().all(|s| s.run.is_none()) {
            let e = last_err.unwrap_or_else(|| Error::NonFinite {
                context: "line-array MAP: both sides lost".into(),
            });
            return Err(fail(k, o.t_s, e));
        }
        let mut p = point(&frame, o.t_s, &sides, None);
        p.innovation = innovations[usize::from(p.p_starboard > 0.5)];
        out.push(p);
    }
    Ok(())
}

/// The weights from the sides' Laplace evidences, and the estimates in east-north.
fn point(
    frame: &AxisFrame,
    t_s: f64,
    sides: &[SideMap<'_>],
    innovation: Option<Innovation<1>>,
) -> SidePoint {
    let ev = |s: &SideMap<'_>| s.run.as_ref().map_or(f64::NEG_INFINITY, |r| r.log_evidence);
    let (lp, ls) = (ev(&sides[0]), ev(&sides[1]));
    let p_starboard = match (lp.is_finite(), ls.is_finite()) {
        (true, true) => 1.0 / (1.0 + (lp - ls).exp()),
        (true, false) => 0.0,
        _ => 1.0,
    };
    let port = sides[0].state;
    let stbd = mirror_state(&sides[1].state);
    let w = [1.0 - p_starboard, p_starboard];
    let mut mean = port.mean * 0.0;
    for (wi, g) in w.iter().zip([&port, &stbd]) {
        if *wi > 0.0 {
            mean += g.mean * *wi;
        }
    }
    let mut cov = port.cov * 0.0;
    for (wi, g) in w.iter().zip([&port, &stbd]) {
        if *wi > 0.0 {
            let d = g.mean - mean;
            cov += (g.cov + d * d.transpose()) * *wi;
        }
    }
    SidePoint::in_frame(
        frame,
        t_s,
        &GaussianState { mean, cov },
        [port, stbd],
        p_starboard,
        innovation,
    )
}
