//! The GS-CKF on a line array's conical angles: one Gaussian mixture over both sides of the
//! array (docs/tracking.md, *Towed line arrays*).
//!
//! At the first cone `beta_1` the GS-CKF's `N` range-parameterised components are started
//! on the port bearing `psi_1 + beta_1` and their exact mirrors on the starboard bearing
//! `psi_1 - beta_1`, each with weight `1 / 2N` (equal weights, as on bearings), and each
//! component records the side it was born on. Every step is the bearing GS-CKF's (module
//! documentation of [`super`], steps 1 to 5) with the conical-angle model
//! [`LineArrayModel`] in place of the bearing: cubature prediction, Li's nonlinearity
//! measure of the cone over the component, the three-way split along the direction of
//! nonlinearity when it exceeds the threshold, the cubature update of every
//! (sub-)component, its weight times its likelihood, and one normalisation over the whole
//! mixture. The probability of the starboard side is the total weight of the components
//! born starboard; the reported estimate is the moment-matched mixture of all components.
//!
//! **Replacement within a side.** The authors' `check_components` (step 6: drop the
//! lightest component when below `1e-4`, split the most nonlinear in two) is applied within
//! each side, to the weights relative to that side's total, so that a side behaves exactly
//! as the bearing GS-CKF's mixture would on its own hypothesis. Applied to the whole
//! mixture it would, before any turn, pick one of two mirror twins of equal weight by their
//! order alone, and break the mirror symmetry by a choice of storage.
//!
//! **Exact mirrors.** As for the two-hypothesis banks ([`crate::tracking::ambiguity`]) the
//! mixture runs in the axis frame of the first cone, and each starboard component is
//! *stored mirrored* (`y, v_y` negated) and stepped with the mirrored array pose
//! (`y -> -y`, heading `-> -heading`), on which the cone of the mirrored target is the
//! cone of the target. On a straight tow (every pose on the first axis, snapped exactly)
//! the mirrored pose is the pose itself, so the two sides compute the same numbers bit for
//! bit and the side weights stay exactly 1/2 (tested). A sample in the blind sector is a
//! prediction of every component.

use nalgebra::{Vector1, Vector2};

use crate::error::Error;
use crate::sensor::SensorPose;

use super::super::ambiguity::{AxisFrame, ConeObservation, SidePoint, mirror_state};
use super::super::bank::{InitialWeights, initial_mixture, prune};
use super::super::bearing::{BearingMeasurement, BearingModel};
use super::super::filter::{Filter, Innovation};
use super::super::init::BearingPrior;
use super::super::line_array::{ConeNoise, LineArrayModel};
use super::super::mixture;
use super::super::ncv::NearlyConstantVelocity;
use super::super::run::{FilterFailure, time_step};
use super::super::state::GaussianState;
use super::components::{StepParts, log_sum_exp, step_components_into};
use super::{GsCkf, replace_negligible};

/// The mirror of an array pose in the x axis of its frame: `y -> -y`, heading `->
/// -heading` (written `0 - v`, so that a zero stays `+0`).
pub fn mirror_pose(p: &SensorPose) -> SensorPose {
    SensorPose {
        position: Vector2::new(p.position.x, 0.0 - p.position.y),
        heading: 0.0 - p.heading,
        ..*p
    }
}

/// One side's components: states in the side's own frame (mirrored for starboard),
/// log-weights normalised over the whole mixture.
#[derive(Debug, Clone)]
struct SideMixture {
    states: Vec<GaussianState>,
    log_w: Vec<f64>,
}

impl SideMixture {
    fn log_weight(&self) -> f64 {
        if self.states.is_empty() {
            f64::NEG_INFINITY
        } else {
            log_sum_exp(&self.log_w)
        }
    }
}

/// Runs the GS-CKF `gs` as one two-sided mixture over the cones `obs` (time order) into
/// `out` (cleared first; one [`SidePoint`] per observation): module documentation. The
/// first observation must carry a cone. A side whose every component fails is dropped
/// (weight zero); when both are, the run fails, naming the sample.
pub fn run_gsckf_cones(
    gs: &GsCkf,
    motion: &NearlyConstantVelocity,
    prior: &BearingPrior,
    noise: &ConeNoise,
    obs: &[ConeObservation],
    out: &mut Vec<SidePoint>,
) -> std::result::Result<(), FilterFailure> {
    out.clear();
    let fail = |step: usize, t_s: f64, error: Error| FilterFailure { step, t_s, error };
    let ConeStart {
        first,
        frame,
        prior,
        first_bearing,
        ..
    } = ConeStart::of(obs, prior, noise)?;
    let cfg = gs.config();
    let (states, log_w) = initial_mixture(
        &prior,
        &first_bearing,
        cfg.components,
        &cfg.span,
        InitialWeights::Equal,
    )
    .map_err(|e| fail(0, first.t_s, e))?;
    let port = SideMixture {
        states,
        log_w: log_w.iter().map(|l| l - std::f64::consts::LN_2).collect(),
    };
    let mut sides = [port.clone(), port];
    out.push(point(&frame, first.t_s, &sides, None).map_err(|e| fail(0, first.t_s, e))?);
    let mut t = first.t_s;
    for (k, o) in obs.iter().enumerate().skip(1) {
        let dt = time_step(t, o.t_s).map_err(|e| fail(k, o.t_s, e))?;
        let pose = frame.pose(&o.pose);
        let innovation = step_sides(gs, motion, noise, &mut sides, dt, o, &pose)
            .map_err(|e| fail(k, o.t_s, e))?;
        t = o.t_s;
        out.push(point(&frame, t, &sides, innovation).map_err(|e| fail(k, o.t_s, e))?);
    }
    Ok(())
}

/// The first observation and its cone, or why a run cannot start.
pub(crate) fn first_cone(obs: &[ConeObservation]) -> crate::Result<(&ConeObservation, f64)> {
    let Some(first) = obs.first() else {
        return Err(Error::invalid(
            "line-array tracker",
            "observations",
            "need at least one",
        ));
    };
    let Some(beta1) = first.cone else {
        return Err(Error::invalid(
            "line-array tracker",
            "cone",
            "the first sample has no cone (blind sector): cannot initiate",
        ));
    };
    Ok((first, beta1))
}

/// How a line-array run over `obs` starts: the first observation, its cone `beta_1`, the
/// axis frame of its pose, the prior with the bearing sd of the cone noise at `beta_1`, and
/// the first cone as a bearing `beta_1` from the frame's origin (the port side's; the
/// starboard side starts as its exact mirror). Errors as [`FilterFailure`]s at step 0.
pub(crate) struct ConeStart<'a> {
    pub(crate) first: &'a ConeObservation,
    pub(crate) beta1: f64,
    pub(crate) frame: AxisFrame,
    pub(crate) prior: BearingPrior,
    pub(crate) first_bearing: BearingMeasurement,
}

impl<'a> ConeStart<'a> {
    pub(crate) fn of(
        obs: &'a [ConeObservation],
        prior: &BearingPrior,
        noise: &ConeNoise,
    ) -> std::result::Result<Self, FilterFailure> {
        let fail = |t_s: f64, error: Error| FilterFailure {
            step: 0,
            t_s,
            error,
        };
        let (first, beta1) = first_cone(obs).map_err(|e| fail(f64::NAN, e))?;
        let prior = BearingPrior {
            bearing_sd_rad: noise.sd_at(beta1),
            ..*prior
        };
        let first_bearing = BearingModel::new(Vector2::zeros(), prior.bearing_sd_rad)
            .map_err(|e| fail(first.t_s, e))?
            .measurement(first.t_s, beta1);
        Ok(ConeStart {
            first,
            beta1,
            frame: AxisFrame::of(&first.pose),
            prior,
            first_bearing,
        })
    }
}

/// One step of both sides (in the frame): the components' updates, the normalisation over
/// the mixture, the replacement within each side. Returns the mixture innovation (`None`
/// at a blind sample).
fn step_sides(
    gs: &GsCkf,
    motion: &NearlyConstantVelocity,
    noise: &ConeNoise,
    sides: &mut [SideMixture; 2],
    dt: f64,
    o: &ConeObservation,
    pose: &SensorPose,
) -> crate::Result<Option<Innovation<1>>> {
    let (cone, target_depth_m) = (o.cone, o.target_depth_m);
    let cfg = gs.config();
    let poses = [*pose, mirror_pose(pose)];
    let Some(z) = cone else {
        // Blind: predict every component; a component that fails is dropped.
        let mut first_error = None;
        for side in sides.iter_mut() {
            let mut states = Vec::with_capacity(side.states.len());
            let mut log_w = Vec::with_capacity(side.states.len());
            for (s, &l) in side.states.iter().zip(&side.log_w) {
                match gs.ckf.predict(s, motion, dt) {
                    Ok(p) => {
                        states.push(p.state);
                        log_w.push(l);
                    }
                    Err(e) => {
                        first_error.get_or_insert(e);
                    }
                }
            }
            side.states = states;
            side.log_w = log_w;
        }
        if sides.iter().all(|s| s.states.is_empty()) {
            return Err(first_error.unwrap_or_else(|| Error::NonFinite {
                context: "line-array GS-CKF: every component lost".into(),
            }));
        }
        renormalise(sides)?;
        return Ok(None);
    };
    let mut parts: [Option<StepParts>; 2] = [None, None];
    let mut nonlins: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
    let mut first_error = None;
    for (i, side) in sides.iter_mut().enumerate() {
        if side.states.is_empty() {
            continue;
        }
        let model = LineArrayModel::new(&poses[i], target_depth_m, noise.sd_at(z))?;
        let mut p = StepParts::default();
        match step_components_into(
            gs,
            motion,
            &side.states,
            &side.log_w,
            dt,
            &Vector1::new(z),
            &model,
            &mut p,
        ) {
            Ok(()) => parts[i] = Some(p),
            Err(e) => {
                first_error.get_or_insert(e);
                side.states.clear();
                side.log_w.clear();
            }
        }
    }
    if parts.iter().all(Option::is_none) {
        return Err(first_error.unwrap_or_else(|| Error::NonFinite {
            context: "line-array GS-CKF: every component lost".into(),
        }));
    }
    // The mixture innovation over every update of both sides (cones are mirror-invariant,
    // so the starboard side's residuals need no mirroring).
    let mut prior_log_w = Vec::new();
    let mut innovations = Vec::new();
    for (i, p) in parts.iter_mut().enumerate() {
        if let Some(p) = p.take() {
            prior_log_w.extend_from_slice(&p.prior_log_w);
            innovations.extend_from_slice(&p.innovations);
            sides[i].states = p.states;
            sides[i].log_w = p.log_w;
            nonlins[i] = p.nonlin;
        }
    }
    mixture::normalise_log_weights(&mut prior_log_w)?;
    let innovation = mixture::mixture_innovation(&mixture::weights_of(&prior_log_w), &innovations);
    renormalise(sides)?;
    // The authors' replacement, within each side (module documentation).
    for (side, nonlin) in sides.iter_mut().zip(&nonlins) {
        if side.states.is_empty() {
            continue;
        }
        let total = side.log_weight();
        let mut rel: Vec<f64> = side.log_w.iter().map(|l| l - total).collect();
        if cfg.keep_splits {
            prune(&mut side.states, &mut rel, cfg.replace_below)?;
        } else {
            replace_negligible(&mut side.states, &mut rel, nonlin, cfg.replace_below)?;
        }
        side.log_w = rel.iter().map(|l| l + total).collect();
    }
    Ok(Some(innovation))
}

/// Normalises the log-weights over both sides.
fn renormalise(sides: &mut [SideMixture; 2]) -> crate::Result<()> {
    let total = log_sum_exp(&[sides[0].log_weight(), sides[1].log_weight()]);
    if !total.is_finite() {
        return Err(Error::NonFinite {
            context: "line-array GS-CKF: mixture weights".into(),
        });
    }
    for side in sides.iter_mut() {
        for l in side.log_w.iter_mut() {
            *l -= total;
        }
    }
    Ok(())
}

/// The side weights, the side merges and the mixture's merge, in east-north.
fn point(
    frame: &AxisFrame,
    t_s: f64,
    sides: &[SideMixture; 2],
    innovation: Option<Innovation<1>>,
) -> crate::Result<SidePoint> {
    let (lp, ls) = (sides[0].log_weight(), sides[1].log_weight());
    let p_starboard = match (lp.is_finite(), ls.is_finite()) {
        (true, true) => 1.0 / (1.0 + (lp - ls).exp()),
        (true, false) => 0.0,
        _ => 1.0,
    };
    // Each side's merge in the frame (starboard mirrored back); a side that is gone keeps
    // the other's estimate mirrored (it carries no weight).
    let side_merge = |s: &SideMixture, l: f64| -> crate::Result<Option<GaussianState>> {
        if s.states.is_empty() {
            return Ok(None);
        }
        let w: Vec<f64> = s.log_w.iter().map(|x| (x - l).exp()).collect();
        mixture::merge(&w, &s.states).map(Some)
    };
    let port = side_merge(&sides[0], lp)?;
    let stbd = side_merge(&sides[1], ls)?.map(|g| mirror_state(&g));
    let (port, stbd) = match (port, stbd) {
        (Some(p), Some(s)) => (p, s),
        (Some(p), None) => (p, mirror_state(&p)),
        (None, Some(s)) => (mirror_state(&s), s),
        (None, None) => {
            return Err(Error::NonFinite {
                context: "line-array GS-CKF: no component left".into(),
            });
        }
    };
    let mut weights = Vec::new();
    let mut states = Vec::new();
    for (i, side) in sides.iter().enumerate() {
        for (s, l) in side.states.iter().zip(&side.log_w) {
            weights.push(l.exp());
            states.push(if i == 0 { *s } else { mirror_state(s) });
        }
    }
    let total: f64 = weights.iter().sum();
    for w in weights.iter_mut() {
        *w /= total;
    }
    let merged = mixture::merge(&weights, &states)?;
    Ok(SidePoint::in_frame(
        frame,
        t_s,
        &merged,
        [port, stbd],
        p_starboard,
        innovation,
    ))
}
